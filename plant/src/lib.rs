//! `Quadrotor`: the seed's quadrotor as an FMI 2.0 Co-Simulation plant.
//!
//! Inputs are the four commanded rotor speeds, outputs the pose, velocities, body rates
//! and actual rotor speeds (frames and rotor numbering: docs/conventions.md).
//! `dynamics = seed` integrates the seed's boxed equations; `dynamics = rigid_body`
//! (default) the full Newton–Euler equations with a quaternion attitude. Both use RK4
//! with steps no longer than `max_solver_step`.

pub mod aero;
mod derivatives;
pub mod dynamics;
pub mod model_exchange;
pub mod motors;
pub mod power;
mod variables;

use nalgebra::{Cholesky, Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use aero::{Aero, Air};
use airframe::{Airframe, ContinuousYaw, canonical_euler, euler_zyx};
use dynamics::{RigidState, RotorLoad, SeedState, rk4};
use fmu::model_description::{DefaultExperiment, ModelExchange, ModelInfo};
use fmu::{Logger, Model, ModelError};
use motors::MotorResponse;
use telemetry::{Frame, Pacer, Telemetry};

pub use variables::DYNAMICS;

/// Value of the `dynamics` enumeration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dynamics {
    Seed = 1,
    RigidBody = 2,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub frame: Airframe,
    /// Products of inertia: the off-diagonal entries of the inertia tensor.
    pub jxy: f64,
    pub jxz: f64,
    pub jyz: f64,
    pub dynamics: i32,
    /// Integer twin of `dynamics` for masters that ignore Enumeration variables
    /// (libcosim): 0 = use `dynamics`, otherwise the enumeration value.
    pub dynamics_override: i32,
    pub motor_time_constant: f64,
    pub rotor_inertia: f64,
    pub omega_max: f64,
    pub ground_contact: bool,
    pub max_solver_step: f64,
    /// Initial position, attitude, velocity and body rates.
    pub position0: [f64; 3],
    pub attitude0: [f64; 3],
    pub velocity0: [f64; 3],
    pub rates0: [f64; 3],
    /// UDP port on 127.0.0.1 for live telemetry; 0 = off.
    pub telemetry_port: i32,
    /// Simulated seconds per wall-clock second; 0 = as fast as possible.
    pub realtime_factor: f64,
    /// Aerodynamic effects (all off by default).
    pub aero: Aero,
    /// Propellers by blade-element momentum theory, motors, battery (all off by default).
    #[serde(default)]
    pub power: power::Power,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            frame: airframe::TABLE1,
            jxy: 0.0,
            jxz: 0.0,
            jyz: 0.0,
            dynamics: Dynamics::RigidBody as i32,
            dynamics_override: 0,
            motor_time_constant: 0.0,
            rotor_inertia: 0.0,
            omega_max: 1000.0,
            ground_contact: true,
            max_solver_step: 1e-3,
            position0: [0.0; 3],
            attitude0: [0.0; 3],
            velocity0: [0.0; 3],
            rates0: [0.0; 3],
            telemetry_port: 0,
            realtime_factor: 0.0,
            aero: Aero::default(),
            power: power::Power::default(),
        }
    }
}

impl Parameters {
    pub fn dynamics(&self) -> Dynamics {
        let chosen = if self.dynamics_override != 0 {
            self.dynamics_override
        } else {
            self.dynamics
        };
        if chosen == Dynamics::Seed as i32 {
            Dynamics::Seed
        } else {
            Dynamics::RigidBody
        }
    }

    pub fn inertia(&self) -> Matrix3<f64> {
        let f = &self.frame;
        Matrix3::new(
            f.jx, self.jxy, self.jxz, self.jxy, f.jy, self.jyz, self.jxz, self.jyz, f.jz,
        )
    }
}

/// The published outputs: the bus's State.
pub use bus::State as Outputs;

/// The propulsion outputs (all 0 while their models are off, thrust excepted).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PowerOutputs {
    /// Each rotor's thrust along its axis (N), ground effect included.
    pub thrust: [f64; 4],
    pub battery_voltage: f64,
    pub battery_current: f64,
    pub battery_soc: f64,
    pub battery_power: f64,
}

