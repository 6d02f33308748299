//! What a get or set needs to know of each value reference, worked out once per model
//! and shared by every instance: the type, where the value lives, in which states it may
//! be set, what it accepts, and whether setting it makes outputs stale.

use std::any::{Any, TypeId};
use std::sync::{Mutex, OnceLock};

use model_description::{Causality, Check, Dependencies, Enumeration, Field, Kind, ScalarType};
use model_description::{Variability, Variable, xml3};

use crate::Model;
use crate::call::{Call, Version};
use crate::instance::State;

/// What an FMI 3.0 value reference after the table's variables is.
pub(crate) enum Extra {
    Time,
    Indicator(usize),
}

/// A variable's type as `version`'s modelDescription declares it.
fn type_name<M>(v: &Variable<M>, version: Version) -> &'static str {
    match (version, &v.kind) {
        (Version::Fmi2, _) => v.scalar_type().as_str(),
        (Version::Fmi3, Kind::Real { .. }) => "Float64",
        (Version::Fmi3, Kind::Integer { .. }) => "Int32",
        (Version::Fmi3, Kind::Enumeration { .. }) => "Enumeration",
        (Version::Fmi3, Kind::Boolean { .. }) => "Boolean",
        (Version::Fmi3, Kind::String { .. }) => "String",
    }
}

