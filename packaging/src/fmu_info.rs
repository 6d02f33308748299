//! What the SSP generator needs to know of an FMU: its inputs and outputs, from the
//! shared modelDescription reader.

use std::path::Path;

#[derive(Debug, Clone)]
pub struct Port {
    pub name: String,
    /// "input" or "output".
    pub causality: String,
    /// "Real", "Integer", "Boolean", "String" or "Enumeration".
    pub ty: String,
}

#[derive(Debug, Clone)]
pub struct FmuInfo {
    pub ports: Vec<Port>,
}

pub fn read(path: &Path) -> Result<FmuInfo, String> {
    let md = model_description::read::from_fmu(path)?;
    let ports = md
        .variables
        .iter()
        .filter(|v| v.causality == "input" || v.causality == "output")
        .map(|v| Port {
            name: v.name.clone(),
            causality: v.causality.clone(),
            ty: v.ty.name().to_string(),
        })
        .collect();
    Ok(FmuInfo { ports })
}