/// The body's state in the representation of the selected `dynamics`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Body {
    Seed(SeedState),
    Rigid(RigidState),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Quadrotor {
    pub params: Parameters,
    pub omega_cmd: bus::RotorCommand,
    /// Wind velocity at the vehicle, inertial frame (inputs `wind_x, wind_y, wind_z`), held
    /// over a communication step.
    pub wind: bus::Wind,
    /// The ESCs' throttle inputs (throttle control; 0..1).
    pub throttle: [f64; 4],
    /// The propulsion outputs: each rotor's thrust, the battery.
    pub power_out: PowerOutputs,
    /// The battery's state of charge and RC voltage (Co-Simulation; Model Exchange keeps
    /// them in its state vector too).
    pub battery: (f64, f64),
    /// The ESCs cut the motors off (the battery went below its cut-off): latched.
    pub cut_off: bool,
    /// The FMU's resources folder, for the propeller file.
    #[serde(skip)]
    resources: Option<std::path::PathBuf>,
    pub out: Outputs,
    pub body: Body,
    /// Actual rotor speeds (the motor state).
    pub omega: [f64; 4],
    /// The yaw output's whole turns, followed through every solver step.
    yaw: ContinuousYaw,
    /// The ZYX Euler angles of the current attitude: the pitch and yaw computed once per
    /// solver step (the yaw's turns follow them), the roll only where the start or the
    /// states were set (the outputs compute it themselves: [`roll`]).
    angles: [f64; 3],
    inertia_inverse: Matrix3<f64>,
    /// Model Exchange: the state vector, its derivative, the ground contact.
    pub me: model_exchange::Continuous,
    /// What the deferred outputs are computed from, kept by `calculate_prompt_outputs`
    /// until `calculate_deferred_outputs` (the layer completes them before an FMU state
    /// is taken, so they are not part of it).
    #[serde(skip)]
    deferred: Option<DeferredFrom>,
    /// Live telemetry and wall-clock pacing: not part of the FMU state.
    #[serde(skip)]
    telemetry: Option<Telemetry>,
    #[serde(skip)]
    pacer: Pacer,
}

/// The state, rotor speeds and wind the deferred outputs (roll, acceleration, specific
/// force) are computed from; the parameters are fixed after initialization.
#[derive(Debug, Clone)]
struct DeferredFrom {
    body: Body,
    omega: [f64; 4],
    wind: bus::Wind,
}

/// The outputs [`Quadrotor::deferred_outputs`] computes.
const DEFERRED_OUTPUTS: &[&str] = &[
    "phi",
    "ax",
    "ay",
    "az",
    "specific_force_x",
    "specific_force_y",
    "specific_force_z",
];

/// The roll angle of `body`'s attitude, the `phi` of [`Quadrotor::euler`] (the same
/// operations, so the same bits).
fn roll(body: &Body) -> f64 {
    match body {
        Body::Seed(x) => canonical_euler(x[6], x[7], x[8]).0,
        Body::Rigid(x) => {
            let q =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(x[6], x[7], x[8], x[9]));
            let r = q.to_rotation_matrix();
            let r = r.matrix();
            airframe::wrap_angle(r[(2, 1)].atan2(r[(2, 2)]))
        }
    }
}

impl Parameters {
    /// The inverse of the inertia tensor, which must be positive definite.
    pub fn inertia_inverse(&self) -> Result<Matrix3<f64>, String> {
        let j = self.inertia();
        Cholesky::new(j).map(|c| c.inverse()).ok_or_else(|| {
            let [x, y, z] = [(0, 1), (0, 2), (1, 2)].map(|(a, b)| j[(a, b)]);
            format!(
                "the inertia tensor (Jx {}, Jy {}, Jz {}, Jxy {x}, Jxz {y}, Jyz {z}) is not \
                 positive definite; set related entries together in one call",
                j[(0, 0)],
                j[(1, 1)],
                j[(2, 2)]
            )
        })
    }
}

