//! Result files: `time` and one `instance.variable` column per recorded output, as CSV or
//! Parquet, every communication point or every n-th.
//!
//! Columns of FMI 3.0's 64-bit integers (and UInt32) are written exactly as integers;
//! strings (quoted, as fmusim writes them) and binaries (hexadecimal) from a table of
//! texts the simulation numbers as they change (see [`Texts`]).
//!
//! Formatting and compressing cost about as much as the simulation itself, so they run
//! on a second thread: the step loop hands over blocks of rows and goes on. Rows are
//! written as they come, so a failed or interrupted run keeps everything up to its end.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, Result, anyhow};

const ROWS_PER_BLOCK: usize = 1024;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Csv,
    Parquet,
}

impl Format {
    /// From the file name: `.parquet` is Parquet, anything else CSV.
    pub fn of(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some("parquet" | "pq") => Format::Parquet,
            _ => Format::Csv,
        }
    }
}

/// What a column holds. Real, Integer (32-bit types and FMI 2.0's) and Boolean columns
/// carry their value in the row; Int64 and UInt64 carry its bits; String and Binary the
/// number of their text in [`Texts`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    Real,
    Integer,
    Boolean,
    Int64,
    UInt64,
    String,
    Binary,
}

impl ColumnType {
    /// Its values are the numbers in the row (the fast CSV path).
    fn numeric(self) -> bool {
        matches!(
            self,
            ColumnType::Real | ColumnType::Integer | ColumnType::Boolean
        )
    }
}

/// The recorded strings and binaries, numbered: a row holds a text's number; a new text
/// is added when a column's value changes (not on every row), so the table grows with
/// the changes, not with the run.
#[derive(Debug, Clone, Default)]
pub struct Texts(Arc<std::sync::Mutex<Vec<Arc<[u8]>>>>);

impl Texts {
    /// Adds `bytes`; its number.
    pub fn add(&self, bytes: &[u8]) -> u64 {
        let mut t = self.0.lock().unwrap_or_else(|e| e.into_inner());
        t.push(Arc::from(bytes));
        (t.len() - 1) as u64
    }

    /// The text numbered `id` (empty for a number it never gave).
    pub fn get(&self, id: u64) -> Arc<[u8]> {
        let t = self.0.lock().unwrap_or_else(|e| e.into_inner());
        t.get(id as usize)
            .cloned()
            .unwrap_or_else(|| Arc::from(&b""[..]))
    }
}

/// A result file as an observer of a run: the selected columns of a simulation's rows,
/// every `every`-th point.
pub struct Recorder {
    writer: Writer,
    columns: Vec<usize>,
    every: u64,
    seen: u64,
}

impl Recorder {
    /// A writer of `out` with the `columns` of `sim`, a row every `every`-th point.
    pub fn create(
        sim: &crate::Simulation,
        out: &Path,
        columns: Vec<usize>,
        every: u64,
    ) -> Result<Self> {
        let names: Vec<String> = columns.iter().map(|&i| sim.columns[i].clone()).collect();
        let types: Vec<ColumnType> = columns.iter().map(|&i| sim.column_type(i)).collect();
        Ok(Recorder {
            writer: Writer::with_texts(out, &names, &types, sim.texts.clone())?,
            columns,
            every,
            seen: 0,
        })
    }

    /// Writes what is left and closes the file.
    pub fn finish(self) -> Result<()> {
        self.writer.finish()
    }
}

impl crate::Observer for Recorder {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        let due = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if due {
            self.writer.row(t, self.columns.iter().map(|&i| row[i]))?;
        }
        Ok(())
    }
}

