//! `modelDescription.xml` for FMI 3.0 Co-Simulation and Model Exchange, from the same
//! variable table as the FMI 2.0 one ([`crate::xml`]).
//!
//! Readings of FMI 3.0 made here:
//! - Every variable keeps its FMI 2.0 name: arrays stay scalars (`omega_cmd[1]` …
//!   `omega_cmd[4]`, legal structured names in FMI 3.0), so a connection, a parameter file
//!   or a script works with either version.
//! - FMI 3.0 asks for one independent variable and a variable behind each event
//!   indicator: `time` and `event_indicator[k]` are appended after the table
//!   ([`time_reference`], [`indicator_reference`]).
//! - Each value reference is the variable's 1-based position in `<ModelVariables>` (the
//!   FMI 2.0 reference + 1, [`reference`]). Any numbering is legal; this one lets tools that
//!   read FMI 3.0 `dependencies` as FMI 2.0's 1-based positions (OMSimulator 3.0 does)
//!   read them right, and no variable has reference 0.
//! - The `instantiationToken` is the FMI 2.0 GUID of the same binary and start values.
//! - Real → `Float64`, Integer → `Int32`, Enumeration → `Enumeration` (Int64 get/set).

use std::fmt::Write as _;

use crate::units::SECOND;
use crate::variable::{Dependencies, Kind, Variable};
use crate::xml::{
    Structure, escape, states_of, used_units, write_bounds, write_log_categories_and_experiment,
    write_unit_list,
};
use crate::{GENERATION_TOOL, ModelInfo};

/// The FMI 3.0 value reference of the variable at 0-based position `i` of
/// `<ModelVariables>` (table row `i`, then `time`, then the event indicators).
pub const fn reference(i: usize) -> u32 {
    i as u32 + 1
}

/// The value reference of the independent variable `time` in FMI 3.0.
pub fn time_reference<M>(variables: &[Variable<M>]) -> u32 {
    reference(variables.len())
}

/// The value reference of event indicator `k` (0-based) in FMI 3.0.
pub fn indicator_reference<M>(variables: &[Variable<M>], k: usize) -> u32 {
    reference(variables.len() + 1 + k)
}

/// The complete FMI 3.0 modelDescription.xml; `defaults` as for the FMI 2.0 one.
pub fn model_description<M>(
    info: &ModelInfo,
    variables: &[Variable<M>],
    defaults: &mut M,
) -> Result<String, String> {
    let token = crate::xml::guid(info, variables, defaults)?;
    let dependencies = Dependencies::of(variables)?;
    let states = states_of(variables, info)?;
    let e = escape;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{}\" instantiationToken=\"{token}\" \
         description=\"{}\" generationTool=\"{}\" variableNamingConvention=\"structured\">",
        e(info.model_name),
        e(info.description),
        e(GENERATION_TOOL),
    );
    let common = format!(
        "needsExecutionTool=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
         canGetAndSetFMUState=\"{state}\" canSerializeFMUState=\"{state}\" \
         providesDirectionalDerivatives=\"{}\" providesAdjointDerivatives=\"false\"",
        info.directional_derivatives,
        state = info.fmu_state,
    );
    if info.model_exchange.is_some() {
        let _ = writeln!(
            x,
            "  <ModelExchange modelIdentifier=\"{}\" {common} needsCompletedIntegratorStep=\"true\" \
             providesEvaluateDiscreteStates=\"false\"/>",
            e(info.model_identifier)
        );
    }
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{}\" {common} \
         canHandleVariableCommunicationStepSize=\"true\" maxOutputDerivativeOrder=\"0\" \
         providesIntermediateUpdate=\"false\" mightReturnEarlyFromDoStep=\"false\" \
         canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\"/>",
        e(info.model_identifier)
    );

    let mut units = used_units(variables);
    if !units.iter().any(|(u, _)| u.name == SECOND.name) {
        units.push((SECOND, Vec::new()));
    }
    write_unit_list(&mut x, units);
    write_type_definitions(&mut x, variables);

    write_log_categories_and_experiment(&mut x, info, "fmi3");

    x.push_str("  <ModelVariables>\n");
    for (i, v) in variables.iter().enumerate() {
        write_variable(&mut x, i, v, defaults, states.state_of(i));
    }
    let _ = writeln!(
        x,
        "    <Float64 name=\"time\" valueReference=\"{}\" causality=\"independent\" \
         variability=\"continuous\" unit=\"s\" description=\"Simulation time\"/>",
        time_reference(variables)
    );
    let indicators = info.model_exchange.map_or(0, |m| m.event_indicators);
    for k in 0..indicators {
        let _ = writeln!(
            x,
            "    <Float64 name=\"event_indicator[{}]\" valueReference=\"{}\" causality=\"local\" \
             variability=\"continuous\" initial=\"calculated\" description=\"Model Exchange: \
             event indicator {} (an event where it changes sign)\"/>",
            k + 1,
            indicator_reference(variables, k),
            k + 1
        );
    }
    x.push_str("  </ModelVariables>\n");
    let structure = Structure::of(variables, &dependencies, &states);
    write_model_structure(&mut x, variables, &structure, indicators);
    x.push_str("</fmiModelDescription>\n");
    Ok(x)
}

