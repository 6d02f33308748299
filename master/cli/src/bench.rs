//! `quadfmu bench`: the same system through the native master and through the Python
//! masters (a plain fmpy loop and fmpy.ssp), measured in one run, with the ratios. Every
//! time counts the same work: loading the system and its FMUs, initializing, running,
//! and (native) writing the CSV of every output.

use std::path::PathBuf;
use std::process::{Command, ExitCode};

use anyhow::{Context, anyhow};

use crate::run::{Phases, factor, timed_run};
use crate::{BenchArgs, Outcome, files, say};

pub fn command(args: BenchArgs) -> Outcome {
    cosim::fmu_log::install(true);
    let (system, bundled) = match &args.system {
        Some(p) => (p.clone(), None),
        None => files::bundled_system()?,
    };
    let shown = match &bundled {
        Some(_) => "CircleTracking.ssp (the seed scenario built into quadfmu)".to_string(),
        None => system.display().to_string(),
    };
    let out = tempfile::Builder::new()
        .prefix("quadfmu-bench-")
        .tempdir()
        .context("temporary directory")?;
    let mut runs = Vec::new();
    for _ in 0..args.repeat {
        runs.push(timed_run(&system, &out.path().join("results.csv"))?);
    }
    // Each phase's best is the one least disturbed by the rest of the machine.
    let best = |phase: fn(&Phases) -> f64| runs.iter().map(phase).fold(f64::INFINITY, f64::min);
    let native = Phases {
        load: best(|p| p.load),
        run: best(|p| p.run),
        simulated: runs[0].simulated,
    };
    let simulated = native.simulated;

    let root = files::find_upwards(&files::search_starts(), "evaluation/bench_python.py")
        .and_then(|p| p.parent()?.parent().map(|r| r.to_path_buf()))
        .ok_or_else(|| {
            anyhow!(
                "cannot find the quadfmu checkout (evaluation/bench_python.py) for the Python side"
            )
        })?;
    let python = args.python.unwrap_or_else(|| {
        let venv = root.join(".venv/bin/python");
        if venv.exists() {
            venv
        } else {
            PathBuf::from("python3")
        }
    });
    let output = Command::new(&python)
        .args(["-m", "evaluation.bench_python"])
        .arg(&system)
        .current_dir(&root)
        .output()
        .with_context(|| python.display().to_string())?;
    if !output.status.success() {
        return Err(anyhow!(
            "the Python side failed: {}",
            String::from_utf8_lossy(&output.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )
        .into());
    }
    let times: serde_json::Value = serde_json::from_slice(&output.stdout).map_err(|e| {
        anyhow!(
            "the Python side printed no JSON ({e}): {}",
            String::from_utf8_lossy(&output.stdout)
        )
    })?;
    // Campaigns: many runs of the system in one process, as `quadfmu sweep` runs them.
    let workers = rayon::current_num_threads();
    let campaign = sweep::throughput(&system, args.campaign_runs, workers, args.repeat as usize)?;
    let seconds = |master: &str, phase: &str| {
        times[master][phase]
            .as_f64()
            .ok_or_else(|| anyhow!("no {master}.{phase} in {times}"))
    };
    let fmpy_loop = Phases {
        load: seconds("fmpy_loop", "load")?,
        run: seconds("fmpy_loop", "run")?,
        simulated,
    };
    let fmpy_ssp = seconds("fmpy_ssp", "total")?;

    say!(
        "{shown}: {simulated} s simulated; each phase the best of {} native runs, one run of each Python master",
        runs.len()
    );
    say!(
        "load: unpacking the system and its FMUs, instantiating them; run: initializing, stepping and (native) writing the CSV of every output"
    );
    say!("");
    say!(
        "| master | load [s] | run [s] | total [s] | real-time factor, run | real-time factor, total | native is faster by, run / total |"
    );
    say!("|---|---|---|---|---|---|---|");
    let row = |name: &str, load: Option<f64>, run: Option<f64>, total: f64| {
        let show = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.4}"));
        let rtf = |x: Option<f64>| x.map_or("–".to_string(), |x| factor(simulated / x));
        let ratio = |x: Option<f64>, native: f64| {
            x.map_or("–".to_string(), |x| format!("{:.1}x", x / native))
        };
        say!(
            "| {name} | {} | {} | {total:.4} | {} | {} | {} / {} |",
            show(load),
            show(run),
            rtf(run),
            factor(simulated / total),
            ratio(run, native.run),
            ratio(Some(total), native.load + native.run),
        );
    };
    row(
        "quadfmu run (jacobi-feedthrough, CSV of every output)",
        Some(native.load),
        Some(native.run),
        native.load + native.run,
    );
    row(
        "plain fmpy FMU2Slave loop (jacobi-feedthrough, no file)",
        Some(fmpy_loop.load),
        Some(fmpy_loop.run),
        fmpy_loop.load + fmpy_loop.run,
    );
    row("fmpy.ssp.simulate_ssp (jacobi)", None, None, fmpy_ssp);
    say!("");
    let c = &campaign;
    say!(
        "campaign (quadfmu sweep, no time series; best of {}): {} runs of {} steps on {} workers in {:.3} s: \
         {:.3} M drone-steps/s (median {:.3}), {:.1}x one run alone ({:.3} M drone-steps/s); {:.0} kB per vehicle",
        c.repeats,
        c.runs,
        c.steps_per_run,
        c.workers,
        c.wall,
        c.rate / 1e6,
        c.median_rate / 1e6,
        c.rate / c.single_rate,
        c.single_rate / 1e6,
        c.memory_per_vehicle / 1e3
    );
    say!("");
    let median = |phase: fn(&Phases) -> f64| {
        let mut x: Vec<f64> = runs.iter().map(phase).collect();
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    };
    say!(
        "native median of {} runs: load {:.4} s, run {:.4} s ({})",
        runs.len(),
        median(|p| p.load),
        median(|p| p.run),
        factor(simulated / median(|p| p.run))
    );
    Ok(ExitCode::SUCCESS)
}
