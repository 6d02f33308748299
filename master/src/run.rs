//! `quadfmu run`: load a system, run it, write the CSV, print the tracking table.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::metrics::{self, Trace};
use crate::results::CsvWriter;
use crate::simulation::{Algorithm, Experiment, Simulation};
use crate::ssd;
use quadrotor_plant::telemetry::{Frame as Telemetry, INTERVAL, Pacer, RateLimiter};

pub struct Options {
    pub system: PathBuf,
    pub out: Option<PathBuf>,
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub sets: Vec<(String, String, String)>,
    pub algorithm: Algorithm,
    pub quiet: bool,
    /// Serve the live viewer while running.
    pub view: Option<crate::view::ViewOptions>,
    /// Simulated seconds per wall second; 0 = as fast as possible.
    pub realtime: f64,
}

pub struct Outcome {
    pub steps: usize,
    pub simulated: f64,
    pub wall: f64,
    pub metrics: Option<metrics::Metrics>,
    pub csv: PathBuf,
}

/// Columns of a tracking system: reference outputs x_ref…psi_ref of one component and
/// pose outputs x, y, z, psi of another.
/// The columns of four outputs of one component, in the order of `names`.
fn four_columns(sim: &Simulation, names: [&str; 4]) -> Option<[usize; 4]> {
    sim.columns_of(&names).and_then(|(_, c)| c.try_into().ok())
}

fn tracking_columns(sim: &Simulation) -> Option<([usize; 4], [usize; 4])> {
    Some((
        four_columns(sim, ["x_ref", "y_ref", "z_ref", "psi_ref"])?,
        four_columns(sim, ["x", "y", "z", "psi"])?,
    ))
}

pub fn run(o: &Options) -> Result<Outcome> {
    let system = ssd::load(&o.system)?;
    let e = Experiment {
        start: o.start.or(system.experiment.start).unwrap_or(0.0),
        stop: o.stop.or(system.experiment.stop).unwrap_or(10.0),
        step: o.step.or(system.experiment.step).unwrap_or(1e-3),
    };
    let valid = e.step > 0.0 && e.step.is_finite() && e.stop > e.start;
    if !valid {
        return Err(Error::msg(format!(
            "the experiment needs step > 0 and stop > start (got start {}, stop {}, step {})",
            e.start, e.stop, e.step
        )));
    }
    let mut sim = Simulation::new(&system)?;
    let mut values: Vec<(String, String, String)> = Vec::new();
    for c in &system.components {
        for (name, value) in &c.parameters {
            values.push((c.name.clone(), name.clone(), value.clone()));
        }
    }
    values.extend(o.sets.iter().cloned());
    sim.initialize(&e, &values)?;

    let csv_path = o
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("results/{}.csv", system.name)));
    let mut csv = CsvWriter::create(&csv_path, &sim.columns)?;
    let tracking = tracking_columns(&sim);
    let live = match &o.view {
        Some(v) => Some(LiveView::start(v, &mut sim, &system, &o.system)?),
        None => None,
    };
    let mut trace = Trace::default();
    let steps = ((e.stop - e.start) / e.step).round() as usize;
    let mut progress = Progress::new(steps, !o.quiet && std::io::stderr().is_terminal());
    let started = Instant::now();

    let mut live = live;
    let mut record = |sim: &mut Simulation, t: f64, csv: &mut CsvWriter| -> Result<()> {
        let row = sim.sample()?;
        csv.row(t, row)?;
        if let Some(v) = &mut live {
            v.offer(t, row, o.realtime)?;
        }
        if let Some((r, a)) = tracking {
            trace.time.push(t);
            for i in 0..4 {
                trace.reference[i].push(row[r[i]]);
                trace.actual[i].push(row[a[i]]);
            }
        }
        Ok(())
    };
    let outcome = (|| -> Result<()> {
        for k in 0..steps {
            let t = e.start + k as f64 * e.step;
            sim.exchange(o.algorithm)?;
            record(&mut sim, t, &mut csv)?;
            sim.do_step(t, e.step)?;
            progress.update(k + 1, t + e.step);
        }
        sim.exchange(o.algorithm)?;
        record(&mut sim, e.start + steps as f64 * e.step, &mut csv)?;
        sim.terminate()
    })();
    progress.finish();
    // Whatever happened, the rows written so far stay on disk.
    let flushed = csv.finish();
    outcome.map_err(|err| {
        Error::msg(format!(
            "{err} (results up to the failure are in {})",
            csv_path.display()
        ))
    })?;
    flushed?;
    let wall = started.elapsed().as_secs_f64();
    Ok(Outcome {
        steps,
        simulated: e.stop - e.start,
        wall,
        metrics: trace.metrics(),
        csv: csv_path,
    })
}

/// A one-line progress bar on a terminal, redrawn at most every percent.
struct Progress {
    total: usize,
    shown: usize,
    enabled: bool,
}

impl Progress {
    fn new(total: usize, enabled: bool) -> Self {
        Progress {
            total,
            shown: usize::MAX,
            enabled: enabled && total >= 100_000,
        }
    }

    fn update(&mut self, done: usize, t: f64) {
        if !self.enabled {
            return;
        }
        let percent = done * 100 / self.total.max(1);
        if percent != self.shown {
            self.shown = percent;
            let bar = "#".repeat(percent / 4);
            eprint!("\r[{bar:<25}] {percent:3}%  t = {t:.2} s");
        }
    }

