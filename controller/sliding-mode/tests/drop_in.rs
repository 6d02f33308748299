//! SlidingMode as every drop-in law is checked (`conformance::drop_in_tests!`), and what
//! its boundary layer does.

use conformance::closed_loop::{Setup, fly};

conformance::drop_in_tests!(sliding_mode::SlidingMode);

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
