//! Channel dynamics: actuator models between a channel's source (the command, after its limits)
//! and the value the parts see. A model has continuous states of its own, integrated with the
//! plant's; the core's is the first-order lag of thesis eq. 4.5, and a plugin adds others (a
//! second-order pressure response, a hydraulic actuator) by implementing [`ChannelDynamics`].

mod kind;
pub use kind::FirstOrderLagSpec;

use std::fmt::Debug;

/// The dynamics of one channel: states `x`, driven by the command `u` (the channel's limited
/// source value), and the output `y(x)` that the parts read as the channel's value.
pub trait ChannelDynamics: Debug + Send + Sync {
    /// Names of its states, relative to the channel (`"lag"`); their count is the length of the
    /// state slices handed to the other methods.
    fn state_names(&self) -> Vec<String>;

    /// Number of states (the length of [`state_names`](ChannelDynamics::state_names)).
    fn state_count(&self) -> usize {
        self.state_names().len()
    }

    /// Writes the states at rest at command `command` (the output then equals the command).
    fn initial_state(&self, command: f64, out: &mut [f64]);

    /// Writes the derivatives of the states `state` under command `command` into `dstate`.
    fn derivatives(&self, command: f64, state: &[f64], dstate: &mut [f64]);

    /// The channel value the parts see, from the states.
    fn output(&self, state: &[f64]) -> f64;

    /// A boxed copy (channels are cloned with their dynamics).
    fn clone_box(&self) -> Box<dyn ChannelDynamics>;
}

impl Clone for Box<dyn ChannelDynamics> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// First-order lag (thesis eq. 4.5): `ẏ = (u − y) / τ`, output y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    /// Time constant τ, s (> 0).
    pub time_constant_s: f64,
}

impl ChannelDynamics for FirstOrderLag {
    fn state_names(&self) -> Vec<String> {
        vec!["lag".into()]
    }

    fn state_count(&self) -> usize {
        1
    }

    fn initial_state(&self, command: f64, out: &mut [f64]) {
        out[0] = command;
    }

    #[inline]
    fn derivatives(&self, command: f64, state: &[f64], dstate: &mut [f64]) {
        dstate[0] = (command - state[0]) / self.time_constant_s;
    }

    #[inline]
    fn output(&self, state: &[f64]) -> f64 {
        state[0]
    }

    fn clone_box(&self) -> Box<dyn ChannelDynamics> {
        Box::new(*self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_first_order_lag_rests_at_its_command_and_moves_toward_a_new_one() {
        let lag = FirstOrderLag {
            time_constant_s: 0.05,
        };
        let mut x = [0.0];
        lag.initial_state(3.0, &mut x);
        assert_eq!(lag.output(&x), 3.0);
        let mut dx = [f64::NAN];
        lag.derivatives(3.0, &x, &mut dx);
        assert_eq!(dx[0], 0.0);
        lag.derivatives(4.0, &x, &mut dx);
        assert_eq!(dx[0], (4.0 - 3.0) / 0.05);
        assert_eq!(lag.state_count(), lag.state_names().len());
    }
}
