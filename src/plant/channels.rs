//! Input channels: the named inputs of the plant (throttle, clutch pressures, spark cut, torques).
//! A channel is driven either by a [`Signal`] of time, evaluated continuously inside the plant step,
//! or by a value that a control system sets once per tick and that is held over the tick.
//! Optional [`ChannelDynamics`] (an actuator: the first-order lag of thesis eq. 4.5, or a
//! plugin's model) stand between the source and the parts and add continuous states to the plant.

use super::dynamics::ChannelDynamics;
use super::signal::Signal;

/// Index of a channel in [`Channels`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelId(pub usize);

/// Where a channel's value comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelSource {
    /// A value set by a system at a control tick and held until the next.
    Held(f64),
    /// A signal of the time since `started_s`.
    Signal { signal: Signal, started_s: f64 },
}

/// One input of the plant. Its name carries its unit (`clutch2_pressure_Pa`, `throttle`).
#[derive(Debug, Clone)]
pub struct Channel {
    /// Name, unique in the scene; also the trace column.
    pub name: String,
    /// What drives it.
    pub source: ChannelSource,
    /// Lower and upper limits applied to the source value (for example line pressure).
    pub limits: (f64, f64),
    /// The actuator between the limited source value (its command) and the value the parts see;
    /// `None`: the channel follows its source at once.
    pub dynamics: Option<Box<dyn ChannelDynamics>>,
}

impl Channel {
    /// The value of the source at `t`, limited, before any dynamics.
    #[inline]
    pub fn source_value(&self, t: f64) -> f64 {
        let raw = match &self.source {
            ChannelSource::Held(v) => *v,
            ChannelSource::Signal { signal, started_s } => signal.eval(t - started_s),
        };
        raw.clamp(self.limits.0, self.limits.1)
    }

    /// The next jump of the source after `t`, for signal sources.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        match &self.source {
            ChannelSource::Held(_) => None,
            ChannelSource::Signal { signal, started_s } => {
                // In the signal's own time a breakpoint can round to `t` itself when shifted
                // back to plant time; ask again past it, or the plant would stop there forever.
                let mut local = t - started_s;
                loop {
                    let x = signal.next_breakpoint(local)?;
                    if x + started_s > t {
                        return Some(x + started_s);
                    }
                    local = x;
                }
            }
        }
    }
}

/// All input channels of a plant.
#[derive(Debug, Clone, Default)]
pub struct Channels {
    channels: Vec<Channel>,
    /// Counts the changes systems made to the sources (see [`Channels::revision`]).
    revision: u64,
}

impl Channels {
    /// Adds a channel and returns its id.
    pub fn add(&mut self, channel: Channel) -> ChannelId {
        self.channels.push(channel);
        ChannelId(self.channels.len() - 1)
    }

    /// The id of the channel with this name.
    pub fn find(&self, name: &str) -> Option<ChannelId> {
        self.channels
            .iter()
            .position(|c| c.name == name)
            .map(ChannelId)
    }

    /// The channel with this id.
    pub fn get(&self, id: ChannelId) -> &Channel {
        &self.channels[id.0]
    }

    /// The dynamics of the channel with this id, if it has any.
    #[inline]
    pub fn dynamics(&self, id: ChannelId) -> Option<&dyn ChannelDynamics> {
        self.channels[id.0].dynamics.as_deref()
    }

    /// Sets a held value (a controller's output for the coming tick).
    pub fn set_held(&mut self, id: ChannelId, value: f64) {
        let source = &mut self.channels[id.0].source;
        // Holding the same value again is no change: the plant may go on with a step it took.
        if !matches!(source, ChannelSource::Held(v) if v.to_bits() == value.to_bits()) {
            *source = ChannelSource::Held(value);
            self.revision += 1;
        }
    }

    /// Lets a signal drive the channel from time `started_s` on (an actuator's profile).
    pub fn set_signal(&mut self, id: ChannelId, signal: Signal, started_s: f64) {
        self.channels[id.0].source = ChannelSource::Signal { signal, started_s };
        self.revision += 1;
    }

    /// A number that grows whenever a source is set to something new: the plant compares it
    /// between ticks to know whether the inputs it integrated with still hold.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// All channels, in id order.
    pub fn iter(&self) -> impl Iterator<Item = &Channel> {
        self.channels.iter()
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// True when there is no channel.
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// The earliest breakpoint of any channel's signal after `t`.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.channels
            .iter()
            .filter_map(|c| c.next_breakpoint(t))
            .reduce(f64::min)
    }
}
