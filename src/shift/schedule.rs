//! The shift schedule: a shift is commanded when the output speed passes the schedule's speed for
//! the current throttle (thesis sec. 2.3: throttle × output speed).

use super::transmission::{GearId, Shift};
use crate::math::Table1;
use crate::network::FrictionId;
pub use crate::scene::schema::ShiftDirection;
use bevy_ecs::prelude::*;

/// One shift the transmission can make; an entity per shift.
#[derive(Component, Debug, Clone)]
pub struct ShiftPlan {
    /// Position of the shift in the scene's `transmission.shifts`.
    pub index: usize,
    /// Gear shifted from.
    pub from: GearId,
    /// Gear shifted to.
    pub to: GearId,
    /// Friction element that hands over.
    pub off_going: FrictionId,
    /// Friction element that takes over.
    pub on_coming: FrictionId,
    /// Output speed (rad/s) over throttle at which the shift is commanded.
    pub schedule: Table1,
    /// Which side of the line commands the shift.
    pub direction: ShiftDirection,
}

impl ShiftPlan {
    /// The plan of shift `index`.
    pub fn new(index: usize, shift: &Shift) -> Self {
        ShiftPlan {
            index,
            from: shift.from,
            to: shift.to,
            off_going: shift.off_going,
            on_coming: shift.on_coming,
            schedule: shift.schedule.clone(),
            direction: shift.direction,
        }
    }

    /// True when the schedule calls for this shift at this throttle and output speed.
    pub fn due(&self, throttle: f64, output_speed: f64) -> bool {
        let line = self.schedule.eval(throttle);
        match self.direction {
            ShiftDirection::Up => output_speed >= line,
            ShiftDirection::Down => output_speed <= line,
        }
    }
}

/// A shift was commanded.
#[derive(Message, Debug, Clone)]
pub struct ShiftCommand {
    /// The shift's entity.
    pub shift: Entity,
    /// Command time, s.
    pub time_s: f64,
}
