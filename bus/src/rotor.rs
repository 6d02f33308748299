//! The rotor speed commands: a controller's outputs, the Quadrotor's inputs.

use model_description::units::*;

use crate::{Message, Port, Signal, real};

/// `omega_cmd[1..4]`, rotor 1 first. An array rather than a struct of one: the plant's
/// and the controllers' arithmetic index it.
pub type RotorCommand = [f64; 4];

/// The four outputs every controller must have.
pub const ROTOR_COMMAND_NAMES: [&str; 4] = [
    "omega_cmd[1]",
    "omega_cmd[2]",
    "omega_cmd[3]",
    "omega_cmd[4]",
];

impl Message for RotorCommand {
    const NAME: &'static str = "RotorCommand";
    const ABOUT: &'static str = "Controller to Quadrotor: the speed each rotor should turn at";

    #[rustfmt::skip]
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>> {
        vec![
            real!("omega_cmd[1]", ROTOR_SPEED, "Commanded speed of rotor 1 (CCW, at (-l, -l))", "omega_cmd"[0]),
            real!("omega_cmd[2]", ROTOR_SPEED, "Commanded speed of rotor 2 (CCW, at (+l, +l))", "omega_cmd"[1]),
            real!("omega_cmd[3]", ROTOR_SPEED, "Commanded speed of rotor 3 (CW, at (-l, +l))", "omega_cmd"[2]),
            real!("omega_cmd[4]", ROTOR_SPEED, "Commanded speed of rotor 4 (CW, at (+l, -l))", "omega_cmd"[3]),
        ]
    }
}
