//! Shift logic: the shift schedule that commands shifts, the phase state machine that follows the
//! network's events through a shift, and the open-loop shift actuator.

pub mod actuator;
pub mod phase;
pub mod schedule;
pub mod strategy;

pub use phase::{Phase, ShiftState};
pub use schedule::{ShiftCommand, ShiftDirection, ShiftPlan};
pub use strategy::{Registry, Strategy, Target};
