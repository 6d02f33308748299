//! The variable table: one entry per FMI scalar variable.

use crate::units::Unit;

/// A variable's causality. quadfmu's models declare the first four; the others are
/// what an imported FMU may declare (FMI 2.0 `calculatedParameter`, `independent`; FMI
/// 3.0 `structuralParameter`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
    CalculatedParameter,
    StructuralParameter,
    Independent,
}

impl Causality {
    const ALL: [Causality; 7] = [
        Causality::Parameter,
        Causality::Input,
        Causality::Output,
        Causality::Local,
        Causality::CalculatedParameter,
        Causality::StructuralParameter,
        Causality::Independent,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::StructuralParameter => "structuralParameter",
            Causality::Independent => "independent",
        }
    }

    /// The causality an FMI attribute names.
    pub fn parse(text: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|c| c.as_str() == text)
            .ok_or_else(|| format!("causality \"{text}\" is none FMI defines"))
    }
}

impl std::fmt::Display for Causality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A variable's variability (`constant`: an imported FMU's; quadfmu declares none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
    Constant,
}

impl Variability {
    const ALL: [Variability; 5] = [
        Variability::Fixed,
        Variability::Tunable,
        Variability::Discrete,
        Variability::Continuous,
        Variability::Constant,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
            Variability::Constant => "constant",
        }
    }

    /// The variability an FMI attribute names.
    pub fn parse(text: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|v| v.as_str() == text)
            .ok_or_else(|| format!("variability \"{text}\" is none FMI defines"))
    }
}

