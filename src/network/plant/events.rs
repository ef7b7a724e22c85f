//! The events of the network: what a change of a friction element's mode is called, and the
//! events of force elements' guards.

use super::modes::FrictionMode;
use crate::network::{ForceId, FrictionId};

/// What happened to a friction element, or to a force element with guards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantEventKind {
    /// Slip reached zero and the element holds: it locked.
    Lock,
    /// A locked element's torque exceeded its static capacity: it slips.
    BreakLoose,
    /// A one-way clutch stopped driving and freewheels.
    Overrun,
    /// A disengaged element started carrying torque (pressure above kiss point).
    Engage,
    /// An element lost its engagement.
    Release,
    /// Slip went through zero without locking.
    SlipReversal,
    /// A force element's guard crossed zero and its law changed form; the word is the element's
    /// own (a backlash: `contact_forward`, `separation`, ...), and is what the summary lists as
    /// the kind.
    #[serde(untagged)]
    Force(&'static str),
}

/// The element an event happened to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventElement {
    /// A friction element (a mode change).
    Friction(FrictionId),
    /// A force element (a guard of its own crossed zero).
    Force(ForceId),
}

impl EventElement {
    /// The friction element, if it is one.
    pub fn friction(self) -> Option<FrictionId> {
        match self {
            EventElement::Friction(id) => Some(id),
            EventElement::Force(_) => None,
        }
    }
}

/// An event of the network, located in time.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantEvent {
    /// Event time, s.
    pub time_s: f64,
    /// What happened.
    pub kind: PlantEventKind,
    /// The element.
    pub element: EventElement,
    /// Energy dissipated so far by each friction element at the event, J (for per-phase sums).
    pub friction_energy_j: Vec<f64>,
}

/// The events that a change of an element's mode from `old` to `new` is, in order. A one-way
/// clutch is always engaged: it locks and overruns, but never engages or releases.
pub(super) fn transition(
    old: FrictionMode,
    new: FrictionMode,
    one_way: bool,
) -> &'static [PlantEventKind] {
    use FrictionMode::*;
    use PlantEventKind::*;
    match (old, new) {
        (Free, Locked) if one_way => &[Lock],
        (Free, Locked) => &[Engage, Lock],
        (Free, Slipping(_)) => &[Engage],
        (Slipping(_), Locked) => &[Lock],
        (Locked, Free) if one_way => &[Overrun],
        (Locked, Free) => &[BreakLoose, Release],
        (Locked, Slipping(_)) => &[BreakLoose],
        (Slipping(_), Free) => &[Release],
        (Slipping(a), Slipping(b)) if a != b => &[SlipReversal],
        _ => &[],
    }
}
