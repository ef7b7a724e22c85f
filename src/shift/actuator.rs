//! The open-loop shift actuator: after a shift command it drives the on-coming element's channel
//! with the shift's profile (fill delay, then eq. 3.46).

use super::schedule::ShiftPlan;
use crate::plant::Channels;

/// Starts the open-loop profile of `plan` at `time_s` on `channels`.
pub fn start_open_loop(plan: &ShiftPlan, channels: &mut Channels, time_s: f64) {
    channels.set_signal(plan.actuator.channel, plan.actuator.profile.clone(), time_s);
}
