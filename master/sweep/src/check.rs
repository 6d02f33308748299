//! Start values checked against a system before anything runs: that each
//! `instance.variable` names a parameter or input of a component, and that each value
//! fits its type. What the master would refuse in the first run (and again in every run
//! of a campaign) is refused once, up front, with the names the user may have meant.
//! `quadfmu run --set` and `quadfmu sweep` share it.

use std::path::Path;

use model_description::read::{ModelDescription, ScalarVariable, VarType};
use model_description::{Causality, Variability};

use crate::campaign::{Axis, Campaign, Sampler};

/// A command line or campaign that cannot run as written (`quadfmu` exits with 2).
#[derive(Debug)]
pub struct Refused(pub String);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Refused {}

impl Refused {
    /// An error's whole chain as one refusal.
    pub fn from_error(e: &anyhow::Error) -> Refused {
        Refused(format!("{e:#}"))
    }
}

/// A system's components: (instance name, its modelDescription).
pub type Components<'a> = [(&'a str, &'a ModelDescription)];

fn settable(v: &ScalarVariable) -> bool {
    (v.causality == Causality::Parameter && v.variability != Variability::Constant)
        || v.causality == Causality::Input
}

/// How far apart two names are for a typo: Damerau–Levenshtein, ignoring case.
fn distance(a: &str, b: &str) -> usize {
    strsim::damerau_levenshtein(&a.to_lowercase(), &b.to_lowercase())
}

/// The lowercase words of a text (letters and digits).
fn words(text: &str) -> Vec<String> {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// Up to three of `candidates` (name, description) a user who typed `wanted` may have
/// meant: first names within a typo's distance (closest first), then names whose
/// description has a word of `wanted` (`mass` finds `m`, "Mass"), earliest word first.
pub fn suggestions<'a>(wanted: &str, candidates: &[(&'a str, Option<&'a str>)]) -> Vec<&'a str> {
    let near = (wanted.chars().count() / 3).max(1);
    let mut typos: Vec<(usize, &str)> = candidates
        .iter()
        .map(|(name, _)| (distance(wanted, name), *name))
        .filter(|(d, _)| *d <= near)
        .collect();
    typos.sort();
    let asked: Vec<String> = words(wanted).into_iter().filter(|w| w.len() >= 3).collect();
    let mut described: Vec<(usize, &str)> = candidates
        .iter()
        .filter_map(|(name, description)| {
            let at = words(description.unwrap_or_default())
                .iter()
                .position(|w| asked.contains(w))?;
            Some((at, *name))
        })
        .collect();
    described.sort();
    let mut out: Vec<&str> = Vec::new();
    for (_, name) in typos.into_iter().chain(described) {
        if !out.contains(&name) && out.len() < 3 {
            out.push(name);
        }
    }
    out
}

/// " (did you mean `m` (Mass)?)" for `names`, or "".
fn did_you_mean(names: &[&str], describe: impl Fn(&str) -> Option<String>) -> String {
    if names.is_empty() {
        return String::new();
    }
    let shown: Vec<String> = names
        .iter()
        .map(|n| match describe(n) {
            Some(d) => format!("`{n}` ({})", brief(&d)),
            None => format!("`{n}`"),
        })
        .collect();
    format!(" (did you mean {}?)", shown.join(" or "))
}

/// A description cut to about six words, enough to recognise a variable by.
fn brief(description: &str) -> String {
    let words: Vec<&str> = description.split_whitespace().collect();
    if words.len() <= 7 {
        return words.join(" ");
    }
    format!("{} …", words[..6].join(" "))
}

/// What follows "has no variable NAME": the settable variables of `among` closest to
/// it (" (did you mean …?)"), or, when none is close, all of them.
fn closest_variables(variable: &str, among: &[&ScalarVariable]) -> String {
    let candidates: Vec<(&str, Option<&str>)> = among
        .iter()
        .filter(|v| settable(v))
        .map(|v| (v.name.as_str(), v.description.as_deref()))
        .collect();
    let names = suggestions(variable, &candidates);
    if names.is_empty() {
        let all: Vec<&str> = candidates.iter().map(|(n, _)| *n).collect();
        return format!("; the parameters and inputs: {}", all.join(", "));
    }
    did_you_mean(&names, |n| {
        candidates
            .iter()
            .find(|(c, _)| *c == n)
            .and_then(|(_, d)| d.map(str::to_string))
    })
}

/// The variable `variable` of `md`, or the elements of the array of that name (FMI 3.0).
fn named<'a>(md: &'a ModelDescription, variable: &str) -> Vec<&'a ScalarVariable> {
    match md.variable(variable) {
        Some(v) => vec![v],
        None => md
            .elements_of(variable)
            .into_iter()
            .map(|i| &md.variables[i])
            .collect(),
    }
}