/// Whether `name` matches the wildcard `pattern` (`*` any run of characters, `?` one).
/// Written here rather than with a glob crate: FMI names contain `[` and `]`
/// (`omega[1]`), which glob syntax reads as character classes.
pub fn matches(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic two-pointer wildcard match with backtracking to the last `*`.
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// The columns `patterns` select (all when there are none), in column order; a pattern
/// that selects nothing is an error naming it.
pub fn select(columns: &[String], patterns: &[String]) -> Result<Vec<usize>> {
    if patterns.is_empty() {
        return Ok((0..columns.len()).collect());
    }
    for p in patterns {
        if !columns.iter().any(|c| matches(p, c)) {
            return Err(anyhow!(
                "--record {p}: matches no output (outputs are named instance.variable, e.g. {})",
                columns.first().map(String::as_str).unwrap_or("plant.x")
            ));
        }
    }
    Ok((0..columns.len())
        .filter(|&i| patterns.iter().any(|p| matches(p, &columns[i])))
        .collect())
}

/// Writes rows of `time` and the selected columns on a second thread.
pub struct Writer {
    width: usize,
    block: Vec<f64>,
    to_writer: Option<SyncSender<Vec<f64>>>,
    recycled: Receiver<Vec<f64>>,
    writer: Option<JoinHandle<Result<()>>>,
    pub path: PathBuf,
}

impl Writer {
    /// A writer of `path` with these column names and numeric types (time comes first,
    /// added).
    pub fn create(path: &Path, names: &[String], types: &[ColumnType]) -> Result<Self> {
        Self::with_texts(path, names, types, Texts::default())
    }

    /// A writer whose String and Binary columns hold numbers of `texts`.
    pub fn with_texts(
        path: &Path,
        names: &[String],
        types: &[ColumnType],
        texts: Texts,
    ) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
        }
        let file = File::create(path).with_context(|| path.display().to_string())?;
        let width = names.len() + 1;
        let (to_writer, blocks) = sync_channel::<Vec<f64>>(4);
        let (give_back, recycled) = sync_channel::<Vec<f64>>(8);
        let label = path.display().to_string();
        let writer = match Format::of(path) {
            Format::Csv => {
                let mut out = BufWriter::with_capacity(1 << 20, file);
                let header = std::iter::once("time".to_string())
                    .chain(names.iter().map(|n| csv_field(n)))
                    .collect::<Vec<_>>()
                    .join(",");
                writeln!(out, "{header}").with_context(|| label.clone())?;
                let typed = (!types.iter().all(|t| t.numeric())).then(|| {
                    std::iter::once(ColumnType::Real)
                        .chain(types.iter().copied())
                        .collect::<Vec<_>>()
                });
                std::thread::spawn(move || {
                    write_csv(out, width, typed, texts, blocks, give_back).with_context(|| label)
                })
            }
            Format::Parquet => {
                let names: Vec<String> = std::iter::once("time".to_string())
                    .chain(names.iter().cloned())
                    .collect();
                let types: Vec<ColumnType> = std::iter::once(ColumnType::Real)
                    .chain(types.iter().copied())
                    .collect();
                std::thread::spawn(move || {
                    write_parquet(file, &names, &types, &texts, blocks, give_back)
                        .with_context(|| label)
                })
            }
        };
        Ok(Writer {
            width,
            block: Vec::with_capacity(width * ROWS_PER_BLOCK),
            to_writer: Some(to_writer),
            recycled,
            writer: Some(writer),
            path: path.to_path_buf(),
        })
    }

    /// One row: the time and the selected values of `row`.
    #[inline]
    pub fn row(&mut self, time: f64, values: impl Iterator<Item = f64>) -> Result<()> {
        self.block.push(time);
        self.block.extend(values);
        debug_assert_eq!(self.block.len() % self.width, 0);
        if self.block.len() >= self.width * ROWS_PER_BLOCK {
            self.send()?;
        }
        Ok(())
    }

    fn send(&mut self) -> Result<()> {
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(self.width * ROWS_PER_BLOCK));
        let full = std::mem::replace(&mut self.block, next);
        let sent = self
            .to_writer
            .as_ref()
            .is_some_and(|s| s.send(full).is_ok());
        if !sent {
            // The writer stopped: its error says why.
            return self.finish_inner();
        }
        Ok(())
    }

    fn finish_inner(&mut self) -> Result<()> {
        if !self.block.is_empty()
            && let Some(sender) = &self.to_writer
        {
            let _ = sender.send(std::mem::take(&mut self.block));
        }
        self.to_writer = None;
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            None => Ok(()),
            Some(Err(_)) => Err(anyhow!(
                "{}: the results writer crashed",
                self.path.display()
            )),
        }
    }

    /// Writes what is left and closes the file.
    pub fn finish(mut self) -> Result<()> {
        self.finish_inner()
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        let _ = self.finish_inner();
    }
}

