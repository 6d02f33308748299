//! Blade-element momentum theory for a propeller in axial flight, with wake swirl and
//! Prandtl's tip loss, solved in the inflow angle as S. A. Ning does ("A simple solution
//! method for the blade element momentum equations with guaranteed convergence", Wind
//! Energy 17, 2014; the propeller form in his 2021 paper on BEM for design optimization).
//!
//! At radius `r`, with axial air speed `V` through the disk (the climb speed: air from
//! ahead), rotor speed `Ω`, `B` blades of chord `c` at pitch angle `β`:
//!
//! ```text
//! U_a = V + u,  U_t = Ωr − w,  tan φ = U_a/U_t,  α = β − φ,  W² = U_a² + U_t²
//! c_n = c_l cos φ − c_d sin φ        (along the thrust)
//! c_t = c_l sin φ + c_d cos φ        (against the rotation)
//! σ' = B c/(2π r),  F = (2/π) acos(exp(−B (R − r)/(2 r sin φ)))
//! k  = σ' c_n/(4 F sin²φ),  k' = σ' c_t/(4 F sin φ cos φ)
//! U_a (1 − k) = V,  U_t (1 + k') = Ωr            (axial and angular momentum)
//! R(φ) = sin φ (1 − k) − (V/Ωr) cos φ (1 + k') = 0
//! dT/dr = ½ ρ W² B c c_n,  dQ/dr = ½ ρ W² B c c_t r
//! ```
//!
//! `R(φ)` is solved in φ ∈ (0, π/2] by Brent's method to 1e-12 rad: near φ = 0 the blade
//! term dominates and `R < 0` whenever the section lifts at its pitch angle; at φ = π/2,
//! `R > 0` in hover, climb and moderate descent. There is one bracket and no iteration
//! that can fail to converge; descent fast enough to leave it (the vortex ring and windmill
//! states, where momentum theory no longer holds) is reported as an error. Hover (`V = 0`)
//! needs no special case: `R = sin φ (1 − k)`.
//!
//! Thrust and torque are the midpoint sums over equal annuli from hub to tip.

use crate::propeller::Propeller;
use crate::roots::brent;

/// Where the propeller runs: rotor speed `omega` (rad/s, ≥ 0), axial air speed
/// `axial_speed` (m/s; the climb speed, air coming from ahead of the disk) and the air
/// density `rho` (kg/m³).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    pub omega: f64,
    pub axial_speed: f64,
    pub rho: f64,
}

/// The solved flow and loads of one blade section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    pub r: f64,
    /// Inflow angle φ and angle of attack α (rad).
    pub phi: f64,
    pub alpha: f64,
    pub cl: f64,
    pub cd: f64,
    /// Prandtl's tip-loss factor `F`.
    pub tip_loss: f64,
    /// Axial induced velocity `u` and swirl `w` at the disk (m/s).
    pub induced: f64,
    pub swirl: f64,
    /// Thrust and torque of all blades per metre of span (N/m, N·m/m).
    pub thrust_per_length: f64,
    pub torque_per_length: f64,
}

/// A propeller's thrust (N, along its axis), torque (N·m, against the rotation) and shaft
/// power (W).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    pub thrust: f64,
    pub torque: f64,
    pub power: f64,
}

/// Tolerance of the inflow angle (rad).
pub const TOLERANCE: f64 = 1e-12;

/// Annuli of the sums by default.
pub const ANNULI: usize = 40;

impl Propeller {
    /// The solved section at radius `r` (hub < r < tip).
    pub fn element(&self, r: f64, at: &Conditions) -> Result<Element, String> {
        let (chord, pitch) = self.section(r);
        let b = f64::from(self.blades);
        let omega_r = at.omega * r;
        let solidity = b * chord / (2.0 * std::f64::consts::PI * r);
        let ratio = at.axial_speed / omega_r;
        let terms = |phi: f64| {
            let (s, c) = phi.sin_cos();
            let alpha = pitch - phi;
            let (cl, cd) = self.polar.coefficients(alpha);
            let cn = cl * c - cd * s;
            let ct = cl * s + cd * c;
            let f = b / 2.0 * (self.radius - r) / (r * s.abs());
            let tip = 2.0 / std::f64::consts::PI * (-f).exp().clamp(0.0, 1.0).acos();
            let k = solidity * cn / (4.0 * tip * s * s);
            let kp = solidity * ct / (4.0 * tip * s * c);
            (s, c, alpha, cl, cd, tip, k, kp)
        };
        let residual = |phi: f64| {
            let (s, c, .., k, kp) = terms(phi);
            s * (1.0 - k) - ratio * c * (1.0 + kp)
        };
        let phi =
            brent(residual, 1e-9, std::f64::consts::FRAC_PI_2, TOLERANCE).ok_or_else(|| {
                format!(
                    "no momentum solution at r = {r:.4} m for an axial speed of {} m/s at {} rad/s \
                 (descending this fast, the rotor is in the vortex ring or windmill state, \
                 where momentum theory does not hold)",
                    at.axial_speed, at.omega
                )
            })?;
        let (s, c, alpha, cl, cd, tip, _, kp) = terms(phi);
        let u_t = omega_r / (1.0 + kp);
        let u_a = u_t * s / c;
        let w2 = u_a * u_a + u_t * u_t;
        let q = 0.5 * at.rho * w2 * b * chord;
        Ok(Element {
            r,
            phi,
            alpha,
            cl,
            cd,
            tip_loss: tip,
            induced: u_a - at.axial_speed,
            swirl: omega_r - u_t,
            thrust_per_length: q * (cl * c - cd * s),
            torque_per_length: q * (cl * s + cd * c) * r,
        })
    }