impl Quadrotor {
    /// Puts the body at the initial pose.
    pub fn start(&mut self) -> Result<(), String> {
        let p = &self.params;
        let j_inv = p.inertia_inverse()?;
        let [phi, theta, psi] = p.attitude0;
        let mut x = [0.0; 13];
        x[0..3].copy_from_slice(&p.position0);
        x[3..6].copy_from_slice(&p.velocity0);
        self.body = match p.dynamics() {
            Dynamics::Seed => {
                x[6..9].copy_from_slice(&p.attitude0);
                x[9..12].copy_from_slice(&p.rates0);
                Body::Seed(SeedState::from_column_slice(&x[..12]))
            }
            Dynamics::RigidBody => {
                let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
                x[6..10].copy_from_slice(&[q.w, q.i, q.j, q.k]);
                x[10..13].copy_from_slice(&p.rates0);
                Body::Rigid(RigidState::from_column_slice(&x))
            }
        };
        self.inertia_inverse = j_inv;
        self.omega = MotorResponse::new([0.0; 4], self.omega_cmd, p.omega_max, 0.0)
            .at(0.0)
            .0;
        self.battery = (p.power.soc0, 0.0);
        self.cut_off = false;
        // psi0 may be any angle: the output keeps its whole turns.
        self.yaw = ContinuousYaw::new(psi);
        self.angles = self.euler();
        let [_, theta, psi] = self.angles;
        self.yaw.update(psi, theta);
        Ok(())
    }