fn write_csv(
    mut out: BufWriter<File>,
    width: usize,
    typed: Option<Vec<ColumnType>>,
    texts: Texts,
    blocks: Receiver<Vec<f64>>,
    give_back: SyncSender<Vec<f64>>,
) -> Result<()> {
    // The header is in `out`'s buffer; it goes first, then each block's text in one write.
    out.flush()?;
    let mut out = out.into_inner().map_err(|e| e.into_error())?;
    if let Some(types) = typed {
        let mut text = String::new();
        for mut block in blocks {
            text.clear();
            for row in block.chunks(width) {
                csv_typed_row(row, &types, &texts, &mut text);
            }
            block.clear();
            let _ = give_back.try_send(block);
            out.write_all(text.as_bytes())?;
        }
        return Ok(());
    }
    // One thread formats and writes: on two cores the simulation has the other one.
    let mut text = Vec::new();
    // Empty: the first value of each column is formatted.
    let mut last = vec![
        Last {
            bits: 0,
            len: 0,
            text: [0; 24]
        };
        width
    ];
    for mut block in blocks {
        let end = csv_text(&block, width, &mut last, &mut text);
        block.clear();
        let _ = give_back.try_send(block);
        out.write_all(&text[..end])?;
    }
    Ok(())
}

/// The text of each column's last number: a value that repeats (a constant reference, a
/// parameter) is copied rather than formatted again.
#[derive(Clone, Copy)]
struct Last {
    bits: u64,
    len: u8,
    text: [u8; 24],
}

/// Writes the rows of `block` (`width` values each) as CSV lines into `text` (grown as
/// needed, never shrunk) and returns the length written. Each number is the shortest
/// text that reads back as the same f64 (zmij), zeros `0.0`.
fn csv_text(block: &[f64], width: usize, last: &mut [Last], text: &mut Vec<u8>) -> usize {
    let mut floats = zmij::Buffer::new();
    // A number takes at most 24 bytes and a separator: every copy below is of a fixed
    // size (a few moves; a library call per number would cost half as much as zmij).
    let need = block.len() * 25 + 24;
    if text.len() < need {
        text.resize(need, 0);
    }
    let mut end = 0;
    for row in block.chunks(width) {
        for (i, (&v, last)) in row.iter().zip(last.iter_mut()).enumerate() {
            if v.to_bits() != last.bits || last.len == 0 {
                let digits = if v == 0.0 {
                    if v.is_sign_negative() { "-0.0" } else { "0.0" }
                } else if v.is_finite() {
                    floats.format_finite(v)
                } else {
                    floats.format(v)
                };
                copy_short(&mut last.text, digits.as_bytes());
                last.len = digits.len() as u8;
                last.bits = v.to_bits();
            }
            if i > 0 {
                text[end] = b',';
                end += 1;
            }
            text[end..end + 24].copy_from_slice(&last.text);
            end += usize::from(last.len);
        }
        text[end] = b'\n';
        end += 1;
    }
    end
}

