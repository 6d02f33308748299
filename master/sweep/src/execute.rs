//! Running a campaign's runs in one process: a pool of workers (rayon), each with FMU
//! instances of its own, made once from FMUs unpacked once for all (each library is
//! loaded once) and reset between runs. A run is exactly `quadfmu run --set …` with its
//! values: the same system start values, the same plan, the same algorithm.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Result, anyhow};
use cosim::results::{self, Recorder};
use cosim::{Library, Observer, Plan, Simulation, ssp};

use crate::campaign::{Campaign, Run};
use crate::check::{self, Refused};
use model_description::read::ModelDescription;

/// The tracking metrics of a run, computed as it goes (the one definition, `metrics`).
pub struct Tracking {
    reference: [usize; 4],
    actual: [usize; 4],
    pub tracker: metrics::Tracker,
}

impl Tracking {
    /// For a system with a reference (`x_ref`, …) and a pose (`x`, …); `None` otherwise.
    pub fn of(sim: &Simulation) -> Option<Self> {
        let four = |names: [&str; 4]| {
            sim.columns_of(&names)
                .and_then(|(_, c)| <[usize; 4]>::try_from(c).ok())
        };
        Some(Tracking {
            reference: four(["x_ref", "y_ref", "z_ref", "psi_ref"])?,
            actual: four(["x", "y", "z", "psi"])?,
            tracker: metrics::Tracker::new(),
        })
    }
}

impl Tracking {
    /// One per vehicle of a system of several (`plant_k` tracking `trajectory_k`: the
    /// same number after the last `_`), the first pose of each number; empty when fewer
    /// than two.
    pub fn each(sim: &Simulation) -> Vec<(String, Self)> {
        let with = |names: [&str; 4]| -> Vec<(String, [usize; 4])> {
            sim.slaves
                .iter()
                .filter_map(|s| {
                    let cols: Option<Vec<usize>> = names
                        .iter()
                        .map(|n| sim.column(&format!("{}.{n}", s.name)))
                        .collect();
                    Some((s.name.clone(), cols?.try_into().ok()?))
                })
                .collect()
        };
        let number = |name: &str| {
            name.rsplit_once('_')
                .and_then(|(_, k)| k.parse::<usize>().ok())
        };
        let references = with(["x_ref", "y_ref", "z_ref", "psi_ref"]);
        let mut out: Vec<(String, Self)> = Vec::new();
        for (pose, actual) in with(["x", "y", "z", "psi"]) {
            let Some(k) = number(&pose) else { continue };
            if out.iter().any(|(p, _)| number(p) == Some(k)) {
                continue;
            }
            if let Some((_, reference)) = references.iter().find(|(r, _)| number(r) == Some(k)) {
                let tracker = metrics::Tracker::new();
                out.push((
                    pose,
                    Tracking {
                        reference: *reference,
                        actual,
                        tracker,
                    },
                ));
            }
        }
        if out.len() < 2 { Vec::new() } else { out }
    }

    /// Every vehicle's ([`Tracking::each`]), or the one of a single vehicle
    /// ([`Tracking::of`]): what a campaign's row measures.
    pub fn every(sim: &Simulation) -> Vec<Self> {
        let each: Vec<Self> = Self::each(sim).into_iter().map(|(_, t)| t).collect();
        if each.is_empty() {
            Self::of(sim).into_iter().collect()
        } else {
            each
        }
    }

    /// The columns it reads.
    pub fn columns(&self) -> Vec<usize> {
        self.reference.iter().chain(&self.actual).copied().collect()
    }
}

impl Observer for Tracking {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        self.tracker.sample(
            t,
            self.reference.map(|i| row[i]),
            self.actual.map(|i| row[i]),
        );
        Ok(())
    }
}

/// What a run gave: its metrics, or its error.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub index: u64,
    pub result: std::result::Result<Measured, String>,
}

