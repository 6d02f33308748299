//! The CascadedPid's variable table. Input names equal the Trajectory's and the
//! Quadrotor's output names, so connections are made by name (docs/conventions.md).

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};
use shared::ports::{Options, join, port_variables, vehicle_variables};
use shared::{Deps, OutputDeps};

use crate::CascadedPid;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

type V = Variable<CascadedPid>;

// What each output depends on, read off the control law (`CascadedPid::compute`).
/// The position loop: desired roll and pitch.
const POSITION_LOOP: [&str; 11] = [
    "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref", "psi_ref", "x", "y", "vx", "vy",
];
const ROLL_LOOP: &[&str] = &join::<13>(&POSITION_LOOP, &["phi", "p"]);
const PITCH_LOOP: &[&str] = &join::<13>(&POSITION_LOOP, &["theta", "q"]);
const ALTITUDE_LOOP: &[&str] = &["z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta"];
const YAW_LOOP: &[&str] = &["psi_ref", "psi", "r"];
/// The mixer needs all four: every input.
const MIXER: &[&str] = &[
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "ax_ref", "ay_ref", "az_ref",
    "psi_ref", "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
];
// In Initialization Mode also the gains and constants (the integrals start at zero, so
// the integral gains and limits do not enter).
const POSITION_GAINS: [&str; 7] = [
    "kp_x",
    "kd_x",
    "kp_y",
    "kd_y",
    "accel_feedforward",
    "max_tilt",
    "g",
];
const ROLL_GAINS: &[&str] = &join::<10>(
    &POSITION_GAINS,
    &["kp_phi", "kd_phi", "derivative_on_measurement"],
);
const PITCH_GAINS: &[&str] = &join::<10>(
    &POSITION_GAINS,
    &["kp_theta", "kd_theta", "derivative_on_measurement"],
);
const ALTITUDE_GAINS: &[&str] = &["kp_z", "kd_z", "m", "g"];
const YAW_GAINS: &[&str] = &["kp_psi", "kd_psi", "derivative_on_measurement"];
const MIXER_GAINS: &[&str] = &join::<21>(
    ROLL_GAINS,
    &[
        "kp_theta",
        "kd_theta",
        "kp_z",
        "kd_z",
        "m",
        "kp_psi",
        "kd_psi",
        "kb",
        "kd",
        "l",
        "omega_max",
    ],
);

const DEPS: OutputDeps = OutputDeps {
    omega_cmd: Deps {
        inputs: MIXER,
        initially: MIXER_GAINS,
    },
    u: [
        Deps {
            inputs: ALTITUDE_LOOP,
            initially: ALTITUDE_GAINS,
        },
        Deps {
            inputs: ROLL_LOOP,
            initially: ROLL_GAINS,
        },
        Deps {
            inputs: PITCH_LOOP,
            initially: PITCH_GAINS,
        },
        Deps {
            inputs: YAW_LOOP,
            initially: YAW_GAINS,
        },
    ],
    phi_des: Deps {
        inputs: &POSITION_LOOP,
        initially: &POSITION_GAINS,
    },
    theta_des: Deps {
        inputs: &POSITION_LOOP,
        initially: &POSITION_GAINS,
    },
};

/// The seed's ports: no jerk feed-forward, no inertia in the law.
const OPTIONS: Options = Options {
    jerk: false,
    inertia: false,
};

