//! `quadfmu sweep`: a campaign ([`campaign`]) — parameter grids and seeded Monte Carlo
//! samples over any SSP — run in one process on a pool of workers ([`execute`]), each
//! run's metrics in one table keyed by its values ([`table`], CSV and Parquet), with a
//! summary of the distributions and plots ([`summary`]). A campaign interrupted resumes
//! where it stopped; a range of runs can be run alone (what the Ray runner shards).

pub mod campaign;
pub mod check;
pub mod execute;
pub mod summary;
pub mod table;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};

pub use campaign::Campaign;
pub use check::Refused;
pub use execute::{Measured, Outcome, Setup, Tracking};
use table::{Progress, Row};

/// What to run and where the results go.
pub struct Request {
    pub campaign: Campaign,
    /// The campaign's text, to tell a resumed campaign from a changed one.
    pub text: String,
    /// The system (the campaign's, or the caller's default).
    pub system: PathBuf,
    /// Where the table, summary and plots go (results/).
    pub out: PathBuf,
    pub workers: usize,
    /// Only these runs, into `table` alone (no progress file, no summary): a shard.
    pub shard: Option<(Range<u64>, PathBuf)>,
    /// Write time series beyond [`check::LARGEST_RESULT`].
    pub force: bool,
}

/// What a sweep did.
pub struct Report {
    pub rows: Vec<Row>,
    /// Runs done in this call (the rest came from the progress file).
    pub ran: usize,
    pub resumed: usize,
    pub interrupted: bool,
    pub files: Vec<PathBuf>,
}

impl Request {
    fn path(&self, suffix: &str) -> PathBuf {
        self.out.join(format!("{}{suffix}", self.campaign.name))
    }
}

/// Runs the request; `progress` hears (runs done, runs in all) after each run.
///
/// A campaign that cannot run as written — names no component has, values of the wrong
/// type, a plan the system cannot take, time series beyond [`check::LARGEST_RESULT`] — is
/// refused ([`Refused`]) before anything is written.
pub fn sweep(
    request: &Request,
    stop: &AtomicBool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Report> {
    let c = &request.campaign;
    let total = c.count();
    if let Some((range, _)) = &request.shard
        && (range.end > total || range.start >= range.end)
    {
        return Err(Refused(format!(
            "runs {}..{}: the campaign has runs 0..{total}",
            range.start, range.end
        ))
        .into());
    }
    if let Some((_, table)) = &request.shard {
        check::result_file(table, "--table")?;
    }
    let setup = Setup::new(c.clone(), &request.system, Some(request.path("")))?;
    let runs = request
        .shard
        .as_ref()
        .map_or(total, |(r, _)| r.end - r.start);
    check::result_size(
        setup.series_bytes(runs),
        "the campaign's time series",
        "set a longer output_interval, or time_series = false",
        request.force,
    )?;
    std::fs::create_dir_all(&request.out).with_context(|| format!("{}", request.out.display()))?;
    if let Some((range, table)) = &request.shard {
        let todo: Vec<u64> = range.clone().collect();
        let count = std::sync::atomic::AtomicU64::new(0);
        let outcomes = setup.execute(&todo, request.workers, stop, &|_| {
            let n = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, todo.len() as u64);
        })?;
        let rows: Vec<Row> = outcomes
            .iter()
            .map(|o| Row::of(c, o, setup.world))
            .collect();
        write_table(table, c, setup.world, &rows)?;
        let interrupted = rows.len() < todo.len();
        return Ok(Report {
            ran: rows.len(),
            resumed: 0,
            interrupted,
            files: vec![table.clone()],
            rows,
        });
    }
    // Resume: the progress file and the campaign it belongs to.
    let (progress_file, stamp) = (
        request.path(".progress.csv"),
        request.path(".progress.toml"),
    );
    // A progress file without a finished run holds nothing to resume: start over.
    let finished = std::fs::read_to_string(&progress_file)
        .map(|t| t.lines().skip(1).any(|l| !l.trim().is_empty()))
        .unwrap_or(false);
    if progress_file.exists() && !finished {
        std::fs::remove_file(&progress_file)
            .with_context(|| format!("{}", progress_file.display()))?;
    }
    if progress_file.exists() {
        let was = std::fs::read_to_string(&stamp).unwrap_or_default();
        if was != request.text {
            bail!(
                "{} belongs to another version of campaign {}: delete it (and {}) to start over",
                progress_file.display(),
                c.name,
                stamp.display()
            );
        }
    } else {
        std::fs::write(&stamp, &request.text)?;
    }
    let world = setup.world;
    let (progress_log, done) = Progress::open(&progress_file, c, world)?;
    let done = table::by_run(done);
    let resumed = done.len();
    let todo: Vec<u64> = (0..total)
        .filter(|k| !done.iter().any(|r| r.run == *k))
        .collect();
    if let Some(dir) = &setup.series {
        std::fs::create_dir_all(dir)?;
    }
    let log = Mutex::new((progress_log, resumed as u64, None::<anyhow::Error>));
    let outcomes = setup.execute(&todo, request.workers, stop, &|o| {
        let mut guard = log.lock().expect("no panics hold it");
        let (file, n, error) = &mut *guard;
        if let Err(e) = file.append(&Row::of(c, o, world))
            && error.is_none()
        {
            *error = Some(e);
        }
        *n += 1;
        progress(*n, total);
    })?;
    if let Some(e) = log.into_inner().expect("no panics hold it").2 {
        return Err(e.context(format!("{}", progress_file.display())));
    }
    let ran = outcomes.len();
    let mut rows = done;
    rows.extend(outcomes.iter().map(|o| Row::of(c, o, world)));
    let rows = table::by_run(rows);
    if (rows.len() as u64) < total {
        return Ok(Report {
            rows,
            ran,
            resumed,
            interrupted: true,
            files: vec![progress_file],
        });
    }
    let mut files = vec![request.path(".csv"), request.path(".parquet")];
    table::write_csv(&files[0], c, world, &rows)?;
    table::write_parquet(&files[1], c, world, &rows)?;
    match summary::plots(c, &rows, &request.out) {
        Ok(plots) => files.extend(plots),
        Err(e) => eprintln!("quadfmu: warning: no plots: {e:#}"),
    }
    let plots: Vec<PathBuf> = files[2..].to_vec();
    let md = request.path(".md");
    std::fs::write(&md, summary::markdown(c, &request.system, &rows, &plots))?;
    files.insert(2, md);
    if let Some(dir) = &setup.series {
        files.push(dir.clone());
    }
    // Done: a campaign started again starts over.
    let _ = std::fs::remove_file(&progress_file);
    let _ = std::fs::remove_file(&stamp);
    Ok(Report {
        rows,
        ran,
        resumed,
        interrupted: false,
        files,
    })
}

