//! The Ekf's variable table. Its inputs are the Sensors' outputs, its estimate has the
//! plant's output names, and the parameters it shares with the Sensors (noise) and the
//! plant (g, initial state) have their names, so `--set '*.NAME=…'` sets both.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Ekf;

type V = Variable<Ekf>;

// In Initialization Mode the estimate is the initial state; after that no output but the
// rates depends directly on an input: IMU samples carry the estimate forward only over the
// interval that follows them, and measurements are fused on the delayed horizon.
const POSITION0: &[&str] = &["x0", "y0", "z0"];
const VELOCITY0: &[&str] = &["vx0", "vy0", "vz0"];
const ATTITUDE0: &[&str] = &["phi0", "theta0", "psi0"];

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        // Inputs: the Sensors' outputs
        V::input("accel_x", METER_PER_SECOND2, "Accelerometer x_b", field!(input.accel[0])),
        V::input("accel_y", METER_PER_SECOND2, "Accelerometer y_b", field!(input.accel[1])),
        V::input("accel_z", METER_PER_SECOND2, "Accelerometer z_b", field!(input.accel[2])),
        V::input("gyro_x", RADIAN_PER_SECOND, "Gyroscope x_b", field!(input.gyro[0])),
        V::input("gyro_y", RADIAN_PER_SECOND, "Gyroscope y_b", field!(input.gyro[1])),
        V::input("gyro_z", RADIAN_PER_SECOND, "Gyroscope z_b", field!(input.gyro[2])),
        V::input("imu_time", SECOND, "Time of the IMU sample", field!(input.imu_time)),
        V::integer_input("imu_count", "IMU sample count: a new sample when it changes", field!(input.imu_count)),
        V::input("gps_x", METER, "GPS position x", field!(input.gps_position[0])),
        V::input("gps_y", METER, "GPS position y", field!(input.gps_position[1])),
        V::input("gps_z", METER, "GPS altitude z", field!(input.gps_position[2])),
        V::input("gps_vx", METER_PER_SECOND, "GPS velocity x", field!(input.gps_velocity[0])),
        V::input("gps_vy", METER_PER_SECOND, "GPS velocity y", field!(input.gps_velocity[1])),
        V::input("gps_vz", METER_PER_SECOND, "GPS velocity z", field!(input.gps_velocity[2])),
        V::input("gps_time", SECOND, "Time of validity of the GPS fix", field!(input.gps_time)),
        V::integer_input("gps_count", "GPS fix count", field!(input.gps_count)),
        V::input("baro_pressure", PASCAL, "Static pressure", field!(input.baro_pressure)),
        V::input("baro_time", SECOND, "Time of the barometer sample", field!(input.baro_time)),
        V::integer_input("baro_count", "Barometer sample count", field!(input.baro_count)),
        V::input("mag_x", MICROTESLA, "Magnetometer x_b", field!(input.mag[0])),
        V::input("mag_y", MICROTESLA, "Magnetometer y_b", field!(input.mag[1])),
        V::input("mag_z", MICROTESLA, "Magnetometer z_b", field!(input.mag[2])),
        V::input("mag_time", SECOND, "Time of the magnetometer sample", field!(input.mag_time)),
        V::integer_input("mag_count", "Magnetometer sample count", field!(input.mag_count)),
        // The estimate, under the plant's names
        V::output("x", METER, "Estimated position x (inertial), carried forward to now", field!(out.position[0])).initially_depends_on(POSITION0),
        V::output("y", METER, "Estimated position y", field!(out.position[1])).initially_depends_on(POSITION0),
        V::output("z", METER, "Estimated altitude z", field!(out.position[2])).initially_depends_on(POSITION0),
        V::output("phi", RADIAN, "Estimated roll angle (ZYX Euler)", field!(out.attitude[0])).initially_depends_on(ATTITUDE0),
        V::output("theta", RADIAN, "Estimated pitch angle", field!(out.attitude[1])).initially_depends_on(ATTITUDE0),
        V::output("psi", RADIAN, "Estimated yaw angle, continuous as the plant's", field!(out.attitude[2])).initially_depends_on(ATTITUDE0),
        V::output("vx", METER_PER_SECOND, "Estimated velocity x (inertial)", field!(out.velocity[0])).initially_depends_on(VELOCITY0),
        V::output("vy", METER_PER_SECOND, "Estimated velocity y", field!(out.velocity[1])).initially_depends_on(VELOCITY0),
        V::output("vz", METER_PER_SECOND, "Estimated velocity z", field!(out.velocity[2])).initially_depends_on(VELOCITY0),
        V::output("p", RADIAN_PER_SECOND, "Body roll rate: gyroscope less its estimated bias", field!(out.rates[0])).depends_on(&["gyro_x"]).initially_depends_on(&["imu_count"]),
        V::output("q", RADIAN_PER_SECOND, "Body pitch rate", field!(out.rates[1])).depends_on(&["gyro_y"]).initially_depends_on(&["imu_count"]),
        V::output("r", RADIAN_PER_SECOND, "Body yaw rate", field!(out.rates[2])).depends_on(&["gyro_z"]).initially_depends_on(&["imu_count"]),
        V::output("q_w", ONE, "Estimated attitude quaternion, scalar part", field!(out.quaternion[0])).initially_depends_on(ATTITUDE0),
        V::output("q_x", ONE, "Estimated attitude quaternion, x part", field!(out.quaternion[1])).initially_depends_on(ATTITUDE0),
        V::output("q_y", ONE, "Estimated attitude quaternion, y part", field!(out.quaternion[2])).initially_depends_on(ATTITUDE0),
        V::output("q_z", ONE, "Estimated attitude quaternion, z part", field!(out.quaternion[3])).initially_depends_on(ATTITUDE0),
        // What the filter knows of itself
        V::output("accel_bias_x", METER_PER_SECOND2, "Estimated accelerometer bias x_b", field!(out.accel_bias[0])),
        V::output("accel_bias_y", METER_PER_SECOND2, "Estimated accelerometer bias y_b", field!(out.accel_bias[1])),
        V::output("accel_bias_z", METER_PER_SECOND2, "Estimated accelerometer bias z_b", field!(out.accel_bias[2])),
        V::output("gyro_bias_x", RADIAN_PER_SECOND, "Estimated gyroscope bias x_b", field!(out.gyro_bias[0])),
        V::output("gyro_bias_y", RADIAN_PER_SECOND, "Estimated gyroscope bias y_b", field!(out.gyro_bias[1])),
        V::output("gyro_bias_z", RADIAN_PER_SECOND, "Estimated gyroscope bias z_b", field!(out.gyro_bias[2])),
        V::output("sigma_x", METER, "Standard deviation of the position estimate x, at the fusion horizon", field!(out.sigma_position[0])).initially_depends_on(&["sigma_position0"]),
        V::output("sigma_y", METER, "Standard deviation of the position estimate y", field!(out.sigma_position[1])).initially_depends_on(&["sigma_position0"]),
        V::output("sigma_z", METER, "Standard deviation of the altitude estimate", field!(out.sigma_position[2])).initially_depends_on(&["sigma_position0"]),
        V::output("sigma_vx", METER_PER_SECOND, "Standard deviation of the velocity estimate x", field!(out.sigma_velocity[0])).initially_depends_on(&["sigma_velocity0"]),
        V::output("sigma_vy", METER_PER_SECOND, "Standard deviation of the velocity estimate y", field!(out.sigma_velocity[1])).initially_depends_on(&["sigma_velocity0"]),
        V::output("sigma_vz", METER_PER_SECOND, "Standard deviation of the velocity estimate z", field!(out.sigma_velocity[2])).initially_depends_on(&["sigma_velocity0"]),
        V::output("sigma_roll", RADIAN, "Standard deviation of the attitude error about x_b", field!(out.sigma_attitude[0])).initially_depends_on(&["sigma_attitude0"]),
        V::output("sigma_pitch", RADIAN, "Standard deviation of the attitude error about y_b", field!(out.sigma_attitude[1])).initially_depends_on(&["sigma_attitude0"]),
        V::output("sigma_yaw", RADIAN, "Standard deviation of the attitude error about z_b", field!(out.sigma_attitude[2])).initially_depends_on(&["sigma_attitude0"]),
        // Sensor noise as the filter models it (the Sensors' parameters of the same names)
        V::parameter("accel_noise_density", unit(ACCEL_NOISE_DENSITY), Positive, "Accelerometer white-noise density", field!(params.noise.accel)),
        V::parameter("gyro_noise_density", unit(GYRO_NOISE_DENSITY), Positive, "Gyroscope white-noise density", field!(params.noise.gyro)),
        V::parameter("accel_random_walk", unit(ACCEL_RANDOM_WALK), NonNegative, "Accelerometer bias random walk (the filter models the bias as a random walk)", field!(params.noise.accel_walk)),
        V::parameter("gyro_random_walk", unit(GYRO_RANDOM_WALK), NonNegative, "Gyroscope bias random walk", field!(params.noise.gyro_walk)),
        V::parameter("gps_noise_horizontal", unit(METER), Positive, "GPS horizontal position noise, per axis", field!(params.gps_noise_horizontal)),
        V::parameter("gps_noise_vertical", unit(METER), Positive, "GPS vertical position noise", field!(params.gps_noise_vertical)),
        V::parameter("gps_velocity_noise", unit(METER_PER_SECOND), Positive, "GPS velocity noise, per axis", field!(params.gps_velocity_noise)),
        V::parameter("baro_noise", unit(PASCAL), Positive, "Barometer pressure noise", field!(params.baro_noise)),
        V::parameter("pressure_at_origin", unit(PASCAL), Positive, "Static pressure at z = 0, for the ISA altitude", field!(params.pressure_at_origin)),
        V::parameter("mag_noise", unit(MICROTESLA), Positive, "Magnetometer noise, per axis", field!(params.mag_noise)),
        V::parameter("mag_field_x", unit(MICROTESLA), Finite, "The Earth's magnetic field x, inertial frame", field!(params.mag_field[0])),
        V::parameter("mag_field_y", unit(MICROTESLA), Finite, "The Earth's magnetic field y, inertial frame", field!(params.mag_field[1])),
        V::parameter("mag_field_z", unit(MICROTESLA), Finite, "The Earth's magnetic field z, inertial frame", field!(params.mag_field[2])),
        V::parameter("g", unit(METER_PER_SECOND2), NonNegative, "Gravitational acceleration (along -z)", field!(params.g)),
        // The filter
        V::parameter("fusion_delay", unit(SECOND), NonNegative, "How far behind now the filter fuses: at least the longest sensor latency (PX4's EKF2 delayed horizon)", field!(params.fusion_delay)),
        V::boolean_parameter("use_gps", "Fuse GPS position and velocity", field!(params.use_gps)),
        V::boolean_parameter("use_baro", "Fuse the barometer's altitude", field!(params.use_baro)),
        V::boolean_parameter("use_mag", "Fuse the magnetometer's field vector", field!(params.use_mag)),
        V::parameter("x0", unit(METER), Finite, "Initial position estimate x", field!(params.position0[0])),
        V::parameter("y0", unit(METER), Finite, "Initial position estimate y", field!(params.position0[1])),
        V::parameter("z0", unit(METER), Finite, "Initial altitude estimate z", field!(params.position0[2])),
        V::parameter("phi0", unit(RADIAN), Finite, "Initial roll estimate", field!(params.attitude0[0])),
        V::parameter("theta0", unit(RADIAN), Finite, "Initial pitch estimate", field!(params.attitude0[1])),
        V::parameter("psi0", unit(RADIAN), Finite, "Initial yaw estimate", field!(params.attitude0[2])),
        V::parameter("vx0", unit(METER_PER_SECOND), Finite, "Initial velocity estimate x", field!(params.velocity0[0])),
        V::parameter("vy0", unit(METER_PER_SECOND), Finite, "Initial velocity estimate y", field!(params.velocity0[1])),
        V::parameter("vz0", unit(METER_PER_SECOND), Finite, "Initial velocity estimate z", field!(params.velocity0[2])),
        V::parameter("sigma_position0", unit(METER), Positive, "Initial standard deviation of the position estimate, per axis", field!(params.sigma_position0)),
        V::parameter("sigma_velocity0", unit(METER_PER_SECOND), Positive, "Initial standard deviation of the velocity estimate", field!(params.sigma_velocity0)),
        V::parameter("sigma_attitude0", unit(RADIAN), Positive, "Initial standard deviation of the attitude error, per axis", field!(params.sigma_attitude0)),
        V::parameter("sigma_accel_bias0", unit(METER_PER_SECOND2), Positive, "Initial standard deviation of the accelerometer bias (ADIS16448's turn-on and drift spreads)", field!(params.sigma_accel_bias0)),
        V::parameter("sigma_gyro_bias0", unit(RADIAN_PER_SECOND), Positive, "Initial standard deviation of the gyroscope bias", field!(params.sigma_gyro_bias0)),
    ]
}
