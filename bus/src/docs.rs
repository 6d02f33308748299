//! The messages as the user documentation lists them (docs/bus.md holds this text; a
//! test keeps it so).

use crate::{Message, Whole};

fn section<T: Message>(out: &mut String) {
    out.push_str(&format!("### {}\n\n{}.\n\n", T::NAME, T::ABOUT));
    out.push_str("| Variable | Unit | Field | Description |\n|---|---|---|---|\n");
    for s in T::signals::<T, Whole<T>>() {
        let unit = s.unit().map_or("— (Integer)", |u| u.name);
        out.push_str(&format!(
            "| `{}` | {unit} | `{}` | {} |\n",
            s.name, s.field, s.description
        ));
    }
    out.push('\n');
}

/// Every message's table in Markdown.
pub fn markdown() -> String {
    let mut out = String::new();
    section::<crate::Reference>(&mut out);
    section::<crate::State>(&mut out);
    section::<crate::RotorCommand>(&mut out);
    section::<crate::Wind>(&mut out);
    section::<crate::SensorReadings>(&mut out);
    section::<crate::Estimate>(&mut out);
    section::<crate::Perception>(&mut out);
    out
}