    /// Thrust, torque and power summed over `annuli` equal annuli.
    pub fn loads_in(&self, at: &Conditions, annuli: usize) -> Result<Loads, String> {
        if !(at.omega.is_finite() && at.axial_speed.is_finite() && at.rho.is_finite()) {
            return Err(format!("non-finite propeller conditions {at:?}"));
        }
        if at.omega < 0.0 {
            return Err(format!(
                "the rotor speed is {} rad/s; a propeller turns forward (>= 0)",
                at.omega
            ));
        }
        if at.omega == 0.0 {
            // A stopped propeller: no load in this model (its drag as a bluff body is not).
            return Ok(Loads::default());
        }
        let dr = (self.radius - self.hub_radius) / annuli as f64;
        let mut loads = Loads::default();
        for k in 0..annuli {
            let e = self.element(self.hub_radius + (k as f64 + 0.5) * dr, at)?;
            loads.thrust += e.thrust_per_length * dr;
            loads.torque += e.torque_per_length * dr;
        }
        loads.power = loads.torque * at.omega;
        Ok(loads)
    }

    /// [`Propeller::loads_in`] over [`ANNULI`] annuli.
    pub fn loads(&self, at: &Conditions) -> Result<Loads, String> {
        self.loads_in(at, ANNULI)
    }

    /// Thrust and power coefficients `C_T = T/(ρ n² D⁴)`, `C_P = P/(ρ n³ D⁵)` at advance
    /// ratio `J = V/(n D)` (n in revolutions per second), as propeller tables give them.
    pub fn coefficients(
        &self,
        rpm: f64,
        advance_ratio: f64,
        rho: f64,
    ) -> Result<(f64, f64), String> {
        self.coefficients_in(rpm, advance_ratio, rho, ANNULI)
    }

    /// [`Propeller::coefficients`] summed over `annuli` annuli.
    pub fn coefficients_in(
        &self,
        rpm: f64,
        advance_ratio: f64,
        rho: f64,
        annuli: usize,
    ) -> Result<(f64, f64), String> {
        let n = rpm / 60.0;
        let d = self.diameter();
        let at = Conditions {
            omega: 2.0 * std::f64::consts::PI * n,
            axial_speed: advance_ratio * n * d,
            rho,
        };
        let l = self.loads_in(&at, annuli)?;
        Ok((
            l.thrust / (rho * n * n * d.powi(4)),
            l.power / (rho * n.powi(3) * d.powi(5)),
        ))
    }

    /// The `kb`, `kd` of `F = kb ω²`, `Q = kd ω²` this propeller has in hover at `omega`.
    pub fn hover_coefficients(&self, omega: f64, rho: f64) -> Result<(f64, f64), String> {
        self.hover_coefficients_in(omega, rho, ANNULI)
    }

