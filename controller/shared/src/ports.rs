//! The drop-in interface every controller FMU has, so an SSP swaps one for another by
//! name: the reference (Trajectory's outputs) and the measured state (Quadrotor's outputs)
//! in; `omega_cmd[1..4]` (Quadrotor's inputs) and the diagnostics `u1..u4`, `phi_des`,
//! `theta_des` out; the vehicle constants the law assumes as parameters.

use serde::{Deserialize, Serialize};

use airframe::Airframe;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Field, Kind, Variable};

/// The reference (the Trajectory's outputs): position, velocity, acceleration, jerk, yaw.
pub use bus::Reference;

/// The plant's measured state (the Quadrotor's or the Ekf's outputs): a controller reads
/// its position, attitude (ZYX Euler), inertial velocity and body rates.
pub type Measurement = bus::State;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    pub omega_cmd: bus::RotorCommand,
    /// Requested thrust and moments (before the rotor limits).
    pub u: [f64; 4],
    pub phi_des: f64,
    pub theta_des: f64,
}

/// The vehicle constants a controller assumes (nominal: they need not be the plant's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    pub frame: Airframe,
    pub omega_max: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            frame: airframe::TABLE1,
            omega_max: 1000.0,
        }
    }
}

impl Vehicle {
    /// The diagonal inertia matrix.
    pub fn inertia(&self) -> nalgebra::Matrix3<f64> {
        let f = &self.frame;
        nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(f.jx, f.jy, f.jz))
    }
}

/// Everything on a controller's ports.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Ports {
    pub reference: Reference,
    pub measured: Measurement,
    pub out: Outputs,
    pub vehicle: Vehicle,
}

impl Ports {
    /// The outputs, each a number — or why not: the inputs are beyond what the law can
    /// compute in floating point (errors near 1e308 overflow), and the step says so
    /// instead of handing a master NaN or inf with an OK.
    pub fn check_outputs(&self) -> Result<(), fmu::ModelError> {
        let o = &self.out;
        let named = [
            ("omega_cmd[1]", o.omega_cmd[0]),
            ("omega_cmd[2]", o.omega_cmd[1]),
            ("omega_cmd[3]", o.omega_cmd[2]),
            ("omega_cmd[4]", o.omega_cmd[3]),
            ("u1", o.u[0]),
            ("u2", o.u[1]),
            ("u3", o.u[2]),
            ("u4", o.u[3]),
            ("phi_des", o.phi_des),
            ("theta_des", o.theta_des),
        ];
        let Some((name, x)) = named.iter().find(|(_, x)| !x.is_finite()) else {
            return Ok(());
        };
        // Every input as its row reads it, so the names are the bus's.
        let mut ports = self.clone();
        let inputs = port_rows::<Ports>(Options {
            jerk: true,
            inertia: false,
        })
        .into_iter()
        .filter_map(|v| match v.kind {
            Kind::Real { field, .. } => Some((v.name, *(field.access)(&mut ports))),
            _ => None,
        });
        let Some((input, value)) = inputs.max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) else {
            return Err(format!("{name} = {x}: the outputs would not be numbers").into());
        };
        Err(format!(
            "{name} = {x}: the control law overflows on inputs this large (the largest: \
             {input} = {value:e}); the outputs would not be numbers"
        )
        .into())
    }
}

/// A controller with the drop-in ports.
pub trait DropIn {
    fn ports(&mut self) -> &mut Ports;
}

/// What one output depends on: inputs (and, in Initialization Mode, parameters) by name.
#[derive(Debug, Clone, Copy)]
pub struct Deps {
    pub inputs: &'static [&'static str],
    pub initially: &'static [&'static str],
}

/// The dependencies of the ten outputs, read off the control law.
#[derive(Debug, Clone, Copy)]
pub struct OutputDeps {
    pub omega_cmd: Deps,
    pub u: [Deps; 4],
    pub phi_des: Deps,
    pub theta_des: Deps,
}

/// The input names in the order of the variable table: the bus's.
pub use bus::{
    JERK_NAMES as JERK_INPUTS, KINEMATICS_NAMES as MEASURED_INPUTS,
    REFERENCE_NAMES as REFERENCE_INPUTS,
};

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// Which optional ports a controller has.
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Inputs `jx_ref, jy_ref, jz_ref` (for laws with jerk feed-forward).
    pub jerk: bool,
    /// Parameters `Jx, Jy, Jz` (for laws that model the rotational dynamics).
    pub inertia: bool,
}

