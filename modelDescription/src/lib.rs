//! The one place a model declares its variables.
//!
//! A model lists its variables once as a table of [`Variable`]s. Everything else is
//! derived from that table: the `modelDescription.xml` ([`xml::model_description`]), its
//! GUID ([`xml::guid`]), the value-reference dispatch in the FMI export layer, and the
//! variable reference in `docs/` ([`docs::variable_table`]). With the `read` feature it
//! also reads any FMU's modelDescription.xml ([`read`]).

pub mod docs;
pub mod parameters;
#[cfg(feature = "read")]
pub mod read;
pub mod units;
mod variable;
pub mod xml;
pub mod xml3;

pub use units::Unit;
pub use variable::{
    Causality, Check, Dependencies, EnumItem, Enumeration, Field, Kind, Role, ScalarType,
    VEHICLE_SLOTS, Variability, Variable,
};

/// What a model says about itself beyond its variables.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Name of the shared library and of the `.fmu` archive.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub default_experiment: DefaultExperiment,
    /// Also a Model Exchange model (its continuous states and their derivatives in the
    /// variable table): the modelDescription then has a `<ModelExchange>` element too.
    pub model_exchange: Option<ModelExchange>,
    /// The model computes exact directional derivatives (`providesDirectionalDerivative`):
    /// its `Model::directional_derivative` is implemented.
    pub directional_derivatives: bool,
    /// The model's FMU state can be saved, restored and serialized
    /// (`canGetAndSetFMUstate`, `canSerializeFMUstate`): false for a model whose state
    /// lives partly outside it (a bridge to another process), which the layer then
    /// refuses to save.
    pub fmu_state: bool,
}

#[derive(Debug, Clone, Copy)]
pub struct ModelExchange {
    /// How many event indicators the model has (`numberOfEventIndicators`).
    pub event_indicators: usize,
    /// A sampled-data model (a controller, a sensor, a filter): in Model Exchange it takes
    /// one Co-Simulation step at each time event, every `default_experiment.step_size`.
    pub sampled: bool,
}

impl ModelExchange {
    /// A sampled-data model with no continuous states and no state events.
    pub const SAMPLED: ModelExchange = ModelExchange {
        event_indicators: 0,
        sampled: true,
    };
}

#[derive(Debug, Clone, Copy)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// The log categories every quadfmu FMU declares, in the order of the modelDescription.
/// The names are the ones the FMI 2.0 standard recommends; each is used (the FMUs never
/// return fmi2Fatal, so they declare no logStatusFatal). `logAll` switches them all.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Lifecycle calls: instantiation, initialization, reset, termination",
    ),
    ("logStatusWarning", "Messages sent with status fmi2Warning"),
    ("logStatusDiscard", "Messages sent with status fmi2Discard"),
    ("logStatusError", "Messages sent with status fmi2Error"),
    ("logAll", "Every category above"),
];

pub const GENERATION_TOOL: &str = concat!("quadfmu ", env!("CARGO_PKG_VERSION"));
