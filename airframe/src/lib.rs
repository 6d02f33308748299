//! The quadrotor airframe as the seed paper defines it: Table 1, the rotor numbering,
//! the rotor force map `u = f(omega²)` and its exact inverse (docs/conventions.md), and the ZYX
//! Euler-angle rotation. Shared by the plant and the controller so both use one map.

use nalgebra::{Matrix3, RealField, Vector3};
use serde::{Deserialize, Serialize};

/// Vehicle constants (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Airframe {
    /// Mass (kg).
    pub m: f64,
    /// Principal moments of inertia (kg·m²).
    pub jx: f64,
    pub jy: f64,
    pub jz: f64,
    /// Thrust coefficient: F = kb·ω² (N/(rad/s)²).
    pub kb: f64,
    /// Drag-torque coefficient: T = kd·ω² (N·m/(rad/s)²).
    pub kd: f64,
    /// Moment arm about each body axis (m).
    pub l: f64,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
}

/// The seed's Table 1.
pub const TABLE1: Airframe = Airframe {
    m: 1.2,
    jx: 0.023,
    jy: 0.023,
    jz: 0.046,
    kb: 1.5e-5,
    kd: 2.5e-7,
    l: 0.25,
    g: 9.81,
};

/// Spin direction of each rotor about +z_b: rotors 1 and 2 turn counter-clockwise seen
/// from above (+1), rotors 3 and 4 clockwise (−1).
pub const SPIN: [f64; 4] = [1.0, 1.0, -1.0, -1.0];

/// Rotor hub positions in the body frame (z = 0) that the seed's moment equations
/// imply with `M = Σ r_i × F_i`: 1 (−l, −l), 2 (+l, +l), 3 (−l, +l), 4 (+l, −l).
/// (The seed's text calls rotors 1 and 3 "forward"; its equations put them at −x.)
pub fn hub_positions(l: f64) -> [Vector3<f64>; 4] {
    [
        Vector3::new(-l, -l, 0.0),
        Vector3::new(l, l, 0.0),
        Vector3::new(-l, l, 0.0),
        Vector3::new(l, -l, 0.0),
    ]
}

impl Airframe {
    /// The hover speed of every rotor: `sqrt(m·g / (4·kb))`.
    pub fn hover_speed(&self) -> f64 {
        (self.m * self.g / (4.0 * self.kb)).sqrt()
    }

    /// The virtual inputs `[u1, u2, u3, u4]` (total thrust; roll, pitch, yaw moments)
    /// produced by squared rotor speeds `w2`.
    /// Generic over the scalar so that dual numbers can run it (exact derivatives); with
    /// `f64` it is the same arithmetic.
    pub fn forward_map<T: RealField + Copy>(&self, w2: [T; 4]) -> [T; 4] {
        let [a, b, c, d] = w2;
        let (kb, kd, l): (T, T, T) = (real(self.kb), real(self.kd), real(self.l));
        [
            kb * (a + b + c + d),
            l * kb * (b + c - a - d),
            l * kb * (a + c - b - d),
            kd * (c + d - a - b),
        ]
    }

    /// Squared rotor speeds that produce `[u1, u2, u3, u4]`: the exact inverse of
    /// [`Airframe::forward_map`] (the seed's printed matrix is not: erratum 2 in docs/conventions.md).
    /// The result may be negative where the request is infeasible; the caller clamps.
    pub fn inverse_map<T: RealField + Copy>(&self, u: [T; 4]) -> [T; 4] {
        let (kb, kd, l): (T, T, T) = (real(self.kb), real(self.kd), real(self.l));
        let four: T = real(4.0);
        let t = u[0] / kb;
        let roll = u[1] / (l * kb);
        let pitch = u[2] / (l * kb);
        let yaw = u[3] / kd;
        [
            (t - roll + pitch - yaw) / four,
            (t + roll - pitch - yaw) / four,
            (t + roll + pitch + yaw) / four,
            (t - roll - pitch + yaw) / four,
        ]
    }
}

