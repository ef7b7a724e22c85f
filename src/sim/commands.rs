//! Channel commands: how controllers (the core's and plugins') act on the plant. A controller
//! writes them as messages in its tick; the Actuators stage applies them, in the order they were
//! written, after starting the open-loop profiles of the tick's shift commands, and consumes them.

use crate::plant::{ChannelId, Signal};
use bevy_ecs::message::Message;

/// What a channel is set to.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// A value held from this tick on (a controller's output).
    Hold(f64),
    /// A signal of the time since `from_s` (an open-loop profile).
    Follow {
        /// The signal.
        signal: Signal,
        /// When its time starts, s.
        from_s: f64,
    },
}

/// A command for one channel.
#[derive(Message, Debug, Clone, PartialEq)]
pub struct ChannelCommand {
    /// The channel.
    pub channel: ChannelId,
    /// What it is set to.
    pub command: Command,
}

impl ChannelCommand {
    /// Hold `value` on `channel`.
    pub fn hold(channel: ChannelId, value: f64) -> Self {
        ChannelCommand {
            channel,
            command: Command::Hold(value),
        }
    }

    /// Let `signal` drive `channel`, its time starting at `from_s`.
    pub fn follow(channel: ChannelId, signal: Signal, from_s: f64) -> Self {
        ChannelCommand {
            channel,
            command: Command::Follow { signal, from_s },
        }
    }
}
