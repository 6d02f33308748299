//! Whether an FMU from anywhere (Simulink, Modelica, pythonfmu, a `quadfmu new` crate) can
//! stand in for a controller, and swapping it into a system: every port that does not
//! match is named in one message, before any run.
//!
//! A drop-in controller has the outputs `omega_cmd[1]` … `omega_cmd[4]` (Real, rad/s: the
//! plant's inputs) and only inputs the system can feed: each one an output of the same
//! name of another component (the Trajectory's references, the Quadrotor's state).
//! Everything else (`u1..u4`, `phi_des`, `theta_des`, parameters) is optional.

use std::path::Path;

use anyhow::{Result, anyhow, bail};
use cosim::ssp;
use model_description::read::{ModelDescription, VarType};

/// The outputs every controller must have: the bus's RotorCommand.
pub const REQUIRED: [&str; 4] = bus::ROTOR_COMMAND_NAMES;

fn read(fmu: &Path) -> Result<ModelDescription> {
    model_description::read::from_fmu(fmu).map_err(|e| anyhow!("{}: {e}", fmu.display()))
}

/// What is wrong with the required outputs and the interface (Co-Simulation unless the
/// system integrates it).
fn own_mismatches(md: &ModelDescription, model_exchange: bool) -> Vec<String> {
    let mut wrong = Vec::new();
    if model_exchange && md.model_exchange.is_none() {
        wrong.push("the system runs it as Model Exchange, which it is not".into());
    }
    if !model_exchange && md.co_simulation.is_none() {
        wrong.push("it is not a Co-Simulation FMU".into());
    }
    let missing: Vec<&str> = REQUIRED
        .iter()
        .copied()
        .filter(|name| md.variable(name).is_none())
        .collect();
    if !missing.is_empty() {
        wrong.push(format!("no output {}", missing.join(", ")));
    }
    for v in REQUIRED.iter().filter_map(|name| md.variable(name)) {
        if v.causality != model_description::Causality::Output {
            wrong.push(format!("{} is {}, not an output", v.name, v.causality));
        } else if v.ty != VarType::Real {
            wrong.push(format!("{} is {}, not Real", v.name, v.ty.name()));
        }
    }
    wrong
}

/// The outputs named `name` among `sources` (component name, its model description).
fn sources_of<'a>(
    name: &str,
    sources: &[(&'a str, &'a ModelDescription)],
) -> Vec<(&'a str, &'a model_description::read::ScalarVariable)> {
    sources
        .iter()
        .filter_map(|(c, md)| {
            md.variable(name)
                .filter(|v| v.causality == model_description::Causality::Output)
                .map(|v| (*c, v))
        })
        .collect()
}

/// Why the input `v` cannot be fed by name from `sources`, if it cannot.
fn input_mismatch(
    v: &model_description::read::ScalarVariable,
    sources: &[(&str, &ModelDescription)],
) -> Option<String> {
    let found = sources_of(&v.name, sources);
    match found.as_slice() {
        [] => {
            let names: Vec<&str> = sources.iter().map(|(c, _)| *c).collect();
            Some(format!(
                "input {}: no output of that name in {}",
                v.name,
                names.join(" or ")
            ))
        }
        [(c, s)] if s.ty != v.ty => Some(format!(
            "input {} is {}, but {c}'s output {} is {}",
            v.name,
            v.ty.name(),
            s.name,
            s.ty.name()
        )),
        [_] => None,
        many => {
            let names: Vec<&str> = many.iter().map(|(c, _)| *c).collect();
            Some(format!(
                "input {}: {} all have an output of that name (which one is meant?)",
                v.name,
                names.join(", ")
            ))
        }
    }
}

fn refusal(fmu: &Path, wrong: &[String]) -> anyhow::Error {
    anyhow!(
        "{} is not a drop-in controller: {} (the ports: docs/your-controller.md)",
        fmu.display(),
        wrong.join("; ")
    )
}

/// Checks that `fmu` can fly between the Trajectory and the Quadrotor (`quadfmu compare
/// --controller`): the required outputs, and every input fed by an output of the same
/// name of one of them. Every mismatch in one error.
pub fn check(fmu: &Path, trajectory: &ModelDescription, plant: &ModelDescription) -> Result<()> {
    let md = read(fmu)?;
    let sources = [("Trajectory", trajectory), ("Quadrotor", plant)];
    let mut wrong = own_mismatches(&md, false);
    for v in md
        .variables
        .iter()
        .filter(|v| v.causality == model_description::Causality::Input)
    {
        wrong.extend(input_mismatch(v, &sources));
    }
    if wrong.is_empty() {
        Ok(())
    } else {
        Err(refusal(fmu, &wrong))
    }
}