/// A table as CSV (`.csv`), or Parquet (`.parquet`, `.pq`).
pub fn write_table(path: &Path, c: &Campaign, world: bool, rows: &[Row]) -> Result<()> {
    if check::result_file(path, "table")? {
        table::write_parquet(path, c, world, rows)
    } else {
        table::write_csv(path, c, world, rows)
    }
}

/// How fast campaigns run: drone-steps per second (one vehicle's system over one
/// communication step, every FMU through the FMI boundary) for `runs` identical runs on
/// `workers` workers, for one run alone, and the memory one more vehicle costs.
pub struct Throughput {
    pub runs: u64,
    pub workers: usize,
    pub steps_per_run: u64,
    /// The best of `repeats` measurements; `median_rate` their median.
    pub wall: f64,
    pub rate: f64,
    pub median_rate: f64,
    pub repeats: usize,
    pub single_rate: f64,
    /// Resident memory per simulation (its FMU instances and the master's buffers), bytes.
    pub memory_per_vehicle: f64,
}

fn resident_bytes() -> Option<f64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: f64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096.0)
}

pub fn throughput(system: &Path, runs: u64, workers: usize, repeat: usize) -> Result<Throughput> {
    let campaign = Campaign::parse(&format!("name = \"throughput\"\nsamples = {runs}"))?;
    let setup = Setup::new(campaign, system, None)?;
    let stop = AtomicBool::new(false);
    let steps = setup.plan.count();
    let todo: Vec<u64> = (0..runs).collect();
    // Each measurement repeated, the best kept (as for single runs: the machine's other
    // work only ever slows a run down); the median is reported beside it.
    let (mut singles, mut walls) = (Vec::new(), Vec::new());
    for _ in 0..repeat.max(1) {
        let alone = std::time::Instant::now();
        setup.execute(&[0], 1, &stop, &|_| {})?;
        singles.push(alone.elapsed().as_secs_f64());
        let started = std::time::Instant::now();
        let outcomes = setup.execute(&todo, workers, &stop, &|_| {})?;
        walls.push(started.elapsed().as_secs_f64());
        if let Some(o) = outcomes.iter().find(|o| o.result.is_err()) {
            bail!("run {} failed: {:?}", o.index, o.result);
        }
    }
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v
    };
    let (singles, walls) = (sorted(singles), sorted(walls));
    let (single, wall, median_wall) = (singles[0], walls[0], walls[walls.len() / 2]);
    // Memory: what 32 more simulations cost, each.
    let before = resident_bytes();
    let sims: Vec<cosim::Simulation> =
        (0..32).map(|_| setup.simulation()).collect::<Result<_>>()?;
    let after = resident_bytes();
    drop(sims);
    let memory = match (before, after) {
        (Some(b), Some(a)) => (a - b) / 32.0,
        _ => f64::NAN,
    };
    Ok(Throughput {
        runs,
        workers,
        steps_per_run: steps,
        wall,
        rate: (runs * steps) as f64 / wall,
        median_rate: (runs * steps) as f64 / median_wall,
        repeats: walls.len(),
        single_rate: steps as f64 / single,
        memory_per_vehicle: memory,
    })
}