    /// ZYX Euler angles of the current attitude: phi, psi in (−π, π], theta in [−π/2, π/2].
    fn euler(&self) -> [f64; 3] {
        match &self.body {
            Body::Seed(x) => {
                let (phi, theta, psi) = canonical_euler(x[6], x[7], x[8]);
                [phi, theta, psi]
            }
            Body::Rigid(x) => {
                let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    x[6], x[7], x[8], x[9],
                ));
                let (phi, theta, psi) = euler_zyx(q.to_rotation_matrix().matrix());
                [phi, theta, psi]
            }
        }
    }

    /// The pitch and yaw of [`Quadrotor::euler`], without the roll (the same operations,
    /// so the same bits): what every solver step needs.
    fn pitch_yaw(&self) -> (f64, f64) {
        match &self.body {
            Body::Seed(_) => {
                let [_, theta, psi] = self.euler();
                (theta, psi)
            }
            Body::Rigid(x) => {
                let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    x[6], x[7], x[8], x[9],
                ));
                let r = q.to_rotation_matrix();
                let r = r.matrix();
                let theta = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
                let psi = airframe::wrap_angle(r[(1, 0)].atan2(r[(0, 0)]));
                (theta, psi)
            }
        }
    }

    /// Advances the body by `h` with the command held (one solver step).
    fn solver_step(&mut self, h: f64) {
        if self.params.power.electric {
            return self.electric_step(h);
        }
        let before = state_slice(&self.body);
        let (x0, y0, on_ground) = (before[0], before[1], before[2] == 0.0);
        let p = &self.params;
        let frame = &p.frame;
        let motors = MotorResponse::new(
            self.omega,
            self.omega_cmd,
            p.omega_max,
            p.motor_time_constant,
        );
        let air = self.air();
        let load = |s: f64| {
            let (w, w_dot) = motors.at(s);
            RotorLoad {
                air,
                ..RotorLoad::new(frame, p.rotor_inertia, w, w_dot)
            }
        };
        // Propellers by blade-element momentum theory load the body by its state.
        let bemt = p.power.table().is_some();
        let stage = |s: f64, x: &[f64]| {
            let (w, w_dot) = motors.at(s);
            self.rotor_load(x, w, w_dot, self.wind)
        };
        // Ideal motors hold their speeds through the step: one load for all four stages,
        // lent to each (not copied).
        let held = (p.motor_time_constant <= 0.0 && !bemt).then(|| load(0.0));
        let body = match &self.body {
            Body::Seed(x) => Body::Seed(rk4(x, h, |s, x| match &held {
                Some(l) => dynamics::seed(frame, x, l),
                None if bemt => dynamics::seed(frame, x, &stage(s, x.as_slice())),
                None => dynamics::seed(frame, x, &load(s)),
            })),
            Body::Rigid(x) => {
                let (j, j_inv) = (p.inertia(), self.inertia_inverse);
                let mut x = rk4(x, h, |s, x| match &held {
                    Some(l) => dynamics::rigid_body(frame, &j, &j_inv, x, l),
                    None if bemt => {
                        dynamics::rigid_body(frame, &j, &j_inv, x, &stage(s, x.as_slice()))
                    }
                    None => dynamics::rigid_body(frame, &j, &j_inv, x, &load(s)),
                });
                let q = x.fixed_rows::<4>(6).normalize();
                x.fixed_rows_mut::<4>(6).copy_from(&q);
                Body::Rigid(x)
            }
        };
        self.body = body;
        let p = &self.params;
        self.omega = motors.at(h).0;
        if p.ground_contact {
            self.contact_ground(on_ground.then_some((x0, y0)));
        }
        let (theta, psi) = self.pitch_yaw();
        self.angles[1] = theta;
        self.angles[2] = psi;
        self.yaw.update(psi, theta);
    }

    /// One solver step of the body, the motors and the battery together (`electric`): RK4
    /// on the Model Exchange state vector and its derivatives, the inputs held.
    fn electric_step(&mut self, h: f64) {
        let Body::Rigid(b) = &self.body else {
            unreachable!("electric = true is refused with dynamics = seed at initialization");
        };
        let (x0, y0, on_ground) = (b[0], b[1], b[2] == 0.0);
        let mut x = nalgebra::SVector::<f64, { model_exchange::STATES }>::zeros();
        x.fixed_rows_mut::<13>(0).copy_from(b);
        for i in 0..4 {
            x[13 + i] = self.omega[i];
        }
        x[17] = self.battery.0;
        x[18] = self.battery.1;
        let (cmd, throttle, wind) = (self.omega_cmd, self.throttle, self.wind);
        // In Co-Simulation the ground acts after the step, as without the motor model.
        let mut x = rk4(&x, h, |_, x| {
            self.derivatives_with(x, cmd, throttle, wind, false)
        });
        let q = x.fixed_rows::<4>(6).normalize();
        x.fixed_rows_mut::<4>(6).copy_from(&q);
        self.body = Body::Rigid(RigidState::from_iterator(x.iter().take(13).copied()));
        // A rotor does not turn backwards: its ESC does not reverse it.
        self.omega = std::array::from_fn(|i| x[13 + i].max(0.0));
        self.battery = (x[17], x[18]);
        if self.params.ground_contact {
            self.contact_ground(on_ground.then_some((x0, y0)));
        }
        let (theta, psi) = self.pitch_yaw();
        self.angles[1] = theta;
        self.angles[2] = psi;
        self.yaw.update(psi, theta);
        if !self.cut_off && self.params.power.cutoff_margin(self.battery) < 0.0 {
            self.cut_off = true;
        }
    }

    /// The drive at the current states and inputs.
    pub(crate) fn drive_now(&self) -> power::Drive<f64> {
        let mut x = [0.0; model_exchange::STATES];
        x[..13].copy_from_slice(state_slice(&self.body));
        x[13..17].copy_from_slice(&self.omega);
        x[17] = self.battery.0;
        x[18] = self.battery.1;
        self.drive_at(&x, self.omega_cmd, self.throttle, self.wind)
    }

    /// The ground at z = 0 is inelastic and does not let the body slide: a body touching it
    /// keeps z = 0 and loses its downward and horizontal velocity. A body that rested on it
    /// through the whole step (`resting_at`, its x, y before) has not moved sideways either.
    fn contact_ground(&mut self, resting_at: Option<(f64, f64)>) {
        let x = match &mut self.body {
            Body::Seed(x) => x.as_mut_slice(),
            Body::Rigid(x) => x.as_mut_slice(),
        };
        if x[2] < 0.0 || (x[2] == 0.0 && x[5] <= 0.0) {
            if let Some((x0, y0)) = resting_at {
                x[0] = x0;
                x[1] = y0;
            }
            x[2] = 0.0;
            x[3] = 0.0;
            x[4] = 0.0;
            x[5] = x[5].max(0.0);
        }
    }

    /// The air the vehicle flies in, when any aerodynamic effect is on.
    fn air(&self) -> Option<Air> {
        self.air_at(self.wind)
    }

    /// The air with wind `wind` in any scalar; `None` while every aerodynamic effect is off.
    pub(crate) fn air_at<T: nalgebra::RealField + Copy>(&self, wind: [T; 3]) -> Option<Air<T>> {
        (!self.params.aero.is_off()).then(|| Air {
            aero: self.params.aero,
            wind: Vector3::from(wind),
        })
    }

    /// The inertial acceleration in the current state, with the current rotor speeds and
    /// wind; a body resting on the ground (contact on, pressed down) does not accelerate.
    /// (In state `body` with rotor speeds `omega` and wind `wind`.)
    fn acceleration_of(&self, body: &Body, omega: [f64; 4], wind: bus::Wind) -> Vector3<f64> {
        let p = &self.params;
        let a = self.free_acceleration_of(body, omega, wind);
        let x = state_slice(body);
        if p.ground_contact && x[2] <= 0.0 && x[5] <= 0.0 && a.z <= 0.0 {
            Vector3::zeros()
        } else {
            a
        }
    }

    /// The inertial acceleration the current state, rotor speeds and wind give, as if
    /// nothing held the body.
    fn free_acceleration(&self) -> Vector3<f64> {
        self.free_acceleration_of(&self.body, self.omega, self.wind)
    }

    /// [`Quadrotor::free_acceleration`] in state `body` with rotor speeds `omega` and wind
    /// `wind`.
    fn free_acceleration_of(&self, body: &Body, omega: [f64; 4], wind: bus::Wind) -> Vector3<f64> {
        let p = &self.params;
        let load = self.rotor_load(state_slice(body), omega, [0.0; 4], wind);
        match body {
            Body::Seed(x) => dynamics::seed_acceleration(&p.frame, x, &load),
            Body::Rigid(x) => dynamics::rigid_body_acceleration(&p.frame, x, &load),
        }
    }

    /// The ground's event indicator of a Co-Simulation instance (FMI 3.0 lets a master
    /// read every variable, `event_indicator[k]` too): the height while flying, the
    /// upward acceleration while resting, as Model Exchange has it.
    pub(crate) fn ground_indicator(&self) -> f64 {
        let x = state_slice(&self.body);
        if !self.params.ground_contact {
            1.0
        } else if x[2] <= 0.0 && x[5] <= 0.0 {
            self.free_acceleration().z
        } else {
            x[2]
        }
    }

    /// The outputs of the current state.
    fn update_outputs(&mut self) {
        self.update_prompt_outputs();
        self.deferred = None;
        let deferred = self.deferred_outputs(&self.body, self.omega, self.wind);
        self.set_deferred_outputs(deferred);
    }

    /// The outputs of the current state but the [`DEFERRED_OUTPUTS`].
    fn update_prompt_outputs(&mut self) {
        let q = self.attitude();
        let [_, theta, _] = self.angles;
        let x = state_slice(&self.body);
        let o = &mut self.out;
        o.position = [x[0], x[1], x[2]];
        o.velocity = [x[3], x[4], x[5]];
        o.attitude[1] = theta;
        o.attitude[2] = self.yaw.value();
        o.rates = match &self.body {
            Body::Seed(x) => [x[9], x[10], x[11]],
            Body::Rigid(x) => [x[10], x[11], x[12]],
        };
        o.omega = self.omega;
        o.quaternion = [q.w, q.i, q.j, q.k];
        self.update_power_outputs();
    }

    /// Each rotor's thrust and the battery's outputs in the current state.
    fn update_power_outputs(&mut self) {
        let p = &self.params;
        let (thrust, _) = self.rotor_forces(state_slice(&self.body), self.omega, self.wind);
        let mut out = PowerOutputs {
            thrust,
            ..PowerOutputs::default()
        };
        if p.power.electric {
            let d = self.drive_now();
            out.battery_voltage = d.voltage;
            out.battery_current = d.current;
            out.battery_soc = if p.power.battery { self.battery.0 } else { 0.0 };
            out.battery_power = d.voltage * d.current;
        }
        self.power_out = out;
    }

    /// The [`DEFERRED_OUTPUTS`] in state `body` with rotor speeds `omega` and wind `wind`:
    /// the roll, the acceleration and the specific force.
    fn deferred_outputs(
        &self,
        body: &Body,
        omega: [f64; 4],
        wind: bus::Wind,
    ) -> (f64, Vector3<f64>, Vector3<f64>) {
        let a = self.acceleration_of(body, omega, wind);
        let q = attitude_of(body);
        let g = self.params.frame.g;
        let specific = q.inverse_transform_vector(&(a + Vector3::new(0.0, 0.0, g)));
        (roll(body), a, specific)
    }

    fn set_deferred_outputs(&mut self, (phi, a, specific): (f64, Vector3<f64>, Vector3<f64>)) {
        let o = &mut self.out;
        o.attitude[0] = phi;
        o.acceleration = a.into();
        o.specific_force = specific.into();
    }

    /// The attitude quaternion (rigid_body) or the one the Euler angles give (seed).
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        attitude_of(&self.body)
    }

    /// Raw norm of the integrated attitude quaternion (1 in seed mode).
    pub fn quaternion_norm(&self) -> f64 {
        match &self.body {
            Body::Seed(_) => 1.0,
            Body::Rigid(x) => x.fixed_rows::<4>(6).norm(),
        }
    }

    /// Offers the current pose to the telemetry port (opened on first use, also after an
    /// FMU state was restored).
    fn send_telemetry(&mut self, time: f64, force: bool) -> Result<(), String> {
        let port = self.params.telemetry_port;
        if port <= 0 {
            return Ok(());
        }
        if self.telemetry.as_ref().map(Telemetry::port) != Some(port as u16) {
            self.telemetry = Some(Telemetry::open(port as u16)?);
        }
        self.update_outputs();
        let o = &self.out;
        let frame = Frame {
            time,
            position: o.position,
            attitude: o.attitude,
            omega: o.omega,
            thrust: self.power_out.thrust,
            battery: [
                self.power_out.battery_voltage,
                self.power_out.battery_current,
                self.power_out.battery_soc,
            ],
        };
        if let Some(t) = &mut self.telemetry {
            t.offer(&frame, force);
        }
        Ok(())
    }

    /// Body rates as a vector.
    pub fn body_rates(&self) -> Vector3<f64> {
        Vector3::from(self.out.rates)
    }
}

