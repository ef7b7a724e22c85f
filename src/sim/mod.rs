//! The ECS world of one simulation: resources, the per-tick schedule and the run loop. One World
//! per case; a single-threaded executor runs the schedule once per control tick:
//! sensors → shift logic → actuators → plant step → phase machine → recorder.

pub mod checks;
mod executor;
mod recording;
pub mod resources;
pub mod systems;
mod world;

pub use resources::{Clock, EventLog, LoggedEvent, PartHandle, PartName, RunStatus, Sensors};
pub use world::{RunResult, Simulation, TickSet};
