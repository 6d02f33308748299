//! `modelDescription.xml` for FMI 2.0 Co-Simulation (and Model Exchange, for a model that
//! declares continuous states), generated from the variable table.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use crate::units::DisplayUnit;
use crate::variable::{Dependencies, Kind, Role, Variable, format_real};
use crate::{GENERATION_TOOL, LOG_CATEGORIES, ModelInfo, Unit};

const GUID_PLACEHOLDER: &str = "@GUID@";

/// The complete modelDescription.xml. `defaults` is a freshly constructed model: its field
/// values are the start values. Fails when the table's dependencies are inconsistent.
pub fn model_description<M>(
    info: &ModelInfo,
    variables: &[Variable<M>],
    defaults: &mut M,
) -> Result<String, String> {
    let body = render(info, variables, defaults)?;
    let guid = guid_of(&body);
    Ok(body.replace(GUID_PLACEHOLDER, &guid))
}

/// The GUID: a digest of the description's content, so it changes exactly when the
/// interface or a default changes.
pub fn guid<M>(
    info: &ModelInfo,
    variables: &[Variable<M>],
    defaults: &mut M,
) -> Result<String, String> {
    Ok(guid_of(&render(info, variables, defaults)?))
}

fn guid_of(body: &str) -> String {
    let d = Sha256::digest(body.as_bytes());
    let h: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// Escapes text for use inside a double-quoted XML attribute.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            _ => out.push(c),
        }
    }
    out
}

fn render<M>(
    info: &ModelInfo,
    variables: &[Variable<M>],
    defaults: &mut M,
) -> Result<String, String> {
    let dependencies = Dependencies::of(variables)?;
    let states = states_of(variables, info)?;
    let mut x = String::new();
    let e = escape;
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{GUID_PLACEHOLDER}\" \
         description=\"{}\" generationTool=\"{}\" variableNamingConvention=\"structured\" \
         numberOfEventIndicators=\"{}\">",
        e(info.model_name),
        e(info.description),
        e(GENERATION_TOOL),
        info.model_exchange.map_or(0, |m| m.event_indicators)
    );
    if info.model_exchange.is_some() {
        let _ = writeln!(
            x,
            "  <ModelExchange modelIdentifier=\"{}\" needsExecutionTool=\"false\" \
             completedIntegratorStepNotNeeded=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
             canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"{state}\" \
             canSerializeFMUstate=\"{state}\" providesDirectionalDerivative=\"{}\"/>",
            e(info.model_identifier),
            info.directional_derivatives,
            state = info.fmu_state,
        );
    }
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"{state}\" canSerializeFMUstate=\"{state}\" \
         providesDirectionalDerivative=\"{}\"/>",
        e(info.model_identifier),
        info.directional_derivatives,
        state = info.fmu_state,
    );

    write_units(&mut x, variables);
    write_type_definitions(&mut x, variables);

    write_log_categories_and_experiment(&mut x, info, "fmi2");

    x.push_str("  <ModelVariables>\n");
    for (i, v) in variables.iter().enumerate() {
        write_variable(&mut x, i, v, defaults, states.state_of(i));
    }
    x.push_str("  </ModelVariables>\n");

    write_model_structure(&mut x, &Structure::of(variables, &dependencies, &states));
    x.push_str("</fmiModelDescription>\n");
    Ok(x)
}

/// `<LogCategories>` (the status names as the FMI version `prefix` spells them: fmi2, fmi3)
/// and `<DefaultExperiment>`, alike in FMI 2.0 and 3.0.
pub(crate) fn write_log_categories_and_experiment(x: &mut String, info: &ModelInfo, prefix: &str) {
    x.push_str("  <LogCategories>\n");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            escape(&description.replace("fmi2", prefix))
        );
    }
    x.push_str("  </LogCategories>\n");
    let d = info.default_experiment;
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        format_real(d.start_time),
        format_real(d.stop_time),
        format_real(d.step_size)
    );
}

/// Each unit once, with the display units of every variant of it the table uses (e.g.
/// rad/s shown as deg/s for rates and as rpm for rotor speeds).
pub(crate) fn used_units<M>(variables: &[Variable<M>]) -> Vec<(Unit, Vec<DisplayUnit>)> {
    let mut units: Vec<(Unit, Vec<DisplayUnit>)> = Vec::new();
    for v in variables {
        let Kind::Real { unit: Some(u), .. } = v.kind else {
            continue;
        };
        let at = match units.iter().position(|(k, _)| k.name == u.name) {
            Some(i) => i,
            None => {
                units.push((u, Vec::new()));
                units.len() - 1
            }
        };
        for d in u.displays {
            if !units[at].1.iter().any(|k| k.name == d.name) {
                units[at].1.push(*d);
            }
        }
    }
    units
}

