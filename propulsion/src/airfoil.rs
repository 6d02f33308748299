//! The airfoil of a blade section: lift and drag coefficients against the angle of attack.
//!
//! Attached flow: a linear lift curve and a parabolic drag polar,
//!
//! ```text
//! c_l,lin = a (α − α_L0)            lift slope a, zero-lift angle α_L0
//! c_d,att = c_d,min + k (c_l,lin − c_l,0)²   drag polar about its minimum at c_l,0
//! ```
//!
//! blended into a flat plate past stall by the sigmoid of R. W. Beard and T. W. McLain,
//! *Small Unmanned Aircraft* (Princeton, 2012), eqs. 4.9–4.10, with stall angle α_s and
//! transition rate M:
//!
//! ```text
//! σ(α) = (1 + e^(−M(α−α_s)) + e^(M(α+α_s))) / ((1 + e^(−M(α−α_s)))(1 + e^(M(α+α_s))))
//! c_l  = (1 − σ) c_l,lin + σ · 2 sign(α) sin²α cos α
//! c_d  = (1 − σ) c_d,att + σ · c_d,90 sin²α
//! ```
//!
//! The blend is smooth, so the inflow solution and its derivatives stay smooth through
//! stall.

use serde::{Deserialize, Serialize};

/// An airfoil polar; angles in radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Polar {
    /// Lift-curve slope `a` (per radian; thin-airfoil theory: 2π).
    pub lift_slope: f64,
    /// Angle of attack of zero lift `α_L0` (negative for a cambered section).
    pub zero_lift_angle: f64,
    /// Minimum drag coefficient `c_d,min`.
    pub cd_min: f64,
    /// Lift coefficient at the minimum drag `c_l,0`.
    pub cl_at_cd_min: f64,
    /// Drag polar's curvature `k` in `c_d = c_d,min + k (c_l − c_l,0)²`.
    pub drag_k: f64,
    /// Stall angle `α_s` of the blend (symmetric about zero).
    pub stall_angle: f64,
    /// Transition rate `M` of the blend (per radian).
    pub stall_transition: f64,
    /// Flat plate's drag coefficient broadside `c_d,90`.
    pub cd_90: f64,
}

impl Polar {
    /// Lift and drag coefficients at angle of attack `alpha` (radians).
    pub fn coefficients(&self, alpha: f64) -> (f64, f64) {
        let cl_lin = self.lift_slope * (alpha - self.zero_lift_angle);
        let cd_att = self.cd_min + self.drag_k * (cl_lin - self.cl_at_cd_min).powi(2);
        let sigma = self.stall_blend(alpha);
        let (s, c) = alpha.sin_cos();
        let cl_plate = 2.0 * alpha.signum() * s * s * c;
        let cd_plate = self.cd_90 * s * s;
        (
            (1.0 - sigma) * cl_lin + sigma * cl_plate,
            (1.0 - sigma) * cd_att + sigma * cd_plate,
        )
    }

    /// The blend `σ`: 0 in attached flow, 1 deep in stall.
    fn stall_blend(&self, alpha: f64) -> f64 {
        let m = self.stall_transition;
        let a = (-m * (alpha - self.stall_angle)).exp();
        let b = (m * (alpha + self.stall_angle)).exp();
        if !a.is_finite() || !b.is_finite() {
            // Far past stall on either side (e^M|α| overflows): the flat plate alone.
            return 1.0;
        }
        (1.0 + a + b) / ((1.0 + a) * (1.0 + b))
    }

    /// Checks the numbers a user gave.
    pub fn check(&self) -> Result<(), String> {
        let finite = [
            ("lift_slope", self.lift_slope),
            ("zero_lift_angle", self.zero_lift_angle),
            ("cd_min", self.cd_min),
            ("cl_at_cd_min", self.cl_at_cd_min),
            ("drag_k", self.drag_k),
            ("stall_angle", self.stall_angle),
            ("stall_transition", self.stall_transition),
            ("cd_90", self.cd_90),
        ];
        if let Some((name, v)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("the airfoil's {name} is {v}, not a finite number"));
        }
        let positive = [
            ("lift_slope", self.lift_slope),
            ("stall_angle", self.stall_angle),
            ("stall_transition", self.stall_transition),
        ];
        if let Some((name, v)) = positive.iter().find(|(_, v)| *v <= 0.0) {
            return Err(format!("the airfoil's {name} is {v}; it must be > 0"));
        }
        let non_negative = [
            ("cd_min", self.cd_min),
            ("drag_k", self.drag_k),
            ("cd_90", self.cd_90),
        ];
        if let Some((name, v)) = non_negative.iter().find(|(_, v)| *v < 0.0) {
            return Err(format!("the airfoil's {name} is {v}; it must be >= 0"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn thin() -> Polar {
        Polar {
            lift_slope: 2.0 * std::f64::consts::PI,
            zero_lift_angle: -2f64.to_radians(),
            cd_min: 0.01,
            cl_at_cd_min: 0.2,
            drag_k: 0.02,
            stall_angle: 15f64.to_radians(),
            stall_transition: 50.0,
            cd_90: 2.0,
        }
    }

    #[test]
    fn attached_flow_is_the_lift_line_and_the_drag_polar() {
        let p = thin();
        let alpha = 4f64.to_radians();
        let (cl, cd) = p.coefficients(alpha);
        let cl_lin = p.lift_slope * (alpha - p.zero_lift_angle);
        assert!((cl - cl_lin).abs() < 1e-4 * cl_lin, "{cl} vs {cl_lin}");
        let cd_att = 0.01 + 0.02 * (cl_lin - 0.2f64).powi(2);
        assert!((cd - cd_att).abs() < 1e-4, "{cd} vs {cd_att}");
    }

    #[test]
    fn deep_stall_is_a_flat_plate() {
        let p = thin();
        let (cl, cd) = p.coefficients(90f64.to_radians());
        assert!(cl.abs() < 1e-12 && (cd - 2.0).abs() < 1e-12, "{cl} {cd}");
        let a = (-60f64).to_radians();
        let (cl, cd) = p.coefficients(a);
        assert!((cl - (-2.0 * a.sin().powi(2) * a.cos())).abs() < 1e-9);
        assert!((cd - 2.0 * a.sin().powi(2)).abs() < 1e-9);
        assert!(p.coefficients(1e3).0.is_finite());
    }

    #[test]
    fn bad_numbers_are_refused_by_name() {
        let p = Polar {
            cd_min: -0.1,
            ..thin()
        };
        assert!(p.check().unwrap_err().contains("cd_min"));
        let p = Polar {
            lift_slope: f64::NAN,
            ..thin()
        };
        assert!(p.check().unwrap_err().contains("lift_slope"));
    }
}
