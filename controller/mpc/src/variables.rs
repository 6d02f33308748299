//! The Mpc's variable table: the drop-in ports (with jerk), the solve diagnostics, the
//! horizon, weights and limits, the attitude loop, the vehicle constants.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};
use shared::ports::{Options, join, port_variables, vehicle_variables};
use shared::{Deps, OutputDeps};

use crate::Mpc;

type V = Variable<Mpc>;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

// The QP couples the three axes (the tilt constraints), so every translational input
// reaches every correction; the attitude loop adds its own inputs.
const TRANSLATIONAL: [&str; 15] = [
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "ax_ref", "ay_ref", "az_ref", "x",
    "y", "z", "vx", "vy", "vz",
];
const DESIRED: &[&str] = &join::<16>(&TRANSLATIONAL, &["psi_ref"]);
const THRUST: &[&str] = &join::<17>(&TRANSLATIONAL, &["phi", "theta"]);
const ROLL: &[&str] = &join::<22>(
    &TRANSLATIONAL,
    &["psi_ref", "jx_ref", "jy_ref", "phi", "p", "q", "r"],
);
const PITCH: &[&str] = &join::<22>(
    &TRANSLATIONAL,
    &["psi_ref", "jx_ref", "jy_ref", "theta", "p", "q", "r"],
);
const YAW: &[&str] = &["psi_ref", "psi", "p", "q", "r"];
const ALL: &[&str] = &join::<24>(
    &TRANSLATIONAL,
    &[
        "psi_ref", "jx_ref", "jy_ref", "phi", "theta", "psi", "p", "q", "r",
    ],
);
const PARAMETERS: &[&str] = &[
    "horizon",
    "prediction_step",
    "q_position",
    "q_velocity",
    "r_acceleration",
    "thrust_min",
    "thrust_max",
    "max_tilt",
    "attitude_frequency",
    "attitude_damping",
    "yaw_frequency",
    "yaw_damping",
    "m",
    "g",
    "Jx",
    "Jy",
    "Jz",
    "kb",
    "kd",
    "l",
    "omega_max",
];

const DEPS: OutputDeps = OutputDeps {
    omega_cmd: Deps {
        inputs: ALL,
        initially: PARAMETERS,
    },
    u: [
        Deps {
            inputs: THRUST,
            initially: PARAMETERS,
        },
        Deps {
            inputs: ROLL,
            initially: PARAMETERS,
        },
        Deps {
            inputs: PITCH,
            initially: PARAMETERS,
        },
        Deps {
            inputs: YAW,
            initially: PARAMETERS,
        },
    ],
    phi_des: Deps {
        inputs: DESIRED,
        initially: PARAMETERS,
    },
    theta_des: Deps {
        inputs: DESIRED,
        initially: PARAMETERS,
    },
};

const OPTIONS: Options = Options {
    jerk: true,
    inertia: true,
};

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut rows = port_variables(&DEPS, OPTIONS);
    rows.extend([
        // A wall-clock measurement, not a function of the inputs: no dependencies.
        V::output("solve_time", SECOND, "Wall-clock time of the last QP solve (0 when measure_solve_time is false)", field!(report.solve_time)).within(NonNegative).discrete().initially_depends_on(&["measure_solve_time"]),
        V::integer_parameter("horizon", Range(1.0, 500.0), "Prediction horizon N, in prediction steps", field!(params.horizon)),
        V::parameter("prediction_step", unit(SECOND), Positive, "Length of one prediction step (horizon N x prediction_step is the preview time)", field!(params.prediction_step)),
        V::parameter("control_period", unit(SECOND), Positive, "The QP is solved every control_period (at the first communication point at or after it); its first move is held in between", field!(params.control_period)).tunable(),
        V::parameter("q_position", unit(PER_METER2), Positive, "Stage weight on each predicted position error", field!(params.q_position)),
        V::parameter("q_velocity", unit(SECOND2_PER_METER2), NonNegative, "Stage weight on each predicted velocity error", field!(params.q_velocity)),
        V::parameter("r_acceleration", unit(SECOND4_PER_METER2), Positive, "Weight on each correction to the reference acceleration", field!(params.r_acceleration)),
        V::parameter("thrust_min", unit(NEWTON), NonNegative, "Least total thrust the QP may plan (at level attitude)", field!(params.thrust_min)).tunable(),
        V::parameter("thrust_max", unit(NEWTON), Positive, "Largest total thrust the QP may plan (at level attitude)", field!(params.thrust_max)).tunable(),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, HALF_PI), "Tilt constraint |a_x|, |a_y| <= tan(max_tilt)(g + a_z) in the QP, and the limit on the desired roll and pitch", field!(params.max_tilt)),
        V::parameter("attitude_frequency", unit(PER_SECOND), Positive, "Natural frequency of the roll and pitch loops", field!(params.attitude_frequency)).tunable(),
        V::parameter("attitude_damping", unit(ONE), Positive, "Damping ratio of the roll and pitch loops", field!(params.attitude_damping)).tunable(),
        V::parameter("yaw_frequency", unit(PER_SECOND), Positive, "Natural frequency of the yaw loop", field!(params.yaw_frequency)).tunable(),
        V::parameter("yaw_damping", unit(ONE), Positive, "Damping ratio of the yaw loop", field!(params.yaw_damping)).tunable(),
        V::parameter("ki", unit(PER_SECOND3), NonNegative, "Integral gain: acceleration per m.s of integrated position error (offset-free tracking)", field!(params.ki)).tunable(),
        V::parameter("integral_limit", unit(METER_SECOND), NonNegative, "Anti-windup: bound on each component of the position-error integral", field!(params.integral_limit)).tunable(),
        V::parameter("integral_zone", unit(METER), NonNegative, "Conditional integration: a position-error component larger than this is not integrated", field!(params.integral_zone)).tunable(),
        V::boolean_parameter("measure_solve_time", "Measure the wall-clock time of each solve into solve_time (false: solve_time = 0, every output reproducible bit for bit)", field!(params.measure_solve_time)).tunable(),
    ]);
    rows.extend(vehicle_variables(OPTIONS));
    rows
}
