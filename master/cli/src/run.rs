//! `quadfmu run`: load a system, run it, write the results, print the tracking table.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use cosim::results::{self, Recorder};
use cosim::{Observer, Plan, Simulation, ssp};

use crate::live::{LiveView, Pacing};
use crate::{Failure, Outcome, RunArgs, files, say};
use sweep::Tracking;

/// Set by Ctrl-C: the run stops at the next step.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler (once): the first press asks the run to stop cleanly, a
/// second one ends the program at once.
pub fn catch_interrupts() {
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    });
}

/// Serves until Ctrl-C (the viewer commands).
pub fn wait_for_interrupt() {
    catch_interrupts();
    while !INTERRUPTED.load(Ordering::SeqCst) {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

/// A start value for an FMU run alone: `variable=value` (the instance left empty).
fn parse_single_set(text: &str) -> Result<(String, String, String)> {
    let (variable, value) = text
        .split_once('=')
        .ok_or_else(|| anyhow!("--set {text}: expected VARIABLE=VALUE"))?;
    Ok((String::new(), variable.to_string(), value.to_string()))
}

/// A start value from the command line: `instance.variable=value`.
pub fn parse_set(text: &str) -> Result<(String, String, String)> {
    let (target, value) = text
        .split_once('=')
        .ok_or_else(|| anyhow!("--set {text}: expected INSTANCE.VARIABLE=VALUE"))?;
    let (instance, variable) = target
        .split_once('.')
        .ok_or_else(|| anyhow!("--set {text}: expected INSTANCE.VARIABLE=VALUE"))?;
    Ok((
        instance.to_string(),
        variable.to_string(),
        value.to_string(),
    ))
}

/// A one-line progress bar on a terminal, for runs long enough to want one.
fn progress_bar(points: u64, quiet: bool) -> Option<indicatif::ProgressBar> {
    if quiet || points < 100_000 || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(points);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "[{bar:30}] {percent:>3}%  t = {msg} s  ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("#>-"),
    );
    Some(bar)
}

/// "569x", "12.5x", "0.031x".
pub fn factor(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}x")
    } else if x >= 1.0 {
        format!("{x:.1}x")
    } else {
        format!("{x:.3}x")
    }
}

/// Everything a run needs, loaded and checked, before any step.
pub struct Prepared {
    pub sim: Simulation,
    pub plan: Plan,
    pub system: ssp::System,
    pub label: String,
    pub warnings: Vec<String>,
    pub notes: Vec<String>,
    /// When the system and its FMUs were loaded and instantiated (the bench's phases).
    pub loaded: Instant,
    _bundled: Option<tempfile::TempDir>,
}

