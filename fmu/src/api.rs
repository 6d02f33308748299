//! The FMI 2.0 functions, generic over the model. `export_fmu!` gives each its C name.
//!
//! Every function here turns raw C arguments into checked Rust values, runs inside
//! [`guard`] (no panic escapes; failures become a status plus a logged message), and
//! enforces the call sequence through [`Instance::require`].
//!
//! # Safety
//! All functions share one contract, so it is stated once here: they are called as the
//! FMI 2.0 standard specifies for the function of the same name (a component returned by
//! `fmi2Instantiate` of this model and not yet freed; arrays of the announced length).
//! NULL pointers and wrong values are detected and refused rather than trusted.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use model_description::ScalarType;

use crate::Model;
use crate::instance::{Instance, State, Value};
use crate::logger::Logger;
use crate::snapshot::Snapshot;
use crate::sys::*;

use State::{Error as ErrorState, InitializationMode, Instantiated, StepComplete, Terminated};

const ANY_STATE: &[State] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    ErrorState,
];
const READABLE: &[State] = &[InitializationMode, StepComplete, Terminated, ErrorState];
const WRITABLE: &[State] = &[Instantiated, InitializationMode, StepComplete];

/// Why a call did not succeed.
enum Failure {
    /// The call was wrong (bad argument, wrong state): the instance is unchanged.
    Refused(String),
    /// The model failed: the instance is now in the Error state.
    Failed(String),
    /// The requested information is not available (status queries).
    Discard(String),
}

type Outcome = Result<(), Failure>;

impl From<String> for Failure {
    fn from(s: String) -> Self {
        Failure::Refused(s)
    }
}

impl From<&str> for Failure {
    fn from(s: &str) -> Self {
        Failure::Refused(s.to_string())
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `body` on the instance behind `c`, turning failures and panics into a status
/// and a logged message.
unsafe fn guard<M: Model>(
    c: fmi2Component,
    function: &str,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status_fmi2Error;
    }
    // SAFETY: a non-null component is one this library returned from fmi2Instantiate
    // and that has not been freed (the master's obligation under FMI 2.0).
    let instance = unsafe { &mut *(c as *mut Instance<M>) };
    match catch_unwind(AssertUnwindSafe(|| body(instance))) {
        Ok(Ok(())) => fmi2Status_fmi2OK,
        Ok(Err(Failure::Refused(message))) => {
            instance.logger.error(&format!("{function}: {message}"));
            fmi2Status_fmi2Error
        }
        Ok(Err(Failure::Failed(message))) => {
            instance.state = ErrorState;
            instance.logger.error(&format!("{function}: {message}"));
            fmi2Status_fmi2Error
        }
        Ok(Err(Failure::Discard(message))) => {
            instance.logger.warning(&format!("{function}: {message}"));
            fmi2Status_fmi2Discard
        }
        Err(payload) => {
            instance.state = ErrorState;
            let message = panic_message(payload.as_ref());
            instance
                .logger
                .error(&format!("{function}: internal error: {message}"));
            fmi2Status_fmi2Error
        }
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(format!("{what} is NULL but {n} values were announced"))
    } else {
        // SAFETY: the master passes an array of n elements (FMI 2.0 calling convention).
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(format!("{what} is NULL but {n} values were announced"))
    } else {
        // SAFETY: as in `slice`, for an output array.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

unsafe fn text<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: FMI strings are NUL-terminated.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// Copies `text` into a caller's buffer, snprintf-style: at most `capacity − 1` bytes and
/// a NUL; returns the full length so the caller can retry with a larger buffer.
pub unsafe fn copy_text(text: &str, buffer: *mut c_char, capacity: usize) -> usize {
    if !buffer.is_null() && capacity > 0 {
        let n = text.len().min(capacity - 1);
        // SAFETY: the caller provides `capacity` writable bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), buffer as *mut u8, n);
            *buffer.add(n) = 0;
        }
    }
    text.len()
}

/// The text of resources/parameters.txt under `fmuResourceLocation`, if there is one.
unsafe fn resource_parameters(location: fmi2String) -> Option<Result<String, String>> {
    if location.is_null() {
        return None;
    }
    let uri = unsafe { text(location, "fmuResourceLocation") }.ok()?;
    let path = crate::defaults::resource_dir(uri)?.join(crate::defaults::PARAMETERS_FILE);
    path.exists()
        .then(|| std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display())))
}

