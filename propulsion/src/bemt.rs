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
//! `R(φ)` is solved in φ ∈ (0, φ_D) for its largest root (sampled down from π/2, then
//! Brent's method to 1e-12 rad: a heavily loaded section may also balance stalled at a
//! smaller angle, and the attached balance is the one taken), where φ_D is the first
//! angle with `cos φ (1 + k') = 0` (beyond it the air would cross the disk from behind,
//! not the working state; `R` counts as positive there): near φ = 0 the blade term
//! dominates and `R < 0` whenever the section lifts at its pitch angle; towards φ_D,
//! `R > 0` in hover, climb and moderate descent: a bracket exists and no iteration can
//! fail to converge; descent fast enough to leave it (the vortex ring and windmill
//! states, where momentum theory no longer holds) is reported as an error. Hover (`V = 0`)
//! needs no special case: `R = sin φ (1 − k)`.
//!
//! Thrust and torque are the midpoint sums over equal annuli from hub to tip.

use crate::propeller::Propeller;
use crate::roots::{brent, largest_root, nearest_root};

/// Where the propeller runs: rotor speed `omega` (rad/s, ≥ 0), axial air speed
/// `axial_speed` (m/s; the climb speed, air coming from ahead of the disk), the air
/// density `rho` (kg/m³) and the edgewise air speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    pub omega: f64,
    pub axial_speed: f64,
    pub rho: f64,
    /// Air speed in the rotor plane (m/s, ≥ 0): forward flight, wind.
    pub edgewise_speed: f64,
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

/// Where the residual is sampled, from the top down, before its largest root is
/// bracketed: where a section balances at more than one inflow angle (an attached and a
/// stalled balance; they meet and vanish at a fold), the largest angle is taken, the
/// attached balance. One degree apart up to 40°, where the balances of a propeller lie,
/// five beyond; just short of π/2, where tan φ is infinite.
static PHI_SAMPLES: std::sync::LazyLock<Vec<f64>> = std::sync::LazyLock::new(|| {
    let mut v: Vec<f64> = (0..=10)
        .map(|k| (90.0 - 5.0 * k as f64).to_radians())
        .collect();
    v[0] -= 1e-6;
    v.extend((1..40).rev().map(|k| f64::from(k).to_radians()));
    v.push(1e-9);
    v
});

