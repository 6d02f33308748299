//! The vehicle's state: the Quadrotor's outputs (and, for the kinematics, the Ekf's).

use model_description::units::*;
use serde::{Deserialize, Serialize};

use crate::{Message, Port, Signal, real};

/// What the plant says of itself, inertial frame unless named body (`_b`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BusState")]
pub struct State {
    pub position: [f64; 3],
    /// ZYX Euler angles φ, θ, ψ.
    pub attitude: [f64; 3],
    /// Inertial velocity.
    pub velocity: [f64; 3],
    /// Body rates p, q, r.
    pub rates: [f64; 3],
    /// Actual rotor speeds.
    pub omega: [f64; 4],
    /// Inertial acceleration of the centre of mass.
    pub acceleration: [f64; 3],
    /// What an accelerometer at the centre of mass measures: `Rᵀ(a + g·e_z)`, body frame.
    pub specific_force: [f64; 3],
    /// The attitude quaternion (w, x, y, z), body to inertial.
    pub quaternion: [f64; 4],
}

/// The measured state every controller reads (position, attitude, velocity, rates).
pub const KINEMATICS_NAMES: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
];

impl Message for State {
    const NAME: &'static str = "State";
    const ABOUT: &'static str =
        "Quadrotor to controllers, Sensors and Wind: the true state of the vehicle";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("x", METER, "Position x of the centre of mass, inertial frame", position[0]),
            real!("y", METER, "Position y of the centre of mass, inertial frame", position[1]),
            real!("z", METER, "Altitude z of the centre of mass (up), inertial frame", position[2]),
            real!("phi", RADIAN, "Roll angle (ZYX Euler), in (-pi, pi]", attitude[0]),
            real!("theta", RADIAN, "Pitch angle (ZYX Euler), in [-pi/2, pi/2]", attitude[1]),
            real!("psi", RADIAN, "Yaw angle (ZYX Euler), continuous: counts whole turns, returns to its start after a loop", attitude[2]),
            real!("vx", METER_PER_SECOND, "Velocity x, inertial frame", velocity[0]),
            real!("vy", METER_PER_SECOND, "Velocity y, inertial frame", velocity[1]),
            real!("vz", METER_PER_SECOND, "Velocity z, inertial frame", velocity[2]),
            real!("p", RADIAN_PER_SECOND, "Body roll rate (seed dynamics: d(phi)/dt)", rates[0]),
            real!("q", RADIAN_PER_SECOND, "Body pitch rate (seed dynamics: d(theta)/dt)", rates[1]),
            real!("r", RADIAN_PER_SECOND, "Body yaw rate (seed dynamics: d(psi)/dt)", rates[2]),
            real!("omega[1]", ROTOR_SPEED, "Actual speed of rotor 1", omega[0]),
            real!("omega[2]", ROTOR_SPEED, "Actual speed of rotor 2", omega[1]),
            real!("omega[3]", ROTOR_SPEED, "Actual speed of rotor 3", omega[2]),
            real!("omega[4]", ROTOR_SPEED, "Actual speed of rotor 4", omega[3]),
            real!("ax", METER_PER_SECOND2, "Inertial acceleration x of the centre of mass (0 while resting on the ground)", acceleration[0]),
            real!("ay", METER_PER_SECOND2, "Inertial acceleration y of the centre of mass", acceleration[1]),
            real!("az", METER_PER_SECOND2, "Inertial acceleration z of the centre of mass", acceleration[2]),
            real!("specific_force_x", METER_PER_SECOND2, "Specific force (what an accelerometer at the CoM reads) along x_b: R^T (a + g e_z)", specific_force[0]),
            real!("specific_force_y", METER_PER_SECOND2, "Specific force along y_b", specific_force[1]),
            real!("specific_force_z", METER_PER_SECOND2, "Specific force along z_b (+g at rest)", specific_force[2]),
            real!("q_w", ONE, "Attitude quaternion, scalar part (body to inertial)", quaternion[0]),
            real!("q_x", ONE, "Attitude quaternion, x part", quaternion[1]),
            real!("q_y", ONE, "Attitude quaternion, y part", quaternion[2]),
            real!("q_z", ONE, "Attitude quaternion, z part", quaternion[3]),
        ]
    }
}