/// Loads the system of `args`, builds the simulation and the plan, initializes.
pub fn prepare(args: &RunArgs) -> Result<Prepared> {
    let (path, bundled) = match &args.system {
        Some(p) => (p.clone(), None),
        None => files::bundled_system()?,
    };
    // A copy unpacked from the binary is named as what it is, not where it was written.
    let shown = match &bundled {
        Some(_) => PathBuf::from("CircleTracking.ssp"),
        None => path.clone(),
    };
    let label = match (&args.system, &bundled) {
        (Some(p), _) => p.display().to_string(),
        (None, Some(_)) => "CircleTracking.ssp (the seed scenario built into quadfmu)".to_string(),
        (None, None) => format!("{} (the bundled seed scenario)", path.display()),
    };
    let single = files::is_fmu(&path);
    let mut system = if single {
        single_fmu(&path, args.interface)?
    } else {
        ssp::load(&path, &shown).map_err(|e| {
            // `run` takes either; ssp::load alone calls a non-zip "not an SSP archive".
            if path.is_file() && !files::is_zip(&path) {
                anyhow!(
                    "{}: neither an FMU nor an SSP (an FMU or SSP is a zip archive; this is none)",
                    shown.display()
                )
            } else {
                e
            }
        })?
    };
    let mut notes = Vec::new();
    let mut values: Vec<(String, String, String)> = Vec::new();
    // The controller first: with --plant too, it takes the new plant's constants.
    if let Some(controller) = &args.controller {
        // A usage error (exit 2): the FMU given cannot stand in for the controller.
        let swapped = compare::dropin::swap_into(&mut system, controller)
            .map_err(|e| ::sweep::Refused(format!("{e:#}")))?;
        notes.extend(swapped);
    }
    if let Some(plant) = &args.plant {
        values.extend(use_plant(&mut system, plant, &args.set, &mut notes)?);
    }
    for text in &args.set {
        values.push(if single {
            parse_single_set(text)?
        } else {
            parse_set(text)?
        });
    }
    let options = cosim::Options {
        algorithm: args.algorithm.into(),
        loop_tolerance: args.loop_tolerance,
        loop_iterations: args.loop_iterations as usize,
        outputs: None,
        solver: match args.solver {
            crate::SolverArg::Rk4 => cosim::Solver::Rk4,
            crate::SolverArg::Dopri5 => cosim::Solver::Dopri5 {
                tolerance: args.tolerance,
            },
        },
        all_variables: args.all_variables,
        bare_columns: single,
    };
    let mut sim = Simulation::new(&system, options)?;
    crate::checks::start_values(&sim, &values)?;
    let loaded = Instant::now();
    let start = args.start.or(system.experiment.start).unwrap_or(0.0);
    let stop = args.stop.or(system.experiment.stop).unwrap_or(10.0);
    // An FMU alone without a stepSize: 500 steps, as fmusim takes.
    let default_step = if single { (stop - start) / 500.0 } else { 1e-3 };
    let step = args.step.or(system.experiment.step).unwrap_or(default_step);
    let fixed = sim
        .slaves
        .iter()
        .find(|s| !s.can_vary_step())
        .map(|s| s.label.clone());
    let plan = Plan::new(start, stop, step, fixed.as_deref())
        .map_err(|e| sweep::Refused::from_error(&e))?;
    sim.initialize(start, Some(stop), &values)?;
    let mut warnings = sim.warnings.clone();
    warnings.extend(crate::checks::still_air(&mut sim, &system)?);
    notes.extend(sim.loops.iter().cloned());
    // Parameters the user set on one FMU that another one has with another value.
    let named: Vec<String> = values
        .iter()
        .filter(|(instance, ..)| instance != "*")
        .map(|(_, v, _)| v.clone())
        .collect();
    for (name, list) in sim.disagreements(&named)? {
        let values: Vec<String> = list
            .iter()
            .map(|(s, x)| format!("{s}.{name} = {x}"))
            .collect();
        warnings.push(format!(
            "{}: the components disagree on {name}; set them together with --set '*.{name}=VALUE'",
            values.join(", ")
        ));
    }
    Ok(Prepared {
        sim,
        plan,
        system,
        label,
        warnings,
        notes,
        loaded,
        _bundled: bundled,
    })
}

/// The FMU at `path` as a system of its own: instance named after the model, Co-Simulation
/// where it has it (else, or with `--interface me`, Model Exchange), its default
/// experiment.
fn single_fmu(path: &Path, interface: Option<crate::InterfaceArg>) -> Result<ssp::System> {
    let md = model_description::read::from_fmu(path).map_err(|e| anyhow!(e))?;
    let exchange = match interface {
        Some(crate::InterfaceArg::Me) => true,
        Some(crate::InterfaceArg::Cs) => false,
        None => md.co_simulation.is_none() && md.model_exchange.is_some(),
    };
    let (has, element) = if exchange {
        (md.model_exchange.is_some(), "ModelExchange")
    } else {
        (md.co_simulation.is_some(), "CoSimulation")
    };
    if interface.is_some() && !has {
        // A usage error (exit 2): the FMU cannot be run the way asked.
        return Err(::sweep::Refused(format!(
            "--interface {}: {} has no <{element}>",
            if exchange { "me" } else { "cs" },
            path.display()
        ))
        .into());
    }
    let name = if md.model_name.is_empty() {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "fmu".into())
    } else {
        md.model_name.clone()
    };
    Ok(ssp::System::of_fmu(
        path,
        &name,
        exchange,
        md.default_experiment,
    ))
}

