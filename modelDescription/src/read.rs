//! Reading any FMI 2.0 or FMI 3.0 modelDescription.xml: the one reader the master, the
//! packaging tool, the viewer and CAD import share (feature `read`). An FMI 3.0
//! description is read into the same shape: Float32/Float64 as Real, the integer types
//! as Integer, positions and dependencies resolved from value references, the
//! instantiationToken as the GUID.
//!
//! It keeps what tools act on: the Co-Simulation capabilities, the variables with their
//! types, start values, units and enumeration items, the unit definitions, and the
//! ModelStructure, where an absent `dependencies` attribute ("depends on all knowns") is
//! told apart from an empty one ("depends on none").

use std::io::Read;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

#[derive(Debug, Clone)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub ty: VarType,
    /// "parameter", "calculatedParameter", "input", "output", "local", "independent".
    pub causality: String,
    pub variability: String,
    pub start: Option<String>,
    pub unit: Option<String>,
    /// Enumeration items (name, value) of its declared type.
    pub items: Vec<(String, i32)>,
    /// A state derivative: the position (0-based) of the state it is the derivative of.
    pub derivative: Option<usize>,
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
    pub event_indicators: usize,
    pub variables: Vec<ScalarVariable>,
    pub units: Vec<UnitDefinition>,
    pub outputs: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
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

/// The `<CoSimulation>` and `<ModelExchange>` elements into `md`; the versions spell two
/// attributes differently (`fmu_state`, `directional`).
fn interfaces(
    root: roxmltree::Node,
    md: &mut ModelDescription,
    fmu_state: &str,
    directional: &str,
) {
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
    if let Some(units) = child(root, "UnitDefinitions") {
        md.units = units
            .children()
            .filter(|c| c.has_tag_name("Unit"))
            .map(UnitDefinition::from_node)
            .collect();
    }
}

/// The (name, value) items of an enumeration type.
fn items(e: roxmltree::Node) -> Vec<(String, i32)> {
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
    enums: Vec<(&'a str, Vec<(String, i32)>)>,
    units: Vec<(&'a str, &'a str)>,
}

impl Types<'_> {
    /// A variable's enumeration items and unit, its own or its declared type's.
    fn resolve(
        &self,
        ty: VarType,
        declared: Option<&str>,
        unit: Option<&str>,
    ) -> (Vec<(String, i32)>, Option<String>) {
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

fn value_reference(v: roxmltree::Node, name: &str) -> Result<u32, String> {
    v.attribute("valueReference")
        .and_then(|r| r.parse().ok())
        .ok_or_else(|| format!("modelDescription.xml: variable {name} has no valueReference"))
}

/// FMI's default variability: continuous for reals, discrete for the rest.
fn default_variability(ty: VarType) -> &'static str {
    if ty == VarType::Real {
        "continuous"
    } else {
        "discrete"
    }
}

/// An FMI 3.0 description (its root element) into `md`.
fn parse3(root: roxmltree::Node, mut md: ModelDescription) -> Result<ModelDescription, String> {
    md.guid = attr(root, "instantiationToken");
    interfaces(
        root,
        &mut md,
        "canGetAndSetFMUState",
        "providesDirectionalDerivatives",
    );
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
    let mut derivative_vrs = Vec::new();
    for v in list.children().filter(|n| n.is_element()) {
        let name = attr(v, "name");
        let ty = match v.tag_name().name() {
            "Float64" | "Float32" => VarType::Real,
            "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "UInt32" | "Int64" | "UInt64" => {
                VarType::Integer
            }
            "Boolean" => VarType::Boolean,
            "String" => VarType::String,
            "Enumeration" => VarType::Enumeration,
            other => {
                return Err(format!(
                    "modelDescription.xml: variable {name} is of type {other}, which this \
                     reader does not handle"
                ));
            }
        };
        let value_reference = value_reference(v, &name)?;
        let (items, unit) = types.resolve(ty, v.attribute("declaredType"), v.attribute("unit"));
        let start = match ty {
            VarType::String => child(v, "Start").and_then(|s| s.attribute("value")),
            _ => v.attribute("start"),
        };
        derivative_vrs.push(
            v.attribute("derivative")
                .and_then(|d| d.parse::<u32>().ok()),
        );
        md.variables.push(ScalarVariable {
            name,
            value_reference,
            ty,
            causality: v.attribute("causality").unwrap_or("local").to_string(),
            variability: v
                .attribute("variability")
                .unwrap_or(default_variability(ty))
                .to_string(),
            start: start.map(str::to_string),
            unit,
            items,
            derivative: None,
            description: v.attribute("description").map(str::to_string),
        });
    }
    let position: std::collections::HashMap<u32, usize> = md
        .variables
        .iter()
        .enumerate()
        .map(|(i, v)| (v.value_reference, i))
        .collect();
    let at = |vr: &str, what: &str| -> Result<usize, String> {
        vr.parse::<u32>()
            .ok()
            .and_then(|r| position.get(&r).copied())
            .ok_or_else(|| format!("{what}: \"{vr}\" is not the value reference of a variable"))
    };
    for (i, d) in derivative_vrs.into_iter().enumerate() {
        if let Some(vr) = d {
            md.variables[i].derivative = Some(at(&vr.to_string(), "derivative")?);
        }
    }
    if let Some(ms) = child(root, "ModelStructure") {
        for u in ms.children().filter(|c| c.is_element()) {
            let section = u.tag_name().name();
            let index = at(u.attribute("valueReference").unwrap_or_default(), section)?;
            let dependencies = match u.attribute("dependencies") {
                None => None,
                Some(text) => Some(
                    text.split_whitespace()
                        .map(|d| at(d, section))
                        .collect::<Result<Vec<_>, _>>()?,
                ),
            };
            let unknown = Unknown {
                index,
                dependencies,
            };
            match section {
                "Output" => md.outputs.push(unknown),
                "InitialUnknown" => md.initial_unknowns.push(unknown),
                "EventIndicator" => md.event_indicators += 1,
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
    interfaces(
        root,
        &mut md,
        "canGetAndSetFMUstate",
        "providesDirectionalDerivative",
    );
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
        let ty = match element.map(|e| e.tag_name().name()) {
            Some("Real") => VarType::Real,
            Some("Integer") => VarType::Integer,
            Some("Boolean") => VarType::Boolean,
            Some("String") => VarType::String,
            Some("Enumeration") => VarType::Enumeration,
            _ => return Err(format!("modelDescription.xml: variable {name} has no type")),
        };
        let value_reference = value_reference(v, &name)?;
        let (items, unit) = types.resolve(
            ty,
            element.and_then(|e| e.attribute("declaredType")),
            element.and_then(|e| e.attribute("unit")),
        );
        md.variables.push(ScalarVariable {
            name,
            value_reference,
            ty,
            causality: v.attribute("causality").unwrap_or("local").to_string(),
            variability: v
                .attribute("variability")
                .unwrap_or(default_variability(ty))
                .to_string(),
            start: element
                .and_then(|e| e.attribute("start"))
                .map(str::to_string),
            derivative: element
                .and_then(|e| e.attribute("derivative"))
                .and_then(|d| d.parse::<usize>().ok())
                .and_then(|d| d.checked_sub(1)),
            unit,
            items,
            description: v.attribute("description").map(str::to_string),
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
}
