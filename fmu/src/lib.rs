//! The FMI 2.0 Co-Simulation export layer, written once for every quadfmu model.
//!
//! A model implements [`Model`]: its variable table, its defaults, how it initializes,
//! how it advances one communication step and how it computes its outputs. [`export_fmu!`]
//! then defines every FMI 2.0 common and Co-Simulation function for it, each checked at
//! compile time against the standard's `fmi2...TYPE` typedef. The layer owns the C
//! boundary: the instance state machine, value-reference dispatch, logging, FMU state and
//! panic containment.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod api;
pub mod defaults;
mod exchange;
mod instance;
mod logger;
pub mod panic;
mod snapshot;
mod table;

pub use fmi_sys::fmi2 as sys;
pub use logger::Logger;
pub use model_description;
pub use model_description::field;

use model_description::{ModelInfo, Variable};
use serde::{Serialize, de::DeserializeOwned};

/// A model failed: the message says why, in terms a user can act on.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ModelError {}

impl From<String> for ModelError {
    fn from(s: String) -> Self {
        ModelError(s)
    }
}

impl From<&str> for ModelError {
    fn from(s: &str) -> Self {
        ModelError(s.to_string())
    }
}

/// A co-simulation model: the only thing a model file implements.
///
/// All of the model's data (parameters, inputs, outputs, internal states) lives in
/// `Self`; the variable table reaches into it, and FMU state is a serialized copy of it.
///
/// The layer keeps one promise on the model's behalf: whenever a master reads an output,
/// it is what [`Model::calculate_outputs`] gives for the current state and inputs. It
/// calls that function lazily, before the first read after anything changed.
pub trait Model: Clone + Serialize + DeserializeOwned + Send + 'static {
    const INFO: ModelInfo;

    /// Whether [`Model::do_step`] starts from the sample its outputs show: if so, the
    /// layer brings the outputs up to date before each step (a no-op when a master has
    /// just read them), and the step need not recompute what `calculate_outputs` did.
    const STEPS_FROM_OUTPUTS: bool = false;

    /// The variable table. Value references are positions in this list.
    fn variables() -> Vec<Variable<Self>>;

    /// The model with every variable at its start value.
    fn new() -> Self;

    /// Tells the model where the FMU's resources folder is (from `fmuResourceLocation`),
    /// once, before any value is set; models that read files from it keep the path.
    fn set_resources(&mut self, _dir: &std::path::Path) {}

    /// Checks the parameters together (what a single variable's range cannot say). Runs
    /// after every change of a parameter, in every state, and at the end of
    /// initialization; a refusal leaves the values as they were.
    fn validate(&self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Sets the states from the parameters at `start_time`. Called when initialization
    /// ends, and before outputs are read during initialization; it must give the same
    /// result when called again.
    fn initialize(&mut self, start_time: f64, log: &Logger) -> Result<(), ModelError>;

    /// Advances the states from `time` by `step` (> 0) with the inputs held.
    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError>;

    /// Computes every output from the current states, inputs and parameters. Must not
    /// change the states: calling it twice gives the same outputs.
    fn calculate_outputs(&mut self) -> Result<(), ModelError>;

    // --- Model Exchange (a model whose INFO has `model_exchange`) -----------------------
    // Its table declares the continuous states (`Variable::state`) and their derivatives
    // (`Variable::derivative`); the layer reads and writes those fields for the
    // fmi2Get/SetContinuousStates and fmi2GetDerivatives calls.

    /// The master wrote the continuous states (or restored them): bring anything kept
    /// beside them up to date.
    fn states_set(&mut self) {}

    /// Computes the derivatives at the current time, states and inputs.
    fn derivatives(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// The event indicators (`numberOfEventIndicators` of them) at the current time,
    /// states and inputs: an event is where one changes sign.
    fn event_indicators(&mut self, _z: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }

    /// Event Mode at `time`: the model acts on its events (state resets, mode changes).
    /// Returns whether the continuous states changed.
    fn update_discrete_states(&mut self, _time: f64, _log: &Logger) -> Result<bool, ModelError> {
        Ok(false)
    }

    /// The master's solver completed a step at the current time and states.
    fn completed_integrator_step(&mut self) {}

    /// The time the master integrates at (Model Exchange).
    fn set_time(&mut self, _time: f64) {}
}

/// The modelDescription.xml of model `M`.
pub fn model_description_xml<M: Model>() -> Result<String, String> {
    model_description_with(&mut M::new())
}

/// The modelDescription.xml of model `M` with the start values of `defaults`.
pub fn model_description_with<M: Model>(defaults: &mut M) -> Result<String, String> {
    model_description::xml::model_description(&M::INFO, &M::variables(), defaults)
}

/// The GUID of model `M`, as its modelDescription.xml states it.
pub fn guid<M: Model>() -> Result<String, String> {
    guid_with(&mut M::new())
}

/// The GUID of model `M` with the start values of `defaults`.
pub fn guid_with<M: Model>(defaults: &mut M) -> Result<String, String> {
    model_description::xml::guid(&M::INFO, &M::variables(), defaults)
}

/// The Markdown variable reference of model `M`.
pub fn variable_docs<M: Model>() -> Result<String, String> {
    model_description::docs::variable_table(&M::INFO, &M::variables(), &mut M::new())
}

/// Defines every FMI 2.0 common and Co-Simulation function for a [`Model`], in the crate
/// that builds the model's shared library. Each definition is checked against the
/// standard's function typedef, so a wrong signature does not compile.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        /// The modelDescription.xml of this library's model, for the packaging tool:
        /// copies up to `capacity` bytes (NUL-terminated) into `buffer` and returns the
        /// length of the whole text ("error: …" if it cannot be made).
        ///
        /// # Safety
        /// `buffer` must point to `capacity` writable bytes, or be NULL with capacity 0.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn quadfmu_model_description(buffer: *mut ::std::ffi::c_char, capacity: usize) -> usize {
            $crate::panic::quiet();
            // SAFETY: the caller provides the buffer as documented above.
            unsafe { $crate::api::describe::<$model>($crate::api::Text::ModelDescription, ::std::ptr::null(), buffer, capacity) }
        }

        /// The modelDescription.xml with start values from `parameters` (the text of a
        /// resources/parameters.txt), or "error: …"; copied as above.
        ///
        /// # Safety
        /// `parameters` is a NUL-terminated string; `buffer` as for `quadfmu_model_description`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn quadfmu_model_description_with(
            parameters: *const ::std::ffi::c_char,
            buffer: *mut ::std::ffi::c_char,
            capacity: usize,
        ) -> usize {
            $crate::panic::quiet();
            // SAFETY: the caller provides the string and the buffer as documented above.
            unsafe { $crate::api::describe::<$model>($crate::api::Text::ModelDescription, parameters, buffer, capacity) }
        }

        /// The Markdown variable reference of this library's model; as above.
        ///
        /// # Safety
        /// As for `quadfmu_model_description`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn quadfmu_variable_docs(buffer: *mut ::std::ffi::c_char, capacity: usize) -> usize {
            $crate::panic::quiet();
            // SAFETY: the caller provides the buffer as documented above.
            unsafe { $crate::api::describe::<$model>($crate::api::Text::VariableDocs, ::std::ptr::null(), buffer, capacity) }
        }

        $crate::__export_functions! { $model;
            fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE = get_types_platform() -> *const ::std::ffi::c_char;
            fmi2GetVersion: fmi2GetVersionTYPE = get_version() -> *const ::std::ffi::c_char;
            fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE = set_debug_logging(c: $crate::sys::fmi2Component, on: $crate::sys::fmi2Boolean, n: usize, categories: *const $crate::sys::fmi2String) -> $crate::sys::fmi2Status;
            fmi2Instantiate: fmi2InstantiateTYPE = instantiate(name: $crate::sys::fmi2String, kind: $crate::sys::fmi2Type, guid: $crate::sys::fmi2String, resources: $crate::sys::fmi2String, functions: *const $crate::sys::fmi2CallbackFunctions, visible: $crate::sys::fmi2Boolean, logging_on: $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Component;
            fmi2FreeInstance: fmi2FreeInstanceTYPE = free_instance(c: $crate::sys::fmi2Component) -> ();
            fmi2SetupExperiment: fmi2SetupExperimentTYPE = setup_experiment(c: $crate::sys::fmi2Component, tolerance_defined: $crate::sys::fmi2Boolean, tolerance: $crate::sys::fmi2Real, start: $crate::sys::fmi2Real, stop_defined: $crate::sys::fmi2Boolean, stop: $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE = enter_initialization_mode(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE = exit_initialization_mode(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2Terminate: fmi2TerminateTYPE = terminate(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2Reset: fmi2ResetTYPE = reset(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2GetReal: fmi2GetRealTYPE = get_real(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2GetInteger: fmi2GetIntegerTYPE = get_integer(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *mut $crate::sys::fmi2Integer) -> $crate::sys::fmi2Status;
            fmi2GetBoolean: fmi2GetBooleanTYPE = get_boolean(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *mut $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status;
            fmi2GetString: fmi2GetStringTYPE = get_string(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *mut $crate::sys::fmi2String) -> $crate::sys::fmi2Status;
            fmi2SetReal: fmi2SetRealTYPE = set_real(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *const $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2SetInteger: fmi2SetIntegerTYPE = set_integer(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *const $crate::sys::fmi2Integer) -> $crate::sys::fmi2Status;
            fmi2SetBoolean: fmi2SetBooleanTYPE = set_boolean(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *const $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status;
            fmi2SetString: fmi2SetStringTYPE = set_string(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, values: *const $crate::sys::fmi2String) -> $crate::sys::fmi2Status;
            fmi2GetFMUstate: fmi2GetFMUstateTYPE = get_fmu_state(c: $crate::sys::fmi2Component, state: *mut $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status;
            fmi2SetFMUstate: fmi2SetFMUstateTYPE = set_fmu_state(c: $crate::sys::fmi2Component, state: $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status;
            fmi2FreeFMUstate: fmi2FreeFMUstateTYPE = free_fmu_state(c: $crate::sys::fmi2Component, state: *mut $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status;
            fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE = serialized_fmu_state_size(c: $crate::sys::fmi2Component, state: $crate::sys::fmi2FMUstate, size: *mut usize) -> $crate::sys::fmi2Status;
            fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE = serialize_fmu_state(c: $crate::sys::fmi2Component, state: $crate::sys::fmi2FMUstate, bytes: *mut $crate::sys::fmi2Byte, size: usize) -> $crate::sys::fmi2Status;
            fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE = deserialize_fmu_state(c: $crate::sys::fmi2Component, bytes: *const $crate::sys::fmi2Byte, size: usize, state: *mut $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status;
            fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE = get_directional_derivative(c: $crate::sys::fmi2Component, unknowns: *const $crate::sys::fmi2ValueReference, n_unknowns: usize, knowns: *const $crate::sys::fmi2ValueReference, n_knowns: usize, dv_known: *const $crate::sys::fmi2Real, dv_unknown: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE = set_real_input_derivatives(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, order: *const $crate::sys::fmi2Integer, values: *const $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE = get_real_output_derivatives(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, n: usize, order: *const $crate::sys::fmi2Integer, values: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2EnterEventMode: fmi2EnterEventModeTYPE = enter_event_mode(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE = new_discrete_states(c: $crate::sys::fmi2Component, info: *mut $crate::sys::fmi2EventInfo) -> $crate::sys::fmi2Status;
            fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE = enter_continuous_time_mode(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE = completed_integrator_step(c: $crate::sys::fmi2Component, no_set_prior: $crate::sys::fmi2Boolean, enter_event_mode: *mut $crate::sys::fmi2Boolean, terminate_simulation: *mut $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status;
            fmi2SetTime: fmi2SetTimeTYPE = set_time(c: $crate::sys::fmi2Component, time: $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE = set_continuous_states(c: $crate::sys::fmi2Component, x: *const $crate::sys::fmi2Real, nx: usize) -> $crate::sys::fmi2Status;
            fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE = get_continuous_states(c: $crate::sys::fmi2Component, x: *mut $crate::sys::fmi2Real, nx: usize) -> $crate::sys::fmi2Status;
            fmi2GetDerivatives: fmi2GetDerivativesTYPE = get_derivatives(c: $crate::sys::fmi2Component, dx: *mut $crate::sys::fmi2Real, nx: usize) -> $crate::sys::fmi2Status;
            fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE = get_event_indicators(c: $crate::sys::fmi2Component, z: *mut $crate::sys::fmi2Real, ni: usize) -> $crate::sys::fmi2Status;
            fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE = get_nominals_of_continuous_states(c: $crate::sys::fmi2Component, x: *mut $crate::sys::fmi2Real, nx: usize) -> $crate::sys::fmi2Status;
            fmi2DoStep: fmi2DoStepTYPE = do_step(c: $crate::sys::fmi2Component, time: $crate::sys::fmi2Real, step: $crate::sys::fmi2Real, no_set_prior: $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status;
            fmi2CancelStep: fmi2CancelStepTYPE = cancel_step(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status;
            fmi2GetStatus: fmi2GetStatusTYPE = get_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Status) -> $crate::sys::fmi2Status;
            fmi2GetRealStatus: fmi2GetRealStatusTYPE = get_real_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status;
            fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE = get_integer_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Integer) -> $crate::sys::fmi2Status;
            fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE = get_boolean_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status;
            fmi2GetStringStatus: fmi2GetStringStatusTYPE = get_string_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2String) -> $crate::sys::fmi2Status;
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __export_functions {
    ($model:ty; $( $name:ident : $ty:ident = $imp:ident ( $($arg:ident : $argty:ty),* ) -> $ret:ty ; )*) => {
        $(
            /// FMI 2.0 entry point, generated by `fmu::export_fmu!`.
            ///
            /// # Safety
            /// Called by an FMI master with arguments as the FMI 2.0 standard specifies.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $argty),*) -> $ret {
                // Panics in this library are reported through the FMU's logger, not stderr.
                $crate::panic::quiet();
                // SAFETY: the master keeps the FMI 2.0 calling contract; the layer checks
                // every pointer and value it can and refuses the rest.
                unsafe { $crate::api::$imp::<$model>($($arg),*) }
            }
            const _: $crate::sys::$ty = Some($name);
        )*
    };
}
