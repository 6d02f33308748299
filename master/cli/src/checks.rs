//! What `quadfmu run` checks before the first step, beyond what the master refuses on its
//! own: start values that name nothing settable (with the names meant), and systems that
//! would silently do less than they look like doing.

use anyhow::Result;
use cosim::{Simulation, ssp};
use model_description::read::ModelDescription;
use packaging::ssp::{AERODYNAMIC_COEFFICIENTS, WIND_INPUTS};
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

/// A warning for the components another component feeds a wind while every aerodynamic
/// coefficient they have is 0: the wind then changes nothing (docs/wind.md). Read from
/// the initialized FMUs, so parameter sets and `--set` count.
pub fn still_air(sim: &mut Simulation, system: &ssp::System) -> Result<Option<String>> {
    let mut still = Vec::new();
    for slave in &mut sim.slaves {
        let fed = system.connections.iter().any(|c| {
            c.to.element.as_deref() == Some(slave.name.as_str())
                && WIND_INPUTS.contains(&c.to.connector.as_str())
                && c.from
                    .element
                    .as_ref()
                    .is_some_and(|from| *from != slave.name)
        });
        let vrs: Option<Vec<u32>> = AERODYNAMIC_COEFFICIENTS
            .iter()
            .map(|n| slave.variable(n).map(|v| v.value_reference))
            .collect();
        let Some(vrs) = vrs.filter(|_| fed) else {
            continue;
        };
        let mut values = vec![0.0; vrs.len()];
        slave.get_real(&vrs, &mut values)?;
        if values.iter().all(|&v| v == 0.0) {
            still.push(slave.name.clone());
        }
    }
    Ok((!still.is_empty()).then(|| packaging::ssp::still_air_warning(&still)))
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
