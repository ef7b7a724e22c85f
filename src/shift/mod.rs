//! Shift logic: the transmission (gears, shifts) as the scene resolves it, the shift schedule that
//! commands shifts, the phase state machine that follows the network's events through a shift
//! (one [`ShiftStage`] type for it and for every controller), the control kinds that drive shifts
//! and run beside them, and the core's open-loop actuators.

pub mod actuator;
pub mod control;
pub mod phase;
pub mod schedule;
pub mod transmission;

pub use control::{
    Attach, Control, Controllers, PartEntities, ResolveCtx, ShiftStrategies, SpawnCtx,
};
pub use phase::{Phase, PhaseInterval, ShiftRecord, ShiftStage, ShiftState};
pub use schedule::{ShiftCommand, ShiftDirection, ShiftPlan};
pub use transmission::{Gear, GearId, Shift, Transmission};
