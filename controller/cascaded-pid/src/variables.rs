//! The CascadedPid's variable table. Input names equal the Trajectory's and the
//! Quadrotor's output names, so connections are made by name (docs/conventions.md).

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::CascadedPid;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

type V = Variable<CascadedPid>;

// What each output depends on, read off the control law (`CascadedPid::compute`).
/// The position loop: desired roll and pitch.
const POSITION_LOOP: &[&str] = &[
    "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref", "psi_ref", "x", "y", "vx", "vy",
];
const ROLL_LOOP: &[&str] = &[
    "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref", "psi_ref", "x", "y", "vx", "vy",
    "phi", "p",
];
const PITCH_LOOP: &[&str] = &[
    "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref", "psi_ref", "x", "y", "vx", "vy",
    "theta", "q",
];
const ALTITUDE_LOOP: &[&str] = &["z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta"];
const YAW_LOOP: &[&str] = &["psi_ref", "psi", "r"];
/// The mixer needs all four: every input.
const MIXER: &[&str] = &[
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "ax_ref", "ay_ref", "az_ref",
    "psi_ref", "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
];
// In Initialization Mode also the gains and constants (the integrals start at zero, so
// the integral gains and limits do not enter).
const POSITION_GAINS: &[&str] = &[
    "kp_x",
    "kd_x",
    "kp_y",
    "kd_y",
    "accel_feedforward",
    "max_tilt",
    "g",
];
const ROLL_GAINS: &[&str] = &[
    "kp_x",
    "kd_x",
    "kp_y",
    "kd_y",
    "accel_feedforward",
    "max_tilt",
    "g",
    "kp_phi",
    "kd_phi",
    "derivative_on_measurement",
];
const PITCH_GAINS: &[&str] = &[
    "kp_x",
    "kd_x",
    "kp_y",
    "kd_y",
    "accel_feedforward",
    "max_tilt",
    "g",
    "kp_theta",
    "kd_theta",
    "derivative_on_measurement",
];
const ALTITUDE_GAINS: &[&str] = &["kp_z", "kd_z", "m", "g"];
const YAW_GAINS: &[&str] = &["kp_psi", "kd_psi", "derivative_on_measurement"];
const MIXER_GAINS: &[&str] = &[
    "kp_x",
    "kd_x",
    "kp_y",
    "kd_y",
    "accel_feedforward",
    "max_tilt",
    "g",
    "kp_phi",
    "kd_phi",
    "kp_theta",
    "kd_theta",
    "kp_z",
    "kd_z",
    "m",
    "kp_psi",
    "kd_psi",
    "derivative_on_measurement",
    "kb",
    "kd",
    "l",
    "omega_max",
];

