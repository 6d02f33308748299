//! The FMI 2.0 functions, generic over the model. `export_fmu!` gives each its C name.
//!
//! Each function turns its raw C arguments into checked Rust values (every raw-pointer
//! operation in its own `unsafe` block), then runs in [`run`]: no panic escapes, a failure
//! becomes a status plus a logged message, and the call sequence is enforced through
//! [`Instance::require`] with the state sets of the FMI 2.0 Co-Simulation state machine.
//!
//! # Safety
//! All functions share one contract, so it is stated once here: they are called as the
//! FMI 2.0 standard specifies for the function of the same name (a component returned by
//! `fmi2Instantiate` of this model and not yet freed; arrays of the announced length).
//! NULL pointers, unknown FMU states and wrong values are detected and refused.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char};
use std::path::PathBuf;

use crate::Model;
use crate::call::{Call, Version};
use crate::instance::{ALL_STATES, Instance, State};
use crate::logger::Logger;
use crate::snapshot::Snapshot;
use crate::sys::*;
use crate::table::Table;

pub use crate::model_exchange::*;

const INSTANTIATED: u8 = State::Instantiated as u8;
const INITIALIZATION: u8 = State::InitializationMode as u8;
const STEP_COMPLETE: u8 = State::StepComplete as u8;
const TERMINATED: u8 = State::Terminated as u8;
const ERROR: u8 = State::Error as u8;
/// Where the getters (and directional derivatives) may be called.
pub(crate) const EVENT: u8 = State::EventMode as u8;
pub(crate) const CONTINUOUS: u8 = State::ContinuousTimeMode as u8;
pub(crate) const READABLE: u8 =
    INITIALIZATION | STEP_COMPLETE | TERMINATED | ERROR | EVENT | CONTINUOUS;
/// Where the setters may be called (each variable narrows it further).
pub(crate) const WRITABLE: u8 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS;
/// Where the status queries may be called.
const STATUS: u8 = STEP_COMPLETE | TERMINATED;

/// Why a call did not succeed.
pub(crate) enum Failure {
    /// fmi2Error: the instance moves to the Error state.
    Error(String),
    /// fmi2Discard: the requested information is not available; nothing changes.
    Discard(String),
}

pub(crate) type Outcome = Result<(), Failure>;

impl From<String> for Failure {
    fn from(s: String) -> Self {
        Failure::Error(s)
    }
}

impl From<&str> for Failure {
    fn from(s: &str) -> Self {
        Failure::Error(s.to_string())
    }
}

/// The instance behind `c`, or `None` for NULL.
///
/// # Safety
/// `c` is NULL or a component this library returned from fmi2Instantiate for `M` and
/// that has not been freed (the master's obligation under FMI 2.0).
pub(crate) unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    // SAFETY: as the function's contract says.
    unsafe { c.cast::<Instance<M>>().as_mut() }
}

/// Runs `body` on `inst` for `call`, turning failures and panics into a status and a
/// logged message that names the call in the instance's FMI version.
pub(crate) fn run<M: Model>(
    inst: &mut Instance<M>,
    call: Call,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi2Status {
    match crate::panic::catch(|| body(&mut *inst)) {
        Ok(Ok(())) => fmi2Status_fmi2OK,
        // The name is spelled only when a message needs it (every step goes through here).
        outcome => failed(inst, inst.name(call), outcome),
    }
}

/// [`run`] for a function named `function` (FMI 3.0's own functions).
pub(crate) fn run_named<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi2Status {
    match crate::panic::catch(|| body(&mut *inst)) {
        Ok(Ok(())) => fmi2Status_fmi2OK,
        outcome => failed(inst, function, outcome),
    }
}

/// The status and logged message of a call of `function` that did not return OK.
#[cold]
fn failed<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    outcome: Result<Outcome, String>,
) -> fmi2Status {
    match outcome {
        Ok(Ok(())) => fmi2Status_fmi2OK,
        Ok(Err(Failure::Discard(message))) => {
            inst.logger.discard(&format!("{function}: {message}"));
            fmi2Status_fmi2Discard
        }
        Ok(Err(Failure::Error(message))) => fail(inst, function, &message),
        Err(panic) => fail(inst, function, &format!("internal error: {panic}")),
    }
}

