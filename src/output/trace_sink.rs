//! Streaming a trace to disk as it is recorded: each row is written to `trace.csv` (through the
//! output folder's temporary file) the moment it is recorded, so a run of any length holds no
//! trace in memory, only every k-th row for the plots (see [`crate::record::budget::PLOT_ROWS`]).
//! The file is byte for byte what the held trace would have written.

use super::csv::{write_header, write_row};
use crate::record::{RowSink, StreamedTrace, Trace};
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
            keep_every: crate::record::budget::thinning(expected_rows),
            thinned: Trace::new(names.to_vec()),
        };
        let header = write_header(&mut sink.buffer, names);
        sink.note(header);
        sink
    }

    /// Writes one row (`time_s` first) in the phase `phase`.
    fn push_row_now(&mut self, values: &[f64], phase: &str) {
        if self.rows.is_multiple_of(self.keep_every) {
            self.thinned.push_row(values, phase);
        }
        self.rows += 1;
        if self.error.is_some() {
            return;
        }
        let written = write_row(&mut self.buffer, values, phase);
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

impl RowSink for TraceSink {
    fn push_row(&mut self, values: &[f64], phase: &str) {
        self.push_row_now(values, phase);
    }

    fn failed(&self) -> bool {
        TraceSink::failed(self)
    }

    fn finish(self: Box<Self>) -> (Trace, StreamedTrace) {
        let rows = self.rows();
        let (kept, error) = TraceSink::finish(*self);
        let report = StreamedTrace {
            rows,
            error: error.map(|e| e.to_string()),
        };
        (kept, report)
    }
}
