//! Every drop-in controller on the seed circle with the rigid-body plant: RMS x, y, z
//! ≤ 0.02 m over 3–10 s, and stable with +30 % unmodelled mass and a 40 ms motor lag.

use closed_loop::{Flight, Setup, fly};
use fmu::Model;
use shared::DropIn;

fn nominal<C: Model + DropIn>() -> Flight {
    fly(Setup::<C>::seed())
}

fn perturbed<C: Model + DropIn>(mass: f64, lag: f64) -> Flight {
    let mut s = Setup::<C>::seed();
    s.plant.params.frame.m *= mass;
    s.plant.params.motor_time_constant = lag;
    fly(s)
}

fn check<C: Model + DropIn>() {
    let name = C::INFO.model_name;
    let f = nominal::<C>();
    let m = f.metrics;
    eprintln!(
        "{name}: nominal RMS {:?}, max tilt {:.3}, u2 reversals {:.1}/s",
        m.rms, f.max_tilt, f.reversals_per_second
    );
    assert!(
        f.reversals_per_second < 20.0,
        "{name} chatters: {} reversals/s",
        f.reversals_per_second
    );
    for (axis, e) in ["x", "y", "z"].iter().zip(m.rms) {
        assert!(e <= 0.02, "{name}: RMS {axis} {e} > 0.02 m");
    }
    // Every other reference shape, nominal plant: stable and close.
    for shape in [
        trajectory::Shape::FigureEight,
        trajectory::Shape::Helix,
        trajectory::Shape::MinSnap,
        trajectory::Shape::Step,
    ] {
        let mut s = Setup::<C>::seed();
        s.trajectory.params.shape = shape as i32;
        let f = fly(s);
        let worst = f.metrics.rms.iter().cloned().fold(0.0, f64::max);
        eprintln!("{name}: {shape:?}: RMS {:?}", f.metrics.rms);
        assert!(
            f.finite && worst < 0.1,
            "{name} on {shape:?}: RMS {:?}",
            f.metrics.rms
        );
    }
    for (mass, lag) in [(1.3, 0.0), (1.0, 0.04), (1.3, 0.04)] {
        let f = perturbed::<C>(mass, lag);
        eprintln!(
            "{name}: mass x{mass}, lag {lag}: RMS {:?}, max error {:.3}",
            f.metrics.rms, f.max_error
        );
        assert!(f.finite, "{name}: diverged with mass x{mass}, lag {lag}");
        // Stable: the vehicle stays on the circle (errors bounded, no growth to the end).
        let worst = f.metrics.rms.iter().cloned().fold(0.0, f64::max);
        assert!(
            worst < 0.3,
            "{name}: mass x{mass}, lag {lag}: RMS {:?}",
            f.metrics.rms
        );
    }
}

#[test]
fn se3_geometric() {
    check::<se3_geometric::Se3Geometric>();
}

#[test]
fn lqr() {
    check::<lqr::Lqr>();
}

#[test]
fn sliding_mode() {
    check::<sliding_mode::SlidingMode>();
}

#[test]
fn backstepping() {
    check::<backstepping::Backstepping>();
}

#[test]
fn mpc() {
    check::<mpc::Mpc>();
}

/// The boundary layer is what keeps SlidingMode smooth: with a layer 10⁴ times thinner
/// (`sat` ≈ `sign`) the same law chatters at the sample rate.
#[test]
fn sliding_mode_without_boundary_layer_chatters() {
    let mut s = Setup::<sliding_mode::SlidingMode>::seed();
    s.controller.attitude.boundary *= 1e-4;
    let f = fly(s);
    eprintln!(
        "SlidingMode, thin layer: {:.1} reversals/s",
        f.reversals_per_second
    );
    assert!(f.reversals_per_second > 100.0, "{}", f.reversals_per_second);
}

/// The 2010 law as printed (no integral) on the figure-eight's fast start: its rate
/// feed-forward divided by |F_d|, which the take-off's dive brought near zero, and the
/// vehicle tumbled (RMS 52 m) until the division was bounded below by the weight.
#[test]
fn se3_geometric_without_integral_flies_the_figure_eight() {
    let mut s = Setup::<se3_geometric::Se3Geometric>::seed();
    s.trajectory.params.shape = trajectory::Shape::FigureEight as i32;
    s.controller.gains.ki = 0.0;
    let f = fly(s);
    assert!(
        f.finite && f.metrics.rms.iter().all(|&e| e < 0.02),
        "{:?}",
        f.metrics.rms
    );
}
