//! The FMI 3.0 functions, generic over the model; `export_fmu!` gives each its C name,
//! beside the FMI 2.0 ones, so one library serves both versions.
//!
//! FMI 3.0 Co-Simulation and Model Exchange follow the FMI 2.0 state machines this layer
//! already enforces (Step Mode is FMI 2.0's StepComplete; initialization takes the
//! experiment's times), so each function here checks what FMI 3.0 adds — `nValues`,
//! the `fmi3Boolean` type, the FMI 3.0 outputs of a step or an event — and runs the
//! FMI 2.0 function's body; the logger words its messages with the FMI 3.0 names.
//! Value references are 1-based positions in `<ModelVariables>` (the FMI 2.0 reference
//! plus one, then `time` and the event indicators: `model_description::xml3`). Each call's
//! references are turned into the table's at the boundary ([`table_refs`]); inside,
//! `time` and the indicators follow the table (`Table::extra`). What the FMUs do not offer (clocks, Scheduled
//! Execution, configuration mode, event mode in Co-Simulation, adjoint derivatives,
//! intermediate update, types other than Float64, Int32, Enumeration (Int64), Boolean
//! and String) is refused with fmi3Error and a message saying so.
//!
//! # Safety
//! As in `fmi2`: every function is called as the FMI 3.0 standard specifies for the
//! function of the same name; NULL pointers and wrong counts are detected and refused.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CString, c_char};
use std::path::PathBuf;

use model_description::xml3::reference;
use model_description::{Causality, Dependencies, Kind, Role, ScalarType};
use smallvec::SmallVec;

use crate::Model;
use crate::call::Version;
use crate::fmi2::{self, Failure, Outcome, READABLE, WRITABLE, instance, put, run_named, slice};
use crate::fmi2::{slice_mut, text};
use crate::instance::{ALL_STATES, Instance};
use crate::logger::Logger;
use crate::sys::{fmi2EventInfo, fmi2Status, fmi2Status_fmi2Error};
use crate::sys3::*;
use crate::table::Extra;

fn status(s: fmi2Status) -> fmi3Status {
    // fmi3OK … fmi3Error have the values of fmi2OK … fmi2Error.
    s as fmi3Status
}

/// Runs `body` on the instance behind `c`, as `fmi2::run` does.
fn with<M: Model>(
    c: fmi3Instance,
    function: &str,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi3Status {
    // SAFETY: the master passes what fmi3Instantiate… returned (FMI 3.0).
    match unsafe { instance::<M>(c) } {
        Some(inst) => status(run_named(inst, function, body)),
        None => status(fmi2Status_fmi2Error),
    }
}

/// A function this FMU does not provide: fmi3Error with the reason.
fn refuse<M: Model>(c: fmi3Instance, function: &str, why: &str) -> fmi3Status {
    with::<M>(c, function, |_| {
        Err(Failure::Error(format!("not supported: {why}")))
    })
}

/// FMI 3.0 passes the length of the value array too; for scalars it is the count of
/// value references.
fn counts(n_refs: usize, n_values: usize) -> Result<(), String> {
    if n_refs == n_values {
        Ok(())
    } else {
        Err(format!(
            "nValues = {n_values} but nValueReferences = {n_refs}; every variable of this \
             FMU is a scalar"
        ))
    }
}

/// Where a `nValues` mismatch is refused before an FMI 2.0 body runs.
fn check_counts<M: Model>(
    c: fmi3Instance,
    function: &str,
    n_refs: usize,
    n_values: usize,
) -> Option<fmi3Status> {
    counts(n_refs, n_values)
        .err()
        .map(|e| with::<M>(c, function, |_| Err(e.into())))
}

pub unsafe fn get_version<M: Model>() -> *const c_char {
    c"3.0".as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2SetDebugLogging (FMI 3.0).
    status(unsafe { fmi2::set_debug_logging::<M>(c, i32::from(on), n, categories) })
}

/// Both interfaces' instantiation: `resourcePath` is a directory path in FMI 3.0.
///
/// # Safety
/// The strings are NULL or NUL-terminated.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate<M: Model>(
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    exchange: bool,
    kind_ok: Result<(), String>,
    function: &str,
) -> fmi3Instance {
    // SAFETY: the three strings are NULL or NUL-terminated (FMI 3.0).
    let (name, token, path) = unsafe {
        (
            text(name, "instanceName"),
            text(token, "instantiationToken"),
            (!resource_path.is_null()).then(|| text(resource_path, "resourcePath")),
        )
    };
    let logger = Logger::new3(
        log_message,
        environment,
        CString::new(name.as_deref().unwrap_or("?")).unwrap_or_default(),
        logging_on,
    );
    let place = |log: &Logger| match path {
        Some(p) => {
            let p = p?;
            fmi2::resources_in(PathBuf::from(p), &format!("resourcePath {p}"), log)
        }
        None => Ok((None, None)),
    };
    fmi2::new_instance::<M>(name, token, exchange, kind_ok, place, logger, function)
}

