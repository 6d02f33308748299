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
use crate::{Body, Outputs, PowerOutputs, Quadrotor};
use airframe::{canonical_euler, euler_zyx, real};

/// The number of Real outputs, in the order of [`Outputs`]' fields, then the
/// [`PowerOutputs`]'.
pub const OUTPUTS: usize = 34;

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

fn power_from_flat(v: [f64; OUTPUTS]) -> PowerOutputs {
    PowerOutputs {
        thrust: [v[26], v[27], v[28], v[29]],
        battery_voltage: v[30],
        battery_current: v[31],
        battery_soc: v[32],
        battery_power: v[33],
    }
}

impl Quadrotor {
    /// The outputs at `body`, rotor speeds `omega`, wind `wind`, battery states `battery`,
    /// commands `cmd` and throttles `throttle`, in any scalar, in the order of [`Outputs`]
    /// and then [`PowerOutputs`]: what `update_outputs` publishes (the `f64` instance
    /// equals it to rounding; the continuous yaw's whole turns are a constant here).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn outputs_at<T: RealField + Copy>(
        &self,
        body: &BodyAt<T>,
        omega: [T; 4],
        wind: [T; 3],
        battery: (T, T),
        cmd: [T; 4],
        throttle: [T; 4],
    ) -> [T; OUTPUTS] {
        let p = &self.params;
        let flat: Vec<T> = match body {
            BodyAt::Seed(x) => x.iter().copied().collect(),
            BodyAt::Rigid(x) => x.iter().copied().collect(),
        };
        let load: RotorLoad<T> = self.rotor_load(&flat, omega, [T::zero(); 4], wind);
        let (thrust, _) = self.rotor_forces(&flat, omega, wind);
        let zero = T::zero();
        let (voltage, current, soc) = if p.power.electric && flat.len() == 13 {
            let mut x = [zero; 19];
            x[..13].copy_from_slice(&flat);
            x[13..17].copy_from_slice(&omega);
            x[17] = battery.0;
            x[18] = battery.1;
            let drive = self.drive_at(&x, cmd, throttle, wind);
            let soc = if p.power.battery { battery.0 } else { zero };
            (drive.voltage, drive.current, soc)
        } else {
            (zero, zero, zero)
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
            thrust[0],
            thrust[1],
            thrust[2],
            thrust[3],
            voltage,
            current,
            soc,
            voltage * current,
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
        let cmd: [Dual64; 4] =
            std::array::from_fn(|i| dual(self.omega_cmd[i], direction.omega_cmd[i]));
        let throttle: [Dual64; 4] =
            std::array::from_fn(|i| dual(self.throttle[i], direction.throttle[i]));
        let mut d = self.clone();
        if exchange {
            self.exchange_ready()?;
            let x =
                SVector::<Dual64, STATES>::from_fn(|i, _| dual(self.me.x[i], direction.me.x[i]));
            let dx = self.derivatives_at(&x, cmd, throttle, wind);
            for (slot, v) in d.me.dx.iter_mut().zip(dx.iter()) {
                *slot = v.eps;
            }
            let body = BodyAt::Rigid(SVector::<Dual64, 13>::from_fn(|i, _| x[i]));
            let omega = self.rotor_speeds_at(&x, cmd);
            let flat = self.outputs_at(&body, omega, wind, (x[17], x[18]), cmd, throttle);
            d.out = from_flat(flat.map(|v| v.eps));
            d.power_out = power_from_flat(flat.map(|v| v.eps));
        } else {
            // Co-Simulation: the outputs against the inputs at the step's states.
            let body = match &self.body {
                Body::Seed(x) => BodyAt::Seed(x.map(Dual64::from)),
                Body::Rigid(x) => BodyAt::Rigid(x.map(Dual64::from)),
            };
            let omega = self.omega.map(Dual64::from);
            let battery = (Dual64::from(self.battery.0), Dual64::from(self.battery.1));
            let flat = self.outputs_at(&body, omega, wind, battery, cmd, throttle);
            d.out = from_flat(flat.map(|v| v.eps));
            d.power_out = power_from_flat(flat.map(|v| v.eps));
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
        m.me.x[13..17].copy_from_slice(&[420.0, 460.0, 445.0, 440.0]);
        m.import_states();
        m.calculate_outputs().unwrap();
        m
    }

    #[test]
    fn the_f64_outputs_are_the_published_ones() {
        let m = flying();
        let body = BodyAt::Rigid(SVector::<f64, 13>::from_fn(|i, _| m.me.x[i]));
        let omega: [f64; 4] = std::array::from_fn(|i| m.me.x[13 + i]);
        let flat = m.outputs_at(&body, omega, m.wind, m.battery, m.omega_cmd, m.throttle);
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

    /// [`flying`] with propellers by blade-element momentum theory, motors under throttle
    /// control and a half-charged battery.
    fn flying_electric() -> Quadrotor {
        let mut m = Quadrotor::new();
        m.set_resources(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../propulsion/propellers"
        )));
        m.params.rotor_inertia = 3e-5;
        m.params.power.bemt = true;
        m.params.power.electric = true;
        m.params.power.throttle_control = true;
        m.params.power.battery = true;
        m.params.power.soc0 = 0.51; // between two rows of the OCV table (a kink at each)
        m.params.aero.body_drag = [0.1, 0.12, 0.2];
        m.params.aero.rotor_drag = 3e-4;
        m.params.position0 = [0.3, -0.2, 0.4];
        m.params.velocity0 = [1.0, -0.5, 0.3];
        m.params.attitude0 = [0.2, -0.3, 0.7];
        m.params.rates0 = [0.4, -0.2, 0.3];
        m.throttle = [0.55, 0.6, 0.58, 0.62];
        m.wind = [2.0, -1.0, 0.5];
        m.initialize(0.0, &fmu::Logger::silent()).unwrap();
        m.export_states();
        m.me.x[13..17].copy_from_slice(&[420.0, 460.0, 445.0, 440.0]);
        m.me.x[18] = 0.05;
        m.import_states();
        m.calculate_outputs().unwrap();
        m
    }

    /// Every column of ∂ẋ/∂x and ∂ẋ/∂u (commands, throttles, wind) of `m` equals a
    /// central difference of step `h`·max(1, |v|) to `rel` relative, plus the difference's
    /// own rounding (`rounding`·|ẋ|/h: rotor accelerations of thousands of rad/s² whose
    /// parts cancel).
    fn check_against_central_differences(m: &Quadrotor, h: f64, rel: f64, rounding: f64) {
        let x0 = SVector::<f64, STATES>::from(m.me.x);
        for k in 0..STATES + 11 {
            let mut seed = SVector::<f64, STATES>::zeros();
            let (mut cs, mut ts, mut ws) = ([0.0; 4], [0.0; 4], [0.0; 3]);
            match k {
                k if k < STATES => seed[k] = 1.0,
                k if k < STATES + 4 => cs[k - STATES] = 1.0,
                k if k < STATES + 8 => ts[k - STATES - 4] = 1.0,
                k => ws[k - STATES - 8] = 1.0,
            }
            let x = SVector::<Dual64, STATES>::from_fn(|i, _| Dual64::new(x0[i], seed[i]));
            let cmd = std::array::from_fn(|i| Dual64::new(m.omega_cmd[i], cs[i]));
            let throttle = std::array::from_fn(|i| Dual64::new(m.throttle[i], ts[i]));
            let wind = std::array::from_fn(|i| Dual64::new(m.wind[i], ws[i]));
            let exact = m.derivatives_at(&x, cmd, throttle, wind).map(|v| v.eps);
            let scale = [x0.as_slice(), &m.omega_cmd, &m.throttle, &m.wind].concat()[k]
                .abs()
                .max(1.0);
            let h = h * scale;
            let step = |s: f64| {
                let x = x0 + seed * s;
                let cmd = std::array::from_fn(|i| m.omega_cmd[i] + cs[i] * s);
                let throttle = std::array::from_fn(|i| m.throttle[i] + ts[i] * s);
                let wind = std::array::from_fn(|i| m.wind[i] + ws[i] * s);
                m.derivatives_at(&x, cmd, throttle, wind)
            };
            let fd = (step(h) - step(-h)) / (2.0 * h);
            let f0 = step(0.0);
            for i in 0..STATES {
                let tol =
                    rel * fd[i].abs().max(exact[i].abs()).max(1e-3) + rounding * f0[i].abs() / h;
                assert!(
                    (exact[i] - fd[i]).abs() <= tol,
                    "d dx[{i}] / d known {k}: {} vs {}",
                    exact[i],
                    fd[i]
                );
            }
        }
    }

    /// With the propulsion models on (the throttles as inputs too), to 1e-5.
    #[test]
    fn dual_derivatives_match_central_differences_with_motors_and_battery() {
        check_against_central_differences(&flying_electric(), 1e-6, 1e-5, 1e-12);
    }

    /// Every column of ∂ẋ/∂x and ∂ẋ/∂u equals a central difference to 1e-6 relative.
    #[test]
    fn dual_derivatives_match_central_differences() {
        check_against_central_differences(&flying(), 1e-6, 1e-6, 0.0);
    }
}
