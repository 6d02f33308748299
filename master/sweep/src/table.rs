//! The campaign's result table: a row per run, keyed by the run number and the values
//! it varied, with its status, error and metrics; as CSV and as Parquet. While a
//! campaign runs, each finished run is appended to a progress file, which a campaign
//! started again reads to skip what is done.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};

use crate::campaign::{Campaign, Value};
use crate::execute::Outcome;

/// The metric columns, in order.
pub const METRICS: [&str; 6] = [
    "rms_x",
    "rms_y",
    "rms_z",
    "max_yaw",
    "overshoot_pct",
    "settling_s",
];

/// The metric columns of a system with a World, after [`METRICS`]: collision events, the
/// smallest clearance of any vehicle (m), crashes.
pub const WORLD_METRICS: [&str; 3] = ["collisions", "min_clearance", "crashes"];

/// The metric columns of a table: [`METRICS`], and [`WORLD_METRICS`] with a World.
pub fn metric_names(world: bool) -> Vec<&'static str> {
    let extra: &[&str] = if world { &WORLD_METRICS } else { &[] };
    METRICS.iter().chain(extra).copied().collect()
}

/// One row: the run, its varied values, and how it went.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub run: u64,
    pub values: Vec<Value>,
    /// "ok" or "failed".
    pub status: String,
    pub error: String,
    /// [`metric_names`]'s, in order; NaN where there is none (a failed run, a system
    /// without a reference).
    pub metrics: Vec<f64>,
}

impl Row {
    /// `world`: the table has [`WORLD_METRICS`].
    pub fn of(campaign: &Campaign, outcome: &Outcome, world: bool) -> Row {
        let run = campaign.run(outcome.index);
        let varied = campaign.varied(&run);
        let values = campaign
            .parameters()
            .iter()
            .map(|p| varied[*p].clone())
            .collect();
        let none = vec![f64::NAN; metric_names(world).len()];
        let (status, error, metrics) = match &outcome.result {
            Ok(m) => {
                let mut v = m.tracking.map_or(none[..6].to_vec(), |t| t.to_vec());
                if world {
                    v.extend(m.world.map_or([f64::NAN; 3], |w| {
                        [w.collisions as f64, w.min_clearance, w.crashes as f64]
                    }));
                }
                ("ok", String::new(), v)
            }
            Err(e) => ("failed", e.clone(), none),
        };
        Row {
            run: outcome.index,
            values,
            status: status.into(),
            error,
            metrics,
        }
    }

    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

pub fn header(campaign: &Campaign, world: bool) -> Vec<String> {
    let mut h = vec!["run".to_string()];
    h.extend(campaign.parameters().iter().map(|p| p.to_string()));
    h.extend(["status".to_string(), "error".to_string()]);
    h.extend(metric_names(world).iter().map(|m| m.to_string()));
    h
}

/// One CSV line (with its newline) of `fields`: RFC 4180, quoted only where a field must
/// be, and newlines made spaces, so that every record is one line — the progress file is
/// read a line at a time, to skip one an interruption cut short.
fn line<'a>(fields: impl IntoIterator<Item = &'a str>) -> Result<Vec<u8>> {
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    out.write_record(fields.into_iter().map(|f| f.replace(['\n', '\r'], " ")))?;
    Ok(out.into_inner()?)
}

/// Numbers as Rust's shortest round-trip text: the CSV reads back to the same bits.
fn number(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x:?}")
    }
}

/// The CSV line of `row`.
pub fn csv_line(row: &Row) -> Result<Vec<u8>> {
    let run = row.run.to_string();
    let metrics: Vec<String> = row.metrics.iter().map(|&m| number(m)).collect();
    let mut cells = vec![run.as_str()];
    cells.extend(row.values.iter().map(|v| v.text.as_str()));
    cells.extend([row.status.as_str(), row.error.as_str()]);
    cells.extend(metrics.iter().map(String::as_str));
    line(cells)
}

/// The CSV line of the header.
fn header_line(campaign: &Campaign, world: bool) -> Result<Vec<u8>> {
    line(header(campaign, world).iter().map(String::as_str))
}

/// The fields of one line of a table (without its newline).
fn fields(line: &str) -> csv::Result<Vec<String>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(line.as_bytes());
    let mut record = csv::StringRecord::new();
    reader.read_record(&mut record)?;
    Ok(record.iter().map(str::to_string).collect())
}

pub fn write_csv(path: &Path, campaign: &Campaign, world: bool, rows: &[Row]) -> Result<()> {
    let mut text = header_line(campaign, world)?;
    for r in rows {
        text.extend(csv_line(r)?);
    }
    std::fs::write(path, text).with_context(|| format!("{}", path.display()))
}