/// Whether every value is finite: `v * 0.0` is NaN exactly for an infinite or NaN `v`,
/// and a sum is NaN exactly when a term is (one multiply and add per value, no branch).
#[inline]
fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(0.0, |sum, v| sum + v * 0.0) == 0.0
}

/// [`Quadrotor::attitude`] of state `body`.
fn attitude_of(body: &Body) -> UnitQuaternion<f64> {
    match body {
        Body::Seed(x) => UnitQuaternion::from_euler_angles(x[6], x[7], x[8]),
        Body::Rigid(x) => {
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(x[6], x[7], x[8], x[9]))
        }
    }
}

fn state_slice(body: &Body) -> &[f64] {
    match body {
        Body::Seed(x) => x.as_slice(),
        Body::Rigid(x) => x.as_slice(),
    }
}

impl Model for Quadrotor {
    const INFO: ModelInfo = ModelInfo {
        directional_derivatives: true,
        fmu_state: true,
        model_exchange: Some(ModelExchange {
            event_indicators: model_exchange::EVENT_INDICATORS,
            sampled: false,
        }),
        model_name: "Quadrotor",
        model_identifier: "Quadrotor",
        description: "Quadrotor drone plant after the seed paper (Table 1): rotor-speed inputs, \
                      pose outputs; seed equations or full rigid-body dynamics",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut model = Quadrotor {
            params: Parameters::default(),
            omega_cmd: [0.0; 4],
            wind: [0.0; 3],
            throttle: [0.0; 4],
            power_out: PowerOutputs::default(),
            battery: (1.0, 0.0),
            cut_off: false,
            resources: None,
            out: Outputs::default(),
            body: Body::Rigid(RigidState::zeros()),
            omega: [0.0; 4],
            yaw: ContinuousYaw::new(0.0),
            angles: [0.0; 3],
            inertia_inverse: Matrix3::identity(),
            me: model_exchange::Continuous::default(),
            deferred: None,
            telemetry: None,
            pacer: Pacer::new(),
        };
        model.start().expect("the default parameters are valid");
        model.update_outputs();
        model
    }