/// A column name as a CSV field: quoted (its quotes doubled) where it holds a comma or a
/// quote, as an element of a 2-D array does (`A[1,2]`).
fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// One CSV line of a row with integer and text columns; numbers as the fast path writes
/// them, 64-bit integers exactly, strings quoted (`"` doubled), binaries in hexadecimal.
fn csv_typed_row(row: &[f64], types: &[ColumnType], texts: &Texts, text: &mut String) {
    use std::fmt::Write as _;
    let mut floats = zmij::Buffer::new();
    for (i, (&v, ty)) in row.iter().zip(types).enumerate() {
        if i > 0 {
            text.push(',');
        }
        match ty {
            ColumnType::Int64 => {
                let _ = write!(text, "{}", v.to_bits() as i64);
            }
            ColumnType::UInt64 => {
                let _ = write!(text, "{}", v.to_bits());
            }
            ColumnType::String => {
                let bytes = texts.get(v.to_bits());
                text.push('"');
                text.push_str(&String::from_utf8_lossy(&bytes).replace('"', "\"\""));
                text.push('"');
            }
            ColumnType::Binary => {
                for b in texts.get(v.to_bits()).iter() {
                    let _ = write!(text, "{b:02x}");
                }
            }
            _ if v == 0.0 => text.push_str(if v.is_sign_negative() { "-0.0" } else { "0.0" }),
            _ if v.is_finite() => text.push_str(floats.format_finite(v)),
            _ => text.push_str(floats.format(v)),
        }
    }
    text.push('\n');
}

/// Copies `src` (1 to 24 bytes) to the start of `dst` with fixed-size, overlapping moves.
#[inline(always)]
fn copy_short(dst: &mut [u8; 24], src: &[u8]) {
    let n = src.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&src[..16]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&src[..8]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&src[..4]);
        dst[n - 4..n].copy_from_slice(&src[n - 4..]);
    } else if n > 0 {
        dst[0] = src[0];
        dst[n / 2] = src[n / 2];
        dst[n - 1] = src[n - 1];
    }
}

/// Rows per Parquet row group: large enough to compress well, small enough that the
/// writing overlaps the simulation (a run of 10,000 steps is two groups).
const PARQUET_ROWS: usize = 8192;

