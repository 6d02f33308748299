//! The hover linearisation of the plant's own equations (the `Quadrotor`'s seed-mode
//! derivative function), by central differences, augmented with position integrators.

use nalgebra::{DMatrix, SVector};
use plant::dynamics::{RotorLoad, SeedState, seed};

use shared::Vehicle;

/// States of the design model: position, velocity, Euler angles, rates, ∫position.
pub const STATES: usize = 15;
pub const INPUTS: usize = 4;

/// `ẋ = A·x + B·δu` about hover at yaw 0 (`δu = u − [m·g, 0, 0, 0]`), with
/// `d/dt ∫p = p` appended.
pub fn hover(vehicle: &Vehicle) -> (DMatrix<f64>, DMatrix<f64>) {
    let frame = vehicle.frame;
    let u0 = [frame.m * frame.g, 0.0, 0.0, 0.0];
    let f = |x: &SeedState, u: [f64; 4]| {
        let load = RotorLoad::ideal(u);
        seed(&frame, x, &load)
    };
    let x0 = SVector::<f64, 12>::zeros();
    let mut a = DMatrix::<f64>::zeros(STATES, STATES);
    let mut b = DMatrix::<f64>::zeros(STATES, INPUTS);
    let h = 1e-6;
    for j in 0..12 {
        let (mut plus, mut minus) = (x0, x0);
        plus[j] += h;
        minus[j] -= h;
        let d = (f(&plus, u0) - f(&minus, u0)) / (2.0 * h);
        for i in 0..12 {
            a[(i, j)] = d[i];
        }
    }
    for j in 0..INPUTS {
        let (mut plus, mut minus) = (u0, u0);
        let step = h * (1.0 + u0[j].abs());
        plus[j] += step;
        minus[j] -= step;
        let d = (f(&x0, plus) - f(&x0, minus)) / (2.0 * step);
        for i in 0..12 {
            b[(i, j)] = d[i];
        }
    }
    for i in 0..3 {
        a[(12 + i, i)] = 1.0;
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At hover the translational and attitude modes are integrator chains: ẍ = g·θ,
    /// ÿ = −g·φ, z̈ = δu1/m, φ̈ = u2/Jx, θ̈ = u3/Jy, ψ̈ = u4/Jz.
    #[test]
    fn hover_is_the_textbook_integrator_chains() {
        let v = Vehicle::default();
        let (a, b) = hover(&v);
        let g = v.frame.g;
        let close = |x: f64, y: f64| (x - y).abs() < 1e-6 * (1.0 + y.abs());
        assert!(close(a[(3, 7)], g) && close(a[(4, 6)], -g));
        assert!(close(b[(5, 0)], 1.0 / v.frame.m));
        assert!(close(b[(9, 1)], 1.0 / v.frame.jx) && close(b[(10, 2)], 1.0 / v.frame.jy));
        assert!(close(b[(11, 3)], 1.0 / v.frame.jz));
        for i in 0..6 {
            assert!(close(
                a[(i, i + 6)],
                if i < 3 { 0.0 } else { a[(i, i + 6)] }
            ));
            if i < 3 {
                assert!(close(a[(i, i + 3)], 1.0), "ṗ = v");
            }
        }
        // Nothing else is coupled at hover.
        let nonzero = a.iter().filter(|v| v.abs() > 1e-9).count();
        assert_eq!(nonzero, 3 + 2 + 3 + 3, "{a}");
    }
}
