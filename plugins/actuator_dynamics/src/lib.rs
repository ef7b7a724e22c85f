//! A shiftlab plugin crate: actuator models with states of their own, between the command a
//! controller sets on a channel and the value the parts see, through the core's channel-dynamics
//! opening ([`shiftlab::plant::ChannelDynamics`], [`shiftlab::scene::channel::Dynamics`]).
//!
//! - [`SecondOrderLag`]: a second-order pressure response (a pressure-control valve and the
//!   clutch apply chamber it feeds), `p̈ = ω_n²·(u − p) − 2ζω_n·ṗ`. A scene writes it on a channel
//!   as `dynamics: SecondOrderLag(natural_frequency_hz: 10, damping_ratio: 0.7)`, exactly as it
//!   writes the core's `FirstOrderLag(time_constant_s: 0.45)`.
//!
//! `scenes/jeep_wj_45rfe_1_2_closed_loop_second_order.ron` is the thesis's closed-loop 1-2
//! upshift with the clutch-2 pressure behind this response.

pub mod kind;
pub mod second_order;

pub use kind::SecondOrderLagSpec;
pub use second_order::SecondOrderLag;

/// The plugin: the `SecondOrderLag` channel dynamics kind.
pub struct ActuatorDynamicsPlugin;

impl shiftlab::Plugin for ActuatorDynamicsPlugin {
    fn build(&self, app: &mut shiftlab::App) {
        app.add_channel_dynamics::<SecondOrderLagSpec>();
    }

    fn name(&self) -> &'static str {
        "actuator_dynamics"
    }
}

/// The core with this plugin.
pub fn app() -> shiftlab::App {
    shiftlab::App::new().with(ActuatorDynamicsPlugin)
}
