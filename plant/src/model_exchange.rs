//! The Quadrotor as Model Exchange: the master's solver integrates the rigid-body
//! equations of [`dynamics::rigid_body`] and the motors' first-order lag.
//!
//! State vector (19): position, velocity (inertial), the attitude quaternion (w, x, y, z,
//! body to inertial, integrated as it is: q̇ = ½·q ⊗ (0, Ω)), body rates, rotor speeds,
//! the battery's state of charge and RC voltage (constant unless `electric` and
//! `battery`). With `electric` the rotor speeds are the motors' states (power.rs).
//! With a motor lag (`motor_time_constant > 0`) the rotor speeds are states behind their
//! commands. With ideal motors (τ = 0, the default) the rotor speeds are the clamped
//! commands at every instant — a feed-through from `omega_cmd` to `omega`, the
//! acceleration and the specific force that the shared ModelStructure declares — and the
//! four rotor-speed states keep their initial values (derivative 0), unused.
//! `dynamics = seed` (Euler-angle states) is Co-Simulation only.
//!
//! Events: the ground (`ground_contact`): a body that reaches z = 0 going down stops there
//! (inelastic, no sliding: the Co-Simulation contact) and rests until the rotors lift it
//! (its upward acceleration turns positive); and each command crossing 0 or `omega_max`,
//! where the rotor-speed clamp has a kink the solver should not step over.

use serde::{Deserialize, Serialize};

use nalgebra::{RealField, SVector};

use crate::dynamics::{self, RigidState, RotorLoad};
use crate::{Body, Dynamics, Quadrotor};
use airframe::ContinuousYaw;
use airframe::real;

pub const STATES: usize = 19;
/// The ground, the lower and upper clamp of each rotor command, the battery's cut-off.
pub const EVENT_INDICATORS: usize = 10;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Continuous {
    pub x: [f64; STATES],
    pub dx: [f64; STATES],
    /// On the ground, pressed down: position and velocity held.
    pub resting: bool,
    /// The yaw output's turns as of the last completed integrator step or event.
    pub yaw: Option<ContinuousYaw>,
    /// The instance was made for Model Exchange (the layer says so at instantiation).
    pub active: bool,
}

impl Quadrotor {
    /// The body and the rotor speeds into the state vector (after initialization, events).
    pub(crate) fn export_states(&mut self) {
        if let Body::Rigid(x) = &self.body {
            self.me.x[..13].copy_from_slice(x.as_slice());
        }
        self.me.x[13..17].copy_from_slice(&self.omega);
        self.me.x[17] = self.battery.0;
        self.me.x[18] = self.battery.1;
        let p = &self.params;
        self.me.resting = p.ground_contact && self.me.x[2] <= 0.0 && self.me.x[5] <= 0.0;
        self.me.yaw = Some(self.yaw);
    }

    /// The state vector the master set into the body, rotor speeds, angles and yaw.
    pub(crate) fn import_states(&mut self) {
        self.body = Body::Rigid(RigidState::from_column_slice(&self.me.x[..13]));
        let x = SVector::<f64, STATES>::from(self.me.x);
        self.omega = self.rotor_speeds_at(&x, self.omega_cmd);
        self.battery = (self.me.x[17], self.me.x[18]);
        self.angles = self.euler();
        let [_, theta, psi] = self.angles;
        self.yaw = self.me.yaw.unwrap_or(self.yaw);
        self.yaw.update(psi, theta);
    }

    pub(crate) fn exchange_ready(&self) -> Result<(), String> {
        if self.params.dynamics() == Dynamics::Seed {
            return Err(
                "dynamics = seed integrates Euler angles and is Co-Simulation only; \
                        Model Exchange integrates the rigid body (dynamics = rigid_body)"
                    .into(),
            );
        }
        Ok(())
    }

    /// Whether the rotors follow their commands at once (ideal motors, τ = 0, no motor
    /// model).
    pub(crate) fn ideal_motors(&self) -> bool {
        self.params.motor_time_constant <= 0.0 && !self.params.power.electric
    }

    /// The rotor speeds at state vector `x` and commands `cmd`, in any scalar: the states
    /// behind a motor lag, or the clamped commands of ideal motors.
    pub(crate) fn rotor_speeds_at<T: RealField + Copy>(
        &self,
        x: &SVector<T, STATES>,
        cmd: [T; 4],
    ) -> [T; 4] {
        let max: T = real(self.params.omega_max);
        std::array::from_fn(|i| {
            if self.ideal_motors() {
                cmd[i].clamp(T::zero(), max)
            } else {
                x[13 + i]
            }
        })
    }

