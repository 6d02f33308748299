//! The equations of motion: state derivatives for both `dynamics` modes.
//!
//! Both modes share translation, `m·r̈ = R·[0, 0, u1]ᵀ − m·g·e_z`, and the rotor moments
//! `u2, u3, u4`. Spinning rotors (inertia `Jr`) add their gyroscopic torque `−Ω × h_r`
//! and the reaction to their acceleration `−ḣ_r`, with `h_r = Jr·Σ s_i·ω_i·z_b`.

use nalgebra::{Matrix3, Quaternion, RealField, SVector, UnitQuaternion, Vector3};

use airframe::{Airframe, SPIN, real, rotation_zyx};

use crate::aero::Air;

/// Seed state: position, velocity, Euler angles `η = (φ, θ, ψ)`, their rates `η̇`.
pub type SeedState<T = f64> = SVector<T, 12>;
/// Rigid-body state: position, velocity, attitude quaternion (w, x, y, z), body rates.
/// The equations below are generic over the scalar `T` so that dual numbers can run them
/// (exact directional derivatives); with `f64` they are the same arithmetic.
pub type RigidState<T = f64> = SVector<T, 13>;

/// What the rotors do to the body at one instant.
#[derive(Debug, Clone, Copy)]
pub struct RotorLoad<T: RealField + Copy = f64> {
    /// Virtual inputs `[u1, u2, u3, u4]` from the rotor map.
    pub u: [T; 4],
    /// Rotor angular momentum along z_b, `h_r`, and its rate `ḣ_r`.
    pub h: T,
    pub h_dot: T,
    /// The rotor speeds, and the air (wind, aerodynamic coefficients) when any
    /// aerodynamic effect is on.
    pub omega: [T; 4],
    pub air: Option<Air<T>>,
    /// Each rotor's thrust when it is not the ideal map's `kb·ω²` (blade-element momentum
    /// theory): what ground effect scales.
    pub thrust: Option<[T; 4]>,
}

impl<T: RealField + Copy> RotorLoad<T> {
    pub fn new(frame: &Airframe, rotor_inertia: f64, omega: [T; 4], omega_dot: [T; 4]) -> Self {
        let u = frame.forward_map(omega.map(|w| w * w));
        // The sum in index order from zero, as `Iterator::sum` of f64 does.
        let signed =
            |v: [T; 4]| (0..4).fold(real::<T>(-0.0), |acc, i| acc + real::<T>(SPIN[i]) * v[i]);
        let jr: T = real(rotor_inertia);
        RotorLoad {
            u,
            h: jr * signed(omega),
            h_dot: jr * signed(omega_dot),
            omega,
            air: None,
            thrust: None,
        }
    }

    /// The load of rotors whose thrusts `thrust` and torques `torque` (each against its
    /// rotor's spin) are given, instead of the ideal map's: `u1 = ΣT`, the moments of the
    /// thrusts at the hubs, `u4 = −Σ s_i Q_i`.
    pub fn with_rotors(
        frame: &Airframe,
        rotor_inertia: f64,
        omega: [T; 4],
        omega_dot: [T; 4],
        thrust: [T; 4],
        torque: [T; 4],
    ) -> Self {
        let [a, b, c, d] = thrust;
        let l: T = real(frame.l);
        let yaw = (0..4).fold(T::zero(), |acc, i| acc - real::<T>(SPIN[i]) * torque[i]);
        RotorLoad {
            u: [a + b + c + d, l * (b + c - a - d), l * (a + c - b - d), yaw],
            thrust: Some(thrust),
            ..RotorLoad::new(frame, rotor_inertia, omega, omega_dot)
        }
    }
}

impl RotorLoad {
    /// Only the virtual inputs `u` (no rotor inertia, no air): for linearisations.
    pub fn ideal(u: [f64; 4]) -> Self {
        RotorLoad {
            u,
            h: 0.0,
            h_dot: 0.0,
            omega: [0.0; 4],
            air: None,
            thrust: None,
        }
    }
}

