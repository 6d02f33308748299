//! What the sensors read: the Sensors' outputs, the Ekf's inputs.

use model_description::units::*;
use serde::{Deserialize, Serialize};

use crate::{Message, Port, Signal, count, real};

/// A GPS fix: valid at `time`, the `count`-th shown.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BusGpsFix")]
pub struct GpsFix {
    pub time: f64,
    pub count: i32,
    pub position: [f64; 3],
    pub velocity: [f64; 3],
}

/// The latest sample of each sensor, held between samples; a sensor's count changes
/// when it gives a new one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BusSensorReadings")]
pub struct SensorReadings {
    pub accel: [f64; 3],
    pub gyro: [f64; 3],
    pub imu_time: f64,
    pub imu_count: i32,
    pub gps: GpsFix,
    pub baro_pressure: f64,
    pub baro_time: f64,
    pub baro_count: i32,
    pub mag: [f64; 3],
    pub mag_time: f64,
    pub mag_count: i32,
}

impl Message for SensorReadings {
    const NAME: &'static str = "SensorReadings";
    const ABOUT: &'static str = "Sensors to Ekf: IMU, GPS, barometer and magnetometer samples";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("accel_x", METER_PER_SECOND2, "Accelerometer x_b: specific force with scale error, biases, noise, saturation; held between samples", accel[0]),
            real!("accel_y", METER_PER_SECOND2, "Accelerometer y_b", accel[1]),
            real!("accel_z", METER_PER_SECOND2, "Accelerometer z_b (+g at rest)", accel[2]),
            real!("gyro_x", RADIAN_PER_SECOND, "Gyroscope x_b: body roll rate with scale error, biases, noise, saturation", gyro[0]),
            real!("gyro_y", RADIAN_PER_SECOND, "Gyroscope y_b", gyro[1]),
            real!("gyro_z", RADIAN_PER_SECOND, "Gyroscope z_b", gyro[2]),
            real!("imu_time", SECOND, "Time of the IMU sample shown", imu_time),
            count!("imu_count", "IMU samples given so far (a new sample when it changes)", imu_count),
            real!("gps_x", METER, "GPS position x (local, inertial frame) measured at gps_time, shown gps_latency later", gps.position[0]),
            real!("gps_y", METER, "GPS position y", gps.position[1]),
            real!("gps_z", METER, "GPS altitude z", gps.position[2]),
            real!("gps_vx", METER_PER_SECOND, "GPS velocity x", gps.velocity[0]),
            real!("gps_vy", METER_PER_SECOND, "GPS velocity y", gps.velocity[1]),
            real!("gps_vz", METER_PER_SECOND, "GPS velocity z", gps.velocity[2]),
            real!("gps_time", SECOND, "Time of validity of the fix shown (its measurement instant)", gps.time),
            count!("gps_count", "Fixes shown so far (0 until the first arrives)", gps.count),
            real!("baro_pressure", PASCAL, "Static pressure: ISA troposphere at the true altitude, plus noise", baro_pressure),
            real!("baro_time", SECOND, "Time of the barometer sample shown", baro_time),
            count!("baro_count", "Barometer samples given so far", baro_count),
            real!("mag_x", MICROTESLA, "Magnetometer x_b: the Earth's field in the body frame, plus noise", mag[0]),
            real!("mag_y", MICROTESLA, "Magnetometer y_b", mag[1]),
            real!("mag_z", MICROTESLA, "Magnetometer z_b", mag[2]),
            real!("mag_time", SECOND, "Time of the magnetometer sample shown", mag_time),
            count!("mag_count", "Magnetometer samples given so far", mag_count),
        ]
    }
}
