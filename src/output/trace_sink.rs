//! Streaming a trace to disk as it is recorded: each row is written to `trace.csv` (through the
//! output folder's temporary file) the moment it is recorded, so a run of any length holds no
//! trace in memory, only every k-th row for the plots (see [`super::trace_budget::PLOT_ROWS`]).
//! The file is byte for byte what the held trace would have written.

use super::trace::{Trace, write_csv_header, write_csv_row};
use std::fs::File;
use std::io::Write;

/// Bytes gathered before they are written out.
const BUFFER_BYTES: usize = 1 << 16;

/// Where a streamed trace's rows go.
#[derive(Debug)]
pub struct TraceSink {
    file: File,
    buffer: Vec<u8>,
    /// The first write error; rows after it are dropped.
    error: Option<std::io::Error>,
    /// Rows written.
    rows: u64,
    /// Every this many rows, one is kept in `thinned`.
    keep_every: u64,
    /// The rows kept for the plots.
    thinned: Trace,
}

impl TraceSink {
    /// A sink writing the columns `names` (`time_s` first) into `file`, for a run of about
    /// `expected_rows` rows.
    pub fn new(file: File, names: &[String], expected_rows: u64) -> Self {
        let mut sink = TraceSink {
            file,
            buffer: Vec::with_capacity(BUFFER_BYTES + 4096),
            error: None,
            rows: 0,
            keep_every: super::trace_budget::thinning(expected_rows),
            thinned: Trace::new(names.to_vec()),
        };
        let header = write_csv_header(&mut sink.buffer, names);
        sink.note(header);
        sink
    }

    /// Writes one row (`time_s` first) in the phase `phase`.
    pub fn push_row(&mut self, values: &[f64], phase: &str) {
        if self.rows.is_multiple_of(self.keep_every) {
            self.thinned.push_row(values, phase);
        }
        self.rows += 1;
        if self.error.is_some() {
            return;
        }
        let written = write_csv_row(&mut self.buffer, values, phase);
        self.note(written);
        if self.buffer.len() >= BUFFER_BYTES {
            self.flush();
        }
    }

    /// True once a write has failed (a full disk): the run can stop.
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Writes out what is buffered and hands back the thinned trace and the first write error.
    pub fn finish(mut self) -> (Trace, Option<std::io::Error>) {
        self.flush();
        if self.error.is_none()
            && let Err(e) = self.file.flush()
        {
            self.error = Some(e);
        }
        (self.thinned, self.error)
    }

    fn flush(&mut self) {
        if self.error.is_none() {
            let written = self.file.write_all(&self.buffer);
            self.note(written);
        }
        self.buffer.clear();
    }

    fn note(&mut self, result: std::io::Result<()>) {
        if let Err(e) = result
            && self.error.is_none()
        {
            self.error = Some(e);
        }
    }
}

/// How the streaming of a run's trace went.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamedTrace {
    /// Rows written.
    pub rows: u64,
    /// The first write error, if a write failed (the file is then incomplete).
    pub error: Option<String>,
}
