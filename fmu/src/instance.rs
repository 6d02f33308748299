//! One FMU instance: the model, its place in the FMI 2.0 call sequence, and the
//! value-reference dispatch through the model's shared [`Table`].

use std::collections::HashSet;
use std::ffi::CString;
use std::mem::MaybeUninit;

use model_description::{Kind, ScalarType, Variable};
use serde::{Deserialize, Serialize};

use crate::call::{Call, Version};
use crate::snapshot::Snapshot;
use crate::table::{DEFERRED, NO_PLACE, Slot, Table};
use crate::{Logger, Model};

/// The FMI 2.0 states an instance can be in (Co-Simulation's, and Model Exchange's event
/// and continuous-time modes), as bits of a set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    Terminated = 8,
    /// A call returned fmi2Error: only getters, FMU state, reset and free remain.
    Error = 16,
    /// Model Exchange: discrete changes (after initialization, at events).
    EventMode = 32,
    /// Model Exchange: the master's solver integrates the continuous states.
    ContinuousTimeMode = 64,
}

pub const ALL_STATES: u8 = 127;
const STATES: [State; 7] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::Terminated,
    State::Error,
    State::EventMode,
    State::ContinuousTimeMode,
];

impl State {
    /// The state's name in `version` (FMI 3.0 calls FMI 2.0's stepComplete Step Mode).
    pub fn name(self, version: Version) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete if version == Version::Fmi3 => "StepMode",
            State::StepComplete => "StepComplete (initialized)",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::EventMode => "EventMode",
            State::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }
}

pub struct Instance<M: Model> {
    pub table: &'static Table<M>,
    pub logger: Logger,
    pub state: State,
    pub model: M,
    /// What `fmi2Reset` restores.
    pub defaults: M,
    pub guid: String,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Outputs must be recomputed before they are read.
    pub outputs_stale: bool,
    /// The model's deferred outputs are still to be computed, from what its last
    /// `calculate_prompt_outputs` kept (see [`Instance::refresh_prompt_outputs`]).
    pub deferred_pending: bool,
    /// Keeps strings handed out by `fmi2GetString` alive until the next call.
    pub string_buffer: Vec<CString>,
    /// The FMU states this instance handed out and has not freed yet (their addresses):
    /// only these are accepted back, and whatever is left is freed with the instance.
    pub fmu_states: HashSet<usize>,
    /// Instantiated for Model Exchange (else Co-Simulation).
    pub model_exchange: bool,
    /// Model Exchange of a sampled-data model: the samples taken so far (the next time
    /// event is at start + (samples + 1)·period).
    pub samples: u64,
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        for address in self.fmu_states.drain() {
            // SAFETY: every address in the set came from Box::into_raw of a Snapshot<M>
            // in `snapshot` and was removed from the set when it was freed.
            drop(unsafe { Box::from_raw(address as *mut Snapshot<M>) });
        }
    }
}

#[inline]
fn read<M, T: Copy>(model: &M, place: usize) -> T {
    let base = (model as *const M).cast::<u8>();
    // SAFETY: the table found a field of type T at `place` inside every M (in bounds,
    // aligned, the same for two instances), and T is f64 or i32: any bits are valid.
    unsafe { base.add(place).cast::<T>().read() }
}

#[inline]
fn write<M, T>(model: &mut M, place: usize, value: T) {
    let base = (model as *mut M).cast::<u8>();
    // SAFETY: as in `read`; the pointer comes from a unique borrow of the whole model.
    unsafe { base.add(place).cast::<T>().write(value) }
}

impl<M: Model> Instance<M> {
    /// An instance whose start values are `defaults` (the model's own, or those of the
    /// FMU's resources/parameters.txt).
    pub fn new(table: &'static Table<M>, logger: Logger, guid: String, defaults: M) -> Self {
        Instance {
            table,
            logger,
            state: State::Instantiated,
            model: defaults.clone(),
            defaults,
            guid,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            outputs_stale: true,
            deferred_pending: false,
            string_buffer: Vec::new(),
            fmu_states: HashSet::new(),
            model_exchange: false,
            samples: 0,
        }
    }

    /// The FMI version the instance was made through (its logger's).
    #[inline]
    pub fn version(&self) -> Version {
        self.logger.version()
    }

