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

/// A course's columns after the tracking metrics' (`--world` studies only, so that the
/// tables of a study without one stay as they were).
const WORLD_HEADER: &str = " collisions | min clearance [m] | crashes |";

fn header(world: bool) -> String {
    let columns = HEADER.matches('|').count() - 1 + if world { 3 } else { 0 };
    let cells = if world {
        format!("{HEADER}{WORLD_HEADER}")
    } else {
        HEADER.to_string()
    };
    format!("{cells}\n|{}\n", "---|".repeat(columns))
}

fn world_cells(o: &Outcome) -> String {
    match o.flight.as_ref().ok().and_then(|f| f.encounters) {
        Some(e) => format!(
            " {} | {:.3} | {} |",
            e.collisions, e.min_clearance, e.crashes
        ),
        None => " | | |".into(),
    }
}

fn row(o: &Outcome, world: bool) -> String {
    let tracking = tracking_row(o);
    if world {
        tracking + &world_cells(o)
    } else {
        tracking
    }
}

fn tracking_row(o: &Outcome) -> String {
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
    let world = results.study.world.is_some();
    let mut out = header(world);
    for o in results
        .outcomes
        .iter()
        .filter(|o| o.trajectory == trajectory)
    {
        out.push_str(&row(o, world));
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
    if let Some(course) = &s.world {
        let _ = writeln!(
            out,
            "Every run flies through the course {} ({} obstacle{} in the file, World.fmu{}): collisions counts the \
             World's collision events (each from when its flag rises until it falls), min \
             clearance is the smallest distance from the vehicle's sphere to an obstacle over \
             the run (negative: inside one), crashes the World's crashes (with its contact on).\n",
            course.file.display(),
            course.obstacles.len(),
            if course.obstacles.len() == 1 { "" } else { "s" },
            if course.avoid {
                "; the Avoidance filter between the trajectory and the controller, the errors \
                 still against the trajectory's reference"
            } else {
                ""
            },
        );
    }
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
/// The columns a course adds (`--world` studies only), before `error`.
const CSV_WORLD: [&str; 3] = ["collisions", "min_clearance", "crashes"];

/// One row per run, RFC 4180 (quoted only where a field needs it: an error's commas and
/// quotes survive a round trip); numbers as Rust prints them, which every reader parses.
pub fn csv(results: &Results) -> anyhow::Result<String> {
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let world = results.study.world.is_some();
    let (error_column, tracking) = CSV_HEADER.split_last().expect("columns");
    let mut header = tracking.to_vec();
    if world {
        header.extend(CSV_WORLD);
    }
    header.push(error_column);
    out.write_record(&header)?;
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
        let encounters = o.flight.as_ref().ok().and_then(|f| f.encounters);
        let world_fields = encounters.map_or_else(Default::default, |e| {
            [
                e.collisions.to_string(),
                e.min_clearance.to_string(),
                e.crashes.to_string(),
            ]
        });
        if world {
            fields.extend(world_fields.iter().map(String::as_str));
        }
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
                        encounters: None,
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

    /// A study with a course: the World's columns after the tracking metrics, in the
    /// tables and before `error` in the CSV; a failed run's cells empty.
    #[test]
    fn a_course_adds_the_worlds_columns() {
        let mut r = results();
        r.study.world = Some(crate::study::Course {
            file: "/c/course.toml".into(),
            obstacles: Vec::new(),
            avoid: false,
        });
        if let Ok(f) = &mut r.outcomes[0].flight {
            f.encounters = Some(crate::flight::Encounters {
                collisions: 2,
                min_clearance: -0.4131,
                crashes: 0,
            });
        }
        let table = table(&r, TrajectoryKind::Circle);
        assert!(
            table.starts_with(&format!("{HEADER}{WORLD_HEADER}\n")),
            "{table}"
        );
        assert!(table.contains("| never | 2 | -0.413 | 0 |\n"), "{table}");
        let cells = |l: &str| l.matches('|').count();
        let header = cells(table.lines().next().unwrap());
        assert!(table.lines().all(|l| cells(l) == header), "{table}");
        let text = csv(&r).unwrap();
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let columns: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(
            &columns[11..],
            [
                "settling",
                "collisions",
                "min_clearance",
                "crashes",
                "error"
            ]
        );
        let rows: Vec<Vec<String>> = reader
            .records()
            .map(|r| r.unwrap().iter().map(String::from).collect())
            .collect();
        assert_eq!(rows[0][12..15], ["2", "-0.4131", "0"]);
        assert_eq!(rows[1][12..16], ["", "", "", "diverged, \"badly\" | here"]);
    }
}
