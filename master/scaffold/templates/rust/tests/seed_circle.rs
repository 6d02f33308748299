//! {{NAME}} flies the seed scenario in-process (the Trajectory and Quadrotor models of
//! quadfmu's checkout, stepped as `quadfmu run` steps the FMUs): take off from the
//! origin, track x = cos t, y = sin t, z = 1 m for 10 s.

use closed_loop::{Setup, fly};

use {{CRATE}}::{{NAME}};

#[test]
fn flies_the_seed_circle() {
    let flight = fly(Setup::<{{NAME}}>::seed());
    let m = flight.metrics;
    eprintln!(
        "{{NAME}}: RMS x, y, z over 3-10 s {:?} m, max tilt {:.3} rad",
        m.rms, flight.max_tilt
    );
    assert!(flight.finite, "the flight diverged");
    // The seed's Table 3 has 0.032, 0.028, 0.008 m; tighten these as your law improves.
    for (axis, e) in ["x", "y", "z"].iter().zip(m.rms) {
        assert!(e < 0.05, "RMS {axis} error {e} m over 3-10 s");
    }
}