/// A run's metrics: its tracking (none for a system without a reference; for several
/// vehicles, the worst vehicle's each), and what its Worlds saw (none without one).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measured {
    pub tracking: Option<[f64; 6]>,
    pub world: Option<collisions::Summary>,
}

/// The worst of several vehicles' metrics, each metric on its own (the largest error,
/// overshoot and settling time; NaN if any vehicle's is).
fn worst(each: impl Iterator<Item = [f64; 6]>) -> Option<[f64; 6]> {
    each.reduce(|a, b| {
        std::array::from_fn(|i| {
            if a[i].is_nan() || b[i].is_nan() {
                f64::NAN
            } else {
                a[i].max(b[i])
            }
        })
    })
}

/// A campaign ready to run: its system loaded and its FMUs unpacked once.
pub struct Setup {
    pub campaign: Campaign,
    pub system: ssp::System,
    library: Library,
    pub plan: Plan,
    every: u64,
    /// Where each run's outputs go, when the campaign keeps them.
    pub series: Option<PathBuf>,
    /// The `instance.variable` columns the metrics read (tracking, Worlds), if the system
    /// has any.
    tracked: Option<Vec<String>>,
    /// The system has a World: the table has its columns.
    pub world: bool,
    /// How many columns a run's time series has (its outputs).
    outputs: usize,
}

impl Setup {
    /// `system`: the campaign's system file (the caller resolves the default). A campaign
    /// whose names, values or plan the system cannot take is [`Refused`] here, before any
    /// run.
    pub fn new(campaign: Campaign, system: &Path, series: Option<PathBuf>) -> Result<Setup> {
        let loaded = ssp::load(system, system)?;
        let library = Library::load(&loaded)?;
        let e = &loaded.experiment;
        let start = campaign.start.or(e.start).unwrap_or(0.0);
        let stop = campaign.stop.or(e.stop).unwrap_or(10.0);
        let step = campaign.step.or(e.step).unwrap_or(1e-3);
        // As `quadfmu run`: a shorter last step only if every FMU can take one.
        let probe = Simulation::from_library(&loaded, &library, cosim::Options::default())?;
        let fixed = probe
            .slaves
            .iter()
            .find(|s| !s.can_vary_step())
            .map(|s| s.label.clone());
        let trackings = Tracking::every(&probe);
        let world_columns = collisions::columns(&probe, &loaded);
        let world = !world_columns.is_empty();
        let mut read: Vec<String> = trackings
            .iter()
            .flat_map(Tracking::columns)
            .map(|i| probe.columns[i].clone())
            .collect();
        read.extend(world_columns);
        let tracked = (!read.is_empty()).then_some(read);
        let components: Vec<(&str, &ModelDescription)> = probe
            .slaves
            .iter()
            .map(|s| (s.name.as_str(), &s.description))
            .collect();
        check::campaign(&campaign, &components)?;
        let outputs = probe.columns.len();
        drop(probe);
        let plan = Plan::new(start, stop, step, fixed.as_deref())
            .map_err(|e| Refused(format!("the campaign's plan: {e:#}")))?;
        let every = match campaign.output_interval {
            None => 1,
            Some(dt) => {
                let n = dt / step;
                if !(n >= 1.0 && (n - n.round()).abs() <= 1e-9 * n) {
                    return Err(Refused(format!(
                        "output_interval {dt}: must be a positive multiple of the step {step}"
                    ))
                    .into());
                }
                n.round() as u64
            }
        };
        let series = series.filter(|_| campaign.time_series);
        Ok(Setup {
            campaign,
            system: loaded,
            library,
            plan,
            every,
            series,
            tracked,
            world,
            outputs,
        })
    }

    /// About how many bytes `runs` runs' time series take as CSV (0 without them).
    pub fn series_bytes(&self, runs: u64) -> u64 {
        if self.series.is_none() {
            return 0;
        }
        let rows = (self.plan.count() + 1).div_ceil(self.every);
        results::csv_size(rows, self.outputs).saturating_mul(runs)
    }

