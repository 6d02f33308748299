//! `quadfmu compare`: the library call, a progress bar, the tables on stdout.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::anyhow;

use crate::{CompareArgs, Failure, Outcome, files, say};

/// The folder of the FMUs: `--fmus`, else target/fmu in a checkout above the working
/// directory or the binary.
fn fmu_dir(args: &CompareArgs) -> Result<PathBuf, Failure> {
    if let Some(dir) = &args.fmus {
        return Ok(dir.clone());
    }
    let starts = files::search_starts();
    files::find_upwards(&starts, "target/fmu/Trajectory.fmu")
        .and_then(|p| p.parent().map(PathBuf::from))
        .ok_or_else(|| {
            let places: Vec<String> = starts.iter().map(|s| s.display().to_string()).collect();
            Failure::usage(anyhow!(
                "no FMUs to compare: looked for target/fmu/Trajectory.fmu in and above {}; run `make fmus`, or give --fmus DIR",
                places.join(" and ")
            ))
        })
}

/// The study `args` ask for, checked (its FMUs found, its notes printed), and the folder
/// its report goes to made: a folder that cannot be made ends nothing late.
pub fn study(args: &CompareArgs) -> Result<compare::Study, Failure> {
    let study = compare::Study::parse(
        &args.controllers,
        &args.controller,
        &args.trajectories,
        &args.conditions,
        args.stop,
        args.step,
        fmu_dir(args)?,
    )
    // The course before the --set values: they may name the World and the filter.
    .and_then(|s| match &args.world {
        Some(course) => s.with_world(course, args.avoid),
        None => Ok(s),
    })
    .and_then(|s| s.with_sets(&args.set))
    .map_err(Failure::usage)?;
    for note in &study.notes {
        eprintln!("quadfmu: note: {note}");
    }
    study.check_fmus().map_err(Failure::usage)?;
    // Where the report goes, before the runs: a folder that cannot be made ends nothing
    // late.
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::usage(anyhow!("--out {}: {e}", args.out.display())))?;
    Ok(study)
}

pub fn command(args: CompareArgs) -> Outcome {
    cosim::fmu_log::install(true);
    let study = study(&args)?;
    let runs = study.runs();
    eprintln!(
        "quadfmu compare: {} controllers x {} trajectories x {} conditions = {runs} runs, on {} threads",
        study.controllers.len(),
        study.trajectories.len(),
        study.conditions.len(),
        rayon::current_num_threads()
    );
    let bar = (std::io::stderr().is_terminal() && !args.quiet).then(|| {
        let bar = indicatif::ProgressBar::new(runs as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("[{bar:30}] {pos}/{len} runs ({eta} left)")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("#>-"),
        );
        bar
    });
    let started = Instant::now();
    crate::run::catch_interrupts();
    let results = compare::run(study, &crate::run::INTERRUPTED, &|done, _| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();
    if crate::run::INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
        eprintln!("quadfmu compare: interrupted; nothing written");
        return Ok(ExitCode::from(130));
    }
    say!("{}", compare::report::tables(&results));
    let (written, problems) = compare::write(&results, &args.out)?;
    for p in &problems {
        eprintln!("quadfmu: warning: plot not drawn: {p}");
    }
    let failed = results
        .outcomes
        .iter()
        .filter(|o| o.flight.is_err())
        .count();
    eprintln!(
        "{runs} runs in {wall:.1} s ({failed} failed); wrote {}",
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(if failed > 0 && args.strict {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}