fn write_units<M>(x: &mut String, variables: &[Variable<M>]) {
    write_unit_list(x, used_units(variables));
}

/// `<UnitDefinitions>` of `units` (the same element in FMI 2.0 and 3.0).
pub(crate) fn write_unit_list(x: &mut String, units: Vec<(Unit, Vec<DisplayUnit>)>) {
    if units.is_empty() {
        return;
    }
    x.push_str("  <UnitDefinitions>\n");
    for (u, displays) in units {
        let mut base = String::new();
        let exponents = [
            ("kg", u.kg),
            ("m", u.m),
            ("s", u.s),
            ("A", u.a),
            ("rad", u.rad),
        ];
        for (symbol, exp) in exponents {
            if exp != 0 {
                let _ = write!(base, " {symbol}=\"{exp}\"");
            }
        }
        if u.factor != 1.0 {
            let _ = write!(base, " factor=\"{}\"", format_real(u.factor));
        }
        let _ = write!(x, "    <Unit name=\"{}\">", escape(u.name));
        if u.si {
            let _ = write!(x, "<BaseUnit{base}/>");
        }
        for d in displays {
            let _ = write!(
                x,
                "<DisplayUnit name=\"{}\" factor=\"{}\"",
                escape(d.name),
                format_real(d.factor)
            );
            if d.offset != 0.0 {
                let _ = write!(x, " offset=\"{}\"", format_real(d.offset));
            }
            x.push_str("/>");
        }
        x.push_str("</Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n");
}

fn write_type_definitions<M>(x: &mut String, variables: &[Variable<M>]) {
    let mut seen: Vec<&str> = Vec::new();
    for v in variables {
        if let Kind::Enumeration { ty, .. } = v.kind {
            if seen.contains(&ty.name) {
                continue;
            }
            if seen.is_empty() {
                x.push_str("  <TypeDefinitions>\n");
            }
            seen.push(ty.name);
            let _ = writeln!(x, "    <SimpleType name=\"{}\">", escape(ty.name));
            x.push_str("      <Enumeration>\n");
            for item in ty.items {
                let _ = writeln!(
                    x,
                    "        <Item name=\"{}\" value=\"{}\" description=\"{}\"/>",
                    escape(item.name),
                    item.value,
                    escape(item.description)
                );
            }
            x.push_str("      </Enumeration>\n    </SimpleType>\n");
        }
    }
    if !seen.is_empty() {
        x.push_str("  </TypeDefinitions>\n");
    }
}

/// The continuous states and their derivatives (positions in the table).
pub(crate) struct States {
    pub states: Vec<usize>,
    /// (derivative, its state).
    pub derivatives: Vec<(usize, usize)>,
}

impl States {
    /// The state that table entry `i` is the derivative of, if it is one.
    pub(crate) fn state_of(&self, i: usize) -> Option<usize> {
        self.derivatives
            .iter()
            .find(|(d, _)| *d == i)
            .map(|(_, s)| *s)
    }
}

/// Checks that a Model Exchange model declares each state's derivative once, and that
/// only such a model declares states.
pub(crate) fn states_of<M>(variables: &[Variable<M>], info: &ModelInfo) -> Result<States, String> {
    let states: Vec<usize> = (0..variables.len())
        .filter(|&i| variables[i].role == Role::State)
        .collect();
    let mut derivatives = Vec::new();
    for (i, v) in variables.iter().enumerate() {
        if let Role::Derivative(of) = v.role {
            let s = states
                .iter()
                .copied()
                .find(|&s| variables[s].name == of)
                .ok_or_else(|| {
                    format!("{} is the derivative of {of}, which is not a state", v.name)
                })?;
            if derivatives.iter().any(|&(_, t)| t == s) {
                return Err(format!("{of} has two derivatives"));
            }
            derivatives.push((i, s));
        }
    }
    if derivatives.len() != states.len() {
        return Err(format!(
            "{} states but {} derivatives: every state needs one",
            states.len(),
            derivatives.len()
        ));
    }
    if info.model_exchange.is_none() && !states.is_empty() {
        return Err("the table declares states, but the model is not Model Exchange".into());
    }
    Ok(States {
        states,
        derivatives,
    })
}

fn write_variable<M>(
    x: &mut String,
    index: usize,
    v: &Variable<M>,
    defaults: &mut M,
    derivative_of: Option<usize>,
) {
    let _ = write!(
        x,
        "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{index}\" \
         description=\"{}\" causality=\"{}\" variability=\"{}\"",
        index + 1,
        escape(&v.name),
        escape(v.description),
        v.causality.as_str(),
        v.variability.as_str()
    );
    if let Some(initial) = v.initial() {
        let _ = write!(x, " initial=\"{initial}\"");
    }
    x.push_str(">\n      ");
    let start = if v.has_start() {
        format!(" start=\"{}\"", escape(&v.value_text(defaults)))
    } else {
        String::new()
    };
    match &v.kind {
        Kind::Real {
            unit,
            display_unit,
            check,
            ..
        } => {
            x.push_str("<Real");
            if let Some(u) = unit {
                let _ = write!(x, " unit=\"{}\"", escape(u.name));
            }
            if let Some(d) = display_unit {
                let _ = write!(x, " displayUnit=\"{}\"", escape(d));
            }
            write_bounds(x, check.bounds());
            if let Some(s) = derivative_of {
                let _ = write!(x, " derivative=\"{}\"", s + 1);
            }
            let _ = writeln!(x, "{start}/>");
        }
        Kind::Integer { check, .. } => {
            x.push_str("<Integer");
            let (min, max) = check.bounds();
            if let Some(min) = min {
                let _ = write!(x, " min=\"{}\"", min as i64);
            }
            if let Some(max) = max {
                let _ = write!(x, " max=\"{}\"", max as i64);
            }
            let _ = writeln!(x, "{start}/>");
        }
        Kind::Boolean { .. } => {
            let _ = writeln!(x, "<Boolean{start}/>");
        }
        Kind::String { .. } => {
            let _ = writeln!(x, "<String{start}/>");
        }
        Kind::Enumeration { ty, .. } => {
            let _ = writeln!(
                x,
                "<Enumeration declaredType=\"{}\"{start}/>",
                escape(ty.name)
            );
        }
    }
    x.push_str("    </ScalarVariable>\n");
}

pub(crate) fn write_bounds(x: &mut String, (min, max): (Option<f64>, Option<f64>)) {
    if let Some(min) = min {
        let _ = write!(x, " min=\"{}\"", format_real(min));
    }
    if let Some(max) = max {
        let _ = write!(x, " max=\"{}\"", format_real(max));
    }
}

fn unknown_list(x: &mut String, section: &str, list: &[(usize, Vec<usize>)]) {
    if list.is_empty() {
        return;
    }
    let _ = writeln!(x, "    <{section}>");
    for (i, deps) in list {
        unknown(x, *i, deps);
    }
    let _ = writeln!(x, "    </{section}>");
}

fn unknown(x: &mut String, i: usize, deps: &[usize]) {
    let indices: Vec<String> = deps.iter().map(|d| (d + 1).to_string()).collect();
    let _ = write!(
        x,
        "      <Unknown index=\"{}\" dependencies=\"{}\"",
        i + 1,
        indices.join(" ")
    );
    if !deps.is_empty() {
        let kinds = vec!["dependent"; deps.len()].join(" ");
        let _ = write!(x, " dependenciesKind=\"{kinds}\"");
    }
    x.push_str("/>\n");
}

/// The unknowns of `<ModelStructure>` with what each depends on (0-based table positions),
/// the same in FMI 2.0 and 3.0: outputs with the inputs they depend on directly; the
/// initial unknowns (the same outputs) with every known they depend on in Initialization
/// Mode — both exact, from the table. A Model Exchange model's outputs also depend on the
/// continuous states — all of them listed, a superset: the table does not say which — its
/// derivatives on every state and input, and its states and derivatives are initial
/// unknowns that depend on every input and parameter (also supersets).
pub(crate) struct Structure {
    pub outputs: Vec<(usize, Vec<usize>)>,
    /// In table order, each on `continuous`.
    pub derivatives: Vec<usize>,
    /// The states and the inputs, sorted.
    pub continuous: Vec<usize>,
    /// In table order.
    pub initial: Vec<(usize, Vec<usize>)>,
}

impl Structure {
    pub(crate) fn of<M>(variables: &[Variable<M>], deps: &Dependencies, states: &States) -> Self {
        let of = |c: &[crate::Causality]| -> Vec<usize> {
            (0..variables.len())
                .filter(|&i| c.contains(&variables[i].causality))
                .collect()
        };
        let inputs = of(&[crate::Causality::Input]);
        let knowns = of(&[crate::Causality::Input, crate::Causality::Parameter]);
        let outputs = deps
            .outputs
            .iter()
            .map(|(o, on)| {
                let mut d: Vec<usize> = on.iter().chain(&states.states).copied().collect();
                d.sort_unstable();
                (*o, d)
            })
            .collect();
        let mut derivatives: Vec<usize> = states.derivatives.iter().map(|(d, _)| *d).collect();
        derivatives.sort_unstable();
        let mut continuous: Vec<usize> = states.states.iter().chain(&inputs).copied().collect();
        continuous.sort_unstable();
        let mut initial: Vec<(usize, Vec<usize>)> = deps.initial.clone();
        initial.extend(states.states.iter().map(|&s| (s, knowns.clone())));
        initial.extend(states.derivatives.iter().map(|&(d, _)| (d, knowns.clone())));
        initial.sort_by_key(|(i, _)| *i);
        Structure {
            outputs,
            derivatives,
            continuous,
            initial,
        }
    }
}

/// `<ModelStructure>` with FMI 2.0's 1-based indices.
fn write_model_structure(x: &mut String, structure: &Structure) {
    x.push_str("  <ModelStructure>\n");
    unknown_list(x, "Outputs", &structure.outputs);
    if !structure.derivatives.is_empty() {
        x.push_str("    <Derivatives>\n");
        for &d in &structure.derivatives {
            unknown(x, d, &structure.continuous);
        }
        x.push_str("    </Derivatives>\n");
    }
    unknown_list(x, "InitialUnknowns", &structure.initial);
    x.push_str("  </ModelStructure>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{METER, RADIAN, SECOND};
    use crate::{Check, DefaultExperiment, field};

    #[derive(Default)]
    struct Toy {
        u: f64,
        y: f64,
        held: f64,
        gain: f64,
        angle: f64,
    }

    const INFO: ModelInfo = ModelInfo {
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: None,
        model_name: "Toy",
        model_identifier: "Toy",
        description: "a <toy> & \"test\"",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        },
    };

    type V = Variable<Toy>;

    fn table() -> Vec<V> {
        vec![
            V::parameter("gain", None, Check::Positive, "gain", field!(gain)),
            V::input("u", METER, "input", field!(u)),
            V::output("y", METER, "fed through", field!(y))
                .depends_on(&["u"])
                .initially_depends_on(&["gain"]),
            V::output("held", SECOND, "not fed through", field!(held)),
            V::output("angle", RADIAN, "an angle", field!(angle)),
        ]
    }

    fn toy() -> Toy {
        Toy {
            gain: 2.5,
            ..Toy::default()
        }
    }

    #[test]
    fn model_structure_uses_one_based_indices_and_declares_dependencies() {
        let xml = model_description(&INFO, &table(), &mut toy()).unwrap();
        assert!(
            xml.contains(
                "<Outputs>\n      <Unknown index=\"3\" dependencies=\"2\" dependenciesKind=\"dependent\"/>"
            ),
            "{xml}"
        );
        assert!(
            xml.contains("<Unknown index=\"4\" dependencies=\"\"/>"),
            "{xml}"
        );
        assert!(
            xml.contains(
                "<InitialUnknowns>\n      <Unknown index=\"3\" dependencies=\"1 2\" dependenciesKind=\"dependent dependent\"/>"
            ),
            "{xml}"
        );
        assert!(xml.contains("<Unit name=\"rad\"><BaseUnit rad=\"1\"/><DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/></Unit>"), "{xml}");
        assert!(
            xml.contains("<Real unit=\"rad\" displayUnit=\"deg\"/>"),
            "{xml}"
        );
        assert!(xml.contains("description=\"a &lt;toy&gt; &amp; &quot;test&quot;\""));
        assert!(xml.contains("<Real min=\"0.0\" start=\"2.5\"/>"), "{xml}");
        assert!(xml.contains("<Unit name=\"m\"><BaseUnit m=\"1\"/></Unit>"));
    }

    #[test]
    fn inconsistent_dependencies_are_refused() {
        let mut t = table();
        t[2].depends_on = &["gain"];
        let err = model_description(&INFO, &t, &mut toy()).unwrap_err();
        assert_eq!(err, "y depends on gain, a parameter; only input can be");
        t[2].depends_on = &["nope"];
        let err = model_description(&INFO, &t, &mut toy()).unwrap_err();
        assert_eq!(err, "y depends on nope, which is not a variable");
    }

    #[test]
    fn guid_follows_the_content() {
        let a = guid(&INFO, &table(), &mut toy()).unwrap();
        assert_eq!(a, guid(&INFO, &table(), &mut toy()).unwrap());
        assert_eq!(a.len(), 38);
        let mut other = toy();
        other.gain = 3.0;
        assert_ne!(a, guid(&INFO, &table(), &mut other).unwrap());
        assert!(
            model_description(&INFO, &table(), &mut toy())
                .unwrap()
                .contains(&format!("guid=\"{a}\""))
        );
    }
}
