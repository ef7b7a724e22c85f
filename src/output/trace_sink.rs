//! Streaming a trace to disk as it is recorded: each row goes to `trace.csv` (through the output
//! folder's temporary file) as the run records it, so a run of any length holds no trace in
//! memory, only every k-th row for the plots (see [`crate::record::budget::PLOT_ROWS`]).
//!
//! The rows are formatted by a pool of threads of the sink's own and written by one more, in
//! batches of [`BATCH_ROWS`] handed over bounded channels, so the simulation does not wait for
//! the formatting: on a machine with a core to spare, the trace costs the run next to nothing,
//! and what is left to format when the run ends is shared by every core. The writer puts the
//! formatted batches back in the order they were recorded: the file is byte for byte what the
//! held trace would have written ([`super::csv::write_trace_to`]).

use super::csv::{row_capacity, write_header, write_row};
use crate::record::{RowSink, StreamedTrace, Trace};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Rows handed to the formatting threads at a time.
pub const BATCH_ROWS: usize = 256;

/// Batches that may wait for a formatting thread before the run waits for one (a bound on the
/// memory a slow disk can make the sink hold).
const BATCHES_IN_FLIGHT: usize = 8;

/// Most formatting threads a sink starts (beyond a few, the writing is the bottleneck).
const MAX_FORMATTERS: usize = 4;

/// Rows on their way to a formatting thread.
#[derive(Debug)]
struct Batch {
    /// Its place in the trace: batches are written in this order.
    number: u64,
    /// The rows' values, row after row.
    values: Vec<f64>,
    /// Each row's phase, as an index into `phase_names`.
    phases: Vec<u16>,
    /// The phase names met so far, by index (shared while no new one appears).
    phase_names: Arc<Vec<String>>,
}

/// A batch formatted as CSV text, on its way to the writer.
struct Formatted {
    number: u64,
    text: Vec<u8>,
}

/// What the formatting threads and the writer share.
struct Shared {
    /// Batches still to format.
    to_format: Mutex<Receiver<Batch>>,
    /// Emptied text buffers, handed back by the writer for reuse (no fresh pages per batch).
    spare: Mutex<Vec<Vec<u8>>>,
    /// Set when a write failed (rows after it are dropped).
    failed: AtomicBool,
}

/// Where a streamed trace's rows go.
pub struct TraceSink {
    /// Numbers per row.
    width: usize,
    /// The batch being filled.
    batch: Batch,
    /// Batches sent so far.
    sent: u64,
    /// Phase names met so far, by index.
    phase_names: Arc<Vec<String>>,
    /// To the formatting threads (`None` once finished, or if they could not be started).
    to_format: Option<SyncSender<Batch>>,
    /// The formatting threads.
    formatters: Vec<JoinHandle<()>>,
    /// The writer thread; it gives back the first write error.
    writer: Option<JoinHandle<std::io::Result<()>>>,
    /// What the threads share (the failure flag among it).
    shared: Arc<Shared>,
    /// Why the threads could not be started.
    start_error: Option<std::io::Error>,
    /// Rows taken.
    rows: u64,
    /// Every this many rows, one is kept in `thinned` (`u64::MAX`: only the first).
    keep_every: u64,
    /// The rows kept for the plots.
    thinned: Trace,
}

