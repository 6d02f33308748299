//! What the SSP generator needs to know of an FMU: its inputs and outputs, from the
//! shared modelDescription reader.

use std::path::Path;

pub use model_description::read::UnitDefinition;

#[derive(Debug, Clone)]
pub struct Port {
    pub name: String,
    /// "input", "output" or "parameter".
    pub causality: String,
    /// "Real", "Integer", "Boolean", "String" or "Enumeration".
    pub ty: String,
    /// The declared start value, as written in the modelDescription.
    pub start: Option<String>,
    /// The unit of a Real, as its `<UnitDefinitions>` entry defines it.
    pub unit: Option<UnitDefinition>,
}

#[derive(Debug, Clone)]
pub struct FmuInfo {
    pub ports: Vec<Port>,
    /// The FMU is Model Exchange too.
    pub model_exchange: bool,
}

pub fn read(path: &Path) -> Result<FmuInfo, String> {
    let md = model_description::read::from_fmu(path)?;
    let ports = md
        .variables
        .iter()
        .filter(|v| matches!(v.causality.as_str(), "input" | "output" | "parameter"))
        .map(|v| Port {
            name: v.name.clone(),
            causality: v.causality.clone(),
            ty: v.ty.name().to_string(),
            start: v.start.clone(),
            unit: v.unit.as_deref().and_then(|u| md.unit(u)).cloned(),
        })
        .collect();
    Ok(FmuInfo {
        ports,
        model_exchange: md.model_exchange.is_some(),
    })
}
