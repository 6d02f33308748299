//! Reading any FMI 2.0 or FMI 3.0 modelDescription.xml: the one reader the master, the
//! packaging tool, the viewer and CAD import share (feature `read`). An FMI 3.0
//! description is read into the same shape: Float32/Float64 as Real, the integer types
//! as Integer (each variable keeps its exact type as its [`Primitive`]), positions and
//! dependencies resolved from value references, the instantiationToken as the GUID.
//!
//! FMI 3.0 arrays are read as their elements: a variable with `<Dimension>`s becomes one
//! [`ScalarVariable`] per element, named `name[i]` or `name[i,j]` (1-based, row-major:
//! the order the standard serializes an array in), each with the array's value
//! reference, its place in the array ([`Element`]) and its own start value. A dimension
//! is its `start` or the start of the structural parameter its `valueReference` names.
//! The ModelStructure, derivatives and event indicators follow the elements.
//!
//! It keeps what tools act on: the Co-Simulation capabilities, the variables with their
//! types, start values, units and enumeration items, the unit definitions, the default
//! experiment, and the ModelStructure, where an absent `dependencies` attribute ("depends
//! on all knowns") is told apart from an empty one ("depends on none"). FMI 1.0 is
//! refused with the reason (its description differs in kind, not in detail).

use std::io::Read;
use std::path::Path;

use crate::{Causality, Variability};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
    /// FMI 3.0 `Binary`: bytes.
    Binary,
    /// FMI 3.0 `Clock`.
    Clock,
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl VarType {
    const ALL: [VarType; 7] = [
        VarType::Real,
        VarType::Integer,
        VarType::Boolean,
        VarType::String,
        VarType::Enumeration,
        VarType::Binary,
        VarType::Clock,
    ];

    /// The type `name` names ("Real", …, as [`VarType::name`] writes it).
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
            VarType::Binary => "Binary",
            VarType::Clock => "Clock",
        }
    }
}

/// The type a variable's getter and setter take: FMI 3.0's own; an FMI 2.0 Real is
/// `Float64`, its Integer and Enumeration `Int32` (FMI 3.0 enumerations are `Int64`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Clock,
}

impl Primitive {
    /// The FMI 3.0 element name (`fmi3Get<name>`).
    pub fn name(self) -> &'static str {
        match self {
            Primitive::Float32 => "Float32",
            Primitive::Float64 => "Float64",
            Primitive::Int8 => "Int8",
            Primitive::UInt8 => "UInt8",
            Primitive::Int16 => "Int16",
            Primitive::UInt16 => "UInt16",
            Primitive::Int32 => "Int32",
            Primitive::UInt32 => "UInt32",
            Primitive::Int64 => "Int64",
            Primitive::UInt64 => "UInt64",
            Primitive::Boolean => "Boolean",
            Primitive::String => "String",
            Primitive::Binary => "Binary",
            Primitive::Clock => "Clock",
        }
    }

    /// The values an integer type holds, `None` for the others.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        Some(match self {
            Primitive::Int8 => (i8::MIN.into(), i8::MAX.into()),
            Primitive::UInt8 => (0, u8::MAX.into()),
            Primitive::Int16 => (i16::MIN.into(), i16::MAX.into()),
            Primitive::UInt16 => (0, u16::MAX.into()),
            Primitive::Int32 => (i32::MIN.into(), i32::MAX.into()),
            Primitive::UInt32 => (0, u32::MAX.into()),
            Primitive::Int64 => (i64::MIN.into(), i64::MAX.into()),
            Primitive::UInt64 => (0, u64::MAX.into()),
            _ => return None,
        })
    }

    fn of_fmi3(tag: &str) -> Option<(Primitive, VarType)> {
        Some(match tag {
            "Float32" => (Primitive::Float32, VarType::Real),
            "Float64" => (Primitive::Float64, VarType::Real),
            "Int8" => (Primitive::Int8, VarType::Integer),
            "UInt8" => (Primitive::UInt8, VarType::Integer),
            "Int16" => (Primitive::Int16, VarType::Integer),
            "UInt16" => (Primitive::UInt16, VarType::Integer),
            "Int32" => (Primitive::Int32, VarType::Integer),
            "UInt32" => (Primitive::UInt32, VarType::Integer),
            "Int64" => (Primitive::Int64, VarType::Integer),
            "UInt64" => (Primitive::UInt64, VarType::Integer),
            "Boolean" => (Primitive::Boolean, VarType::Boolean),
            "String" => (Primitive::String, VarType::String),
            "Binary" => (Primitive::Binary, VarType::Binary),
            "Enumeration" => (Primitive::Int64, VarType::Enumeration),
            "Clock" => (Primitive::Clock, VarType::Clock),
            _ => return None,
        })
    }
}

