//! Propulsion as it is: a propeller by blade-element momentum theory ([`bemt`]) on an
//! airfoil polar ([`airfoil`]) and a blade geometry read from TOML ([`propeller`]), the DC
//! motor that turns it and its ESC ([`motor`]), and the battery that feeds them
//! ([`battery`]). Each module is the equations of its model; the plant puts them together.

pub mod airfoil;
pub mod battery;
pub mod bemt;
pub mod motor;
pub mod propeller;
mod roots;
pub mod table;

pub use airfoil::Polar;
pub use battery::{Battery, BatteryState};
pub use bemt::{Conditions, Loads};
pub use motor::{Esc, Motor};
pub use propeller::{Propeller, Station};
pub use table::RotorTable;
