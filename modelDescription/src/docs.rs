//! The variable reference in `docs/`, generated from the same table as the modelDescription.

use std::fmt::Write as _;

use crate::variable::{Kind, Variable};
use crate::{ModelInfo, xml::escape};

/// A Markdown page listing every variable of the model.
pub fn variable_table<M>(info: &ModelInfo, variables: &[Variable<M>], defaults: &mut M) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# `{}` variables\n", info.model_name);
    let _ = writeln!(s, "{}\n", info.description);
    s.push_str(
        "Generated from the model's variable table by `make docs`; do not edit by hand. \
         `vr` is the value reference.\n\n",
    );
    s.push_str("| name | vr | causality | variability | type | unit | start | description |\n");
    s.push_str("|---|---|---|---|---|---|---|---|\n");
    for (vr, v) in variables.iter().enumerate() {
        let (ty, unit) = match &v.kind {
            Kind::Real { unit, .. } => ("Real".to_string(), unit.map(|u| u.name).unwrap_or("")),
            Kind::Integer { .. } => ("Integer".to_string(), ""),
            Kind::Boolean { .. } => ("Boolean".to_string(), ""),
            Kind::String { .. } => ("String".to_string(), ""),
            Kind::Enumeration { ty, .. } => (format!("Enumeration `{}`", ty.name), ""),
        };
        let start = if v.has_start() {
            let text = v.value_text(defaults);
            match &v.kind {
                Kind::Enumeration { ty, .. } => {
                    let value: i32 = text.parse().unwrap_or_default();
                    ty.item(value).map(|i| i.name.to_string()).unwrap_or(text)
                }
                _ => text,
            }
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| `{}` | {vr} | {} | {} | {ty} | {unit} | {start} | {} |",
            v.name,
            v.causality.as_str(),
            v.variability.as_str(),
            escape(v.description).replace('|', "\\|")
        );
    }
    for v in variables {
        if let Kind::Enumeration { ty, .. } = v.kind {
            let _ = writeln!(s, "\n`{}` values of `{}`:\n", ty.name, v.name);
            for item in ty.items {
                let _ = writeln!(
                    s,
                    "- `{}` = {}: {}",
                    item.name, item.value, item.description
                );
            }
        }
    }
    s
}
