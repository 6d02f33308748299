//! `quadfmu sweep`: the library call, a progress bar, the summary on stdout.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, anyhow};

use crate::run::{INTERRUPTED, catch_interrupts};
use crate::{Failure, Outcome, SweepArgs, files, say};

/// `A..B` (B excluded) or a single `A`.
fn parse_range(text: &str) -> Result<std::ops::Range<u64>, Failure> {
    let bad = || Failure::usage(anyhow!("--runs {text}: give A..B (runs A to B-1) or A"));
    match text.split_once("..") {
        Some((a, b)) => Ok(a.parse().map_err(|_| bad())?..b.parse().map_err(|_| bad())?),
        None => {
            let a: u64 = text.parse().map_err(|_| bad())?;
            Ok(a..a + 1)
        }
    }
}

/// "every run of campaign … failed …" when a whole campaign (not a shard: its runs may be
/// the campaign's few failing ones) ran and none of its runs succeeded.
fn all_failed(request: &sweep::Request, rows: &[sweep::table::Row]) -> Option<String> {
    if request.shard.is_some() || rows.is_empty() || rows.iter().any(|r| r.ok()) {
        return None;
    }
    let n = rows.len();
    Some(format!(
        "every run of campaign {} failed ({n} of {n}; their errors are in the table); run {}: {}",
        request.campaign.name, rows[0].run, rows[0].error
    ))
}

pub fn command(args: SweepArgs) -> Outcome {
    cosim::fmu_log::install(true);
    catch_interrupts();
    let text = std::fs::read_to_string(&args.campaign)
        .with_context(|| format!("{}", args.campaign.display()))?;
    let campaign = sweep::Campaign::read(&args.campaign).map_err(Failure::usage)?;
    if args.count {
        say!("{}", campaign.count());
        return Ok(ExitCode::SUCCESS);
    }
    let (system, _bundled) = match &campaign.system {
        Some(p) => (p.clone(), None),
        None => files::bundled_system()?,
    };
    let shard = match (&args.runs, &args.table) {
        (Some(r), Some(t)) => Some((parse_range(r)?, t.clone())),
        (None, None) => None,
        _ => {
            return Err(Failure::usage(anyhow!(
                "--runs and --table go together: a shard's runs and the table they go to"
            )));
        }
    };
    let workers = args
        .workers
        .map_or_else(rayon::current_num_threads, |w| w as usize);
    let total = match &shard {
        Some((r, _)) => r.end.saturating_sub(r.start),
        None => campaign.count(),
    };
    if !args.quiet {
        eprintln!(
            "quadfmu sweep: campaign {}, {total} runs of {} on {workers} worker(s)",
            campaign.name,
            system.display()
        );
    }
    let bar = (std::io::stderr().is_terminal() && !args.quiet).then(|| {
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "[{bar:30}] {pos}/{len} runs ({per_sec}, {eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("#>-"),
        );
        bar
    });
    let request = sweep::Request {
        campaign,
        text,
        system,
        out: args.out.clone(),
        workers,
        shard,
        force: args.force,
    };
    let started = Instant::now();
    let report = sweep::sweep(&request, &INTERRUPTED, &|done, _| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();
    let failed = report.rows.iter().filter(|r| !r.ok()).count();
    let resumed = if report.resumed > 0 {
        format!(" ({} done before, resumed)", report.resumed)
    } else {
        String::new()
    };
    eprintln!(
        "{} runs in {wall:.1} s{resumed}, {failed} failed; wrote {}",
        report.ran,
        report
            .files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if report.interrupted {
        eprintln!(
            "quadfmu sweep: interrupted after {} of {total} runs; the same command resumes",
            report.rows.len()
        );
        return Ok(ExitCode::from(130));
    }
    if request.shard.is_none()
        && !args.quiet
        && let Some(md) = report
            .files
            .iter()
            .find(|f| f.extension().is_some_and(|e| e == "md"))
    {
        let text = std::fs::read_to_string(md).with_context(|| format!("{}", md.display()))?;
        // The table of quantiles, not the plot links.
        say!(
            "{}",
            text.lines()
                .filter(|l| !l.starts_with("!["))
                .collect::<Vec<_>>()
                .join("\n")
                .trim_end()
        );
    }
    if let Some(why) = all_failed(&request, &report.rows) {
        eprintln!("quadfmu: error: {why}");
        return Ok(ExitCode::FAILURE);
    }
    Ok(if failed > 0 && args.strict {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}