/// Reads a table written by [`write_csv`] (or the progress file) back into rows. A line at
/// a time, not as one CSV stream: a line an interruption cut short (inside a quoted field,
/// say) is skipped, and the rows after it still read.
pub fn read_csv(path: &Path, campaign: &Campaign, world: bool) -> Result<Vec<Row>> {
    let file = File::open(path).with_context(|| format!("{}", path.display()))?;
    let mut lines = BufReader::new(file).lines();
    let at = |k: usize| format!("{}: line {}", path.display(), k + 1);
    let first = lines.next().transpose().with_context(|| at(0))?;
    let header = first
        .as_deref()
        .map(fields)
        .transpose()
        .with_context(|| at(0))?;
    if header.as_ref() != Some(&self::header(campaign, world)) {
        bail!(
            "{}: not this campaign's table (its header differs)",
            path.display()
        );
    }
    let n = campaign.parameters().len();
    let m = metric_names(world).len();
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate().map(|(k, l)| (k + 1, l)) {
        let line = line.with_context(|| at(k))?;
        if line.trim().is_empty() {
            continue;
        }
        let f = fields(&line).with_context(|| at(k))?;
        // A line cut short by an interruption is not a row.
        if f.len() != 3 + n + m {
            continue;
        }
        let run: u64 = f[0]
            .parse()
            .map_err(|_| anyhow!("{}: bad run number {:?}", at(k), f[0]))?;
        let values = f[1..=n]
            .iter()
            .map(|t| Value {
                text: t.clone(),
                number: t.parse().ok(),
            })
            .collect();
        let metrics = f[3 + n..]
            .iter()
            .map(|t| t.parse().unwrap_or(f64::NAN))
            .collect();
        rows.push(Row {
            run,
            values,
            status: f[1 + n].clone(),
            error: f[2 + n].clone(),
            metrics,
        });
    }
    Ok(rows)
}

/// The progress file: finished runs appended as they come, flushed each time.
pub struct Progress {
    file: File,
}

impl Progress {
    /// Opens (or starts) `path` for `campaign`; returns the rows already there.
    pub fn open(path: &Path, campaign: &Campaign, world: bool) -> Result<(Progress, Vec<Row>)> {
        let done = if path.exists() {
            read_csv(path, campaign, world)?
        } else {
            let mut f = File::create(path).with_context(|| format!("{}", path.display()))?;
            f.write_all(&header_line(campaign, world)?)
                .with_context(|| format!("{}", path.display()))?;
            Vec::new()
        };
        let mut file = OpenOptions::new().append(true).open(path)?;
        // A line an interruption cut short ends here: the next row starts on its own line.
        let text = std::fs::read(path)?;
        if text.last().is_some_and(|&b| b != b'\n') {
            writeln!(file)?;
        }
        Ok((Progress { file }, done))
    }

    pub fn append(&mut self, row: &Row) -> Result<()> {
        // One write of the whole line: an interruption cuts it short less often.
        self.file.write_all(&csv_line(row)?)?;
        self.file.flush()?;
        Ok(())
    }
}