impl<T: RealField + Copy> RotorLoad<T> {
    /// The aerodynamic force and moment (body frame) in this state; zero without air.
    fn aero(
        &self,
        frame: &Airframe,
        r: &Matrix3<T>,
        v: &Vector3<T>,
        w: &Vector3<T>,
        z: T,
    ) -> (Vector3<T>, Vector3<T>) {
        match &self.air {
            Some(air) => air.wrench(frame, r, v, w, z, &self.omega, self.thrust.as_ref()),
            None => (Vector3::zeros(), Vector3::zeros()),
        }
    }

    /// Body moments: rotor map plus gyroscopic and reaction torques at body rate `w`.
    fn moments(&self, w: &Vector3<T>) -> Vector3<T> {
        let zero = T::zero();
        let h = Vector3::new(zero, zero, self.h);
        Vector3::new(self.u[1], self.u[2], self.u[3])
            - w.cross(&h)
            - Vector3::new(zero, zero, self.h_dot)
    }
}

/// `r̈ = R·([0, 0, u1] + F_aero)/m − g·e_z`.
fn translation<T: RealField + Copy>(
    frame: &Airframe,
    r: &Matrix3<T>,
    u1: T,
    aero: &Vector3<T>,
) -> Vector3<T> {
    let zero = T::zero();
    r * ((Vector3::new(zero, zero, u1) + aero) / real::<T>(frame.m))
        - Vector3::new(zero, zero, real::<T>(frame.g))
}

/// The seed's boxed equations, with `η̇ ≈ Ω` (so `p, q, r` are the Euler rates):
/// `φ̈ = [u2 − (Jz − Jy)·θ̇·ψ̇]/Jx`, `θ̈ = [u3 − (Jx − Jz)·φ̇·ψ̇]/Jy`, `ψ̈ = [u4 − (Jy − Jx)·φ̇·θ̇]/Jz`.
pub fn seed(frame: &Airframe, x: &SeedState, load: &RotorLoad) -> SeedState {
    let (phi, theta, psi) = (x[6], x[7], x[8]);
    let rates = Vector3::new(x[9], x[10], x[11]);
    let (dphi, dtheta, dpsi) = (rates.x, rates.y, rates.z);
    let (jx, jy, jz) = (frame.jx, frame.jy, frame.jz);
    let r = rotation_zyx(phi, theta, psi);
    let v = Vector3::new(x[3], x[4], x[5]);
    let (f_aero, m_aero) = load.aero(frame, &r, &v, &rates, x[2]);
    let acc = translation(frame, &r, load.u[0], &f_aero);
    let m = load.moments(&rates) + m_aero;
    let mut dx = SeedState::zeros();
    dx.fixed_rows_mut::<3>(0).copy_from(&x.fixed_rows::<3>(3));
    dx.fixed_rows_mut::<3>(3).copy_from(&acc);
    dx.fixed_rows_mut::<3>(6).copy_from(&rates);
    dx[9] = (m.x - (jz - jy) * dtheta * dpsi) / jx;
    dx[10] = (m.y - (jx - jz) * dphi * dpsi) / jy;
    dx[11] = (m.z - (jy - jx) * dphi * dtheta) / jz;
    dx
}

/// Full Newton–Euler: `q̇ = ½·q ⊗ (0, Ω)`, `J·Ω̇ = M − Ω × (J·Ω)`, with the full
/// inertia tensor `j` and its inverse `j_inv`.
pub fn rigid_body<T: RealField + Copy>(
    frame: &Airframe,
    j: &Matrix3<f64>,
    j_inv: &Matrix3<f64>,
    x: &RigidState<T>,
    load: &RotorLoad<T>,
) -> RigidState<T> {
    let q = Quaternion::new(x[6], x[7], x[8], x[9]);
    let w = Vector3::new(x[10], x[11], x[12]);
    let r = UnitQuaternion::new_normalize(q)
        .to_rotation_matrix()
        .into_inner();
    let v = Vector3::new(x[3], x[4], x[5]);
    let (f_aero, m_aero) = load.aero(frame, &r, &v, &w, x[2]);
    let acc = translation(frame, &r, load.u[0], &f_aero);
    let q_dot = q * Quaternion::from_imag(w) * real::<T>(0.5);
    let (j, j_inv) = (j.map(real::<T>), j_inv.map(real::<T>));
    let w_dot = j_inv * (load.moments(&w) + m_aero - w.cross(&(j * w)));
    let mut dx = RigidState::zeros();
    dx.fixed_rows_mut::<3>(0).copy_from(&x.fixed_rows::<3>(3));
    dx.fixed_rows_mut::<3>(3).copy_from(&acc);
    dx[6] = q_dot.w;
    dx[7] = q_dot.i;
    dx[8] = q_dot.j;
    dx[9] = q_dot.k;
    dx.fixed_rows_mut::<3>(10).copy_from(&w_dot);
    dx
}

