//! Exact directional derivatives (`fmi2GetDirectionalDerivative`,
//! `fmi3GetDirectionalDerivative`): the Model Exchange equations and the outputs, written
//! once generic over the scalar, run on forward-mode dual numbers (`num-dual`). One pass
//! along the master's seed gives `∂ẋ/∂x·s`, `∂ẋ/∂u·s`, `∂y/∂x·s`, `∂y/∂u·s` to rounding —
//! no step size to choose, as finite differences have.
//!
//! Where the equations have a kink (a rotor command at 0 or `omega_max`, the ground), the
//! derivative is the one-sided one of the branch the current values are on.

use nalgebra::{Quaternion, RealField, SVector, UnitQuaternion, Vector3};
use num_dual::Dual64;

use crate::dynamics::{self, RotorLoad, SeedState};
use crate::model_exchange::STATES;
use crate::{Body, Outputs, Quadrotor};
use airframe::{canonical_euler, euler_zyx, real};

/// The number of Real outputs, in the order of [`Outputs`]' fields.
pub const OUTPUTS: usize = 26;

/// The body in any scalar.
pub(crate) enum BodyAt<T: RealField + Copy> {
    Seed(SeedState<T>),
    Rigid(SVector<T, 13>),
}

fn from_flat(v: [f64; OUTPUTS]) -> Outputs {
    let take = |from: usize, n: usize| v[from..from + n].to_vec();
    Outputs {
        position: take(0, 3).try_into().expect("3"),
        attitude: take(3, 3).try_into().expect("3"),
        velocity: take(6, 3).try_into().expect("3"),
        rates: take(9, 3).try_into().expect("3"),
        omega: take(12, 4).try_into().expect("4"),
        acceleration: take(16, 3).try_into().expect("3"),
        specific_force: take(19, 3).try_into().expect("3"),
        quaternion: take(22, 4).try_into().expect("4"),
    }
}