    fn validate(&self) -> Result<(), ModelError> {
        self.params.inertia_inverse()?;
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, log: &Logger) -> Result<(), ModelError> {
        let p = &self.params;
        let f = &p.frame;
        if p.dynamics() == Dynamics::Seed && (p.jxy != 0.0 || p.jxz != 0.0 || p.jyz != 0.0) {
            log.warning(
                "dynamics = seed uses Jx, Jy, Jz only; the products of inertia are ignored",
            );
        }
        if f.jx + f.jy < f.jz || f.jy + f.jz < f.jx || f.jz + f.jx < f.jy {
            log.warning(&format!(
                "Jx = {}, Jy = {}, Jz = {} violate the triangle inequality no rigid body can break",
                f.jx, f.jy, f.jz
            ));
        }
        let power = &p.power;
        if power.electric {
            if p.dynamics() == Dynamics::Seed {
                return Err(
                    "electric = true integrates the motors with the rigid body: it needs \
                            dynamics = rigid_body"
                        .into(),
                );
            }
            if p.rotor_inertia <= 0.0 {
                return Err(
                    "electric = true needs rotor_inertia > 0: the motors turn the rotors' \
                            inertia against the propellers' torque (e.g. 3e-5 kg m2 for a 10-inch \
                            propeller and its motor's rotor)"
                        .into(),
                );
            }
        }
        if power.bemt && p.aero.translational_lift != 0.0 {
            log.warning(
                "bemt = true gives the thrust in edgewise flow itself; translational_lift adds \
                 to it twice",
            );
        }
        let resources = self.resources.clone();
        self.params.power.prepare(resources.as_deref())?;
        self.start()?;
        self.export_states();
        self.telemetry = None;
        self.pacer = Pacer::new();
        // Wall-clock pacing counts from the end of initialization.
        self.pacer.wait(start_time, self.params.realtime_factor)?;
        self.send_telemetry(start_time, true)?;
        Ok(())
    }

