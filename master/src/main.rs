//! `quadfmu`: the native co-simulation master.
//!
//! ```text
//! quadfmu run [SYSTEM.ssp] [--out results.csv] [--start T0] [--stop T1] [--step H]
//!             [--set INSTANCE.VARIABLE=VALUE]... [--algorithm gauss-seidel|jacobi] [--quiet]
//! quadfmu bench [SYSTEM.ssp] [--python PYTHON] [--repeat N]
//! quadfmu view RESULTS.csv | --listen PORT [--port P] [--host H]
//! ```

mod bench;
mod error;
mod fmu_log;
mod import;
mod metrics;
mod python_host;
mod results;
mod run;
mod simulation;
mod slave;
mod ssd;
mod view;

use std::path::PathBuf;
use std::process::ExitCode;

use error::{Error, Result};
use simulation::Algorithm;

const USAGE: &str = "usage:
  quadfmu run [SYSTEM.ssp] [--out results.csv] [--start T0] [--stop T1] [--step H]
              [--set INSTANCE.VARIABLE=VALUE]... [--algorithm gauss-seidel|jacobi] [--quiet]
              [--view [--realtime FACTOR] [--port P] [--host H]]
  quadfmu bench [SYSTEM.ssp] [--python PYTHON] [--repeat N]
  quadfmu view RESULTS.csv [--port P] [--host H]      replay a run in the 3D viewer
  quadfmu view --listen PORT [--port P] [--host H]    live from the Quadrotor's telemetry_port
  quadfmu import ASSEMBLY.xml|ROBOT.urdf [-o MyDrone.fmu] [--name MyDrone] [--base Quadrotor.fmu]

Without SYSTEM.ssp both use the bundled seed scenario (target/fmu/CircleTracking.ssp).";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match dispatch(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("quadfmu: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(args: &[String]) -> Result<()> {
    match args.first().map(String::as_str) {
        Some("run") => {
            let options = parse_run(&args[1..])?;
            fmu_log::install(options.quiet);
            let outcome = run::run(&options)?;
            run::print_summary(&options, &outcome, &options.system);
            if options.view.is_some() {
                println!("run finished; the viewer keeps serving until you stop quadfmu (Ctrl+C)");
                loop {
                    std::thread::park();
                }
            }
            Ok(())
        }
        Some("view") => view::command(&args[1..]),
        Some("import") => import::command(&args[1..]),
        Some("bench") => {
            fmu_log::install(true);
            bench::bench(&args[1..])
        }
        Some("-h" | "--help" | "help") => {
            println!("{USAGE}");
            Ok(())
        }
        _ => Err(Error::msg(USAGE)),
    }
}

fn number(flag: &str, text: Option<&String>) -> Result<f64> {
    let text = text.ok_or_else(|| Error::msg(format!("{flag} needs a value")))?;
    text.parse()
        .map_err(|_| Error::msg(format!("{flag} {text}: not a number")))
}

pub fn parse_run(args: &[String]) -> Result<run::Options> {
    let mut o = run::Options {
        system: PathBuf::new(),
        out: None,
        start: None,
        stop: None,
        step: None,
        sets: Vec::new(),
        algorithm: Algorithm::GaussSeidel,
        quiet: false,
        view: None,
        realtime: 0.0,
    };
    let mut view = view::ViewOptions {
        host: "127.0.0.1".into(),
        port: view::DEFAULT_PORT,
    };
    let mut want_view = false;
    let mut system = None;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--out" => {
                o.out = Some(PathBuf::from(
                    it.next().ok_or_else(|| Error::msg("--out needs a file"))?,
                ))
            }
            "--start" => o.start = Some(number("--start", it.next())?),
            "--stop" => o.stop = Some(number("--stop", it.next())?),
            "--step" => o.step = Some(number("--step", it.next())?),
            "--quiet" | "-q" => o.quiet = true,
            "--view" => want_view = true,
            "--realtime" => o.realtime = number("--realtime", it.next())?,
            "--port" => view.port = number("--port", it.next())? as u16,
            "--host" => {
                view.host = it
                    .next()
                    .ok_or_else(|| Error::msg("--host needs an address"))?
                    .clone()
            }
            "--algorithm" => {
                o.algorithm = match it.next().map(String::as_str) {
                    Some("gauss-seidel") => Algorithm::GaussSeidel,
                    Some("jacobi") => Algorithm::Jacobi,
                    other => {
                        return Err(Error::msg(format!(
                            "--algorithm {}: use gauss-seidel or jacobi",
                            other.unwrap_or("")
                        )));
                    }
                }
            }
            "--set" => {
                let text = it
                    .next()
                    .ok_or_else(|| Error::msg("--set needs INSTANCE.VARIABLE=VALUE"))?;
                let (target, value) = text.split_once('=').ok_or_else(|| {
                    Error::msg(format!("--set {text}: expected INSTANCE.VARIABLE=VALUE"))
                })?;
                let (instance, variable) = target.split_once('.').ok_or_else(|| {
                    Error::msg(format!("--set {text}: expected INSTANCE.VARIABLE=VALUE"))
                })?;
                o.sets.push((
                    instance.to_string(),
                    variable.to_string(),
                    value.to_string(),
                ));
            }
            flag if flag.starts_with('-') => {
                return Err(Error::msg(format!("unknown option {flag}\n{USAGE}")));
            }
            path if system.is_none() => system = Some(PathBuf::from(path)),
            extra => return Err(Error::msg(format!("unexpected argument {extra}\n{USAGE}"))),
        }
    }
    if want_view {
        o.view = Some(view);
    }
    o.system = match system {
        Some(p) => p,
        None => run::bundled_system()?,
    };
    Ok(o)
}