/// The rows of the drop-in ports: inputs, then outputs.
#[rustfmt::skip]
pub fn port_variables<M: DropIn>(deps: &OutputDeps, options: Options) -> Vec<Variable<M>> {
    macro_rules! port {
        ($($path:tt)+) => { Field::new(|m: &mut M| &mut m.ports().$($path)+) };
    }
    type V<M> = Variable<M>;
    let mut rows: Vec<V<M>> = port_rows(options).into_iter().collect();
    // Outputs: sampled, held over the step, fed through from the inputs
    let command = bus::outputs::<M, CommandOut>(&["omega_cmd"]).describe(&[
        ("omega_cmd[1]", "Rotor 1 speed command"),
        ("omega_cmd[2]", "Rotor 2 speed command"),
        ("omega_cmd[3]", "Rotor 3 speed command"),
        ("omega_cmd[4]", "Rotor 4 speed command"),
    ]);
    rows.extend(command.map(|v| v.within(Check::NonNegative).discrete().depends_on(deps.omega_cmd.inputs).initially_depends_on(deps.omega_cmd.initially)));
    rows.extend([
        V::output("u1", NEWTON, "Total thrust command u1", port!(out.u[0])).discrete().depends_on(deps.u[0].inputs).initially_depends_on(deps.u[0].initially),
        V::output("u2", NEWTON_METER, "Roll moment command u2", port!(out.u[1])).discrete().depends_on(deps.u[1].inputs).initially_depends_on(deps.u[1].initially),
        V::output("u3", NEWTON_METER, "Pitch moment command u3", port!(out.u[2])).discrete().depends_on(deps.u[2].inputs).initially_depends_on(deps.u[2].initially),
        V::output("u4", NEWTON_METER, "Yaw moment command u4", port!(out.u[3])).discrete().depends_on(deps.u[3].inputs).initially_depends_on(deps.u[3].initially),
        V::output("phi_des", RADIAN, "Desired roll angle", port!(out.phi_des)).within(Check::Range(-HALF_PI, HALF_PI)).discrete().depends_on(deps.phi_des.inputs).initially_depends_on(deps.phi_des.initially),
        V::output("theta_des", RADIAN, "Desired pitch angle", port!(out.theta_des)).within(Check::Range(-HALF_PI, HALF_PI)).discrete().depends_on(deps.theta_des.inputs).initially_depends_on(deps.theta_des.initially),
    ]);
    rows
}

/// Where the drop-in ports keep the bus's messages.
pub struct ReferenceIn;
pub struct MeasuredIn;
pub struct CommandOut;

impl<M: DropIn> bus::Port<M> for ReferenceIn {
    type Message = bus::Reference;
    const AT: Field<M, bus::Reference> = Field::new(|m: &mut M| &mut m.ports().reference);
}

impl<M: DropIn> bus::Port<M> for MeasuredIn {
    type Message = bus::State;
    const AT: Field<M, bus::State> = Field::new(|m: &mut M| &mut m.ports().measured);
}

impl<M: DropIn> bus::Port<M> for CommandOut {
    type Message = bus::RotorCommand;
    const AT: Field<M, bus::RotorCommand> = Field::new(|m: &mut M| &mut m.ports().out.omega_cmd);
}

impl DropIn for Ports {
    fn ports(&mut self) -> &mut Ports {
        self
    }
}

/// The input rows: the reference (with `options.jerk` its jerk) and the measured
/// kinematics, from the bus, worded as a controller reads them.
#[rustfmt::skip]
fn port_rows<M: DropIn>(options: Options) -> Vec<Variable<M>> {
    let mut rows: Vec<Variable<M>> = bus::inputs::<M, ReferenceIn>(&["position", "velocity", "acceleration", "psi"])
        .describe(&[
            ("ax_ref", "Reference acceleration x (feed-forward)"),
            ("ay_ref", "Reference acceleration y (feed-forward)"),
            ("az_ref", "Reference acceleration z (feed-forward)"),
        ])
        .into_iter()
        .collect();
    if options.jerk {
        rows.extend(bus::inputs::<M, ReferenceIn>(&["jerk"]).describe(&[
            ("jx_ref", "Reference jerk x (feed-forward of the body rates)"),
            ("jy_ref", "Reference jerk y (feed-forward of the body rates)"),
            ("jz_ref", "Reference jerk z (feed-forward of the body rates)"),
        ]));
    }
    rows.extend(bus::inputs::<M, MeasuredIn>(&["position", "attitude", "velocity", "rates"]).describe(&[
        ("x", "Measured position x"),
        ("y", "Measured position y"),
        ("z", "Measured altitude z"),
        ("phi", "Measured roll angle"),
        ("theta", "Measured pitch angle"),
        ("psi", "Measured yaw angle"),
        ("vx", "Measured velocity x (inertial)"),
        ("vy", "Measured velocity y (inertial)"),
        ("vz", "Measured velocity z (inertial)"),
        ("p", "Measured roll rate"),
        ("q", "Measured pitch rate"),
        ("r", "Measured yaw rate"),
    ]));
    rows
}