pub unsafe fn instantiate_model_exchange<M: Model>(
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let function = "fmi3InstantiateModelExchange";
    // SAFETY: as the FMI 3.0 function's contract says.
    unsafe {
        instantiate::<M>(
            name,
            token,
            resource_path,
            logging_on,
            environment,
            log_message,
            true,
            Ok(()),
            function,
        )
    }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required: *const fmi3ValueReference,
    n_required: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // earlyReturnAllowed only permits an early return; a step here always completes.
    let kind_ok = if event_mode_used {
        Err(
            "eventModeUsed is true, but this FMU has no Event Mode in Co-Simulation \
             (hasEventMode=\"false\")"
                .to_string(),
        )
    } else if n_required > 0 {
        Err(format!(
            "{n_required} requiredIntermediateVariables given, but this FMU provides no \
             intermediate update (providesIntermediateUpdate=\"false\")"
        ))
    } else {
        Ok(())
    };
    // SAFETY: as the FMI 3.0 function's contract says.
    unsafe {
        instantiate::<M>(
            name,
            token,
            resource_path,
            logging_on,
            environment,
            log_message,
            false,
            kind_ok,
            "fmi3InstantiateCoSimulation",
        )
    }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3LockPreemptionCallback,
    _unlock: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    // SAFETY: NULL or NUL-terminated (FMI 3.0).
    let name = unsafe { text(name, "instanceName") }.unwrap_or("?");
    let logger = Logger::new3(
        log_message,
        environment,
        CString::new(name).unwrap_or_default(),
        false,
    );
    logger.error(&format!(
        "fmi3InstantiateScheduledExecution: {} offers Co-Simulation and Model Exchange, not \
         Scheduled Execution",
        M::INFO.model_identifier
    ));
    std::ptr::null_mut()
}

pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: what fmi3Instantiate… returned, freed once (FMI 3.0).
    unsafe { fmi2::free_instance::<M>(c) }
}

pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    // FMI 3.0 folds fmi2SetupExperiment into this call.
    // SAFETY: the instance is the master's (FMI 3.0).
    let set = unsafe {
        fmi2::setup_experiment::<M>(
            c,
            i32::from(tolerance_defined),
            tolerance,
            start,
            i32::from(stop_defined),
            stop,
        )
    };
    if status(set) != fmi3Status_fmi3OK {
        return status(set);
    }
    // SAFETY: as above.
    status(unsafe { fmi2::enter_initialization_mode::<M>(c) })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the instance is the master's (FMI 3.0).
    status(unsafe { fmi2::exit_initialization_mode::<M>(c) })
}

pub unsafe fn enter_event_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the instance is the master's (FMI 3.0).
    status(unsafe { fmi2::enter_event_mode::<M>(c) })
}

pub unsafe fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the instance is the master's (FMI 3.0).
    status(unsafe { fmi2::terminate::<M>(c) })
}

pub unsafe fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the instance is the master's (FMI 3.0).
    status(unsafe { fmi2::reset::<M>(c) })
}

/// Table references: an FMI 3.0 call's value references, each checked and turned into
/// the FMI 2.0 one (its 0-based position; `time` and the indicators after the table).
type Refs = SmallVec<[u32; 32]>;

fn table_refs<M: Model>(inst: &Instance<M>, vrs: &[u32]) -> Result<Refs, String> {
    let indicators = M::INFO.model_exchange.map_or(0, |m| m.event_indicators);
    let last = reference(inst.table.variables.len() + indicators);
    vrs.iter()
        .map(|&r| match r.checked_sub(1) {
            Some(i) if r <= last => Ok(i),
            _ => Err(format!(
                "value reference {r} is no variable of this FMU; its value references are \
                 1 to {last} (1-based positions in ModelVariables)"
            )),
        })
        .collect()
}

/// The FMI 3.0 value reference of table reference `i`, for messages.
fn fmi3_ref(i: u32) -> u32 {
    reference(i as usize)
}