    fn finish(&self) {
        if self.enabled {
            eprintln!();
        }
    }
}

/// The first of `starts`' folders and their ancestors that holds `relative`.
pub fn find_upwards(starts: &[PathBuf], relative: &str) -> Option<PathBuf> {
    starts
        .iter()
        .flat_map(|p| p.ancestors())
        .find(|d| d.join(relative).exists())
        .map(Path::to_path_buf)
}

/// The working directory, then the binary: where the checkout's files are looked for.
pub fn search_starts() -> Vec<PathBuf> {
    std::env::current_dir()
        .into_iter()
        .chain(std::env::current_exe())
        .collect()
}

/// The bundled seed scenario: `fmu/CircleTracking.ssp` in a folder above the binary
/// (target/release/quadfmu → target/fmu/CircleTracking.ssp), or $QUADFMU_SSP.
pub fn bundled_system() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("QUADFMU_SSP") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe()
        .map_err(|e| Error::msg(format!("cannot locate the quadfmu binary: {e}")))?;
    const SSP: &str = "fmu/CircleTracking.ssp";
    find_upwards(&[exe], SSP).map(|root| root.join(SSP)).ok_or_else(|| {
        Error::msg("no bundled seed scenario found (target/fmu/CircleTracking.ssp); run `make fmus` or pass an SSP file")
    })
}

pub fn print_summary(o: &Options, outcome: &Outcome, system: &Path) {
    let rtf = outcome.simulated / outcome.wall.max(1e-12);
    println!(
        "{}: {} steps of {} s, {} algorithm, {:.3} s wall time ({:.0}x real time)",
        system.display(),
        outcome.steps,
        outcome.simulated / outcome.steps.max(1) as f64,
        o.algorithm.name(),
        outcome.wall,
        rtf
    );
    println!("results: {}", outcome.csv.display());
    if let Some(m) = &outcome.metrics {
        println!();
        print!(
            "{}",
            metrics::table(m, &format!("quadfmu run ({})", o.algorithm.name()))
        );
    }
}

/// The live view of a running simulation: frames to the page at ~60 Hz of wall clock
/// (dropping the rest, so an unpaced run is never slowed), and optional pacing.
struct LiveView {
    hub: std::sync::Arc<crate::view::Hub>,
    pose: [usize; 6],
    omega: Option<[usize; 4]>,
    reference: Option<[usize; 4]>,
    /// The plant's own telemetry pacing and rate limit, applied to the whole run.
    limiter: RateLimiter,
    pacer: Pacer,
}

impl LiveView {
    fn start(
        v: &crate::view::ViewOptions,
        sim: &mut Simulation,
        ssp: &ssd::System,
        system: &Path,
    ) -> Result<Self> {
        let (plant, pose) = sim
            .columns_of(&["x", "y", "z", "phi", "theta", "psi"])
            .ok_or_else(|| {
                Error::msg("--view needs a component with outputs x, y, z, phi, theta, psi")
            })?;
        let pose: [usize; 6] = pose.try_into().map_err(|_| Error::msg("pose columns"))?;
        let omega = four_columns(sim, ["omega[1]", "omega[2]", "omega[3]", "omega[4]"]);
        let reference = four_columns(sim, ["x_ref", "y_ref", "z_ref", "psi_ref"]);
        // CAD meshes and the arm come from the plant's FMU (the component with the pose).
        let plant_name = sim.slaves[plant].name.clone();
        let mut look = match ssp.components.iter().find(|c| c.name == plant_name) {
            Some(c) => crate::view::look_from_fmu(&c.fmu)?,
            None => crate::view::Look::default(),
        };
        // The values this run uses (after --set), not just the FMU's start values.
        {
            let s = &mut sim.slaves[plant];
            for (var, slot) in [("l", &mut look.l), ("kb", &mut look.kb)] {
                let vr = s
                    .variable(var)
                    .filter(|v| v.ty == crate::slave::VarType::Real)
                    .map(|v| v.vr);
                let mut value = [0.0];
                if let Some(vr) = vr
                    && s.get_real(&[vr], &mut value).is_ok()
                {
                    *slot = value[0];
                }
            }
        }
        let hub = std::sync::Arc::new(crate::view::Hub::default());
        let url = crate::view::start(
            v,
            Some(std::sync::Arc::clone(&hub)),
            None,
            system.display().to_string(),
            look,
        )?;
        println!("quadfmu viewer (live): {url}");
        Ok(LiveView {
            hub,
            pose,
            omega,
            reference,
            limiter: RateLimiter::new(INTERVAL),
            pacer: Pacer::new(),
        })
    }

    fn offer(&mut self, t: f64, row: &[f64], realtime: f64) -> Result<()> {
        self.pacer.wait(t, realtime).map_err(Error::msg)?;
        if !self.limiter.ready(Instant::now()) {
            return Ok(());
        }
        let p = self.pose;
        self.hub.publish(&crate::view::Frame {
            pose: Telemetry {
                time: t,
                position: [row[p[0]], row[p[1]], row[p[2]]],
                attitude: [row[p[3]], row[p[4]], row[p[5]]],
                omega: self.omega.map(|c| c.map(|i| row[i])).unwrap_or([0.0; 4]),
            },
            reference: self.reference.map(|c| c.map(|i| row[i])),
        });
        Ok(())
    }
}
