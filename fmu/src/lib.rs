//! The FMI export layer, written once for every quadfmu model: FMI 2.0 and FMI 3.0,
//! Co-Simulation and Model Exchange, from one shared library.
//!
//! A model implements [`Model`]: its variable table, its defaults, how it initializes,
//! how it advances one communication step and how it computes its outputs (and, for Model
//! Exchange, its derivatives and events). [`export_fmu!`] then defines every FMI 2.0 and
//! FMI 3.0 function for it, each checked at compile time against the standard's
//! `fmi2…TYPE` / `fmi3…TYPE` typedef. The layer owns the C boundary: the instance state
//! machines, value-reference dispatch, logging, FMU state and panic containment.
#![deny(unsafe_op_in_unsafe_fn)]

mod call;
pub mod defaults;
pub mod fmi2;
pub mod fmi3;
mod instance;
mod logger;
mod model_exchange;
pub mod panic;
mod snapshot;
mod table;
// For tests and benchmarks (here, in the FMUs' crates, in the conformance checks): a
// crate of its own would depend on this one and make a cycle with this crate's tests.
#[doc(hidden)]
pub mod testing;

pub use call::{Call, Version};
pub use fmi_sys::fmi2 as sys;
pub use fmi_sys::fmi3 as sys3;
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

    /// Tells the model which interface its instance was made for — Model Exchange (the
    /// master integrates) or Co-Simulation — once, at instantiation, before any value is
    /// set. Models whose equations read alike in both need not care.
    fn set_model_exchange(&mut self, _exchange: bool) {}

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

    /// Outputs (names in the table) that cost more than the others and that a master's
    /// step often does not read: after a Co-Simulation step the layer may compute the
    /// others alone, with [`Model::calculate_prompt_outputs`], and these only when one of
    /// them, or anything else that needs every output, is read.
    const DEFERRED_OUTPUTS: &'static [&'static str] = &[];

    /// [`Model::calculate_outputs`] except the [`Model::DEFERRED_OUTPUTS`], keeping what
    /// those are computed from: [`Model::calculate_deferred_outputs`] then gives them as
    /// `calculate_outputs` would have now, whatever changed in between.
    fn calculate_prompt_outputs(&mut self) -> Result<(), ModelError> {
        self.calculate_outputs()
    }

    /// The deferred outputs from what the last [`Model::calculate_prompt_outputs`] kept;
    /// nothing if [`Model::calculate_outputs`] or a step ran since and set them itself.
    fn calculate_deferred_outputs(&mut self) {}

    // --- Model Exchange (a model whose INFO has `model_exchange`) -----------------------
    // Its table declares the continuous states (`Variable::state`) and their derivatives
    // (`Variable::derivative`); the layer reads and writes those fields for the
    // fmi2Get/SetContinuousStates and fmi2GetDerivatives calls.

    /// The master wrote the continuous states (or restored them): bring anything kept
    /// beside them up to date.
    fn states_set(&mut self) {}

    /// Computes the derivatives at the current time, states and inputs. The layer calls it
    /// right after [`Model::calculate_outputs`], so it may use what that computed.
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

    // --- Directional derivatives (a model whose INFO has `directional_derivatives`) ----

    /// Exact partial derivatives along a direction, for `fmi2GetDirectionalDerivative`:
    /// `direction` is a copy of the model whose continuous states (Model Exchange) and
    /// inputs hold the seed, everything else as in `self`. Returns a copy whose state
    /// derivatives (Model Exchange) and outputs hold their derivatives along it, at the
    /// current time, states and inputs. `exchange`: the instance is Model Exchange (else
    /// Co-Simulation: the seed is on inputs only, the step's states are fixed).
    fn directional_derivative(
        &self,
        _direction: &Self,
        _exchange: bool,
    ) -> Result<Self, ModelError> {
        Err("this model provides no directional derivatives".into())
    }
}

/// The modelDescription.xml of model `M`.
pub fn model_description_xml<M: Model>() -> Result<String, String> {
    model_description_with(&mut M::new())
}

/// The modelDescription.xml of model `M` with the start values of `defaults`.
pub fn model_description_with<M: Model>(defaults: &mut M) -> Result<String, String> {
    model_description::xml::model_description(&M::INFO, &M::variables(), defaults)
}