/// Runs `body` with the table references of the arrays `arrays` (pointer, length, name)
/// that an FMI 2.0 body takes, which knows the table's variables only (not `time` or the
/// event indicators); a reference it cannot take is refused under `function`.
///
/// # Safety
/// Each pointer is an array of its length (FMI 3.0).
unsafe fn with_refs<M: Model, const N: usize>(
    c: fmi3Instance,
    function: &str,
    ty: Option<ScalarType>,
    arrays: [(*const u32, usize, &str); N],
    body: impl FnOnce([Refs; N]) -> fmi2Status,
) -> fmi3Status {
    let mut refs: [Refs; N] = std::array::from_fn(|_| Refs::new());
    let checked = with::<M>(c, function, |inst| {
        for (slot, (p, n, what)) in refs.iter_mut().zip(arrays) {
            // SAFETY: as the function's contract says.
            *slot = table_refs(inst, unsafe { slice(p, n, what)? })?;
            if let Some(ty) = ty {
                inst.table.check_types(slot, ty, Version::Fmi3)?;
            }
            if let Some(&r) = slot.iter().find(|&&r| inst.table.extra(r).is_some()) {
                return Err(format!(
                    "{what}: value reference {} is time or an event indicator, which {function} \
                     does not take",
                    fmi3_ref(r)
                )
                .into());
            }
        }
        Ok(())
    });
    if checked != fmi3Status_fmi3OK {
        return checked;
    }
    status(body(refs))
}

/// The Float64 value of `vr`, for a call that names `time` or an event indicator.
fn float64<M: Model>(inst: &mut Instance<M>, vr: u32, z: &mut Vec<f64>) -> Result<f64, String> {
    match inst.table.extra(vr) {
        None => {
            let mut v = [0.0];
            inst.get_reals(&[vr], &mut v)?;
            Ok(v[0])
        }
        Some(Extra::Time) => Ok(inst.time),
        // Readable in Co-Simulation too (a get of any declared variable is allowed there):
        // the indicators of the state the last step reached.
        Some(Extra::Indicator(k)) => {
            if z.is_empty() {
                z.resize(
                    M::INFO.model_exchange.map_or(0, |m| m.event_indicators),
                    0.0,
                );
                inst.model.event_indicators(z).map_err(|e| e.0)?;
            }
            Ok(z[k])
        }
    }
}

/// A get call: its state and `nValues` checked, its arrays taken, then `body`.
///
/// # Safety
/// `vr` and `values` are arrays of `n` elements (FMI 3.0).
unsafe fn getter<M: Model, T>(
    c: fmi3Instance,
    function: &str,
    ty: ScalarType,
    (vr, n, values, n_values): (*const fmi3ValueReference, usize, *mut T, usize),
    body: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> Outcome,
) -> fmi3Status {
    with::<M>(c, function, |inst| {
        inst.require_named(function, READABLE)?;
        counts(n, n_values)?;
        // SAFETY: as the function's contract says.
        let (vrs, out) = unsafe {
            (
                slice(vr, n, "valueReferences")?,
                slice_mut(values, n, "values")?,
            )
        };
        let refs = table_refs(inst, vrs)?;
        inst.table.check_types(&refs, ty, Version::Fmi3)?;
        body(inst, &refs, out)
    })
}

/// A set call, as [`getter`].
///
/// # Safety
/// `vr` and `values` are arrays of `n` elements (FMI 3.0).
unsafe fn setter<M: Model, T>(
    c: fmi3Instance,
    function: &str,
    ty: ScalarType,
    (vr, n, values, n_values): (*const fmi3ValueReference, usize, *const T, usize),
    body: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> Outcome,
) -> fmi3Status {
    with::<M>(c, function, |inst| {
        inst.require_named(function, WRITABLE)?;
        counts(n, n_values)?;
        // SAFETY: as the function's contract says.
        let (vrs, vals) = unsafe {
            (
                slice(vr, n, "valueReferences")?,
                slice(values, n, "values")?,
            )
        };
        let refs = table_refs(inst, vrs)?;
        inst.table.check_types(&refs, ty, Version::Fmi3)?;
        body(inst, &refs, vals)
    })
}

pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        getter::<M, _>(
            c,
            "fmi3GetFloat64",
            ScalarType::Real,
            (vr, n, values, n_values),
            |inst, vrs, out| {
                inst.refresh_outputs()?;
                let table_len = inst.table.variables.len() as u32;
                if vrs.iter().all(|&r| r < table_len) {
                    return Ok(inst.get_reals(vrs, out)?);
                }
                let mut z = Vec::new();
                for (slot, &r) in out.iter_mut().zip(vrs) {
                    *slot = float64(inst, r, &mut z)?;
                }
                Ok(())
            },
        )
    }
}

pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        setter::<M, _>(
            c,
            "fmi3SetFloat64",
            ScalarType::Real,
            (vr, n, values, n_values),
            |inst, vrs, vals| {
                if let Some((r, e)) = vrs
                    .iter()
                    .find_map(|&r| inst.table.extra(r).map(|e| (r, e)))
                {
                    let what = match e {
                        Extra::Time => "time is the independent variable (set it with fmi3SetTime)",
                        Extra::Indicator(_) => "an event indicator is computed by the model",
                    };
                    return Err(format!(
                        "value reference {}: {what}; it cannot be set",
                        fmi3_ref(r)
                    )
                    .into());
                }
                Ok(inst.set_reals(vrs, vals)?)
            },
        )
    }
}

/// Refuses value references of Integer variables where an Enumeration is expected, and
/// the other way round (FMI 3.0 gets and sets enumerations as Int64).
fn integer_kind<M: Model>(
    inst: &Instance<M>,
    vrs: &[u32],
    enumeration: bool,
) -> Result<(), String> {
    for &r in vrs {
        let Some(v) = inst.table.variables.get(r as usize) else {
            return Err(format!(
                "there is no Int32 or Enumeration variable with value reference {}",
                fmi3_ref(r)
            ));
        };
        let is_enum = matches!(v.kind, Kind::Enumeration { .. });
        if v.scalar_type() == ScalarType::Integer && is_enum != enumeration {
            return Err(if is_enum {
                format!(
                    "{} is an Enumeration: FMI 3.0 gets and sets it with fmi3GetInt64/fmi3SetInt64",
                    v.name
                )
            } else {
                format!("{} is an Int32: use fmi3GetInt32/fmi3SetInt32", v.name)
            });
        }
    }
    Ok(())
}

pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        getter::<M, _>(
            c,
            "fmi3GetInt32",
            ScalarType::Integer,
            (vr, n, values, n_values),
            |inst, vrs, out| {
                integer_kind(inst, vrs, false)?;
                inst.refresh_outputs()?;
                Ok(inst.get_integers(vrs, out)?)
            },
        )
    }
}

pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        setter::<M, _>(
            c,
            "fmi3SetInt32",
            ScalarType::Integer,
            (vr, n, values, n_values),
            |inst, vrs, vals| {
                integer_kind(inst, vrs, false)?;
                Ok(inst.set_integers(vrs, vals)?)
            },
        )
    }
}

pub unsafe fn get_int64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        getter::<M, _>(
            c,
            "fmi3GetInt64",
            ScalarType::Integer,
            (vr, n, values, n_values),
            |inst, vrs, out| {
                integer_kind(inst, vrs, true)?;
                inst.refresh_outputs()?;
                let mut v = vec![0; n];
                inst.get_integers(vrs, &mut v)?;
                for (o, x) in out.iter_mut().zip(v) {
                    *o = i64::from(x);
                }
                Ok(())
            },
        )
    }
}

