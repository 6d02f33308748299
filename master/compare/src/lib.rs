//! `quadfmu compare`: a comparative study in one call. Every controller flies every
//! trajectory under every plant condition, each combination a run of the native master
//! on a system wired by name (Trajectory → controller → Quadrotor), all in parallel in
//! one process (rayon); the metrics of each run go into one table per trajectory, a CSV
//! and, for the nominal plant, plots of the tracking. With a course (`--world`) every
//! system has a World too, which reports each run's collisions and clearance, and with
//! `--avoid` an Avoidance filter between the trajectory and the controller.
//!
//! - [`study`]: what to compare (controllers, trajectories, conditions) and how names parse;
//! - [`dropin`]: whether an FMU from anywhere has the controller ports, and swapping one in;
//! - [`flight`]: one run and its metrics;
//! - [`report`]: the tables, the CSV and the Markdown report;
//! - [`plot`]: the PNG plots.

pub mod dropin;
pub mod flight;
pub mod plot;
pub mod report;
pub mod study;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use rayon::prelude::*;

pub use flight::{Flight, Metrics};
pub use study::{Condition, Study, TrajectoryKind};

/// One combination and how it went (`Err` holds why the run failed; the study goes on).
pub struct Outcome {
    pub controller: String,
    pub trajectory: TrajectoryKind,
    pub condition: Condition,
    pub flight: Result<Flight, String>,
}

/// Everything a study produced, in the order controllers × trajectories × conditions.
pub struct Results {
    pub study: Study,
    pub outcomes: Vec<Outcome>,
}

/// The systems of a study: one SSP per controller, the FMUs wired by equal names.
struct Systems {
    _dir: tempfile::TempDir,
    paths: Vec<(String, PathBuf)>,
}

fn systems(study: &Study) -> Result<Systems> {
    let dir = tempfile::Builder::new()
        .prefix("quadfmu-compare-")
        .tempdir()
        .context("cannot create a temporary directory")?;
    let mut paths = Vec::new();
    for controller in &study.controllers {
        let system = system(study, controller)?;
        let path = dir.path().join(format!("{controller}.ssp"));
        system
            .write(&path)
            .map_err(|e| anyhow::anyhow!("{controller}: {e}"))?;
        paths.push((controller.clone(), path));
    }
    Ok(Systems { _dir: dir, paths })
}

/// The system of `controller`: Trajectory → controller → Quadrotor wired by equal names;
/// with a course, a World that the plant feeds as its one vehicle, and with `--avoid`
/// the Avoidance filter between the trajectory and the controller.
fn system(study: &Study, controller: &str) -> Result<packaging::ssp::System> {
    let fmu = |name: &str| study.fmus.join(format!("{name}.fmu"));
    let avoid = study.world.as_ref().is_some_and(|c| c.avoid);
    let mut components = vec![("trajectory".to_string(), fmu("Trajectory"))];
    if avoid {
        components.push((study::AVOIDANCE.to_string(), fmu("Avoidance")));
    }
    components.push(("controller".to_string(), study.controller_fmu(controller)));
    components.push(("plant".to_string(), fmu("Quadrotor")));
    if study.world.is_some() {
        components.push((study::WORLD.to_string(), fmu("World")));
    }
    for (_, path) in &components {
        if !path.is_file() {
            anyhow::bail!(
                "{} is missing: `quadfmu compare` flies the FMUs of {} (run `make fmus`, or give --fmus DIR)",
                path.display(),
                study.fmus.display()
            );
        }
    }
    let named = |e: String| anyhow::anyhow!("{controller}: {e}");
    let mut system =
        packaging::ssp::System::new(controller, &components, 0.0, study.stop, study.step)
            .map_err(named)?;
    if let Some(course) = &study.world {
        // Course::read made the path absolute and checked it is UTF-8.
        let file = course.file.to_string_lossy();
        system
            .set(study::WORLD, "world_file", &file)
            .map_err(named)?;
        if avoid {
            // Both the trajectory and the filter have x_ref …: the controller takes the
            // filter's, the filter the trajectory's (its x_ref_in …).
            system.feed("controller", study::AVOIDANCE).map_err(named)?;
        }
    }
    let (_, unconnected) = system.connections().map_err(named)?;
    if let Some(input) = unconnected.iter().find(|i| i.starts_with("controller.")) {
        anyhow::bail!(
            "{controller} is not a drop-in controller: its input {input} has no output of the same name in Trajectory or Quadrotor"
        );
    }
    // The World's other slots stay empty; slot 1 and the filter's inputs must be fed.
    let world_slot = format!("{}.x_1", study::WORLD);
    let avoidance = format!("{}.", study::AVOIDANCE);
    if let Some(input) = unconnected
        .iter()
        .find(|i| **i == world_slot || i.starts_with(&avoidance))
    {
        anyhow::bail!("{controller}: {input} has no output to feed it");
    }
    Ok(system)
}