/// One row per variable, kept on one line each so the table reads as a table.
#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut rows = port_variables(&DEPS, OPTIONS);
    rows.extend([
        // Gains (seed Table 2)
        V::parameter("kp_x", unit(PER_SECOND2), NonNegative, "Proportional gain, x channel", field!(params.gains[0].kp)).tunable(),
        V::parameter("ki_x", unit(PER_SECOND3), NonNegative, "Integral gain, x channel", field!(params.gains[0].ki)).tunable(),
        V::parameter("kd_x", unit(PER_SECOND), NonNegative, "Derivative gain, x channel", field!(params.gains[0].kd)).tunable(),
        V::parameter("kp_y", unit(PER_SECOND2), NonNegative, "Proportional gain, y channel", field!(params.gains[1].kp)).tunable(),
        V::parameter("ki_y", unit(PER_SECOND3), NonNegative, "Integral gain, y channel", field!(params.gains[1].ki)).tunable(),
        V::parameter("kd_y", unit(PER_SECOND), NonNegative, "Derivative gain, y channel", field!(params.gains[1].kd)).tunable(),
        V::parameter("kp_z", unit(PER_SECOND2), NonNegative, "Proportional gain, z channel", field!(params.gains[2].kp)).tunable(),
        V::parameter("ki_z", unit(PER_SECOND3), NonNegative, "Integral gain, z channel", field!(params.gains[2].ki)).tunable(),
        V::parameter("kd_z", unit(PER_SECOND), NonNegative, "Derivative gain, z channel", field!(params.gains[2].kd)).tunable(),
        V::parameter("kp_phi", unit(NEWTON_METER_PER_RADIAN), NonNegative, "Proportional gain, phi channel", field!(params.gains[3].kp)).tunable(),
        V::parameter("ki_phi", unit(NEWTON_METER_PER_RADIAN_SECOND), NonNegative, "Integral gain, phi channel", field!(params.gains[3].ki)).tunable(),
        V::parameter("kd_phi", unit(NEWTON_METER_SECOND_PER_RADIAN), NonNegative, "Derivative gain, phi channel", field!(params.gains[3].kd)).tunable(),
        V::parameter("kp_theta", unit(NEWTON_METER_PER_RADIAN), NonNegative, "Proportional gain, theta channel", field!(params.gains[4].kp)).tunable(),
        V::parameter("ki_theta", unit(NEWTON_METER_PER_RADIAN_SECOND), NonNegative, "Integral gain, theta channel", field!(params.gains[4].ki)).tunable(),
        V::parameter("kd_theta", unit(NEWTON_METER_SECOND_PER_RADIAN), NonNegative, "Derivative gain, theta channel", field!(params.gains[4].kd)).tunable(),
        V::parameter("kp_psi", unit(NEWTON_METER_PER_RADIAN), NonNegative, "Proportional gain, psi channel", field!(params.gains[5].kp)).tunable(),
        V::parameter("ki_psi", unit(NEWTON_METER_PER_RADIAN_SECOND), NonNegative, "Integral gain, psi channel", field!(params.gains[5].ki)).tunable(),
        V::parameter("kd_psi", unit(NEWTON_METER_SECOND_PER_RADIAN), NonNegative, "Derivative gain, psi channel", field!(params.gains[5].kd)).tunable(),
        // Options and limits
        V::boolean_parameter("accel_feedforward", "Add the reference acceleration ax_ref, ay_ref to the x/y position loop (seed erratum 3)", field!(params.accel_feedforward)).tunable(),
        V::boolean_parameter("derivative_on_measurement", "Attitude D terms on the measured rates (-p, -q, -r); false = finite difference of the error", field!(params.derivative_on_measurement)),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, HALF_PI), "Limit on the desired roll and pitch angles; 0 < max_tilt < pi/2", field!(params.max_tilt)).tunable(),
        V::parameter("integral_limit_xy", Some(METER_SECOND), NonNegative, "Anti-windup: bound on the x and y error integrals", field!(params.integral_limit_xy)).tunable(),
        V::parameter("integral_limit_z", Some(METER_SECOND), NonNegative, "Anti-windup: bound on the z error integral", field!(params.integral_limit_z)).tunable(),
        V::parameter("integral_limit_attitude", Some(RADIAN_SECOND), NonNegative, "Anti-windup: bound on the roll, pitch and yaw error integrals", field!(params.integral_limit_attitude)).tunable(),
    ]);
    // Vehicle (seed Table 1), for the thrust law and the mixer
    rows.extend(vehicle_variables(OPTIONS));
    // Model Exchange: the error integrals as continuous states, then their derivatives.
    rows.extend([
        V::state("integral_x", METER_SECOND, "Model Exchange state: integral of the x error", field!(pids[0].integral)),
        V::state("integral_y", METER_SECOND, "Model Exchange state: integral of the y error", field!(pids[1].integral)),
        V::state("integral_z", METER_SECOND, "Model Exchange state: integral of the z error", field!(pids[2].integral)),
        V::state("integral_phi", RADIAN_SECOND, "Model Exchange state: integral of the roll error", field!(pids[3].integral)),
        V::state("integral_theta", RADIAN_SECOND, "Model Exchange state: integral of the pitch error", field!(pids[4].integral)),
        V::state("integral_psi", RADIAN_SECOND, "Model Exchange state: integral of the yaw error", field!(pids[5].integral)),
        V::derivative("der(integral_x)", METER, "integral_x", "Model Exchange: the x error (0 at the anti-windup bound, pushing outward)", field!(integral_rates[0])),
        V::derivative("der(integral_y)", METER, "integral_y", "Model Exchange: the y error (0 at the bound, pushing outward)", field!(integral_rates[1])),
        V::derivative("der(integral_z)", METER, "integral_z", "Model Exchange: the z error (0 at the bound, pushing outward)", field!(integral_rates[2])),
        V::derivative("der(integral_phi)", RADIAN, "integral_phi", "Model Exchange: the roll error (0 at the bound, pushing outward)", field!(integral_rates[3])),
        V::derivative("der(integral_theta)", RADIAN, "integral_theta", "Model Exchange: the pitch error (0 at the bound, pushing outward)", field!(integral_rates[4])),
        V::derivative("der(integral_psi)", RADIAN, "integral_psi", "Model Exchange: the yaw error (0 at the bound, pushing outward)", field!(integral_rates[5])),
    ]);
    rows
}