pub unsafe fn set_int64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        setter::<M, _>(
            c,
            "fmi3SetInt64",
            ScalarType::Integer,
            (vr, n, values, n_values),
            |inst, vrs, vals| {
                integer_kind(inst, vrs, true)?;
                let mut v = Vec::with_capacity(n);
                for (&r, &x) in vrs.iter().zip(vals) {
                    v.push(i32::try_from(x).map_err(|_| {
                        format!(
                            "{} = {x}: no item of the enumeration has this value",
                            inst.table.name(r)
                        )
                    })?);
                }
                Ok(inst.set_integers(vrs, &v)?)
            },
        )
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        getter::<M, _>(
            c,
            "fmi3GetBoolean",
            ScalarType::Boolean,
            (vr, n, values, n_values),
            |inst, vrs, out| {
                inst.refresh_outputs()?;
                for (slot, &r) in out.iter_mut().zip(vrs) {
                    *slot = inst.get_boolean(r)?;
                }
                Ok(())
            },
        )
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the arrays the master passes (FMI 3.0).
    unsafe {
        setter::<M, _>(
            c,
            "fmi3SetBoolean",
            ScalarType::Boolean,
            (vr, n, values, n_values),
            |inst, vrs, vals| Ok(inst.set_booleans(vrs, vals)?),
        )
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    if let Some(refused) = check_counts::<M>(c, "fmi3GetString", n, n_values) {
        return refused;
    }
    // SAFETY: the same arguments as fmi2GetString (FMI 3.0).
    unsafe {
        with_refs::<M, 1>(
            c,
            "fmi3GetString",
            Some(ScalarType::String),
            [(vr, n, "valueReferences")],
            |[r]| fmi2::get_string::<M>(c, r.as_ptr(), n, values),
        )
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    if let Some(refused) = check_counts::<M>(c, "fmi3SetString", n, n_values) {
        return refused;
    }
    // SAFETY: the same arguments as fmi2SetString (FMI 3.0).
    unsafe {
        with_refs::<M, 1>(
            c,
            "fmi3SetString",
            Some(ScalarType::String),
            [(vr, n, "valueReferences")],
            |[r]| fmi2::set_string::<M>(c, r.as_ptr(), n, values),
        )
    }
}

/// A get or set of a type no variable of this FMU has: fine for no value references,
/// else fmi3Error naming the variable's real type.
fn none_of_type<M: Model>(
    c: fmi3Instance,
    function: &str,
    ty: &str,
    vr: *const u32,
    n: usize,
) -> fmi3Status {
    with::<M>(c, function, |inst| {
        inst.require_named(function, ALL_STATES)?;
        // SAFETY: an array of n value references (FMI 3.0).
        let vrs = unsafe { slice(vr, n, "valueReferences")? };
        match vrs.first() {
            None => Ok(()),
            Some(&r) => {
                let what = match table_refs(inst, &[r]).map(|i| i[0]) {
                    Ok(i) => match inst.table.variables.get(i as usize) {
                        Some(v) => {
                            format!("{} is of type {}", v.name, v.scalar_type().as_str())
                        }
                        None => "a Float64 variable".to_string(),
                    },
                    Err(_) => "no variable".to_string(),
                };
                Err(format!("value reference {r} is {what}; this FMU has no {ty} variables").into())
            }
        }
    })
}

macro_rules! no_type {
    ($($get:ident $set:ident $t:ty, $name:literal;)*) => {
        $(
            pub unsafe fn $get<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, _values: *mut $t, _n_values: usize) -> fmi3Status {
                none_of_type::<M>(c, concat!("fmi3Get", $name), $name, vr, n)
            }
            pub unsafe fn $set<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, _values: *const $t, _n_values: usize) -> fmi3Status {
                none_of_type::<M>(c, concat!("fmi3Set", $name), $name, vr, n)
            }
        )*
    };
}

no_type! {
    get_float32 set_float32 fmi3Float32, "Float32";
    get_int8 set_int8 fmi3Int8, "Int8";
    get_uint8 set_uint8 fmi3UInt8, "UInt8";
    get_int16 set_int16 fmi3Int16, "Int16";
    get_uint16 set_uint16 fmi3UInt16, "UInt16";
    get_uint32 set_uint32 fmi3UInt32, "UInt32";
    get_uint64 set_uint64 fmi3UInt64, "UInt64";
}

pub unsafe fn get_binary<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    _sizes: *mut usize,
    _values: *mut fmi3Binary,
    _n_values: usize,
) -> fmi3Status {
    none_of_type::<M>(c, "fmi3GetBinary", "Binary", vr, n)
}

pub unsafe fn set_binary<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    _sizes: *const usize,
    _values: *const fmi3Binary,
    _n_values: usize,
) -> fmi3Status {
    none_of_type::<M>(c, "fmi3SetBinary", "Binary", vr, n)
}

pub unsafe fn get_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    _values: *mut fmi3Clock,
) -> fmi3Status {
    none_of_type::<M>(c, "fmi3GetClock", "Clock", vr, n)
}

pub unsafe fn set_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    _values: *const fmi3Clock,
) -> fmi3Status {
    none_of_type::<M>(c, "fmi3SetClock", "Clock", vr, n)
}

