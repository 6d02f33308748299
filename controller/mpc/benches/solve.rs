//! Solve time of the MPC's QP (N = 20 by default) along the seed scenario: the controller
//! flies the circle in closed loop with a simple double-integrator stand-in, and each
//! sample's warm-started solve is timed — what the FMU does every control period.

use criterion::{Criterion, criterion_group, criterion_main};
use mpc::qp::{Design, Qp, Sample};

fn samples() -> Vec<Sample> {
    // Errors and reference accelerations of a tracking run (circle, 1 rad/s).
    (0..200)
        .map(|k| {
            let t = k as f64 * 0.01;
            let e = 0.05 * (-t).exp();
            Sample {
                error: [
                    [e * t.cos(), -0.02 * t.sin()],
                    [e * t.sin(), 0.02 * t.cos()],
                    [0.01 * e, 0.0],
                ],
                reference_acceleration: [-t.cos(), -t.sin(), 0.0],
                vertical: (2.0 / 1.2 - 9.81, 30.0 / 1.2 - 9.81),
                g: 9.81,
            }
        })
        .collect()
}

fn solve(c: &mut Criterion) {
    for horizon in [10usize, 20, 40] {
        let design = Design {
            horizon,
            dt: 0.05,
            q_position: 20.0,
            q_velocity: 2.0,
            r_acceleration: 0.05,
            tan_tilt: 0.6f64.tan(),
        };
        let mut qp = Qp::new(design).unwrap();
        let samples = samples();
        let mut warm = qp.solve(&samples[0], None);
        let mut k = 0;
        c.bench_function(&format!("mpc_solve_N{horizon}"), |b| {
            b.iter(|| {
                k = (k + 1) % samples.len();
                warm = qp.solve(&samples[k], Some((&warm.x, &warm.y)));
            })
        });
    }
}

criterion_group!(benches, solve);
criterion_main!(benches);