/// `--plant FMU`: the FMU replaces component `plant`; every parameter another component
/// shares with it (the vehicle constants m, l, kb, …) takes the plant's start value,
/// unless the command line sets it.
fn use_plant(
    system: &mut ssp::System,
    fmu: &Path,
    sets: &[String],
    notes: &mut Vec<String>,
) -> Result<Vec<(String, String, String)>> {
    let md = model_description::read::from_fmu(fmu).map_err(|e| anyhow!(e))?;
    system
        .replace_fmu("plant", fmu)
        .map_err(|e| anyhow!("--plant {}: {e}", fmu.display()))?;
    let mut values = Vec::new();
    for c in system.components.iter().filter(|c| c.name != "plant") {
        let theirs = model_description::read::from_fmu(&c.fmu).map_err(|e| anyhow!(e))?;
        let mut copied = Vec::new();
        for v in theirs.variables.iter().filter(|v| {
            v.causality == model_description::Causality::Parameter && v.ty == cosim::VarType::Real
        }) {
            let explicit = sets.iter().any(|s| {
                s.starts_with(&format!("{}.{}=", c.name, v.name))
                    || s.starts_with(&format!("*.{}=", v.name))
            });
            let plant_value = md
                .variable(&v.name)
                .filter(|p| p.causality == model_description::Causality::Parameter)
                .and_then(|p| p.start.clone());
            if let (false, Some(x)) = (explicit, plant_value) {
                copied.push(format!("{} = {x}", v.name));
                values.push((c.name.clone(), v.name.clone(), x));
            }
        }
        if !copied.is_empty() {
            notes.push(format!(
                "{} takes the plant's {} from {}",
                c.name,
                copied.join(", "),
                fmu.display()
            ));
        }
    }
    Ok(values)
}

/// What watches a run beside its results: the tracking metrics (of the single vehicle,
/// or of each vehicle of a fleet), the rotors, the Worlds' collisions, the Swarms'
/// arrivals.
pub struct Watchers {
    pub tracking: Option<Tracking>,
    pub rotors: Option<crate::flight::Rotors>,
    pub vehicles: Vec<(String, Tracking)>,
    pub worlds: Vec<collisions::Collisions>,
    pub swarms: Vec<crate::arrivals::Arrivals>,
}

impl Watchers {
    /// The watchers the prepared run's system has; `stop_on_crash` ends the run at a crash.
    pub fn of(p: &mut Prepared, stop_on_crash: bool) -> Result<Watchers> {
        let vehicles = Tracking::each(&p.sim);
        let tracking = if vehicles.is_empty() {
            Tracking::of(&p.sim)
        } else {
            None
        };
        // Tilt and saturation go with the tracking metrics of a single vehicle.
        let rotors = if tracking.is_some() {
            crate::flight::Rotors::of(&mut p.sim)?
        } else {
            None
        };
        let mut worlds = collisions::Collisions::of(&mut p.sim, &p.system)?;
        for w in &mut worlds {
            w.stop_on_crash = stop_on_crash;
        }
        let swarms = crate::arrivals::Arrivals::of(&p.sim, &p.system);
        Ok(Watchers {
            tracking,
            rotors,
            vehicles,
            worlds,
            swarms,
        })
    }

    /// Each of them as an observer of the run.
    pub fn observers(&mut self) -> Vec<&mut dyn Observer> {
        let mut all: Vec<&mut dyn Observer> = Vec::new();
        if let Some(t) = self.tracking.as_mut() {
            all.push(t);
        }
        if let Some(r) = self.rotors.as_mut() {
            all.push(r);
        }
        for (_, t) in self.vehicles.iter_mut() {
            all.push(t);
        }
        for w in self.worlds.iter_mut() {
            all.push(w);
        }
        for s in self.swarms.iter_mut() {
            all.push(s);
        }
        all
    }

    /// The rows the rotors add to the single vehicle's table: max tilt, saturation.
    pub fn more(&self) -> Vec<(&'static str, String)> {
        let mut more = Vec::new();
        if let Some(r) = &self.rotors {
            more.push((
                "max tilt, whole run [deg]",
                format!("{:.1}", r.max_tilt.to_degrees()),
            ));
            if let Some(s) = r.saturated {
                more.push(("rotor command at a limit [s]", metrics::fmt(s)));
            }
        }
        more
    }

