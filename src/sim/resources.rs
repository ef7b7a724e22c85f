//! Resources of the simulation world.

use crate::network::{MemberId, Plant, PlantEvent, PlantEventKind};
use crate::plant::ChannelId;
use bevy_ecs::prelude::*;

/// The plant (network, state, integrator): the core's, stepped by the Plant stage. Controllers do
/// not use it: they read the part entities' readouts and send channel commands.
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

/// What the TCU's shift logic reads at the start of a tick, and where it reads it (part of
/// [`super::systems::PlantReadings`]).
#[derive(Debug, Clone, Default)]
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
    pub output: MemberId,
    /// Throttle channel.
    pub throttle: ChannelId,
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

/// Whether the run can go on, and what happened in it so far.
#[derive(Resource, Debug, Clone, Default)]
pub struct RunStatus {
    /// The error that stopped the run, if any.
    pub error: Option<String>,
    /// Every event of the network so far.
    pub events: Vec<LoggedEvent>,
}