/// An element of an FMI 3.0 array variable: its 0-based row-major position among the
/// array's `count` elements, and the array's shape.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Element {
    pub index: usize,
    pub count: usize,
    pub shape: Vec<usize>,
    /// The array's own name (without the index).
    pub array: String,
}

#[derive(Debug, Clone)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub ty: VarType,
    /// The exact type its getter and setter take.
    pub primitive: Primitive,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Option<String>,
    pub unit: Option<String>,
    /// Enumeration items (name, value) of its declared type.
    pub items: Vec<(String, i64)>,
    /// A state derivative: the position (0-based) of the state it is the derivative of.
    pub derivative: Option<usize>,
    /// An element of an array variable (FMI 3.0): where in the array.
    pub element: Option<Element>,
    /// The value references of the clocks it belongs to (FMI 3.0 `clocks`): a clocked
    /// variable.
    pub clocks: Vec<u32>,
    /// Its `description` attribute (what a user searching for a name reads).
    pub description: Option<String>,
}

/// A unit of `<UnitDefinitions>`: SI base-unit exponents, and `factor`, `offset` such that
/// a value in this unit is `factor·v + offset` in the base units.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitDefinition {
    pub name: String,
    /// kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

impl UnitDefinition {
    /// A `Unit` element with its optional `BaseUnit` (FMI 2.0, and SSP 1.0's `ssc:Unit`,
    /// which has the same attributes): elements are matched by their local names.
    pub fn from_node(unit: roxmltree::Node) -> UnitDefinition {
        let mut def = UnitDefinition {
            name: unit.attribute("name").unwrap_or_default().to_string(),
            exponents: [0; 8],
            factor: 1.0,
            offset: 0.0,
        };
        if let Some(b) = unit
            .children()
            .find(|c| c.is_element() && c.tag_name().name() == "BaseUnit")
        {
            for (i, s) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
                .iter()
                .enumerate()
            {
                def.exponents[i] = b.attribute(*s).and_then(|v| v.parse().ok()).unwrap_or(0);
            }
            def.factor = b
                .attribute("factor")
                .and_then(|v| v.parse().ok())
                .unwrap_or(1.0);
            def.offset = b
                .attribute("offset")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.0);
        }
        def
    }
}

/// One `<Unknown>` of the ModelStructure: a 0-based variable position and its
/// dependencies (0-based), `None` when the attribute is absent (depends on all knowns).
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
}

#[derive(Debug, Clone, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub can_handle_variable_communication_step_size: bool,
    pub can_get_and_set_fmu_state: bool,
}

/// The `<DefaultExperiment>`: each attribute when given.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Experiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub tolerance: Option<f64>,
    pub step: Option<f64>,
}

#[derive(Debug, Clone, Default)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub co_simulation: Option<CoSimulation>,
    /// The `<ModelExchange>` element's modelIdentifier, when the FMU is Model Exchange too.
    pub model_exchange: Option<String>,
    /// Its `providesDirectionalDerivative` (FMI 3.0: `providesDirectionalDerivatives`).
    pub model_exchange_directional_derivatives: bool,
    /// The `<ScheduledExecution>` element's modelIdentifier (FMI 3.0).
    pub scheduled_execution: Option<String>,
    pub event_indicators: usize,
    /// Every variable; an FMI 3.0 array as its elements.
    pub variables: Vec<ScalarVariable>,
    pub units: Vec<UnitDefinition>,
    pub outputs: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
    pub default_experiment: Option<Experiment>,
}

fn boolean(v: Option<&str>) -> bool {
    matches!(v, Some("true") | Some("1"))
}

