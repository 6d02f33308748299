//! One FMU instance in the system, imported with the `fmi` crate (rust-fmi).
//!
//! The variables and the ModelStructure are read from the FMU's modelDescription.xml
//! directly, so that an absent `dependencies` attribute (FMI 2.0: "depends on all") is
//! told apart from an empty one ("depends on none").

use std::collections::HashMap;
use std::path::Path;

use fmi::CS;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, Instance};
use fmi::traits::FmiImport;

use crate::error::{Error, Result};
use crate::fmu_log;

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
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: String,
    pub variability: String,
    /// Enumeration items (name, value) of its declared type.
    pub items: Vec<(String, i32)>,
}

/// The parts of a modelDescription.xml the master uses.
#[derive(Debug, Clone)]
pub struct Description {
    pub model_identifier: String,
    pub variables: Vec<Variable>,
    /// Whether some output depends directly on some input.
    pub feedthrough: bool,
}

pub fn describe(xml: &str, label: &str) -> Result<Description> {
    let doc = roxmltree::Document::parse(xml)
        .map_err(|e| Error::msg(format!("{label}: modelDescription.xml: {e}")))?;
    let root = doc.root_element();
    let model_identifier = root
        .descendants()
        .find(|n| n.has_tag_name("CoSimulation"))
        .and_then(|n| n.attribute("modelIdentifier"))
        .ok_or_else(|| Error::msg(format!("{label}: not an FMI 2.0 Co-Simulation FMU")))?
        .to_string();
    let mut enums: HashMap<&str, Vec<(String, i32)>> = HashMap::new();
    for t in root.descendants().filter(|n| n.has_tag_name("SimpleType")) {
        if let Some(e) = t.children().find(|c| c.has_tag_name("Enumeration")) {
            let items = e
                .children()
                .filter(|i| i.has_tag_name("Item"))
                .filter_map(|i| {
                    Some((
                        i.attribute("name")?.to_string(),
                        i.attribute("value")?.parse().ok()?,
                    ))
                })
                .collect();
            enums.insert(t.attribute("name").unwrap_or_default(), items);
        }
    }
    let mut variables = Vec::new();
    let list = root
        .descendants()
        .find(|n| n.has_tag_name("ModelVariables"));
    for v in list
        .iter()
        .flat_map(|l| l.children())
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        let name = v.attribute("name").unwrap_or_default().to_string();
        let element = v.children().find(|c| c.is_element());
        let (ty, items) = match element.map(|e| e.tag_name().name()) {
            Some("Real") => (VarType::Real, vec![]),
            Some("Integer") => (VarType::Integer, vec![]),
            Some("Boolean") => (VarType::Boolean, vec![]),
            Some("String") => (VarType::String, vec![]),
            Some("Enumeration") => {
                let declared = element
                    .and_then(|e| e.attribute("declaredType"))
                    .unwrap_or_default();
                (
                    VarType::Enumeration,
                    enums.get(declared).cloned().unwrap_or_default(),
                )
            }
            _ => return Err(Error::msg(format!("{label}: variable {name} has no type"))),
        };
        let vr = v
            .attribute("valueReference")
            .and_then(|r| r.parse().ok())
            .ok_or_else(|| Error::msg(format!("{label}: variable {name} has no valueReference")))?;
        let causality = v.attribute("causality").unwrap_or("local").to_string();
        let default_variability = if ty == VarType::Real {
            "continuous"
        } else {
            "discrete"
        };
        let variability = v
            .attribute("variability")
            .unwrap_or(default_variability)
            .to_string();
        variables.push(Variable {
            name,
            vr,
            ty,
            causality,
            variability,
            items,
        });
    }
    let input_indices: Vec<usize> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == "input")
        .map(|(i, _)| i + 1)
        .collect();
    let outputs = root.descendants().find(|n| n.has_tag_name("Outputs"));
    let feedthrough = !input_indices.is_empty()
        && outputs
            .iter()
            .flat_map(|o| o.children())
            .filter(|u| u.has_tag_name("Unknown"))
            .any(|u| {
                match u.attribute("dependencies") {
                    None => true, // undeclared: may depend on every input
                    Some(deps) => deps
                        .split_whitespace()
                        .filter_map(|d| d.parse().ok())
                        .any(|d| input_indices.contains(&d)),
                }
            });
    Ok(Description {
        model_identifier,
        variables,
        feedthrough,
    })
}

pub struct Slave {
    pub name: String,
    pub description: Description,
    by_name: HashMap<String, usize>,
    instance: Instance<CS>,
    /// The unpacked FMU; must outlive the instance.
    _import: Fmi2Import,
}

