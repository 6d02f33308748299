//! `quadfmu run`, `sweep` and `compare` as Python functions: the same library calls the
//! command line makes (so the same numbers), without the GIL, stopped by Ctrl-C. Python
//! (quadfmu/__init__.py) turns keyword arguments into the command's options and the
//! results into DataFrames.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use cosim::results::{self, ColumnType, Recorder};
use cosim::{Observer, Simulation};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use serde_json::{Value, json};

use crate::errors::to_py;

/// The selected columns of every `every`-th point, kept in memory: what the CSV writer
/// would write, as numbers.
struct Memory {
    columns: Vec<usize>,
    every: u64,
    seen: u64,
    /// Row-major: the time, then the columns.
    data: Vec<f64>,
}

impl Observer for Memory {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        let due = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if due {
            self.data.push(t);
            self.data.extend(self.columns.iter().map(|&i| row[i]));
        }
        Ok(())
    }
}

/// How a column's numbers read: as the CSV writer reads them.
fn kind_name(kind: ColumnType) -> &'static str {
    match kind {
        ColumnType::Real => "real",
        ColumnType::Integer => "integer",
        ColumnType::Boolean => "boolean",
        ColumnType::Int64 => "int64",
        ColumnType::UInt64 => "uint64",
        ColumnType::String => "string",
        ColumnType::Binary => "binary",
    }
}

/// A run's results: the recorded table and what the watchers found.
struct Ran {
    names: Vec<String>,
    kinds: Vec<&'static str>,
    data: Vec<f64>,
    /// String and binary columns (by position among the recorded), their texts per row.
    texts: Vec<(usize, Vec<String>)>,
    extras: Value,
}

fn metrics_json(m: &metrics::Metrics) -> Value {
    let [x, y, z] = m.rms;
    json!({
        "rms_x": x, "rms_y": y, "rms_z": z,
        "max_yaw": m.max_yaw, "overshoot_pct": m.overshoot_pct, "settling_s": m.settling_s,
    })
}

/// The most a run keeps in memory without `force` (as the command line refuses to write
/// more than 10 GB of results without `--force`).
const IN_MEMORY: u64 = 4_000_000_000;

