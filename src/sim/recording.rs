//! The recording side of a [`Simulation`]: what it will hold in memory (checked before the run)
//! and streaming its trace to a sink instead of holding it.

use super::resources::{Clock, RunStatus};
use super::systems::PlantReadings;
use super::world::Simulation;
use crate::record::budget::RecordingPlan;
use crate::record::{Recording, RowSink};

impl Simulation {
    /// What the run will record: the trace's width and rows, the ticks the quality meter
    /// samples, and whether the rows are `streamed` (to a sink rather than held).
    pub fn recording_plan(&self, streamed: bool) -> RecordingPlan {
        let ticks = self.world.resource::<Clock>().total_ticks();
        let rec = self.world.resource::<Recording>();
        let readings = self.world.resource::<PlantReadings>();
        RecordingPlan {
            width: rec.names().len(),
            // The row at t = 0 and one every `every` ticks (none after it without a trace).
            rows: 1 + ticks / rec.every(),
            metered_ticks: if readings.columns.vehicle.is_some() {
                ticks + 1
            } else {
                0
            },
            streamed,
            record_every: rec.every(),
        }
    }

    /// The recording's column names, `time_s` first.
    pub fn column_names(&self) -> &[String] {
        self.world.resource::<Recording>().names()
    }

    /// Checks the memory the run's recording will hold, with its rows `streamed` or held,
    /// against `solver.max_memory_MB`; the error says what to change.
    pub fn check_memory(&self, streamed: bool) -> Result<(), String> {
        let limit = self
            .world
            .get_resource::<super::checks::RunLimits>()
            .map_or(f64::INFINITY, |l| l.max_memory_MB);
        self.recording_plan(streamed).check(limit)
    }

    /// Streams the trace into `sink` as it is recorded, from the row at t = 0 on, instead of
    /// holding it; the run's result then holds the rows the sink kept. Call before
    /// [`Simulation::run`].
    pub fn stream_trace_to(&mut self, sink: Box<dyn RowSink>) {
        self.world.resource_mut::<Recording>().stream_to(sink);
    }

    /// The tick loop of a run whose trace is streamed: as [`Simulation::run`]'s, and a sink that
    /// can take no more rows (a full disk) ends it, looked at every 4096 ticks.
    pub(super) fn run_streamed(&mut self, total: u64) {
        for tick in 0..total {
            self.tick();
            if self.world.resource::<RunStatus>().error.is_some() {
                break;
            }
            if tick % 4096 == 4095 && self.world.resource::<Recording>().sink_failed() {
                break;
            }
        }
    }
}
