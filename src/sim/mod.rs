//! The ECS world of one simulation, spawned from a resolved scene: the plant as a resource, an
//! entity per part carrying its readout ([`readouts`]), channel commands as messages
//! ([`commands`]), the per-tick schedule and the run loop. One World per case; a single-threaded
//! executor runs the schedule once per control tick:
//! shift logic → controllers → actuators → plant step (readouts) → phase machine → recorder.
//! [`external`] steps it from outside: a tick at a time, channels set and quantities read.

pub mod checks;
pub mod commands;
mod executor;
pub mod external;
pub mod readouts;
mod recording;
pub mod resources;
pub mod systems;
mod world;

pub use commands::{ChannelCommand, Command};
pub use external::{ExternalError, Quantity};
pub use readouts::{ForceReadout, FrictionReadout, MemberReadout, PartHandle, PartName, Readout};
pub use resources::{Clock, LoggedEvent, RunStatus, Sensors};
pub use systems::PlantReadings;
pub use world::{RunResult, Simulation, TickSet};