/// `quadfmu_model_description_with`: the description with a parameters file applied.
pub unsafe fn description_with<M: Model>(
    parameters: *const c_char,
    buffer: *mut c_char,
    capacity: usize,
) -> usize {
    let text = catch_unwind(|| {
        let parameters = unsafe { text(parameters, "parameters") }?;
        let mut defaults = crate::defaults::apply::<M>(parameters)?;
        Ok::<_, String>(crate::model_description_with(&mut defaults))
    })
    .unwrap_or_else(|_| Err("internal error".to_string()))
    .unwrap_or_else(|e| format!("error: {e}"));
    unsafe { copy_text(&text, buffer, capacity) }
}

pub unsafe fn get_types_platform<M: Model>() -> *const c_char {
    c"default".as_ptr()
}

pub unsafe fn get_version<M: Model>() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetDebugLogging", |inst| {
            let names = slice(categories, n, "categories")?
                .iter()
                .map(|&p| text(p, "a category name"))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(inst.logger.set_debug_logging(on != 0, &names)?)
        })
    }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    name: fmi2String,
    kind: fmi2Type,
    guid: fmi2String,
    resources: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: checked non-null; the master owns the struct for the instance's lifetime.
    let callbacks = unsafe { *functions };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name_text = unsafe { text(name, "instanceName") };
        let logger = Logger::new(
            callbacks.logger,
            callbacks.componentEnvironment,
            CString::new(name_text.as_deref().unwrap_or("?")).unwrap_or_default(),
            logging_on != 0,
        );
        let checked = (|| -> Result<Instance<M>, String> {
            name_text?;
            if kind != fmi2Type_fmi2CoSimulation {
                return Err(format!(
                    "{} is a Co-Simulation FMU; it cannot be instantiated for Model Exchange",
                    M::INFO.model_identifier
                ));
            }
            let mut defaults = match unsafe { resource_parameters(resources) } {
                Some(text) => crate::defaults::apply::<M>(&text?)?,
                None => M::new(),
            };
            let expected = crate::guid_with(&mut defaults);
            let given = unsafe { text(guid, "fmuGUID") }?;
            if given != expected {
                return Err(format!(
                    "GUID mismatch: the master gave {given}, this binary is {expected}; \
                     the modelDescription.xml does not belong to this binary"
                ));
            }
            Ok(Instance::new(Logger::silent(), expected, defaults))
        })();
        match checked {
            Ok(mut instance) => {
                instance.logger = logger;
                instance.logger.event(&format!(
                    "fmi2Instantiate: {} instance created (GUID {})",
                    M::INFO.model_identifier,
                    instance.guid
                ));
                Box::into_raw(Box::new(instance)) as fmi2Component
            }
            Err(message) => {
                logger.error(&format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if !c.is_null() {
        // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once.
        let instance = unsafe { Box::from_raw(c as *mut Instance<M>) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(instance)));
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    _stop_defined: fmi2Boolean,
    _stop: fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.require("fmi2SetupExperiment", &[Instantiated])?;
            if !start.is_finite() {
                return Err(format!("startTime {start} is not finite").into());
            }
            inst.start_time = start;
            inst.time = start;
            Ok(())
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2EnterInitializationMode", |inst| {
            inst.require("fmi2EnterInitializationMode", &[Instantiated])?;
            inst.state = InitializationMode;
            inst.outputs_stale = true;
            inst.logger.event("fmi2EnterInitializationMode");
            Ok(())
        })
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2ExitInitializationMode", |inst| {
            inst.require("fmi2ExitInitializationMode", &[InitializationMode])?;
            inst.model
                .initialize(inst.start_time, &inst.logger)
                .map_err(|e| Failure::Failed(e.0))?;
            inst.outputs_stale = false;
            inst.time = inst.start_time;
            inst.state = StepComplete;
            inst.logger.event("fmi2ExitInitializationMode: initialized");
            Ok(())
        })
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2Terminate", |inst| {
            inst.require("fmi2Terminate", &[StepComplete])?;
            inst.state = Terminated;
            inst.logger.event("fmi2Terminate");
            Ok(())
        })
    }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2Reset", |inst| {
            inst.reset();
            inst.logger.event("fmi2Reset: start values restored");
            Ok(())
        })
    }
}