/// Every error status moves the instance to the Error state (FMI 2.0 §2.1.3, FMI 3.0
/// §3.2).
#[cold]
fn fail<M: Model>(inst: &mut Instance<M>, function: &str, message: &str) -> fmi2Status {
    let entering = inst.state != State::Error;
    inst.state = State::Error;
    let note = if entering {
        let v = inst.version();
        let prefix = match v {
            Version::Fmi2 => "fmi2",
            Version::Fmi3 => "fmi3",
        };
        format!(
            "; the instance is now in the Error state (only {prefix}Get…, {}, {}, {} and {} \
             are allowed)",
            Call::GetFmuState.name(v),
            Call::SetFmuState.name(v),
            Call::Reset.name(v),
            Call::FreeInstance.name(v)
        )
    } else {
        String::new()
    };
    inst.logger.error(&format!("{function}: {message}{note}"));
    fmi2Status_fmi2Error
}

/// The call's instance, or a plain fmi2Error for NULL (there is no logger to tell).
macro_rules! instance_or_error {
    ($m:ty, $c:expr) => {
        // SAFETY: see `instance`: the master passes what fmi2Instantiate returned.
        match unsafe { instance::<$m>($c) } {
            Some(inst) => inst,
            None => return fmi2Status_fmi2Error,
        }
    };
}

/// A slice of `n` values from the master.
///
/// # Safety
/// `p` points to `n` readable values of `T` when `n > 0` (FMI 2.0 calling convention).
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(format!("{what} is NULL but {n} values were announced"))
    } else {
        // SAFETY: as the function's contract says.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A writable slice of `n` values for the master.
///
/// # Safety
/// `p` points to `n` writable values of `T` when `n > 0`.
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(format!("{what} is NULL but {n} values were announced"))
    } else {
        // SAFETY: as the function's contract says.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A string from the master.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub(crate) unsafe fn text<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: FMI strings are NUL-terminated.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// Writes one value for the master.
///
/// # Safety
/// `p` is NULL or points to a writable `T`.
pub(crate) unsafe fn put<T>(p: *mut T, value: T, what: &str) -> Result<(), String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: checked non-NULL; the master passes a writable location.
    unsafe { p.write(value) };
    Ok(())
}

/// Copies `text` into a caller's buffer, snprintf-style: at most `capacity − 1` bytes and
/// a NUL; returns the full length so the caller can retry with a larger buffer.
///
/// # Safety
/// `buffer` points to `capacity` writable bytes, or is NULL.
unsafe fn copy_text(text: &str, buffer: *mut c_char, capacity: usize) -> usize {
    if !buffer.is_null() && capacity > 0 {
        let n = text.len().min(capacity - 1);
        // SAFETY: the caller provides `capacity` writable bytes; n < capacity.
        unsafe { std::ptr::copy_nonoverlapping(text.as_ptr(), buffer.cast::<u8>(), n) };
        // SAFETY: as above, for the byte after the copied text.
        unsafe { buffer.add(n).write(0) };
    }
    text.len()
}

/// Which text of the model `describe` gives.
pub enum Text {
    ModelDescription,
    /// The FMI 3.0 one.
    ModelDescription3,
    VariableDocs,
}