/// `quadfmu run --controller FMU`: the FMU replaces the component `controller` of
/// `system`. The system's connections into it stay where it has the input (the others
/// are dropped: it does not read them); those out of it must find their output. An
/// input no connection feeds is connected by name to another component's output (as
/// `quadfmu-package ssp` wires). Parameter values the system binds to variables it lacks
/// are dropped. Returns notes of what changed; every mismatch in one error.
pub fn swap_into(system: &mut ssp::System, fmu: &Path) -> Result<Vec<String>> {
    const NAME: &str = "controller";
    let md = read(fmu)?;
    let Some(component) = system.component(NAME) else {
        let names: Vec<&str> = system.components.iter().map(|c| c.name.as_str()).collect();
        bail!(
            "--controller replaces the component named controller; the system's are {}",
            names.join(", ")
        );
    };
    let model_exchange = component.model_exchange;
    let others: Vec<(String, ModelDescription)> = system
        .components
        .iter()
        .filter(|c| c.name != NAME)
        .map(|c| Ok((c.name.clone(), read(&c.fmu)?)))
        .collect::<Result<_>>()?;
    let sources: Vec<(&str, &ModelDescription)> =
        others.iter().map(|(n, md)| (n.as_str(), md)).collect();
    let mine = |e: &ssp::End| e.element.as_deref() == Some(NAME);

    let mut wrong = own_mismatches(&md, model_exchange);
    let mut notes = Vec::new();
    for c in system.connections.iter().filter(|c| mine(&c.from)) {
        let ok = md
            .variable(&c.from.connector)
            .is_some_and(|v| v.causality == model_description::Causality::Output);
        if !ok && !REQUIRED.contains(&c.from.connector.as_str()) {
            wrong.push(format!(
                "no output {}, which the system connects to {} ({})",
                c.from.connector, c.to, c.at
            ));
        }
    }
    let (kept, dropped): (Vec<_>, Vec<_>) = std::mem::take(&mut system.connections)
        .into_iter()
        .partition(|c| {
            !mine(&c.to)
                || md
                    .variable(&c.to.connector)
                    .is_some_and(|v| v.causality == model_description::Causality::Input)
        });
    system.connections = kept;
    if !dropped.is_empty() {
        let names: Vec<String> = dropped.iter().map(|c| c.to.connector.clone()).collect();
        notes.push(format!(
            "{} has no input {}: the system's connections to them are left out",
            fmu.display(),
            names.join(", ")
        ));
    }
    let mut added = Vec::new();
    for v in md
        .variables
        .iter()
        .filter(|v| v.causality == model_description::Causality::Input)
    {
        let fed = system
            .connections
            .iter()
            .any(|c| mine(&c.to) && c.to.connector == v.name);
        if fed {
            continue;
        }
        match input_mismatch(v, &sources) {
            Some(why) => wrong.push(why),
            None => {
                let (from, _) = sources_of(&v.name, &sources)[0];
                added.push(format!("{from}.{}", v.name));
                system.connections.push(ssp::Connection {
                    from: ssp::End {
                        element: Some(from.to_string()),
                        connector: v.name.clone(),
                    },
                    to: ssp::End {
                        element: Some(NAME.to_string()),
                        connector: v.name.clone(),
                    },
                    transformation: None,
                    suppress_unit_conversion: false,
                    at: format!("--controller {}", fmu.display()),
                });
            }
        }
    }
    if !wrong.is_empty() {
        return Err(refusal(fmu, &wrong));
    }
    if !added.is_empty() {
        notes.push(format!(
            "controller's inputs connected by name: {}",
            added.join(", ")
        ));
    }
    let before = system.parameters.len();
    system.parameters.retain(|p| {
        p.target.element.as_deref() != Some(NAME) || md.variable(&p.target.connector).is_some()
    });
    if system.parameters.len() < before {
        notes.push(format!(
            "{} parameter value(s) the system gives its controller are left out: {} lacks them",
            before - system.parameters.len(),
            fmu.display()
        ));
    }
    system.replace_fmu(NAME, fmu)?;
    // The SSD's connectors described the FMU it had.
    if let Some(c) = system.components.iter_mut().find(|c| c.name == NAME) {
        c.connectors.clear();
    }
    Ok(notes)
}
