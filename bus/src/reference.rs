//! The reference a controller tracks: the Trajectory's outputs.

use model_description::units::*;
use serde::{Deserialize, Serialize};

use crate::{Message, Port, Signal, real};

/// Position, velocity, acceleration, jerk and snap to track, and the yaw angle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BusReference")]
pub struct Reference {
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub acceleration: [f64; 3],
    pub jerk: [f64; 3],
    pub snap: [f64; 3],
    pub psi: f64,
}

/// The reference every controller reads, in table order.
pub const REFERENCE_NAMES: [&str; 10] = [
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "ax_ref", "ay_ref", "az_ref",
    "psi_ref",
];
/// The jerk feed-forward some controllers read too.
pub const JERK_NAMES: [&str; 3] = ["jx_ref", "jy_ref", "jz_ref"];

impl Message for Reference {
    const NAME: &'static str = "Reference";
    const ABOUT: &'static str = "Trajectory to controllers: where the vehicle should be";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("x_ref", METER, "Reference position x", position[0]),
            real!("y_ref", METER, "Reference position y", position[1]),
            real!("z_ref", METER, "Reference altitude z", position[2]),
            real!("vx_ref", METER_PER_SECOND, "Reference velocity x", velocity[0]),
            real!("vy_ref", METER_PER_SECOND, "Reference velocity y", velocity[1]),
            real!("vz_ref", METER_PER_SECOND, "Reference velocity z", velocity[2]),
            real!("ax_ref", METER_PER_SECOND2, "Reference acceleration x", acceleration[0]),
            real!("ay_ref", METER_PER_SECOND2, "Reference acceleration y", acceleration[1]),
            real!("az_ref", METER_PER_SECOND2, "Reference acceleration z", acceleration[2]),
            real!("psi_ref", RADIAN, "Reference yaw angle", psi),
            real!("jx_ref", METER_PER_SECOND3, "Reference jerk x", jerk[0]),
            real!("jy_ref", METER_PER_SECOND3, "Reference jerk y", jerk[1]),
            real!("jz_ref", METER_PER_SECOND3, "Reference jerk z", jerk[2]),
            real!("sx_ref", METER_PER_SECOND4, "Reference snap x", snap[0]),
            real!("sy_ref", METER_PER_SECOND4, "Reference snap y", snap[1]),
            real!("sz_ref", METER_PER_SECOND4, "Reference snap z", snap[2]),
        ]
    }
}