impl std::fmt::Display for Variability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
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
    #[inline]
    pub fn check(self, value: f64) -> Result<(), String> {
        if self.accepts(value) {
            Ok(())
        } else {
            Err(self.why(value))
        }
    }

    /// Whether `value` passes (the hot path: no message is built).
    #[inline]
    pub fn accepts(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Check::Finite => true,
                Check::NonNegative => value >= 0.0,
                Check::Positive => value > 0.0,
                Check::Range(lo, hi) => (lo..=hi).contains(&value),
            }
    }

    #[cold]
    fn why(self, value: f64) -> String {
        if !value.is_finite() {
            return format!("{value} is not a finite number");
        }
        match self {
            Check::NonNegative => format!("{value} is negative; it must be >= 0"),
            Check::Positive => format!("{value} must be > 0"),
            Check::Range(lo, hi) => format!("{value} is outside [{lo}, {hi}]"),
            Check::Finite => format!("{value} is refused"),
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

impl ScalarType {
    pub fn as_str(self) -> &'static str {
        match self {
            ScalarType::Real => "Real",
            ScalarType::Integer => "Integer",
            ScalarType::Boolean => "Boolean",
            ScalarType::String => "String",
        }
    }
}

/// Where a variable's value lives inside the model `M`: an accessor that projects the
/// model to one of its fields. Write it with [`field!`](crate::field), as a plain path of
/// struct fields and array elements (`field!(out.position[0])`): the export layer then
/// reads and writes the value at its fixed place in `M` without calling the accessor.
/// An accessor made with [`Field::new`] may be anything (a method, a match) and is always
/// called.
pub struct Field<M, T> {
    pub access: fn(&mut M) -> &mut T,
    /// Made by `field!` from a path of struct fields and literal indices only: the place
    /// cannot move with an enum's variant or an `Option` (a path through either does not
    /// compile), so the export layer may use the place it finds.
    pub plain_path: bool,
}

impl<M, T> Field<M, T> {
    /// A field reached by `access`, called for every get and set.
    pub const fn new(access: fn(&mut M) -> &mut T) -> Self {
        Field {
            access,
            plain_path: false,
        }
    }

    /// What `field!` makes: `access` is a path of struct fields and literal indices.
    #[doc(hidden)]
    pub const fn plain_path(access: fn(&mut M) -> &mut T) -> Self {
        Field {
            access,
            plain_path: true,
        }
    }
}

impl<M, T> Clone for Field<M, T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M, T> Copy for Field<M, T> {}

/// `field!(path.to[0].value)`: the [`Field`] at that path inside the model. The path is
/// struct fields (`.name`) and literal array indices (`[0]`) only, checked as the macro
/// expands; anything else is a compile error (use [`Field::new`] for other accessors).
#[macro_export]
macro_rules! field {
    ($head:ident $($rest:tt)*) => {{
        $crate::__plain_path!($($rest)*);
        $crate::Field::plain_path(|m| &mut m.$head $($rest)*)
    }};
}

/// How many vehicle slots a component shared by the vehicles of a system has (a World, a
/// Swarm, a Downwash): FMI 2.0 fixes the variables in the modelDescription, so such a
/// model declares this many and a parameter `vehicles` says how many are in use.
///
/// 16 (a 4 × 4 formation): every slot costs tools that analyse the dependencies, which
/// grow with the slots squared (each vehicle's perception depends on every other's
/// position); OMSimulator took 150 s to load a World of 32 slots, 18 s one of 16.
pub const VEHICLE_SLOTS: usize = 16;

/// `vehicle_slots!(slot)`: the rows of every vehicle slot, `slot::<K>()` for K = 0 … 15
/// (a model's per-slot rows are a const-generic function, so that their field accessors
/// are plain functions, as the export layer needs).
#[macro_export]
macro_rules! vehicle_slots {
    ($slot:ident) => {{
        let slots: Vec<Vec<_>> = vec![
            $slot::<0>(),
            $slot::<1>(),
            $slot::<2>(),
            $slot::<3>(),
            $slot::<4>(),
            $slot::<5>(),
            $slot::<6>(),
            $slot::<7>(),
            $slot::<8>(),
            $slot::<9>(),
            $slot::<10>(),
            $slot::<11>(),
            $slot::<12>(),
            $slot::<13>(),
            $slot::<14>(),
            $slot::<15>(),
        ];
        assert_eq!(slots.len(), $crate::VEHICLE_SLOTS, "one slot per vehicle");
        slots
    }};
}

/// Accepts `.field` and `[literal]` segments only (`field!`'s check).
#[doc(hidden)]
#[macro_export]
macro_rules! __plain_path {
    () => {};
    (. $f:ident $($rest:tt)*) => { $crate::__plain_path!($($rest)*) };
    ([$i:literal] $($rest:tt)*) => { $crate::__plain_path!($($rest)*) };
}

/// The type of a variable and where its value lives inside the model `M`.
///
/// One accessor serves reading, writing and taking start values (from a freshly
/// constructed model), so a value lives in exactly one field.
pub enum Kind<M> {
    Real {
        unit: Option<Unit>,
        /// The unit tools show by default (declared under the unit's definition).
        display_unit: Option<&'static str>,
        check: Check,
        field: Field<M, f64>,
    },
    Integer {
        check: Check,
        field: Field<M, i32>,
    },
    Boolean {
        field: Field<M, bool>,
    },
    String {
        field: Field<M, String>,
    },
    Enumeration {
        ty: &'static Enumeration,
        field: Field<M, i32>,
    },
}

pub struct Variable<M> {
    pub name: String,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind<M>,
    /// Outputs: the inputs this output depends on directly, by name (FMI 2.0
    /// `<Outputs>` dependencies). Empty: no direct feed-through.
    pub depends_on: &'static [&'static str],
    /// Outputs: the further knowns (parameters) it depends on in Initialization Mode,
    /// beyond `depends_on` (FMI 2.0 `<InitialUnknowns>` dependencies).
    pub initially_depends_on: &'static [&'static str],
    /// A continuous state or a state derivative (Model Exchange), or neither.
    pub role: Role,
}