/// `quadfmu run` with `args`, into memory (and into `args.out` where given).
fn fly(args: &cli::RunArgs, stop: &AtomicBool) -> Result<Ran> {
    let force = args.force;
    if args.view || args.realtime.is_some() {
        return Err(::sweep::Refused(
            "view and realtime are the command line's (quadfmu run --view); from Python, \
             watch the results with quadfmu.view(...)"
                .into(),
        )
        .into());
    }
    cli::run::check_usage(args)?;
    let mut p = cli::run::prepare(args)?;
    if args.strict && !p.warnings.is_empty() {
        return Err(anyhow!(
            "{} warning(s), and strict makes them errors: {}",
            p.warnings.len(),
            p.warnings.join("; ")
        ));
    }
    let every = cli::run::every(args.output_interval, &p.plan)?;
    // A pattern that selects nothing is a usage error, as on the command line.
    let selected = results::select(&p.sim.columns, &args.record)
        .map_err(|e| ::sweep::Refused(format!("{e:#}")))?;
    let names: Vec<String> = selected.iter().map(|&i| p.sim.columns[i].clone()).collect();
    let types: Vec<ColumnType> = selected.iter().map(|&i| p.sim.column_type(i)).collect();
    let rows = (p.plan.count() + 1).div_ceil(every);
    let bytes = rows
        .saturating_mul(selected.len() as u64 + 1)
        .saturating_mul(8);
    if bytes > IN_MEMORY && !force {
        return Err(::sweep::Refused(format!(
            "this run's results ({rows} rows of {} columns) would take {:.1} GB in memory; \
             output_interval or record keep less, or force=True keeps them",
            selected.len() + 1,
            bytes as f64 / 1e9
        ))
        .into());
    }
    let mut memory = Memory {
        columns: selected.clone(),
        every,
        seen: 0,
        data: Vec::new(),
    };
    memory
        .data
        .try_reserve_exact(bytes as usize / 8)
        .map_err(|_| {
            anyhow!(
                "cannot hold {:.1} GB of results in memory",
                bytes as f64 / 1e9
            )
        })?;
    let mut file = match &args.out {
        Some(out) => {
            ::sweep::check::result_file(out, "out")?;
            Some(Recorder::create(&p.sim, out, selected.clone(), every)?)
        }
        None => None,
    };
    let mut watch = cli::run::Watchers::of(&mut p, args.stop_on_crash)?;
    let started = Instant::now();
    let outcome = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut memory];
        if let Some(f) = file.as_mut() {
            observers.push(f);
        }
        observers.extend(watch.observers());
        cosim::run::run(&mut p.sim, &p.plan, &mut observers, stop, &mut |_, _| {})
    };
    let wall = started.elapsed().as_secs_f64();
    let flushed = file.map(Recorder::finish);
    let outcome = outcome?;
    if let Some(f) = flushed {
        f.context("the results file")?;
    }
    if !outcome.interrupted {
        p.sim.terminate()?;
    }
    let texts = texts(&p.sim, &types, &memory.data, names.len());
    let label = format!("quadfmu run ({})", p.sim.options.algorithm.name());
    let mut vehicles = serde_json::Map::new();
    for (vehicle, m) in watch.metrics(&p.sim) {
        vehicles.insert(vehicle, metrics_json(&m));
    }
    let single = watch.tracking.as_ref().and_then(|t| t.tracker.metrics());
    let report = single.map(|m| {
        metrics::report(
            &m,
            &watch.more(),
            &label,
            cli::run::seed_scenario(args, &p.system),
        )
    });
    let rotors = watch
        .rotors
        .as_ref()
        .map(|r| json!({"max_tilt_deg": r.max_tilt.to_degrees(), "saturated_s": r.saturated}));
    let worlds: Vec<Value> = watch
        .worlds
        .iter()
        .map(|w| {
            json!({
                "instance": w.scene.instance,
                "collisions": w.events,
                "crashes": w.crashes,
                "closest": w.closest(),
                "min_clearance": w.min_clearance(),
            })
        })
        .collect();
    let swarms: Vec<Value> = watch
        .swarms
        .iter()
        .map(|s| {
            json!({
                "instance": s.instance,
                "all_arrived": s.all_arrived(),
                "arrivals": s.arrivals.iter().map(|a| json!({
                    "slot": a.slot, "vehicle": a.vehicle, "time": a.time,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let extras = json!({
        "system": p.system.name,
        "label": p.label,
        "algorithm": p.sim.options.algorithm.name(),
        "plan": p.plan.describe(),
        "steps": outcome.steps,
        "end": outcome.end,
        "interrupted": outcome.interrupted,
        "ended": outcome.ended.as_ref().map(|(fmu, t)| json!({"fmu": fmu, "time": t})),
        "stopped": outcome.stopped,
        "wall_s": wall,
        "warnings": p.warnings,
        "notes": p.notes,
        "metrics": single.as_ref().map(metrics_json),
        "vehicles": vehicles,
        "rotors": rotors,
        "report": report,
        "worlds": worlds,
        "swarms": swarms,
        "out": args.out.as_ref().map(|o| o.display().to_string()),
    });
    Ok(Ran {
        names,
        kinds: types.iter().map(|&k| kind_name(k)).collect(),
        data: memory.data,
        texts,
        extras,
    })
}

/// The texts of the string and binary columns (a row holds a text's number), binaries in
/// hexadecimal as the CSV has them.
fn texts(
    sim: &Simulation,
    types: &[ColumnType],
    data: &[f64],
    width: usize,
) -> Vec<(usize, Vec<String>)> {
    let stride = width + 1;
    types
        .iter()
        .enumerate()
        .filter(|(_, k)| matches!(k, ColumnType::String | ColumnType::Binary))
        .map(|(j, k)| {
            let column = data
                .chunks_exact(stride)
                .map(|row| {
                    let bytes = sim.texts.get(row[j + 1].to_bits());
                    match k {
                        ColumnType::String => String::from_utf8_lossy(&bytes).into_owned(),
                        _ => cosim::slave::to_hex(&bytes),
                    }
                })
                .collect();
            (j, column)
        })
        .collect()
}

/// `quadfmu run ARGV…` in the process: `(names, kinds, data bytes, texts, extras JSON)`.
#[pyfunction]
pub fn run(py: Python<'_>, argv: Vec<String>) -> PyResult<Py<PyAny>> {
    cosim::fmu_log::install(true);
    let args = cli::run_args(&argv).map_err(|e| crate::errors::usage(&e))?;
    let ran = crate::interrupt::interruptible(py, |stop| fly(&args, stop))?.map_err(to_py)?;
    let data = PyBytes::new_with(py, ran.data.len() * 8, |buf| {
        for (chunk, x) in buf.chunks_exact_mut(8).zip(&ran.data) {
            chunk.copy_from_slice(&x.to_ne_bytes());
        }
        Ok(())
    })?;
    drop(ran.data);
    let out = (
        ran.names,
        ran.kinds,
        data,
        ran.texts,
        ran.extras.to_string(),
    );
    Ok(out.into_pyobject(py)?.into_any().unbind())
}

/// `quadfmu sweep CAMPAIGN --out OUT`: the sweep's report as JSON (its files, runs).
#[pyfunction]
#[pyo3(signature = (campaign, out, default_system, workers=None, force=false))]
pub fn sweep(
    py: Python<'_>,
    campaign: PathBuf,
    out: PathBuf,
    default_system: PathBuf,
    workers: Option<usize>,
    force: bool,
) -> PyResult<String> {
    cosim::fmu_log::install(true);
    let work = |stop: &AtomicBool| -> Result<String> {
        let text = std::fs::read_to_string(&campaign)
            .with_context(|| format!("{}", campaign.display()))?;
        let parsed =
            ::sweep::Campaign::read(&campaign).map_err(|e| ::sweep::Refused::from_error(&e))?;
        let system = parsed.system.clone().unwrap_or(default_system.clone());
        let request = ::sweep::Request {
            campaign: parsed,
            text,
            system,
            out: out.clone(),
            workers: workers.unwrap_or_else(rayon::current_num_threads),
            shard: None,
            force,
        };
        let report = ::sweep::sweep(&request, stop, &|_, _| {})?;
        let failed = report.rows.iter().filter(|r| !r.ok()).count();
        // As the command line (exit status 1): a campaign whose every run failed.
        if !report.interrupted && !report.rows.is_empty() && failed == report.rows.len() {
            let first = &report.rows[0];
            return Err(anyhow!(
                "every run of campaign {} failed ({failed} of {failed}; their errors are in the table); run {}: {}",
                request.campaign.name,
                first.run,
                first.error
            ));
        }
        Ok(json!({
            "name": request.campaign.name,
            "files": report.files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "ran": report.ran,
            "resumed": report.resumed,
            "runs": report.rows.len(),
            "failed": failed,
            "interrupted": report.interrupted,
        })
        .to_string())
    };
    crate::interrupt::interruptible(py, work)?.map_err(to_py)
}

/// `quadfmu compare ARGV…`: the tables as printed and the files written, as JSON.
#[pyfunction]
pub fn compare(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    cosim::fmu_log::install(true);
    let args = cli::compare_args(&argv).map_err(|e| crate::errors::usage(&e))?;
    let work = |stop: &AtomicBool| -> Result<String> {
        let study = cli::compare::study(&args).map_err(|f| match f.code {
            2 => ::sweep::Refused(format!("{:#}", f.error)).into(),
            _ => f.error,
        })?;
        let runs = study.runs();
        let results = ::compare::run(study, stop, &|_, _| {})?;
        if stop.load(Ordering::SeqCst) {
            return Err(anyhow!("interrupted"));
        }
        let (written, problems) = ::compare::write(&results, &args.out)?;
        let failed = results
            .outcomes
            .iter()
            .filter(|o| o.flight.is_err())
            .count();
        Ok(json!({
            "tables": ::compare::report::tables(&results),
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "problems": problems,
            "runs": runs,
            "failed": failed,
        })
        .to_string())
    };
    crate::interrupt::interruptible(py, work)?.map_err(to_py)
}

/// The command line itself (`quadfmu ARGS…`, the program's name first): its exit status.
#[pyfunction]
pub fn main(py: Python<'_>, argv: Vec<String>) -> u8 {
    // The command line handles Ctrl-C itself (it stops a run cleanly), as the binary does.
    py.detach(|| cli::main_from(argv))
}
