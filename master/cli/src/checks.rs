//! What `quadfmu run` checks before the first step, beyond what the master refuses on its
//! own: start values that name nothing settable (with the names meant), and results of
//! unknown kind or beyond a sane size.

use cosim::Simulation;
use model_description::read::ModelDescription;
use sweep::Refused;

/// Every `--set` names a parameter or input of a component and fits its type.
pub fn start_values(sim: &Simulation, values: &[(String, String, String)]) -> Result<(), Refused> {
    let components: Vec<(&str, &ModelDescription)> = sim
        .slaves
        .iter()
        .map(|s| (s.name.as_str(), &s.description))
        .collect();
    sweep::check::start_values(&components, values)
}

/// Above this a run's results get a warning (bytes, estimated in the file's format).
const LARGE_RESULT: u64 = 1_000_000_000;

/// A run writing `rows` rows of `columns` outputs to `out`: refused beyond
/// [`sweep::check::LARGEST_RESULT`] unless `force`; a warning above 1 GB.
pub fn result_size(
    out: &std::path::Path,
    rows: u64,
    columns: usize,
    force: bool,
) -> Result<Option<String>, Refused> {
    let parquet = sweep::check::result_file(out, "--out")?;
    let csv = cosim::results::csv_size(rows, columns);
    // Parquet takes about half the CSV's bytes (docs/native-master.md).
    let (bytes, format) = if parquet {
        (csv / 2, "Parquet")
    } else {
        (csv, "CSV")
    };
    let what = format!(
        "this run's results ({rows} rows of {} columns in {})",
        columns + 1,
        out.display()
    );
    let less = "--output-interval or --record write less";
    sweep::check::result_size(
        bytes,
        &what,
        &format!("{less}, or --force writes them"),
        force,
    )?;
    Ok((bytes > LARGE_RESULT).then(|| {
        format!(
            "this run writes {rows} rows of {} columns to {}, about {:.1} GB as {format}; {less}{}",
            columns + 1,
            out.display(),
            bytes as f64 / 1e9,
            if parquet {
                ""
            } else {
                ", a .parquet file takes about half"
            }
        )
    }))
}