/// The variables `vr` depends on, as `<ModelStructure>` declares them: an output on its
/// inputs (and, in Model Exchange, the states), a derivative or an event indicator on
/// the states and inputs.
fn dependencies_of<M: Model>(inst: &Instance<M>, given: u32) -> Result<Vec<u32>, String> {
    let vr = table_refs(inst, &[given])?[0];
    let variables = &inst.table.variables;
    let states: Vec<usize> = inst.table.states.clone();
    let inputs: Vec<usize> = (0..variables.len())
        .filter(|&i| variables[i].causality == Causality::Input)
        .collect();
    let mut on: Vec<usize> = match (variables.get(vr as usize), inst.table.extra(vr)) {
        (Some(v), _) if v.causality == Causality::Output => {
            let deps = Dependencies::of(variables)?;
            let (_, d) = deps
                .outputs
                .iter()
                .find(|(o, _)| *o == vr as usize)
                .ok_or_else(|| format!("internal error: {} has no dependencies", v.name))?;
            d.iter().chain(&states).copied().collect()
        }
        (Some(v), _) if matches!(v.role, Role::Derivative(_)) => {
            states.iter().chain(&inputs).copied().collect()
        }
        (None, Some(Extra::Indicator(_))) => states.iter().chain(&inputs).copied().collect(),
        (Some(v), _) => {
            return Err(format!(
                "{} is not an output, a state derivative or an event indicator; FMI 3.0 gives \
                 dependencies of those",
                v.name
            ));
        }
        (None, _) => {
            return Err(format!(
                "value reference {given} is not an output, a state derivative or an event \
                 indicator"
            ));
        }
    };
    on.sort_unstable();
    on.dedup();
    Ok(on.into_iter().map(reference).collect())
}

pub unsafe fn get_number_of_variable_dependencies<M: Model>(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    with::<M>(c, "fmi3GetNumberOfVariableDependencies", |inst| {
        let on = dependencies_of(inst, vr)?;
        // SAFETY: the master's variable (FMI 3.0).
        Ok(unsafe { put(n, on.len(), "nDependencies") }?)
    })
}

pub unsafe fn get_variable_dependencies<M: Model>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    element_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_of_independents: *mut usize,
    kinds: *mut fmi3DependencyKind,
    n: usize,
) -> fmi3Status {
    with::<M>(c, "fmi3GetVariableDependencies", |inst| {
        let on = dependencies_of(inst, dependent)?;
        if n != on.len() {
            return Err(format!(
                "nDependencies = {n}; the variable has {} (fmi3GetNumberOfVariableDependencies)",
                on.len()
            )
            .into());
        }
        // SAFETY: four arrays of n values (FMI 3.0).
        let (a, b, e, k) = unsafe {
            (
                slice_mut(element_of_dependent, n, "elementIndicesOfDependent")?,
                slice_mut(independents, n, "independents")?,
                slice_mut(element_of_independents, n, "elementIndicesOfIndependents")?,
                slice_mut(kinds, n, "dependencyKinds")?,
            )
        };
        for (i, &vr) in on.iter().enumerate() {
            // Scalars: element index 0; dependencies as "dependent", as declared.
            (a[i], b[i], e[i], k[i]) = (0, vr, 0, fmi3DependencyKind_fmi3Dependent);
        }
        Ok(())
    })
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: the same arguments as fmi2GetFMUstate (FMI 3.0).
    status(unsafe { fmi2::get_fmu_state::<M>(c, state) })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    // SAFETY: the same arguments as fmi2SetFMUstate (FMI 3.0).
    status(unsafe { fmi2::set_fmu_state::<M>(c, state) })
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: the same arguments as fmi2FreeFMUstate (FMI 3.0).
    status(unsafe { fmi2::free_fmu_state::<M>(c, state) })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2SerializedFMUstateSize (FMI 3.0).
    status(unsafe { fmi2::serialized_fmu_state_size::<M>(c, state, size) })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2SerializeFMUstate (FMI 3.0).
    status(unsafe { fmi2::serialize_fmu_state::<M>(c, state, bytes.cast(), size) })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2DeSerializeFMUstate (FMI 3.0).
    status(unsafe { fmi2::deserialize_fmu_state::<M>(c, bytes.cast(), size, state) })
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    if n_seed != n_knowns || n_sensitivity != n_unknowns {
        return with::<M>(c, "fmi3GetDirectionalDerivative", |_| {
            Err(format!(
                "nSeed = {n_seed} (nKnowns = {n_knowns}) and nSensitivity = {n_sensitivity} \
                 (nUnknowns = {n_unknowns}) must match: every variable is a scalar"
            )
            .into())
        });
    }
    let arrays = [
        (unknowns, n_unknowns, "unknowns"),
        (knowns, n_knowns, "knowns"),
    ];
    // SAFETY: the same arrays as fmi2GetDirectionalDerivative (FMI 3.0).
    unsafe {
        with_refs::<M, 2>(c, "fmi3GetDirectionalDerivative", None, arrays, |[u, k]| {
            fmi2::get_directional_derivative::<M>(
                c,
                u.as_ptr(),
                n_unknowns,
                k.as_ptr(),
                n_knowns,
                seed,
                sensitivity,
            )
        })
    }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: Model>(
    c: fmi3Instance,
    _unknowns: *const fmi3ValueReference,
    _n_unknowns: usize,
    _knowns: *const fmi3ValueReference,
    _n_knowns: usize,
    _seed: *const fmi3Float64,
    _n_seed: usize,
    _sensitivity: *mut fmi3Float64,
    _n_sensitivity: usize,
) -> fmi3Status {
    refuse::<M>(
        c,
        "fmi3GetAdjointDerivative",
        "this FMU provides no adjoint derivatives (providesAdjointDerivatives=\"false\")",
    )
}

pub unsafe fn enter_configuration_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    refuse::<M>(
        c,
        "fmi3EnterConfigurationMode",
        "this FMU has no structural parameters",
    )
}