/// Runs the whole study, `progress` told after each run (runs done, runs in all); once
/// `stop` is set, the runs not yet started fail as interrupted.
pub fn run(
    study: Study,
    stop: &std::sync::atomic::AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Results> {
    let systems = systems(&study)?;
    let mut jobs = Vec::new();
    for (controller, path) in &systems.paths {
        for trajectory in &study.trajectories {
            for condition in &study.conditions {
                jobs.push((
                    controller.clone(),
                    path.clone(),
                    *trajectory,
                    condition.clone(),
                ));
            }
        }
    }
    // One interpreter serves every instance of a pythonfmu FMU in the process, and its
    // first instantiation starts it: such flights go one at a time (the GIL would
    // serialize their Python anyway), the others in parallel beside them.
    static PYTHON: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let python: Vec<&String> = study
        .controllers
        .iter()
        .filter(|c| cosim::python_host::embeds_python(&study.controller_fmu(c)))
        .collect();
    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let outcomes = jobs
        .into_par_iter()
        .map(|(controller, path, trajectory, condition)| {
            let _one_at_a_time = python
                .contains(&&controller)
                .then(|| PYTHON.lock().unwrap_or_else(|e| e.into_inner()));
            let flight = if stop.load(std::sync::atomic::Ordering::Relaxed) {
                Err("interrupted before it started".to_string())
            } else {
                flight::fly(&path, &study, trajectory, &condition).map_err(|e| format!("{e:#}"))
            };
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, total);
            Outcome {
                controller,
                trajectory,
                condition,
                flight,
            }
        })
        .collect();
    Ok(Results { study, outcomes })
}

/// The plot of `trajectory` under the `k`-th condition: `compare_<trajectory>.png` for the
/// first, `compare_<trajectory>_<condition>.png` for the others (the condition's name
/// with `%` as `pct` and anything but letters, digits, `+`, `-`, `.` as `_`).
pub fn plot_name(trajectory: TrajectoryKind, k: usize, condition: &Condition) -> String {
    if k == 0 {
        return format!("compare_{}.png", trajectory.name());
    }
    let slug: String = condition
        .name
        .replace('%', "pct")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "+-.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("compare_{}_{slug}.png", trajectory.name())
}

/// Writes `compare.md`, `compare.csv` and a plot per trajectory and condition
/// ([`plot_name`]) into `out`; returns the paths written and the plots that could not be
/// drawn (why).
pub fn write(results: &Results, out: &Path) -> Result<(Vec<PathBuf>, Vec<String>)> {
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let mut written = Vec::new();
    let mut problems = Vec::new();
    let mut plots = Vec::new();
    for trajectory in &results.study.trajectories {
        for (k, condition) in results.study.conditions.iter().enumerate() {
            let path = out.join(plot_name(*trajectory, k, condition));
            match plot::tracking(results, *trajectory, condition, &path) {
                Ok(()) => {
                    plots.push((*trajectory, condition.clone(), path.clone()));
                    written.push(path);
                }
                Err(e) => problems.push(format!("{}: {e:#}", path.display())),
            }
        }
    }
    let md = out.join("compare.md");
    std::fs::write(&md, report::markdown(results, &plots))
        .with_context(|| md.display().to_string())?;
    let csv = out.join("compare.csv");
    let text = report::csv(results).with_context(|| csv.display().to_string())?;
    std::fs::write(&csv, text).with_context(|| csv.display().to_string())?;
    written.splice(0..0, [md, csv]);
    Ok((written, problems))
}