impl std::fmt::Debug for TraceSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceSink")
            .field("width", &self.width)
            .field("rows", &self.rows)
            .field("formatters", &self.formatters.len())
            .field("failed", &self.failed())
            .finish_non_exhaustive()
    }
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
        let (to_format, from_sink) = sync_channel(BATCHES_IN_FLIGHT);
        let shared = Arc::new(Shared {
            to_format: Mutex::new(from_sink),
            spare: Mutex::new(Vec::new()),
            failed: AtomicBool::new(false),
        });
        let formatters_wanted = std::thread::available_parallelism()
            .map_or(1, usize::from)
            .clamp(1, MAX_FORMATTERS);
        let (to_writer, from_formatters) = sync_channel(BATCHES_IN_FLIGHT);
        let started = (|| {
            let writer = {
                let (names, shared) = (names.to_vec(), shared.clone());
                std::thread::Builder::new()
                    .name("trace writer".into())
                    .spawn(move || write_in_order(file, &names, from_formatters, &shared))?
            };
            let mut formatters = Vec::with_capacity(formatters_wanted);
            for k in 0..formatters_wanted {
                let (shared, to_writer) = (shared.clone(), to_writer.clone());
                let width = names.len();
                let spawned = std::thread::Builder::new()
                    .name(format!("trace formatter {k}"))
                    .spawn(move || format_batches(width, &shared, &to_writer));
                match spawned {
                    Ok(handle) => formatters.push(handle),
                    // Fewer formatters do the same work, only slower.
                    Err(e) if formatters.is_empty() => return Err(e),
                    Err(_) => break,
                }
            }
            Ok((writer, formatters))
        })();
        drop(to_writer);
        let (to_format, writer, formatters, start_error) = match started {
            Ok((writer, formatters)) => (Some(to_format), Some(writer), formatters, None),
            Err(e) => {
                shared.failed.store(true, Ordering::Relaxed);
                (None, None, Vec::new(), Some(e))
            }
        };
        let phase_names = Arc::new(Vec::new());
        TraceSink {
            width: names.len(),
            batch: Batch::with_room(0, names.len(), &phase_names),
            sent: 0,
            phase_names,
            to_format,
            formatters,
            writer,
            shared,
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
                Arc::make_mut(&mut self.phase_names).push(phase.to_string());
                self.batch.phase_names = self.phase_names.clone();
                self.phase_names.len() - 1
            }
        };
        self.batch.values.extend_from_slice(values);
        self.batch.phases.push(index as u16);
        if self.batch.phases.len() >= BATCH_ROWS {
            self.send();
        }
    }

    /// Hands the batch to the formatting threads.
    fn send(&mut self) {
        self.sent += 1;
        let next = Batch::with_room(self.sent, self.width, &self.phase_names);
        let batch = std::mem::replace(&mut self.batch, next);
        let sent = self
            .to_format
            .as_ref()
            .is_some_and(|w| w.send(batch).is_ok());
        if !sent {
            // The threads have ended: a write failed.
            self.shared.failed.store(true, Ordering::Relaxed);
        }
    }

    /// True once a write has failed (a full disk): the run can stop.
    pub fn failed(&self) -> bool {
        self.shared.failed.load(Ordering::Relaxed)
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
        drop(self.to_format.take());
        let mut panicked = false;
        for f in self.formatters.drain(..) {
            panicked |= f.join().is_err();
        }
        let error = match self.writer.take().map(JoinHandle::join) {
            Some(Ok(result)) => result.err(),
            Some(Err(_)) => Some(std::io::Error::other("the trace writer thread panicked")),
            None => self.start_error.take(),
        };
        let error = match (error, panicked) {
            (None, true) => Some(std::io::Error::other("a trace formatting thread panicked")),
            (error, _) => error,
        };
        (self.thinned, error)
    }
}

impl Batch {
    fn with_room(number: u64, width: usize, phase_names: &Arc<Vec<String>>) -> Self {
        Batch {
            number,
            values: Vec::with_capacity(BATCH_ROWS * width),
            phases: Vec::with_capacity(BATCH_ROWS),
            phase_names: phase_names.clone(),
        }
    }
}

/// A formatting thread: takes batches until the sink hangs up, formats each into a text buffer
/// (a spare one when the writer has handed one back) and passes it to the writer.
fn format_batches(width: usize, shared: &Shared, to_writer: &SyncSender<Formatted>) {
    loop {
        let Ok(batch) = shared
            .to_format
            .lock()
            .map_err(|_| ())
            .and_then(|r| r.recv().map_err(|_| ()))
        else {
            return;
        };
        if shared.failed.load(Ordering::Relaxed) {
            continue;
        }
        let spare = shared.spare.lock().ok().and_then(|mut s| s.pop());
        let mut text =
            spare.unwrap_or_else(|| Vec::with_capacity(BATCH_ROWS * row_capacity(width)));
        text.clear();
        for (row, &phase) in batch.values.chunks_exact(width).zip(&batch.phases) {
            write_row(&mut text, row, &batch.phase_names[phase as usize]);
        }
        let formatted = Formatted {
            number: batch.number,
            text,
        };
        if to_writer.send(formatted).is_err() {
            return;
        }
    }
}

/// The writer thread: writes the header, then the formatted batches in their order, until the
/// formatting threads are done; sets `failed` and stops at the first write error.
fn write_in_order(
    mut file: File,
    names: &[String],
    from_formatters: Receiver<Formatted>,
    shared: &Shared,
) -> std::io::Result<()> {
    let result = (|| {
        let mut header = Vec::new();
        write_header(&mut header, names);
        file.write_all(&header)?;
        let mut next = 0u64;
        let mut waiting: BTreeMap<u64, Vec<u8>> = BTreeMap::new();
        for formatted in from_formatters {
            waiting.insert(formatted.number, formatted.text);
            while let Some(text) = waiting.remove(&next) {
                file.write_all(&text)?;
                next += 1;
                if let Ok(mut spare) = shared.spare.lock() {
                    spare.push(text);
                }
            }
        }
        file.flush()
    })();
    if result.is_err() {
        shared.failed.store(true, Ordering::Relaxed);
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