fn indices(text: Option<&str>, what: &str, count: usize) -> Result<Option<Vec<usize>>, String> {
    let Some(text) = text else { return Ok(None) };
    text.split_whitespace()
        .map(|d| match d.parse::<usize>() {
            Ok(i) if (1..=count).contains(&i) => Ok(i - 1),
            _ => Err(format!("{what}: \"{d}\" is not the index of a variable")),
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(tag))
}

fn attr(n: roxmltree::Node, a: &str) -> String {
    n.attribute(a).unwrap_or_default().to_string()
}

/// The `<CoSimulation>`, `<ModelExchange>`, `<UnitDefinitions>` and `<DefaultExperiment>`
/// elements into `md`; the versions spell two attributes differently (`fmu_state`,
/// `directional`).
fn interfaces(
    root: roxmltree::Node,
    md: &mut ModelDescription,
    fmu_state: &str,
    directional: &str,
) -> Result<(), String> {
    if let Some(cs) = child(root, "CoSimulation") {
        md.co_simulation = Some(CoSimulation {
            model_identifier: attr(cs, "modelIdentifier"),
            can_handle_variable_communication_step_size: boolean(
                cs.attribute("canHandleVariableCommunicationStepSize"),
            ),
            can_get_and_set_fmu_state: boolean(cs.attribute(fmu_state)),
        });
    }
    let me = child(root, "ModelExchange");
    md.model_exchange = me.map(|me| attr(me, "modelIdentifier"));
    md.model_exchange_directional_derivatives =
        me.is_some_and(|me| boolean(me.attribute(directional)));
    md.scheduled_execution = child(root, "ScheduledExecution").map(|s| attr(s, "modelIdentifier"));
    if let Some(units) = child(root, "UnitDefinitions") {
        md.units = units
            .children()
            .filter(|c| c.has_tag_name("Unit"))
            .map(UnitDefinition::from_node)
            .collect();
    }
    if let Some(e) = child(root, "DefaultExperiment") {
        let number = |a: &str| -> Result<Option<f64>, String> {
            e.attribute(a)
                .map(|v| {
                    v.trim().parse().map_err(|_| {
                        format!(
                            "modelDescription.xml: DefaultExperiment {a}=\"{v}\" is not a number"
                        )
                    })
                })
                .transpose()
        };
        md.default_experiment = Some(Experiment {
            start: number("startTime")?,
            stop: number("stopTime")?,
            tolerance: number("tolerance")?,
            step: number("stepSize")?,
        });
    }
    Ok(())
}

/// The (name, value) items of an enumeration type.
fn items(e: roxmltree::Node) -> Vec<(String, i64)> {
    e.children()
        .filter(|i| i.has_tag_name("Item"))
        .filter_map(|i| {
            Some((
                i.attribute("name")?.to_string(),
                i.attribute("value")?.parse().ok()?,
            ))
        })
        .collect()
}

/// The declared types a variable may name: enumerations' items and Reals' units.
#[derive(Default)]
struct Types<'a> {
    enums: Vec<(&'a str, Vec<(String, i64)>)>,
    units: Vec<(&'a str, &'a str)>,
}

impl Types<'_> {
    /// A variable's enumeration items and unit, its own or its declared type's.
    fn resolve(
        &self,
        ty: VarType,
        declared: Option<&str>,
        unit: Option<&str>,
    ) -> (Vec<(String, i64)>, Option<String>) {
        let items = match (ty, declared) {
            (VarType::Enumeration, Some(d)) => self
                .enums
                .iter()
                .find(|(n, _)| *n == d)
                .map(|(_, i)| i.clone())
                .unwrap_or_default(),
            _ => Vec::new(),
        };
        let unit = unit
            .or_else(|| {
                declared
                    .and_then(|d| self.units.iter().find(|(n, _)| *n == d))
                    .map(|(_, u)| *u)
            })
            .map(str::to_string);
        (items, unit)
    }
}

/// A variable with what FMI 2.0 and 3.0 declare alike (causality, variability and the
/// description, with the standards' defaults); its type's attributes left empty.
fn declared(
    v: roxmltree::Node,
    name: String,
    value_reference: u32,
    (ty, primitive): (VarType, Primitive),
) -> Result<ScalarVariable, String> {
    let at = |e: String| format!("modelDescription.xml: variable {name}: {e}");
    let causality = Causality::parse(v.attribute("causality").unwrap_or("local")).map_err(at)?;
    let variability = match v.attribute("variability") {
        Some(text) => Variability::parse(text).map_err(at)?,
        None => default_variability(ty),
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        ty,
        primitive,
        causality,
        variability,
        start: None,
        unit: None,
        items: Vec::new(),
        derivative: None,
        element: None,
        clocks: Vec::new(),
        description: v.attribute("description").map(str::to_string),
    })
}

