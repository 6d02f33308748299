//! The mixer every controller ends with: the exact inverse of the rotor map, with the
//! squared speeds clamped to what the motors can do.

use nalgebra::RealField;

use crate::ports::{Outputs, Vehicle};

/// Rotor speed commands for the virtual inputs `u = [u1, u2, u3, u4]`: `ω² = M⁻¹·u`
/// clamped to `[0, ω_max²]`, `ω = √ω²`. The outputs keep the requested `u`.
pub fn mix(vehicle: &Vehicle, u: [f64; 4], phi_des: f64, theta_des: f64) -> Outputs {
    Outputs {
        omega_cmd: rotor_speeds(vehicle, u),
        u,
        phi_des,
        theta_des,
    }
}

/// The rotor speed commands of [`mix`], in any scalar (dual numbers for exact
/// derivatives; a clamped rotor's speed is a constant there, 0 or `ω_max`).
pub fn rotor_speeds<T: RealField + Copy>(vehicle: &Vehicle, u: [T; 4]) -> [T; 4] {
    let w_max2: T = airframe::real(vehicle.omega_max * vehicle.omega_max);
    let w2 = vehicle
        .frame
        .inverse_map(u)
        .map(|w2| w2.clamp(T::zero(), w_max2));
    // √0 has no derivative: a rotor stopped by the clamp stays a constant 0.
    w2.map(|w2| if w2 > T::zero() { w2.sqrt() } else { T::zero() })
}

/// Whether any rotor command of `out` is at a limit (0 or `ω_max`).
pub fn saturated(vehicle: &Vehicle, out: &Outputs) -> bool {
    out.omega_cmd
        .iter()
        .any(|&w| w <= 0.0 || w >= vehicle.omega_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_thrust_gives_the_hover_speed_on_every_rotor() {
        let v = Vehicle::default();
        let out = mix(&v, [v.frame.m * v.frame.g, 0.0, 0.0, 0.0], 0.0, 0.0);
        for w in out.omega_cmd {
            assert!((w - v.frame.hover_speed()).abs() < 1e-9);
        }
        assert!(!saturated(&v, &out));
    }

    #[test]
    fn infeasible_requests_are_clamped() {
        let v = Vehicle::default();
        let out = mix(&v, [1e6, 0.0, 0.0, 0.0], 0.0, 0.0);
        assert!(out.omega_cmd.iter().all(|&w| w == v.omega_max));
        let out = mix(&v, [-1.0, 0.0, 0.0, 0.0], 0.0, 0.0);
        assert!(out.omega_cmd.iter().all(|&w| w == 0.0));
        assert!(saturated(&v, &out));
    }
}