/// `quadfmu_model_description(_with)` and `quadfmu_variable_docs`: the text, or
/// "error: …", copied as [`copy_text`] does; never unwinds.
///
/// # Safety
/// `parameters` is NULL or a NUL-terminated string; `buffer` points to `capacity`
/// writable bytes or is NULL.
pub unsafe fn describe<M: Model>(
    what: Text,
    parameters: *const c_char,
    buffer: *mut c_char,
    capacity: usize,
) -> usize {
    // SAFETY: as the function's contract says.
    let parameters = (!parameters.is_null()).then(|| unsafe { text(parameters, "parameters") });
    let made = crate::panic::catch(|| match (what, parameters) {
        (Text::ModelDescription, None) => crate::model_description_xml::<M>(),
        (Text::ModelDescription, Some(p)) => {
            let mut defaults = crate::defaults::apply::<M>(p?)?;
            crate::model_description_with(&mut defaults)
        }
        (Text::ModelDescription3, None) => crate::model_description3_with(&mut M::new()),
        (Text::ModelDescription3, Some(p)) => {
            let mut defaults = crate::defaults::apply::<M>(p?)?;
            crate::model_description3_with(&mut defaults)
        }
        (Text::VariableDocs, _) => crate::variable_docs::<M>(),
    });
    let text = match made {
        Ok(Ok(text)) => text,
        Ok(Err(e)) => format!("error: {e}"),
        Err(panic) => format!("error: internal error: {panic}"),
    };
    // SAFETY: as the function's contract says.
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
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetDebugLogging, |inst| {
        // SAFETY: categories is an array of n strings (FMI 2.0).
        let pointers = unsafe { slice(categories, n, "categories") }?;
        let mut names = Vec::with_capacity(n);
        for &p in pointers {
            // SAFETY: each entry is a NUL-terminated string or NULL.
            names.push(unsafe { text(p, "a category name") }?);
        }
        Ok(inst.logger.set_debug_logging(on != 0, &names)?)
    })
}

/// The resources folder `uri` names, if it is one, and the text of its parameters.txt,
/// if there is one.
fn resource_parameters(
    uri: &str,
    log: &Logger,
) -> Result<(Option<PathBuf>, Option<String>), String> {
    let dir = crate::defaults::resource_dir(uri).ok_or_else(|| {
        format!(
            "fmuResourceLocation {uri} is not a file: URI; this FMU reads its resources \
             from the local file system"
        )
    })?;
    resources_in(dir, &format!("fmuResourceLocation {uri}"), log)
}

