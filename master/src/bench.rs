//! `quadfmu bench`: the same system through the native master and through the Python
//! masters (a plain fmpy loop and fmpy.ssp), measured in one run, with the ratios.

use std::path::PathBuf;
use std::process::Command;

use crate::error::{Error, Result};
use crate::run::{self, Options};
use crate::simulation::Algorithm;

pub fn bench(args: &[String]) -> Result<()> {
    let mut system = None;
    let mut python = None;
    let mut repeat = 5usize;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--python" => {
                python = Some(PathBuf::from(
                    it.next()
                        .ok_or_else(|| Error::msg("--python needs a path"))?,
                ))
            }
            "--repeat" => {
                let n = it
                    .next()
                    .ok_or_else(|| Error::msg("--repeat needs a number"))?;
                repeat = n
                    .parse()
                    .map_err(|_| Error::msg(format!("--repeat {n}: not a number")))?;
            }
            p if system.is_none() && !p.starts_with('-') => system = Some(PathBuf::from(p)),
            other => return Err(Error::msg(format!("bench: unexpected argument {other}"))),
        }
    }
    let system = match system {
        Some(p) => p,
        None => run::bundled_system()?,
    };
    let out = tempfile::Builder::new()
        .prefix("quadfmu-bench-")
        .tempdir()
        .map_err(|e| Error::msg(format!("temporary directory: {e}")))?;
    let options = Options {
        system: system.clone(),
        out: Some(out.path().join("results.csv")),
        start: None,
        stop: None,
        step: None,
        sets: Vec::new(),
        algorithm: Algorithm::GaussSeidel,
        quiet: true,
        view: None,
        realtime: 0.0,
    };
    let mut walls = Vec::new();
    let mut simulated = 0.0;
    for _ in 0..repeat.max(1) {
        let o = run::run(&options)?;
        simulated = o.simulated;
        walls.push(o.wall);
    }
    walls.sort_by(f64::total_cmp);
    let native = walls[0];

    let root = run::find_upwards(&run::search_starts(), "evaluation/bench_python.py").ok_or_else(
        || Error::msg("cannot find the quadfmu checkout (evaluation/) for the Python side"),
    )?;
    let python = python.unwrap_or_else(|| {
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
        .map_err(|e| Error::msg(format!("{}: {e}", python.display())))?;
    if !output.status.success() {
        return Err(Error::msg(format!(
            "the Python side failed: {}",
            String::from_utf8_lossy(&output.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let field = |name: &str| -> Result<f64> {
        let key = format!("\"{name}\": ");
        let start = text
            .find(&key)
            .ok_or_else(|| Error::msg(format!("no {name} in {text}")))?
            + key.len();
        let end = text[start..]
            .find([',', '}'])
            .map(|e| e + start)
            .unwrap_or(text.len());
        text[start..end]
            .trim()
            .parse()
            .map_err(|_| Error::msg(format!("bad {name} in {text}")))
    };
    let gs = field("gauss_seidel")?;
    let ssp = field("fmpy_ssp")?;

    println!(
        "{}: {simulated} s simulated, best of {} native runs, one run of each Python master",
        system.display(),
        walls.len()
    );
    println!();
    println!("| master | wall time [s] | real-time factor | native is faster by |");
    println!("|---|---|---|---|");
    for (name, wall) in [
        ("quadfmu run (gauss-seidel, CSV of every output)", native),
        ("plain fmpy FMU2Slave loop (gauss-seidel)", gs),
        ("fmpy.ssp.simulate_ssp (jacobi)", ssp),
    ] {
        println!(
            "| {name} | {wall:.4} | {:.0}x | {:.1}x |",
            simulated / wall,
            wall / native
        );
    }
    println!();
    println!(
        "native median of {} runs: {:.4} s",
        walls.len(),
        walls[walls.len() / 2]
    );
    Ok(())
}
