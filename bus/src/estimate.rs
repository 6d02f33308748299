//! The Ekf's estimate: under the plant's names, so a controller reads it in place of the
//! true state, and what the filter knows of itself.

use model_description::units::*;
use serde::{Deserialize, Serialize};

use crate::{Message, Port, Signal, real};

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BusEstimate")]
pub struct Estimate {
    pub position: [f64; 3],
    /// ZYX Euler angles φ, θ, ψ.
    pub attitude: [f64; 3],
    pub velocity: [f64; 3],
    /// Body rates: the gyroscope less its estimated bias.
    pub rates: [f64; 3],
    pub quaternion: [f64; 4],
    pub accel_bias: [f64; 3],
    pub gyro_bias: [f64; 3],
    pub sigma_position: [f64; 3],
    pub sigma_velocity: [f64; 3],
    pub sigma_attitude: [f64; 3],
}

impl Message for Estimate {
    const NAME: &'static str = "Estimate";
    const ABOUT: &'static str = "Ekf to controllers: the estimated state, in place of the true one";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("x", METER, "Estimated position x (inertial), carried forward to now", position[0]),
            real!("y", METER, "Estimated position y", position[1]),
            real!("z", METER, "Estimated altitude z", position[2]),
            real!("phi", RADIAN, "Estimated roll angle (ZYX Euler)", attitude[0]),
            real!("theta", RADIAN, "Estimated pitch angle", attitude[1]),
            real!("psi", RADIAN, "Estimated yaw angle, continuous as the plant's", attitude[2]),
            real!("vx", METER_PER_SECOND, "Estimated velocity x (inertial)", velocity[0]),
            real!("vy", METER_PER_SECOND, "Estimated velocity y", velocity[1]),
            real!("vz", METER_PER_SECOND, "Estimated velocity z", velocity[2]),
            real!("p", RADIAN_PER_SECOND, "Body roll rate: gyroscope less its estimated bias", rates[0]),
            real!("q", RADIAN_PER_SECOND, "Body pitch rate", rates[1]),
            real!("r", RADIAN_PER_SECOND, "Body yaw rate", rates[2]),
            real!("q_w", ONE, "Estimated attitude quaternion, scalar part", quaternion[0]),
            real!("q_x", ONE, "Estimated attitude quaternion, x part", quaternion[1]),
            real!("q_y", ONE, "Estimated attitude quaternion, y part", quaternion[2]),
            real!("q_z", ONE, "Estimated attitude quaternion, z part", quaternion[3]),
            real!("accel_bias_x", METER_PER_SECOND2, "Estimated accelerometer bias x_b", accel_bias[0]),
            real!("accel_bias_y", METER_PER_SECOND2, "Estimated accelerometer bias y_b", accel_bias[1]),
            real!("accel_bias_z", METER_PER_SECOND2, "Estimated accelerometer bias z_b", accel_bias[2]),
            real!("gyro_bias_x", RADIAN_PER_SECOND, "Estimated gyroscope bias x_b", gyro_bias[0]),
            real!("gyro_bias_y", RADIAN_PER_SECOND, "Estimated gyroscope bias y_b", gyro_bias[1]),
            real!("gyro_bias_z", RADIAN_PER_SECOND, "Estimated gyroscope bias z_b", gyro_bias[2]),
            real!("sigma_x", METER, "Standard deviation of the position estimate x, at the fusion horizon", sigma_position[0]),
            real!("sigma_y", METER, "Standard deviation of the position estimate y", sigma_position[1]),
            real!("sigma_z", METER, "Standard deviation of the altitude estimate", sigma_position[2]),
            real!("sigma_vx", METER_PER_SECOND, "Standard deviation of the velocity estimate x", sigma_velocity[0]),
            real!("sigma_vy", METER_PER_SECOND, "Standard deviation of the velocity estimate y", sigma_velocity[1]),
            real!("sigma_vz", METER_PER_SECOND, "Standard deviation of the velocity estimate z", sigma_velocity[2]),
            real!("sigma_roll", RADIAN, "Standard deviation of the attitude error about x_b", sigma_attitude[0]),
            real!("sigma_pitch", RADIAN, "Standard deviation of the attitude error about y_b", sigma_attitude[1]),
            real!("sigma_yaw", RADIAN, "Standard deviation of the attitude error about z_b", sigma_attitude[2]),
        ]
    }
}