/// The resources folder `dir` if it is one, and the text of its parameters.txt, if any.
pub(crate) fn resources_in(
    dir: PathBuf,
    given: &str,
    log: &Logger,
) -> Result<(Option<PathBuf>, Option<String>), String> {
    if !dir.is_dir() {
        log.warning(&format!(
            "{given}: {} is not a directory; the built-in start values are used",
            dir.display()
        ));
        return Ok((None, None));
    }
    let path = dir.join(crate::defaults::PARAMETERS_FILE);
    if !path.exists() {
        return Ok((Some(dir), None));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((Some(dir), Some(text)))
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
    // SAFETY: checked non-NULL; the master owns the struct for the call.
    let callbacks = unsafe { functions.read() };
    // SAFETY: the three strings are NULL or NUL-terminated (FMI 2.0).
    let (name, guid, resources) = unsafe {
        (
            text(name, "instanceName"),
            text(guid, "fmuGUID"),
            (!resources.is_null()).then(|| text(resources, "fmuResourceLocation")),
        )
    };
    let logger = Logger::new(
        callbacks.logger,
        callbacks.componentEnvironment,
        CString::new(name.as_deref().unwrap_or("?")).unwrap_or_default(),
        logging_on != 0,
    );
    let exchange = kind == fmi2Type_fmi2ModelExchange;
    let kind_ok = if !exchange && kind != fmi2Type_fmi2CoSimulation {
        Err(format!(
            "fmuType {kind} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
        ))
    } else {
        Ok(())
    };
    let place = |log: &Logger| match resources {
        Some(uri) => resource_parameters(uri?, log),
        None => Ok((None, None)),
    };
    let made = new_instance::<M>(
        name,
        guid,
        exchange,
        kind_ok,
        place,
        logger,
        Call::Instantiate.name(Version::Fmi2),
    );
    made.cast()
}

/// The instance both versions' instantiate functions make, or NULL with the reason
/// logged: `place` gives the resources folder and its parameters.txt.
pub(crate) fn new_instance<M: Model>(
    name: Result<&str, String>,
    guid: Result<&str, String>,
    exchange: bool,
    kind_ok: Result<(), String>,
    place: impl FnOnce(&Logger) -> Result<(Option<PathBuf>, Option<String>), String>,
    logger: Logger,
    function: &str,
) -> *mut std::ffi::c_void {
    let made = crate::panic::catch(|| -> Result<Instance<M>, String> {
        let name = name?;
        if name.is_empty() {
            return Err("instanceName is empty; FMI requires a name for the instance".into());
        }
        kind_ok?;
        if exchange && M::INFO.model_exchange.is_none() {
            return Err(format!(
                "{} is a Co-Simulation FMU; it cannot be instantiated for Model Exchange",
                M::INFO.model_identifier
            ));
        }
        let given = guid?;
        let (dir, parameters) = place(&logger)?;
        let table = Table::<M>::get()?;
        let (mut defaults, expected) = match &parameters {
            Some(text) => {
                let mut defaults = crate::defaults::apply::<M>(text)?;
                let guid = crate::guid_with(&mut defaults)?;
                (defaults, guid)
            }
            None => (M::new(), table.default_guid()?),
        };
        if let Some(dir) = &dir {
            defaults.set_resources(dir);
        }
        defaults.set_model_exchange(exchange);
        if given != expected {
            let read = if parameters.is_some() {
                "with the start values of its resources/parameters.txt"
            } else {
                "with its built-in start values (no resources/parameters.txt was found)"
            };
            return Err(format!(
                "GUID mismatch: the master gave {given}, this binary {read} is {expected}; \
                 the modelDescription.xml does not belong to this binary"
            ));
        }
        let mut instance = Instance::new(table, Logger::silent(), expected, defaults);
        instance.model_exchange = exchange;
        Ok(instance)
    });
    match made {
        Ok(Ok(mut instance)) => {
            instance.logger = logger;
            instance.logger.event(&format!(
                "{function}: {} instance created (GUID {})",
                M::INFO.model_identifier,
                instance.guid
            ));
            Box::into_raw(Box::new(instance)).cast()
        }
        Ok(Err(message)) => {
            logger.error(&format!("{function}: {message}"));
            std::ptr::null_mut()
        }
        Err(panic) => {
            logger.error(&format!("{function}: internal error: {panic}"));
            std::ptr::null_mut()
        }
    }
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once (FMI 2.0).
    let instance = unsafe { Box::from_raw(c.cast::<Instance<M>>()) };
    // Dropping frees the FMU states the master left behind too.
    let _ = crate::panic::catch(move || drop(instance));
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetupExperiment, |inst| {
        inst.require(Call::SetupExperiment, INSTANTIATED)?;
        if !start.is_finite() {
            return Err(format!("startTime {start} is not finite").into());
        }
        let stop = if stop_defined != 0 {
            if stop.is_nan() || stop < start {
                return Err(format!("stopTime {stop} is before startTime {start}").into());
            }
            Some(stop)
        } else {
            None
        };
        if tolerance_defined != 0 {
            inst.logger.event(&format!(
                "fmi2SetupExperiment: tolerance {tolerance} is not used; this FMU integrates \
                 with a fixed step"
            ));
        }
        inst.start_time = start;
        inst.time = start;
        inst.stop_time = stop;
        Ok(())
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::EnterInitializationMode, |inst| {
        inst.require(Call::EnterInitializationMode, INSTANTIATED)?;
        inst.state = State::InitializationMode;
        inst.outputs_stale = true;
        inst.logger.event(inst.name(Call::EnterInitializationMode));
        Ok(())
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::ExitInitializationMode, |inst| {
        inst.require(Call::ExitInitializationMode, INITIALIZATION)?;
        inst.model.validate().map_err(|e| e.0)?;
        inst.model
            .initialize(inst.start_time, &inst.logger)
            .map_err(|e| e.0)?;
        inst.model.calculate_outputs().map_err(|e| e.0)?;
        inst.outputs_stale = !inst.model_exchange;
        inst.samples = 0;
        inst.time = inst.start_time;
        // Model Exchange goes on in Event Mode (FMI 2.0 §3.2.3), Co-Simulation steps.
        inst.state = if inst.model_exchange {
            State::EventMode
        } else {
            State::StepComplete
        };
        let done = format!("{}: initialized", inst.name(Call::ExitInitializationMode));
        inst.logger.event(&done);
        Ok(())
    })
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::Terminate, |inst| {
        inst.require(Call::Terminate, STEP_COMPLETE | EVENT | CONTINUOUS)?;
        inst.state = State::Terminated;
        inst.logger.event(inst.name(Call::Terminate));
        Ok(())
    })
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::Reset, |inst| {
        inst.reset();
        let done = format!("{}: start values restored", inst.name(Call::Reset));
        inst.logger.event(&done);
        Ok(())
    })
}

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut f64,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetReal, |inst| {
        inst.require(Call::GetReal, READABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(values, n, "value")?) };
        inst.refresh_prompt_outputs()?;
        Ok(inst.get_reals(vrs, out)?)
    })
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut i32,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetInteger, |inst| {
        inst.require(Call::GetInteger, READABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(values, n, "value")?) };
        inst.refresh_outputs()?;
        Ok(inst.get_integers(vrs, out)?)
    })
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut fmi2Boolean,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetBoolean, |inst| {
        inst.require(Call::GetBoolean, READABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(values, n, "value")?) };
        inst.refresh_outputs()?;
        for (slot, &r) in out.iter_mut().zip(vrs) {
            *slot = fmi2Boolean::from(inst.get_boolean(r)?);
        }
        Ok(())
    })
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *mut fmi2String,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetString, |inst| {
        inst.require(Call::GetString, READABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(values, n, "value")?) };
        inst.refresh_outputs()?;
        let mut strings = Vec::with_capacity(n);
        for &r in vrs {
            let s = inst.get_string(r)?;
            strings.push(CString::new(s.replace('\0', " ")).unwrap_or_default());
        }
        // The pointers stay valid until the next fmi2GetString on this instance.
        inst.string_buffer = strings;
        for (slot, s) in out.iter_mut().zip(&inst.string_buffer) {
            *slot = s.as_ptr();
        }
        Ok(())
    })
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const f64,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetReal, |inst| {
        inst.require(Call::SetReal, WRITABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, vals) = unsafe { (slice(vr, n, "vr")?, slice(values, n, "value")?) };
        Ok(inst.set_reals(vrs, vals)?)
    })
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const i32,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetInteger, |inst| {
        inst.require(Call::SetInteger, WRITABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, vals) = unsafe { (slice(vr, n, "vr")?, slice(values, n, "value")?) };
        Ok(inst.set_integers(vrs, vals)?)
    })
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const fmi2Boolean,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetBoolean, |inst| {
        inst.require(Call::SetBoolean, WRITABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, vals) = unsafe { (slice(vr, n, "vr")?, slice(values, n, "value")?) };
        let bools: Vec<bool> = vals.iter().map(|&b| b != 0).collect();
        Ok(inst.set_booleans(vrs, &bools)?)
    })
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    values: *const fmi2String,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetString, |inst| {
        inst.require(Call::SetString, WRITABLE)?;
        // SAFETY: vr and values are arrays of n elements (FMI 2.0).
        let (vrs, pointers) = unsafe { (slice(vr, n, "vr")?, slice(values, n, "value")?) };
        let mut texts = Vec::with_capacity(n);
        for &p in pointers {
            // SAFETY: each value is a NUL-terminated string or NULL.
            texts.push(unsafe { text(p, "a string value") }?);
        }
        Ok(inst.set_strings(vrs, &texts)?)
    })
}