/// How a message names `instance.variable` (an FMU run alone: `variable`).
fn label(instance: &str, variable: &str) -> String {
    if instance.is_empty() {
        variable.to_string()
    } else {
        format!("{instance}.{variable}")
    }
}

/// The variables `instance.variable` sets — `*`: every component's of that name; no
/// instance: the one component of an FMU run alone; an array's name: each of its
/// elements — or why it names none that can be set.
pub fn targets<'a>(
    components: &Components<'a>,
    instance: &str,
    variable: &str,
) -> Result<Vec<(&'a str, &'a ScalarVariable)>, String> {
    let label = label(instance, variable);
    let found: Vec<(&str, &ScalarVariable)> = if instance == "*" {
        let found: Vec<_> = components
            .iter()
            .flat_map(|(name, md)| named(md, variable).into_iter().map(move |v| (*name, v)))
            .collect();
        if found.is_empty() {
            let all: Vec<&ScalarVariable> = components
                .iter()
                .flat_map(|(_, md)| &md.variables)
                .collect();
            return Err(format!(
                "{label}: no component has a variable {variable}{}",
                closest_variables(variable, &all)
            ));
        }
        found
    } else {
        let alone = instance.is_empty() && components.len() == 1;
        let Some((name, md)) = components.iter().find(|(n, _)| *n == instance || alone) else {
            let names: Vec<&str> = components.iter().map(|(n, _)| *n).collect();
            let close = suggestions(
                instance,
                &names.iter().map(|n| (*n, None)).collect::<Vec<_>>(),
            );
            return Err(format!(
                "{label}: there is no component named {instance}{}; the system's components are {}",
                did_you_mean(&close, |_| None),
                names.join(", ")
            ));
        };
        let found = named(md, variable);
        if found.is_empty() {
            let all: Vec<&ScalarVariable> = md.variables.iter().collect();
            return Err(format!(
                "{label}: {name} has no variable {variable}{}",
                closest_variables(variable, &all)
            ));
        }
        found.into_iter().map(|v| (*name, v)).collect()
    };
    for (owner, v) in &found {
        if v.causality == Causality::StructuralParameter {
            return Err(format!(
                "{label}: {owner}.{} is a structural parameter; this master keeps structural \
                 parameters at their start values",
                v.name
            ));
        }
        if !settable(v) {
            return Err(format!(
                "{label}: cannot be set, it is {} {} {} (only parameters and inputs can)",
                if v.variability
                    .as_str()
                    .starts_with(['a', 'e', 'i', 'o', 'u'])
                {
                    "an"
                } else {
                    "a"
                },
                v.variability,
                v.causality
            ));
        }
    }
    Ok(found)
}

/// `instance.variable = text`: the variables exist, can be set and take the text (an
/// array: one value per element, separated by spaces, in row-major order).
pub fn start_value(
    components: &Components,
    instance: &str,
    variable: &str,
    text: &str,
) -> Result<(), String> {
    let label = label(instance, variable);
    let found = targets(components, instance, variable)?;
    let mut owners: Vec<&str> = found.iter().map(|(o, _)| *o).collect();
    owners.dedup();
    for owner in owners {
        let vs: Vec<&ScalarVariable> = found
            .iter()
            .filter(|(o, _)| *o == owner)
            .map(|(_, v)| *v)
            .collect();
        // The array's name (not one element's) gives every element a value.
        let array = vs.len() > 1 || vs[0].name != variable;
        let texts: Vec<&str> = if array {
            if vs[0].ty == VarType::String {
                return Err(format!(
                    "{label}: an array of strings is set element by element ({variable}[1]=…)"
                ));
            }
            text.split_whitespace().collect()
        } else {
            vec![text]
        };
        if texts.len() != vs.len() {
            return Err(format!(
                "{label}: the array has {} elements, the value gives {} (separate them by \
                 spaces, in row-major order)",
                vs.len(),
                texts.len()
            ));
        }
        for (v, t) in vs.into_iter().zip(texts) {
            cosim::slave::parse_value(v, t).map_err(|why| {
                format!("{label}: {why} ({owner}.{} is {})", v.name, type_name(v))
            })?;
        }
    }
    Ok(())
}

