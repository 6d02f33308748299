//! Mpc as every drop-in law is checked (`conformance::drop_in_tests!`), with the QP solved
//! at every sample and a sample where its constraints are active.

use conformance::Sample;

/// The QP solved at every sample, and no wall-clock time in the outputs.
const MPC: &[(&str, f64)] = &[("control_period", 1e-3), ("measure_solve_time", 0.0)];

/// Also a sample far from the reference, where the tilt constraints are active and
/// couple the horizontal channels to the thrust (descending, so the desired tilt stays
/// inside max_tilt).
fn samples() -> Vec<Sample> {
    let mut samples = conformance::drop_in::samples::<mpc::Mpc>(MPC);
    let mut far: Vec<(&'static str, f64)> = MPC.to_vec();
    far.extend([
        ("x_ref", 0.4),
        ("y_ref", -0.4),
        ("z_ref", -0.3),
        ("psi_ref", 0.02),
        ("thrust_min", 0.0),
    ]);
    samples.push(Sample::new(&far).after(3, 1e-2));
    samples
}

// The Mpc also keeps its QP's data and two warm starts (N = 20: 60 variables, 100
// constraints); OSQP's own workspace is allocated by its C code and not counted.
conformance::drop_in_tests!(
    mpc::Mpc,
    samples: samples(),
    calls: 400,
    extremes: Sample::new(MPC),
    rms: 0.02,
    max_bytes: 32 * 1024
);
