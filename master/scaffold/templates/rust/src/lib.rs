//! `{{NAME}}`: a drop-in controller for quadfmu, made by `quadfmu new controller {{NAME}}`.
//!
//! The ports are quadfmu's drop-in controller ports (`shared::ports`): the reference
//! (Trajectory's outputs) and the measured state (Quadrotor's outputs) in, the rotor speed
//! commands `omega_cmd[1..4]` out (with the diagnostics `u1..u4`, `phi_des`, `theta_des`),
//! the vehicle constants the law assumes (`m, g, Jx, Jy, Jz, kb, kd, l, omega_max`) as
//! parameters. Your law goes in [`{{NAME}}::compute`]; it starts as a cascaded PD
//! (position → desired tilt and thrust → attitude → moments → the exact inverse mixer)
//! that flies the seed circle.

use serde::{Deserialize, Serialize};

use fmu::model_description::units::*;
use fmu::model_description::{Check, DefaultExperiment, ModelExchange, ModelInfo, Variable};
use fmu::{Logger, Model, ModelError, field};
use shared::attitude::{euler_moments, thrust_for, tilt_for};
use shared::ports::{
    MEASURED_INPUTS, Options, REFERENCE_INPUTS, port_variables, vehicle_variables,
};
use shared::{Deps, DropIn, OutputDeps, Ports, mixer};

/// The gains of the law: second-order error dynamics `ë = −kp·e − kd·ė` per channel.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Gains {
    pub kp_xy: f64,
    pub kd_xy: f64,
    pub kp_z: f64,
    pub kd_z: f64,
    pub kp_attitude: f64,
    pub kd_attitude: f64,
    pub kp_yaw: f64,
    pub kd_yaw: f64,
}

/// Everything the FMU holds: the ports and the law's own parameters (and any state it
/// keeps between steps: add fields here; FMU states serialize the whole struct).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct {{NAME}} {
    pub ports: Ports,
    pub gains: Gains,
    /// Limit on the desired roll and pitch (rad).
    pub max_tilt: f64,
}

impl DropIn for {{NAME}} {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl {{NAME}} {
    /// THE LAW: from `self.ports.reference` and `self.ports.measured` (and the vehicle
    /// constants in `self.ports.vehicle`) to `self.ports.out`. Replace the body with your
    /// own; keep the end (`mixer::mix`, or set `out.omega_cmd` yourself, in rad/s).
    pub fn compute(&mut self) {
        let p = &self.ports;
        let (r, y, f) = (&p.reference, &p.measured, &p.vehicle.frame);
        let k = &self.gains;
        // Position: the acceleration to command (feed-forward plus PD on the error).
        let e = |i: usize| r.position[i] - y.position[i];
        let e_dot = |i: usize| r.velocity[i] - y.velocity[i];
        let ax = r.acceleration[0] + k.kp_xy * e(0) + k.kd_xy * e_dot(0);
        let ay = r.acceleration[1] + k.kp_xy * e(1) + k.kd_xy * e_dot(1);
        let az = r.acceleration[2] + k.kp_z * e(2) + k.kd_z * e_dot(2);
        // The tilt that points the thrust there, limited; the thrust for the vertical part.
        let (phi_d, theta_d) = tilt_for(ax, ay, r.psi, f.g);
        let (phi_d, theta_d) = (
            phi_d.clamp(-self.max_tilt, self.max_tilt),
            theta_d.clamp(-self.max_tilt, self.max_tilt),
        );
        let [phi, theta, psi] = y.attitude;
        let [pr, qr, rr] = y.rates;
        let u1 = thrust_for(f.m, f.g, az, phi, theta);
        // Attitude: PD on the angles (the yaw error wrapped to ±π), through the plant's
        // Euler equations to moments.
        let yaw_error = (r.psi - psi).sin().atan2((r.psi - psi).cos());
        let accel = [
            k.kp_attitude * (phi_d - phi) - k.kd_attitude * pr,
            k.kp_attitude * (theta_d - theta) - k.kd_attitude * qr,
            k.kp_yaw * yaw_error - k.kd_yaw * rr,
        ];
        let [u2, u3, u4] = euler_moments(f, accel, y.rates);
        // Rotor speeds through the exact inverse of the rotor map, clamped to [0, omega_max].
        self.ports.out = mixer::mix(&self.ports.vehicle, [u1, u2, u3, u4], phi_d, theta_d);
    }
}

impl Model for {{NAME}} {
    const INFO: ModelInfo = ModelInfo {
        model_name: "{{NAME}}",
        // The FMU's file name and its binary's: {{NAME}}.fmu.
        model_identifier: "{{NAME}}",
        description: "{{NAME}}: a drop-in controller for quadfmu",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
        // Model Exchange too: a sampled-data model, one step per time event.
        model_exchange: Some(ModelExchange::SAMPLED),
        directional_derivatives: false,
        fmu_state: true,
    };

