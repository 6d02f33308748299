//! The results CSV: `time` and one `instance.variable` column per output.
//!
//! Formatting every value of every step costs about as much as the simulation itself, so
//! it runs on a second thread: the step loop hands over blocks of rows and goes on. Rows
//! are written as they come, so a failed run keeps everything up to the failure.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use crate::error::{Error, Result};

const ROWS_PER_BLOCK: usize = 512;

pub struct CsvWriter {
    width: usize,
    block: Vec<f64>,
    to_writer: Option<SyncSender<Vec<f64>>>,
    recycled: Receiver<Vec<f64>>,
    writer: Option<JoinHandle<std::io::Result<()>>>,
    path: String,
}

impl CsvWriter {
    pub fn create(path: &Path, columns: &[String]) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::file(dir, e))?;
        }
        let file = File::create(path).map_err(|e| Error::file(path, e))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        let header = std::iter::once("time")
            .chain(columns.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(",");
        writeln!(out, "{header}").map_err(|e| Error::file(path, e))?;
        let width = columns.len() + 1;
        let (to_writer, blocks) = sync_channel::<Vec<f64>>(4);
        let (give_back, recycled) = sync_channel::<Vec<f64>>(8);
        let writer = std::thread::spawn(move || write_blocks(out, width, blocks, give_back));
        Ok(CsvWriter {
            width,
            block: Vec::with_capacity(width * ROWS_PER_BLOCK),
            to_writer: Some(to_writer),
            recycled,
            writer: Some(writer),
            path: path.display().to_string(),
        })
    }

    pub fn row(&mut self, time: f64, values: &[f64]) -> Result<()> {
        debug_assert_eq!(values.len() + 1, self.width);
        self.block.push(time);
        self.block.extend_from_slice(values);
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
        let sender = self
            .to_writer
            .as_ref()
            .ok_or_else(|| Error::msg("results writer closed"))?;
        if sender.send(full).is_err() {
            // The writer stopped: its error is reported by finish().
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
            Some(Ok(Ok(()))) | None => Ok(()),
            Some(Ok(Err(e))) => Err(Error::msg(format!("{}: {e}", self.path))),
            Some(Err(_)) => Err(Error::msg(format!(
                "{}: the results writer crashed",
                self.path
            ))),
        }
    }

    /// Writes what is left and closes the file.
    pub fn finish(mut self) -> Result<()> {
        self.finish_inner()
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        let _ = self.finish_inner();
    }
}

fn write_blocks(
    mut out: BufWriter<File>,
    width: usize,
    blocks: Receiver<Vec<f64>>,
    give_back: SyncSender<Vec<f64>>,
) -> std::io::Result<()> {
    let mut floats = ryu::Buffer::new();
    let mut line = Vec::with_capacity(32 * width);
    for mut block in blocks {
        for row in block.chunks(width) {
            // ryu prints the shortest text that reads back as the same f64.
            line.clear();
            for (i, &v) in row.iter().enumerate() {
                if i > 0 {
                    line.push(b',');
                }
                line.extend_from_slice(floats.format(v).as_bytes());
            }
            line.push(b'\n');
            out.write_all(&line)?;
        }
        block.clear();
        let _ = give_back.try_send(block);
    }
    out.flush()
}