pub unsafe fn exit_configuration_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    refuse::<M>(
        c,
        "fmi3ExitConfigurationMode",
        "this FMU has no structural parameters",
    )
}

macro_rules! no_clocks {
    ($($name:ident $c_name:literal ($($arg:ident : $t:ty),*);)*) => {
        $(
            pub unsafe fn $name<M: Model>(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
                let _ = ($($arg),*);
                refuse::<M>(c, $c_name, "this FMU has no clocks")
            }
        )*
    };
}

no_clocks! {
    get_interval_decimal "fmi3GetIntervalDecimal" (vr: *const fmi3ValueReference, n: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier);
    get_interval_fraction "fmi3GetIntervalFraction" (vr: *const fmi3ValueReference, n: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier);
    get_shift_decimal "fmi3GetShiftDecimal" (vr: *const fmi3ValueReference, n: usize, shifts: *mut fmi3Float64);
    get_shift_fraction "fmi3GetShiftFraction" (vr: *const fmi3ValueReference, n: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64);
    set_interval_decimal "fmi3SetIntervalDecimal" (vr: *const fmi3ValueReference, n: usize, intervals: *const fmi3Float64);
    set_interval_fraction "fmi3SetIntervalFraction" (vr: *const fmi3ValueReference, n: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64);
    set_shift_decimal "fmi3SetShiftDecimal" (vr: *const fmi3ValueReference, n: usize, shifts: *const fmi3Float64);
    set_shift_fraction "fmi3SetShiftFraction" (vr: *const fmi3ValueReference, n: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64);
    activate_model_partition "fmi3ActivateModelPartition" (clock: fmi3ValueReference, time: fmi3Float64);
}

pub unsafe fn evaluate_discrete_states<M: Model>(c: fmi3Instance) -> fmi3Status {
    refuse::<M>(
        c,
        "fmi3EvaluateDiscreteStates",
        "providesEvaluateDiscreteStates=\"false\": the discrete states change in fmi3UpdateDiscreteStates",
    )
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    need_update: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_defined: *mut fmi3Boolean,
    next_time: *mut fmi3Float64,
) -> fmi3Status {
    let outs = [
        need_update,
        terminate,
        nominals_changed,
        values_changed,
        next_defined,
    ];
    if outs.iter().any(|p| p.is_null()) || next_time.is_null() {
        return with::<M>(c, "fmi3UpdateDiscreteStates", |_| {
            Err("an output argument is NULL".into())
        });
    }
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    // SAFETY: the instance is the master's; `info` is ours.
    let s = status(unsafe { fmi2::new_discrete_states::<M>(c, &mut info) });
    if s == fmi3Status_fmi3OK {
        // SAFETY: all checked non-NULL; the master's variables (FMI 3.0).
        unsafe {
            need_update.write(info.newDiscreteStatesNeeded != 0);
            terminate.write(info.terminateSimulation != 0);
            nominals_changed.write(info.nominalsOfContinuousStatesChanged != 0);
            values_changed.write(info.valuesOfContinuousStatesChanged != 0);
            next_defined.write(info.nextEventTimeDefined != 0);
            next_time.write(info.nextEventTime);
        }
    }
    s
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the instance is the master's (FMI 3.0).
    status(unsafe { fmi2::enter_continuous_time_mode::<M>(c) })
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    no_set_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    if enter_event_mode.is_null() || terminate.is_null() {
        return with::<M>(c, "fmi3CompletedIntegratorStep", |_| {
            Err("enterEventMode or terminateSimulation is NULL".into())
        });
    }
    let (mut event, mut stop) = (0, 0);
    // SAFETY: the instance is the master's; the flags are ours.
    let s = status(unsafe {
        fmi2::completed_integrator_step::<M>(c, i32::from(no_set_prior), &mut event, &mut stop)
    });
    // SAFETY: both checked non-NULL; the master's variables.
    unsafe {
        enter_event_mode.write(event != 0);
        terminate.write(stop != 0);
    }
    s
}