/// One row per variable, kept on one line each so the table reads as a table.
#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        // Inputs: the reference
        V::input("x_ref", METER, "Reference position x", field!(reference.position[0])),
        V::input("y_ref", METER, "Reference position y", field!(reference.position[1])),
        V::input("z_ref", METER, "Reference altitude z", field!(reference.position[2])),
        V::input("vx_ref", METER_PER_SECOND, "Reference velocity x", field!(reference.velocity[0])),
        V::input("vy_ref", METER_PER_SECOND, "Reference velocity y", field!(reference.velocity[1])),
        V::input("vz_ref", METER_PER_SECOND, "Reference velocity z", field!(reference.velocity[2])),
        V::input("ax_ref", METER_PER_SECOND2, "Reference acceleration x (feed-forward)", field!(reference.acceleration[0])),
        V::input("ay_ref", METER_PER_SECOND2, "Reference acceleration y (feed-forward)", field!(reference.acceleration[1])),
        V::input("az_ref", METER_PER_SECOND2, "Reference acceleration z (feed-forward)", field!(reference.acceleration[2])),
        V::input("psi_ref", RADIAN, "Reference yaw angle", field!(reference.psi)),
        // Inputs: the plant's outputs
        V::input("x", METER, "Measured position x", field!(measured.position[0])),
        V::input("y", METER, "Measured position y", field!(measured.position[1])),
        V::input("z", METER, "Measured altitude z", field!(measured.position[2])),
        V::input("phi", RADIAN, "Measured roll angle", field!(measured.attitude[0])),
        V::input("theta", RADIAN, "Measured pitch angle", field!(measured.attitude[1])),
        V::input("psi", RADIAN, "Measured yaw angle", field!(measured.attitude[2])),
        V::input("vx", METER_PER_SECOND, "Measured velocity x (inertial)", field!(measured.velocity[0])),
        V::input("vy", METER_PER_SECOND, "Measured velocity y (inertial)", field!(measured.velocity[1])),
        V::input("vz", METER_PER_SECOND, "Measured velocity z (inertial)", field!(measured.velocity[2])),
        V::input("p", RADIAN_PER_SECOND, "Measured roll rate", field!(measured.rates[0])),
        V::input("q", RADIAN_PER_SECOND, "Measured pitch rate", field!(measured.rates[1])),
        V::input("r", RADIAN_PER_SECOND, "Measured yaw rate", field!(measured.rates[2])),
        // Outputs: sampled, held over the step, fed through from the inputs
        V::output("omega_cmd[1]", ROTOR_SPEED, "Rotor 1 speed command", field!(out.omega_cmd[0])).within(NonNegative).discrete().depends_on(MIXER).initially_depends_on(MIXER_GAINS),
        V::output("omega_cmd[2]", ROTOR_SPEED, "Rotor 2 speed command", field!(out.omega_cmd[1])).within(NonNegative).discrete().depends_on(MIXER).initially_depends_on(MIXER_GAINS),
        V::output("omega_cmd[3]", ROTOR_SPEED, "Rotor 3 speed command", field!(out.omega_cmd[2])).within(NonNegative).discrete().depends_on(MIXER).initially_depends_on(MIXER_GAINS),
        V::output("omega_cmd[4]", ROTOR_SPEED, "Rotor 4 speed command", field!(out.omega_cmd[3])).within(NonNegative).discrete().depends_on(MIXER).initially_depends_on(MIXER_GAINS),
        V::output("u1", NEWTON, "Total thrust command u1", field!(out.u[0])).discrete().depends_on(ALTITUDE_LOOP).initially_depends_on(ALTITUDE_GAINS),
        V::output("u2", NEWTON_METER, "Roll moment command u2", field!(out.u[1])).discrete().depends_on(ROLL_LOOP).initially_depends_on(ROLL_GAINS),
        V::output("u3", NEWTON_METER, "Pitch moment command u3", field!(out.u[2])).discrete().depends_on(PITCH_LOOP).initially_depends_on(PITCH_GAINS),
        V::output("u4", NEWTON_METER, "Yaw moment command u4", field!(out.u[3])).discrete().depends_on(YAW_LOOP).initially_depends_on(YAW_GAINS),
        V::output("phi_des", RADIAN, "Desired roll angle from the position loop", field!(out.phi_des)).within(Range(-HALF_PI, HALF_PI)).discrete().depends_on(POSITION_LOOP).initially_depends_on(POSITION_GAINS),
        V::output("theta_des", RADIAN, "Desired pitch angle from the position loop", field!(out.theta_des)).within(Range(-HALF_PI, HALF_PI)).discrete().depends_on(POSITION_LOOP).initially_depends_on(POSITION_GAINS),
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
        // Vehicle (seed Table 1), for the thrust law and the mixer
        V::parameter("m", unit(KILOGRAM), Positive, "Vehicle mass", field!(params.frame.m)),
        V::parameter("g", unit(METER_PER_SECOND2), NonNegative, "Gravitational acceleration", field!(params.frame.g)),
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "Thrust coefficient: F_i = kb*omega_i^2", field!(params.frame.kb)),
        V::parameter("kd", unit(TORQUE_COEFFICIENT), Positive, "Drag-torque coefficient: T_i = kd*omega_i^2", field!(params.frame.kd)),
        V::parameter("l", unit(METER), Positive, "Rotor moment arm about the body x and y axes", field!(params.frame.l)),
        V::parameter("omega_max", unit(ROTOR_SPEED), Positive, "Largest rotor speed command", field!(params.omega_max)),
    ]
}