/// Body-to-inertial rotation `R = Rz(psi)·Ry(theta)·Rx(phi)`, written as the seed prints it.
pub fn rotation_zyx<T: RealField + Copy>(phi: T, theta: T, psi: T) -> Matrix3<T> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Matrix3::new(
        ct * cp,
        st * cp * sf - sp * cf,
        st * cp * cf + sp * sf,
        ct * sp,
        st * sp * sf + cp * cf,
        st * sp * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// ZYX Euler angles `(phi, theta, psi)` of a rotation matrix, phi and psi in (−π, π],
/// theta in [−π/2, π/2].
pub fn euler_zyx<T: RealField + Copy>(r: &Matrix3<T>) -> (T, T, T) {
    let phi = wrap_angle(r[(2, 1)].atan2(r[(2, 2)]));
    let theta = (-r[(2, 0)]).clamp(-T::one(), T::one()).asin();
    let psi = wrap_angle(r[(1, 0)].atan2(r[(0, 0)]));
    (phi, theta, psi)
}

/// `a` wrapped into (−π, π]; values already inside are returned unchanged (bit for bit).
pub fn wrap_angle<T: RealField + Copy>(a: T) -> T {
    let (pi, tau): (T, T) = (real(std::f64::consts::PI), real(std::f64::consts::TAU));
    if a > -pi && a <= pi {
        return a;
    }
    let w = a - tau * ((a + pi) / tau).floor();
    if w <= -pi { w + tau } else { w }
}

/// `x` as the scalar `T` (exact for `f64`).
#[inline]
pub fn real<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// The ZYX angles of the same attitude as `(phi, theta, psi)`, with phi and psi in
/// (−π, π] and theta in [−π/2, π/2]: past ±90° of pitch, `(φ + π, π − θ, ψ + π)`
/// describes the same rotation.
pub fn canonical_euler<T: RealField + Copy>(phi: T, theta: T, psi: T) -> (T, T, T) {
    let (pi, half_pi): (T, T) = (
        real(std::f64::consts::PI),
        real(std::f64::consts::FRAC_PI_2),
    );
    let t = wrap_angle(theta);
    let (phi, theta, psi) = if t > half_pi {
        (phi + pi, pi - t, psi + pi)
    } else if t < -half_pi {
        (phi + pi, -pi - t, psi + pi)
    } else {
        (phi, t, psi)
    };
    (wrap_angle(phi), theta, wrap_angle(psi))
}

/// A yaw angle that is continuous across ±π: the wrapped yaw plus whole turns.
///
/// A turn is counted when the wrapped yaw jumps by more than 1.5π between updates (it
/// crossed ±π) while the pitch is within ±45°, where the heading is well defined. Not
/// counted: a jump of π, the flip of the ZYX angles when the pitch passes ±90° (a second
/// flip undoes it), and the swing of the heading through ±π while the nose points more
/// than 45° up or down. So after a loop in pitch the yaw returns to its start, and a spin
/// about the vertical counts its turns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuousYaw {
    wrapped: f64,
    turns: f64,
}

impl ContinuousYaw {
    /// Starts at `psi` (any value: its turns are kept).
    pub fn new(psi: f64) -> Self {
        let wrapped = wrap_angle(psi);
        ContinuousYaw {
            wrapped,
            turns: ((psi - wrapped) / std::f64::consts::TAU).round(),
        }
    }

    /// Follows the wrapped yaw `psi` (in (−π, π]) and pitch `theta` of the attitude.
    pub fn update(&mut self, psi: f64, theta: f64) {
        use std::f64::consts::{FRAC_PI_4, PI};
        let jump = psi - self.wrapped;
        if theta.abs() <= FRAC_PI_4 {
            if jump > 1.5 * PI {
                self.turns -= 1.0;
            } else if jump < -1.5 * PI {
                self.turns += 1.0;
            }
        }
        self.wrapped = psi;
    }

