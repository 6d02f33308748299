//! The variable table: one entry per FMI scalar variable.

use crate::units::Unit;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// What values a numeric variable accepts. Non-finite reals are always refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    Finite,
    NonNegative,
    Positive,
    /// Inclusive range.
    Range(f64, f64),
}

impl Check {
    /// `Err` says, in words, why `value` is refused.
    pub fn check(self, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!("{value} is not a finite number"));
        }
        match self {
            Check::Finite => Ok(()),
            Check::NonNegative if value >= 0.0 => Ok(()),
            Check::NonNegative => Err(format!("{value} is negative; it must be >= 0")),
            Check::Positive if value > 0.0 => Ok(()),
            Check::Positive => Err(format!("{value} must be > 0")),
            Check::Range(lo, hi) if (lo..=hi).contains(&value) => Ok(()),
            Check::Range(lo, hi) => Err(format!("{value} is outside [{lo}, {hi}]")),
        }
    }

    /// The inclusive `min`/`max` attributes this check implies.
    pub fn bounds(self) -> (Option<f64>, Option<f64>) {
        match self {
            Check::Finite => (None, None),
            Check::NonNegative | Check::Positive => (Some(0.0), None),
            Check::Range(lo, hi) => (Some(lo), Some(hi)),
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub struct EnumItem {
    pub name: &'static str,
    pub value: i32,
    pub description: &'static str,
}

/// An enumeration type, declared once under `<TypeDefinitions>`.
#[derive(Debug)]
pub struct Enumeration {
    pub name: &'static str,
    pub items: &'static [EnumItem],
}

impl Enumeration {
    pub fn item(&self, value: i32) -> Option<&EnumItem> {
        self.items.iter().find(|i| i.value == value)
    }
}

/// The FMI base type of a variable, which selects the get/set function family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalarType {
    Real,
    Integer,
    Boolean,
    String,
}

/// The type of a variable and how to reach its value inside the model `M`.
///
/// One accessor serves reading, writing and taking start values (from a freshly
/// constructed model), so a value lives in exactly one field.
pub enum Kind<M> {
    Real {
        unit: Option<Unit>,
        check: Check,
        field: fn(&mut M) -> &mut f64,
    },
    Integer {
        check: Check,
        field: fn(&mut M) -> &mut i32,
    },
    Boolean {
        field: fn(&mut M) -> &mut bool,
    },
    String {
        field: fn(&mut M) -> &mut String,
    },
    Enumeration {
        ty: &'static Enumeration,
        field: fn(&mut M) -> &mut i32,
    },
}

pub struct Variable<M> {
    pub name: String,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind<M>,
    /// For outputs: whether the output depends on this step's inputs (direct feed-through).
    pub feedthrough: bool,
}

impl<M> Variable<M> {
    fn new(
        name: impl Into<String>,
        causality: Causality,
        variability: Variability,
        description: &'static str,
        kind: Kind<M>,
    ) -> Self {
        Variable {
            name: name.into(),
            description,
            causality,
            variability,
            kind,
            feedthrough: false,
        }
    }

    fn fixed_parameter(name: impl Into<String>, description: &'static str, kind: Kind<M>) -> Self {
        Self::new(
            name,
            Causality::Parameter,
            Variability::Fixed,
            description,
            kind,
        )
    }

    fn continuous_real(
        name: impl Into<String>,
        causality: Causality,
        unit: Unit,
        description: &'static str,
        field: fn(&mut M) -> &mut f64,
    ) -> Self {
        let kind = Kind::Real {
            unit: Some(unit),
            check: Check::Finite,
            field,
        };
        Self::new(name, causality, Variability::Continuous, description, kind)
    }

    /// A continuous Real input; its start value is the model's default.
    pub fn input(
        name: impl Into<String>,
        unit: Unit,
        description: &'static str,
        field: fn(&mut M) -> &mut f64,
    ) -> Self {
        Self::continuous_real(name, Causality::Input, unit, description, field)
    }

    /// A continuous Real output, calculated by the model.
    pub fn output(
        name: impl Into<String>,
        unit: Unit,
        description: &'static str,
        field: fn(&mut M) -> &mut f64,
    ) -> Self {
        Self::continuous_real(name, Causality::Output, unit, description, field)
    }

    /// A fixed Real parameter (set before initialization only).
    pub fn parameter(
        name: impl Into<String>,
        unit: Option<Unit>,
        check: Check,
        description: &'static str,
        field: fn(&mut M) -> &mut f64,
    ) -> Self {
        let kind = Kind::Real { unit, check, field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn integer_parameter(
        name: impl Into<String>,
        check: Check,
        description: &'static str,
        field: fn(&mut M) -> &mut i32,
    ) -> Self {
        let kind = Kind::Integer { check, field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn boolean_parameter(
        name: impl Into<String>,
        description: &'static str,
        field: fn(&mut M) -> &mut bool,
    ) -> Self {
        let kind = Kind::Boolean { field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn string_parameter(
        name: impl Into<String>,
        description: &'static str,
        field: fn(&mut M) -> &mut String,
    ) -> Self {
        let kind = Kind::String { field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn enumeration_parameter(
        name: impl Into<String>,
        ty: &'static Enumeration,
        description: &'static str,
        field: fn(&mut M) -> &mut i32,
    ) -> Self {
        let kind = Kind::Enumeration { ty, field };
        Self::fixed_parameter(name, description, kind)
    }

    /// A parameter that may also change between communication steps.
    pub fn tunable(mut self) -> Self {
        assert_eq!(
            self.causality,
            Causality::Parameter,
            "{}: only parameters are tunable",
            self.name
        );
        self.variability = Variability::Tunable;
        self
    }

    /// Changes only at communication points (a sampled controller's outputs).
    pub fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    /// An output that depends on the inputs of the same step.
    pub fn feedthrough(mut self) -> Self {
        self.feedthrough = true;
        self
    }

    pub fn scalar_type(&self) -> ScalarType {
        match self.kind {
            Kind::Real { .. } => ScalarType::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => ScalarType::Integer,
            Kind::Boolean { .. } => ScalarType::Boolean,
            Kind::String { .. } => ScalarType::String,
        }
    }

    /// FMI 2.0 `initial`: parameters are exact, computed variables calculated, inputs none.
    pub fn initial(&self) -> Option<&'static str> {
        match self.causality {
            Causality::Parameter => Some("exact"),
            Causality::Input => None,
            Causality::Output | Causality::Local => Some("calculated"),
        }
    }

    /// Whether the variable carries a start value in the modelDescription.
    pub fn has_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }

    /// The value of this variable in `model`, formatted as the modelDescription writes it.
    pub fn value_text(&self, model: &mut M) -> String {
        match &self.kind {
            Kind::Real { field, .. } => format_real(*field(model)),
            Kind::Integer { field, .. } | Kind::Enumeration { field, .. } => {
                field(model).to_string()
            }
            Kind::Boolean { field } => field(model).to_string(),
            Kind::String { field } => field(model).clone(),
        }
    }
}

/// Shortest text that parses back to the same `f64`.
pub fn format_real(v: f64) -> String {
    format!("{v:?}")
}