/// The FMI 3.0 modelDescription.xml of model `M` with the start values of `defaults`.
pub fn model_description3_with<M: Model>(defaults: &mut M) -> Result<String, String> {
    model_description::xml3::model_description(&M::INFO, &M::variables(), defaults)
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

/// Defines every FMI 2.0 function (common, Co-Simulation, Model Exchange) and every FMI
/// 3.0 function for a [`Model`], in the crate that builds the model's shared library. Each definition is checked against the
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
            unsafe { $crate::fmi2::describe::<$model>($crate::fmi2::Text::ModelDescription, ::std::ptr::null(), buffer, capacity) }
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
            unsafe { $crate::fmi2::describe::<$model>($crate::fmi2::Text::ModelDescription, parameters, buffer, capacity) }
        }

        /// The FMI 3.0 modelDescription.xml (`with` start values from `parameters`, or
        /// NULL for the built-in ones); copied as above.
        ///
        /// # Safety
        /// As for `quadfmu_model_description_with`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn quadfmu_model_description3(
            parameters: *const ::std::ffi::c_char,
            buffer: *mut ::std::ffi::c_char,
            capacity: usize,
        ) -> usize {
            $crate::panic::quiet();
            // SAFETY: the caller provides the string (or NULL) and the buffer as documented above.
            unsafe { $crate::fmi2::describe::<$model>($crate::fmi2::Text::ModelDescription3, parameters, buffer, capacity) }
        }

        /// The Markdown variable reference of this library's model; as above.
        ///
        /// # Safety
        /// As for `quadfmu_model_description`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn quadfmu_variable_docs(buffer: *mut ::std::ffi::c_char, capacity: usize) -> usize {
            $crate::panic::quiet();
            // SAFETY: the caller provides the buffer as documented above.
            unsafe { $crate::fmi2::describe::<$model>($crate::fmi2::Text::VariableDocs, ::std::ptr::null(), buffer, capacity) }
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

        $crate::__export_fmi3! { $model;
            fmi3GetVersion: fmi3GetVersionTYPE = get_version() -> *const ::std::ffi::c_char;
            fmi3SetDebugLogging: fmi3SetDebugLoggingTYPE = set_debug_logging(instance: $crate::sys3::fmi3Instance, logging_on: $crate::sys3::fmi3Boolean, n_categories: usize, categories: *const $crate::sys3::fmi3String) -> $crate::sys3::fmi3Status;
            fmi3InstantiateModelExchange: fmi3InstantiateModelExchangeTYPE = instantiate_model_exchange(instance_name: $crate::sys3::fmi3String, instantiation_token: $crate::sys3::fmi3String, resource_path: $crate::sys3::fmi3String, visible: $crate::sys3::fmi3Boolean, logging_on: $crate::sys3::fmi3Boolean, instance_environment: $crate::sys3::fmi3InstanceEnvironment, log_message: $crate::sys3::fmi3LogMessageCallback) -> $crate::sys3::fmi3Instance;
            fmi3InstantiateCoSimulation: fmi3InstantiateCoSimulationTYPE = instantiate_co_simulation(instance_name: $crate::sys3::fmi3String, instantiation_token: $crate::sys3::fmi3String, resource_path: $crate::sys3::fmi3String, visible: $crate::sys3::fmi3Boolean, logging_on: $crate::sys3::fmi3Boolean, event_mode_used: $crate::sys3::fmi3Boolean, early_return_allowed: $crate::sys3::fmi3Boolean, required_intermediate_variables: *const $crate::sys3::fmi3ValueReference, n_required_intermediate_variables: usize, instance_environment: $crate::sys3::fmi3InstanceEnvironment, log_message: $crate::sys3::fmi3LogMessageCallback, intermediate_update: $crate::sys3::fmi3IntermediateUpdateCallback) -> $crate::sys3::fmi3Instance;
            fmi3InstantiateScheduledExecution: fmi3InstantiateScheduledExecutionTYPE = instantiate_scheduled_execution(instance_name: $crate::sys3::fmi3String, instantiation_token: $crate::sys3::fmi3String, resource_path: $crate::sys3::fmi3String, visible: $crate::sys3::fmi3Boolean, logging_on: $crate::sys3::fmi3Boolean, instance_environment: $crate::sys3::fmi3InstanceEnvironment, log_message: $crate::sys3::fmi3LogMessageCallback, clock_update: $crate::sys3::fmi3ClockUpdateCallback, lock_preemption: $crate::sys3::fmi3LockPreemptionCallback, unlock_preemption: $crate::sys3::fmi3UnlockPreemptionCallback) -> $crate::sys3::fmi3Instance;
            fmi3FreeInstance: fmi3FreeInstanceTYPE = free_instance(instance: $crate::sys3::fmi3Instance) -> ();
            fmi3EnterInitializationMode: fmi3EnterInitializationModeTYPE = enter_initialization_mode(instance: $crate::sys3::fmi3Instance, tolerance_defined: $crate::sys3::fmi3Boolean, tolerance: $crate::sys3::fmi3Float64, start_time: $crate::sys3::fmi3Float64, stop_time_defined: $crate::sys3::fmi3Boolean, stop_time: $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3GetFloat32: fmi3GetFloat32TYPE = get_float32(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Float32, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetFloat64: fmi3GetFloat64TYPE = get_float64(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Float64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetInt8: fmi3GetInt8TYPE = get_int8(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Int8, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetUInt8: fmi3GetUInt8TYPE = get_uint8(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3UInt8, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetInt16: fmi3GetInt16TYPE = get_int16(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Int16, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetUInt16: fmi3GetUInt16TYPE = get_uint16(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3UInt16, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetInt32: fmi3GetInt32TYPE = get_int32(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Int32, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetUInt32: fmi3GetUInt32TYPE = get_uint32(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3UInt32, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetInt64: fmi3GetInt64TYPE = get_int64(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Int64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetUInt64: fmi3GetUInt64TYPE = get_uint64(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3UInt64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetBoolean: fmi3GetBooleanTYPE = get_boolean(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Boolean, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetString: fmi3GetStringTYPE = get_string(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3String, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetBinary: fmi3GetBinaryTYPE = get_binary(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, value_sizes: *mut usize, values: *mut $crate::sys3::fmi3Binary, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3GetClock: fmi3GetClockTYPE = get_clock(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *mut $crate::sys3::fmi3Clock) -> $crate::sys3::fmi3Status;
            fmi3SetFloat32: fmi3SetFloat32TYPE = set_float32(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Float32, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetFloat64: fmi3SetFloat64TYPE = set_float64(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Float64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetInt8: fmi3SetInt8TYPE = set_int8(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Int8, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetUInt8: fmi3SetUInt8TYPE = set_uint8(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3UInt8, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetInt16: fmi3SetInt16TYPE = set_int16(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Int16, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetUInt16: fmi3SetUInt16TYPE = set_uint16(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3UInt16, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetInt32: fmi3SetInt32TYPE = set_int32(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Int32, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetUInt32: fmi3SetUInt32TYPE = set_uint32(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3UInt32, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetInt64: fmi3SetInt64TYPE = set_int64(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Int64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetUInt64: fmi3SetUInt64TYPE = set_uint64(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3UInt64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetBoolean: fmi3SetBooleanTYPE = set_boolean(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Boolean, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetString: fmi3SetStringTYPE = set_string(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3String, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetBinary: fmi3SetBinaryTYPE = set_binary(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, value_sizes: *const usize, values: *const $crate::sys3::fmi3Binary, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3SetClock: fmi3SetClockTYPE = set_clock(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, values: *const $crate::sys3::fmi3Clock) -> $crate::sys3::fmi3Status;
            fmi3GetNumberOfVariableDependencies: fmi3GetNumberOfVariableDependenciesTYPE = get_number_of_variable_dependencies(instance: $crate::sys3::fmi3Instance, value_reference: $crate::sys3::fmi3ValueReference, n_dependencies: *mut usize) -> $crate::sys3::fmi3Status;
            fmi3GetVariableDependencies: fmi3GetVariableDependenciesTYPE = get_variable_dependencies(instance: $crate::sys3::fmi3Instance, dependent: $crate::sys3::fmi3ValueReference, element_indices_of_dependent: *mut usize, independents: *mut $crate::sys3::fmi3ValueReference, element_indices_of_independents: *mut usize, dependency_kinds: *mut $crate::sys3::fmi3DependencyKind, n_dependencies: usize) -> $crate::sys3::fmi3Status;
            fmi3GetFMUState: fmi3GetFMUStateTYPE = get_fmu_state(instance: $crate::sys3::fmi3Instance, fmu_state: *mut $crate::sys3::fmi3FMUState) -> $crate::sys3::fmi3Status;
            fmi3SetFMUState: fmi3SetFMUStateTYPE = set_fmu_state(instance: $crate::sys3::fmi3Instance, fmu_state: $crate::sys3::fmi3FMUState) -> $crate::sys3::fmi3Status;
            fmi3FreeFMUState: fmi3FreeFMUStateTYPE = free_fmu_state(instance: $crate::sys3::fmi3Instance, fmu_state: *mut $crate::sys3::fmi3FMUState) -> $crate::sys3::fmi3Status;
            fmi3SerializedFMUStateSize: fmi3SerializedFMUStateSizeTYPE = serialized_fmu_state_size(instance: $crate::sys3::fmi3Instance, fmu_state: $crate::sys3::fmi3FMUState, size: *mut usize) -> $crate::sys3::fmi3Status;
            fmi3SerializeFMUState: fmi3SerializeFMUStateTYPE = serialize_fmu_state(instance: $crate::sys3::fmi3Instance, fmu_state: $crate::sys3::fmi3FMUState, serialized_state: *mut $crate::sys3::fmi3Byte, size: usize) -> $crate::sys3::fmi3Status;
            fmi3DeserializeFMUState: fmi3DeserializeFMUStateTYPE = deserialize_fmu_state(instance: $crate::sys3::fmi3Instance, serialized_state: *const $crate::sys3::fmi3Byte, size: usize, fmu_state: *mut $crate::sys3::fmi3FMUState) -> $crate::sys3::fmi3Status;
            fmi3GetDirectionalDerivative: fmi3GetDirectionalDerivativeTYPE = get_directional_derivative(instance: $crate::sys3::fmi3Instance, unknowns: *const $crate::sys3::fmi3ValueReference, n_unknowns: usize, knowns: *const $crate::sys3::fmi3ValueReference, n_knowns: usize, seed: *const $crate::sys3::fmi3Float64, n_seed: usize, sensitivity: *mut $crate::sys3::fmi3Float64, n_sensitivity: usize) -> $crate::sys3::fmi3Status;
            fmi3GetAdjointDerivative: fmi3GetAdjointDerivativeTYPE = get_adjoint_derivative(instance: $crate::sys3::fmi3Instance, unknowns: *const $crate::sys3::fmi3ValueReference, n_unknowns: usize, knowns: *const $crate::sys3::fmi3ValueReference, n_knowns: usize, seed: *const $crate::sys3::fmi3Float64, n_seed: usize, sensitivity: *mut $crate::sys3::fmi3Float64, n_sensitivity: usize) -> $crate::sys3::fmi3Status;
            fmi3GetIntervalDecimal: fmi3GetIntervalDecimalTYPE = get_interval_decimal(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, intervals: *mut $crate::sys3::fmi3Float64, qualifiers: *mut $crate::sys3::fmi3IntervalQualifier) -> $crate::sys3::fmi3Status;
            fmi3GetIntervalFraction: fmi3GetIntervalFractionTYPE = get_interval_fraction(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, counters: *mut $crate::sys3::fmi3UInt64, resolutions: *mut $crate::sys3::fmi3UInt64, qualifiers: *mut $crate::sys3::fmi3IntervalQualifier) -> $crate::sys3::fmi3Status;
            fmi3GetShiftDecimal: fmi3GetShiftDecimalTYPE = get_shift_decimal(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, shifts: *mut $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3GetShiftFraction: fmi3GetShiftFractionTYPE = get_shift_fraction(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, counters: *mut $crate::sys3::fmi3UInt64, resolutions: *mut $crate::sys3::fmi3UInt64) -> $crate::sys3::fmi3Status;
            fmi3SetIntervalDecimal: fmi3SetIntervalDecimalTYPE = set_interval_decimal(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, intervals: *const $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3SetIntervalFraction: fmi3SetIntervalFractionTYPE = set_interval_fraction(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, counters: *const $crate::sys3::fmi3UInt64, resolutions: *const $crate::sys3::fmi3UInt64) -> $crate::sys3::fmi3Status;
            fmi3SetShiftDecimal: fmi3SetShiftDecimalTYPE = set_shift_decimal(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, shifts: *const $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3SetShiftFraction: fmi3SetShiftFractionTYPE = set_shift_fraction(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, counters: *const $crate::sys3::fmi3UInt64, resolutions: *const $crate::sys3::fmi3UInt64) -> $crate::sys3::fmi3Status;
            fmi3UpdateDiscreteStates: fmi3UpdateDiscreteStatesTYPE = update_discrete_states(instance: $crate::sys3::fmi3Instance, discrete_states_need_update: *mut $crate::sys3::fmi3Boolean, terminate_simulation: *mut $crate::sys3::fmi3Boolean, nominals_of_continuous_states_changed: *mut $crate::sys3::fmi3Boolean, values_of_continuous_states_changed: *mut $crate::sys3::fmi3Boolean, next_event_time_defined: *mut $crate::sys3::fmi3Boolean, next_event_time: *mut $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3CompletedIntegratorStep: fmi3CompletedIntegratorStepTYPE = completed_integrator_step(instance: $crate::sys3::fmi3Instance, no_set_fmu_state_prior_to_current_point: $crate::sys3::fmi3Boolean, enter_event_mode: *mut $crate::sys3::fmi3Boolean, terminate_simulation: *mut $crate::sys3::fmi3Boolean) -> $crate::sys3::fmi3Status;
            fmi3SetTime: fmi3SetTimeTYPE = set_time(instance: $crate::sys3::fmi3Instance, time: $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3SetContinuousStates: fmi3SetContinuousStatesTYPE = set_continuous_states(instance: $crate::sys3::fmi3Instance, continuous_states: *const $crate::sys3::fmi3Float64, n_continuous_states: usize) -> $crate::sys3::fmi3Status;
            fmi3GetContinuousStateDerivatives: fmi3GetContinuousStateDerivativesTYPE = get_continuous_state_derivatives(instance: $crate::sys3::fmi3Instance, derivatives: *mut $crate::sys3::fmi3Float64, n_continuous_states: usize) -> $crate::sys3::fmi3Status;
            fmi3GetEventIndicators: fmi3GetEventIndicatorsTYPE = get_event_indicators(instance: $crate::sys3::fmi3Instance, event_indicators: *mut $crate::sys3::fmi3Float64, n_event_indicators: usize) -> $crate::sys3::fmi3Status;
            fmi3GetContinuousStates: fmi3GetContinuousStatesTYPE = get_continuous_states(instance: $crate::sys3::fmi3Instance, continuous_states: *mut $crate::sys3::fmi3Float64, n_continuous_states: usize) -> $crate::sys3::fmi3Status;
            fmi3GetNominalsOfContinuousStates: fmi3GetNominalsOfContinuousStatesTYPE = get_nominals_of_continuous_states(instance: $crate::sys3::fmi3Instance, nominals: *mut $crate::sys3::fmi3Float64, n_continuous_states: usize) -> $crate::sys3::fmi3Status;
            fmi3GetNumberOfEventIndicators: fmi3GetNumberOfEventIndicatorsTYPE = get_number_of_event_indicators(instance: $crate::sys3::fmi3Instance, n_event_indicators: *mut usize) -> $crate::sys3::fmi3Status;
            fmi3GetNumberOfContinuousStates: fmi3GetNumberOfContinuousStatesTYPE = get_number_of_continuous_states(instance: $crate::sys3::fmi3Instance, n_continuous_states: *mut usize) -> $crate::sys3::fmi3Status;
            fmi3GetOutputDerivatives: fmi3GetOutputDerivativesTYPE = get_output_derivatives(instance: $crate::sys3::fmi3Instance, value_references: *const $crate::sys3::fmi3ValueReference, n_value_references: usize, orders: *const $crate::sys3::fmi3Int32, values: *mut $crate::sys3::fmi3Float64, n_values: usize) -> $crate::sys3::fmi3Status;
            fmi3DoStep: fmi3DoStepTYPE = do_step(instance: $crate::sys3::fmi3Instance, current_communication_point: $crate::sys3::fmi3Float64, communication_step_size: $crate::sys3::fmi3Float64, no_set_fmu_state_prior_to_current_point: $crate::sys3::fmi3Boolean, event_handling_needed: *mut $crate::sys3::fmi3Boolean, terminate_simulation: *mut $crate::sys3::fmi3Boolean, early_return: *mut $crate::sys3::fmi3Boolean, last_successful_time: *mut $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3ActivateModelPartition: fmi3ActivateModelPartitionTYPE = activate_model_partition(instance: $crate::sys3::fmi3Instance, clock_reference: $crate::sys3::fmi3ValueReference, activation_time: $crate::sys3::fmi3Float64) -> $crate::sys3::fmi3Status;
            fmi3ExitInitializationMode: fmi3ExitInitializationModeTYPE = exit_initialization_mode(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3EnterEventMode: fmi3EnterEventModeTYPE = enter_event_mode(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3Terminate: fmi3TerminateTYPE = terminate(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3Reset: fmi3ResetTYPE = reset(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3EnterConfigurationMode: fmi3EnterConfigurationModeTYPE = enter_configuration_mode(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3ExitConfigurationMode: fmi3ExitConfigurationModeTYPE = exit_configuration_mode(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3EvaluateDiscreteStates: fmi3EvaluateDiscreteStatesTYPE = evaluate_discrete_states(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3EnterContinuousTimeMode: fmi3EnterContinuousTimeModeTYPE = enter_continuous_time_mode(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
            fmi3EnterStepMode: fmi3EnterStepModeTYPE = enter_step_mode(instance: $crate::sys3::fmi3Instance) -> $crate::sys3::fmi3Status;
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
                unsafe { $crate::fmi2::$imp::<$model>($($arg),*) }
            }
            const _: $crate::sys::$ty = Some($name);
        )*
    };
}