fn value_reference(v: roxmltree::Node, name: &str) -> Result<u32, String> {
    v.attribute("valueReference")
        .and_then(|r| r.parse().ok())
        .ok_or_else(|| format!("modelDescription.xml: variable {name} has no valueReference"))
}

/// FMI's default variability: continuous for reals, discrete for the rest.
fn default_variability(ty: VarType) -> Variability {
    if ty == VarType::Real {
        Variability::Continuous
    } else {
        Variability::Discrete
    }
}

/// An FMI 3.0 variable as written, before its array (if it is one) is split.
struct Declared {
    var: ScalarVariable,
    /// Its `<Dimension>`s: a fixed size or a structural parameter's value reference.
    dimensions: Vec<Result<u64, u32>>,
    /// The start values as written: the `start` attribute's items, or one per `<Start>`.
    starts: Vec<String>,
    derivative_vr: Option<u32>,
}

/// Reads one FMI 3.0 variable element.
fn declared3(v: roxmltree::Node, types: &Types) -> Result<Declared, String> {
    let name = attr(v, "name");
    let tag = v.tag_name().name();
    let (primitive, ty) = Primitive::of_fmi3(tag).ok_or_else(|| {
        format!(
            "modelDescription.xml: variable {name} is of type {tag}, which FMI 3.0 does not define"
        )
    })?;
    let value_reference = value_reference(v, &name)?;
    let (items, unit) = types.resolve(ty, v.attribute("declaredType"), v.attribute("unit"));
    // Strings and binaries give their start values as <Start value="…"/> children, one
    // per element; the other types in one `start` attribute, whitespace separated.
    let starts: Vec<String> = match ty {
        VarType::String | VarType::Binary => v
            .children()
            .filter(|c| c.has_tag_name("Start"))
            .map(|s| attr(s, "value"))
            .collect(),
        _ => v
            .attribute("start")
            .map(|s| s.split_whitespace().map(str::to_string).collect())
            .unwrap_or_default(),
    };
    let mut dimensions = Vec::new();
    for d in v.children().filter(|c| c.has_tag_name("Dimension")) {
        let fixed = d.attribute("start").map(|s| s.trim().parse::<u64>());
        let reference = d
            .attribute("valueReference")
            .map(|s| s.trim().parse::<u32>());
        dimensions.push(match (fixed, reference) {
            (Some(Ok(n)), None) => Ok(n),
            (None, Some(Ok(vr))) => Err(vr),
            _ => {
                return Err(format!(
                    "modelDescription.xml: variable {name}: a <Dimension> needs either a start \
                     (a whole number) or the valueReference of a structural parameter"
                ));
            }
        });
    }
    let clocks = match v.attribute("clocks") {
        None => Vec::new(),
        Some(text) => text
            .split_whitespace()
            .map(|c| {
                c.parse().map_err(|_| {
                    format!("modelDescription.xml: variable {name}: clocks=\"{text}\"")
                })
            })
            .collect::<Result<_, _>>()?,
    };
    let derivative_vr = v
        .attribute("derivative")
        .and_then(|d| d.parse::<u32>().ok());
    let start = match (ty, dimensions.is_empty()) {
        (VarType::String | VarType::Binary, true) => starts.first().cloned(),
        _ => v.attribute("start").map(str::to_string),
    };
    Ok(Declared {
        var: ScalarVariable {
            start,
            unit,
            items,
            clocks,
            ..declared(v, name, value_reference, (ty, primitive))?
        },
        dimensions,
        starts,
        derivative_vr,
    })
}

/// `name[i,j]` for the 0-based row-major `index` into `shape` (1-based indices).
pub fn element_name(name: &str, shape: &[usize], index: usize) -> String {
    let mut rest = index;
    let mut at = vec![0; shape.len()];
    for (k, n) in shape.iter().enumerate().rev() {
        at[k] = rest % n + 1;
        rest /= n;
    }
    let at: Vec<String> = at.iter().map(usize::to_string).collect();
    format!("{name}[{}]", at.join(","))
}

