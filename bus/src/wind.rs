//! The wind at the vehicle: the Wind's outputs, the Quadrotor's inputs.

use model_description::units::*;

use crate::{Message, Port, Signal, real};

/// The wind velocity `wind_x, wind_y, wind_z`, inertial frame (an array, as the
/// aerodynamics use it).
pub type Wind = [f64; 3];

impl Message for Wind {
    const NAME: &'static str = "Wind";
    const ABOUT: &'static str = "Wind to Quadrotor: the air's velocity at the vehicle";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("wind_x", METER_PER_SECOND, "Wind velocity x at the vehicle, inertial frame", "wind"[0]),
            real!("wind_y", METER_PER_SECOND, "Wind velocity y at the vehicle, inertial frame", "wind"[1]),
            real!("wind_z", METER_PER_SECOND, "Wind velocity z at the vehicle, inertial frame (up)", "wind"[2]),
        ]
    }
}