    /// Model Exchange with ideal motors: the rotor speeds follow the current commands
    /// (Co-Simulation holds them over a step instead).
    pub(crate) fn follow_commands(&mut self) {
        if self.me.active && self.ideal_motors() {
            let x = SVector::<f64, STATES>::from(self.me.x);
            self.omega = self.rotor_speeds_at(&x, self.omega_cmd);
        }
    }

    /// The body's state, the rotor speeds' rates and the load on the body at state vector
    /// `x`, commands `cmd`, throttles `throttle` and wind `wind`, in any scalar (`f64`, or
    /// dual numbers for the exact derivatives), with the battery states' rates: the motor
    /// model (power.rs), or the motors' lag `ω̇ = (clamp(ω_cmd) − ω)/τ`, or ideal motors
    /// (`ω = clamp(ω_cmd)`, the states' rates 0).
    #[allow(clippy::type_complexity)]
    pub(crate) fn load_at<T: RealField + Copy>(
        &self,
        x: &SVector<T, STATES>,
        cmd: [T; 4],
        throttle: [T; 4],
        wind: [T; 3],
    ) -> (RigidState<T>, [T; 4], RotorLoad<T>, (T, T)) {
        let p = &self.params;
        let body = RigidState::from_iterator(x.iter().take(13).copied());
        let omega = self.rotor_speeds_at(x, cmd);
        let (omega_dot, battery) = if p.power.electric {
            let drive = self.drive_at(x.as_slice(), cmd, throttle, wind);
            (drive.omega_dot, drive.battery_rates)
        } else {
            let (max, tau): (T, T) = (real(p.omega_max), real(p.motor_time_constant));
            // As MotorResponse::at(0): −gap·e⁰/τ; ideal motors hold their speeds (CS alike).
            let omega_dot = std::array::from_fn(|i| {
                if self.ideal_motors() {
                    return T::zero();
                }
                let gap = omega[i] - cmd[i].clamp(T::zero(), max);
                -gap * T::one() / tau
            });
            (omega_dot, (T::zero(), T::zero()))
        };
        let load = self.rotor_load(body.as_slice(), omega, omega_dot, wind);
        (body, omega_dot, load, battery)
    }

    /// The derivatives of the states at `x` and the inputs, in any scalar; `resting`, the
    /// body held on the ground.
    pub(crate) fn derivatives_with<T: RealField + Copy>(
        &self,
        x: &SVector<T, STATES>,
        cmd: [T; 4],
        throttle: [T; 4],
        wind: [T; 3],
        resting: bool,
    ) -> SVector<T, STATES> {
        let p = &self.params;
        let (body, omega_dot, load, battery) = self.load_at(x, cmd, throttle, wind);
        let d = dynamics::rigid_body(&p.frame, &p.inertia(), &self.inertia_inverse, &body, &load);
        let mut dx = SVector::<T, STATES>::zeros();
        for i in 0..13 {
            dx[i] = d[i];
        }
        if resting {
            for v in dx.iter_mut().take(6) {
                *v = T::zero();
            }
        }
        for i in 0..4 {
            dx[13 + i] = omega_dot[i];
        }
        dx[17] = battery.0;
        dx[18] = battery.1;
        dx
    }

    /// The derivatives of the states at `x` and the inputs, in any scalar.
    pub(crate) fn derivatives_at<T: RealField + Copy>(
        &self,
        x: &SVector<T, STATES>,
        cmd: [T; 4],
        throttle: [T; 4],
        wind: [T; 3],
    ) -> SVector<T, STATES> {
        self.derivatives_with(x, cmd, throttle, wind, self.me.resting)
    }

    /// The derivatives of the states at the current states and inputs.
    pub(crate) fn exchange_derivatives(&mut self) -> Result<(), String> {
        self.exchange_ready()?;
        let x = SVector::<f64, STATES>::from(self.me.x);
        let dx = self.derivatives_at(&x, self.omega_cmd, self.throttle, self.wind);
        self.me.dx.copy_from_slice(dx.as_slice());
        Ok(())
    }

