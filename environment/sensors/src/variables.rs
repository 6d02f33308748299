//! The Sensors' variable table.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Sensors;

type V = Variable<Sensors>;

// Every sample reads its inputs when it is taken; in Initialization Mode (the first
// samples) the outputs also depend on the parameters that shape them.
const IMU: &[&str] = &[
    "imu_rate",
    "accel_noise_density",
    "accel_random_walk",
    "accel_bias_correlation_time",
    "accel_turn_on_bias",
    "accel_scale_error",
    "accel_range",
    "gyro_noise_density",
    "gyro_random_walk",
    "gyro_bias_correlation_time",
    "gyro_turn_on_bias",
    "gyro_scale_error",
    "gyro_range",
    "seed",
];
const GPS: &[&str] = &[
    "gps_rate",
    "gps_latency",
    "gps_noise_horizontal",
    "gps_noise_vertical",
    "gps_velocity_noise",
    "seed",
];
const BARO: &[&str] = &["baro_rate", "baro_noise", "pressure_at_origin", "seed"];
const MAG: &[&str] = &[
    "mag_rate",
    "mag_noise",
    "mag_field_x",
    "mag_field_y",
    "mag_field_z",
    "seed",
];
const ATTITUDE: &[&str] = &["q_w", "q_x", "q_y", "q_z"];

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        // Inputs: the plant's outputs of the same names
        V::input("specific_force_x", METER_PER_SECOND2, "True specific force along x_b (the plant's)", field!(truth.specific_force[0])),
        V::input("specific_force_y", METER_PER_SECOND2, "True specific force along y_b", field!(truth.specific_force[1])),
        V::input("specific_force_z", METER_PER_SECOND2, "True specific force along z_b", field!(truth.specific_force[2])),
        V::input("p", RADIAN_PER_SECOND, "True body roll rate", field!(truth.rates[0])),
        V::input("q", RADIAN_PER_SECOND, "True body pitch rate", field!(truth.rates[1])),
        V::input("r", RADIAN_PER_SECOND, "True body yaw rate", field!(truth.rates[2])),
        V::input("x", METER, "True position x, inertial frame", field!(truth.position[0])),
        V::input("y", METER, "True position y", field!(truth.position[1])),
        V::input("z", METER, "True altitude z", field!(truth.position[2])),
        V::input("vx", METER_PER_SECOND, "True velocity x, inertial frame", field!(truth.velocity[0])),
        V::input("vy", METER_PER_SECOND, "True velocity y", field!(truth.velocity[1])),
        V::input("vz", METER_PER_SECOND, "True velocity z", field!(truth.velocity[2])),
        V::input("q_w", ONE, "True attitude quaternion, scalar part (body to inertial)", field!(truth.quaternion[0])),
        V::input("q_x", ONE, "True attitude quaternion, x part", field!(truth.quaternion[1])),
        V::input("q_y", ONE, "True attitude quaternion, y part", field!(truth.quaternion[2])),
        V::input("q_z", ONE, "True attitude quaternion, z part", field!(truth.quaternion[3])),
        // IMU
        V::output("accel_x", METER_PER_SECOND2, "Accelerometer x_b: specific force with scale error, biases, noise, saturation; held between samples", field!(out.accel[0])).discrete().depends_on(&["specific_force_x"]).initially_depends_on(IMU),
        V::output("accel_y", METER_PER_SECOND2, "Accelerometer y_b", field!(out.accel[1])).discrete().depends_on(&["specific_force_y"]).initially_depends_on(IMU),
        V::output("accel_z", METER_PER_SECOND2, "Accelerometer z_b (+g at rest)", field!(out.accel[2])).discrete().depends_on(&["specific_force_z"]).initially_depends_on(IMU),
        V::output("gyro_x", RADIAN_PER_SECOND, "Gyroscope x_b: body roll rate with scale error, biases, noise, saturation", field!(out.gyro[0])).discrete().depends_on(&["p"]).initially_depends_on(IMU),
        V::output("gyro_y", RADIAN_PER_SECOND, "Gyroscope y_b", field!(out.gyro[1])).discrete().depends_on(&["q"]).initially_depends_on(IMU),
        V::output("gyro_z", RADIAN_PER_SECOND, "Gyroscope z_b", field!(out.gyro[2])).discrete().depends_on(&["r"]).initially_depends_on(IMU),
        V::output("imu_time", SECOND, "Time of the IMU sample shown", field!(out.imu_time)).discrete().initially_depends_on(&["imu_rate"]),
        V::integer_output("imu_count", "IMU samples given so far (a new sample when it changes)", field!(out.imu_count)).initially_depends_on(&["imu_rate"]),
        // GPS
        V::output("gps_x", METER, "GPS position x (local, inertial frame) measured at gps_time, shown gps_latency later", field!(out.gps.position[0])).discrete().depends_on(&["x"]).initially_depends_on(GPS),
        V::output("gps_y", METER, "GPS position y", field!(out.gps.position[1])).discrete().depends_on(&["y"]).initially_depends_on(GPS),
        V::output("gps_z", METER, "GPS altitude z", field!(out.gps.position[2])).discrete().depends_on(&["z"]).initially_depends_on(GPS),
        V::output("gps_vx", METER_PER_SECOND, "GPS velocity x", field!(out.gps.velocity[0])).discrete().depends_on(&["vx"]).initially_depends_on(GPS),
        V::output("gps_vy", METER_PER_SECOND, "GPS velocity y", field!(out.gps.velocity[1])).discrete().depends_on(&["vy"]).initially_depends_on(GPS),
        V::output("gps_vz", METER_PER_SECOND, "GPS velocity z", field!(out.gps.velocity[2])).discrete().depends_on(&["vz"]).initially_depends_on(GPS),
        V::output("gps_time", SECOND, "Time of validity of the fix shown (its measurement instant)", field!(out.gps.time)).discrete().initially_depends_on(&["gps_rate", "gps_latency"]),
        V::integer_output("gps_count", "Fixes shown so far (0 until the first arrives)", field!(out.gps.count)).initially_depends_on(&["gps_rate", "gps_latency"]),
        // Barometer
        V::output("baro_pressure", PASCAL, "Static pressure: ISA troposphere at the true altitude, plus noise", field!(out.baro_pressure)).discrete().depends_on(&["z"]).initially_depends_on(BARO),
        V::output("baro_time", SECOND, "Time of the barometer sample shown", field!(out.baro_time)).discrete().initially_depends_on(&["baro_rate"]),
        V::integer_output("baro_count", "Barometer samples given so far", field!(out.baro_count)).initially_depends_on(&["baro_rate"]),
        // Magnetometer
        V::output("mag_x", MICROTESLA, "Magnetometer x_b: the Earth's field in the body frame, plus noise", field!(out.mag[0])).discrete().depends_on(ATTITUDE).initially_depends_on(MAG),
        V::output("mag_y", MICROTESLA, "Magnetometer y_b", field!(out.mag[1])).discrete().depends_on(ATTITUDE).initially_depends_on(MAG),
        V::output("mag_z", MICROTESLA, "Magnetometer z_b", field!(out.mag[2])).discrete().depends_on(ATTITUDE).initially_depends_on(MAG),
        V::output("mag_time", SECOND, "Time of the magnetometer sample shown", field!(out.mag_time)).discrete().initially_depends_on(&["mag_rate"]),
        V::integer_output("mag_count", "Magnetometer samples given so far", field!(out.mag_count)).initially_depends_on(&["mag_rate"]),
        // IMU parameters (ADIS16448)
        V::parameter("imu_rate", unit(HERTZ), Positive, "IMU sample rate", field!(params.imu_rate)),
        V::parameter("accel_noise_density", unit(ACCEL_NOISE_DENSITY), NonNegative, "Accelerometer white-noise density N (velocity random walk)", field!(params.accel.noise_density)),
        V::parameter("accel_random_walk", unit(ACCEL_RANDOM_WALK), NonNegative, "Accelerometer bias random walk K", field!(params.accel.random_walk)),
        V::parameter("accel_bias_correlation_time", unit(SECOND), NonNegative, "Correlation time of the accelerometer bias (Gauss-Markov); 0 = a pure random walk", field!(params.accel.correlation_time)),
        V::parameter("accel_turn_on_bias", unit(METER_PER_SECOND2), NonNegative, "Standard deviation of the accelerometer's turn-on bias, drawn per axis at initialization", field!(params.accel.turn_on_bias)),
        V::parameter("accel_scale_error", unit(ONE), Finite, "Accelerometer scale-factor error (0.01 = reads 1 % high)", field!(params.accel.scale_error)),
        V::parameter("accel_range", unit(METER_PER_SECOND2), NonNegative, "Accelerometer full scale: readings saturate at +-range; 0 = no limit", field!(params.accel.range)),
        V::parameter("gyro_noise_density", unit(GYRO_NOISE_DENSITY), NonNegative, "Gyroscope white-noise density N (angle random walk)", field!(params.gyro.noise_density)),
        V::parameter("gyro_random_walk", unit(GYRO_RANDOM_WALK), NonNegative, "Gyroscope bias random walk K", field!(params.gyro.random_walk)),
        V::parameter("gyro_bias_correlation_time", unit(SECOND), NonNegative, "Correlation time of the gyroscope bias; 0 = a pure random walk", field!(params.gyro.correlation_time)),
        V::parameter("gyro_turn_on_bias", unit(RADIAN_PER_SECOND), NonNegative, "Standard deviation of the gyroscope's turn-on bias", field!(params.gyro.turn_on_bias)),
        V::parameter("gyro_scale_error", unit(ONE), Finite, "Gyroscope scale-factor error", field!(params.gyro.scale_error)),
        V::parameter("gyro_range", unit(RADIAN_PER_SECOND), NonNegative, "Gyroscope full scale; 0 = no limit", field!(params.gyro.range)),
        // GPS (u-blox ZED-F9P, RTK)
        V::parameter("gps_rate", unit(HERTZ), Positive, "GPS fix rate", field!(params.gps_rate)),
        V::parameter("gps_latency", unit(SECOND), NonNegative, "Delay from a fix's time of validity to its output", field!(params.gps_latency)),
        V::parameter("gps_noise_horizontal", unit(METER), NonNegative, "Standard deviation of the horizontal position noise, per axis", field!(params.gps_noise_horizontal)),
        V::parameter("gps_noise_vertical", unit(METER), NonNegative, "Standard deviation of the vertical position noise", field!(params.gps_noise_vertical)),
        V::parameter("gps_velocity_noise", unit(METER_PER_SECOND), NonNegative, "Standard deviation of the velocity noise, per axis", field!(params.gps_velocity_noise)),
        // Barometer (MS5611) and magnetometer (LIS3MDL)
        V::parameter("baro_rate", unit(HERTZ), Positive, "Barometer sample rate", field!(params.baro_rate)),
        V::parameter("baro_noise", unit(PASCAL), NonNegative, "Standard deviation of the pressure noise", field!(params.baro_noise)),
        V::parameter("pressure_at_origin", unit(PASCAL), Positive, "Static pressure at z = 0 (ISA sea level: 101325 Pa)", field!(params.pressure_at_origin)),
        V::parameter("mag_rate", unit(HERTZ), Positive, "Magnetometer sample rate", field!(params.mag_rate)),
        V::parameter("mag_noise", unit(MICROTESLA), NonNegative, "Standard deviation of the field noise, per axis", field!(params.mag_noise)),
        V::parameter("mag_field_x", unit(MICROTESLA), Finite, "The Earth's magnetic field x, inertial frame (default: a mid-latitude field, 20 uT horizontal along x, 45 uT down)", field!(params.mag_field[0])),
        V::parameter("mag_field_y", unit(MICROTESLA), Finite, "The Earth's magnetic field y, inertial frame", field!(params.mag_field[1])),
        V::parameter("mag_field_z", unit(MICROTESLA), Finite, "The Earth's magnetic field z, inertial frame (up)", field!(params.mag_field[2])),
        V::integer_parameter("seed", Finite, "Seed of every noise process (same seed, same readings)", field!(params.seed)),
    ]
}
