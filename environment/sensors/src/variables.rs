//! The Sensors' variable table.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Sensors;

type V = Variable<Sensors>;

bus::port!(TruthIn: Sensors => bus::State, truth);
bus::port!(Out: Sensors => bus::SensorReadings, out);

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
    // Inputs: the plant's outputs (the bus's State), as the truth the sensors measure
    let mut table: Vec<V> = bus::inputs::<Sensors, TruthIn>(&["specific_force", "rates", "position", "velocity", "quaternion"])
        .describe(&[
            ("specific_force_x", "True specific force along x_b (the plant's)"),
            ("specific_force_y", "True specific force along y_b"),
            ("specific_force_z", "True specific force along z_b"),
            ("p", "True body roll rate"),
            ("q", "True body pitch rate"),
            ("r", "True body yaw rate"),
            ("x", "True position x, inertial frame"),
            ("y", "True position y"),
            ("z", "True altitude z"),
            ("vx", "True velocity x, inertial frame"),
            ("vy", "True velocity y"),
            ("vz", "True velocity z"),
            ("q_w", "True attitude quaternion, scalar part (body to inertial)"),
            ("q_x", "True attitude quaternion, x part"),
            ("q_y", "True attitude quaternion, y part"),
            ("q_z", "True attitude quaternion, z part"),
        ])
        .into_iter()
        .collect();
    // Outputs: the bus's SensorReadings, each sample held until the next
    let all = ["accel", "gyro", "imu_time", "imu_count", "gps", "baro_pressure", "baro_time", "baro_count", "mag", "mag_time", "mag_count"];
    table.extend(bus::outputs::<Sensors, Out>(&all).map(|v| {
        let (inputs, initially): (&'static [&'static str], &'static [&'static str]) = match v.name.as_str() {
            "accel_x" => (&["specific_force_x"], IMU),
            "accel_y" => (&["specific_force_y"], IMU),
            "accel_z" => (&["specific_force_z"], IMU),
            "gyro_x" => (&["p"], IMU),
            "gyro_y" => (&["q"], IMU),
            "gyro_z" => (&["r"], IMU),
            "imu_time" | "imu_count" => (&[], &["imu_rate"]),
            "gps_x" => (&["x"], GPS),
            "gps_y" => (&["y"], GPS),
            "gps_z" => (&["z"], GPS),
            "gps_vx" => (&["vx"], GPS),
            "gps_vy" => (&["vy"], GPS),
            "gps_vz" => (&["vz"], GPS),
            "gps_time" | "gps_count" => (&[], &["gps_rate", "gps_latency"]),
            "baro_pressure" => (&["z"], BARO),
            "baro_time" | "baro_count" => (&[], &["baro_rate"]),
            "mag_x" | "mag_y" | "mag_z" => (ATTITUDE, MAG),
            _ => (&[], &["mag_rate"]),
        };
        v.discrete().depends_on(inputs).initially_depends_on(initially)
    }));
    table.extend([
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
    ]);
    table
}
