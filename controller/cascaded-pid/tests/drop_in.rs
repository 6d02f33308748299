//! CascadedPid as every drop-in law is checked (`conformance::drop_in_tests!`), on samples
//! that also switch its feed-forward and where its D terms act.

use conformance::Sample;

/// Inputs with small errors everywhere, so that no limit is active and every dependency
/// shows; `psi_ref` away from 0 so that both position channels reach both angles; the
/// acceleration feed-forward off in one sample, the D terms on the error in another.
fn samples() -> Vec<Sample> {
    let mut samples = Vec::new();
    for (k, (feedforward, on_measurement)) in
        [(1.0, 1.0), (0.0, 1.0), (1.0, 0.0)].into_iter().enumerate()
    {
        let mut values: Vec<(&'static str, f64)> = conformance::drop_in::INPUTS
            .iter()
            .enumerate()
            .map(|(i, &n)| (n, 0.03 * (1.3 * i as f64 + k as f64).sin()))
            .collect();
        values.push(("psi_ref", 0.01 + 0.005 * k as f64));
        values.push(("accel_feedforward", feedforward));
        values.push(("derivative_on_measurement", on_measurement));
        samples.push(Sample::new(&values).after(5 * k, 1e-2));
    }
    samples
}

// Table 2's gains track the seed circle to 3 cm (seed Table 3), not the 2 cm the further
// laws reach.
conformance::drop_in_tests!(
    cascaded_pid::CascadedPid,
    samples: samples(),
    calls: 600,
    extremes: Sample::new(&[]),
    rms: 0.035,
    max_bytes: 4096
);
