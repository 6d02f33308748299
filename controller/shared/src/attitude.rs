//! Rotations as the controllers need them (ZYX Euler angles as in docs/conventions.md).

use nalgebra::{Matrix3, RealField, Vector3};

/// The body-to-inertial rotation of the measured Euler angles.
pub fn rotation(attitude: [f64; 3]) -> Matrix3<f64> {
    airframe::rotation_zyx(attitude[0], attitude[1], attitude[2])
}

/// `hat(a)·b = a × b`.
pub fn hat(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The inverse of [`hat`] on skew-symmetric matrices.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// A desired thrust vector `f` (inertial, N) tipped back to at most `max_tilt` from the
/// vertical, keeping its vertical part but at least `min_up` (N, > 0): a dive asks for
/// little thrust, never none, so the desired attitude stays defined.
pub fn limit_tilt(f: Vector3<f64>, max_tilt: f64, min_up: f64) -> Vector3<f64> {
    let up = f.z.max(min_up);
    let horizontal = Vector3::new(f.x, f.y, 0.0);
    let limit = up * max_tilt.tan();
    let n = horizontal.norm();
    let horizontal = if n > limit {
        horizontal * (limit / n)
    } else {
        horizontal
    };
    Vector3::new(horizontal.x, horizontal.y, up)
}

/// The attitude whose thrust axis `b3` is along `f` and whose heading is `psi`
/// (Lee, Leok & McClamroch 2010: `b2 = b3 × b1c / |b3 × b1c|`, `b1 = b2 × b3`).
pub fn desired_attitude(f: &Vector3<f64>, psi: f64) -> Matrix3<f64> {
    let b3 = f.normalize();
    let b1c = Vector3::new(psi.cos(), psi.sin(), 0.0);
    let b2 = b3.cross(&b1c).normalize();
    let b1 = b2.cross(&b3);
    Matrix3::from_columns(&[b1, b2, b3])
}

/// Roll and pitch of a rotation (its ZYX angles without the heading).
pub fn roll_pitch(r: &Matrix3<f64>) -> (f64, f64) {
    let (phi, theta, _) = airframe::euler_zyx(r);
    (phi, theta)
}

/// Roll and pitch that point the thrust for the horizontal acceleration `(ax, ay)` at
/// heading `psi`, linearised about hover (the seed's position-loop map):
/// `φ = (a_x sψ − a_y cψ)/g`, `θ = (a_x cψ + a_y sψ)/g`. Applied to the jerk it gives
/// their rates.
pub fn tilt_for<T: RealField + Copy>(ax: T, ay: T, psi: T, g: T) -> (T, T) {
    let (s, c) = psi.sin_cos();
    ((ax * s - ay * c) / g, (ax * c + ay * s) / g)
}

/// The desired roll and pitch for the horizontal acceleration `a`, each limited to
/// `±max_tilt`, and their rates from the reference jerk `jerk` (the feed-forward part).
pub fn desired_tilt(
    a: [f64; 2],
    jerk: [f64; 2],
    psi: f64,
    g: f64,
    max_tilt: f64,
) -> ([f64; 2], [f64; 2]) {
    let (phi, theta) = tilt_for(a[0], a[1], psi, g);
    let (phi_dot, theta_dot) = tilt_for(jerk[0], jerk[1], psi, g);
    (
        [
            phi.clamp(-max_tilt, max_tilt),
            theta.clamp(-max_tilt, max_tilt),
        ],
        [phi_dot, theta_dot],
    )
}

/// The moments that give the Euler-angle accelerations `accel` (φ̈, θ̈, ψ̈) at body rates
/// `(p, q, r)` through the plant's Euler equations (η̇ ≈ Ω, as the seed's model):
/// `u2 = Jx φ̈ + (Jz − Jy) q r`, `u3 = Jy θ̈ + (Jx − Jz) p r`, `u4 = Jz ψ̈ + (Jy − Jx) p q`.
pub fn euler_moments(f: &airframe::Airframe, accel: [f64; 3], rates: [f64; 3]) -> [f64; 3] {
    let [p, q, r] = rates;
    [
        f.jx * accel[0] + (f.jz - f.jy) * q * r,
        f.jy * accel[1] + (f.jx - f.jz) * p * r,
        f.jz * accel[2] + (f.jy - f.jx) * p * q,
    ]
}

/// The thrust that gives vertical acceleration `az` at roll `phi` and pitch `theta`:
/// `m·(g + a_z)/(cos φ cos θ)`, the tilt factor bounded so a steep attitude cannot ask
/// for unbounded thrust.
pub fn thrust_for<T: RealField + Copy>(m: T, g: T, az: T, phi: T, theta: T) -> T {
    m * (g + az) / (phi.cos() * theta.cos()).max(airframe::real(0.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hat_and_vee_are_the_cross_product_and_its_inverse() {
        let a = Vector3::new(0.3, -1.2, 2.0);
        let b = Vector3::new(-0.7, 0.4, 0.9);
        assert!((hat(&a) * b - a.cross(&b)).norm() < 1e-15);
        assert_eq!(vee(&hat(&a)), a);
    }

    #[test]
    fn desired_attitude_points_thrust_along_f_with_the_heading() {
        let f = Vector3::new(1.0, -2.0, 11.0);
        let r = desired_attitude(&f, 0.4);
        assert!((r.column(2) - f.normalize()).norm() < 1e-12);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        // Lee's heading: b1 is b1c = (cos ψ, sin ψ, 0) projected on the plane normal to
        // b3 (so b2 ⊥ b1c, and b1, b1c, b3 are coplanar).
        let b1c = Vector3::new(0.4f64.cos(), 0.4f64.sin(), 0.0);
        assert!(r.column(1).dot(&b1c).abs() < 1e-12);
        assert!(r.column(0).cross(&b1c).dot(&r.column(2)).abs() < 1e-12);
        assert!(r.column(0).dot(&b1c) > 0.9);
    }

    #[test]
    fn tilt_is_limited_and_vertical_thrust_kept() {
        let f = limit_tilt(Vector3::new(30.0, 40.0, 10.0), 0.5, 1.0);
        assert_eq!(f.z, 10.0);
        let tilt = (f.x.hypot(f.y) / f.z).atan();
        assert!((tilt - 0.5).abs() < 1e-12);
        assert!((f.y / f.x - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!(limit_tilt(Vector3::new(0.1, 0.0, 10.0), 0.5, 1.0).x, 0.1);
        assert_eq!(limit_tilt(Vector3::new(0.0, 0.0, -5.0), 0.5, 1.0).z, 1.0);
    }
}