/// The translational acceleration alone, `dx[3..6]` of [`seed`] (the same operations,
/// so the same bits), without the angular dynamics: for the acceleration outputs.
pub fn seed_acceleration<T: RealField + Copy>(
    frame: &Airframe,
    x: &SeedState<T>,
    load: &RotorLoad<T>,
) -> Vector3<T> {
    let r = rotation_zyx(x[6], x[7], x[8]);
    let rates = Vector3::new(x[9], x[10], x[11]);
    let v = Vector3::new(x[3], x[4], x[5]);
    let (f_aero, _) = load.aero(frame, &r, &v, &rates, x[2]);
    translation(frame, &r, load.u[0], &f_aero)
}

/// The translational acceleration alone, `dx[3..6]` of [`rigid_body`].
pub fn rigid_body_acceleration<T: RealField + Copy>(
    frame: &Airframe,
    x: &RigidState<T>,
    load: &RotorLoad<T>,
) -> Vector3<T> {
    let q = Quaternion::new(x[6], x[7], x[8], x[9]);
    let w = Vector3::new(x[10], x[11], x[12]);
    let r = UnitQuaternion::new_normalize(q)
        .to_rotation_matrix()
        .into_inner();
    let v = Vector3::new(x[3], x[4], x[5]);
    let (f_aero, _) = load.aero(frame, &r, &v, &w, x[2]);
    translation(frame, &r, load.u[0], &f_aero)
}

/// One classical Runge–Kutta step of `dx/dt = f(t, x)` from local time 0 to `h`.
pub fn rk4<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    f: impl Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(0.0, x);
    let k2 = f(h / 2.0, &(x + k1 * (h / 2.0)));
    let k3 = f(h / 2.0, &(x + k2 * (h / 2.0)));
    let k4 = f(h, &(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The acceleration alone is the derivative's, bit for bit, with and without air.
    #[test]
    fn the_acceleration_alone_is_the_derivatives() {
        let frame = airframe::TABLE1;
        let mut load = RotorLoad::new(
            &frame,
            3e-5,
            [430.0, 450.0, 440.0, 445.0],
            [1.0, -2.0, 3.0, 0.5],
        );
        let q = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.7);
        let rigid = RigidState::from_column_slice(&[
            0.1, 0.2, 1.5, 1.0, -0.5, 0.2, q.w, q.i, q.j, q.k, 0.3, -0.2, 0.1,
        ]);
        let seed_x = SeedState::from_column_slice(&[
            0.1, 0.2, 1.5, 1.0, -0.5, 0.2, 0.2, -0.3, 0.7, 0.3, -0.2, 0.1,
        ]);
        let j = Matrix3::from_diagonal(&Vector3::new(frame.jx, frame.jy, frame.jz));
        let j_inv = j.try_inverse().unwrap();
        for air in [
            None,
            Some(crate::aero::Air {
                aero: crate::aero::Aero {
                    body_drag: [0.1, 0.1, 0.2],
                    rotor_drag: 3e-4,
                    rotor_drag_axial: 6e-4,
                    flapping: 1e-4,
                    rotor_radius: 0.12,
                    translational_lift: 3.39e-3,
                },
                wind: Vector3::new(2.0, -1.0, 0.3),
            }),
        ] {
            load.air = air;
            let d = rigid_body(&frame, &j, &j_inv, &rigid, &load);
            assert_eq!(
                rigid_body_acceleration(&frame, &rigid, &load),
                Vector3::new(d[3], d[4], d[5])
            );
            let d = seed(&frame, &seed_x, &load);
            assert_eq!(
                seed_acceleration(&frame, &seed_x, &load),
                Vector3::new(d[3], d[4], d[5])
            );
        }
    }
}
