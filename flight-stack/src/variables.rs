//! The FlightStack's variable table.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, EnumItem, Enumeration, Variable};

use crate::FlightStack;

type V = Variable<FlightStack>;

bus::port!(TruthIn: FlightStack => bus::State, truth);
bus::port!(ReadingsIn: FlightStack => bus::SensorReadings, readings);
bus::port!(Command: FlightStack => bus::RotorCommand, out.omega_cmd);

pub static STACK: Enumeration = Enumeration {
    name: "FlightStack.Stack",
    items: &[
        EnumItem {
            name: "betaflight",
            value: 1,
            description: "Betaflight SITL: UDP FDM, RC and motor packets (attitude and rate loops, mixer)",
        },
        EnumItem {
            name: "px4",
            value: 2,
            description: "PX4 through simulator_mavlink: HIL_SENSOR, HIL_GPS out, HIL_ACTUATOR_CONTROLS in, TCP or serial",
        },
        EnumItem {
            name: "ardupilot",
            value: 3,
            description: "ArduPilot's JSON backend: servo packets in, JSON state out, UDP",
        },
    ],
};

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut table: Vec<V> = bus::inputs::<FlightStack, TruthIn>(&["position", "attitude", "velocity", "rates", "specific_force", "quaternion"])
        .describe(&[
            ("x", "True position x (north), inertial frame"),
            ("y", "True position y (west)"),
            ("z", "True altitude z (up)"),
            ("phi", "True roll angle"),
            ("theta", "True pitch angle"),
            ("psi", "True yaw angle (the pilot's heading)"),
            ("vx", "True velocity x, inertial frame"),
            ("vy", "True velocity y"),
            ("vz", "True velocity z"),
            ("p", "True body roll rate (the stack's gyro unless use_sensors)"),
            ("q", "True body pitch rate"),
            ("r", "True body yaw rate"),
            ("specific_force_x", "True specific force along x_b (the stack's accelerometer unless use_sensors)"),
            ("specific_force_y", "True specific force along y_b"),
            ("specific_force_z", "True specific force along z_b"),
            ("q_w", "True attitude quaternion, scalar part (body to inertial): Betaflight's attitude"),
            ("q_x", "True attitude quaternion, x part"),
            ("q_y", "True attitude quaternion, y part"),
            ("q_z", "True attitude quaternion, z part"),
        ])
        .into_iter()
        .collect();
    table.extend(bus::inputs::<FlightStack, ReadingsIn>(&["accel", "gyro", "gps", "baro_pressure", "baro_count", "mag", "mag_count"])
        .describe(&[
            ("accel_x", "Accelerometer x_b (the Sensors'), read with use_sensors"),
            ("gyro_x", "Gyroscope x_b (the Sensors'), read with use_sensors"),
            ("gps_x", "GPS position x (the Sensors'), read with use_sensors"),
            ("baro_pressure", "Static pressure (the Sensors'), read with use_sensors"),
            ("mag_x", "Magnetometer x_b (the Sensors'), read with use_sensors"),
        ]));
    table.extend([
        // The pilot's inputs: CascadedPid's outer loops and the reference heading
        V::input("phi_des", RADIAN, "Desired roll (CascadedPid's position loop): the pilot's roll stick", field!(demand.phi_des)),
        V::input("theta_des", RADIAN, "Desired pitch (CascadedPid's; positive: nose down): the pilot's pitch stick", field!(demand.theta_des)),
        V::input("u1", NEWTON, "Desired total thrust (CascadedPid's altitude loop): the pilot's throttle through the motor map", field!(demand.thrust)),
        V::input("psi_ref", RADIAN, "Reference heading: the pilot yaws toward it", field!(demand.psi_ref)),
        V::input("roll_stick", ONE, "Roll stick in [-1, 1] when pilot = false (right positive)", field!(sticks[0])),
        V::input("pitch_stick", ONE, "Pitch stick in [-1, 1] when pilot = false (forward, nose down, positive)", field!(sticks[1])),
        V::input("yaw_stick", ONE, "Yaw stick in [-1, 1] when pilot = false (right, clockwise seen from above, positive)", field!(sticks[2])),
        V::input("throttle_stick", ONE, "Throttle stick in [0, 1] when pilot = false", field!(sticks[3])),
        V::boolean_input("disarm", "Lowers the ARM switch (AUX1) while true: the stack disarms; false (unconnected): ARM raised from arm_delay on", field!(disarm)),
    ]);
    table.extend(bus::outputs::<FlightStack, Command>(&["omega_cmd"]).map(|v| v.discrete()));
    table.extend([
        V::output("motor[1]", ONE, "The stack's motor output for rotor 1 (rear right), in [0, 1]", field!(out.motor[0])).discrete(),
        V::output("motor[2]", ONE, "The stack's motor output for rotor 2 (front left)", field!(out.motor[1])).discrete(),
        V::output("motor[3]", ONE, "The stack's motor output for rotor 3 (rear left)", field!(out.motor[2])).discrete(),
        V::output("motor[4]", ONE, "The stack's motor output for rotor 4 (front right)", field!(out.motor[3])).discrete(),
        V::boolean_output("armed", "The stack is armed (PX4: its mode flag; Betaflight, ArduPilot: its motors turn)", field!(out.armed)),
        V::integer_output("rc_roll", "Roll channel sent to Betaflight (us)", field!(out.rc[0])),
        V::integer_output("rc_pitch", "Pitch channel sent (us)", field!(out.rc[1])),
        V::integer_output("rc_throttle", "Throttle channel sent (us)", field!(out.rc[2])),
        V::integer_output("rc_yaw", "Yaw channel sent (us)", field!(out.rc[3])),
        V::integer_output("rc_arm", "AUX1, the ARM switch, sent (us)", field!(out.rc[4])),
        V::integer_output("rc_angle", "AUX2, ANGLE mode, sent (us)", field!(out.rc[5])),
        // The stack and how to reach it
        V::enumeration_parameter("stack", &STACK, "The flight stack: betaflight, px4 or ardupilot", field!(params.stack)),
        V::string_parameter("address", "Where the stack is: Betaflight udp:HOST:BASE (ports BASE+1..4; stock 9000; 0 with launch = a free base), PX4 tcp:HOST:PORT (the bridge listens; 4560) or serial:PATH:BAUD (HIL), ArduPilot udp:HOST:PORT (the bridge listens; 9002); empty = the stock one", field!(params.address)),
        V::string_parameter("launch", "Betaflight only: the SITL binary to start (and stop at the end) in a fresh working directory; empty = connect to a running stack. Relative paths from the master's working directory", field!(params.launch)),
        V::string_parameter("eeprom", "Betaflight only: the eeprom.bin (configuration) the started SITL gets", field!(params.eeprom)),
        V::boolean_parameter("lockstep", "Lockstep: each step waits for the stack's answer (Betaflight: quadfmu's firmware patch; PX4: from its first answer on); false = the stack runs on the wall clock, pace the master", field!(params.lockstep)),
        V::parameter("timeout", unit(SECOND), Range(1e-3, 3600.0), "Wall-clock time to wait for the stack (connection, each answer) before the step fails with an error", field!(params.timeout)),
        V::parameter("omega_max", unit(ROTOR_SPEED), Positive, "The motor map: rotor speed at full motor output (omega = omega_max * output)", field!(params.omega_max)),
        // The pilot (Betaflight)
        V::boolean_parameter("pilot", "Betaflight's sticks from the pilot (phi_des, theta_des, u1, psi_ref in); false = from the stick inputs", field!(params.pilot)),
        V::parameter("angle_limit", unit(RADIAN), Positive, "Betaflight's angle_limit: the tilt at full roll or pitch stick (linear rates)", field!(params.pilot_params.angle_limit)),
        V::parameter("yaw_rate_max", unit(RADIAN_PER_SECOND), Positive, "The yaw rate at full yaw stick (linear rates)", field!(params.pilot_params.yaw_rate_max)),
        V::parameter("kp_yaw", unit(PER_SECOND), NonNegative, "The pilot's heading gain: yaw rate asked per radian of heading error", field!(params.pilot_params.kp_yaw)),
        V::parameter("min_check", None, Range(1000.0, 1999.0), "Betaflight's min_check (us): the throttle stick counts from here", field!(params.pilot_params.min_check)),
        V::parameter("motor_idle", unit(ONE), Range(0.0, 0.99), "Betaflight's motor idle (fraction of full output) the mixer adds the throttle to", field!(params.pilot_params.motor_idle)),
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "The vehicle's thrust coefficient, for the throttle the thrust needs", field!(params.pilot_params.kb)),
        V::parameter("arm_delay", unit(SECOND), NonNegative, "When the ARM switch goes up: after the SITL's sensor calibration (its barometer's ends 1.27 s after the first sample; a switch raised earlier is refused until lowered and raised again)", field!(params.pilot_params.arm_delay)),
        // Sensors (PX4, ArduPilot)
        V::boolean_parameter("use_sensors", "The IMU, barometer, magnetometer and GPS from the Sensors FMU's readings (inputs) instead of the true state", field!(params.use_sensors)),
        V::parameter("home_latitude", None, Range(-90.0, 90.0), "Latitude of the plant's origin (GPS), degrees north", field!(params.home[0])),
        V::parameter("home_longitude", None, Range(-180.0, 180.0), "Longitude of the plant's origin, degrees east", field!(params.home[1])),
        V::parameter("home_altitude", unit(METER), Finite, "Altitude of the plant's origin above the ellipsoid", field!(params.home[2])),
        V::parameter("pressure_at_origin", unit(PASCAL), Positive, "Static pressure at the origin (ISA troposphere above it), where no Sensors FMU gives it", field!(params.pressure_at_origin)),
        V::parameter("mag_field_x", unit(MICROTESLA), Finite, "The Earth's field, x (north), where no Sensors FMU gives it", field!(params.mag_field[0])),
        V::parameter("mag_field_y", unit(MICROTESLA), Finite, "The Earth's field, y (west)", field!(params.mag_field[1])),
        V::parameter("mag_field_z", unit(MICROTESLA), Finite, "The Earth's field, z (up; negative in the northern hemisphere)", field!(params.mag_field[2])),
        V::parameter("gps_rate", unit(HERTZ), Positive, "GPS fixes per second from the true state (HIL_GPS)", field!(params.gps_rate)),
    ]);
    table
}