/// The type an FMI 3.0 function of the table's type `ty` takes.
fn fmi3_name(ty: ScalarType) -> &'static str {
    match ty {
        ScalarType::Real => "Float64",
        ScalarType::Integer => "Int32 or Enumeration",
        ScalarType::Boolean => "Boolean",
        ScalarType::String => "String",
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Slot {
    pub ty: ScalarType,
    /// Byte offset of the value inside the model, when its field is a fixed place in it
    /// (Real and Integer values only): then no accessor call is needed.
    pub place: Option<usize>,
    /// States (bit set of [`State`]) in which the variable may be set.
    pub settable: u8,
    pub parameter: bool,
    /// Setting it after initialization changes outputs (an input some output depends
    /// on, or a tunable parameter).
    pub moves_outputs: bool,
    pub check: Check,
    pub enumeration: Option<&'static Enumeration>,
}

/// In [`Table::real_places`]: the variable is not a Real at a fixed place.
pub(crate) const NO_PLACE: u32 = u32::MAX;
/// In [`Table::real_places`], beside a place: the variable is one of the model's
/// [`Model::DEFERRED_OUTPUTS`].
pub(crate) const DEFERRED: u32 = 1 << 31;

/// What setting a Real that is not a parameter needs on a master's every step, densely:
/// its place, the states it may be set in (0: not such a Real at a fixed place, always
/// refused here), whether outputs move, and the values it accepts as one closed interval
/// (what its [`Check`] accepts, non-finite values excluded).
#[derive(Debug, Clone, Copy)]
pub(crate) struct InputSlot {
    pub lo: f64,
    pub hi: f64,
    pub place: u32,
    pub settable: u8,
    pub moves_outputs: bool,
}

impl InputSlot {
    const NONE: InputSlot = InputSlot {
        lo: f64::MAX,
        hi: f64::MIN,
        place: 0,
        settable: 0,
        moves_outputs: false,
    };

    fn of(slot: &Slot) -> InputSlot {
        let place = slot.place.and_then(|p| u32::try_from(p).ok());
        let Some(place) = place.filter(|_| slot.ty == ScalarType::Real && !slot.parameter) else {
            return InputSlot::NONE;
        };
        // `accepts`: finite, and then >= 0, > 0 (the smallest positive value on), in range.
        let (lo, hi) = match slot.check {
            Check::Finite => (f64::MIN, f64::MAX),
            Check::NonNegative => (0.0, f64::MAX),
            Check::Positive => (f64::from_bits(1), f64::MAX),
            // A NaN bound refuses every value: left to `Check::accepts`.
            Check::Range(lo, hi) if lo.is_nan() || hi.is_nan() => return InputSlot::NONE,
            Check::Range(lo, hi) => (lo.max(f64::MIN), hi.min(f64::MAX)),
        };
        InputSlot {
            lo,
            hi,
            place,
            settable: slot.settable,
            moves_outputs: slot.moves_outputs,
        }
    }

    /// `value` passes the variable's check.
    #[inline]
    pub fn accepts(&self, value: f64) -> bool {
        self.lo <= value && value <= self.hi
    }
}

pub(crate) struct Table<M> {
    pub variables: Vec<Variable<M>>,
    pub slots: Vec<Slot>,
    /// For each value reference, the place of a Real at a fixed place (with [`DEFERRED`]
    /// for a deferred output), else [`NO_PLACE`]: what a master's `fmi2GetReal` needs,
    /// densely, for its every step.
    pub real_places: Vec<u32>,
    /// Some variable is one of the [`Model::DEFERRED_OUTPUTS`].
    pub defers: bool,
    /// For each value reference, what a set of it on a master's step needs.
    pub inputs: Vec<InputSlot>,
    /// Identifies the serialized layout of the model's data (see `snapshot`).
    pub layout: String,
    /// Model Exchange: the continuous states in the order of the state vector (that of
    /// their derivatives in the table, as `<Derivatives>` lists them), and the derivatives.
    pub states: Vec<usize>,
    pub derivatives: Vec<usize>,
    /// The GUID of the built-in start values, made on first use.
    default_guid: OnceLock<Result<String, String>>,
}

/// Where `field` puts its value inside an `M`: for a `field!` path (struct fields and
/// literal indices, so no enum or `Option` between the model and the value), the place
/// it finds if it lies inside the struct and is the same for two instances at different
/// addresses (not a pointer away, as through a `Box` or a `Vec`). Every other accessor
/// is called for each get and set.
fn place<M, T>(field: Field<M, T>, a: &mut M, b: &mut M) -> Option<usize> {
    if !field.plain_path {
        return None;
    }
    let offset = |m: &mut M| -> Option<usize> {
        let base = m as *mut M as usize;
        let at = (field.access)(m) as *mut T as usize;
        let offset = at.checked_sub(base)?;
        let inside = offset + size_of::<T>() <= size_of::<M>();
        (inside && at.is_multiple_of(align_of::<T>())).then_some(offset)
    };
    let (x, y) = (offset(a)?, offset(b)?);
    (x == y).then_some(x)
}

const INPUT_STATES: u8 = State::Instantiated as u8
    | State::InitializationMode as u8
    | State::StepComplete as u8
    | State::EventMode as u8
    | State::ContinuousTimeMode as u8;
// Model Exchange: tunable parameters change at events only.
const TUNABLE_STATES: u8 = State::Instantiated as u8
    | State::InitializationMode as u8
    | State::StepComplete as u8
    | State::EventMode as u8;
const BEFORE_INIT_END: u8 = State::Instantiated as u8 | State::InitializationMode as u8;

impl<M: Model> Table<M> {
    fn build() -> Result<Self, String> {
        let variables = M::variables();
        let dependencies = Dependencies::of(&variables)?;
        let mut a = M::new();
        let mut b = Box::new(M::new());
        let mut slots = Vec::with_capacity(variables.len());
        for (i, v) in variables.iter().enumerate() {
            let (place, check, enumeration) = match &v.kind {
                Kind::Real { field, check, .. } => (place(*field, &mut a, &mut b), *check, None),
                Kind::Integer { field, check } => (place(*field, &mut a, &mut b), *check, None),
                Kind::Enumeration { field, ty } => {
                    (place(*field, &mut a, &mut b), Check::Finite, Some(*ty))
                }
                Kind::Boolean { .. } | Kind::String { .. } => (None, Check::Finite, None),
            };
            let settable = match (v.causality, v.variability) {
                (Causality::Input, _) => INPUT_STATES,
                (Causality::Parameter, Variability::Tunable) => TUNABLE_STATES,
                (Causality::Parameter, _) => BEFORE_INIT_END,
                _ => 0,
            };
            let moves_outputs = match v.causality {
                Causality::Input => dependencies.outputs.iter().any(|(_, d)| d.contains(&i)),
                Causality::Parameter => v.variability == Variability::Tunable,
                _ => false,
            };
            slots.push(Slot {
                ty: v.scalar_type(),
                place,
                settable,
                parameter: v.causality == Causality::Parameter,
                moves_outputs,
                check,
                enumeration,
            });
        }
        let mut states = Vec::new();
        let mut derivatives = Vec::new();
        for (i, v) in variables.iter().enumerate() {
            if let model_description::Role::Derivative(of) = v.role {
                let s = variables.iter().position(|s| s.name == of).ok_or_else(|| {
                    format!("{} is the derivative of {of}, not a variable", v.name)
                })?;
                states.push(s);
                derivatives.push(i);
            }
        }
        let deferred = |v: &Variable<M>| {
            v.causality == Causality::Output && M::DEFERRED_OUTPUTS.contains(&v.name.as_str())
        };
        let real_places: Vec<u32> = slots
            .iter()
            .zip(&variables)
            .map(|(s, v)| match s.place.map(u32::try_from) {
                Some(Ok(p)) if s.ty == ScalarType::Real && p < DEFERRED => {
                    if deferred(v) {
                        p | DEFERRED
                    } else {
                        p
                    }
                }
                _ => NO_PLACE,
            })
            .collect();
        // A deferred output without a fixed place would be read without being computed.
        if let Some(v) = variables
            .iter()
            .zip(&real_places)
            .find(|(v, p)| deferred(v) && **p == NO_PLACE)
        {
            return Err(format!(
                "deferred output {} is not a Real at a fixed place in the model",
                v.0.name
            ));
        }
        let defers = real_places
            .iter()
            .any(|&p| p != NO_PLACE && p & DEFERRED != 0);
        let inputs = slots.iter().map(InputSlot::of).collect();
        Ok(Table {
            variables,
            slots,
            real_places,
            defers,
            inputs,
            states,
            derivatives,
            layout: crate::snapshot::layout_of(&a)?,
            default_guid: OnceLock::new(),
        })
    }

    /// The table of `M`, built on first use and kept for the life of the process.
    pub fn get() -> Result<&'static Table<M>, String> {
        type Entry = (TypeId, &'static (dyn Any + Send + Sync));
        static TABLES: Mutex<Vec<Entry>> = Mutex::new(Vec::new());
        let mut tables = TABLES.lock().unwrap_or_else(|e| e.into_inner());
        let id = TypeId::of::<M>();
        if let Some((_, t)) = tables.iter().find(|(k, _)| *k == id) {
            return t
                .downcast_ref::<Table<M>>()
                .ok_or_else(|| "internal error: variable table of the wrong type".to_string());
        }
        let table: &'static Table<M> = Box::leak(Box::new(Self::build()?));
        tables.push((id, table));
        Ok(table)
    }

    pub fn default_guid(&self) -> Result<String, String> {
        self.default_guid.get_or_init(|| crate::guid::<M>()).clone()
    }

    /// The slot of `vr` if it has type `ty`; otherwise why not, in `version`'s words.
    #[inline]
    pub fn slot(&self, vr: u32, ty: ScalarType, version: Version) -> Result<&Slot, String> {
        match self.slots.get(vr as usize) {
            Some(s) if s.ty == ty => Ok(s),
            _ => Err(self.wrong_type(vr, ty, version)),
        }
    }

    /// Refuses the first of `vrs` that is not of type `ty`, in `version`'s words. The FMI
    /// 3.0 getters and setters check a whole call before their bodies run, which refresh
    /// outputs first and read `time` and the event indicators (after the variables, both
    /// Float64) apart.
    pub fn check_types(&self, vrs: &[u32], ty: ScalarType, version: Version) -> Result<(), String> {
        let fits = |vr: u32| match self.slots.get(vr as usize) {
            Some(s) => s.ty == ty,
            None => version == Version::Fmi3 && ty == ScalarType::Real,
        };
        match vrs.iter().find(|&&vr| !fits(vr)) {
            Some(&vr) => Err(self.wrong_type(vr, ty, version)),
            None => Ok(()),
        }
    }

    /// What FMI 3.0 value reference `vr` after the table's variables is (FMI 2.0 has no
    /// such references).
    pub fn extra(&self, vr: u32) -> Option<Extra> {
        let indicators = M::INFO.model_exchange.map_or(0, |m| m.event_indicators);
        match (vr as usize).checked_sub(self.variables.len())? {
            0 => Some(Extra::Time),
            k if k <= indicators => Some(Extra::Indicator(k - 1)),
            _ => None,
        }
    }

    /// The slot of `vr` if it has type `ty` and may be set in `state`; otherwise why not.
    #[inline]
    /// (`version` words the refusal.)
    pub fn settable_slot(
        &self,
        vr: u32,
        ty: ScalarType,
        (state, version): (State, Version),
    ) -> Result<&Slot, String> {
        match self.slots.get(vr as usize) {
            Some(s) if s.ty == ty && s.settable & state as u8 != 0 => Ok(s),
            _ => Err(self.not_settable_as(vr, ty, state, version)),
        }
    }

    #[cold]
    fn not_settable_as(&self, vr: u32, ty: ScalarType, state: State, version: Version) -> String {
        match self.slot(vr, ty, version) {
            Ok(_) => self.not_settable(vr, state, version),
            Err(e) => e,
        }
    }

    /// Why `vr` is not of type `ty`, with the references and type names of `version`
    /// (FMI 3.0: 1-based references; Float64, Int32, Enumeration where FMI 2.0 has Real
    /// and Integer).
    #[cold]
    fn wrong_type(&self, vr: u32, ty: ScalarType, version: Version) -> String {
        let what = match (self.variables.get(vr as usize), version) {
            (Some(v), _) => format!("{} of type {}", v.name, type_name(v, version)),
            (None, Version::Fmi2) => {
                return format!("there is no variable with value reference {vr}");
            }
            (None, Version::Fmi3) => match self.extra(vr) {
                Some(Extra::Indicator(k)) => format!("event_indicator[{}] of type Float64", k + 1),
                _ => "time, of type Float64".to_string(),
            },
        };
        let (vr, wanted) = match version {
            Version::Fmi2 => (vr, ty.as_str()),
            Version::Fmi3 => (xml3::reference(vr as usize), fmi3_name(ty)),
        };
        format!("value reference {vr} is {what}, not {wanted}")
    }

    pub fn name(&self, vr: u32) -> &str {
        &self.variables[vr as usize].name
    }

    #[cold]
    pub fn not_settable(&self, vr: u32, state: State, version: Version) -> String {
        let v = &self.variables[vr as usize];
        match v.causality {
            Causality::Output | Causality::Local => format!(
                "{} is an {}; only inputs and parameters can be set",
                v.name,
                v.causality.as_str()
            ),
            Causality::Parameter if state == State::StepComplete => format!(
                "{} is a fixed parameter; it can only be set before {}",
                v.name,
                Call::ExitInitializationMode.name(version)
            ),
            _ => format!("{} cannot be set in state {}", v.name, state.name(version)),
        }
    }
}