fn write_parquet(
    file: File,
    names: &[String],
    types: &[ColumnType],
    texts: &Texts,
    blocks: Receiver<Vec<f64>>,
    give_back: SyncSender<Vec<f64>>,
) -> Result<()> {
    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{
        BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type,
    };
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let fields = names
        .iter()
        .zip(types)
        .map(|(name, ty)| {
            let (physical, logical) = match ty {
                ColumnType::Real => (Physical::DOUBLE, None),
                ColumnType::Integer => (Physical::INT32, None),
                ColumnType::Boolean => (Physical::BOOLEAN, None),
                ColumnType::Int64 => (Physical::INT64, None),
                ColumnType::UInt64 => (
                    Physical::INT64,
                    Some(LogicalType::Integer(parquet::basic::IntType {
                        bit_width: 64,
                        is_signed: false,
                    })),
                ),
                ColumnType::String => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
                ColumnType::Binary => (Physical::BYTE_ARRAY, None),
            };
            Type::primitive_type_builder(name, physical)
                .with_logical_type(logical)
                .with_repetition(Repetition::REQUIRED)
                .build()
                .map(Arc::new)
        })
        .collect::<parquet::errors::Result<Vec<_>>>()?;
    let schema = Arc::new(
        Type::group_type_builder("quadfmu")
            .with_fields(fields)
            .build()?,
    );
    let props = Arc::new(
        WriterProperties::builder()
            .set_compression(parquet::basic::Compression::SNAPPY)
            // Sampled signals rarely repeat: a dictionary costs time and saves nothing.
            .set_dictionary_enabled(false)
            .build(),
    );
    let mut writer = SerializedFileWriter::new(file, schema, props)?;
    let width = names.len();
    let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(PARQUET_ROWS); width];
    let flush =
        |columns: &mut Vec<Vec<f64>>, writer: &mut SerializedFileWriter<File>| -> Result<()> {
            if columns[0].is_empty() {
                return Ok(());
            }
            let mut group = writer.next_row_group()?;
            let mut k = 0;
            while let Some(mut column) = group.next_column()? {
                let values = &columns[k];
                match types[k] {
                    ColumnType::Real => {
                        column
                            .typed::<DoubleType>()
                            .write_batch(values, None, None)?;
                    }
                    ColumnType::Integer => {
                        let ints: Vec<i32> = values.iter().map(|&v| v as i32).collect();
                        column.typed::<Int32Type>().write_batch(&ints, None, None)?;
                    }
                    ColumnType::Boolean => {
                        let bools: Vec<bool> = values.iter().map(|&v| v != 0.0).collect();
                        column.typed::<BoolType>().write_batch(&bools, None, None)?;
                    }
                    ColumnType::Int64 | ColumnType::UInt64 => {
                        // The slot's bits: an i64, or a u64 stored as its two's complement.
                        let ints: Vec<i64> = values.iter().map(|v| v.to_bits() as i64).collect();
                        column.typed::<Int64Type>().write_batch(&ints, None, None)?;
                    }
                    ColumnType::String | ColumnType::Binary => {
                        let bytes: Vec<ByteArray> = values
                            .iter()
                            .map(|v| ByteArray::from(texts.get(v.to_bits()).to_vec()))
                            .collect();
                        column
                            .typed::<ByteArrayType>()
                            .write_batch(&bytes, None, None)?;
                    }
                }
                column.close()?;
                k += 1;
            }
            group.close()?;
            for c in columns.iter_mut() {
                c.clear();
            }
            Ok(())
        };
    for mut block in blocks {
        for row in block.chunks(width) {
            for (c, &v) in columns.iter_mut().zip(row) {
                c.push(v);
            }
            if columns[0].len() == PARQUET_ROWS {
                flush(&mut columns, &mut writer)?;
            }
        }
        block.clear();
        let _ = give_back.try_send(block);
    }
    flush(&mut columns, &mut writer)?;
    writer.close()?;
    Ok(())
}

