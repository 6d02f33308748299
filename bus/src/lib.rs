//! The messages that pass between the models, each declared once (as PX4's `msg/`
//! declares uORB topics): its Rust struct and one table of its FMI variables — name,
//! unit, description and the field that holds the value.
//!
//! A model that reads or writes a message points a [`Port`] at the struct inside it and
//! builds its variable rows from the message's table ([`inputs`], [`outputs`]), adding
//! what is its own (dependencies, ranges, a description of its own where the meaning
//! differs: "Measured position x" rather than the plant's). Names and units then cannot
//! drift apart between the model that writes a signal and the models that read it, which
//! is what an SSP's by-name wiring relies on ([`find`]).

pub mod docs;
mod estimate;
mod perception;
mod readings;
mod reference;
mod rotor;
mod rows;
mod state;
mod wind;

#[cfg(test)]
mod tests;

pub use estimate::Estimate;
pub use model_description::{Field, Unit, field};
pub use perception::Perception;
pub use readings::{GpsFix, SensorReadings};
pub use reference::{JERK_NAMES, REFERENCE_NAMES, Reference};
pub use rotor::{ROTOR_COMMAND_NAMES, RotorCommand};
pub use rows::{Rows, inputs, names, outputs};
pub use state::{KINEMATICS_NAMES, State};
pub use wind::Wind;

use std::marker::PhantomData;

// The structs' serde names carry a `Bus` prefix: a model's FMU state is traced by type
// name (`fmu::snapshot`), and models have types of their own called `State` or `Estimate`.

/// Where a signal's value lives in `M`, and of which FMI type it is.
pub enum Value<M> {
    Real {
        unit: Unit,
        field: Field<M, f64>,
    },
    /// A count (no unit).
    Integer {
        field: Field<M, i32>,
    },
}

/// One variable of a message, as the models reached through port `P` see it.
pub struct Signal<M> {
    pub name: &'static str,
    /// The message struct's field that holds it (an array field holds several signals).
    pub field: &'static str,
    /// The message's own description (the writer's); a reader may word its own.
    pub description: &'static str,
    pub value: Value<M>,
}

impl<M> Signal<M> {
    pub fn unit(&self) -> Option<&Unit> {
        match &self.value {
            Value::Real { unit, .. } => Some(unit),
            Value::Integer { .. } => None,
        }
    }
}

/// A message: a struct whose fields are FMI variables.
pub trait Message: Sized + 'static {
    /// The struct's name, as errors and docs name the message.
    const NAME: &'static str;
    /// What it carries, from whom to whom.
    const ABOUT: &'static str;
    /// The message's table: one row per variable, in the order writers declare them.
    fn signals<M, P: Port<M, Message = Self>>() -> Vec<Signal<M>>;
}

/// Where model `M` keeps a message: a zero-sized type per port (see [`port!`]), so the
/// row accessors are plain functions, as the export layer needs.
pub trait Port<M>: 'static {
    type Message: Message;
    const AT: Field<M, Self::Message>;
}

/// The message itself, for tables read without a model (docs, wiring, tests).
pub struct Whole<T>(PhantomData<T>);

impl<T: Message> Port<T> for Whole<T> {
    type Message = T;
    const AT: Field<T, T> = Field::plain_path(|m| m);
}

/// Declares a port: `bus::port!(pub Truth: Sensors => bus::State, truth);` — the message
/// at `Sensors::truth`, a path of fields (as [`field!`] takes), so the export layer may
/// read and write the values in place.
#[macro_export]
macro_rules! port {
    ($vis:vis $port:ident: $model:ty => $message:ty, $($path:tt)+) => {
        $vis struct $port;
        impl $crate::Port<$model> for $port {
            type Message = $message;
            const AT: $crate::Field<$model, $message> = $crate::field!($($path)+);
        }
    };
}

/// A row of a message's table (inside `Message::signals`): the value at `$path` of the
/// message, reached through the port's field.
macro_rules! real {
    // A message that is an array: `$field` names it.
    ($name:literal, $unit:expr, $description:literal, $field:literal [$i:literal]) => {
        $crate::Signal {
            name: $name,
            field: $field,
            description: $description,
            value: $crate::Value::Real {
                unit: $unit,
                field: $crate::Field {
                    access: |m: &mut M| &mut (P::AT.access)(m)[$i],
                    plain_path: P::AT.plain_path,
                },
            },
        }
    };
    ($name:literal, $unit:expr, $description:literal, $head:ident $($rest:tt)*) => {
        $crate::Signal {
            name: $name,
            field: stringify!($head),
            description: $description,
            value: $crate::Value::Real {
                unit: $unit,
                field: $crate::Field {
                    access: |m: &mut M| &mut (P::AT.access)(m).$head $($rest)*,
                    plain_path: P::AT.plain_path,
                },
            },
        }
    };
}

/// A count row, as [`real!`].
macro_rules! count {
    ($name:literal, $description:literal, $head:ident $($rest:tt)*) => {
        $crate::Signal {
            name: $name,
            field: stringify!($head),
            description: $description,
            value: $crate::Value::Integer {
                field: $crate::Field {
                    access: |m: &mut M| &mut (P::AT.access)(m).$head $($rest)*,
                    plain_path: P::AT.plain_path,
                },
            },
        }
    };
}
pub(crate) use {count, real};

/// A bus variable as packaging sees it: which message declares it, and its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub message: &'static str,
    pub name: &'static str,
    /// The unit's name (`m`, `rad/s`); `None` for a count.
    pub unit: Option<&'static str>,
}

fn entries<T: Message>() -> impl Iterator<Item = Entry> {
    T::signals::<T, Whole<T>>().into_iter().map(|s| Entry {
        message: T::NAME,
        name: s.name,
        unit: s.unit().map(|u| u.name),
    })
}

/// Every variable of every message, message by message.
pub fn catalog() -> Vec<Entry> {
    let mut all: Vec<Entry> = entries::<Reference>().collect();
    all.extend(entries::<State>());
    all.extend(entries::<RotorCommand>());
    all.extend(entries::<Wind>());
    all.extend(entries::<SensorReadings>());
    all.extend(entries::<Estimate>());
    all.extend(entries::<Perception>());
    all
}

/// The messages that declare a variable `name` (the plant's state and the Ekf's estimate
/// share the kinematic names, so a controller reads either).
pub fn find(name: &str) -> Vec<Entry> {
    catalog().into_iter().filter(|e| e.name == name).collect()
}