    /// The tracking metrics of every vehicle that has them, named by its plant instance:
    /// the single vehicle first, then each of a fleet.
    pub fn metrics(&self, sim: &Simulation) -> Vec<(String, metrics::Metrics)> {
        let mut all = Vec::new();
        if let Some(m) = self.tracking.as_ref().and_then(|t| t.tracker.metrics()) {
            let vehicle = sim
                .columns_of(&["x", "y", "z", "psi"])
                .map(|(s, _)| sim.slaves[s].name.clone())
                .unwrap_or_default();
            all.push((vehicle, m));
        }
        all.extend(
            self.vehicles
                .iter()
                .filter_map(|(name, t)| Some((name.clone(), t.tracker.metrics()?))),
        );
        all
    }
}

/// The options that make no sense together or for this system, refused before anything
/// is loaded ([`::sweep::Refused`]: a usage error).
pub fn check_usage(args: &RunArgs) -> Result<()> {
    let refuse = |why: &str| Err(::sweep::Refused(why.to_string()).into());
    let single = args.system.as_deref().is_some_and(files::is_fmu);
    if single && (args.plant.is_some() || args.controller.is_some()) {
        return refuse(
            "--plant and --controller replace a component of a system; an FMU run alone has none to replace",
        );
    }
    if !single && args.interface.is_some() {
        return refuse(
            "--interface chooses how an FMU run alone is instantiated; in a system, each \
             component's implementation=\"ModelExchange\" (quadfmu-package ssp --exchange) does",
        );
    }
    if !single {
        for text in &args.set {
            parse_set(text).map_err(|e| ::sweep::Refused(format!("{e:#}")))?;
        }
    }
    Ok(())
}