    /// The file run `index`'s outputs go to.
    pub fn series_file(&self, index: u64) -> Option<PathBuf> {
        self.series
            .as_ref()
            .map(|d| d.join(format!("run_{index:06}.csv")))
    }

    pub fn simulation(&self) -> Result<Simulation> {
        Simulation::from_library(&self.system, &self.library, self.options())
    }

    /// Without a time series a run reads only the connected outputs and the tracking's:
    /// less through the FMI boundary, the same values.
    fn options(&self) -> cosim::Options {
        let outputs = match (&self.series, &self.tracked) {
            (None, Some(names)) => Some(names.clone()),
            _ => None,
        };
        cosim::Options {
            outputs,
            ..cosim::Options::default()
        }
    }

    /// One run on `sim` (fresh or reset).
    fn fly(&self, sim: &mut Simulation, run: &Run, stop: &AtomicBool) -> Result<Measured> {
        let p = &self.plan;
        sim.initialize(p.start, Some(p.stop), &run.start_values())?;
        let mut tracking = Tracking::every(sim);
        let mut worlds = collisions::Collisions::of(sim, &self.system)?;
        let mut series = match self.series_file(run.index) {
            Some(file) => {
                let columns = results::select(&sim.columns, &[])?;
                Some(Recorder::create(sim, &file, columns, self.every)?)
            }
            None => None,
        };
        let outcome = {
            let mut observers: Vec<&mut dyn Observer> = Vec::new();
            for t in tracking.iter_mut() {
                observers.push(t);
            }
            for w in worlds.iter_mut() {
                observers.push(w);
            }
            if let Some(s) = series.as_mut() {
                observers.push(s);
            }
            cosim::run::run(sim, p, &mut observers, stop, &mut |_, _| {})
        };
        if let Some(s) = series {
            s.finish()?;
        }
        let outcome = outcome?;
        if outcome.interrupted {
            return Err(anyhow!("interrupted"));
        }
        sim.terminate()?;
        let each: Option<Vec<[f64; 6]>> = tracking
            .iter()
            .map(|t| t.tracker.metrics().map(|m| m.values()))
            .collect();
        Ok(Measured {
            tracking: each.and_then(|e| worst(e.into_iter())),
            world: collisions::summary(&worlds),
        })
    }

    /// Runs `todo` (run numbers) on `workers` threads; `done` hears each outcome as it
    /// comes (from any thread). Stops taking runs when `stop` is set; a run cut short is
    /// not reported. Returns the outcomes in run order.
    pub fn execute(
        &self,
        todo: &[u64],
        workers: usize,
        stop: &AtomicBool,
        done: &(dyn Fn(&Outcome) + Sync),
    ) -> Result<Vec<Outcome>> {
        let next = AtomicUsize::new(0);
        let outcomes = Mutex::new(Vec::with_capacity(todo.len()));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers.max(1))
            .build()?;
        pool.broadcast(|_| {
            // This worker's FMU instances, made on first use and reset between runs; after
            // a failure they are dropped and made anew.
            let mut sim: Option<Simulation> = None;
            let mut used = false;
            loop {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&index) = todo.get(k) else { break };
                let run = self.campaign.run(index);
                let result = (|| -> Result<Measured> {
                    if sim.is_none() {
                        sim = Some(self.simulation()?);
                        used = false;
                    }
                    let s = sim.as_mut().expect("made above");
                    if used {
                        s.reset()?;
                    }
                    used = true;
                    self.fly(s, &run, stop)
                })();
                if result.is_err() {
                    sim = None;
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                }
                let outcome = Outcome {
                    index,
                    result: result.map_err(|e| format!("{e:#}")),
                };
                done(&outcome);
                outcomes.lock().expect("no panics hold it").push(outcome);
            }
        });
        let mut outcomes = outcomes.into_inner().expect("no panics hold it");
        outcomes.sort_by_key(|o| o.index);
        Ok(outcomes)
    }
}
