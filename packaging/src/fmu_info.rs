//! What the SSP generator needs to know of an FMU: its inputs and outputs, from the
//! shared modelDescription reader (an FMI 3.0 array as its elements, `u[1]`, `u[2]`, …,
//! each a port of its own).

use std::path::Path;

use model_description::Causality;
pub use model_description::read::{UnitDefinition, VarType};

#[derive(Debug, Clone)]
pub struct Port {
    pub name: String,
    /// Input, output or parameter.
    pub causality: Causality,
    pub ty: VarType,
    /// The declared start value, as written in the modelDescription.
    pub start: Option<String>,
    /// The unit of a Real, as its `<UnitDefinitions>` entry defines it.
    pub unit: Option<UnitDefinition>,
    /// An Enumeration's items (name, value).
    pub items: Vec<(String, i64)>,
}

impl Port {
    /// An Enumeration value (an item's name or number) as the item's name, which
    /// `ssv:Enumeration` takes.
    pub fn item(&self, value: &str) -> Option<&str> {
        let value = value.trim();
        self.items
            .iter()
            .find(|(n, x)| n == value || value.parse::<i64>() == Ok(*x))
            .map(|(n, _)| n.as_str())
    }
}

#[derive(Debug, Clone)]
pub struct FmuInfo {
    pub ports: Vec<Port>,
    /// The FMU is Model Exchange too.
    pub model_exchange: bool,
}

pub fn read(path: &Path) -> Result<FmuInfo, String> {
    let md = model_description::read::from_fmu(path)?;
    if let Some(v) = md.clocked() {
        return Err(format!(
            "{}: {} is a Clock or clocked variable; SSP 1.0 has no connectors for clocks, and \
             quadfmu run does not run FMI 3.0 Clocks",
            path.display(),
            v.name
        ));
    }
    let ports = md
        .variables
        .iter()
        .filter(|v| {
            matches!(
                v.causality,
                Causality::Input | Causality::Output | Causality::Parameter
            )
        })
        .map(|v| Port {
            name: v.name.clone(),
            causality: v.causality,
            ty: v.ty,
            start: v.start.clone(),
            unit: v.unit.as_deref().and_then(|u| md.unit(u)).cloned(),
            items: v.items.clone(),
        })
        .collect();
    Ok(FmuInfo {
        ports,
        model_exchange: md.model_exchange.is_some(),
    })
}
