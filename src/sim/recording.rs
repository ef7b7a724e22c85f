//! The recording side of a [`Simulation`]: what it will hold in memory (checked before the run)
//! and streaming its trace to disk.

use super::resources::{Clock, Recorder, RunStatus};
use super::world::Simulation;
use crate::output::Trace;
use crate::output::trace_budget::RecordingPlan;
use crate::output::trace_sink::{StreamedTrace, TraceSink};

impl Simulation {
    /// What the run will record: the trace's width and rows, the ticks the quality meter
    /// samples, and whether the rows are `streamed` to disk.
    pub fn recording_plan(&self, streamed: bool) -> RecordingPlan {
        let ticks = self.world.resource::<Clock>().total_ticks();
        let rec = self.world.resource::<Recorder>();
        RecordingPlan {
            width: rec.trace.names().len(),
            // The row at t = 0 and one every `every` ticks (none left without a trace).
            rows: 1 + ticks / rec.every.max(1),
            metered_ticks: if rec.vehicle.is_some() { ticks + 1 } else { 0 },
            streamed,
            record_every: rec.every,
        }
    }

    /// Checks the memory the run's recording will hold against `solver.max_memory_MB`, with
    /// the trace `streamed` to disk or held; the error says what to change.
    pub fn check_memory(&self, streamed: bool) -> Result<(), String> {
        let limit = self
            .world
            .get_resource::<super::checks::RunLimits>()
            .map_or(f64::INFINITY, |l| l.max_memory_MB);
        self.recording_plan(streamed).check(limit)
    }

    /// Streams the trace into `file` (an empty file, normally the output folder's temporary
    /// `trace.csv`) as it is recorded, from the row at t = 0 on, instead of holding it; the
    /// run's result then keeps every k-th row for the plots. Call before [`Simulation::run`].
    pub fn stream_trace_to(&mut self, file: std::fs::File) {
        let rows = self.recording_plan(true).rows;
        let mut rec = self.world.resource_mut::<Recorder>();
        let mut sink = TraceSink::new(file, rec.trace.names(), rows);
        // The rows recorded so far (the one at t = 0) go first.
        let held = std::mem::replace(&mut rec.trace, Trace::new(Vec::new()));
        for row in 0..held.len() {
            sink.push_row(held.row(row), held.phase(row));
        }
        rec.trace = Trace::new(held.names().to_vec());
        rec.sink = Some(sink);
    }

    /// The tick loop of a run whose trace is streamed: as [`Simulation::run`]'s, and a trace
    /// that cannot be written (a full disk) ends it, looked at every 4096 ticks.
    pub(super) fn run_streamed(&mut self, total: u64) {
        for tick in 0..total {
            self.tick();
            if self.world.resource::<RunStatus>().error.is_some() {
                break;
            }
            if tick % 4096 == 4095 && self.trace_sink_failed() {
                break;
            }
        }
    }

    /// True when a streamed trace could not be written.
    fn trace_sink_failed(&self) -> bool {
        let rec = self.world.resource::<Recorder>();
        rec.sink.as_ref().is_some_and(TraceSink::failed)
    }
}

/// The trace of a finished run and how its streaming went: the held trace, or the thinned copy
/// of a streamed one.
pub(super) fn finish_trace(rec: Recorder) -> (Trace, Option<StreamedTrace>) {
    match rec.sink {
        Some(sink) => {
            let rows = sink.rows();
            let (thinned, error) = sink.finish();
            let report = StreamedTrace {
                rows,
                error: error.map(|e| e.to_string()),
            };
            (thinned, Some(report))
        }
        None => (rec.trace, None),
    }
}
