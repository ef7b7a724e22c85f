//! Resources and components of the simulation world.

use crate::network::{Plant, PlantEvent, PlantEventKind};
use crate::output::Trace;
use bevy_ecs::prelude::*;

/// The plant (network, state, integrator) as a resource.
#[derive(Resource, Debug)]
pub struct PlantRes(pub Plant);

/// Simulated time.
#[derive(Resource, Debug, Clone, Copy)]
pub struct Clock {
    /// Ticks done.
    pub tick: u64,
    /// Control tick, s.
    pub tick_s: f64,
    /// Run length, s.
    pub duration_s: f64,
}

impl Clock {
    /// Time at the start of the current tick, s.
    pub fn now(&self) -> f64 {
        self.tick as f64 * self.tick_s
    }

    /// Number of ticks in the run.
    pub fn total_ticks(&self) -> u64 {
        (self.duration_s / self.tick_s).round() as u64
    }
}

/// What the TCU's sensors read at the start of a tick, and where they read it.
#[derive(Resource, Debug, Clone, Default)]
pub struct Sensors {
    /// Which member and channel the sensors read (none in a scene without a transmission).
    pub io: Option<TransmissionIo>,
    /// Time of the reading (the start of the tick), s.
    pub time_s: f64,
    /// Output-shaft speed, rad/s.
    pub output_speed: f64,
    /// Throttle seen by the shift schedule (0..1).
    pub throttle: f64,
}

/// Which member and channel the shift logic reads.
#[derive(Debug, Clone, Copy)]
pub struct TransmissionIo {
    /// Output-shaft member.
    pub output: usize,
    /// Throttle channel.
    pub throttle: crate::plant::ChannelId,
}

/// A part's name, on every part entity.
#[derive(Component, Debug, Clone)]
pub struct PartName(pub String);

/// Where a part entity's model lives in the compiled plant.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub enum PartHandle {
    /// A member (index into the network's members).
    Member(usize),
    /// A force element.
    Force(usize),
    /// A friction element.
    Friction(usize),
}

/// A network event, as a message for the systems after the plant step.
#[derive(Message, Debug, Clone)]
pub struct NetworkEvent(pub PlantEvent);

/// An event as the summary lists it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LoggedEvent {
    /// Event time, s.
    pub time_s: f64,
    /// What happened.
    pub kind: PlantEventKind,
    /// The friction element's name.
    pub element: String,
}

/// All events of the run.
#[derive(Resource, Debug, Clone, Default)]
pub struct EventLog(pub Vec<LoggedEvent>);

/// Whether the run can go on.
#[derive(Resource, Debug, Clone, Default)]
pub struct RunStatus {
    /// The error that stopped the run, if any.
    pub error: Option<String>,
}

/// A closed-loop shift controller on a shift's entity, with where it reads and writes.
#[derive(Component, Debug)]
pub struct UpshiftControl {
    /// The controller.
    pub controller: crate::control::UpshiftController,
    /// Pressure channel of the on-coming clutch.
    pub pressure: crate::plant::ChannelId,
    /// Spark-cut channel, if the controller cuts spark.
    pub spark: Option<crate::plant::ChannelId>,
    /// Throttle-reduction channel, if the controller reduces throttle.
    pub throttle: Option<crate::plant::ChannelId>,
    /// Index of the measured torque among the plant's outputs.
    pub sensor_output: usize,
    /// The on-coming friction element (its slip drives the engine controllers).
    pub on_coming: usize,
    /// First of this controller's five columns in [`ControlColumns`].
    pub first_column: usize,
}

/// Trace columns that controllers fill each tick (reference torque, commands).
#[derive(Resource, Debug, Clone, Default)]
pub struct ControlColumns {
    /// Column names, with units.
    pub names: Vec<String>,
    /// Values of the current tick.
    pub values: Vec<f64>,
}

/// The trace being recorded and how to fill a row.
#[derive(Resource, Debug)]
pub struct Recorder {
    /// The trace.
    pub trace: Trace,
    /// Record every this many ticks.
    pub every: u64,
    /// Index of the engine, turbine, output members, output-torque output and vehicle body.
    pub engine: Option<usize>,
    pub turbine: Option<usize>,
    pub output: Option<usize>,
    pub output_torque: Option<usize>,
    pub vehicle: Option<usize>,
    /// Acceleration and time of the previous row, for jerk.
    pub previous_accel: Option<(f64, f64)>,
    /// Ticks seen (rows are recorded every `every` ticks).
    pub ticks: u64,
    /// Row buffer.
    pub row: Vec<f64>,
    /// Output buffer.
    pub outputs: Vec<f64>,
    /// Where the rows go instead of `trace` when the trace is streamed to disk.
    pub sink: Option<crate::output::trace_sink::TraceSink>,
}
