//! The variable reference in `docs/`, generated from the same table as the modelDescription.

use std::fmt::Write as _;

use crate::variable::{Dependencies, Kind, Variable};
use crate::{ModelInfo, xml::escape};

/// A Markdown page listing every variable of the model and what each output depends on.
pub fn variable_table<M>(
    info: &ModelInfo,
    variables: &[Variable<M>],
    defaults: &mut M,
) -> Result<String, String> {
    let dependencies = Dependencies::of(variables)?;
    let mut s = String::new();
    let _ = writeln!(s, "# `{}` variables\n", info.model_name);
    let _ = writeln!(s, "{}\n", info.description);
    s.push_str(
        "Generated from the model's variable table by `make docs`; do not edit by hand. \
         `vr` is the FMI 2.0 value reference (FMI 3.0: vr + 1); values are in SI units (`unit`), tools show them in \
         `display` by default.\n\n",
    );
    s.push_str(
        "| name | vr | causality | variability | type | unit | display | min | max | start | description |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (vr, v) in variables.iter().enumerate() {
        let (ty, unit, display, (min, max)) = match &v.kind {
            Kind::Real {
                unit,
                display_unit,
                check,
                ..
            } => (
                "Real".to_string(),
                unit.map(|u| u.name).unwrap_or(""),
                display_unit.unwrap_or(""),
                check.bounds(),
            ),
            Kind::Integer { check, .. } => ("Integer".to_string(), "", "", check.bounds()),
            Kind::Boolean { .. } => ("Boolean".to_string(), "", "", (None, None)),
            Kind::String { .. } => ("String".to_string(), "", "", (None, None)),
            Kind::Enumeration { ty, .. } => {
                (format!("Enumeration `{}`", ty.name), "", "", (None, None))
            }
        };
        let bound = |b: Option<f64>| b.map(crate::variable::format_real).unwrap_or_default();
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
            "| `{}` | {vr} | {} | {} | {ty} | {unit} | {display} | {} | {} | {start} | {} |",
            v.name,
            v.causality.as_str(),
            v.variability.as_str(),
            bound(min),
            bound(max),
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
    let names = |list: &[usize]| -> String {
        if list.is_empty() {
            "none".to_string()
        } else {
            list.iter()
                .map(|&i| format!("`{}`", variables[i].name))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    s.push_str(
        "\n## Dependencies\n\nWhat each output depends on, as the modelDescription's \
         `<ModelStructure>` declares it: directly on inputs (feed-through: the value read \
         after an `fmi2Set…` already reflects it), and in Initialization Mode on inputs and \
         parameters.\n\n| output | inputs (direct) | in Initialization Mode |\n|---|---|---|\n",
    );
    for ((i, direct), (_, initial)) in dependencies.outputs.iter().zip(&dependencies.initial) {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} |",
            variables[*i].name,
            names(direct),
            names(initial)
        );
    }
    Ok(s)
}
