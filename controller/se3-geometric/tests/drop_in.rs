//! Se3Geometric as every drop-in law is checked (`conformance::drop_in_tests!`), and the
//! fast start that once tumbled it.

use conformance::closed_loop::{Setup, fly};

conformance::drop_in_tests!(se3_geometric::Se3Geometric);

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