/// "a Real", "an Integer", "an Enumeration (seed, rigid_body)".
pub fn type_name(v: &ScalarVariable) -> String {
    let article = if matches!(v.ty, VarType::Integer | VarType::Enumeration) {
        "an"
    } else {
        "a"
    };
    let items = if v.items.is_empty() {
        String::new()
    } else {
        let names: Vec<&str> = v.items.iter().map(|(n, _)| n.as_str()).collect();
        format!(" of {}", names.join(", "))
    };
    format!("{article} {}{items}", v.ty.name())
}

/// What a campaign sets, grids and draws, against the system's components: every name
/// a settable variable, every grid value of its type, every distribution one whose draws
/// the variable takes. All problems at once.
pub fn campaign(c: &Campaign, components: &Components) -> Result<(), Refused> {
    let mut problems = Vec::new();
    let split = |key: &str| {
        key.split_once('.')
            .map_or(("*".to_string(), key.to_string()), |(i, v)| {
                (i.into(), v.into())
            })
    };
    for (key, value) in &c.set {
        let (instance, variable) = split(key);
        if let Err(e) = start_value(components, &instance, &variable, &value.text) {
            problems.push(e);
        }
    }
    for (key, axis) in &c.axes {
        let (instance, variable) = split(key);
        let found = match targets(components, &instance, &variable) {
            Ok(found) => found,
            Err(e) => {
                problems.push(e);
                continue;
            }
        };
        if let Err(e) = Sampler::of(axis) {
            problems.push(format!("{key}: {e}"));
            continue;
        }
        if let Some((_, v)) = found
            .iter()
            .find(|(_, v)| v.element.is_some() && v.name != variable)
        {
            let first = v.element.as_ref().map_or("", |e| e.array.as_str());
            problems.push(format!(
                "{key}: {variable} is an array; a campaign varies its elements one by one \
                 ({first}[1], …)"
            ));
            continue;
        }
        for (owner, v) in found {
            if let Some(why) = misfit(axis, v) {
                problems.push(format!(
                    "{key}: {why} ({owner}.{variable} is {})",
                    type_name(v)
                ));
                break;
            }
        }
    }
    refuse(problems, "the campaign has")
}

/// Start values as `--set` gives them: (instance, variable, text).
pub fn start_values(
    components: &Components,
    values: &[(String, String, String)],
) -> Result<(), Refused> {
    let problems = values
        .iter()
        .filter_map(|(i, v, text)| start_value(components, i, v, text).err())
        .collect();
    refuse(problems, "the start values have")
}

/// Ok for no problems; one refusal naming each (`what`: "the campaign has").
fn refuse(mut problems: Vec<String>, what: &str) -> Result<(), Refused> {
    match problems.len() {
        0 => Ok(()),
        1 => Err(Refused(problems.remove(0))),
        n => Err(Refused(format!(
            "{what} {n} problems:\n  {}",
            problems.join("\n  ")
        ))),
    }
}