    fn set_resources(&mut self, dir: &std::path::Path) {
        self.resources = Some(dir.to_path_buf());
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        let was_cut = self.cut_off;
        let max = self.params.max_solver_step;
        // A step no longer than the solver's is one solver step (what the ceiling of
        // step / max in (0, 1] gives, without the call to `ceil`).
        let substeps = if step <= max {
            1.0
        } else {
            (step / max).ceil().max(1.0)
        };
        if substeps > 1e7 {
            return Err(format!(
                "a step of {step} s would need {substeps} solver steps of max_solver_step = {} s",
                self.params.max_solver_step
            )
            .into());
        }
        let h = step / substeps;
        for _ in 0..substeps as u64 {
            self.solver_step(h);
        }
        if self.cut_off && !was_cut {
            log.warning(&format!(
                "t = {:.3} s: the battery fell below its cut-off ({} V per cell); the ESCs cut \
                 the motors off",
                time + step,
                self.params.power.cutoff
            ));
        }
        if !all_finite(state_slice(&self.body)) {
            return Err(
                "the state became non-finite (NaN or Inf); check the parameters and inputs".into(),
            );
        }
        self.pacer.wait(time + step, self.params.realtime_factor)?;
        if self.params.telemetry_port > 0 {
            self.send_telemetry(time + step, false)?;
        }
        Ok(())
    }

    fn set_model_exchange(&mut self, exchange: bool) {
        self.me.active = exchange;
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.follow_commands();
        self.update_outputs();
        Ok(())
    }

    const DEFERRED_OUTPUTS: &'static [&'static str] = DEFERRED_OUTPUTS;

    fn calculate_prompt_outputs(&mut self) -> Result<(), ModelError> {
        self.follow_commands();
        self.update_prompt_outputs();
        self.deferred = Some(DeferredFrom {
            body: self.body.clone(),
            omega: self.omega,
            wind: self.wind,
        });
        Ok(())
    }

    fn calculate_deferred_outputs(&mut self) {
        if let Some(d) = self.deferred.take() {
            let deferred = self.deferred_outputs(&d.body, d.omega, d.wind);
            self.set_deferred_outputs(deferred);
        }
    }

    fn states_set(&mut self) {
        self.import_states();
    }

    fn derivatives(&mut self) -> Result<(), ModelError> {
        Ok(self.exchange_derivatives()?)
    }

    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), ModelError> {
        self.exchange_event_indicators(z);
        Ok(())
    }

    fn update_discrete_states(&mut self, _time: f64, _log: &Logger) -> Result<bool, ModelError> {
        Ok(self.exchange_events())
    }

    fn completed_integrator_step(&mut self) {
        self.exchange_step_done();
    }

    fn directional_derivative(&self, direction: &Self, exchange: bool) -> Result<Self, ModelError> {
        Ok(self.exact_directional(direction, exchange)?)
    }
}