/// What a local Real is to Model Exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Plain,
    /// A continuous state: the layer reads and writes it for `fmi2Get/SetContinuousStates`.
    State,
    /// The derivative of the state named here.
    Derivative(&'static str),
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
            depends_on: &[],
            initially_depends_on: &[],
            role: Role::Plain,
        }
    }

    /// A continuous state (Model Exchange), computed at initialization from the
    /// parameters.
    pub fn state(
        name: impl Into<String>,
        unit: Unit,
        description: &'static str,
        field: Field<M, f64>,
    ) -> Self {
        Self::continuous_local(name, unit, description, field, Role::State)
    }

    /// The time derivative of the state `of` (Model Exchange).
    pub fn derivative(
        name: impl Into<String>,
        unit: Unit,
        of: &'static str,
        description: &'static str,
        field: Field<M, f64>,
    ) -> Self {
        Self::continuous_local(name, unit, description, field, Role::Derivative(of))
    }

    /// A continuous local Real with a Model Exchange role.
    fn continuous_local(
        name: impl Into<String>,
        unit: Unit,
        description: &'static str,
        field: Field<M, f64>,
        role: Role,
    ) -> Self {
        let kind = Self::real(Some(unit), Check::Finite, field);
        let mut v = Self::new(
            name,
            Causality::Local,
            Variability::Continuous,
            description,
            kind,
        );
        v.role = role;
        v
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

    fn real(unit: Option<Unit>, check: Check, field: Field<M, f64>) -> Kind<M> {
        Kind::Real {
            unit,
            display_unit: unit.and_then(|u| u.displays.first()).map(|d| d.name),
            check,
            field,
        }
    }

    /// A continuous Real input; its start value is the model's default.
    pub fn input(
        name: impl Into<String>,
        unit: Unit,
        description: &'static str,
        field: Field<M, f64>,
    ) -> Self {
        let kind = Self::real(Some(unit), Check::Finite, field);
        Self::new(
            name,
            Causality::Input,
            Variability::Continuous,
            description,
            kind,
        )
    }

    /// A continuous Real output, calculated by the model.
    pub fn output(
        name: impl Into<String>,
        unit: Unit,
        description: &'static str,
        field: Field<M, f64>,
    ) -> Self {
        let kind = Self::real(Some(unit), Check::Finite, field);
        Self::new(
            name,
            Causality::Output,
            Variability::Continuous,
            description,
            kind,
        )
    }

    /// A discrete Integer input.
    pub fn integer_input(
        name: impl Into<String>,
        description: &'static str,
        field: Field<M, i32>,
    ) -> Self {
        Self::discrete_integer(name, Causality::Input, description, field)
    }

    /// A discrete Integer output (a count, say), calculated by the model.
    pub fn integer_output(
        name: impl Into<String>,
        description: &'static str,
        field: Field<M, i32>,
    ) -> Self {
        Self::discrete_integer(name, Causality::Output, description, field)
    }

    /// A discrete Boolean input (a switch).
    pub fn boolean_input(
        name: impl Into<String>,
        description: &'static str,
        field: Field<M, bool>,
    ) -> Self {
        Self::discrete_boolean(name, Causality::Input, description, field)
    }

    /// A discrete Boolean output (a flag), calculated by the model.
    pub fn boolean_output(
        name: impl Into<String>,
        description: &'static str,
        field: Field<M, bool>,
    ) -> Self {
        Self::discrete_boolean(name, Causality::Output, description, field)
    }

    fn discrete_boolean(
        name: impl Into<String>,
        causality: Causality,
        description: &'static str,
        field: Field<M, bool>,
    ) -> Self {
        let kind = Kind::Boolean { field };
        Self::new(name, causality, Variability::Discrete, description, kind)
    }

    fn discrete_integer(
        name: impl Into<String>,
        causality: Causality,
        description: &'static str,
        field: Field<M, i32>,
    ) -> Self {
        let kind = Kind::Integer {
            check: Check::Finite,
            field,
        };
        Self::new(name, causality, Variability::Discrete, description, kind)
    }

    /// A fixed Real parameter (set before initialization only).
    pub fn parameter(
        name: impl Into<String>,
        unit: Option<Unit>,
        check: Check,
        description: &'static str,
        field: Field<M, f64>,
    ) -> Self {
        Self::fixed_parameter(name, description, Self::real(unit, check, field))
    }

    pub fn integer_parameter(
        name: impl Into<String>,
        check: Check,
        description: &'static str,
        field: Field<M, i32>,
    ) -> Self {
        let kind = Kind::Integer { check, field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn boolean_parameter(
        name: impl Into<String>,
        description: &'static str,
        field: Field<M, bool>,
    ) -> Self {
        let kind = Kind::Boolean { field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn string_parameter(
        name: impl Into<String>,
        description: &'static str,
        field: Field<M, String>,
    ) -> Self {
        let kind = Kind::String { field };
        Self::fixed_parameter(name, description, kind)
    }

    pub fn enumeration_parameter(
        name: impl Into<String>,
        ty: &'static Enumeration,
        description: &'static str,
        field: Field<M, i32>,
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

    /// An output that depends directly on these inputs (names).
    pub fn depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.depends_on = inputs;
        self
    }

    /// An output that, in Initialization Mode, also depends on these parameters (names).
    pub fn initially_depends_on(mut self, knowns: &'static [&'static str]) -> Self {
        self.initially_depends_on = knowns;
        self
    }

    /// Declares the range the values stay in (`min`/`max`; for parameters and inputs the
    /// values set are checked against it).
    pub fn within(mut self, range: Check) -> Self {
        match &mut self.kind {
            Kind::Real { check, .. } | Kind::Integer { check, .. } => *check = range,
            _ => panic!(
                "{}: only Real and Integer variables have a range",
                self.name
            ),
        }
        self
    }

    /// Shows in `display_unit` by default (one of its unit's display units).
    pub fn display_unit(mut self, name: &'static str) -> Self {
        if let Kind::Real { display_unit, .. } = &mut self.kind {
            *display_unit = Some(name);
        }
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
            Causality::Parameter | Causality::StructuralParameter => Some("exact"),
            Causality::Input | Causality::Independent => None,
            Causality::Output | Causality::Local | Causality::CalculatedParameter => {
                Some("calculated")
            }
        }
    }

    /// Whether the variable carries a start value in the modelDescription.
    pub fn has_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }

    /// The value of this variable in `model`, formatted as the modelDescription writes it.
    pub fn value_text(&self, model: &mut M) -> String {
        match &self.kind {
            Kind::Real { field, .. } => format_real(*(field.access)(model)),
            Kind::Integer { field, .. } | Kind::Enumeration { field, .. } => {
                (field.access)(model).to_string()
            }
            Kind::Boolean { field } => (field.access)(model).to_string(),
            Kind::String { field } => (field.access)(model).clone(),
        }
    }
}

/// The dependencies of a table, resolved to 0-based positions, and checked: outputs may
/// depend on inputs only, and in Initialization Mode also on parameters.
pub struct Dependencies {
    /// For each output (in table order): its position and the inputs it depends on.
    pub outputs: Vec<(usize, Vec<usize>)>,
    /// For each output: its position and every known it depends on in Initialization Mode.
    pub initial: Vec<(usize, Vec<usize>)>,
}

impl Dependencies {
    pub fn of<M>(variables: &[Variable<M>]) -> Result<Self, String> {
        let position = |owner: &str, name: &str, allowed: &[Causality]| -> Result<usize, String> {
            let i = variables
                .iter()
                .position(|v| v.name == name)
                .ok_or_else(|| format!("{owner} depends on {name}, which is not a variable"))?;
            if !allowed.contains(&variables[i].causality) {
                return Err(format!(
                    "{owner} depends on {name}, a {}; only {} can be",
                    variables[i].causality.as_str(),
                    allowed
                        .iter()
                        .map(|c| c.as_str())
                        .collect::<Vec<_>>()
                        .join(" or ")
                ));
            }
            Ok(i)
        };
        let mut deps = Dependencies {
            outputs: Vec::new(),
            initial: Vec::new(),
        };
        for (i, v) in variables.iter().enumerate() {
            if v.causality != Causality::Output {
                if !v.depends_on.is_empty() || !v.initially_depends_on.is_empty() {
                    return Err(format!(
                        "{} is not an output but declares dependencies",
                        v.name
                    ));
                }
                continue;
            }
            let mut direct = v
                .depends_on
                .iter()
                .map(|n| position(&v.name, n, &[Causality::Input]))
                .collect::<Result<Vec<_>, _>>()?;
            let mut initial = direct.clone();
            for n in v.initially_depends_on {
                initial.push(position(
                    &v.name,
                    n,
                    &[Causality::Input, Causality::Parameter],
                )?);
            }
            for list in [&mut direct, &mut initial] {
                list.sort_unstable();
                let before = list.len();
                list.dedup();
                if list.len() != before {
                    return Err(format!("{} lists a dependency twice", v.name));
                }
            }
            deps.outputs.push((i, direct));
            deps.initial.push((i, initial));
        }
        Ok(deps)
    }
}

/// Shortest text that parses back to the same `f64`.
pub fn format_real(v: f64) -> String {
    format!("{v:?}")
}