    pub fn value(&self) -> f64 {
        if self.turns == 0.0 {
            self.wrapped
        } else {
            self.wrapped + std::f64::consts::TAU * self.turns
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// `M = Σ r_i × F_i` over the hub positions reproduces u2 and u3 of the seed's map,
    /// and the drag reactions (opposite to each rotor's spin) reproduce u4.
    #[test]
    fn rotor_map_matches_hub_geometry() {
        let a = TABLE1;
        let w2 = [1.0e5, 2.0e5, 3.5e5, 0.7e5];
        let u = a.forward_map(w2);
        let mut moment = Vector3::zeros();
        for (i, r) in hub_positions(a.l).iter().enumerate() {
            let thrust = Vector3::new(0.0, 0.0, a.kb * w2[i]);
            moment += r.cross(&thrust);
            moment.z -= SPIN[i] * a.kd * w2[i];
        }
        assert!(
            (moment.x - u[1]).abs() < 1e-12,
            "roll {} vs {}",
            moment.x,
            u[1]
        );
        assert!(
            (moment.y - u[2]).abs() < 1e-12,
            "pitch {} vs {}",
            moment.y,
            u[2]
        );
        assert!(
            (moment.z - u[3]).abs() < 1e-12,
            "yaw {} vs {}",
            moment.z,
            u[3]
        );
        assert!((u[0] - a.kb * w2.iter().sum::<f64>()).abs() < 1e-12);
    }

    #[test]
    fn inverse_map_is_exact_inverse() {
        let a = TABLE1;
        for w2 in [
            [1.0e5f64, 2.0e5, 3.5e5, 0.7e5],
            [196200.0; 4],
            [0.0, 1.0, 2.0, 3.0],
        ] {
            let back = a.inverse_map(a.forward_map(w2));
            for i in 0..4 {
                assert!(
                    (back[i] - w2[i]).abs() < 1e-6 * (1.0 + w2[i]),
                    "{back:?} vs {w2:?}"
                );
            }
        }
        let u = [14.0f64, 0.3, -0.2, 0.01];
        let again = a.forward_map(a.inverse_map(u));
        for i in 0..4 {
            assert!((again[i] - u[i]).abs() < 1e-12, "{again:?} vs {u:?}");
        }
    }

    #[test]
    fn seed_rotation_matrix_is_zyx_composition() {
        let (phi, theta, psi): (f64, f64, f64) = (0.3, -0.7, 2.5);
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        let diff = (rotation_zyx(phi, theta, psi) - q.to_rotation_matrix().into_inner()).norm();
        assert!(diff < 1e-14, "{diff}");
        let (a, b, c) = euler_zyx(&rotation_zyx(phi, theta, psi));
        assert!((a - phi).abs() < 1e-14 && (b - theta).abs() < 1e-14 && (c - psi).abs() < 1e-14);
    }

    #[test]
    fn hover_speed_balances_weight() {
        let a = TABLE1;
        let w = a.hover_speed();
        assert!((a.forward_map([w * w; 4])[0] - a.m * a.g).abs() < 1e-12);
        assert!((w - 442.944).abs() < 1e-3);
    }

    #[test]
    fn wrapping_keeps_values_inside_and_maps_minus_pi_to_pi() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(0.3), 0.3);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(3.0 * PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn canonical_angles_describe_the_same_rotation() {
        for (phi, theta, psi) in [
            (0.3, 2.0, 0.5),
            (-0.2, -1.9, 3.0),
            (4.0, 14.5, -7.0),
            (-3.0, 0.4, 1.0),
        ] {
            let (a, b, c) = canonical_euler(phi, theta, psi);
            assert!(a > -std::f64::consts::PI && a <= std::f64::consts::PI);
            assert!(b.abs() <= std::f64::consts::FRAC_PI_2);
            assert!(c > -std::f64::consts::PI && c <= std::f64::consts::PI);
            let diff = (rotation_zyx(phi, theta, psi) - rotation_zyx(a, b, c)).norm();
            assert!(diff < 1e-12, "{phi} {theta} {psi}: {diff}");
        }
        assert_eq!(canonical_euler(0.1, 0.2, 0.3), (0.1, 0.2, 0.3));
    }

    #[test]
    fn yaw_counts_turns_but_not_gimbal_flips() {
        use std::f64::consts::PI;
        let mut yaw = ContinuousYaw::new(4.0);
        assert!((yaw.value() - 4.0).abs() < 1e-12);
        let mut yaw2 = ContinuousYaw::new(PI - 0.01);
        yaw2.update(-PI + 0.01, 0.2); // across +-pi: one more turn
        assert!((yaw2.value() - (PI + 0.01)).abs() < 1e-12);
        yaw2.update(PI - 0.01, 1.3); // back across, but nearly vertical: not counted
        assert!((yaw2.value() - (3.0 * PI - 0.01)).abs() < 1e-12);
        yaw.update(wrap_angle(4.0 + PI), 1.5); // a flip of pi: no turn
        yaw.update(wrap_angle(4.0), 1.5); // and back
        assert!((yaw.value() - 4.0).abs() < 1e-12);
    }
}
