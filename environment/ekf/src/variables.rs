//! The Ekf's variable table. Its inputs are the Sensors' outputs, its estimate has the
//! plant's output names, and the parameters it shares with the Sensors (noise) and the
//! plant (g, initial state) have their names, so `--set '*.NAME=…'` sets both.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Ekf;

type V = Variable<Ekf>;

bus::port!(In: Ekf => bus::SensorReadings, input);
bus::port!(Out: Ekf => bus::Estimate, out);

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
    // Inputs: the Sensors' outputs (the bus's SensorReadings), worded as the filter reads them
    let all = ["accel", "gyro", "imu_time", "imu_count", "gps", "baro_pressure", "baro_time", "baro_count", "mag", "mag_time", "mag_count"];
    let mut table: Vec<V> = bus::inputs::<Ekf, In>(&all)
        .describe(&[
            ("accel_x", "Accelerometer x_b"),
            ("accel_z", "Accelerometer z_b"),
            ("gyro_x", "Gyroscope x_b"),
            ("imu_time", "Time of the IMU sample"),
            ("imu_count", "IMU sample count: a new sample when it changes"),
            ("gps_x", "GPS position x"),
            ("gps_time", "Time of validity of the GPS fix"),
            ("gps_count", "GPS fix count"),
            ("baro_pressure", "Static pressure"),
            ("baro_time", "Time of the barometer sample"),
            ("baro_count", "Barometer sample count"),
            ("mag_x", "Magnetometer x_b"),
            ("mag_time", "Time of the magnetometer sample"),
            ("mag_count", "Magnetometer sample count"),
        ])
        .into_iter()
        .collect();
    // The estimate, under the plant's names, and what the filter knows of itself: the bus's Estimate
    let estimate = ["position", "attitude", "velocity", "rates", "quaternion", "accel_bias", "gyro_bias", "sigma_position", "sigma_velocity", "sigma_attitude"];
    table.extend(bus::outputs::<Ekf, Out>(&estimate).map(|v| {
        let (inputs, initially): (&'static [&'static str], &'static [&'static str]) = match v.name.as_str() {
            "x" | "y" | "z" => (&[], POSITION0),
            "phi" | "theta" | "psi" | "q_w" | "q_x" | "q_y" | "q_z" => (&[], ATTITUDE0),
            "vx" | "vy" | "vz" => (&[], VELOCITY0),
            "p" => (&["gyro_x"], &["imu_count"]),
            "q" => (&["gyro_y"], &["imu_count"]),
            "r" => (&["gyro_z"], &["imu_count"]),
            "sigma_x" | "sigma_y" | "sigma_z" => (&[], &["sigma_position0"]),
            "sigma_vx" | "sigma_vy" | "sigma_vz" => (&[], &["sigma_velocity0"]),
            "sigma_roll" | "sigma_pitch" | "sigma_yaw" => (&[], &["sigma_attitude0"]),
            _ => (&[], &[]),
        };
        v.depends_on(inputs).initially_depends_on(initially)
    }));
    table.extend([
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
    ]);
    table
}
