//! The columns of a run's recording and the current value of each.

use super::trace::Trace;
use bevy_ecs::resource::Resource;

/// Where the rows of a streamed trace go instead of memory (an output's trace file, written as
/// the run records it).
pub trait RowSink: Send + Sync + std::fmt::Debug {
    /// Takes one row (`time_s` first) in shift phase `phase`.
    fn push_row(&mut self, values: &[f64], phase: &str);
    /// True once the sink can take no more rows (a write failed): the run may stop.
    fn failed(&self) -> bool;
    /// Ends the stream: the rows the sink kept in memory (for the plots) and how it went.
    fn finish(self: Box<Self>) -> (Trace, StreamedTrace);
}

/// How the streaming of a run's trace went.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamedTrace {
    /// Rows written.
    pub rows: u64,
    /// The first write error, if a write failed (the file is then incomplete).
    pub error: Option<String>,
}

/// Handle of one registered column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Column(usize);

/// Handle of a run of adjacent columns registered together (written from one slice).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ColumnBlock {
    first: usize,
    len: usize,
}

impl ColumnBlock {
    /// Number of columns in the block.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True for a block of no columns.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k`-th column of the block.
    pub fn column(&self, k: usize) -> Option<Column> {
        (k < self.len).then_some(Column(self.first + k))
    }
}

/// The recording of a run: column names, each column's current value, and the rows taken so far.
///
/// A column holds its value until its writer sets a new one, so a controller that writes only
/// while it acts leaves its last value in the rows after; a column never written reads `NaN`.
/// `time_s` is always the first column. Names are unique: a column registered under a name that
/// is taken already gets the first free name of `<name>_2`, `<name>_3`, ... (a channel and a part
/// output both called `drive_torque_Nm`), so every reader of the trace finds each column by its
/// name.
#[derive(Resource, Debug)]
pub struct Recording {
    names: Vec<String>,
    values: Vec<f64>,
    /// The rows, made when the first one is taken (the columns are fixed from then on).
    trace: Option<Trace>,
    /// Rows expected, to reserve room for them when the first is taken.
    expected_rows: usize,
    /// A row is taken every `every` ticks (`u64::MAX`: none after the first).
    every: u64,
    ticks: u64,
    /// Where the rows go instead of `trace` when the trace is streamed.
    sink: Option<Box<dyn RowSink>>,
}

impl Recording {
    /// A recording that takes a row every `every` ticks (at least 1), with its `time_s` column.
    pub fn new(every: u64) -> Self {
        Recording {
            names: vec!["time_s".to_string()],
            values: vec![f64::NAN],
            trace: None,
            expected_rows: 0,
            every: every.max(1),
            ticks: 0,
            sink: None,
        }
    }

    /// The `time_s` column.
    pub fn time(&self) -> Column {
        Column(0)
    }

    /// Registers a column (its value starts as `NaN`). Columns are registered while the world is
    /// built, before the first row; one registered later is not recorded.
    pub fn column(&mut self, name: impl Into<String>) -> Column {
        let mut name = name.into();
        if self.find(&name).is_some() {
            let base = name.clone();
            name = (2..)
                .map(|k| format!("{base}_{k}"))
                .find(|n| self.find(n).is_none())
                .expect("a free name");
        }
        self.names.push(name);
        self.values.push(f64::NAN);
        Column(self.names.len() - 1)
    }

    /// The first column of this name, registered now if there is none.
    pub fn column_named(&mut self, name: impl Into<String>) -> Column {
        let name = name.into();
        match self.find(&name) {
            Some(c) => c,
            None => self.column(name),
        }
    }

    /// Registers adjacent columns, written together from a slice.
    pub fn columns(&mut self, names: impl IntoIterator<Item = String>) -> ColumnBlock {
        let first = self.names.len();
        for n in names {
            self.column(n);
        }
        ColumnBlock {
            first,
            len: self.names.len() - first,
        }
    }

    /// The first column of this name.
    pub fn find(&self, name: &str) -> Option<Column> {
        self.names.iter().position(|n| n == name).map(Column)
    }

    /// Column names, `time_s` first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Sets a column's current value.
    #[inline]
    pub fn set(&mut self, column: Column, value: f64) {
        self.values[column.0] = value;
    }

    /// A column's current value.
    pub fn get(&self, column: Column) -> f64 {
        self.values[column.0]
    }

