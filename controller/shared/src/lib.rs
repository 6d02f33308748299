//! What every quadfmu controller shares, so each control law's file holds only its law.
//!
//! - [`ports`]: the drop-in interface (the reference and the plant's measured state in,
//!   rotor speed commands and diagnostics out), its variable rows and the vehicle constants;
//! - [`mixer`]: `u → ω_cmd` through the exact inverse rotor map, saturated;
//! - [`attitude`]: rotations, `hat`/`vee`, the desired attitude of a thrust vector;
//! - [`integral`]: a position-error integral with anti-windup;
//! - [`sat`]: the boundary-layer saturation.

pub mod attitude;
pub mod integral;
pub mod mixer;
pub mod ports;

pub use ports::{Deps, DropIn, Measurement, OutputDeps, Outputs, Ports, Reference, Vehicle};

/// `sat(x) = x` for `|x| ≤ 1`, `sign(x)` beyond: the boundary-layer replacement of `sign`.
pub fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn sat_is_linear_inside_and_saturates_outside() {
        assert_eq!(super::sat(0.3), 0.3);
        assert_eq!(super::sat(-7.0), -1.0);
        assert_eq!(super::sat(2.0), 1.0);
    }
}
