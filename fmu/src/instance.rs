//! One FMU instance: the model, its place in the FMI 2.0 call sequence, and the
//! value-reference dispatch through the model's variable table.

use std::ffi::CString;

use model_description::{Causality, Kind, ScalarType, Variability, Variable};
use serde::{Deserialize, Serialize};

use crate::{Logger, Model};

/// The FMI 2.0 Co-Simulation states an instance can be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// A call failed inside the model: only getters, FMU state, reset and free remain.
    Error,
}

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete (initialized)",
            State::Terminated => "Terminated",
            State::Error => "Error",
        }
    }
}

pub struct Instance<M: Model> {
    pub logger: Logger,
    pub state: State,
    pub model: M,
    /// What `fmi2Reset` restores.
    pub defaults: M,
    pub time: f64,
    pub start_time: f64,
    /// Outputs read during initialization must reflect parameters set since.
    pub outputs_stale: bool,
    pub variables: Vec<Variable<M>>,
    pub guid: String,
    /// Keeps strings handed out by `fmi2GetString` alive until the next call.
    pub string_buffer: Vec<CString>,
}

/// A value on its way in through `fmi2Set...`.
pub enum Value<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

impl<M: Model> Instance<M> {
    /// An instance whose start values are `defaults` (the model's own, or those of the
    /// FMU's resources/parameters.txt).
    pub fn new(logger: Logger, guid: String, defaults: M) -> Self {
        Instance {
            logger,
            state: State::Instantiated,
            model: defaults.clone(),
            defaults,
            time: 0.0,
            start_time: 0.0,
            outputs_stale: true,
            variables: M::variables(),
            guid,
            string_buffer: Vec::new(),
        }
    }

    /// Refuses a call made in a state the FMI 2.0 call sequence does not allow.
    pub fn require(&self, function: &str, allowed: &[State]) -> Result<(), String> {
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            let names: Vec<&str> = allowed.iter().map(|s| s.name()).collect();
            Err(format!(
                "{function} is not allowed in state {}; allowed in: {}",
                self.state.name(),
                names.join(", ")
            ))
        }
    }

    pub fn variable(&self, vr: u32, ty: ScalarType) -> Result<&Variable<M>, String> {
        match self.variables.get(vr as usize) {
            Some(v) if v.scalar_type() == ty => Ok(v),
            Some(v) => Err(format!(
                "value reference {vr} is {} of type {:?}, not {ty:?}",
                v.name,
                v.scalar_type()
            )),
            None => Err(format!("there is no variable with value reference {vr}")),
        }
    }

    /// Brings outputs up to date with what was set since they were computed: during
    /// initialization from the parameters, afterwards from the inputs (feed-through).
    pub fn refresh_outputs(&mut self) -> Result<(), String> {
        if !self.outputs_stale {
            return Ok(());
        }
        match self.state {
            State::InitializationMode => self
                .model
                .initialize(self.start_time, &self.logger)
                .map_err(|e| e.0)?,
            State::StepComplete => self.model.calculate_outputs().map_err(|e| e.0)?,
            _ => return Ok(()),
        }
        self.outputs_stale = false;
        Ok(())
    }

    /// Whether `v` may be set now (FMI 2.0 §4.2.4 for Co-Simulation).
    fn settable(&self, v: &Variable<M>) -> Result<(), String> {
        match (v.causality, self.state) {
            (Causality::Output | Causality::Local, _) => Err(format!(
                "{} is an {}; only inputs and parameters can be set",
                v.name,
                v.causality.as_str()
            )),
            (_, State::Instantiated | State::InitializationMode) => Ok(()),
            (Causality::Input, State::StepComplete) => Ok(()),
            (Causality::Parameter, State::StepComplete)
                if v.variability == Variability::Tunable =>
            {
                Ok(())
            }
            (Causality::Parameter, State::StepComplete) => Err(format!(
                "{} is a fixed parameter; it can only be set before fmi2ExitInitializationMode",
                v.name
            )),
            (_, state) => Err(format!(
                "{} cannot be set in state {}",
                v.name,
                state.name()
            )),
        }
    }

    /// Checks every value, then applies them all: a refused call changes nothing.
    /// (Two passes over the caller's arrays rather than a copy: this runs every step.)
    pub fn set<T>(
        &mut self,
        ty: ScalarType,
        vrs: &[u32],
        values: &[T],
        convert: impl Fn(&T) -> Result<Value<'_>, String>,
    ) -> Result<(), String> {
        for (vr, value) in vrs.iter().zip(values) {
            let v = self.variable(*vr, ty)?;
            self.settable(v)?;
            check_value(v, &convert(value)?).map_err(|why| format!("{} = {why}", v.name))?;
        }
        for (vr, value) in vrs.iter().zip(values) {
            let v = &self.variables[*vr as usize];
            match (&v.kind, convert(value)?) {
                (Kind::Real { field, .. }, Value::Real(x)) => *field(&mut self.model) = x,
                (Kind::Integer { field, .. }, Value::Integer(x))
                | (Kind::Enumeration { field, .. }, Value::Integer(x)) => {
                    *field(&mut self.model) = x
                }
                (Kind::Boolean { field }, Value::Boolean(x)) => *field(&mut self.model) = x,
                (Kind::String { field }, Value::String(x)) => {
                    *field(&mut self.model) = x.to_string()
                }
                _ => unreachable!("types were checked above"),
            }
        }
        self.outputs_stale = true;
        Ok(())
    }

    /// Reads one variable; the type was checked by [`Instance::variable`].
    pub fn real(&mut self, vr: u32) -> Result<f64, String> {
        match self.variable(vr, ScalarType::Real)?.kind {
            Kind::Real { field, .. } => Ok(*field(&mut self.model)),
            _ => unreachable!(),
        }
    }

    pub fn integer(&mut self, vr: u32) -> Result<i32, String> {
        match self.variable(vr, ScalarType::Integer)?.kind {
            Kind::Integer { field, .. } | Kind::Enumeration { field, .. } => {
                Ok(*field(&mut self.model))
            }
            _ => unreachable!(),
        }
    }

    pub fn boolean(&mut self, vr: u32) -> Result<bool, String> {
        match self.variable(vr, ScalarType::Boolean)?.kind {
            Kind::Boolean { field } => Ok(*field(&mut self.model)),
            _ => unreachable!(),
        }
    }

    pub fn string(&mut self, vr: u32) -> Result<String, String> {
        match self.variable(vr, ScalarType::String)?.kind {
            Kind::String { field } => Ok(field(&mut self.model).clone()),
            _ => unreachable!(),
        }
    }

    pub fn reset(&mut self) {
        self.model = self.defaults.clone();
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.outputs_stale = true;
    }
}

fn check_value<M>(v: &Variable<M>, value: &Value) -> Result<(), String> {
    match (&v.kind, value) {
        (Kind::Real { check, .. }, Value::Real(x)) => check.check(*x),
        (Kind::Integer { check, .. }, Value::Integer(x)) => check.check(f64::from(*x)),
        (Kind::Enumeration { ty, .. }, Value::Integer(x)) => match ty.item(*x) {
            Some(_) => Ok(()),
            None => {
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
        },
        _ => Ok(()),
    }
}