/// A model that declares `canGetAndSetFMUstate = false` refuses to save a state (a
/// restored copy would disagree with the part of its state that lives elsewhere).
fn state_supported<M: Model>() -> Result<(), String> {
    if M::INFO.fmu_state {
        return Ok(());
    }
    Err(format!(
        "{} cannot save or restore its FMU state (canGetAndSetFMUstate = false): part of \
         its state lives outside the FMU",
        M::INFO.model_identifier
    ))
}

/// `state` as one of this instance's snapshots, if it is one (never dereferenced
/// otherwise: a pointer of another FMU, or a freed one, is refused).
fn own_state<M: Model>(
    inst: &Instance<M>,
    state: fmi2FMUstate,
) -> Result<*mut Snapshot<M>, String> {
    if inst.fmu_states.contains(&(state as usize)) {
        Ok(state.cast())
    } else {
        Err(format!(
            "{state:?} is not an FMU state of this instance (one it made with \
             {} or {} and has not freed)",
            inst.name(Call::GetFmuState),
            inst.name(Call::DeserializeFmuState)
        ))
    }
}

/// Stores `snapshot` in the master's `*state`: in place if it already holds one of this
/// instance's states, as FMI 2.0 allows, else as a new state.
///
/// # Safety
/// `state` is NULL or points to the master's `fmi2FMUstate` variable.
unsafe fn store_state<M: Model>(
    inst: &mut Instance<M>,
    state: *mut fmi2FMUstate,
    snapshot: Snapshot<M>,
) -> Result<(), String> {
    if state.is_null() {
        return Err(format!("{} is NULL", inst.version().fmu_state()));
    }
    // SAFETY: checked non-NULL; the master's variable.
    let current = unsafe { state.read() };
    if current.is_null() {
        let made = Box::into_raw(Box::new(snapshot));
        inst.fmu_states.insert(made as usize);
        // SAFETY: as above.
        unsafe { state.write(made.cast()) };
    } else {
        let own = own_state(inst, current)?;
        // SAFETY: `own` is a live snapshot of this instance (checked by own_state).
        unsafe { *own = snapshot };
    }
    Ok(())
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetFmuState, |inst| {
        inst.require(Call::GetFmuState, ALL_STATES)?;
        state_supported::<M>()?;
        inst.complete_outputs();
        let snapshot = Snapshot::take(inst);
        // SAFETY: state is the master's fmi2FMUstate variable (FMI 2.0).
        Ok(unsafe { store_state(inst, state, snapshot) }?)
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetFmuState, |inst| {
        inst.require(Call::SetFmuState, ALL_STATES)?;
        let own = own_state(inst, state)?;
        // SAFETY: a live snapshot of this instance (checked by own_state).
        let snapshot = unsafe { &*own };
        snapshot.restore(inst);
        Ok(())
    })
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::FreeFmuState, |inst| {
        if state.is_null() {
            return Ok(());
        }
        // SAFETY: checked non-NULL; the master's fmi2FMUstate variable.
        let current = unsafe { state.read() };
        if current.is_null() {
            return Ok(());
        }
        let own = own_state(inst, current)?;
        inst.fmu_states.remove(&(own as usize));
        // SAFETY: made by Box::into_raw in store_state, removed from the set just now,
        // so freed exactly once.
        drop(unsafe { Box::from_raw(own) });
        // SAFETY: as above, the master's variable.
        unsafe { state.write(std::ptr::null_mut()) };
        Ok(())
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SerializedFmuStateSize, |inst| {
        let own = own_state(inst, state)?;
        // SAFETY: a live snapshot of this instance (checked by own_state).
        let bytes = unsafe { &*own }.to_bytes(&inst.guid, &inst.table.layout)?;
        // SAFETY: size is the master's variable.
        Ok(unsafe { put(size, bytes.len(), "size") }?)
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SerializeFmuState, |inst| {
        let own = own_state(inst, state)?;
        // SAFETY: a live snapshot of this instance (checked by own_state).
        let data = unsafe { &*own }.to_bytes(&inst.guid, &inst.table.layout)?;
        if size < data.len() {
            return Err(format!(
                "the buffer holds {size} bytes; the state needs {} ({})",
                data.len(),
                inst.name(Call::SerializedFmuStateSize)
            )
            .into());
        }
        // SAFETY: the master provides `size` writable bytes (FMI 2.0).
        let out = unsafe { slice_mut(bytes.cast::<u8>(), size, "serializedState") }?;
        out[..data.len()].copy_from_slice(&data);
        Ok(())
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::DeserializeFmuState, |inst| {
        // SAFETY: the master provides `size` readable bytes (FMI 2.0).
        let data = unsafe { slice(bytes.cast::<u8>(), size, "serializedState") }?;
        state_supported::<M>()?;
        let snapshot = Snapshot::<M>::from_bytes(data, &inst.guid, &inst.table.layout)?;
        // SAFETY: state is the master's fmi2FMUstate variable.
        Ok(unsafe { store_state(inst, state, snapshot) }?)
    })
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetDirectionalDerivative, |inst| {
        inst.require(
            Call::GetDirectionalDerivative,
            STEP_COMPLETE | EVENT | CONTINUOUS | TERMINATED | ERROR,
        )?;
        if !M::INFO.directional_derivatives {
            return Err(
                "not supported: this FMU does not provide directional derivatives \
                 (providesDirectionalDerivative=false)"
                    .into(),
            );
        }
        // SAFETY: arrays of the announced lengths (FMI 2.0).
        let (unknowns, knowns, seed, out) = unsafe {
            (
                slice(unknowns, n_unknowns, "vUnknown_ref")?,
                slice(knowns, n_knowns, "vKnown_ref")?,
                slice(dv_known, n_knowns, "dvKnown")?,
                slice_mut(dv_unknown, n_unknowns, "dvUnknown")?,
            )
        };
        inst.refresh_outputs()?;
        Ok(inst.directional_derivative(unknowns, knowns, seed, out)?)
    })
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _values: *const f64,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::SetRealInputDerivatives, |inst| {
        inst.require(Call::SetRealInputDerivatives, WRITABLE)?;
        Err("not supported: this FMU cannot interpolate inputs (canInterpolateInputs=false)".into())
    })
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _values: *mut f64,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetRealOutputDerivatives, |inst| {
        inst.require(
            Call::GetRealOutputDerivatives,
            STEP_COMPLETE | TERMINATED | ERROR,
        )?;
        Err(
            "not supported: this FMU provides no output derivatives (maxOutputDerivativeOrder=0)"
                .into(),
        )
    })
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    time: f64,
    step: f64,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::DoStep, |inst| {
        inst.require(Call::DoStep, STEP_COMPLETE)?;
        if !(step > 0.0 && step.is_finite()) {
            return Err(format!(
                "communicationStepSize {step} must be > 0 and finite ({})",
                inst.version().label()
            )
            .into());
        }
        let tolerance = |t: f64| 1e-9 * t.abs().max(1.0);
        if !time.is_finite() || (time - inst.time).abs() > tolerance(inst.time) {
            return Err(format!(
                "currentCommunicationPoint {time} does not match the FMU's time {}",
                inst.time
            )
            .into());
        }
        if let Some(stop) = inst.stop_time
            && time + step > stop + tolerance(stop)
        {
            return Err(format!(
                "a step from {time} to {} would go past stopTime {stop} (set in \
                 fmi2SetupExperiment)",
                time + step
            )
            .into());
        }
        if M::STEPS_FROM_OUTPUTS {
            inst.refresh_outputs()?;
        }
        inst.model
            .do_step(time, step, &inst.logger)
            .map_err(|e| format!("at t = {time}: {e}"))?;
        inst.time = time + step;
        inst.outputs_stale = true;
        Ok(())
    })
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::CancelStep, |inst| {
        inst.require(Call::CancelStep, 0)?;
        Ok(())
    })
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetStatus, |inst| {
        inst.require(Call::GetStatus, STATUS)?;
        Err(Failure::Discard(
            "no asynchronous step is pending; fmi2DoStep is synchronous".into(),
        ))
    })
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut f64,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetRealStatus, |inst| {
        inst.require(Call::GetRealStatus, STATUS)?;
        if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
            return Err(Failure::Discard(
                "only fmi2LastSuccessfulTime is available".into(),
            ));
        }
        // SAFETY: value is the master's variable.
        Ok(unsafe { put(value, inst.time, "value") }?)
    })
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut i32,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetIntegerStatus, |inst| {
        inst.require(Call::GetIntegerStatus, STATUS)?;
        Err(Failure::Discard(
            "no integer status is defined for FMI 2.0 Co-Simulation".into(),
        ))
    })
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetBooleanStatus, |inst| {
        inst.require(Call::GetBooleanStatus, STATUS)?;
        if kind != fmi2StatusKind_fmi2Terminated {
            return Err(Failure::Discard("only fmi2Terminated is available".into()));
        }
        // The model never asks the master to stop the simulation.
        // SAFETY: value is the master's variable.
        Ok(unsafe { put(value, 0, "value") }?)
    })
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    let inst = instance_or_error!(M, c);
    run(inst, Call::GetStringStatus, |inst| {
        inst.require(Call::GetStringStatus, STATUS)?;
        Err(Failure::Discard(
            "no asynchronous step is pending, so there is no status text".into(),
        ))
    })
}