pub fn command(args: RunArgs) -> Outcome {
    cosim::fmu_log::install(args.quiet);
    catch_interrupts();
    check_usage(&args)?;
    if let Some(out) = &args.out {
        sweep::check::result_file(out, "--out")?;
    }
    let mut p = prepare(&args)?;
    for n in &p.notes {
        if !args.quiet {
            eprintln!("quadfmu: note: {n}");
        }
    }
    for w in &p.warnings {
        eprintln!("quadfmu: warning: {w}");
    }
    if args.strict && !p.warnings.is_empty() {
        return Err(anyhow!(
            "{} warning(s), and --strict makes them errors",
            p.warnings.len()
        )
        .into());
    }

    // What to write, and how often.
    let points = p.plan.count() + 1;
    let every = every(args.output_interval, &p.plan).map_err(Failure::usage)?;
    let selected = results::select(&p.sim.columns, &args.record).map_err(Failure::usage)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("results/{}.csv", p.system.name)));
    let rows = points.div_ceil(every);
    if let Some(w) = crate::checks::result_size(&out, rows, selected.len(), args.force)? {
        eprintln!("quadfmu: warning: {w}");
        // As every other warning: a --strict run that would write gigabytes stops here,
        // before a step is taken or a byte written.
        if args.strict {
            return Err(anyhow!(
                "1 warning(s), and --strict makes them errors (nothing was run or written)"
            )
            .into());
        }
    }
    let mut writer = Recorder::create(&p.sim, &out, selected, every)?;
    let mut watch = Watchers::of(&mut p, args.stop_on_crash)?;
    if args.stop_on_crash && watch.worlds.is_empty() {
        eprintln!(
            "quadfmu: warning: --stop-on-crash, but the system has no World to report crashes"
        );
    }
    let mut pacing = args.realtime.filter(|&f| f > 0.0).map(Pacing::new);

    let mut live = None;
    let mut server = None;
    if args.view {
        let plant_fmu = p
            .sim
            .columns_of(&["x", "y", "z", "phi", "theta", "psi"])
            .and_then(|(s, _)| {
                p.system
                    .component(&p.sim.slaves[s].name)
                    .map(|c| c.fmu.clone())
            });
        let (view, look) = LiveView::new(&mut p.sim, plant_fmu.as_deref())?;
        let options = viewer::Options {
            host: args.server.host.clone(),
            port: args.server.port,
            ..Default::default()
        };
        let content = viewer::Content::Live {
            source: p.label.clone(),
            hub: std::sync::Arc::clone(&view.hub),
        };
        // The page draws every vehicle of a fleet, and the World's obstacles and rays.
        let world = watch
            .worlds
            .first()
            .map(|w| serde_json::json!({"scene": w.scene, "collisions": [], "crashes": []}));
        view.hub
            .set_scene(serde_json::json!({"vehicles": view.names, "world": world}).to_string());
        let s = viewer::Server::start(&options, content, look)?;
        say!("quadfmu viewer (live): {}", s.url);
        if args.wait {
            say!("waiting for a viewer to connect before the first step");
            view.hub.wait_for_viewer();
        }
        server = Some(s);
        live = Some(view);
    }

    let bar = progress_bar(points, args.quiet);
    let started = Instant::now();
    let outcome = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut writer];
        observers.extend(watch.observers());
        if let Some(v) = live.as_mut() {
            observers.push(v);
        }
        if let Some(pc) = pacing.as_mut() {
            observers.push(pc);
        }
        let mut progress = |k: u64, t: f64| {
            if let Some(b) = &bar
                && k.is_multiple_of(1000)
            {
                b.set_position(k);
                b.set_message(format!("{t:.2}"));
            }
        };
        cosim::run::run(
            &mut p.sim,
            &p.plan,
            &mut observers,
            &INTERRUPTED,
            &mut progress,
        )
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // Whatever happened, the rows written so far stay on disk.
    let flushed = writer.finish();
    let wall = started.elapsed().as_secs_f64();
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => {
            return Err(
                anyhow!("{e:#} (results up to the failure are in {})", out.display()).into(),
            );
        }
    };
    flushed?;
    if !outcome.interrupted {
        p.sim.terminate()?;
    }
    let simulated = outcome.end - p.plan.start;
    let ran = if outcome.interrupted {
        format!(
            "interrupted at t = {} s after {} of {} steps",
            cosim::run::seconds(outcome.end),
            outcome.steps,
            p.plan.count()
        )
    } else if let Some(why) = &outcome.stopped {
        format!(
            "ended at t = {} s after {} of {} steps: {why}",
            cosim::run::seconds(outcome.end),
            outcome.steps,
            p.plan.count()
        )
    } else if let Some((fmu, at)) = &outcome.ended {
        format!(
            "ended at t = {} s after {} of {} steps: {fmu} asked to end the simulation at t = {} s",
            cosim::run::seconds(outcome.end),
            outcome.steps,
            p.plan.count(),
            cosim::run::seconds(*at)
        )
    } else {
        p.plan.describe()
    };
    say!(
        "{}: {ran}, {} algorithm, {wall:.3} s wall time ({} real time)",
        p.label,
        p.sim.options.algorithm.name(),
        factor(simulated / wall.max(1e-12))
    );
    say!("results: {}", out.display());
    if let Some(m) = watch.tracking.as_ref().and_then(|t| t.tracker.metrics()) {
        say!("");
        let label = if outcome.interrupted {
            "so far".to_string()
        } else {
            format!("quadfmu run ({})", p.sim.options.algorithm.name())
        };
        say!(
            "{}",
            metrics::report(&m, &watch.more(), &label, seed_scenario(&args, &p.system)).trim_end()
        );
    }
    let written = watch.metrics(&p.sim);
    // A fleet's vehicles (a single vehicle has no fleet: its table is above).
    if !watch.vehicles.is_empty() && !written.is_empty() {
        say!("");
        say!("{}", metrics::vehicles_table(&written).trim_end());
    }
    if !written.is_empty() {
        let rows: Vec<crate::flight::Written> = written
            .iter()
            .map(|(vehicle, metrics)| crate::flight::Written {
                vehicle: vehicle.as_str(),
                metrics,
                rotors: watch.rotors.as_ref(),
            })
            .collect();
        let files = crate::flight::write_metrics(&out, &p.label, &rows)?;
        say!("metrics: {}, {}", files[0].display(), files[1].display());
    }
    for w in &watch.worlds {
        let scene = world_file(&out);
        say!("");
        match w.events.len() {
            0 => say!("{}: no collision", w.scene.instance),
            n => {
                say!("{}: {n} collision(s)", w.scene.instance);
                say!("{}", w.table().trim_end());
            }
        }
        say!(
            "{}: minimum clearance {:.3} m, {} crash(es)",
            w.scene.instance,
            w.min_clearance(),
            w.crashes.len()
        );
        say!("{}", w.vehicles_table().trim_end());
        let json = serde_json::json!({
            "scene": w.scene,
            "collisions": w.events,
            "crashes": w.crashes,
            "closest": w.closest(),
        });
        std::fs::write(
            &scene,
            serde_json::to_string_pretty(&json).map_err(anyhow::Error::from)?,
        )
        .with_context(|| scene.display().to_string())?;
        say!(
            "obstacles and collisions for the viewer: {}",
            scene.display()
        );
    }
    for s in &watch.swarms {
        say!("");
        match s.all_arrived() {
            Some(t) => say!("{}: every vehicle at its goal by t = {t:.3} s", s.instance),
            None => say!("{}: not every vehicle reached its goal", s.instance),
        }
        say!("{}", s.table().trim_end());
    }
    if outcome.interrupted {
        return Ok(ExitCode::from(130));
    }
    if server.is_some() {
        say!("run finished; the viewer keeps serving until you stop quadfmu (Ctrl+C)");
        wait_for_interrupt();
    }
    Ok(ExitCode::SUCCESS)
}