fn write_type_definitions<M>(x: &mut String, variables: &[Variable<M>]) {
    let mut seen: Vec<&str> = Vec::new();
    for v in variables {
        let Kind::Enumeration { ty, .. } = v.kind else {
            continue;
        };
        if seen.contains(&ty.name) {
            continue;
        }
        if seen.is_empty() {
            x.push_str("  <TypeDefinitions>\n");
        }
        seen.push(ty.name);
        let _ = writeln!(x, "    <EnumerationType name=\"{}\">", escape(ty.name));
        for item in ty.items {
            let _ = writeln!(
                x,
                "      <Item name=\"{}\" value=\"{}\" description=\"{}\"/>",
                escape(item.name),
                item.value,
                escape(item.description)
            );
        }
        x.push_str("    </EnumerationType>\n");
    }
    if !seen.is_empty() {
        x.push_str("  </TypeDefinitions>\n");
    }
}

fn write_variable<M>(
    x: &mut String,
    i: usize,
    v: &Variable<M>,
    defaults: &mut M,
    derivative_of: Option<usize>,
) {
    let element = match v.kind {
        Kind::Real { .. } => "Float64",
        Kind::Integer { .. } => "Int32",
        Kind::Boolean { .. } => "Boolean",
        Kind::String { .. } => "String",
        Kind::Enumeration { .. } => "Enumeration",
    };
    let _ = write!(
        x,
        "    <{element} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" \
         variability=\"{}\"",
        escape(&v.name),
        reference(i),
        escape(v.description),
        v.causality.as_str(),
        v.variability.as_str()
    );
    if let Some(initial) = v.initial() {
        let _ = write!(x, " initial=\"{initial}\"");
    }
    let start = v.has_start().then(|| v.value_text(defaults));
    match &v.kind {
        Kind::Real {
            unit,
            display_unit,
            check,
            ..
        } => {
            if let Some(u) = unit {
                let _ = write!(x, " unit=\"{}\"", escape(u.name));
            }
            if let Some(d) = display_unit {
                let _ = write!(x, " displayUnit=\"{}\"", escape(d));
            }
            write_bounds(x, check.bounds());
            if let Some(s) = derivative_of {
                let _ = write!(x, " derivative=\"{}\"", reference(s));
            }
        }
        Kind::Integer { check, .. } => {
            let (min, max) = check.bounds();
            if let Some(min) = min {
                let _ = write!(x, " min=\"{}\"", min as i64);
            }
            if let Some(max) = max {
                let _ = write!(x, " max=\"{}\"", max as i64);
            }
        }
        Kind::Enumeration { ty, .. } => {
            let _ = write!(x, " declaredType=\"{}\"", escape(ty.name));
        }
        Kind::Boolean { .. } | Kind::String { .. } => {}
    }
    match (&v.kind, start) {
        (Kind::String { .. }, Some(s)) => {
            let _ = writeln!(
                x,
                ">\n      <Start value=\"{}\"/>\n    </String>",
                escape(&s)
            );
        }
        (_, Some(s)) => {
            let _ = writeln!(x, " start=\"{}\"/>", escape(&s));
        }
        (_, None) => x.push_str("/>\n"),
    }
}

/// An unknown at 0-based position `i` on the variables at positions `deps`.
fn unknown(x: &mut String, element: &str, i: usize, deps: Option<&[usize]>) {
    let _ = write!(x, "    <{element} valueReference=\"{}\"", reference(i));
    if let Some(deps) = deps {
        let list: Vec<String> = deps.iter().map(|&d| reference(d).to_string()).collect();
        let _ = write!(x, " dependencies=\"{}\"", list.join(" "));
        if !deps.is_empty() {
            let kinds = vec!["dependent"; deps.len()].join(" ");
            let _ = write!(x, " dependenciesKind=\"{kinds}\"");
        }
    }
    x.push_str("/>\n");
}