/// Shared body of the four getters.
unsafe fn get<M: Model, T>(
    c: fmi2Component,
    function: &str,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *mut T,
    mut read: impl FnMut(&mut Instance<M>, u32) -> Result<T, String>,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, function, |inst| {
            inst.require(function, READABLE)?;
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(values, n, "value")?;
            inst.refresh_outputs()?;
            for (slot, &r) in out.iter_mut().zip(vrs) {
                *slot = read(inst, r)?;
            }
            Ok(())
        })
    }
}

/// Shared body of the four setters.
unsafe fn set<M: Model, T>(
    c: fmi2Component,
    function: &str,
    ty: ScalarType,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *const T,
    convert: impl Fn(&T) -> Result<Value<'_>, String>,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, function, |inst| {
            inst.require(function, WRITABLE)?;
            let vrs = slice(vr, n, "vr")?;
            let vals = slice(values, n, "value")?;
            Ok(inst.set(ty, vrs, vals, &convert)?)
        })
    }
}

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut f64,
) -> fmi2Status {
    unsafe { get::<M, _>(c, "fmi2GetReal", vr, n, values, |i, r| i.real(r)) }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut i32,
) -> fmi2Status {
    unsafe { get::<M, _>(c, "fmi2GetInteger", vr, n, values, |i, r| i.integer(r)) }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        get::<M, _>(c, "fmi2GetBoolean", vr, n, values, |i, r| {
            i.boolean(r).map(fmi2Boolean::from)
        })
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetString", |inst| {
            inst.require("fmi2GetString", READABLE)?;
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(values, n, "value")?;
            inst.refresh_outputs()?;
            let strings = vrs
                .iter()
                .map(|&r| {
                    inst.string(r)
                        .map(|s| CString::new(s.replace('\0', " ")).unwrap_or_default())
                })
                .collect::<Result<Vec<_>, _>>()?;
            // The pointers stay valid until the next fmi2GetString on this instance.
            inst.string_buffer = strings;
            for (slot, s) in out.iter_mut().zip(&inst.string_buffer) {
                *slot = s.as_ptr();
            }
            Ok(())
        })
    }
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const f64,
) -> fmi2Status {
    unsafe {
        set::<M, _>(c, "fmi2SetReal", ScalarType::Real, vr, n, values, |v| {
            Ok(Value::Real(*v))
        })
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const i32,
) -> fmi2Status {
    unsafe {
        set::<M, _>(
            c,
            "fmi2SetInteger",
            ScalarType::Integer,
            vr,
            n,
            values,
            |v| Ok(Value::Integer(*v)),
        )
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        set::<M, _>(
            c,
            "fmi2SetBoolean",
            ScalarType::Boolean,
            vr,
            n,
            values,
            |v| Ok(Value::Boolean(*v != 0)),
        )
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const fmi2String,
) -> fmi2Status {
    unsafe {
        set::<M, _>(c, "fmi2SetString", ScalarType::String, vr, n, values, |v| {
            text(*v, "a string value").map(Value::String)
        })
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetFMUstate", |inst| {
            inst.require("fmi2GetFMUstate", ANY_STATE)?;
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            let snapshot = Snapshot::take(inst);
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
            } else {
                // A state from an earlier call is updated in place, as FMI 2.0 allows.
                *((*state) as *mut Snapshot<M>) = snapshot;
            }
            Ok(())
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetFMUstate", |inst| {
            inst.require("fmi2SetFMUstate", ANY_STATE)?;
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            (*(state as *const Snapshot<M>)).restore(inst);
            Ok(())
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2FreeFMUstate", |_inst| {
            if !state.is_null() && !(*state).is_null() {
                drop(Box::from_raw((*state) as *mut Snapshot<M>));
                *state = std::ptr::null_mut();
            }
            Ok(())
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SerializedFMUstateSize", |inst| {
            if state.is_null() || size.is_null() {
                return Err("FMUstate or size is NULL".into());
            }
            *size = (*(state as *const Snapshot<M>)).to_bytes(&inst.guid)?.len();
            Ok(())
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SerializeFMUstate", |inst| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            let data = (*(state as *const Snapshot<M>)).to_bytes(&inst.guid)?;
            if data.len() != size {
                return Err(format!(
                    "the buffer holds {size} bytes; fmi2SerializedFMUstateSize says {}",
                    data.len()
                )
                .into());
            }
            let out = slice_mut(bytes as *mut u8, size, "serializedState")?;
            out.copy_from_slice(&data);
            Ok(())
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2DeSerializeFMUstate", |inst| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            let data = slice(bytes as *const u8, size, "serializedState")?;
            let snapshot = Snapshot::<M>::from_bytes(data, &inst.guid)?;
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
            } else {
                *((*state) as *mut Snapshot<M>) = snapshot;
            }
            Ok(())
        })
    }
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _unknowns: *const u32,
    _n_unknowns: usize,
    _knowns: *const u32,
    _n_knowns: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetDirectionalDerivative", |_| {
            Err("not supported: this FMU does not provide directional derivatives".into())
        })
    }
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _values: *const f64,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetRealInputDerivatives", |_| {
            Err(
                "not supported: this FMU cannot interpolate inputs (canInterpolateInputs=false)"
                    .into(),
            )
        })
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _values: *mut f64,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetRealOutputDerivatives", |_| {
            Err("not supported: this FMU provides no output derivatives (maxOutputDerivativeOrder=0)".into())
        })
    }
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    time: f64,
    step: f64,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2DoStep", |inst| {
            inst.require("fmi2DoStep", &[StepComplete])?;
            if !step.is_finite() || step < 0.0 {
                return Err(
                    format!("communicationStepSize {step} must be a finite number >= 0").into(),
                );
            }
            let tolerance = 1e-9 * inst.time.abs().max(1.0);
            if !time.is_finite() || (time - inst.time).abs() > tolerance {
                return Err(format!(
                    "currentCommunicationPoint {time} does not match the FMU's time {}",
                    inst.time
                )
                .into());
            }
            if step == 0.0 {
                return Ok(());
            }
            // The model steps from outputs that match its current inputs.
            inst.refresh_outputs()?;
            inst.model
                .do_step(time, step, &inst.logger)
                .map_err(|e| Failure::Failed(format!("at t = {time}: {e}")))?;
            inst.time = time + step;
            inst.outputs_stale = false;
            Ok(())
        })
    }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2CancelStep", |_| {
            Err("not supported: fmi2DoStep always completes synchronously, there is no step to cancel".into())
        })
    }
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetStatus", |_| {
            Err(Failure::Discard(
                "no asynchronous step is pending; fmi2DoStep is synchronous".into(),
            ))
        })
    }
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut f64,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetRealStatus", |inst| {
            if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
                return Err(Failure::Discard(
                    "only fmi2LastSuccessfulTime is available".into(),
                ));
            }
            if value.is_null() {
                return Err("value is NULL".into());
            }
            *value = inst.time;
            Ok(())
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut i32,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetIntegerStatus", |_| {
            Err(Failure::Discard(
                "no integer status is defined for FMI 2.0 Co-Simulation".into(),
            ))
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetBooleanStatus", |_| {
            if kind != fmi2StatusKind_fmi2Terminated {
                return Err(Failure::Discard("only fmi2Terminated is available".into()));
            }
            if value.is_null() {
                return Err("value is NULL".into());
            }
            // The model never asks the master to stop the simulation.
            *value = 0;
            Ok(())
        })
    }
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetStringStatus", |_| {
            Err(Failure::Discard(
                "no asynchronous step is pending, so there is no status text".into(),
            ))
        })
    }
}
