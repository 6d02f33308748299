//! What a vehicle perceives around it: the World's outputs for one vehicle (the World
//! writes each as `NAME_k` for vehicle k), which guidance reads.

use model_description::units::*;
use serde::{Deserialize, Serialize};

use crate::{Message, Port, Signal, real};

/// The nearest obstacle and the nearest other vehicle, inertial frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BusPerception")]
pub struct Perception {
    /// From the vehicle's sphere to the nearest obstacle's surface.
    pub obstacle_clearance: f64,
    /// From the vehicle's centre to the nearest obstacle point.
    pub obstacle_vector: [f64; 3],
    /// The obstacle's outward unit normal there.
    pub obstacle_normal: [f64; 3],
    /// Between the vehicle's sphere and the nearest other vehicle's.
    pub vehicle_clearance: f64,
    /// The nearest other vehicle's position and velocity relative to this one.
    pub neighbor_position: [f64; 3],
    pub neighbor_velocity: [f64; 3],
}

impl Message for Perception {
    const NAME: &'static str = "Perception";
    const ABOUT: &'static str = "World to guidance (as `NAME_k` for vehicle k): the nearest obstacle and the nearest other vehicle";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("obstacle_clearance", METER, "Distance from the vehicle's sphere to the nearest obstacle's surface; negative: inside it", obstacle_clearance),
            real!("obstacle_dx", METER, "From the vehicle's centre to the nearest obstacle point, x", obstacle_vector[0]),
            real!("obstacle_dy", METER, "From the vehicle's centre to the nearest obstacle point, y", obstacle_vector[1]),
            real!("obstacle_dz", METER, "From the vehicle's centre to the nearest obstacle point, z", obstacle_vector[2]),
            real!("obstacle_nx", ONE, "Outward unit normal of the nearest obstacle at that point, x", obstacle_normal[0]),
            real!("obstacle_ny", ONE, "Outward unit normal, y", obstacle_normal[1]),
            real!("obstacle_nz", ONE, "Outward unit normal, z", obstacle_normal[2]),
            real!("vehicle_clearance", METER, "Distance between the vehicle's sphere and the nearest other vehicle's", vehicle_clearance),
            real!("neighbor_dx", METER, "Position of the nearest other vehicle relative to this one, x", neighbor_position[0]),
            real!("neighbor_dy", METER, "Relative position of the nearest other vehicle, y", neighbor_position[1]),
            real!("neighbor_dz", METER, "Relative position of the nearest other vehicle, z", neighbor_position[2]),
            real!("neighbor_dvx", METER_PER_SECOND, "Velocity of the nearest other vehicle relative to this one, x", neighbor_velocity[0]),
            real!("neighbor_dvy", METER_PER_SECOND, "Relative velocity of the nearest other vehicle, y", neighbor_velocity[1]),
            real!("neighbor_dvz", METER_PER_SECOND, "Relative velocity of the nearest other vehicle, z", neighbor_velocity[2]),
        ]
    }
}