impl Quadrotor {
    /// The outputs at `body`, rotor speeds `omega` and wind `wind`, in any scalar, in the
    /// order of [`Outputs`]: what `update_outputs` publishes (the `f64` instance equals it
    /// to rounding; the continuous yaw's whole turns are a constant here).
    pub(crate) fn outputs_at<T: RealField + Copy>(
        &self,
        body: &BodyAt<T>,
        omega: [T; 4],
        wind: [T; 3],
    ) -> [T; OUTPUTS] {
        let p = &self.params;
        let load = RotorLoad {
            air: self.air_at(wind),
            ..RotorLoad::new(&p.frame, p.rotor_inertia, omega, [T::zero(); 4])
        };
        let (x, a, q, (phi, theta, psi)): (Vec<T>, _, _, _) = match body {
            BodyAt::Seed(x) => {
                let q = UnitQuaternion::from_euler_angles(x[6], x[7], x[8]);
                let a = dynamics::seed_acceleration(&p.frame, x, &load);
                (
                    x.iter().copied().collect(),
                    a,
                    q,
                    canonical_euler(x[6], x[7], x[8]),
                )
            }
            BodyAt::Rigid(x) => {
                let q = UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[7], x[8], x[9]));
                let a = dynamics::rigid_body_acceleration(&p.frame, x, &load);
                let angles = euler_zyx(q.to_rotation_matrix().matrix());
                (x.iter().copied().collect(), a, q, angles)
            }
        };
        let zero = T::zero();
        let resting = p.ground_contact && x[2] <= zero && x[5] <= zero && a.z <= zero;
        let a = if resting { Vector3::zeros() } else { a };
        let specific = q.inverse_transform_vector(&(a + Vector3::new(zero, zero, real(p.frame.g))));
        let rates = match body {
            BodyAt::Seed(_) => [x[9], x[10], x[11]],
            BodyAt::Rigid(_) => [x[10], x[11], x[12]],
        };
        // The published yaw is the wrapped one plus whole turns: a constant offset.
        let turns = real::<T>(self.out.attitude[2] - self.angles[2]);
        [
            x[0],
            x[1],
            x[2],
            phi,
            theta,
            psi + turns,
            x[3],
            x[4],
            x[5],
            rates[0],
            rates[1],
            rates[2],
            omega[0],
            omega[1],
            omega[2],
            omega[3],
            a.x,
            a.y,
            a.z,
            specific.x,
            specific.y,
            specific.z,
            q.w,
            q.i,
            q.j,
            q.k,
        ]
    }

    /// `Model::directional_derivative`: the state derivatives and outputs along
    /// `direction` (its states and inputs hold the seed).
    pub(crate) fn exact_directional(
        &self,
        direction: &Quadrotor,
        exchange: bool,
    ) -> Result<Quadrotor, String> {
        let dual = |v: f64, d: f64| Dual64::new(v, d);
        let wind: [Dual64; 3] = std::array::from_fn(|i| dual(self.wind[i], direction.wind[i]));
        let mut d = self.clone();
        if exchange {
            self.exchange_ready()?;
            let cmd = std::array::from_fn(|i| dual(self.omega_cmd[i], direction.omega_cmd[i]));
            let x =
                SVector::<Dual64, STATES>::from_fn(|i, _| dual(self.me.x[i], direction.me.x[i]));
            let dx = self.derivatives_at(&x, cmd, wind);
            for (slot, v) in d.me.dx.iter_mut().zip(dx.iter()) {
                *slot = v.eps;
            }
            let body = BodyAt::Rigid(SVector::<Dual64, 13>::from_fn(|i, _| x[i]));
            let omega = self.rotor_speeds_at(&x, cmd);
            d.out = from_flat(self.outputs_at(&body, omega, wind).map(|v| v.eps));
        } else {
            // Co-Simulation: the outputs against the inputs at the step's states.
            let body = match &self.body {
                Body::Seed(x) => BodyAt::Seed(x.map(Dual64::from)),
                Body::Rigid(x) => BodyAt::Rigid(x.map(Dual64::from)),
            };
            let omega = self.omega.map(Dual64::from);
            d.out = from_flat(self.outputs_at(&body, omega, wind).map(|v| v.eps));
        }
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu::Model;

    /// A tumbling, climbing rigid body with lagging motors and every aerodynamic effect.
    fn flying() -> Quadrotor {
        let mut m = Quadrotor::new();
        m.params.motor_time_constant = 0.03;
        m.params.rotor_inertia = 3e-5;
        m.params.aero.body_drag = [0.1, 0.12, 0.2];
        m.params.aero.rotor_drag = 3e-4;
        m.params.aero.rotor_drag_axial = 6e-4;
        m.params.aero.flapping = 1e-4;
        m.params.aero.rotor_radius = 0.12;
        m.params.position0 = [0.3, -0.2, 0.4];
        m.params.velocity0 = [1.0, -0.5, 0.3];
        m.params.attitude0 = [0.2, -0.3, 0.7];
        m.params.rates0 = [0.4, -0.2, 0.3];
        m.omega_cmd = [430.0, 455.0, 441.0, 447.0];
        m.wind = [2.0, -1.0, 0.5];
        m.initialize(0.0, &fmu::Logger::silent()).unwrap();
        m.export_states();
        m.me.x[13..].copy_from_slice(&[420.0, 460.0, 445.0, 440.0]);
        m.import_states();
        m.calculate_outputs().unwrap();
        m
    }

    #[test]
    fn the_f64_outputs_are_the_published_ones() {
        let m = flying();
        let body = BodyAt::Rigid(SVector::<f64, 13>::from_fn(|i, _| m.me.x[i]));
        let omega = std::array::from_fn(|i| m.me.x[13 + i]);
        let flat = m.outputs_at(&body, omega, m.wind);
        let published = from_flat(flat);
        let o = &m.out;
        let pairs = [
            (published.position, o.position),
            (published.attitude, o.attitude),
            (published.velocity, o.velocity),
            (published.rates, o.rates),
            (published.acceleration, o.acceleration),
            (published.specific_force, o.specific_force),
        ];
        for (a, b) in pairs {
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{a:?} {b:?}");
            }
        }
        assert_eq!(published.omega, o.omega);
        for (x, y) in published.quaternion.iter().zip(&o.quaternion) {
            assert!((x - y).abs() <= 1e-15);
        }
    }

    /// Every column of ∂ẋ/∂x and ∂ẋ/∂u equals a central difference to 1e-6 relative.
    #[test]
    fn dual_derivatives_match_central_differences() {
        let m = flying();
        let x0 = SVector::<f64, STATES>::from(m.me.x);
        let f = |x: &SVector<f64, STATES>, cmd: [f64; 4], wind: [f64; 3]| {
            m.derivatives_at(x, cmd, wind)
        };
        for k in 0..STATES + 7 {
            let mut seed = SVector::<f64, STATES>::zeros();
            let (mut cs, mut ws) = ([0.0; 4], [0.0; 3]);
            match k {
                k if k < STATES => seed[k] = 1.0,
                k if k < STATES + 4 => cs[k - STATES] = 1.0,
                k => ws[k - STATES - 4] = 1.0,
            }
            let x = SVector::<Dual64, STATES>::from_fn(|i, _| Dual64::new(x0[i], seed[i]));
            let cmd = std::array::from_fn(|i| Dual64::new(m.omega_cmd[i], cs[i]));
            let wind = std::array::from_fn(|i| Dual64::new(m.wind[i], ws[i]));
            let exact = m.derivatives_at(&x, cmd, wind).map(|v| v.eps);
            let scale = [x0.as_slice(), &m.omega_cmd, &m.wind].concat()[k]
                .abs()
                .max(1.0);
            let h = 1e-6 * scale;
            let step = |s: f64| {
                let x = x0 + seed * s;
                let cmd = std::array::from_fn(|i| m.omega_cmd[i] + cs[i] * s);
                let wind = std::array::from_fn(|i| m.wind[i] + ws[i] * s);
                f(&x, cmd, wind)
            };
            let fd = (step(h) - step(-h)) / (2.0 * h);
            for i in 0..STATES {
                let tol = 1e-6 * fd[i].abs().max(exact[i].abs()).max(1e-3);
                assert!(
                    (exact[i] - fd[i]).abs() <= tol,
                    "d dx[{i}] / d known {k}: {} vs {}",
                    exact[i],
                    fd[i]
                );
            }
        }
    }
}
