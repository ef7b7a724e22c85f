//! The open-loop shift actuator: after a shift command it drives each of the shift's channels with
//! its profile (the on-coming element's fill delay, then eq. 3.46; the off-going element's release
//! ramp of a clutch-to-clutch shift).

use super::schedule::ShiftPlan;
use crate::plant::Channels;

/// Starts the open-loop profiles of `plan` at `time_s` on `channels`.
pub fn start_open_loop(plan: &ShiftPlan, channels: &mut Channels, time_s: f64) {
    for p in &plan.profiles {
        channels.set_signal(p.channel, p.profile.clone(), time_s);
    }
}
