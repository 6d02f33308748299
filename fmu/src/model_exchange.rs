//! The FMI 2.0 Model Exchange functions, generic over the model (re-exported by `fmi2`,
//! which `export_fmu!` names them from; the safety contract is the one stated there).
//!
//! An instance made for Model Exchange leaves Initialization Mode in Event Mode; the
//! master's solver then integrates the continuous states the variable table declares,
//! reading the derivatives and event indicators and going back to Event Mode at events.
//! The layer enforces the FMI 2.0 §3.2.3 state machine and checks every array length.
#![allow(clippy::missing_safety_doc)]

use crate::Model;
use crate::call::Call;
use crate::fmi2::{CONTINUOUS, EVENT, Outcome, instance, run, slice, slice_mut};
use crate::instance::{Instance, State};
use crate::sys::*;

const INITIALIZATION: u8 = State::InitializationMode as u8;
const AFTER_INIT: u8 = EVENT | CONTINUOUS | State::Terminated as u8 | State::Error as u8;

/// Runs `body` on the Model Exchange instance behind `c`.
fn with<M: Model>(
    c: fmi2Component,
    call: Call,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi2Status {
    // SAFETY: the master passes what fmi2Instantiate returned (FMI 2.0).
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return fmi2Status_fmi2Error;
    };
    run(inst, call, |inst| {
        if !inst.model_exchange {
            return Err(format!(
                "{} is a Model Exchange function; this instance was made for Co-Simulation",
                inst.name(call)
            )
            .into());
        }
        body(inst)
    })
}

fn count<M: Model>(n: usize, what: &str, expected: usize) -> Result<(), String> {
    if n == expected {
        Ok(())
    } else {
        Err(format!(
            "{n} {what} announced; {} has {expected}",
            M::INFO.model_identifier
        ))
    }
}

pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::EnterEventMode, |inst| {
        inst.require(Call::EnterEventMode, EVENT | CONTINUOUS)?;
        inst.state = State::EventMode;
        Ok(())
    })
}

pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    with::<M>(c, Call::NewDiscreteStates, |inst| {
        inst.require(Call::NewDiscreteStates, EVENT)?;
        if info.is_null() {
            return Err("fmi2EventInfo is NULL".into());
        }
        let changed = inst
            .model
            .update_discrete_states(inst.time, &inst.logger)
            .map_err(|e| format!("at t = {}: {e}", inst.time))?;
        let next = sample(inst)?;
        inst.outputs_stale = true;
        let out = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: i32::from(changed),
            nextEventTimeDefined: i32::from(next.is_some()),
            nextEventTime: next.unwrap_or(0.0),
        };
        // SAFETY: checked non-NULL; the master provides the struct (FMI 2.0).
        unsafe { info.write(out) };
        Ok(())
    })
}

/// A sampled-data model at a time event: the Co-Simulation step from the last sample to
/// this one, with the inputs as they are now (what a Co-Simulation master would have set
/// before the step). Returns the next sample time.
fn sample<M: Model>(inst: &mut Instance<M>) -> Result<Option<f64>, String> {
    if !M::INFO.model_exchange.is_some_and(|m| m.sampled) {
        return Ok(None);
    }
    let period = M::INFO.default_experiment.step_size;
    let start = inst.start_time;
    let at = move |k: u64| start + k as f64 * period;
    let due = at(inst.samples + 1);
    if inst.time >= due - 1e-9 * due.abs().max(1.0) {
        let from = at(inst.samples);
        if M::STEPS_FROM_OUTPUTS {
            inst.refresh_outputs()?;
        }
        inst.model
            .do_step(from, period, &inst.logger)
            .map_err(|e| format!("the sample at t = {due}: {e}"))?;
        inst.samples += 1;
    }
    Ok(Some(at(inst.samples + 1)))
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, Call::EnterContinuousTimeMode, |inst| {
        inst.require(Call::EnterContinuousTimeMode, EVENT)?;
        inst.state = State::ContinuousTimeMode;
        Ok(())
    })
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    with::<M>(c, Call::CompletedIntegratorStep, |inst| {
        inst.require(Call::CompletedIntegratorStep, CONTINUOUS)?;
        if enter_event_mode.is_null() || terminate_simulation.is_null() {
            return Err("enterEventMode or terminateSimulation is NULL".into());
        }
        inst.model.completed_integrator_step();
        inst.outputs_stale = true;
        // SAFETY: both checked non-NULL; the master provides them (FMI 2.0).
        unsafe {
            enter_event_mode.write(0);
            terminate_simulation.write(0);
        }
        Ok(())
    })
}

pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    with::<M>(c, Call::SetTime, |inst| {
        inst.require(Call::SetTime, EVENT | CONTINUOUS)?;
        if !time.is_finite() {
            return Err(format!("time {time} is not finite").into());
        }
        inst.time = time;
        inst.model.set_time(time);
        inst.outputs_stale = true;
        Ok(())
    })
}

pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    with::<M>(c, Call::SetContinuousStates, |inst| {
        inst.require(Call::SetContinuousStates, CONTINUOUS)?;
        count::<M>(nx, "states", inst.table.states.len())?;
        // SAFETY: x is an array of nx values (FMI 2.0).
        let x = unsafe { slice(x, nx, "x")? };
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            let name = &inst.table.variables[inst.table.states[k]].name;
            return Err(format!("{name} = {}: not finite", x[k]).into());
        }
        for (k, &v) in x.iter().enumerate() {
            inst.set_real_at(inst.table.states[k], v);
        }
        inst.model.states_set();
        inst.outputs_stale = true;
        Ok(())
    })
}

pub unsafe fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    with::<M>(c, Call::GetContinuousStates, |inst| {
        inst.require(Call::GetContinuousStates, INITIALIZATION | AFTER_INIT)?;
        count::<M>(nx, "states", inst.table.states.len())?;
        // SAFETY: x is an array of nx values (FMI 2.0).
        let x = unsafe { slice_mut(x, nx, "x")? };
        inst.refresh_outputs()?;
        for (k, v) in x.iter_mut().enumerate() {
            *v = inst.real_at(inst.table.states[k]);
        }
        Ok(())
    })
}

pub unsafe fn get_derivatives<M: Model>(
    c: fmi2Component,
    dx: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    with::<M>(c, Call::GetDerivatives, |inst| {
        inst.require(Call::GetDerivatives, INITIALIZATION | AFTER_INIT)?;
        count::<M>(nx, "derivatives", inst.table.derivatives.len())?;
        // SAFETY: dx is an array of nx values (FMI 2.0).
        let dx = unsafe { slice_mut(dx, nx, "derivatives")? };
        inst.refresh_outputs()?;
        for (k, v) in dx.iter_mut().enumerate() {
            *v = inst.real_at(inst.table.derivatives[k]);
        }
        Ok(())
    })
}

pub unsafe fn get_event_indicators<M: Model>(
    c: fmi2Component,
    z: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    with::<M>(c, Call::GetEventIndicators, |inst| {
        inst.require(Call::GetEventIndicators, INITIALIZATION | AFTER_INIT)?;
        let expected = M::INFO.model_exchange.map_or(0, |m| m.event_indicators);
        count::<M>(ni, "event indicators", expected)?;
        // SAFETY: z is an array of ni values (FMI 2.0).
        let z = unsafe { slice_mut(z, ni, "eventIndicators")? };
        inst.refresh_outputs()?;
        inst.model.event_indicators(z).map_err(|e| e.0)?;
        Ok(())
    })
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    with::<M>(c, Call::GetNominalsOfContinuousStates, |inst| {
        inst.require(
            Call::GetNominalsOfContinuousStates,
            State::Instantiated as u8 | INITIALIZATION | AFTER_INIT,
        )?;
        count::<M>(nx, "states", inst.table.states.len())?;
        // SAFETY: x is an array of nx values (FMI 2.0).
        let x = unsafe { slice_mut(x, nx, "x_nominal")? };
        // A nominal is a scale hint for the solver's error control: 1 for all.
        x.fill(1.0);
        Ok(())
    })
}
