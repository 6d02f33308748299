//! `quadfmu bench`: the same system through the native master and through the Python
//! masters (a plain fmpy loop and fmpy.ssp), measured in one run, with the ratios. Every
//! time counts the same work: loading the system and its FMUs, initializing, running,
//! and (native) writing the CSV of every output.

use std::path::PathBuf;
use std::process::{Command, ExitCode};

use anyhow::{Context, anyhow};

use crate::run::{factor, timed_run};
use crate::{BenchArgs, Outcome, files, say};

pub fn command(args: BenchArgs) -> Outcome {
    cosim::fmu_log::install(true);
    let (system, _bundled) = match &args.system {
        Some(p) => (p.clone(), None),
        None => files::bundled_system()?,
    };
    let out = tempfile::Builder::new()
        .prefix("quadfmu-bench-")
        .tempdir()
        .context("temporary directory")?;
    let mut walls = Vec::new();
    let mut simulated = 0.0;
    for _ in 0..args.repeat {
        let (wall, sim) = timed_run(&system, &out.path().join("results.csv"))?;
        simulated = sim;
        walls.push(wall);
    }
    walls.sort_by(f64::total_cmp);
    let native = walls[0];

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
    let field = |name: &str| {
        times[name]
            .as_f64()
            .ok_or_else(|| anyhow!("no {name} in {times}"))
    };
    let (loop_time, ssp_time) = (field("fmpy_loop")?, field("fmpy_ssp")?);

    say!(
        "{}: {simulated} s simulated; each time counts loading, initializing and running; best of {} native runs, one run of each Python master",
        system.display(),
        walls.len()
    );
    say!("");
    say!("| master | wall time [s] | real-time factor | native is faster by |");
    say!("|---|---|---|---|");
    for (name, wall) in [
        (
            "quadfmu run (jacobi-feedthrough, CSV of every output)",
            native,
        ),
        (
            "plain fmpy FMU2Slave loop (jacobi-feedthrough, no file)",
            loop_time,
        ),
        ("fmpy.ssp.simulate_ssp (jacobi)", ssp_time),
    ] {
        say!(
            "| {name} | {wall:.4} | {} | {:.1}x |",
            factor(simulated / wall),
            wall / native
        );
    }
    say!("");
    say!(
        "native median of {} runs: {:.4} s",
        walls.len(),
        walls[walls.len() / 2]
    );
    Ok(ExitCode::SUCCESS)
}