/// Why the values of `axis` do not fit `v`, if they do not.
fn misfit(axis: &Axis, v: &ScalarVariable) -> Option<String> {
    match axis {
        Axis::Values(list) => list
            .iter()
            .find_map(|x| cosim::slave::parse_value(v, &x.text).err()),
        Axis::Uniform(..) | Axis::Normal(..) | Axis::LogNormal(..) => {
            (v.ty != VarType::Real).then(|| {
                let integers = if v.ty == VarType::Integer {
                    "; draw whole numbers with { integers = [low, high] }"
                } else {
                    ""
                };
                format!("its draws are Real numbers{integers}")
            })
        }
        Axis::Integers(low, high) => match v.ty {
            VarType::Real => None,
            VarType::Integer => (*low < i64::from(i32::MIN) || *high - 1 > i64::from(i32::MAX))
                .then(|| {
                    format!(
                        "integers [{low}, {high}] leaves the range of an FMI Integer ({} … {})",
                        i32::MIN,
                        i32::MAX
                    )
                }),
            _ => Some("integers draws whole numbers, for an Integer or a Real".into()),
        },
    }
}

/// The result files quadfmu writes, by extension.
pub const FORMATS: &str = ".csv, or .parquet (.pq) for Parquet";

/// Whether a results file is Parquet (`.parquet`, `.pq`) or CSV (`.csv`), by its
/// extension; any other is refused, naming `option`.
pub fn result_file(path: &Path, option: &str) -> Result<bool, Refused> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => Ok(false),
        Some("parquet" | "pq") => Ok(true),
        _ => Err(Refused(format!(
            "{option} {}: unknown kind of results file; give {FORMATS}",
            path.display()
        ))),
    }
}

/// The largest result a run (or a campaign's time series) writes without `--force`, in
/// bytes as the file's format is estimated to take it: far more than any flight one
/// means to keep, far less than a disk.
pub const LARGEST_RESULT: u64 = 10_000_000_000;