    /// `call`'s C name in the instance's FMI version.
    #[inline]
    pub fn name(&self, call: Call) -> &'static str {
        call.name(self.version())
    }

    /// Refuses a call made in a state the call sequence does not allow; `allowed` is a
    /// set of [`State`] bits.
    #[inline]
    pub fn require(&self, call: Call, allowed: u8) -> Result<(), String> {
        if allowed & self.state as u8 != 0 {
            Ok(())
        } else {
            // Named only when refused: every step of every master comes through here.
            Err(self.wrong_state(self.name(call), allowed))
        }
    }

    /// [`Instance::require`] for a function named `function` (FMI 3.0's own).
    #[inline]
    pub fn require_named(&self, function: &str, allowed: u8) -> Result<(), String> {
        if allowed & self.state as u8 != 0 {
            Ok(())
        } else {
            Err(self.wrong_state(function, allowed))
        }
    }

    #[cold]
    fn wrong_state(&self, function: &str, allowed: u8) -> String {
        let names: Vec<&str> = STATES
            .iter()
            .filter(|s| allowed & **s as u8 != 0)
            .map(|s| s.name(self.version()))
            .collect();
        if names.is_empty() {
            return format!(
                "{function} is not allowed: this FMU never has a step in progress \
                 ({} completes before it returns)",
                self.name(Call::DoStep)
            );
        }
        format!(
            "{function} is not allowed in state {}; allowed in: {}",
            self.state.name(self.version()),
            names.join(", ")
        )
    }

    /// Brings outputs up to date with the current state and inputs: during
    /// initialization from the parameters, afterwards from states and inputs. In the
    /// Error state the values stay as they were last computed.
    #[inline]
    pub fn refresh_outputs(&mut self) -> Result<(), String> {
        self.complete_outputs();
        if !self.outputs_stale {
            return Ok(());
        }
        match self.state {
            State::InitializationMode => {
                self.model
                    .initialize(self.start_time, &self.logger)
                    .map_err(|e| e.0)?;
                self.model.calculate_outputs().map_err(|e| e.0)?
            }
            State::StepComplete
            | State::Terminated
            | State::EventMode
            | State::ContinuousTimeMode => self.model.calculate_outputs().map_err(|e| e.0)?,
            _ => return Ok(()),
        }
        // Model Exchange: the derivatives are read like outputs.
        if self.model_exchange {
            self.model.derivatives().map_err(|e| e.0)?;
        }
        self.outputs_stale = false;
        Ok(())
    }

    /// [`Instance::refresh_outputs`] for an `fmi2GetReal`: after a Co-Simulation step, the
    /// outputs but the model's deferred ones, which are computed when one of them is read
    /// (by [`Instance::get_reals`]) or anything else needs them (every other caller of
    /// `refresh_outputs`, an FMU state). They come out as a full refresh here would have
    /// computed them: the model keeps what they are computed from.
    #[inline]
    pub fn refresh_prompt_outputs(&mut self) -> Result<(), String> {
        if self.outputs_stale
            && self.table.defers
            && self.state == State::StepComplete
            && !self.model_exchange
        {
            self.model.calculate_prompt_outputs().map_err(|e| e.0)?;
            self.outputs_stale = false;
            self.deferred_pending = true;
            return Ok(());
        }
        self.refresh_outputs()
    }

    /// Computes the deferred outputs if they are pending.
    #[inline]
    pub fn complete_outputs(&mut self) {
        if self.deferred_pending {
            self.complete_deferred();
        }
    }

    #[cold]
    fn complete_deferred(&mut self) {
        self.deferred_pending = false;
        self.model.calculate_deferred_outputs();
    }

    /// After values were written: cross-parameter checks if a parameter changed, and the
    /// outputs marked stale if they may have moved. `Err` asks the caller to undo.
    fn after_set(&mut self, parameter: bool, moves_outputs: bool) -> Result<(), String> {
        if parameter && let Err(e) = self.model.validate() {
            return Err(format!("{e}; none of the values of this call were applied"));
        }
        if moves_outputs || self.state != State::StepComplete {
            self.outputs_stale = true;
        }
        Ok(())
    }

    /// `fmi2GetDirectionalDerivative`: the derivatives of the `unknowns` (outputs, and in
    /// Model Exchange state derivatives) along `seed` on the `knowns` (inputs, and in Model
    /// Exchange continuous states), from the model's exact derivatives.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        use model_description::{Causality, Role};
        self.complete_outputs();
        let table = self.table;
        let real = |vr: u32, what: &str| -> Result<&Variable<M>, String> {
            match table.variables.get(vr as usize) {
                Some(v) if matches!(v.kind, Kind::Real { .. }) => Ok(v),
                Some(v) => Err(format!("{what} {} is not a Real variable", v.name)),
                None => Err(format!(
                    "{what}: there is no variable with value reference {vr}"
                )),
            }
        };
        let exchange = self.model_exchange;
        for &vr in knowns {
            let v = real(vr, "known")?;
            let ok = v.causality == Causality::Input || (exchange && v.role == Role::State);
            if !ok {
                let may = if exchange {
                    "inputs and continuous states"
                } else {
                    "inputs"
                };
                return Err(format!(
                    "known {} is a {}; the knowns of a directional derivative are {may}",
                    v.name,
                    v.causality.as_str()
                ));
            }
        }
        for &vr in unknowns {
            let v = real(vr, "unknown")?;
            let ok = v.causality == Causality::Output
                || (exchange && matches!(v.role, Role::Derivative(_)));
            if !ok {
                let may = if exchange {
                    "outputs and state derivatives"
                } else {
                    "outputs"
                };
                return Err(format!(
                    "unknown {} is a {}; the unknowns of a directional derivative are {may}",
                    v.name,
                    v.causality.as_str()
                ));
            }
        }
        // The direction: every input and state at 0, then the seed on the knowns.
        let mut direction = self.model.clone();
        for v in &table.variables {
            if (v.causality == Causality::Input || v.role == Role::State)
                && let Kind::Real { field, .. } = &v.kind
            {
                *(field.access)(&mut direction) = 0.0;
            }
        }
        for (&vr, &s) in knowns.iter().zip(seed) {
            if !s.is_finite() {
                return Err(format!(
                    "the seed of {} is {s}, not a finite number",
                    table.name(vr)
                ));
            }
            if let Kind::Real { field, .. } = &table.variables[vr as usize].kind {
                *(field.access)(&mut direction) += s;
            }
        }
        let mut d = self
            .model
            .directional_derivative(&direction, exchange)
            .map_err(|e| e.0)?;
        for (slot, &vr) in out.iter_mut().zip(unknowns) {
            if let Kind::Real { field, .. } = &table.variables[vr as usize].kind {
                *slot = *(field.access)(&mut d);
            }
        }
        Ok(())
    }

    /// The value of table variable `i`, a Real (a continuous state or a derivative).
    pub fn real_at(&mut self, i: usize) -> f64 {
        *self.real_field(i as u32)
    }

    /// Writes table variable `i`, a Real.
    pub fn set_real_at(&mut self, i: usize, x: f64) {
        *self.real_field(i as u32) = x;
    }

    fn real_field(&mut self, vr: u32) -> &mut f64 {
        match &self.table.variables[vr as usize].kind {
            Kind::Real { field, .. } => (field.access)(&mut self.model),
            _ => unreachable!("the slot says Real"),
        }
    }

    fn integer_field(&mut self, vr: u32) -> &mut i32 {
        match &self.table.variables[vr as usize].kind {
            Kind::Integer { field, .. } | Kind::Enumeration { field, .. } => {
                (field.access)(&mut self.model)
            }
            _ => unreachable!("the slot says Integer"),
        }
    }

    #[inline]
    fn load_real(&mut self, vr: u32, slot: &Slot) -> f64 {
        match slot.place {
            Some(p) => read(&self.model, p),
            None => *self.real_field(vr),
        }
    }

    #[inline]
    fn store_real(&mut self, vr: u32, slot: &Slot, x: f64) {
        match slot.place {
            Some(p) => write(&mut self.model, p, x),
            None => *self.real_field(vr) = x,
        }
    }

    fn load_integer(&mut self, vr: u32, slot: &Slot) -> i32 {
        match slot.place {
            Some(p) => read(&self.model, p),
            None => *self.integer_field(vr),
        }
    }

    fn store_integer(&mut self, vr: u32, slot: &Slot, x: i32) {
        match slot.place {
            Some(p) => write(&mut self.model, p, x),
            None => *self.integer_field(vr) = x,
        }
    }

    /// `fmi2SetReal`: one pass that checks and writes each value, remembering the old
    /// ones, so that a refused call leaves every value as it was.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        if self.set_plain_inputs(vrs, values) {
            return Ok(());
        }
        self.set_numbers(
            vrs,
            values,
            ScalarType::Real,
            check_real,
            Self::load_real,
            Self::store_real,
        )
    }

    /// The set of a master's step, checked before anything is written: if every value goes
    /// to a Real that is not a parameter (so no cross-parameter check can refuse the call),
    /// lives at a fixed place, may be set in this state and accepts the value, all are
    /// written, as [`Instance::set_numbers`] would write them, and the answer is `true`.
    /// Otherwise nothing is written and `false` leaves the call to `set_numbers`, which
    /// applies or refuses it (and words the refusal) as before.
    #[inline]
    fn set_plain_inputs(&mut self, vrs: &[u32], values: &[f64]) -> bool {
        let (inputs, state) = (&self.table.inputs, self.state as u8);
        let mut moves = false;
        for (&vr, &x) in vrs.iter().zip(values) {
            match inputs.get(vr as usize) {
                Some(s) if s.settable & state != 0 && s.accepts(x) => moves |= s.moves_outputs,
                _ => return false,
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            write(&mut self.model, inputs[vr as usize].place as usize, x);
        }
        // As `after_set` without a parameter.
        if moves || self.state != State::StepComplete {
            self.outputs_stale = true;
        }
        true
    }

    /// `fmi2SetInteger` (Integer and Enumeration variables), as [`Instance::set_reals`].
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        self.set_numbers(
            vrs,
            values,
            ScalarType::Integer,
            check_integer,
            Self::load_integer,
            Self::store_integer,
        )
    }

    /// The shared body of the numeric setters. Calls of up to `UNDO` values (every step of
    /// every master here) keep the old values on the stack; longer ones go to `set_many`.
    #[inline]
    fn set_numbers<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        ty: ScalarType,
        check: fn(&Slot, T) -> Result<(), String>,
        load: fn(&mut Self, u32, &Slot) -> T,
        store: fn(&mut Self, u32, &Slot, T),
    ) -> Result<(), String> {
        if vrs.len() > UNDO {
            return self.set_many(vrs, values, ty, check, load, store);
        }
        let table = self.table;
        let state = (self.state, self.version());
        let mut undo = Undo::<T>::new();
        let (mut parameter, mut moves) = (false, false);
        let mut result = Ok(());
        for (&vr, &x) in vrs.iter().zip(values) {
            let slot = match table.settable_slot(vr, ty, state) {
                Ok(s) => s,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            };
            if let Err(why) = check(slot, x) {
                result = Err(format!("{} = {why}", table.name(vr)));
                break;
            }
            undo.push(load(self, vr, slot));
            store(self, vr, slot, x);
            parameter |= slot.parameter;
            moves |= slot.moves_outputs;
        }
        if result.is_ok() {
            result = self.after_set(parameter, moves);
        }
        if result.is_err() {
            for (i, old) in undo.newest_first() {
                let vr = vrs[i];
                store(self, vr, &table.slots[vr as usize], old);
            }
        }
        result
    }

    /// A long call: everything checked first, then written with the old values on the
    /// heap (for the cross-parameter check's refusal).
    #[cold]
    fn set_many<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        ty: ScalarType,
        check: fn(&Slot, T) -> Result<(), String>,
        load: fn(&mut Self, u32, &Slot) -> T,
        store: fn(&mut Self, u32, &Slot, T),
    ) -> Result<(), String> {
        let table = self.table;
        let (mut parameter, mut moves) = (false, false);
        for (&vr, &x) in vrs.iter().zip(values) {
            let slot = table.settable_slot(vr, ty, (self.state, self.version()))?;
            check(slot, x).map_err(|why| format!("{} = {why}", table.name(vr)))?;
            parameter |= slot.parameter;
            moves |= slot.moves_outputs;
        }
        let mut old = Vec::with_capacity(vrs.len());
        for (&vr, &x) in vrs.iter().zip(values) {
            let slot = &table.slots[vr as usize];
            old.push(load(self, vr, slot));
            store(self, vr, slot, x);
        }
        let result = self.after_set(parameter, moves);
        if result.is_err() {
            for (&vr, &x) in vrs.iter().zip(&old).rev() {
                store(self, vr, &table.slots[vr as usize], x);
            }
        }
        result
    }

    /// `fmi2SetBoolean`: rarely on a hot path, so through the accessors.
    pub fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String> {
        self.set_fields(
            vrs,
            values.iter().copied(),
            ScalarType::Boolean,
            Self::boolean_field,
        )
    }

    /// `fmi2SetString`, as [`Instance::set_booleans`].
    pub fn set_strings(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), String> {
        self.set_fields(
            vrs,
            values.iter().map(|x| x.to_string()),
            ScalarType::String,
            Self::string_field,
        )
    }

    /// The shared body of the non-numeric setters: one pass that checks and writes each
    /// value through `field`, remembering the old ones so a refused call changes nothing.
    fn set_fields<T>(
        &mut self,
        vrs: &[u32],
        values: impl Iterator<Item = T>,
        ty: ScalarType,
        field: fn(&mut Self, u32) -> &mut T,
    ) -> Result<(), String> {
        let table = self.table;
        let mut undo: Vec<(u32, T)> = Vec::with_capacity(vrs.len());
        let (mut parameter, mut moves) = (false, false);
        let mut result = Ok(());
        for (&vr, x) in vrs.iter().zip(values) {
            let slot = match table.settable_slot(vr, ty, (self.state, self.version())) {
                Ok(s) => s,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            };
            undo.push((vr, std::mem::replace(field(self, vr), x)));
            parameter |= slot.parameter;
            moves |= slot.moves_outputs;
        }
        if result.is_ok() {
            result = self.after_set(parameter, moves);
        }
        if result.is_err() {
            for (vr, old) in undo.into_iter().rev() {
                *field(self, vr) = old;
            }
        }
        result
    }

    fn boolean_field(&mut self, vr: u32) -> &mut bool {
        match &self.table.variables[vr as usize].kind {
            Kind::Boolean { field } => (field.access)(&mut self.model),
            _ => unreachable!("the slot says Boolean"),
        }
    }

    fn string_field(&mut self, vr: u32) -> &mut String {
        match &self.table.variables[vr as usize].kind {
            Kind::String { field } => (field.access)(&mut self.model),
            _ => unreachable!("the slot says String"),
        }
    }

    /// `fmi2GetReal` into `out` (outputs already refreshed by the caller).
    #[inline]
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        let table = self.table;
        for (slot_out, &vr) in out.iter_mut().zip(vrs) {
            match table.real_places.get(vr as usize) {
                Some(&p) if p & DEFERRED == 0 => *slot_out = read(&self.model, p as usize),
                Some(&p) if p != NO_PLACE => {
                    self.complete_outputs();
                    *slot_out = read(&self.model, (p & !DEFERRED) as usize)
                }
                _ => *slot_out = self.get_real_slowly(vr)?,
            }
        }
        Ok(())
    }

    /// A Real through its accessor, or why `vr` is not a Real.
    #[cold]
    fn get_real_slowly(&mut self, vr: u32) -> Result<f64, String> {
        let slot = self.table.slot(vr, ScalarType::Real, self.version())?;
        Ok(self.load_real(vr, slot))
    }

    pub fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        let (table, version) = (self.table, self.version());
        for (slot_out, &vr) in out.iter_mut().zip(vrs) {
            let slot = table.slot(vr, ScalarType::Integer, version)?;
            *slot_out = self.load_integer(vr, slot);
        }
        Ok(())
    }

    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        self.table.slot(vr, ScalarType::Boolean, self.version())?;
        Ok(*self.boolean_field(vr))
    }

    pub fn get_string(&mut self, vr: u32) -> Result<String, String> {
        self.table.slot(vr, ScalarType::String, self.version())?;
        Ok(self.string_field(vr).clone())
    }

    pub fn reset(&mut self) {
        self.model = self.defaults.clone();
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.outputs_stale = true;
        self.deferred_pending = false;
        self.samples = 0;
    }
}