/// The shape of a declared array: each dimension its size, a structural parameter's
/// start value where it names one.
fn shape(d: &Declared, all: &[Declared]) -> Result<Vec<usize>, String> {
    let name = &d.var.name;
    d.dimensions
        .iter()
        .map(|dim| match dim {
            Ok(n) => usize::try_from(*n).map_err(|_| format!("{name}: dimension {n} is too large")),
            Err(vr) => {
                let p = all
                    .iter()
                    .find(|p| p.var.value_reference == *vr && p.dimensions.is_empty())
                    .ok_or_else(|| {
                        format!(
                            "modelDescription.xml: variable {name}: its <Dimension> names value \
                             reference {vr}, which is no scalar variable"
                        )
                    })?;
                let size = (p.var.primitive == Primitive::UInt64
                    && (p.var.causality == Causality::StructuralParameter
                        || p.var.variability == Variability::Constant))
                    .then(|| p.var.start.as_deref()?.trim().parse::<usize>().ok())
                    .flatten();
                size.ok_or_else(|| {
                    format!(
                        "modelDescription.xml: variable {name}: its <Dimension> names {}, which is \
                         not a UInt64 structural parameter (or constant) with a start value",
                        p.var.name
                    )
                })
            }
        })
        .collect()
}

/// An FMI 3.0 description (its root element) into `md`.
fn parse3(root: roxmltree::Node, mut md: ModelDescription) -> Result<ModelDescription, String> {
    md.guid = attr(root, "instantiationToken");
    interfaces(
        root,
        &mut md,
        "canGetAndSetFMUState",
        "providesDirectionalDerivatives",
    )?;
    let mut types = Types::default();
    if let Some(defs) = child(root, "TypeDefinitions") {
        for t in defs.children().filter(|c| c.is_element()) {
            let name = t.attribute("name").unwrap_or_default();
            if t.has_tag_name("EnumerationType") {
                types.enums.push((name, items(t)));
            } else if let Some(unit) = t.attribute("unit") {
                types.units.push((name, unit));
            }
        }
    }
    let list = child(root, "ModelVariables").ok_or("modelDescription.xml: no ModelVariables")?;
    let declared = list
        .children()
        .filter(|n| n.is_element())
        .map(|v| declared3(v, &types))
        .collect::<Result<Vec<_>, _>>()?;
    // Each declared variable's positions among the elements.
    let mut positions: std::collections::HashMap<u32, std::ops::Range<usize>> =
        std::collections::HashMap::new();
    for d in &declared {
        let at = md.variables.len();
        if d.dimensions.is_empty() {
            md.variables.push(d.var.clone());
        } else {
            let shape = shape(d, &declared)?;
            let count: usize = shape.iter().product();
            let name = &d.var.name;
            if !d.starts.is_empty() && d.starts.len() != count {
                return Err(format!(
                    "modelDescription.xml: variable {name} has {count} elements but {} start values",
                    d.starts.len()
                ));
            }
            for index in 0..count {
                let mut e = d.var.clone();
                e.name = element_name(name, &shape, index);
                e.start = d.starts.get(index).cloned();
                e.element = Some(Element {
                    index,
                    count,
                    shape: shape.clone(),
                    array: name.clone(),
                });
                md.variables.push(e);
            }
        }
        if positions
            .insert(d.var.value_reference, at..md.variables.len())
            .is_some()
        {
            return Err(format!(
                "modelDescription.xml: value reference {} names two variables",
                d.var.value_reference
            ));
        }
    }
    let at = |vr: &str, what: &str| -> Result<std::ops::Range<usize>, String> {
        vr.parse::<u32>()
            .ok()
            .and_then(|r| positions.get(&r).cloned())
            .ok_or_else(|| format!("{what}: \"{vr}\" is not the value reference of a variable"))
    };
    for d in &declared {
        let Some(state) = d.derivative_vr else {
            continue;
        };
        let states = at(&state.to_string(), "derivative")?;
        let derivatives = at(&d.var.value_reference.to_string(), "derivative")?;
        if states.len() != derivatives.len() {
            return Err(format!(
                "modelDescription.xml: {} has {} elements, the state it is the derivative of {}",
                d.var.name,
                derivatives.len(),
                states.len()
            ));
        }
        for (k, i) in derivatives.enumerate() {
            md.variables[i].derivative = Some(states.start + k);
        }
    }
    if let Some(ms) = child(root, "ModelStructure") {
        for u in ms.children().filter(|c| c.is_element()) {
            let section = u.tag_name().name();
            let elements = at(u.attribute("valueReference").unwrap_or_default(), section)?;
            let dependencies = match u.attribute("dependencies") {
                None => None,
                Some(text) => {
                    let mut all = Vec::new();
                    for d in text.split_whitespace() {
                        all.extend(at(d, section)?);
                    }
                    Some(all)
                }
            };
            let unknowns = elements.clone().map(|index| Unknown {
                index,
                dependencies: dependencies.clone(),
            });
            match section {
                "Output" => md.outputs.extend(unknowns),
                "InitialUnknown" => md.initial_unknowns.extend(unknowns),
                "EventIndicator" => md.event_indicators += elements.len(),
                _ => {}
            }
        }
    }
    Ok(md)
}