/// Below φ = 0 (edgewise flow only), one degree apart down to −60°.
static NEGATIVE_PHI_SAMPLES: std::sync::LazyLock<Vec<f64>> = std::sync::LazyLock::new(|| {
    std::iter::once(1e-9)
        .chain((1..=60).map(|k| -f64::from(k).to_radians()))
        .collect()
});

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
            if c * (1.0 + kp) <= 0.0 {
                // Past φ_D the air would cross the disk from behind: not the working state
                // (the same cut as the edgewise solve's, so both find the same root).
                return 1.0;
            }
            s * (1.0 - k) - ratio * c * (1.0 + kp)
        };
        let phi = largest_root(residual, &PHI_SAMPLES, TOLERANCE, 1e-9).ok_or_else(|| {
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

    /// The section at radius `r` with an edgewise air speed `V_e` as well. Two changes to
    /// the axial balance, after Glauert: the mass flow through the annulus is carried by the
    /// resultant speed `U_m = √(V_e² + U_a²)` instead of `U_a`, and the blade meets the
    /// azimuth-mean dynamic pressure of `Ωr + V_e sin ψ`, i.e. the in-plane speed
    /// `U_t0 = √(Ω²r² + V_e²/2)` (the loads' variation around the disk, and the H-force and
    /// flapping it causes, are left to the plant's rotor-drag and flapping terms). At an
    /// inflow angle φ the swirl balance gives the tangential speed `U_t` (one root of a
    /// monotone scalar equation), and the axial balance is the residual:
    ///
    /// ```text
    /// U_a = U_t tan φ,  W = U_t/cos φ,  U_m = √(V_e² + U_a²)
    /// U_t + σ' c_t W²/(4 F U_m) = U_t0                 (angular momentum: w = U_t0 − U_t)
    /// R(φ) = U_a − V − σ' c_n W²/(4 F U_m) = 0          (axial momentum: u = U_a − V)
    /// ```
    ///
    /// With edgewise flow the mass flow no longer vanishes at φ = 0, so φ may be negative:
    /// in descent the air may cross the disk upwards while `V_e` carries the mass flow
    /// (Glauert's balance holds there; without edgewise flow it is the vortex ring, and
    /// [`Propeller::element`] refuses it). The root taken is the one nearest the axial
    /// solution at the same radius: where a section near stall balances both attached and
    /// stalled, the branch the axial solve took is followed as `V_e` grows. At `V_e → 0`
    /// the equations are [`Propeller::element`]'s (tested: the loads are continuous there).
    pub fn element_edgewise(&self, r: f64, at: &Conditions) -> Result<Element, String> {
        use std::f64::consts::PI;
        let (chord, pitch) = self.section(r);
        let b = f64::from(self.blades);
        let (v, ve) = (at.axial_speed, at.edgewise_speed);
        let u_t0 = (at.omega * at.omega * r * r + 0.5 * ve * ve).sqrt();
        let solidity = b * chord / (2.0 * PI * r);
        // Everything at inflow angle φ; `None` where the swirl balance has no root.
        let terms = |phi: f64| {
            let (s, c) = phi.sin_cos();
            let alpha = pitch - phi;
            let (cl, cd) = self.polar.coefficients(alpha);
            let cn = cl * c - cd * s;
            let ct = cl * s + cd * c;
            let f = b / 2.0 * (self.radius - r) / (r * s.abs().max(1e-300));
            let tip = (2.0 / PI * (-f).exp().clamp(0.0, 1.0).acos()).max(1e-12);
            let t = s / c;
            let swirl = |u_t: f64| {
                let u_m = (ve * ve + u_t * u_t * t * t).sqrt();
                u_t + solidity * ct * u_t * u_t / (4.0 * tip * c * c * u_m) - u_t0
            };
            let u_t = brent(swirl, 1e-9 * u_t0, 4.0 * u_t0, 1e-13 * u_t0)?;
            Some((s, c, alpha, cl, cd, cn, tip, u_t, u_t * t))
        };
        let residual = |phi: f64| match terms(phi) {
            Some((_, c, _, _, _, cn, tip, u_t, u_a)) => {
                let u_m = (ve * ve + u_a * u_a).sqrt();
                let w2 = u_t * u_t / (c * c);
                (u_a - v - solidity * cn * w2 / (4.0 * tip * u_m)) / u_t0
            }
            None => f64::NAN,
        };
        // The balance nearest the axial one at this radius (followed continuously as V_e
        // grows from 0; where a section near stall also balances stalled, the branch the
        // axial solve took is kept); without an axial balance (the vortex ring), the
        // largest root, from above φ = 0 and then below it.
        let axial = self.element(
            r,
            &Conditions {
                edgewise_speed: 0.0,
                ..*at
            },
        );
        let phi = match axial {
            Ok(a) => nearest_root(
                residual,
                a.phi,
                0.25f64.to_radians(),
                (-PI / 3.0, std::f64::consts::FRAC_PI_2 - 1e-6),
                TOLERANCE,
                1e-9,
            ),
            Err(_) => largest_root(residual, &PHI_SAMPLES, TOLERANCE, 1e-9)
                .or_else(|| largest_root(residual, &NEGATIVE_PHI_SAMPLES, TOLERANCE, 1e-9)),
        };
        let phi = phi.ok_or_else(|| {
            format!(
                "no momentum solution at r = {r:.4} m for axial {v} m/s and edgewise {ve} \
                     m/s at {} rad/s",
                at.omega
            )
        })?;
        let (s, c, alpha, cl, cd, cn, tip, u_t, u_a) =
            terms(phi).ok_or_else(|| format!("no swirl balance at r = {r:.4} m"))?;
        let q = 0.5 * at.rho * (u_a * u_a + u_t * u_t) * b * chord;
        Ok(Element {
            r,
            phi,
            alpha,
            cl,
            cd,
            tip_loss: tip,
            induced: u_a - v,
            swirl: u_t0 - u_t,
            thrust_per_length: q * cn,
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
        if at.edgewise_speed.is_nan() || at.edgewise_speed < 0.0 {
            return Err(format!(
                "the edgewise air speed is {} m/s; it is a magnitude (>= 0)",
                at.edgewise_speed
            ));
        }
        let dr = (self.radius - self.hub_radius) / annuli as f64;
        let mut loads = Loads::default();
        for k in 0..annuli {
            let r = self.hub_radius + (k as f64 + 0.5) * dr;
            let e = if at.edgewise_speed > 0.0 {
                self.element_edgewise(r, at)?
            } else {
                self.element(r, at)?
            };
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
            edgewise_speed: 0.0,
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
            edgewise_speed: 0.0,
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
                edgewise_speed: 0.0,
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
            edgewise_speed: 0.0,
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
                edgewise_speed: 0.0,
            })
            .unwrap();
        let climb = p
            .loads(&Conditions {
                omega: 800.0,
                axial_speed: 5.0,
                rho: 1.2,
                edgewise_speed: 0.0,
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
                    edgewise_speed: 0.0,
                },
                640,
            )
            .unwrap();
        assert!((hover.thrust - fine.thrust).abs() < 0.01 * fine.thrust);
    }

    #[test]
    fn edgewise_sections_reduce_to_the_axial_ones_and_gain_thrust_in_forward_flight() {
        let p = blade(0.015, 0.02, 20);
        for v in [0.0, 3.0, -0.5] {
            let at = Conditions {
                omega: 1000.0,
                axial_speed: v,
                rho: 1.2,
                edgewise_speed: 0.0,
            };
            for r in [0.02, 0.05, 0.09] {
                let a = p.element(r, &at).unwrap();
                let e = p.element_edgewise(r, &at).unwrap();
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(1e-3);
                assert!(
                    close(a.thrust_per_length, e.thrust_per_length),
                    "{v} {r}: {a:?} {e:?}"
                );
                assert!(close(a.torque_per_length, e.torque_per_length), "{v} {r}");
                assert!(
                    close(a.induced, e.induced) && close(a.swirl, e.swirl),
                    "{v} {r}"
                );
            }
        }
        // Translational lift: edgewise flow carries more air through the disk, which
        // lowers the induced velocity and raises the thrust at the same speed.
        let at = |ve: f64| Conditions {
            omega: 1000.0,
            axial_speed: 0.0,
            rho: 1.2,
            edgewise_speed: ve,
        };
        let (t0, t5) = (p.loads(&at(0.0)).unwrap(), p.loads(&at(5.0)).unwrap());
        assert!(t5.thrust > 1.02 * t0.thrust, "{t0:?} {t5:?}");
        let e = p.element_edgewise(0.05, &at(5.0)).unwrap();
        assert!(e.induced < p.element(0.05, &at(0.0)).unwrap().induced);
        // Continuous at V_e → 0.
        let t = p.loads(&at(1e-6)).unwrap();
        assert!(
            (t.thrust - t0.thrust).abs() < 1e-6 * t0.thrust,
            "{t:?} {t0:?}"
        );
    }

    #[test]
    fn bad_conditions_are_refused() {
        let p = blade(0.015, 0.02, 20);
        let e = p.loads(&Conditions {
            omega: -1.0,
            axial_speed: 0.0,
            rho: 1.2,
            edgewise_speed: 0.0,
        });
        assert!(e.unwrap_err().contains(">= 0"));
        let e = p.loads(&Conditions {
            omega: 100.0,
            axial_speed: -200.0,
            rho: 1.2,
            edgewise_speed: 0.0,
        });
        let e = e.unwrap_err();
        assert!(e.contains("vortex ring"), "{e}");
        assert_eq!(
            p.loads(&Conditions {
                omega: 0.0,
                axial_speed: 1.0,
                rho: 1.2,
                edgewise_speed: 0.0
            })
            .unwrap(),
            Loads::default()
        );
    }
}