/// The values a set overwrote, in order, kept on the stack and left uninitialized until
/// written (this runs on every step). Calls with more values than it holds are checked
/// whole before anything is written instead.
struct Undo<T: Copy> {
    values: [MaybeUninit<T>; UNDO],
    len: usize,
}

const UNDO: usize = 32;

impl<T: Copy> Undo<T> {
    #[inline]
    fn new() -> Self {
        Undo {
            values: [const { MaybeUninit::uninit() }; UNDO],
            len: 0,
        }
    }

    /// Remembers `value`; only called for calls of at most `UNDO` values.
    #[inline]
    fn push(&mut self, value: T) {
        self.values[self.len].write(value);
        self.len += 1;
    }

    /// The pushed values with their positions, last first.
    fn newest_first(&self) -> impl Iterator<Item = (usize, T)> + '_ {
        // SAFETY: `push` wrote every entry below `len`.
        (0..self.len)
            .rev()
            .map(|i| (i, unsafe { self.values[i].assume_init() }))
    }
}

#[inline]
fn check_real(slot: &Slot, x: f64) -> Result<(), String> {
    if slot.check.accepts(x) {
        Ok(())
    } else {
        slot.check.check(x)
    }
}

fn check_integer(slot: &Slot, x: i32) -> Result<(), String> {
    match slot.enumeration {
        None => slot.check.check(f64::from(x)),
        Some(ty) if ty.item(x).is_some() => Ok(()),
        Some(ty) => {
            let names: Vec<String> = ty
                .items
                .iter()
                .map(|i| format!("{} ({})", i.value, i.name))
                .collect();
            Err(format!(
                "{x} is not a value of {}: use one of {}",
                ty.name,
                names.join(", ")
            ))
        }
    }
}