/// About how many bytes a CSV of `rows` rows of `columns` values takes (the size warning).
pub fn csv_size(rows: u64, columns: usize) -> u64 {
    rows.saturating_mul(columns as u64 + 1).saturating_mul(19)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards_match_fmi_names() {
        assert!(matches("plant.*", "plant.omega[1]"));
        assert!(matches("*.omega[?]", "plant.omega[3]"));
        assert!(matches("plant.omega[1]", "plant.omega[1]"));
        assert!(!matches("plant.*", "controller.u1"));
        assert!(matches("*", ""));
        assert!(matches("a*b*c", "a-x-b-y-c"));
        assert!(!matches("a*b*c", "a-x-b-y"));
    }

    #[test]
    fn selection_keeps_column_order_and_names_a_pattern_that_selects_nothing() {
        let cols: Vec<String> = ["trajectory.x_ref", "plant.x", "plant.z"]
            .map(String::from)
            .into();
        assert_eq!(select(&cols, &["plant.*".into()]).unwrap(), vec![1, 2]);
        assert_eq!(select(&cols, &[]).unwrap(), vec![0, 1, 2]);
        let err = select(&cols, &["nope.*".into()]).unwrap_err().to_string();
        assert!(err.contains("--record nope.*: matches no output"), "{err}");
    }

    #[test]
    fn csv_and_parquet_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let names = vec!["a.x".to_string(), "a.n".to_string()];
        let types = [ColumnType::Real, ColumnType::Integer];
        for file in ["r.csv", "r.parquet"] {
            let path = dir.path().join(file);
            let mut w = Writer::create(&path, &names, &types).unwrap();
            for k in 0..3000 {
                w.row(k as f64 * 1e-3, [0.1 * k as f64, k as f64].into_iter())
                    .unwrap();
            }
            w.finish().unwrap();
            assert!(std::fs::metadata(&path).unwrap().len() > 100);
        }
        let text = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("time,a.x,a.n"));
        assert_eq!(lines.next(), Some("0.0,0.0,0.0"));
        assert_eq!(lines.nth(1), Some("0.002,0.2,2.0"));
        assert_eq!(text.lines().count(), 3001);
    }

    #[test]
    fn csv_numbers_read_back_exactly_whatever_their_length_and_repetition() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        let values = [
            1.0,
            -0.0,
            0.0,
            5e-324,
            -1.2345678901234567e-300,
            0.1,
            1e22,
            123456.789,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let names: Vec<String> = (0..values.len()).map(|i| format!("c{i}")).collect();
        let types = vec![ColumnType::Real; values.len()];
        let mut w = Writer::create(&path, &names, &types).unwrap();
        // More than one block and more than one write: the header must stay first.
        let rows = 3 * ROWS_PER_BLOCK + 7;
        for k in 0..rows {
            // Every other row repeats the previous one (cached text), the others differ.
            let shift = (k / 2) as f64;
            w.row(k as f64, values.iter().map(|v| v * (1.0 + shift * 1e-3)))
                .unwrap();
        }
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), format!("time,{}", names.join(",")));
        let mut count = 0;
        for (k, line) in lines.enumerate() {
            let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells[0], k as f64);
            let shift = (k / 2) as f64;
            for (got, v) in cells[1..].iter().zip(values) {
                let want = v * (1.0 + shift * 1e-3);
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "row {k}: {got} for {want}"
                );
            }
            count += 1;
        }
        assert_eq!(count, rows);
    }

    /// 64-bit integers are written exactly, strings quoted with their quotes doubled (as
    /// fmusim writes them), binaries in hexadecimal; Parquet keeps the types.
    #[test]
    fn integer_and_text_columns_are_written_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let names: Vec<String> = ["i", "u", "s", "b", "x"].map(String::from).into();
        let types = [
            ColumnType::Int64,
            ColumnType::UInt64,
            ColumnType::String,
            ColumnType::Binary,
            ColumnType::Real,
        ];
        let texts = Texts::default();
        let (s, b) = (texts.add(b"say \"hi\", twice"), texts.add(b"foo"));
        for file in ["r.csv", "r.parquet"] {
            let path = dir.path().join(file);
            let mut w = Writer::with_texts(&path, &names, &types, texts.clone()).unwrap();
            let row = [
                f64::from_bits(i64::MIN as u64),
                f64::from_bits(u64::MAX),
                f64::from_bits(s),
                f64::from_bits(b),
                0.5,
            ];
            w.row(0.0, row.into_iter()).unwrap();
            w.finish().unwrap();
        }
        let text = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
        assert_eq!(
            text,
            "time,i,u,s,b,x\n0.0,-9223372036854775808,18446744073709551615,\"say \"\"hi\"\", twice\",666f6f,0.5\n"
        );
        assert!(
            std::fs::metadata(dir.path().join("r.parquet"))
                .unwrap()
                .len()
                > 100
        );
    }

    #[test]
    fn names_with_commas_are_quoted_in_the_header() {
        assert_eq!(csv_field("m.A[1,2]"), "\"m.A[1,2]\"");
        assert_eq!(csv_field("plant.omega[1]"), "plant.omega[1]");
        assert_eq!(csv_field("a\"b"), "\"a\"\"b\"");
    }

    #[test]
    fn short_copies_copy_exactly_the_text() {
        for n in 1..=24 {
            let src: Vec<u8> = (0..n as u8).map(|i| b'a' + i).collect();
            let mut dst = [b'#'; 24];
            copy_short(&mut dst, &src);
            assert_eq!(&dst[..n], &src[..], "n = {n}");
        }
    }
}