/// Every how many points a row is written: `output_interval` (a multiple of the step)
/// in points, every point without it.
pub fn every(output_interval: Option<f64>, plan: &Plan) -> Result<u64> {
    match output_interval {
        None => Ok(1),
        Some(dt) => {
            let n = dt / plan.step;
            if dt.is_nan()
                || dt <= 0.0
                || (n - n.round()).abs() > 1e-9 * n.max(1.0)
                || n.round() < 1.0
            {
                return Err(::sweep::Refused(format!(
                    "--output-interval {dt}: must be a positive multiple of the step {}",
                    plan.step
                ))
                .into());
            }
            Ok(n.round() as u64)
        }
    }
}

/// Whether the run is the seed's scenario, whose Table 3 its metrics are set beside: the
/// system `CircleTracking` (as `make fmus` packages it, or bundled) as it is, no value
/// set, no component swapped.
pub fn seed_scenario(args: &RunArgs, system: &ssp::System) -> bool {
    system.name == "CircleTracking"
        && args.set.is_empty()
        && args.plant.is_none()
        && args.controller.is_none()
}

/// Where the World's obstacles and collisions go beside the results: `NAME.world.json`
/// for `NAME.csv` (the viewer finds them there).
pub fn world_file(results: &Path) -> PathBuf {
    results.with_extension("world.json")
}

/// How long a run's phases took, in seconds.
#[derive(Debug, Clone, Copy)]
pub struct Phases {
    /// Unpacking the system and its FMUs and instantiating them.
    pub load: f64,
    /// Initializing, stepping and writing the last row of results.
    pub run: f64,
    /// Simulated time.
    pub simulated: f64,
}

/// The run as `quadfmu bench` times it: loading the system, then initializing, running
/// and writing the CSV of every output, each phase timed on its own.
pub fn timed_run(system: &Path, out: &Path) -> Result<Phases> {
    let started = Instant::now();
    let args = RunArgs::for_bench(system, out);
    let mut p = prepare(&args)?;
    let selected = results::select(&p.sim.columns, &[])?;
    let mut writer = Recorder::create(&p.sim, out, selected, 1)?;
    let stop = AtomicBool::new(false);
    let outcome = cosim::run::run(
        &mut p.sim,
        &p.plan,
        &mut [&mut writer],
        &stop,
        &mut |_, _| {},
    )?;
    writer.finish().context("results")?;
    let finished = Instant::now();
    p.sim.terminate()?;
    if outcome.interrupted {
        bail!("interrupted");
    }
    Ok(Phases {
        load: (p.loaded - started).as_secs_f64(),
        run: (finished - p.loaded).as_secs_f64(),
        simulated: p.plan.stop - p.plan.start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_time_factors_keep_three_figures_below_one() {
        assert_eq!(factor(1234.4), "1234x");
        assert_eq!(factor(12.46), "12.5x");
        assert_eq!(factor(0.0312), "0.031x");
        assert_eq!(factor(0.5), "0.500x");
    }

    #[test]
    fn set_needs_an_instance_a_variable_and_a_value() {
        assert_eq!(
            parse_set("plant.m=1.5").unwrap(),
            ("plant".into(), "m".into(), "1.5".into())
        );
        assert_eq!(parse_set("*.omega[1]=3").unwrap().1, "omega[1]");
        assert!(parse_set("plant=1").is_err());
        assert!(parse_set("plant.m").is_err());
    }
}
