//! Streaming a trace to disk as it is recorded: each row goes to `trace.csv` (through the output
//! folder's temporary file) as the run records it, so a run of any length holds no trace in
//! memory, only every k-th row for the plots (see [`crate::record::budget::PLOT_ROWS`]).
//!
//! The rows are formatted and written by a thread of the sink's own, in batches of
//! [`BATCH_ROWS`] handed over a bounded channel, so the simulation does not wait for the
//! formatting (on a machine with a core to spare, the trace costs the run next to nothing). One
//! thread writes the rows in the order they came: the file is byte for byte what the held trace
//! would have written ([`super::csv::write_trace_to`]).

use super::csv::{CHUNK_BYTES, chunk_capacity, write_header, write_row};
use crate::record::{RowSink, StreamedTrace, Trace};
use std::fs::File;
use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Rows handed to the writer thread at a time.
pub const BATCH_ROWS: usize = 256;

/// Batches that may wait for the writer thread before the run waits for it (a bound on the
/// memory a slow disk can make the sink hold).
const BATCHES_IN_FLIGHT: usize = 8;

/// Rows on their way to the writer thread.
#[derive(Debug, Default)]
struct Batch {
    /// The rows' values, row after row.
    values: Vec<f64>,
    /// Each row's phase, as an index into the phase names sent so far.
    phases: Vec<u16>,
    /// Phase names first met in this batch (they extend the writer's table).
    new_phase_names: Vec<String>,
}

/// Where a streamed trace's rows go.
#[derive(Debug)]
pub struct TraceSink {
    /// Numbers per row.
    width: usize,
    /// The batch being filled.
    batch: Batch,
    /// Phase names sent to the writer, by index.
    phase_names: Vec<String>,
    /// To the writer thread (`None` once finished, or if it could not be started).
    to_writer: Option<SyncSender<Batch>>,
    /// The writer thread; it gives back the first write error.
    writer: Option<JoinHandle<std::io::Result<()>>>,
    /// Set by the writer thread when a write failed (rows after it are dropped).
    failed: Arc<AtomicBool>,
    /// Why the writer thread could not be started.
    start_error: Option<std::io::Error>,
    /// Rows taken.
    rows: u64,
    /// Every this many rows, one is kept in `thinned` (`u64::MAX`: only the first).
    keep_every: u64,
    /// The rows kept for the plots.
    thinned: Trace,
}

impl TraceSink {
    /// A sink writing the columns `names` (`time_s` first) into `file`, for a run of about
    /// `expected_rows` rows, keeping every k-th row in memory for the plots (see
    /// [`crate::record::budget::thinning`]).
    pub fn new(file: File, names: &[String], expected_rows: u64) -> Self {
        Self::keeping(file, names, crate::record::budget::thinning(expected_rows))
    }

    /// A sink that keeps only the first row in memory (a run drawn without plots: nothing reads
    /// the rows after the file is written).
    pub fn without_plots(file: File, names: &[String]) -> Self {
        Self::keeping(file, names, u64::MAX)
    }

    fn keeping(file: File, names: &[String], keep_every: u64) -> Self {
        let (to_writer, from_sink) = sync_channel(BATCHES_IN_FLIGHT);
        let failed = Arc::new(AtomicBool::new(false));
        let writer = {
            let (names, failed) = (names.to_vec(), failed.clone());
            std::thread::Builder::new()
                .name("trace writer".into())
                .spawn(move || write_batches(file, &names, from_sink, &failed))
        };
        let (to_writer, writer, start_error) = match writer {
            Ok(handle) => (Some(to_writer), Some(handle), None),
            Err(e) => {
                failed.store(true, Ordering::Relaxed);
                (None, None, Some(e))
            }
        };
        TraceSink {
            width: names.len(),
            batch: Batch::with_room(names.len()),
            phase_names: Vec::new(),
            to_writer,
            writer,
            failed,
            start_error,
            rows: 0,
            keep_every,
            thinned: Trace::new(names.to_vec()),
        }
    }

    /// Takes one row (`time_s` first) in the phase `phase`.
    fn push_row_now(&mut self, values: &[f64], phase: &str) {
        if self.rows.is_multiple_of(self.keep_every) {
            self.thinned.push_row(values, phase);
        }
        self.rows += 1;
        if self.failed() {
            return;
        }
        debug_assert_eq!(values.len(), self.width);
        let index = match self.phase_names.iter().rposition(|p| p == phase) {
            Some(i) => i,
            None => {
                self.phase_names.push(phase.to_string());
                self.batch.new_phase_names.push(phase.to_string());
                self.phase_names.len() - 1
            }
        };
        self.batch.values.extend_from_slice(values);
        self.batch.phases.push(index as u16);
        if self.batch.phases.len() >= BATCH_ROWS {
            self.send();
        }
    }

    /// Hands the batch to the writer thread.
    fn send(&mut self) {
        let batch = std::mem::replace(&mut self.batch, Batch::with_room(self.width));
        let sent = self
            .to_writer
            .as_ref()
            .is_some_and(|w| w.send(batch).is_ok());
        if !sent {
            // The writer thread has ended: its write failed.
            self.failed.store(true, Ordering::Relaxed);
        }
    }

    /// True once a write has failed (a full disk): the run can stop.
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// Rows taken so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Writes out every row taken and hands back the thinned trace and the first write error.
    pub fn finish(mut self) -> (Trace, Option<std::io::Error>) {
        if !self.batch.phases.is_empty() && !self.failed() {
            self.send();
        }
        drop(self.to_writer.take());
        let error = match self.writer.take().map(JoinHandle::join) {
            Some(Ok(result)) => result.err(),
            Some(Err(_)) => Some(std::io::Error::other("the trace writer thread panicked")),
            None => self.start_error.take(),
        };
        (self.thinned, error)
    }
}

impl Batch {
    fn with_room(width: usize) -> Self {
        Batch {
            values: Vec::with_capacity(BATCH_ROWS * width),
            phases: Vec::with_capacity(BATCH_ROWS),
            new_phase_names: Vec::new(),
        }
    }
}

/// The writer thread: formats the batches from `from_sink` into `file` in chunks of
/// [`CHUNK_BYTES`], until the sink hangs up; sets `failed` and stops at the first write error.
fn write_batches(
    mut file: File,
    names: &[String],
    from_sink: Receiver<Batch>,
    failed: &AtomicBool,
) -> std::io::Result<()> {
    let result = (|| {
        let width = names.len();
        let mut buffer = Vec::with_capacity(chunk_capacity(width));
        write_header(&mut buffer, names);
        let mut phase_names: Vec<String> = Vec::new();
        for batch in from_sink {
            phase_names.extend(batch.new_phase_names);
            for (row, &phase) in batch.values.chunks_exact(width).zip(&batch.phases) {
                write_row(&mut buffer, row, &phase_names[phase as usize]);
                if buffer.len() >= CHUNK_BYTES {
                    file.write_all(&buffer)?;
                    buffer.clear();
                }
            }
        }
        file.write_all(&buffer)?;
        file.flush()
    })();
    if result.is_err() {
        failed.store(true, Ordering::Relaxed);
    }
    result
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
