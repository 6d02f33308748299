//! The study's tables (one per trajectory), its CSV and its Markdown report.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::study::{Condition, TrajectoryKind};
use crate::{Outcome, Results};

const HEADER: &str = "| controller | condition | RMS x [m] | RMS y [m] | RMS z [m] | RMS 3-D [m] | max error [m] | max tilt [deg] | effort [10⁶ rad²/s] | saturated [s] | settled [s] |";

fn number(v: f64) -> String {
    if v.is_infinite() {
        "never".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

fn row(o: &Outcome) -> String {
    match &o.flight {
        Ok(f) => {
            let m = &f.metrics;
            format!(
                "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.3} | {} | {} |",
                o.controller,
                o.condition.name,
                number(m.rms[0]),
                number(m.rms[1]),
                number(m.rms[2]),
                number(m.rms[3]),
                number(m.max_error),
                m.max_tilt.to_degrees(),
                m.effort / 1e6,
                number(m.saturated),
                number(m.settling),
            )
        }
        Err(e) => format!(
            "| {} | {} | failed: {} | | | | | | | | |",
            o.controller,
            o.condition.name,
            e.replace('|', "/").replace('\n', " ")
        ),
    }
}

/// The table of one trajectory.
pub fn table(results: &Results, trajectory: TrajectoryKind) -> String {
    let mut out = format!("{HEADER}\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for o in results
        .outcomes
        .iter()
        .filter(|o| o.trajectory == trajectory)
    {
        out.push_str(&row(o));
        out.push('\n');
    }
    out
}

/// Every table, each under its trajectory's name (what `quadfmu compare` prints).
pub fn tables(results: &Results) -> String {
    let mut out = String::new();
    for &t in &results.study.trajectories {
        let _ = writeln!(out, "## {} — {}\n", t.name(), t.describe());
        out.push_str(&table(results, t));
        out.push('\n');
    }
    out
}

pub fn markdown(results: &Results, plots: &[(TrajectoryKind, Condition, PathBuf)]) -> String {
    let s = &results.study;
    let mut out = String::from("# quadfmu compare\n\n");
    let _ = writeln!(
        out,
        "{} controllers × {} trajectories × {} plant conditions = {} runs of {} s at a {} s step on the native master. \
         RMS and max error over 3–10 s; max tilt, effort (∫Σω² dt of the actual rotor speeds), time with a rotor command \
         at a limit over the whole run; settled: when the 3-D error entered {} m for good (never: it did not; `inf` in \
         compare.csv, whose columns are in the tables' units but effort, in rad²/s). Conditions change the plant \
         only: each controller keeps its nominal vehicle constants{}.\n",
        s.controllers.len(),
        s.trajectories.len(),
        s.conditions.len(),
        s.runs(),
        s.stop,
        s.step,
        crate::flight::SETTLED,
        if s.sets.is_empty() {
            String::new()
        } else {
            let sets: Vec<String> = s
                .sets
                .iter()
                .map(|(i, v, x)| format!("{i}.{v}={x}"))
                .collect();
            format!(", and every run has {}", sets.join(", "))
        },
    );
    out.push_str(&tables(results));
    for (t, condition, path) in plots {
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let _ = writeln!(
            out,
            "![{} tracking, {}]({name})\n",
            t.name(),
            condition.name
        );
    }
    out
}

/// The columns of `compare.csv`.
const CSV_HEADER: [&str; 13] = [
    "controller",
    "trajectory",
    "condition",
    "rms_x",
    "rms_y",
    "rms_z",
    "rms_3d",
    "max_error",
    "max_tilt_deg",
    "effort",
    "saturated",
    "settling",
    "error",
];

/// One row per run, RFC 4180 (quoted only where a field needs it: an error's commas and
/// quotes survive a round trip); numbers as Rust prints them, which every reader parses.
pub fn csv(results: &Results) -> anyhow::Result<String> {
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    out.write_record(CSV_HEADER)?;
    for o in &results.outcomes {
        let (metrics, error) = match &o.flight {
            Ok(f) => {
                let m = &f.metrics;
                let values = [
                    m.rms[0],
                    m.rms[1],
                    m.rms[2],
                    m.rms[3],
                    m.max_error,
                    m.max_tilt.to_degrees(),
                    m.effort,
                    m.saturated,
                    m.settling,
                ];
                (values.map(|v| v.to_string()), "")
            }
            Err(e) => (Default::default(), e.as_str()),
        };
        let mut fields = vec![
            o.controller.as_str(),
            o.trajectory.name(),
            &o.condition.name,
        ];
        fields.extend(metrics.iter().map(String::as_str));
        fields.push(error);
        out.write_record(fields)?;
    }
    Ok(String::from_utf8(out.into_inner()?)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{Condition, Study};
    use crate::{Flight, Metrics};

    fn results() -> Results {
        let metrics = Metrics {
            rms: [0.01, 0.02, 0.03, 0.04],
            max_error: 0.1,
            max_tilt: 0.5,
            effort: 7.9e6,
            saturated: 0.0,
            settling: f64::INFINITY,
        };
        let study = Study::parse("A,B", &[], "circle", "nominal", 10.0, 1e-3, "f".into()).unwrap();
        let outcome = |controller: &str, flight| Outcome {
            controller: controller.into(),
            trajectory: TrajectoryKind::Circle,
            condition: Condition::nominal(),
            flight,
        };
        Results {
            study,
            outcomes: vec![
                outcome(
                    "A",
                    Ok(Flight {
                        metrics,
                        series: vec![],
                    }),
                ),
                outcome("B", Err("diverged, \"badly\" | here".into())),
            ],
        }
    }

    #[test]
    fn every_csv_row_has_every_column() {
        let text = csv(&results()).unwrap();
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let columns = reader.headers().unwrap().len();
        assert_eq!(columns, CSV_HEADER.len());
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert!(rows.iter().all(|r| r.len() == columns), "{text}");
        assert_eq!(&rows[0][11], "inf");
        // The error's comma and quotes read back as written.
        assert_eq!(&rows[1][12], "diverged, \"badly\" | here");
        // Quoted only where a field needs it: the rows read as they did when every
        // condition was quoted.
        assert!(text.contains("\nA,circle,nominal,0.01,"), "{text}");
        assert!(
            text.ends_with(",\"diverged, \"\"badly\"\" | here\"\n"),
            "{text}"
        );
    }

    #[test]
    fn a_failed_run_is_a_row_of_the_table() {
        let table = table(&results(), TrajectoryKind::Circle);
        assert!(table.contains("| A | nominal | 0.0100 | 0.0200 | 0.0300 | 0.0400 | 0.1000 | 28.6 | 7.900 | 0 | never |"), "{table}");
        assert!(
            table.contains("| B | nominal | failed: diverged, \"badly\" / here |"),
            "{table}"
        );
        // Every row has the header's cells.
        let cells = |l: &str| l.matches('|').count();
        let header = cells(table.lines().next().unwrap());
        assert!(table.lines().all(|l| cells(l) == header), "{table}");
    }
}