    /// [`Propeller::hover_coefficients`] summed over `annuli` annuli.
    pub fn hover_coefficients_in(
        &self,
        omega: f64,
        rho: f64,
        annuli: usize,
    ) -> Result<(f64, f64), String> {
        let at = Conditions {
            omega,
            axial_speed: 0.0,
            rho,
        };
        let l = self.loads_in(&at, annuli)?;
        Ok((l.thrust / (omega * omega), l.torque / (omega * omega)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airfoil::Polar;
    use crate::propeller::Station;

    /// A blade of constant chord and an ideal twist `tan β = p/(2π r)`, thin-airfoil lift.
    fn blade(chord: f64, pitch_per_radian: f64, n: usize) -> Propeller {
        let radius = 0.1;
        Propeller {
            name: "test".into(),
            source: "made up".into(),
            blades: 2,
            radius,
            hub_radius: 0.01,
            stations: (0..=n)
                .map(|k| {
                    let r = 0.01 + 0.09 * k as f64 / n as f64;
                    Station {
                        r,
                        chord,
                        pitch: (pitch_per_radian / r).atan(),
                    }
                })
                .collect(),
            polar: Polar {
                lift_slope: 2.0 * std::f64::consts::PI,
                zero_lift_angle: 0.0,
                cd_min: 0.0,
                cl_at_cd_min: 0.0,
                drag_k: 0.0,
                stall_angle: 0.5,
                stall_transition: 50.0,
                cd_90: 2.0,
            },
        }
    }

    #[test]
    fn each_section_satisfies_both_momentum_balances() {
        let p = blade(0.015, 0.02, 20);
        for v in [0.0, 3.0, 10.0, -0.5] {
            let at = Conditions {
                omega: 1000.0,
                axial_speed: v,
                rho: 1.2,
            };
            for r in [0.02, 0.05, 0.09, 0.0995] {
                let e = p.element(r, &at).unwrap();
                let u_a = v + e.induced;
                // Momentum per unit span: dT/dr = 4π r ρ F U_a u, dQ/dr = 4π r² ρ F U_a w.
                let dt = 4.0 * std::f64::consts::PI * r * 1.2 * e.tip_loss * u_a * e.induced;
                let dq = 4.0 * std::f64::consts::PI * r * r * 1.2 * e.tip_loss * u_a * e.swirl;
                assert!(
                    (dt - e.thrust_per_length).abs() < 1e-9 * e.thrust_per_length.abs().max(1e-3),
                    "{v} {r}: {dt} vs {}",
                    e.thrust_per_length
                );
                assert!(
                    (dq - e.torque_per_length).abs() < 1e-9 * e.torque_per_length.abs().max(1e-6),
                    "{v} {r}: {dq} vs {}",
                    e.torque_per_length
                );
            }
        }
    }

    /// Without drag and tip loss far from the tip, a lightly loaded hovering section obeys
    /// the classical closed form of blade-element momentum theory (W. Johnson,
    /// *Helicopter Theory*, 1980, §2.7): λ = (σa/16)(√(1 + 32 θ r/(σ a R)) − 1) r-normalized.
    #[test]
    fn a_hovering_section_has_the_closed_form_inflow() {
        let p = Propeller {
            blades: 2,
            ..blade(0.004, 0.004, 40)
        };
        let omega = 1000.0;
        let at = Conditions {
            omega,
            axial_speed: 0.0,
            rho: 1.2,
        };
        let r = 0.03;
        let e = p.element(r, &at).unwrap();
        let (chord, theta) = p.section(r);
        let sigma = 2.0 * chord / (std::f64::consts::PI * p.radius);
        let a = 2.0 * std::f64::consts::PI;
        let x = r / p.radius;
        let lambda = sigma * a / 16.0 * ((1.0 + 32.0 * theta * x / (sigma * a)).sqrt() - 1.0);
        let closed = lambda * omega * p.radius / e.tip_loss.max(1.0);
        // Small-angle theory: agrees to the size of the angles it drops (φ² ≈ 1e-2).
        assert!(
            (e.induced - closed).abs() < 0.03 * closed,
            "{} vs {closed}",
            e.induced
        );
    }

    #[test]
    fn hover_gives_kb_and_kd_and_loads_scale_with_the_square_of_speed() {
        let p = blade(0.015, 0.02, 20);
        let (kb, kd) = p.hover_coefficients(800.0, 1.2).unwrap();
        let (kb2, kd2) = p.hover_coefficients(1600.0, 1.2).unwrap();
        assert!(kb > 0.0 && kd > 0.0);
        // Without Reynolds-number effects the hover coefficients do not depend on speed.
        assert!((kb - kb2).abs() < 1e-9 * kb && (kd - kd2).abs() < 1e-9 * kd);
        // Climbing unloads the blades.
        let hover = p
            .loads(&Conditions {
                omega: 800.0,
                axial_speed: 0.0,
                rho: 1.2,
            })
            .unwrap();
        let climb = p
            .loads(&Conditions {
                omega: 800.0,
                axial_speed: 5.0,
                rho: 1.2,
            })
            .unwrap();
        assert!(climb.thrust < hover.thrust);
        // More annuli converge (midpoint sums: second order).
        let fine = p
            .loads_in(
                &Conditions {
                    omega: 800.0,
                    axial_speed: 0.0,
                    rho: 1.2,
                },
                640,
            )
            .unwrap();
        assert!((hover.thrust - fine.thrust).abs() < 0.01 * fine.thrust);
    }

    #[test]
    fn bad_conditions_are_refused() {
        let p = blade(0.015, 0.02, 20);
        let e = p.loads(&Conditions {
            omega: -1.0,
            axial_speed: 0.0,
            rho: 1.2,
        });
        assert!(e.unwrap_err().contains(">= 0"));
        let e = p.loads(&Conditions {
            omega: 100.0,
            axial_speed: -200.0,
            rho: 1.2,
        });
        let e = e.unwrap_err();
        assert!(e.contains("vortex ring"), "{e}");
        assert_eq!(
            p.loads(&Conditions {
                omega: 0.0,
                axial_speed: 1.0,
                rho: 1.2
            })
            .unwrap(),
            Loads::default()
        );
    }
}