/// Parses the text of a modelDescription.xml.
pub fn parse(xml: &str) -> Result<ModelDescription, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err("modelDescription.xml: the root element is not fmiModelDescription".into());
    }
    let mut md = ModelDescription {
        fmi_version: attr(root, "fmiVersion"),
        model_name: attr(root, "modelName"),
        guid: attr(root, "guid"),
        ..Default::default()
    };
    if md.fmi_version.starts_with("3.") {
        return parse3(root, md);
    }
    if md.fmi_version != "2.0" {
        return Err(format!(
            "modelDescription.xml: fmiVersion=\"{}\": FMI {} is not supported (FMI 2.0 and 3.0 are)",
            md.fmi_version, md.fmi_version
        ));
    }
    interfaces(
        root,
        &mut md,
        "canGetAndSetFMUstate",
        "providesDirectionalDerivative",
    )?;
    md.event_indicators = root
        .attribute("numberOfEventIndicators")
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    let mut types = Types::default();
    if let Some(defs) = child(root, "TypeDefinitions") {
        for t in defs.children().filter(|c| c.has_tag_name("SimpleType")) {
            let name = t.attribute("name").unwrap_or_default();
            if let Some(e) = child(t, "Enumeration") {
                types.enums.push((name, items(e)));
            }
            if let Some(unit) = child(t, "Real").and_then(|r| r.attribute("unit")) {
                types.units.push((name, unit));
            }
        }
    }
    let list = child(root, "ModelVariables").ok_or("modelDescription.xml: no ModelVariables")?;
    for v in list.children().filter(|n| n.has_tag_name("ScalarVariable")) {
        let name = attr(v, "name");
        let element = v.children().find(|c| c.is_element());
        let (ty, primitive) = match element.map(|e| e.tag_name().name()) {
            Some("Real") => (VarType::Real, Primitive::Float64),
            Some("Integer") => (VarType::Integer, Primitive::Int32),
            Some("Boolean") => (VarType::Boolean, Primitive::Boolean),
            Some("String") => (VarType::String, Primitive::String),
            Some("Enumeration") => (VarType::Enumeration, Primitive::Int32),
            _ => return Err(format!("modelDescription.xml: variable {name} has no type")),
        };
        let value_reference = value_reference(v, &name)?;
        let (items, unit) = types.resolve(
            ty,
            element.and_then(|e| e.attribute("declaredType")),
            element.and_then(|e| e.attribute("unit")),
        );
        md.variables.push(ScalarVariable {
            start: element
                .and_then(|e| e.attribute("start"))
                .map(str::to_string),
            derivative: element
                .and_then(|e| e.attribute("derivative"))
                .and_then(|d| d.parse::<usize>().ok())
                .and_then(|d| d.checked_sub(1)),
            unit,
            items,
            ..declared(v, name, value_reference, (ty, primitive))?
        });
    }
    let count = md.variables.len();
    if let Some(ms) = child(root, "ModelStructure") {
        for (section, into) in [
            ("Outputs", &mut md.outputs),
            ("InitialUnknowns", &mut md.initial_unknowns),
        ] {
            let Some(s) = child(ms, section) else {
                continue;
            };
            for u in s.children().filter(|c| c.has_tag_name("Unknown")) {
                let index = indices(u.attribute("index"), section, count)?
                    .and_then(|i| i.first().copied())
                    .ok_or_else(|| {
                        format!("modelDescription.xml: an {section} Unknown has no index")
                    })?;
                into.push(Unknown {
                    index,
                    dependencies: indices(u.attribute("dependencies"), section, count)?,
                });
            }
        }
    }
    Ok(md)
}