/// As in FMI 2.0 ([`Structure`]), by value reference; the event indicators depend on
/// every state and input (a superset).
fn write_model_structure<M>(
    x: &mut String,
    variables: &[Variable<M>],
    structure: &Structure,
    indicators: usize,
) {
    x.push_str("  <ModelStructure>\n");
    for (o, d) in &structure.outputs {
        unknown(x, "Output", *o, Some(d));
    }
    for &d in &structure.derivatives {
        unknown(
            x,
            "ContinuousStateDerivative",
            d,
            Some(&structure.continuous),
        );
    }
    for (i, d) in &structure.initial {
        unknown(x, "InitialUnknown", *i, Some(d));
    }
    for k in 0..indicators {
        let i = variables.len() + 1 + k;
        unknown(x, "EventIndicator", i, Some(&structure.continuous));
    }
    x.push_str("  </ModelStructure>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{METER, SECOND};
    use crate::{Check, DefaultExperiment, ModelExchange, field};

    #[derive(Default)]
    struct Toy {
        u: f64,
        y: f64,
        x: f64,
        dx: f64,
        gain: f64,
        label: String,
    }

    const INFO: ModelInfo = ModelInfo {
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(ModelExchange {
            event_indicators: 2,
            sampled: false,
        }),
        model_name: "Toy",
        model_identifier: "Toy",
        description: "toy",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        },
    };

    fn table() -> Vec<Variable<Toy>> {
        type V = Variable<Toy>;
        vec![
            V::parameter("gain", None, Check::Positive, "gain", field!(gain)),
            V::input("u", METER, "input", field!(u)),
            V::output("y", METER, "fed through", field!(y)).depends_on(&["u"]),
            V::state("x", METER, "a state", field!(x)),
            V::derivative("der(x)", SECOND, "x", "its rate", field!(dx)),
            V::string_parameter("label", "a text", field!(label)),
        ]
    }

    fn toy() -> Toy {
        Toy {
            gain: 2.5,
            label: "a & b".into(),
            ..Toy::default()
        }
    }

    #[test]
    fn fmi3_description_keeps_value_references_and_adds_time_and_indicators() {
        let xml = model_description(&INFO, &table(), &mut toy()).unwrap();
        let guid = crate::xml::guid(&INFO, &table(), &mut toy()).unwrap();
        assert!(
            xml.contains(&format!("instantiationToken=\"{guid}\"")),
            "{xml}"
        );
        // Value references are 1-based positions.
        assert!(
            xml.contains("<Float64 name=\"u\" valueReference=\"2\""),
            "{xml}"
        );
        assert!(xml.contains("derivative=\"4\""), "{xml}");
        assert!(xml.contains("<Start value=\"a &amp; b\"/>"), "{xml}");
        assert!(
            xml.contains("<Float64 name=\"time\" valueReference=\"7\" causality=\"independent\"")
        );
        assert!(xml.contains("<Float64 name=\"event_indicator[2]\" valueReference=\"9\""));
        // Dependencies by value reference: y on u and the state x.
        assert!(
            xml.contains("<Output valueReference=\"3\" dependencies=\"2 4\" dependenciesKind=\"dependent dependent\"/>"),
            "{xml}"
        );
        assert!(
            xml.contains("<ContinuousStateDerivative valueReference=\"5\" dependencies=\"2 4\"")
        );
        assert!(xml.contains("<EventIndicator valueReference=\"8\""));
    }

    #[cfg(feature = "read")]
    #[test]
    fn the_reader_reads_both_versions_alike() {
        let two = crate::read::parse(
            &crate::xml::model_description(&INFO, &table(), &mut toy()).unwrap(),
        )
        .unwrap();
        let three =
            crate::read::parse(&model_description(&INFO, &table(), &mut toy()).unwrap()).unwrap();
        assert_eq!(two.guid, three.guid);
        assert_eq!(three.event_indicators, 2);
        for (a, b) in two.variables.iter().zip(&three.variables) {
            assert_eq!(
                (
                    &a.name,
                    a.value_reference + 1,
                    a.ty,
                    &a.causality,
                    &a.start,
                    &a.unit,
                    a.derivative
                ),
                (
                    &b.name,
                    b.value_reference,
                    b.ty,
                    &b.causality,
                    &b.start,
                    &b.unit,
                    b.derivative
                )
            );
        }
        assert_eq!(three.variables.last().unwrap().name, "event_indicator[2]");
        assert_eq!(two.outputs, three.outputs);
        assert_eq!(two.initial_unknowns, three.initial_unknowns);
    }
}