    /// The upward acceleration the body would have off the ground (the translation does
    /// not depend on the rotors' acceleration).
    fn lift(&self) -> f64 {
        let x = SVector::<f64, STATES>::from(self.me.x);
        let (body, _, load, _) = self.load_at(&x, self.omega_cmd, self.throttle, self.wind);
        dynamics::rigid_body_acceleration(&self.params.frame, &body, &load).z
    }

    pub(crate) fn exchange_event_indicators(&mut self, z: &mut [f64]) {
        let p = &self.params;
        z[0] = match (p.ground_contact, self.me.resting) {
            _ if !self.me.active => self.ground_indicator(),
            (false, _) => 1.0,
            (true, false) => self.me.x[2],
            (true, true) => self.lift(),
        };
        for i in 0..4 {
            z[1 + 2 * i] = self.omega_cmd[i];
            z[2 + 2 * i] = p.omega_max - self.omega_cmd[i];
        }
        // The cells' voltage above the cut-off (1 without a battery, or once cut off).
        z[9] = if p.power.electric && !self.cut_off {
            p.power.cutoff_margin((self.me.x[17], self.me.x[18]))
        } else {
            1.0
        };
    }

    /// Touchdown: z, the velocity and the sideways motion stop; lift-off: flying again;
    /// the battery below its cut-off: the ESCs cut the motors off.
    pub(crate) fn exchange_events(&mut self) -> bool {
        let p = &self.params;
        if p.power.electric
            && !self.cut_off
            && p.power.cutoff_margin((self.me.x[17], self.me.x[18])) < 0.0
        {
            self.cut_off = true;
        }
        if !self.params.ground_contact {
            return false;
        }
        let x = &mut self.me.x;
        if !self.me.resting && x[2] <= 0.0 && x[5] <= 0.0 {
            x[2] = 0.0;
            x[3..6].fill(0.0);
            self.me.resting = true;
            self.import_states();
            return true;
        }
        if self.me.resting && self.lift() > 0.0 {
            self.me.resting = false;
        }
        false
    }

    pub(crate) fn exchange_step_done(&mut self) {
        self.me.yaw = Some(self.yaw);
    }
}

/// The state rows of the variable table, in state-vector order.
pub const STATE_NAMES: [&str; STATES] = [
    "body.x",
    "body.y",
    "body.z",
    "body.vx",
    "body.vy",
    "body.vz",
    "body.q_w",
    "body.q_x",
    "body.q_y",
    "body.q_z",
    "body.p",
    "body.q",
    "body.r",
    "rotor.omega[1]",
    "rotor.omega[2]",
    "rotor.omega[3]",
    "rotor.omega[4]",
    "battery.soc",
    "battery.v1",
];

pub const STATE_DESCRIPTIONS: [&str; STATES] = [
    "Model Exchange state: position x of the centre of mass, inertial",
    "Model Exchange state: position y of the centre of mass, inertial",
    "Model Exchange state: altitude z of the centre of mass (up)",
    "Model Exchange state: velocity x, inertial",
    "Model Exchange state: velocity y, inertial",
    "Model Exchange state: velocity z, inertial",
    "Model Exchange state: attitude quaternion w (body to inertial), as integrated",
    "Model Exchange state: attitude quaternion x",
    "Model Exchange state: attitude quaternion y",
    "Model Exchange state: attitude quaternion z",
    "Model Exchange state: body rate p (about x_b)",
    "Model Exchange state: body rate q (about y_b)",
    "Model Exchange state: body rate r (about z_b)",
    "Model Exchange state: speed of rotor 1 (first-order lag behind its command, or the motor's state with electric on)",
    "Model Exchange state: speed of rotor 2",
    "Model Exchange state: speed of rotor 3",
    "Model Exchange state: speed of rotor 4",
    "Model Exchange state: the battery's state of charge (electric and battery on)",
    "Model Exchange state: the voltage of the battery cells' RC pair (electric and battery on)",
];

pub const DERIVATIVE_NAMES: [&str; STATES] = [
    "der(body.x)",
    "der(body.y)",
    "der(body.z)",
    "der(body.vx)",
    "der(body.vy)",
    "der(body.vz)",
    "der(body.q_w)",
    "der(body.q_x)",
    "der(body.q_y)",
    "der(body.q_z)",
    "der(body.p)",
    "der(body.q)",
    "der(body.r)",
    "der(rotor.omega[1])",
    "der(rotor.omega[2])",
    "der(rotor.omega[3])",
    "der(rotor.omega[4])",
    "der(battery.soc)",
    "der(battery.v1)",
];