    fn variables() -> Vec<Variable<Self>> {
        variables()
    }

    fn new() -> Self {
        let mut c = {{NAME}} {
            ports: Ports::default(),
            gains: Gains {
                kp_xy: 9.0,
                kd_xy: 6.0,
                kp_z: 9.0,
                kd_z: 6.0,
                kp_attitude: 400.0,
                kd_attitude: 40.0,
                kp_yaw: 16.0,
                kd_yaw: 8.0,
            },
            max_tilt: 0.6,
        };
        c.compute();
        c
    }

    fn validate(&self) -> Result<(), ModelError> {
        shared::ports::check_tilt(self.max_tilt)
    }

    fn initialize(&mut self, _start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        Ok(())
    }

    /// Feed-through: the law runs in `calculate_outputs`, so the commands answer the
    /// inputs of the same instant. A law with memory (integrals, filters) advances it
    /// here, over `[time, time + step]`.
    fn do_step(&mut self, _time: f64, _step: f64, _log: &Logger) -> Result<(), ModelError> {
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.compute();
        self.ports.check_outputs()
    }
}

fmu::export_fmu!({{NAME}});

/// Every input: what each output may depend on at once (feed-through). A law that reads
/// fewer inputs may say so; more than it reads is safe.
const INPUTS: [&str; 22] = shared::ports::join(&REFERENCE_INPUTS, &MEASURED_INPUTS);
/// Every parameter: what the first outputs may depend on.
#[rustfmt::skip]
const PARAMETERS: &[&str] = &[
    "kp_xy", "kd_xy", "kp_z", "kd_z", "kp_attitude", "kd_attitude", "kp_yaw", "kd_yaw",
    "max_tilt", "m", "g", "Jx", "Jy", "Jz", "kb", "kd", "l", "omega_max",
];
const ALL: Deps = Deps {
    inputs: &INPUTS,
    initially: PARAMETERS,
};
const DEPS: OutputDeps = OutputDeps {
    omega_cmd: ALL,
    u: [ALL; 4],
    phi_des: ALL,
    theta_des: ALL,
};
/// The jerk inputs (`jx_ref, …`) for laws with jerk feed-forward; `Jx, Jy, Jz` as
/// parameters for laws that model the rotational dynamics.
const OPTIONS: Options = Options {
    jerk: false,
    inertia: true,
};

/// The variable table: the drop-in ports, the law's parameters, the vehicle constants.
/// Add a parameter: a field above, a row here (its name, unit, range, description).
#[rustfmt::skip]
fn variables() -> Vec<Variable<{{NAME}}>> {
    use Check::*;
    type V = Variable<{{NAME}}>;
    let unit = Some;
    let mut rows = port_variables(&DEPS, OPTIONS);
    rows.extend([
        V::parameter("kp_xy", unit(PER_SECOND2), NonNegative, "Position gain of x and y", field!(gains.kp_xy)).tunable(),
        V::parameter("kd_xy", unit(PER_SECOND), NonNegative, "Velocity gain of x and y", field!(gains.kd_xy)).tunable(),
        V::parameter("kp_z", unit(PER_SECOND2), NonNegative, "Position gain of z", field!(gains.kp_z)).tunable(),
        V::parameter("kd_z", unit(PER_SECOND), NonNegative, "Velocity gain of z", field!(gains.kd_z)).tunable(),
        V::parameter("kp_attitude", unit(PER_SECOND2), NonNegative, "Angle gain of roll and pitch", field!(gains.kp_attitude)).tunable(),
        V::parameter("kd_attitude", unit(PER_SECOND), NonNegative, "Rate gain of roll and pitch", field!(gains.kd_attitude)).tunable(),
        V::parameter("kp_yaw", unit(PER_SECOND2), NonNegative, "Angle gain of yaw", field!(gains.kp_yaw)).tunable(),
        V::parameter("kd_yaw", unit(PER_SECOND), NonNegative, "Rate gain of yaw", field!(gains.kd_yaw)).tunable(),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, std::f64::consts::FRAC_PI_2), "Limit on the desired roll and pitch; 0 < max_tilt < pi/2", field!(max_tilt)).tunable(),
    ]);
    rows.extend(vehicle_variables(OPTIONS));
    rows
}
