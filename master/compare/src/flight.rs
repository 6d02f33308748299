//! One run of a study on the native master, and the metrics of its flight.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, anyhow, bail};
use cosim::{Observer, Plan, Simulation, ssp};

use crate::study::{Change, Condition, Study, TrajectoryKind};

/// A 3-D position error below this is "settled" (m).
pub const SETTLED: f64 = 0.05;
/// The time series kept for plots: one sample every this many seconds.
pub const PLOT_INTERVAL: f64 = 0.01;

/// The metrics of one flight. RMS and max error are over the metric window (3–10 s, as
/// the seed's Table 3); tilt, effort and saturation over the whole run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// RMS of the x, y, z errors and of the 3-D error (m).
    pub rms: [f64; 4],
    /// Largest 3-D position error (m).
    pub max_error: f64,
    /// Largest tilt of the thrust axis from the vertical (rad).
    pub max_tilt: f64,
    /// Control effort `∫ Σ ω_i² dt` of the actual rotor speeds ((rad/s)²·s).
    pub effort: f64,
    /// Time with a rotor command at 0 or at omega_max (s).
    pub saturated: f64,
    /// When the 3-D error entered SETTLED m for good (s); infinite if it never did.
    pub settling: f64,
}

/// What the World reported of a flight through a course.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounters {
    /// Collision events: each from when the World's collision flag rose until it fell.
    pub collisions: usize,
    /// The smallest clearance to an obstacle over the run (m; negative: inside one).
    pub min_clearance: f64,
    /// Crashes (the World's `crashed_1`; only with its `contact` on).
    pub crashes: usize,
}

/// A flight: its metrics and, for plots, the reference and the position over time.
#[derive(Debug, Clone)]
pub struct Flight {
    pub metrics: Metrics,
    /// With a course (`--world`): the World's report.
    pub encounters: Option<Encounters>,
    /// (t, reference xyz, position xyz), every PLOT_INTERVAL.
    pub series: Vec<(f64, [f64; 3], [f64; 3])>,
}

struct Columns {
    reference: [usize; 3],
    position: [usize; 3],
    attitude: [usize; 2],
    omega: [usize; 4],
    command: [usize; 4],
}

struct Watch {
    c: Columns,
    omega_max: f64,
    step: f64,
    every: u64,
    seen: u64,
    window: (f64, f64),
    count: u64,
    squares: [f64; 4],
    max_error: f64,
    max_tilt: f64,
    effort: f64,
    saturated: f64,
    last_unsettled: Option<f64>,
    stop: f64,
    series: Vec<(f64, [f64; 3], [f64; 3])>,
    diverged: Option<f64>,
}

impl Observer for Watch {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        let c = &self.c;
        let r = c.reference.map(|i| row[i]);
        let p = c.position.map(|i| row[i]);
        if self.diverged.is_none() && !p.iter().chain(&r).all(|v| v.is_finite()) {
            self.diverged = Some(t);
        }
        let e = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
        let e3 = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        if t >= self.window.0 - 1e-9 && t <= self.window.1 + 1e-9 {
            self.count += 1;
            for (square, e) in self.squares.iter_mut().zip(e) {
                *square += e * e;
            }
            self.squares[3] += e3 * e3;
            self.max_error = self.max_error.max(e3);
        }
        let [phi, theta] = c.attitude.map(|i| row[i]);
        self.max_tilt = self
            .max_tilt
            .max((phi.cos() * theta.cos()).clamp(-1.0, 1.0).acos());
        // Rotor speeds and commands hold over the step that follows this point.
        if t < self.stop - 1e-9 {
            let h = self.step;
            self.effort += c.omega.iter().map(|&i| row[i] * row[i]).sum::<f64>() * h;
            let limit = c
                .command
                .iter()
                .any(|&i| row[i] <= 0.0 || row[i] >= self.omega_max * (1.0 - 1e-12));
            if limit {
                self.saturated += h;
            }
        }
        if e3 > SETTLED || e3.is_nan() {
            self.last_unsettled = Some(t);
        }
        if self.seen.is_multiple_of(self.every) {
            self.series.push((t, r, p));
        }
        self.seen += 1;
        Ok(())
    }
}

/// The start value of the Real variable `name`, if the FMU declares one.
fn start_of(md: &model_description::read::ModelDescription, name: &str) -> Option<f64> {
    md.variable(name)
        .and_then(|v| v.start.as_deref())
        .and_then(|s| s.parse().ok())
}