/// A result estimated at `bytes` (`what` says of what), refused above
/// [`LARGEST_RESULT`] unless `force`.
pub fn result_size(bytes: u64, what: &str, less: &str, force: bool) -> Result<(), Refused> {
    if bytes <= LARGEST_RESULT || force {
        return Ok(());
    }
    Err(Refused(format!(
        "{what} would be about {:.1} GB, more than the {:.0} GB quadfmu writes without --force; {less}",
        bytes as f64 / 1e9,
        LARGEST_RESULT as f64 / 1e9
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variable(name: &str, causality: &str, ty: VarType, description: &str) -> ScalarVariable {
        ScalarVariable {
            name: name.into(),
            value_reference: 0,
            ty,
            primitive: match ty {
                VarType::Real => model_description::read::Primitive::Float64,
                VarType::Boolean => model_description::read::Primitive::Boolean,
                VarType::String => model_description::read::Primitive::String,
                _ => model_description::read::Primitive::Int32,
            },
            causality: Causality::parse(causality).unwrap(),
            variability: if causality == "parameter" {
                Variability::Fixed
            } else {
                Variability::Continuous
            },
            start: None,
            unit: None,
            items: Vec::new(),
            derivative: None,
            element: None,
            clocks: Vec::new(),
            description: Some(description.into()),
        }
    }

    fn plant() -> ModelDescription {
        ModelDescription {
            variables: vec![
                variable(
                    "x",
                    "output",
                    VarType::Real,
                    "Position x of the centre of mass",
                ),
                variable("m", "parameter", VarType::Real, "Mass"),
                variable(
                    "x0",
                    "parameter",
                    VarType::Real,
                    "Initial x of the centre of mass",
                ),
                variable("kb", "parameter", VarType::Real, "Thrust coefficient"),
                variable("seed", "parameter", VarType::Integer, "Seed"),
            ],
            ..ModelDescription::default()
        }
    }

    fn controller() -> ModelDescription {
        ModelDescription {
            variables: vec![variable("kp_x", "parameter", VarType::Real, "Gain")],
            ..ModelDescription::default()
        }
    }

    #[test]
    fn a_name_no_component_has_gets_the_closest_ones() {
        let (p, c) = (plant(), controller());
        let system = [("plant", &p), ("controller", &c)];
        let err = targets(&system, "plant", "mass").unwrap_err();
        // By description: `m` is "Mass"; x0's "centre of mass" comes later in its text,
        // and the output `x` cannot be set, so it is not offered.
        assert_eq!(
            err,
            "plant.mass: plant has no variable mass (did you mean `m` (Mass) or `x0` (Initial x of the centre of mass)?)"
        );
        let err = targets(&system, "plant", "kbb").unwrap_err();
        assert!(
            err.contains(" (did you mean `kb` (Thrust coefficient)?)"),
            "{err}"
        );
        let err = targets(&system, "controler", "kp_x").unwrap_err();
        assert_eq!(
            err,
            "controler.kp_x: there is no component named controler (did you mean `controller`?); the system's components are plant, controller"
        );
        let err = targets(&system, "*", "kp_y").unwrap_err();
        assert!(
            err.starts_with("*.kp_y: no component has a variable kp_y (did you mean `kp_x`"),
            "{err}"
        );
        let err = targets(&system, "plant", "zzzz").unwrap_err();
        assert!(
            err.ends_with("the parameters and inputs: m, x0, kb, seed"),
            "{err}"
        );
        assert!(
            targets(&system, "plant", "x")
                .unwrap_err()
                .contains("cannot be set")
        );
        assert_eq!(targets(&system, "*", "kp_x").unwrap().len(), 1);
    }

    #[test]
    fn a_campaign_is_checked_whole_before_it_runs() {
        let (p, c) = (plant(), controller());
        let system = [("plant", &p), ("controller", &c)];
        let campaign = |text: &str| Campaign::parse(text).unwrap();
        let ok = campaign(
            "[grid]\n\"plant.m\" = [1.0, 1.2]\n[random]\n\"plant.seed\" = { integers = [0, 100] }\n\"plant.kb\" = { integers = [1, 3] }",
        );
        assert!(super::campaign(&ok, &system).is_ok());
        let err = |text: &str| super::campaign(&campaign(text), &system).unwrap_err().0;
        assert_eq!(
            err("[random]\n\"plant.seed\" = { uniform = [0, 1000] }"),
            "plant.seed: its draws are Real numbers; draw whole numbers with { integers = [low, high] } (plant.seed is an Integer)"
        );
        assert!(
            err("[grid]\n\"plant.seed\" = { linspace = [0, 10, 3] }")
                .contains("\"0.0\" is not an integer")
        );
        assert!(
            err("[random]\n\"plant.seed\" = { integers = [0, 3000000000] }")
                .contains("range of an FMI Integer")
        );
        let many = err(
            "[set]\n\"plant.mass\" = 1.5\n[grid]\n\"controler.kp_x\" = [1]\n\"plant.m\" = [\"heavy\"]",
        );
        assert!(many.starts_with("the campaign has 3 problems:\n  plant.mass: plant has no variable mass (did you mean `m`"), "{many}");
        assert!(
            many.contains("\n  controler.kp_x: there is no component named controler"),
            "{many}"
        );
        assert!(
            many.contains("\n  plant.m: \"heavy\" is not a number (plant.m is a Real)"),
            "{many}"
        );
    }

    #[test]
    fn results_say_their_format_and_stay_sane_in_size() {
        assert!(result_file(Path::new("r.csv"), "--out").is_ok());
        assert!(result_file(Path::new("r.pq"), "--out").is_ok());
        let err = result_file(Path::new("r.txt"), "--out").unwrap_err().0;
        assert_eq!(
            err,
            "--out r.txt: unknown kind of results file; give .csv, or .parquet (.pq) for Parquet"
        );
        assert!(result_size(LARGEST_RESULT, "x", "", false).is_ok());
        assert!(result_size(LARGEST_RESULT + 1, "x", "", true).is_ok());
        let err = result_size(
            10_070_000_000_000,
            "this run's results",
            "write less",
            false,
        )
        .unwrap_err()
        .0;
        assert_eq!(
            err,
            "this run's results would be about 10070.0 GB, more than the 10 GB quadfmu writes without --force; write less"
        );
    }

    #[test]
    fn a_value_must_fit_the_type() {
        let p = plant();
        let system = [("plant", &p)];
        assert!(start_value(&system, "plant", "seed", "7").is_ok());
        let err = start_value(&system, "plant", "seed", "7.5").unwrap_err();
        assert!(
            err.contains("is not an integer") && err.contains("an Integer"),
            "{err}"
        );
        assert!(start_value(&system, "plant", "m", "heavy").is_err());
    }
}
