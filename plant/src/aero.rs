//! Aerodynamic effects beyond the ideal rotor map, each off by default (coefficient 0),
//! in the formulation of RotorPy's multirotor model (S. Folk et al., "RotorPy: a
//! Python-based multirotor simulator with aerodynamics for education and research", 2023)
//! plus ground effect (I. C. Cheeseman and W. E. Bennett, 1955):
//!
//! ```text
//! v_a   = Rᵀ(v − wind)                           air-relative velocity, body frame
//! v_i   = v_a + Ω × r_i                          at rotor hub i
//! D     = −|v_a| · diag(c_Dx, c_Dy, c_Dz) · v_a   parasitic drag of the body, at the CoM
//! H_i   = −ω_i · diag(k_d, k_d, k_z) · v_i        rotor (induced) drag and inflow, at hub i
//! M_i   = −k_flap · ω_i · (v_i × e3)              blade flapping moment
//! T_i  += k_h · (v_i,x² + v_i,y²)                 translational lift, along the rotor axis
//! T_i  ·= 1/(1 − (ρ/(4 z_i))²)                    ground effect, rotor radius ρ, hub height z_i
//! ```
//!
//! The names are RotorPy's: its `k_d` is the rotor drag here (`rotor_drag`; not the seed's
//! `kd`, the rotor torque coefficient) and its `k_h` the translational lift
//! (`translational_lift`). Ground effect scales the `kb·ω²` thrust only.
//!
//! The ground-effect ratio is bounded near the ground by its value at z_i = ρ/2 (4/3):
//! the formula is fitted for heights above about half a radius and grows without bound
//! at z_i = ρ/4. Everything is returned as one body-frame force and moment added to the
//! ideal rotor map's.

use nalgebra::{Matrix3, RealField, Vector3};
use serde::{Deserialize, Serialize};

use airframe::{Airframe, hub_positions, real};

/// The aerodynamic coefficients (all 0: the ideal, seed model).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Aero {
    /// Parasitic drag coefficients of the body along its axes, `c_D` (N/(m/s)² = kg/m).
    pub body_drag: [f64; 3],
    /// Rotor drag in the rotor plane, RotorPy's `k_d` (N per rad/s per m/s).
    pub rotor_drag: f64,
    /// Rotor drag along the rotor axis (the inflow term), `k_z` (N per rad/s per m/s).
    pub rotor_drag_axial: f64,
    /// Blade flapping moment coefficient, `k_flap` (N·m per rad/s per m/s).
    pub flapping: f64,
    /// Rotor radius for ground effect (m); 0 = no ground effect.
    pub rotor_radius: f64,
    /// Translational lift, RotorPy's `k_h` (N/(m/s)² = kg/m): extra thrust of each rotor
    /// with the square of its edgewise airspeed.
    #[serde(default)]
    pub translational_lift: f64,
}

/// The air around the vehicle: the wind (inertial, m/s) and the coefficients. The wind
/// is an input, so it has the scalar type of the equations (dual numbers for exact
/// derivatives); the coefficients are parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Air<T: RealField + Copy = f64> {
    pub aero: Aero,
    pub wind: Vector3<T>,
}

/// Thrust in ground effect over thrust out of it at hub height `height` (m) for rotor
/// radius `radius`: `1/(1 − (ρ/4z)²)`, held at its value for z = ρ/2 below that; 1 without
/// a radius or above the ground by more than the formula's reach.
pub fn ground_effect_ratio<T: RealField + Copy>(radius: f64, height: T) -> T {
    if radius <= 0.0 {
        return T::one();
    }
    let z = height.max(real(radius / 2.0));
    let k = real::<T>(radius) / (real::<T>(4.0) * z);
    T::one() / (T::one() - k * k)
}

impl Aero {
    pub fn is_off(&self) -> bool {
        *self == Aero::default()
    }
}