pub unsafe fn set_time<M: Model>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    // SAFETY: the instance is the master's (FMI 3.0).
    status(unsafe { fmi2::set_time::<M>(c, time) })
}

pub unsafe fn set_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    n: usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2SetContinuousStates (FMI 3.0).
    status(unsafe { fmi2::set_continuous_states::<M>(c, x, n) })
}

pub unsafe fn get_continuous_state_derivatives<M: Model>(
    c: fmi3Instance,
    dx: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2GetDerivatives (FMI 3.0).
    status(unsafe { fmi2::get_derivatives::<M>(c, dx, n) })
}

pub unsafe fn get_event_indicators<M: Model>(
    c: fmi3Instance,
    z: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2GetEventIndicators (FMI 3.0).
    status(unsafe { fmi2::get_event_indicators::<M>(c, z, n) })
}

pub unsafe fn get_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2GetContinuousStates (FMI 3.0).
    status(unsafe { fmi2::get_continuous_states::<M>(c, x, n) })
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    // SAFETY: the same arguments as fmi2GetNominalsOfContinuousStates (FMI 3.0).
    status(unsafe { fmi2::get_nominals_of_continuous_states::<M>(c, x, n) })
}

pub unsafe fn get_number_of_event_indicators<M: Model>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    with::<M>(c, "fmi3GetNumberOfEventIndicators", |_| {
        let count = M::INFO.model_exchange.map_or(0, |m| m.event_indicators);
        // SAFETY: the master's variable (FMI 3.0).
        Ok(unsafe { put(n, count, "nEventIndicators") }?)
    })
}

pub unsafe fn get_number_of_continuous_states<M: Model>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    with::<M>(c, "fmi3GetNumberOfContinuousStates", |inst| {
        // SAFETY: the master's variable (FMI 3.0).
        Ok(unsafe { put(n, inst.table.states.len(), "nContinuousStates") }?)
    })
}

pub unsafe fn enter_step_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    refuse::<M>(
        c,
        "fmi3EnterStepMode",
        "this FMU has no Event Mode in Co-Simulation (hasEventMode=\"false\"), so it is always in Step Mode after initialization",
    )
}

pub unsafe fn get_output_derivatives<M: Model>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _n: usize,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _n_values: usize,
) -> fmi3Status {
    refuse::<M>(
        c,
        "fmi3GetOutputDerivatives",
        "this FMU provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
    )
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    time: fmi3Float64,
    step: fmi3Float64,
    no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let flags = [event_handling_needed, terminate, early_return];
    if flags.iter().any(|p| p.is_null()) || last_successful_time.is_null() {
        return with::<M>(
            c,
            "fmi3DoStep",
            |_| Err("an output argument is NULL".into()),
        );
    }
    // SAFETY: the instance is the master's (FMI 3.0).
    let s = status(unsafe { fmi2::do_step::<M>(c, time, step, i32::from(no_set_prior)) });
    // SAFETY: the instance is live (the step above used it).
    let now = unsafe { instance::<M>(c) }.map_or(time, |inst| inst.time);
    // SAFETY: all checked non-NULL; the master's variables. A step either completes or
    // fails: never an early return, an event or a request to stop.
    unsafe {
        for p in flags {
            p.write(false);
        }
        last_successful_time.write(now);
    }
    s
}

/// Defines every FMI 3.0 function for a [`Model`]; used by `export_fmu!`.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi3 {
    ($model:ty; $( $name:ident : $ty:ident = $imp:ident ( $($arg:ident : $argty:ty),* ) -> $ret:ty ; )*) => {
        $(
            /// FMI 3.0 entry point, generated by `fmu::export_fmu!`.
            ///
            /// # Safety
            /// Called by an FMI master with arguments as the FMI 3.0 standard specifies.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $argty),*) -> $ret {
                $crate::panic::quiet();
                // SAFETY: the master keeps the FMI 3.0 calling contract; the layer checks
                // every pointer and value it can and refuses the rest.
                unsafe { $crate::fmi3::$imp::<$model>($($arg),*) }
            }
            const _: $crate::sys3::$ty = Some($name);
        )*
    };
}
