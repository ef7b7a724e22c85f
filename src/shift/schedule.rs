//! The shift schedule: a shift is commanded when the output speed passes the schedule's speed for
//! the current throttle (thesis sec. 2.3: throttle × output speed).

use crate::math::Table1;
use crate::plant::{ChannelId, Signal};
pub use crate::scene::schema::ShiftDirection;
use bevy_ecs::prelude::*;

/// One shift the transmission can make; an entity per shift.
#[derive(Component, Debug, Clone)]
pub struct ShiftPlan {
    /// Gear shifted from.
    pub from: String,
    /// Gear shifted to.
    pub to: String,
    /// Friction element that hands over.
    pub off_going: usize,
    /// Friction element that takes over.
    pub on_coming: usize,
    /// Output speed (rad/s) over throttle at which the shift is commanded.
    pub schedule: Table1,
    /// Which side of the line commands the shift.
    pub direction: ShiftDirection,
    /// Channels and profiles the open-loop actuator starts at the command (empty when a plugin's
    /// strategy drives the shift).
    pub profiles: Vec<OpenLoopProfile>,
    /// Name of the plugin strategy that drives the shift, if one does.
    pub strategy: Option<String>,
}

/// Open-loop actuation: at the command the channel follows the profile (time since command).
#[derive(Debug, Clone)]
pub struct OpenLoopProfile {
    /// Channel driven.
    pub channel: ChannelId,
    /// Profile over time since the command.
    pub profile: Signal,
}

/// A shift was commanded.
#[derive(Message, Debug, Clone)]
pub struct ShiftCommand {
    /// The shift's entity.
    pub shift: Entity,
    /// Command time, s.
    pub time_s: f64,
}

impl ShiftPlan {
    /// True when the schedule calls for this shift at this throttle and output speed.
    pub fn due(&self, throttle: f64, output_speed: f64) -> bool {
        let line = self.schedule.eval(throttle);
        match self.direction {
            ShiftDirection::Up => output_speed >= line,
            ShiftDirection::Down => output_speed <= line,
        }
    }
}
