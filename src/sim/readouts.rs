//! The plant's boundary in the ECS: every member, friction element and force element is an entity
//! with its name and its typed id ([`PartHandle`]). A part that some use reads carries a
//! [`Readout`], a component written after every plant step (and when the world is built): a use
//! asks for it when it spawns (`SpawnCtx::read_member`, `read_friction`, `read_force`), so a part
//! nobody reads costs nothing per tick, and a part nobody asked for has no readout to go stale.
//! The channels' commands and values are in [`super::PlantReadings`], by channel id. Controllers
//! read these, never the plant.
//!
//! A readout's payload is typed by what the part is ([`MemberReadout`], [`FrictionReadout`],
//! [`ForceReadout`]).

use crate::network::{ForceId, FrictionId, FrictionMode, MemberId};
use bevy_ecs::prelude::*;

/// A part's name, on every part entity.
#[derive(Component, Debug, Clone)]
pub struct PartName(pub String);

/// What a part entity stands for in the plant.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub enum PartHandle {
    /// A member (rotating, or a translating body).
    Member(MemberId),
    /// A friction element.
    Friction(FrictionId),
    /// A force element.
    Force(ForceId),
}

/// What a part entity reads at the end of the last plant step.
#[derive(Component, Debug, Clone, PartialEq)]
pub enum Readout {
    /// A member's.
    Member(MemberId, MemberReadout),
    /// A friction element's.
    Friction(FrictionId, FrictionReadout),
    /// A force element's.
    Force(ForceId, ForceReadout),
}

impl Readout {
    /// The readout of a member, if this is one.
    pub fn member(&self) -> Option<&MemberReadout> {
        match self {
            Readout::Member(_, r) => Some(r),
            _ => None,
        }
    }

    /// The readout of a friction element, if this is one.
    pub fn friction(&self) -> Option<&FrictionReadout> {
        match self {
            Readout::Friction(_, r) => Some(r),
            _ => None,
        }
    }

    /// The readout of a force element, if this is one.
    pub fn force(&self) -> Option<&ForceReadout> {
        match self {
            Readout::Force(_, r) => Some(r),
            _ => None,
        }
    }
}

/// A member's state at the end of the last plant step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MemberReadout {
    /// Speed, rad/s (m/s for a body).
    pub speed: f64,
    /// Acceleration, rad/s² (m/s² for a body).
    pub accel: f64,
}

/// A friction element's state at the end of the last plant step.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(non_snake_case)] // fields carry their units
pub struct FrictionReadout {
    /// Torque it transmits from its member a to member b, N·m.
    pub torque_Nm: f64,
    /// Slip ω_a − ω_b, rad/s.
    pub slip_rad_s: f64,
    /// Its mode.
    pub mode: FrictionMode,
}

impl Default for FrictionReadout {
    fn default() -> Self {
        FrictionReadout {
            torque_Nm: 0.0,
            slip_rad_s: 0.0,
            mode: FrictionMode::Free,
        }
    }
}

impl FrictionReadout {
    /// True while the element is locked.
    pub fn locked(&self) -> bool {
        self.mode == FrictionMode::Locked
    }
}

/// A force element's reported quantities at the end of the last plant step, in the order of its
/// `output_names` (`engine_torque_Nm`, ...).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ForceReadout {
    /// The values, with units as their names say.
    pub values: Vec<f64>,
}