impl Slave {
    pub fn load(name: &str, fmu: &Path) -> Result<Self> {
        let label = format!("{name} ({})", fmu.display());
        if !fmu.exists() {
            return Err(Error::msg(format!("{label}: the FMU file is missing")));
        }
        let import: Fmi2Import = fmi::import::from_path(fmu)
            .map_err(|e| Error::msg(format!("{label}: cannot import the FMU: {e}")))?;
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
            .map_err(|e| Error::msg(format!("{label}: modelDescription.xml: {e}")))?;
        let description = describe(&xml, &label)?;
        let library = import.archive_path().join(
            import
                .shared_lib_path(&description.model_identifier)
                .map_err(|e| Error::msg(format!("{label}: {e}")))?,
        );
        crate::python_host::prepare(&library).map_err(|e| Error::msg(format!("{label}: {e}")))?;
        let instance = import.instantiate_cs(name, false, true).map_err(|e| {
            Error::msg(format!(
                "{label}: fmi2Instantiate failed: {e}{}",
                fmu_log::last_error(name)
            ))
        })?;
        let by_name = description
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        Ok(Slave {
            name: name.to_string(),
            description,
            by_name,
            instance,
            _import: import,
        })
    }

    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.by_name
            .get(name)
            .map(|&i| &self.description.variables[i])
    }

    /// The label is built only on failure: this runs on every call in the step loop.
    fn check(
        &self,
        what: impl FnOnce() -> String,
        result: std::result::Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>,
    ) -> Result<()> {
        result.map(|_| ()).map_err(|e| {
            Error::msg(format!(
                "{}: {} failed ({e}){}",
                self.name,
                what(),
                fmu_log::last_error(&self.name)
            ))
        })
    }

    pub fn setup(&mut self, start: f64, stop: f64) -> Result<()> {
        let r = self.instance.setup_experiment(None, start, Some(stop));
        self.check(|| "fmi2SetupExperiment".into(), r)
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        let r = self.instance.enter_initialization_mode();
        self.check(|| "fmi2EnterInitializationMode".into(), r)
    }

    pub fn exit_initialization(&mut self) -> Result<()> {
        let r = self.instance.exit_initialization_mode();
        self.check(|| "fmi2ExitInitializationMode".into(), r)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let r = self.instance.do_step(t, h, true);
        self.check(|| format!("fmi2DoStep at t = {t} s"), r)
    }

    pub fn terminate(&mut self) -> Result<()> {
        let r = self.instance.terminate();
        self.check(|| "fmi2Terminate".into(), r)
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        let r = self.instance.get_real(vrs, out);
        self.check(|| "fmi2GetReal".into(), r)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        let r = self.instance.set_real(vrs, values);
        self.check(|| "fmi2SetReal".into(), r)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = self.instance.get_integer(vrs, out);
        self.check(|| "fmi2GetInteger".into(), r)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let r = self.instance.set_integer(vrs, values);
        self.check(|| "fmi2SetInteger".into(), r)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = self.instance.get_boolean(vrs, out);
        self.check(|| "fmi2GetBoolean".into(), r)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let r = self.instance.set_boolean(vrs, values);
        self.check(|| "fmi2SetBoolean".into(), r)
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        let owned: Vec<std::ffi::CString> = values
            .iter()
            .map(|v| std::ffi::CString::new(*v).unwrap_or_default())
            .collect();
        let r = self
            .instance
            .set_string(vrs, &owned)
            .map(|()| fmi::fmi2::Fmi2Res::OK);
        self.check(|| "fmi2SetString".into(), r)
    }
}

/// A text value converted for `var`'s type: numbers, true/false, enumeration item names.
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Variable {
    pub fn parse(&self, text: &str) -> std::result::Result<Value, String> {
        let text = text.trim();
        match self.ty {
            VarType::Real => text
                .parse()
                .map(Value::Real)
                .map_err(|_| format!("\"{text}\" is not a number")),
            VarType::Integer => text
                .parse()
                .map(Value::Integer)
                .map_err(|_| format!("\"{text}\" is not an integer")),
            VarType::Enumeration => {
                if let Ok(v) = text.parse() {
                    return Ok(Value::Integer(v));
                }
                self.items
                    .iter()
                    .find(|(n, _)| n == text)
                    .map(|(_, v)| Value::Integer(*v))
                    .ok_or_else(|| {
                        let names: Vec<&str> = self.items.iter().map(|(n, _)| n.as_str()).collect();
                        format!("\"{text}\" is not one of {}", names.join(", "))
                    })
            }
            VarType::Boolean => match text {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(format!("\"{text}\" is not true or false")),
            },
            VarType::String => Ok(Value::String(text.to_string())),
        }
    }
}

impl Slave {
    pub fn set_value(&mut self, vr: u32, value: &Value) -> Result<()> {
        match value {
            Value::Real(v) => self.set_real(&[vr], &[*v]),
            Value::Integer(v) => self.set_integer(&[vr], &[*v]),
            Value::Boolean(v) => self.set_boolean(&[vr], &[i32::from(*v)]),
            Value::String(v) => self.set_string(&[vr], &[v.as_str()]),
        }
    }
}