/// The modelDescription.xml inside an FMU archive, parsed.
pub fn from_fmu(path: &Path) -> Result<ModelDescription, String> {
    parse(&text_of_fmu(path)?).map_err(|e| format!("{}: {e}", path.display()))
}

/// The text of the modelDescription.xml inside an FMU archive.
pub fn text_of_fmu(path: &Path) -> Result<String, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{}: not an FMU archive: {e}", path.display()))?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|_| format!("{}: no modelDescription.xml in the archive", path.display()))?
        .read_to_string(&mut xml)
        .map_err(|e| format!("{}: modelDescription.xml: {e}", path.display()))?;
    Ok(xml)
}

impl ModelDescription {
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn unit(&self, name: &str) -> Option<&UnitDefinition> {
        self.units.iter().find(|u| u.name == name)
    }

    /// The positions of the elements of the array variable `name` (row-major), or of the
    /// scalar variable `name` alone.
    pub fn elements_of(&self, name: &str) -> Vec<usize> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| match &v.element {
                Some(e) => e.array == name,
                None => v.name == name,
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// The first Clock or clocked variable (FMI 3.0), if there is one.
    pub fn clocked(&self) -> Option<&ScalarVariable> {
        self.variables
            .iter()
            .find(|v| v.ty == VarType::Clock || !v.clocks.is_empty())
    }

    /// The start value of the Real variable `name`, if it has one.
    pub fn real_start(&self, name: &str) -> Option<f64> {
        self.variable(name)
            .filter(|v| v.ty == VarType::Real)
            .and_then(|v| v.start.as_deref()?.trim().parse().ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}">
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType>
    <SimpleType name="Length"><Real unit="mm"/></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="1.5" declaredType="Length"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="2" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1"/><Unknown index="3"/></Outputs>
    <InitialUnknowns><Unknown index="2" dependencies=""/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_variables_units_and_structure() {
        let md = parse(XML).unwrap();
        let cs = md.co_simulation.as_ref().unwrap();
        assert!(cs.can_handle_variable_communication_step_size);
        assert_eq!(md.variable("u").unwrap().unit.as_deref(), Some("mm"));
        assert_eq!(md.unit("mm").unwrap().factor, 0.001);
        assert_eq!(md.real_start("u"), Some(1.5));
        assert_eq!(
            md.variable("mode").unwrap().items,
            vec![("a".into(), 1), ("b".into(), 2)]
        );
        assert_eq!(
            md.outputs,
            vec![
                Unknown {
                    index: 1,
                    dependencies: Some(vec![0])
                },
                Unknown {
                    index: 2,
                    dependencies: None
                },
            ]
        );
        assert_eq!(md.initial_unknowns[0].dependencies, Some(vec![]));
    }

    #[test]
    fn refuses_indices_that_name_no_variable() {
        let bad = XML.replace(r#"dependencies="1""#, r#"dependencies="9""#);
        assert!(
            parse(&bad)
                .unwrap_err()
                .contains("\"9\" is not the index of a variable")
        );
    }

    const XML3: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="S" instantiationToken="{t}">
  <ModelExchange modelIdentifier="S"/>
  <CoSimulation modelIdentifier="S" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <EnumerationType name="Option"><Item name="one" value="1"/><Item name="big" value="5000000000"/></EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2"/>
    <Float32 name="A" valueReference="2" causality="parameter" variability="fixed" start="1 2 3 4 5 6">
      <Dimension valueReference="1"/><Dimension start="3"/>
    </Float32>
    <Float64 name="x" valueReference="3" causality="output" start="0 0"><Dimension valueReference="1"/></Float64>
    <Float64 name="der(x)" valueReference="4" causality="local" derivative="3"><Dimension valueReference="1"/></Float64>
    <UInt64 name="u" valueReference="5" causality="input" start="18446744073709551615"/>
    <String name="s" valueReference="6" causality="input"><Dimension start="2"/><Start value="a b"/><Start value="c"/></String>
    <Binary name="b" valueReference="7" causality="output"><Start value="666f6f"/></Binary>
    <Enumeration name="e" valueReference="8" declaredType="Option" causality="input" start="1"/>
    <Int8 name="k" valueReference="9" causality="output" clocks="10"/>
    <Clock name="c" valueReference="10" causality="input" intervalVariability="triggered"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="7" dependencies="6"/>
    <Output valueReference="9" dependencies="10"/>
    <ContinuousStateDerivative valueReference="4"/>
    <InitialUnknown valueReference="3" dependencies="2"/>
    <EventIndicator valueReference="3"/>
  </ModelStructure>
</fmiModelDescription>"#;

    /// Every FMI 3.0 type keeps its own getter's type; arrays are their elements, sized by
    /// a structural parameter's start, named row-major, each with its start value; the
    /// structure, derivatives and event indicators follow the elements.
    #[test]
    fn reads_fmi3_types_and_arrays_as_elements() {
        let md = parse(XML3).unwrap();
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time",
                "n",
                "A[1,1]",
                "A[1,2]",
                "A[1,3]",
                "A[2,1]",
                "A[2,2]",
                "A[2,3]",
                "x[1]",
                "x[2]",
                "der(x)[1]",
                "der(x)[2]",
                "u",
                "s[1]",
                "s[2]",
                "b",
                "e",
                "k",
                "c"
            ]
        );
        let a = md.variable("A[2,1]").unwrap();
        assert_eq!(
            (a.primitive, a.ty, a.start.as_deref(), a.value_reference),
            (Primitive::Float32, VarType::Real, Some("4"), 2)
        );
        let e = a.element.as_ref().unwrap();
        assert_eq!((e.index, e.count, e.shape.as_slice()), (3, 6, &[2, 3][..]));
        assert_eq!(md.elements_of("x"), vec![8, 9]);
        assert_eq!(md.variable("der(x)[2]").unwrap().derivative, Some(9));
        assert_eq!(md.variable("u").unwrap().primitive, Primitive::UInt64);
        assert_eq!(md.variable("s[1]").unwrap().start.as_deref(), Some("a b"));
        assert_eq!(md.variable("b").unwrap().ty, VarType::Binary);
        let en = md.variable("e").unwrap();
        assert_eq!(
            (en.primitive, en.items[1].1),
            (Primitive::Int64, 5_000_000_000)
        );
        assert_eq!(md.event_indicators, 2);
        let outputs: Vec<usize> = md.outputs.iter().map(|u| u.index).collect();
        assert_eq!(outputs, [8, 9, 15, 17]);
        assert_eq!(md.outputs[2].dependencies, Some(vec![13, 14]));
        assert_eq!(md.initial_unknowns[0].dependencies, Some((2..8).collect()));
        assert_eq!(md.clocked().unwrap().name, "k");
        assert_eq!(
            md.default_experiment,
            Some(Experiment {
                start: Some(0.0),
                stop: Some(2.0),
                tolerance: None,
                step: Some(0.1)
            })
        );
    }

    #[test]
    fn array_sizes_and_versions_are_checked() {
        let bad = XML3.replace(r#"start="1 2 3 4 5 6""#, r#"start="1 2""#);
        let err = parse(&bad).unwrap_err();
        assert!(err.contains("A has 6 elements but 2 start values"), "{err}");
        let bad = XML3.replace(
            r#"<Dimension valueReference="1"/><Dimension start="3"/>"#,
            r#"<Dimension valueReference="5"/>"#,
        );
        let err = parse(&bad).unwrap_err();
        assert!(err.contains("not a UInt64 structural parameter"), "{err}");
        let one = r#"<fmiModelDescription fmiVersion="1.0" modelName="M" guid="{g}"/>"#;
        let err = parse(one).unwrap_err();
        assert!(
            err.contains("FMI 1.0 is not supported (FMI 2.0 and 3.0 are)"),
            "{err}"
        );
    }

    #[test]
    fn element_names_are_row_major_and_one_based() {
        assert_eq!(element_name("y", &[3], 0), "y[1]");
        assert_eq!(element_name("A", &[2, 3], 5), "A[2,3]");
        assert_eq!(element_name("T", &[2, 2, 2], 6), "T[2,2,1]");
    }
}