impl<T: RealField + Copy> Air<T> {
    /// The aerodynamic force and moment (body frame) at attitude `r`, inertial velocity
    /// `v`, body rates `w`, CoM height `z`, rotor speeds `omega`; `thrust`, each rotor's
    /// thrust where it is not `kb·ω²` (what ground effect scales).
    #[allow(clippy::too_many_arguments)]
    pub fn wrench(
        &self,
        frame: &Airframe,
        r: &Matrix3<T>,
        v: &Vector3<T>,
        w: &Vector3<T>,
        z: T,
        omega: &[T; 4],
        thrust: Option<&[T; 4]>,
    ) -> (Vector3<T>, Vector3<T>) {
        let a = &self.aero;
        let e3 = Vector3::z();
        let v_a = r.transpose() * (v - self.wind);
        let [cx, cy, cz] = a.body_drag.map(real::<T>);
        let mut force = Vector3::new(cx * v_a.x, cy * v_a.y, cz * v_a.z) * -v_a.norm();
        let mut moment = Vector3::zeros();
        let drag = Matrix3::from_diagonal(&Vector3::new(
            a.rotor_drag,
            a.rotor_drag,
            a.rotor_drag_axial,
        ))
        .map(real::<T>);
        let (kb, flapping, lift): (T, T, T) =
            (real(frame.kb), real(a.flapping), real(a.translational_lift));
        for (i, (hub, &w_i)) in hub_positions(frame.l).iter().zip(omega).enumerate() {
            let hub = hub.map(real::<T>);
            let v_i = v_a + w.cross(&hub);
            let mut f_i = (drag * v_i) * -w_i;
            if a.translational_lift != 0.0 {
                f_i += e3 * (lift * (v_i.x * v_i.x + v_i.y * v_i.y));
            }
            if a.rotor_radius > 0.0 {
                let height = z + (r * hub).z;
                let ratio = ground_effect_ratio(a.rotor_radius, height);
                let rotor_thrust = match thrust {
                    Some(t) => t[i],
                    None => kb * w_i * w_i,
                };
                f_i += e3 * ((ratio - T::one()) * rotor_thrust);
            }
            force += f_i;
            moment += hub.cross(&f_i) - v_i.cross(&e3) * (flapping * w_i);
        }
        (force, moment)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn air(aero: Aero) -> Air {
        Air {
            aero,
            wind: Vector3::zeros(),
        }
    }

    #[test]
    fn off_by_default() {
        let (f, m) = air(Aero::default()).wrench(
            &airframe::TABLE1,
            &Matrix3::identity(),
            &Vector3::new(3.0, -2.0, 1.0),
            &Vector3::new(0.2, 0.1, -0.3),
            0.1,
            &[400.0; 4],
            None,
        );
        assert_eq!((f, m), (Vector3::zeros(), Vector3::zeros()));
        assert!(Aero::default().is_off());
    }

    /// Only air-relative velocity counts: flying with the wind is hovering in still air.
    #[test]
    fn wind_and_velocity_enter_as_airspeed() {
        let aero = Aero {
            body_drag: [0.1, 0.2, 0.3],
            rotor_drag: 1e-3,
            rotor_drag_axial: 5e-4,
            flapping: 1e-4,
            rotor_radius: 0.0,
            translational_lift: 3e-3,
        };
        let r = airframe::rotation_zyx(0.1, -0.2, 0.3);
        let v = Vector3::new(2.0, -1.0, 0.5);
        let still = Air { aero, wind: v }.wrench(
            &airframe::TABLE1,
            &r,
            &v,
            &Vector3::zeros(),
            5.0,
            &[450.0; 4],
            None,
        );
        assert!(still.0.norm() < 1e-15 && still.1.norm() < 1e-15);
        let moving = air(aero).wrench(
            &airframe::TABLE1,
            &r,
            &v,
            &Vector3::zeros(),
            5.0,
            &[450.0; 4],
            None,
        );
        let against = Air { aero, wind: -v }.wrench(
            &airframe::TABLE1,
            &r,
            &Vector3::zeros(),
            &Vector3::zeros(),
            5.0,
            &[450.0; 4],
            None,
        );
        assert!((moving.0 - against.0).norm() < 1e-12 && (moving.1 - against.1).norm() < 1e-12);
        // Drag opposes the airspeed.
        assert!(moving.0.dot(&(r.transpose() * v)) < 0.0);
    }

    /// Level flight along body x at speed V with equal rotor speeds ω: rotor drag is
    /// −4ωk_d·V along x, parasitic drag −c_Dx·V², and the flapping moments add to
    /// −4·k_flap·ω·(V e1 × e3) = +4 k_flap ω V e2 (pitch up).
    #[test]
    fn level_flight_has_the_closed_form_drag_and_flapping() {
        let aero = Aero {
            body_drag: [0.1, 0.0, 0.0],
            rotor_drag: 1e-3,
            rotor_drag_axial: 0.0,
            flapping: 2e-4,
            rotor_radius: 0.0,
            translational_lift: 0.0,
        };
        let (speed, w) = (3.0, 440.0);
        let (f, m) = air(aero).wrench(
            &airframe::TABLE1,
            &Matrix3::identity(),
            &Vector3::new(speed, 0.0, 0.0),
            &Vector3::zeros(),
            5.0,
            &[w; 4],
            None,
        );
        let expected = -4.0 * w * 1e-3 * speed - 0.1 * speed * speed;
        assert!(
            (f.x - expected).abs() < 1e-12 && f.y.abs() < 1e-12 && f.z.abs() < 1e-12,
            "{f}"
        );
        // The H forces act in the rotor plane at the hubs (z = 0): no moment from them.
        assert!(
            (m - Vector3::new(0.0, 4.0 * 2e-4 * w * speed, 0.0)).norm() < 1e-12,
            "{m}"
        );
    }

    /// Edgewise flight at V: each rotor gains k_h·V² of thrust, the four together 4·k_h·V²
    /// along the body z axis and no moment; an axial airspeed gives none.
    #[test]
    fn translational_lift_grows_with_the_square_of_edgewise_airspeed() {
        let aero = Aero {
            translational_lift: 3.39e-3,
            ..Default::default()
        };
        let wrench = |v: Vector3<f64>| {
            air(aero).wrench(
                &airframe::TABLE1,
                &Matrix3::identity(),
                &v,
                &Vector3::zeros(),
                5.0,
                &[440.0; 4],
                None,
            )
        };
        let (f, m) = wrench(Vector3::new(3.0, 4.0, 0.0));
        assert!(
            (f - Vector3::new(0.0, 0.0, 4.0 * 3.39e-3 * 25.0)).norm() < 1e-12,
            "{f}"
        );
        assert!(m.norm() < 1e-12, "{m}");
        let (f, _) = wrench(Vector3::new(0.0, 0.0, -3.0));
        assert_eq!(f, Vector3::zeros());
    }

    #[test]
    fn ground_effect_follows_cheeseman_bennett_and_is_bounded() {
        assert_eq!(ground_effect_ratio(0.0, 0.01), 1.0);
        let r: f64 = 0.12;
        for z in [0.1f64, 0.2, 0.5, 1.0] {
            let expected = 1.0 / (1.0 - (r / (4.0 * z)).powi(2));
            assert!((ground_effect_ratio(r, z) - expected).abs() < 1e-15);
        }
        assert!((ground_effect_ratio(r, 0.0f64) - 4.0 / 3.0).abs() < 1e-15);
        assert!((ground_effect_ratio(r, 0.01f64) - 4.0 / 3.0).abs() < 1e-15);
        // Level at height z: the extra thrust of the four rotors, no moment.
        let aero = Aero {
            rotor_radius: r,
            ..Default::default()
        };
        let w = 400.0;
        let (f, m) = air(aero).wrench(
            &airframe::TABLE1,
            &Matrix3::identity(),
            &Vector3::zeros(),
            &Vector3::zeros(),
            0.1,
            &[w; 4],
            None,
        );
        let extra = 4.0 * (ground_effect_ratio(r, 0.1) - 1.0) * airframe::TABLE1.kb * w * w;
        assert!((f.z - extra).abs() < 1e-12 && m.norm() < 1e-12);
    }
}