/// The rows of the vehicle constants: `m, g, kb, kd, l, omega_max` and, with
/// `options.inertia`, `Jx, Jy, Jz`.
#[rustfmt::skip]
pub fn vehicle_variables<M: DropIn>(options: Options) -> Vec<Variable<M>> {
    use Check::*;
    macro_rules! port {
        ($($path:tt)+) => { Field::new(|m: &mut M| &mut m.ports().$($path)+) };
    }
    type V<M> = Variable<M>;
    let unit = Some;
    let mut rows = vec![
        V::parameter("m", unit(KILOGRAM), Positive, "Vehicle mass", port!(vehicle.frame.m)),
        V::parameter("g", unit(METER_PER_SECOND2), NonNegative, "Gravitational acceleration", port!(vehicle.frame.g)),
    ];
    if options.inertia {
        rows.extend([
            V::parameter("Jx", unit(KILOGRAM_METER2), Positive, "Moment of inertia about the body x axis", port!(vehicle.frame.jx)),
            V::parameter("Jy", unit(KILOGRAM_METER2), Positive, "Moment of inertia about the body y axis", port!(vehicle.frame.jy)),
            V::parameter("Jz", unit(KILOGRAM_METER2), Positive, "Moment of inertia about the body z axis", port!(vehicle.frame.jz)),
        ]);
    }
    rows.extend([
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "Thrust coefficient: F_i = kb*omega_i^2", port!(vehicle.frame.kb)),
        V::parameter("kd", unit(TORQUE_COEFFICIENT), Positive, "Drag-torque coefficient: T_i = kd*omega_i^2", port!(vehicle.frame.kd)),
        V::parameter("l", unit(METER), Positive, "Rotor moment arm about the body x and y axes", port!(vehicle.frame.l)),
        V::parameter("omega_max", unit(ROTOR_SPEED), Positive, "Largest rotor speed command", port!(vehicle.omega_max)),
    ]);
    rows
}

/// `0 < max_tilt < π/2`, the range every tilt limit must be in.
pub fn check_tilt(max_tilt: f64) -> Result<(), fmu::ModelError> {
    if max_tilt > 0.0 && max_tilt < HALF_PI {
        Ok(())
    } else {
        Err(format!("max_tilt = {max_tilt} must be below pi/2 and above 0").into())
    }
}

/// `a` then `b`, as a constant (for dependency lists built from shared parts); `N` must
/// be their total length (checked at compile time where used in a constant).
pub const fn join<const N: usize>(a: &[&'static str], b: &[&'static str]) -> [&'static str; N] {
    assert!(a.len() + b.len() == N, "join: N is not the total length");
    let mut out = [""; N];
    let mut i = 0;
    while i < a.len() {
        out[i] = a[i];
        i += 1;
    }
    while i < N {
        out[i] = b[i - a.len()];
        i += 1;
    }
    out
}

/// The dependencies of a cascaded law with jerk feed-forward and the plant's Euler
/// equations in the attitude loop (SlidingMode, Backstepping): desired tilt from the
/// horizontal channels, thrust from the vertical one and the tilt, each moment from its
/// angle, the desired angle and the rates (gyroscopic terms). In Initialization Mode
/// every output may depend on every parameter in `parameters`.
pub const fn law_deps(parameters: &'static [&'static str]) -> OutputDeps {
    const HORIZONTAL: [&str; 11] = [
        "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref", "psi_ref", "x", "y", "vx", "vy",
    ];
    const ROLL: [&str; 17] = join(&HORIZONTAL, &["jx_ref", "jy_ref", "phi", "p", "q", "r"]);
    const PITCH: [&str; 17] = join(&HORIZONTAL, &["jx_ref", "jy_ref", "theta", "p", "q", "r"]);
    const THRUST: [&str; 7] = ["z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta"];
    const YAW: [&str; 5] = ["psi_ref", "psi", "p", "q", "r"];
    const ALL: [&str; 24] = join(
        &HORIZONTAL,
        &[
            "jx_ref", "jy_ref", "z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta", "psi", "p",
            "q", "r",
        ],
    );
    OutputDeps {
        omega_cmd: Deps {
            inputs: &ALL,
            initially: parameters,
        },
        u: [
            Deps {
                inputs: &THRUST,
                initially: parameters,
            },
            Deps {
                inputs: &ROLL,
                initially: parameters,
            },
            Deps {
                inputs: &PITCH,
                initially: parameters,
            },
            Deps {
                inputs: &YAW,
                initially: parameters,
            },
        ],
        phi_des: Deps {
            inputs: &HORIZONTAL,
            initially: parameters,
        },
        theta_des: Deps {
            inputs: &HORIZONTAL,
            initially: parameters,
        },
    }
}