    /// The current values of a block, to write in place.
    #[inline]
    pub fn block_mut(&mut self, block: ColumnBlock) -> &mut [f64] {
        &mut self.values[block.first..block.first + block.len]
    }

    /// Records no rows after the first (a sweep's case keeps only its figures).
    pub fn stop_rows(&mut self) {
        self.every = u64::MAX;
    }

    /// Room for the rows of `ticks` ticks (made when the first row is taken).
    pub fn expect_ticks(&mut self, ticks: u64) {
        self.expected_rows = (ticks / self.every) as usize + 1;
    }

    /// Counts a tick; true when this tick's row is to be taken.
    #[inline]
    pub fn tick_due(&mut self) -> bool {
        self.ticks += 1;
        self.ticks.is_multiple_of(self.every)
    }

    /// A row is taken every this many ticks.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// Sends the rows to `sink` instead of holding them: the rows taken so far first, then each
    /// row as it is taken.
    pub fn stream_to(&mut self, mut sink: Box<dyn RowSink>) {
        if let Some(held) = self.trace.take() {
            for row in 0..held.len() {
                sink.push_row(held.row(row), held.phase(row));
            }
        }
        self.sink = Some(sink);
    }

    /// True when the rows are streamed to a sink.
    pub fn streamed(&self) -> bool {
        self.sink.is_some()
    }

    /// True when the rows are streamed and the sink can take no more.
    pub fn sink_failed(&self) -> bool {
        self.sink.as_ref().is_some_and(|s| s.failed())
    }

    /// Takes a row of the current values, in shift phase `phase`.
    pub fn take_row(&mut self, phase: &str) {
        if let Some(sink) = &mut self.sink {
            sink.push_row(&self.values, phase);
            return;
        }
        let trace = self.trace.get_or_insert_with(|| {
            let mut t = Trace::new(self.names.clone());
            t.reserve(self.expected_rows);
            t
        });
        trace.push_row(&self.values, phase);
    }

    /// The rows taken (an empty trace of these columns if none was); of a streamed recording, the
    /// rows its sink kept, and how the streaming went.
    pub fn finish(self) -> (Trace, Option<StreamedTrace>) {
        match self.sink {
            Some(sink) => {
                let (kept, report) = sink.finish();
                (kept, Some(report))
            }
            None => (self.trace.unwrap_or_else(|| Trace::new(self.names)), None),
        }
    }

    /// The rows taken (see [`Recording::finish`]; of a streamed recording, those its sink kept).
    pub fn into_trace(self) -> Trace {
        self.finish().0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_hold_their_value_until_set_again() {
        let mut r = Recording::new(2);
        let a = r.column("a_Nm");
        let block = r.columns(["b_rad_s".to_string(), "c_rad_s".to_string()]);
        let never = r.column("never");
        r.set(r.time(), 0.0);
        r.set(a, 1.0);
        r.block_mut(block).copy_from_slice(&[2.0, 3.0]);
        r.take_row("first");
        for tick in 1..=4 {
            r.set(r.time(), tick as f64);
            if tick == 1 {
                r.set(a, 10.0);
            }
            if r.tick_due() {
                r.take_row("second");
            }
        }
        let t = r.into_trace();
        assert_eq!(t.names(), ["time_s", "a_Nm", "b_rad_s", "c_rad_s", "never"]);
        assert_eq!(t.len(), 3, "the first row, then every second tick");
        assert_eq!(t.column("time_s").unwrap(), [0.0, 2.0, 4.0]);
        assert_eq!(t.column("a_Nm").unwrap(), [1.0, 10.0, 10.0]);
        assert_eq!(t.column("c_rad_s").unwrap(), [3.0, 3.0, 3.0]);
        assert!(t.column("never").unwrap().iter().all(|v| v.is_nan()));
        assert_eq!(t.phase(2), "second");
        let _ = never;
    }

    #[test]
    fn a_taken_name_gets_the_first_free_suffix() {
        let mut r = Recording::new(1);
        let a = r.column("drive_torque_Nm");
        r.column("drive_torque_Nm_2");
        let b = r.column("drive_torque_Nm");
        assert_ne!(a, b);
        assert_eq!(
            r.names(),
            [
                "time_s",
                "drive_torque_Nm",
                "drive_torque_Nm_2",
                "drive_torque_Nm_3"
            ]
        );
        assert_eq!(r.find("drive_torque_Nm"), Some(a));
    }
}
