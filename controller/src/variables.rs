//! The CascadedPid's variable table. Input names equal the Trajectory's and the
//! Quadrotor's output names, so connections are made by name (DESIGN §1).

use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::CascadedPid;

type V = Variable<CascadedPid>;

/// One row per variable, kept on one line each so the table reads as a table.
#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        // Inputs: the reference
        V::input("x_ref", METER, "Reference position x", |m| &mut m.reference.position[0]),
        V::input("y_ref", METER, "Reference position y", |m| &mut m.reference.position[1]),
        V::input("z_ref", METER, "Reference altitude z", |m| &mut m.reference.position[2]),
        V::input("vx_ref", METER_PER_SECOND, "Reference velocity x", |m| &mut m.reference.velocity[0]),
        V::input("vy_ref", METER_PER_SECOND, "Reference velocity y", |m| &mut m.reference.velocity[1]),
        V::input("vz_ref", METER_PER_SECOND, "Reference velocity z", |m| &mut m.reference.velocity[2]),
        V::input("ax_ref", METER_PER_SECOND2, "Reference acceleration x (feed-forward)", |m| &mut m.reference.acceleration[0]),
        V::input("ay_ref", METER_PER_SECOND2, "Reference acceleration y (feed-forward)", |m| &mut m.reference.acceleration[1]),
        V::input("az_ref", METER_PER_SECOND2, "Reference acceleration z (feed-forward)", |m| &mut m.reference.acceleration[2]),
        V::input("psi_ref", RADIAN, "Reference yaw angle", |m| &mut m.reference.psi),
        // Inputs: the plant's outputs
        V::input("x", METER, "Measured position x", |m| &mut m.measured.position[0]),
        V::input("y", METER, "Measured position y", |m| &mut m.measured.position[1]),
        V::input("z", METER, "Measured altitude z", |m| &mut m.measured.position[2]),
        V::input("phi", RADIAN, "Measured roll angle", |m| &mut m.measured.attitude[0]),
        V::input("theta", RADIAN, "Measured pitch angle", |m| &mut m.measured.attitude[1]),
        V::input("psi", RADIAN, "Measured yaw angle", |m| &mut m.measured.attitude[2]),
        V::input("vx", METER_PER_SECOND, "Measured velocity x (inertial)", |m| &mut m.measured.velocity[0]),
        V::input("vy", METER_PER_SECOND, "Measured velocity y (inertial)", |m| &mut m.measured.velocity[1]),
        V::input("vz", METER_PER_SECOND, "Measured velocity z (inertial)", |m| &mut m.measured.velocity[2]),
        V::input("p", RADIAN_PER_SECOND, "Measured roll rate", |m| &mut m.measured.rates[0]),
        V::input("q", RADIAN_PER_SECOND, "Measured pitch rate", |m| &mut m.measured.rates[1]),
        V::input("r", RADIAN_PER_SECOND, "Measured yaw rate", |m| &mut m.measured.rates[2]),
        // Outputs: sampled, held over the step, fed through from the inputs
        V::output("omega_cmd[1]", RADIAN_PER_SECOND, "Rotor 1 speed command", |m| &mut m.out.omega_cmd[0]).discrete().feedthrough(),
        V::output("omega_cmd[2]", RADIAN_PER_SECOND, "Rotor 2 speed command", |m| &mut m.out.omega_cmd[1]).discrete().feedthrough(),
        V::output("omega_cmd[3]", RADIAN_PER_SECOND, "Rotor 3 speed command", |m| &mut m.out.omega_cmd[2]).discrete().feedthrough(),
        V::output("omega_cmd[4]", RADIAN_PER_SECOND, "Rotor 4 speed command", |m| &mut m.out.omega_cmd[3]).discrete().feedthrough(),
        V::output("u1", NEWTON, "Total thrust command u1", |m| &mut m.out.u[0]).discrete().feedthrough(),
        V::output("u2", NEWTON_METER, "Roll moment command u2", |m| &mut m.out.u[1]).discrete().feedthrough(),
        V::output("u3", NEWTON_METER, "Pitch moment command u3", |m| &mut m.out.u[2]).discrete().feedthrough(),
        V::output("u4", NEWTON_METER, "Yaw moment command u4", |m| &mut m.out.u[3]).discrete().feedthrough(),
        V::output("phi_des", RADIAN, "Desired roll angle from the position loop", |m| &mut m.out.phi_des).discrete().feedthrough(),
        V::output("theta_des", RADIAN, "Desired pitch angle from the position loop", |m| &mut m.out.theta_des).discrete().feedthrough(),
        // Gains (seed Table 2)
        V::parameter("kp_x", None, NonNegative, "Proportional gain, x channel", |m| &mut m.params.gains[0].kp).tunable(),
        V::parameter("ki_x", None, NonNegative, "Integral gain, x channel", |m| &mut m.params.gains[0].ki).tunable(),
        V::parameter("kd_x", None, NonNegative, "Derivative gain, x channel", |m| &mut m.params.gains[0].kd).tunable(),
        V::parameter("kp_y", None, NonNegative, "Proportional gain, y channel", |m| &mut m.params.gains[1].kp).tunable(),
        V::parameter("ki_y", None, NonNegative, "Integral gain, y channel", |m| &mut m.params.gains[1].ki).tunable(),
        V::parameter("kd_y", None, NonNegative, "Derivative gain, y channel", |m| &mut m.params.gains[1].kd).tunable(),
        V::parameter("kp_z", None, NonNegative, "Proportional gain, z channel", |m| &mut m.params.gains[2].kp).tunable(),
        V::parameter("ki_z", None, NonNegative, "Integral gain, z channel", |m| &mut m.params.gains[2].ki).tunable(),
        V::parameter("kd_z", None, NonNegative, "Derivative gain, z channel", |m| &mut m.params.gains[2].kd).tunable(),
        V::parameter("kp_phi", None, NonNegative, "Proportional gain, phi channel", |m| &mut m.params.gains[3].kp).tunable(),
        V::parameter("ki_phi", None, NonNegative, "Integral gain, phi channel", |m| &mut m.params.gains[3].ki).tunable(),
        V::parameter("kd_phi", None, NonNegative, "Derivative gain, phi channel", |m| &mut m.params.gains[3].kd).tunable(),
        V::parameter("kp_theta", None, NonNegative, "Proportional gain, theta channel", |m| &mut m.params.gains[4].kp).tunable(),
        V::parameter("ki_theta", None, NonNegative, "Integral gain, theta channel", |m| &mut m.params.gains[4].ki).tunable(),
        V::parameter("kd_theta", None, NonNegative, "Derivative gain, theta channel", |m| &mut m.params.gains[4].kd).tunable(),
        V::parameter("kp_psi", None, NonNegative, "Proportional gain, psi channel", |m| &mut m.params.gains[5].kp).tunable(),
        V::parameter("ki_psi", None, NonNegative, "Integral gain, psi channel", |m| &mut m.params.gains[5].ki).tunable(),
        V::parameter("kd_psi", None, NonNegative, "Derivative gain, psi channel", |m| &mut m.params.gains[5].kd).tunable(),
        // Options and limits
        V::boolean_parameter("accel_feedforward", "Add the reference acceleration ax_ref, ay_ref to the x/y position loop (seed erratum 3)", |m| &mut m.params.accel_feedforward).tunable(),
        V::boolean_parameter("derivative_on_measurement", "Attitude D terms on the measured rates (-p, -q, -r); false = finite difference of the error", |m| &mut m.params.derivative_on_measurement),
        V::parameter("max_tilt", unit(RADIAN), Positive, "Limit on the desired roll and pitch angles", |m| &mut m.params.max_tilt).tunable(),
        V::parameter("integral_limit_xy", Some(METER_SECOND), NonNegative, "Anti-windup: bound on the x and y error integrals", |m| &mut m.params.integral_limit_xy).tunable(),
        V::parameter("integral_limit_z", Some(METER_SECOND), NonNegative, "Anti-windup: bound on the z error integral", |m| &mut m.params.integral_limit_z).tunable(),
        V::parameter("integral_limit_attitude", Some(RADIAN_SECOND), NonNegative, "Anti-windup: bound on the roll, pitch and yaw error integrals", |m| &mut m.params.integral_limit_attitude).tunable(),
        // Vehicle (seed Table 1), for the thrust law and the mixer
        V::parameter("m", unit(KILOGRAM), Positive, "Vehicle mass", |m| &mut m.params.frame.m),
        V::parameter("g", unit(METER_PER_SECOND2), NonNegative, "Gravitational acceleration", |m| &mut m.params.frame.g),
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "Thrust coefficient: F_i = kb*omega_i^2", |m| &mut m.params.frame.kb),
        V::parameter("kd", unit(TORQUE_COEFFICIENT), Positive, "Drag-torque coefficient: T_i = kd*omega_i^2", |m| &mut m.params.frame.kd),
        V::parameter("l", unit(METER), Positive, "Rotor moment arm about the body x and y axes", |m| &mut m.params.frame.l),
        V::parameter("omega_max", unit(RADIAN_PER_SECOND), Positive, "Largest rotor speed command", |m| &mut m.params.omega_max),
    ]
}