/// Flies the system at `path` (trajectory, controller, plant wired by name) on
/// `trajectory` under `condition`.
pub fn fly(
    path: &Path,
    study: &Study,
    trajectory: TrajectoryKind,
    condition: &Condition,
) -> Result<Flight> {
    let system = ssp::load(path, path)?;
    let component = |name: &str| -> Result<&ssp::Component> {
        system
            .components
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| anyhow!("the system has no component {name}"))
    };
    let plant =
        model_description::read::from_fmu(&component("plant")?.fmu).map_err(|e| anyhow!(e))?;
    let controller =
        model_description::read::from_fmu(&component("controller")?.fmu).map_err(|e| anyhow!(e))?;
    let omega_max = start_of(&controller, "omega_max").unwrap_or(f64::INFINITY);

    let mut values: Vec<(String, String, String)> = trajectory
        .start_values()
        .into_iter()
        .map(|(v, x)| ("trajectory".into(), v.into(), x.into()))
        .collect();
    // The study's --set values, then the condition's (which scale a plant value --set
    // gave, else the plant's start value).
    values.extend(study.sets.iter().cloned());
    let set_on_plant = |name: &str| {
        study
            .sets
            .iter()
            .rev()
            .find(|(i, v, _)| i == "plant" && v == name)
            .and_then(|(_, _, x)| x.parse::<f64>().ok())
    };
    for change in &condition.changes {
        let (name, value) = match change {
            Change::Scale(name, f) => {
                let start = set_on_plant(name)
                    .or_else(|| start_of(&plant, name))
                    .ok_or_else(|| {
                        anyhow!("the plant has no Real parameter {name} with a start value")
                    })?;
                (name.to_string(), format!("{:?}", start * f))
            }
            Change::Set(name, v) => (name.clone(), format!("{v:?}")),
            Change::Text(name, v) => (name.clone(), v.clone()),
        };
        if plant
            .variable(&name)
            .is_none_or(|v| v.causality != model_description::Causality::Parameter)
        {
            bail!(
                "condition {}: the plant has no parameter {name}",
                condition.name
            );
        }
        values.push(("plant".into(), name, value));
    }

    let mut sim = Simulation::new(&system, cosim::Options::default())?;
    let col = |name: &str| -> Result<usize> {
        sim.column(name)
            .ok_or_else(|| anyhow!("the system has no output {name}"))
    };
    let columns = Columns {
        reference: [
            col("trajectory.x_ref")?,
            col("trajectory.y_ref")?,
            col("trajectory.z_ref")?,
        ],
        position: [col("plant.x")?, col("plant.y")?, col("plant.z")?],
        attitude: [col("plant.phi")?, col("plant.theta")?],
        omega: [
            col("plant.omega[1]")?,
            col("plant.omega[2]")?,
            col("plant.omega[3]")?,
            col("plant.omega[4]")?,
        ],
        command: [
            col("controller.omega_cmd[1]")?,
            col("controller.omega_cmd[2]")?,
            col("controller.omega_cmd[3]")?,
            col("controller.omega_cmd[4]")?,
        ],
    };
    let plan = Plan::new(0.0, study.stop, study.step, None)?;
    sim.initialize(0.0, Some(study.stop), &values)
        .context("initialization")?;
    let mut watch = Watch {
        c: columns,
        omega_max,
        step: study.step,
        every: ((PLOT_INTERVAL / study.step).round() as u64).max(1),
        seen: 0,
        window: metrics::WINDOW,
        count: 0,
        squares: [0.0; 4],
        max_error: 0.0,
        max_tilt: 0.0,
        effort: 0.0,
        saturated: 0.0,
        last_unsettled: None,
        stop: study.stop,
        series: Vec::new(),
        diverged: None,
    };
    let mut worlds = match &study.world {
        Some(_) => worlds(&mut sim, &system)?,
        None => Vec::new(),
    };
    let stop = AtomicBool::new(false);
    {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut watch];
        for w in worlds.iter_mut() {
            observers.push(w);
        }
        cosim::run::run(&mut sim, &plan, &mut observers, &stop, &mut |_, _| {})?;
    }
    sim.terminate()?;
    if let Some(t) = watch.diverged {
        bail!("diverged: the position is not finite from t = {t} s");
    }
    if watch.count == 0 {
        bail!(
            "the run ends before the metric window {:?} s",
            metrics::WINDOW
        );
    }
    let n = watch.count as f64;
    let settling = match watch.last_unsettled {
        None => 0.0,
        Some(t) if t >= study.stop - 1e-9 => f64::INFINITY,
        Some(t) => t + study.step,
    };
    Ok(Flight {
        metrics: Metrics {
            rms: watch.squares.map(|s| (s / n).sqrt()),
            max_error: watch.max_error,
            max_tilt: watch.max_tilt,
            effort: watch.effort,
            saturated: watch.saturated,
            settling,
        },
        encounters: study.world.as_ref().map(|_| encounters(&worlds)),
        series: watch.series,
    })
}

/// The World observers of an initialized system with a course: one, seeing the plant.
fn worlds(sim: &mut Simulation, system: &ssp::System) -> Result<Vec<collisions::Collisions>> {
    let worlds = collisions::Collisions::of(sim, system).context("the World")?;
    if !worlds.iter().any(|w| !w.scene.vehicles.is_empty()) {
        bail!("the World sees no vehicle: nothing feeds its slot 1");
    }
    Ok(worlds)
}

fn encounters(worlds: &[collisions::Collisions]) -> Encounters {
    Encounters {
        collisions: worlds.iter().map(|w| w.events.len()).sum(),
        min_clearance: worlds
            .iter()
            .map(|w| w.min_clearance())
            .fold(f64::INFINITY, f64::min),
        crashes: worlds.iter().map(|w| w.crashes.len()).sum(),
    }
}