/// The table as Parquet: `run` Int64, numeric parameters and metrics Double, text
/// parameters, `status` and `error` UTF-8 strings.
pub fn write_parquet(path: &Path, campaign: &Campaign, world: bool, rows: &[Row]) -> Result<()> {
    use parquet::basic::{ConvertedType, Repetition, Type as Physical};
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let params = campaign.parameters();
    // A parameter is numeric when every run's value is a number.
    let numeric: Vec<bool> = (0..params.len())
        .map(|i| rows.iter().all(|r| r.values[i].number.is_some()))
        .collect();
    let double = |name: &str| {
        Type::primitive_type_builder(name, Physical::DOUBLE)
            .with_repetition(Repetition::REQUIRED)
            .build()
    };
    let text = |name: &str| {
        Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
            .with_converted_type(ConvertedType::UTF8)
            .with_repetition(Repetition::REQUIRED)
            .build()
    };
    let mut fields = vec![
        Type::primitive_type_builder("run", Physical::INT64)
            .with_repetition(Repetition::REQUIRED)
            .build()?,
    ];
    for (p, &num) in params.iter().zip(&numeric) {
        fields.push(if num { double(p)? } else { text(p)? });
    }
    fields.push(text("status")?);
    fields.push(text("error")?);
    for m in metric_names(world) {
        fields.push(double(m)?);
    }
    let schema = Arc::new(
        Type::group_type_builder("campaign")
            .with_fields(fields.into_iter().map(Arc::new).collect())
            .build()?,
    );
    let props = Arc::new(WriterProperties::builder().build());
    let file = File::create(path).with_context(|| format!("{}", path.display()))?;
    let mut writer = SerializedFileWriter::new(file, schema, props)?;
    let mut group = writer.next_row_group()?;
    let mut k = 0;
    let strings = |f: &dyn Fn(&Row) -> String| -> Vec<ByteArray> {
        rows.iter()
            .map(|r| ByteArray::from(f(r).as_str()))
            .collect()
    };
    while let Some(mut column) = group.next_column()? {
        match k {
            0 => {
                let v: Vec<i64> = rows.iter().map(|r| r.run as i64).collect();
                column.typed::<Int64Type>().write_batch(&v, None, None)?;
            }
            k if k <= params.len() => {
                let i = k - 1;
                if numeric[i] {
                    let v: Vec<f64> = rows
                        .iter()
                        .map(|r| r.values[i].number.unwrap_or(f64::NAN))
                        .collect();
                    column.typed::<DoubleType>().write_batch(&v, None, None)?;
                } else {
                    let v = strings(&|r: &Row| r.values[i].text.clone());
                    column
                        .typed::<ByteArrayType>()
                        .write_batch(&v, None, None)?;
                }
            }
            k if k == params.len() + 1 => {
                let v = strings(&|r: &Row| r.status.clone());
                column
                    .typed::<ByteArrayType>()
                    .write_batch(&v, None, None)?;
            }
            k if k == params.len() + 2 => {
                let v = strings(&|r: &Row| r.error.clone());
                column
                    .typed::<ByteArrayType>()
                    .write_batch(&v, None, None)?;
            }
            k => {
                let m = k - params.len() - 3;
                let v: Vec<f64> = rows.iter().map(|r| r.metrics[m]).collect();
                column.typed::<DoubleType>().write_batch(&v, None, None)?;
            }
        }
        column.close()?;
        k += 1;
    }
    group.close()?;
    writer.close()?;
    Ok(())
}

/// The rows by run number (the last of duplicates wins).
pub fn by_run(rows: Vec<Row>) -> Vec<Row> {
    let map: BTreeMap<u64, Row> = rows.into_iter().map(|r| (r.run, r)).collect();
    map.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_read_back_exactly() {
        let c =
            Campaign::parse("[grid]\n\"plant.m\" = [1.0, 1.2]\n\"a.s\" = [\"x,y\", \"q\\\"r\"]")
                .unwrap();
        let rows = vec![
            Row {
                run: 0,
                values: vec![
                    Value {
                        text: "1.0".into(),
                        number: Some(1.0),
                    },
                    Value {
                        text: "x,y".into(),
                        number: None,
                    },
                ],
                status: "ok".into(),
                error: String::new(),
                metrics: vec![0.1, 0.2 + 1e-17, 1.0 / 3.0, 0.0, 7.5, f64::INFINITY],
            },
            Row {
                run: 3,
                values: vec![
                    Value {
                        text: "1.2".into(),
                        number: Some(1.2),
                    },
                    Value {
                        text: "q\"r".into(),
                        number: None,
                    },
                ],
                status: "failed".into(),
                error: "plant: fmi2DoStep failed, \"badly\"\nsecond line".into(),
                metrics: vec![f64::NAN; 6],
            },
        ];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        write_csv(&path, &c, false, &rows).unwrap();
        let back = read_csv(&path, &c, false).unwrap();
        assert_eq!(back[0], rows[0]);
        assert_eq!(
            back[1].error,
            "plant: fmi2DoStep failed, \"badly\" second line"
        );
        assert!(back[1].metrics.iter().all(|m| m.is_nan()));
        write_parquet(&dir.path().join("t.parquet"), &c, false, &rows).unwrap();
    }

    /// A line cut short inside a quoted field is skipped, and the rows after it read: the
    /// table is read a line at a time.
    #[test]
    fn a_cut_line_is_skipped() {
        let c = Campaign::parse("[grid]\n\"a.s\" = [\"x,y\", \"q\"]").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let header = "run,a.s,status,error,rms_x,rms_y,rms_z,max_yaw,overshoot_pct,settling_s";
        let text = format!(
            "{header}\n0,\"x,y\",ok,,1.0,,,,,\n1,\"x,\n2,q,failed,\"a, \"\"b\"\"\",,,,,,\n"
        );
        std::fs::write(&path, text).unwrap();
        let rows = read_csv(&path, &c, false).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0].run, rows[0].values[0].text.as_str()), (0, "x,y"));
        assert_eq!((rows[1].run, rows[1].error.as_str()), (2, "a, \"b\""));
        // A bad row is named by file and line.
        std::fs::write(&path, format!("{header}\n\nx,q,ok,,,,,,,\n")).unwrap();
        let err = read_csv(&path, &c, false).unwrap_err().to_string();
        let expected = format!("{}: line 3: bad run number \"x\"", path.display());
        assert_eq!(err, expected);
    }
}
