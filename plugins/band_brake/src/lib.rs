//! A shiftlab plugin crate: band brakes (`BandBrake(...)` in a scene's `parts`), whose capacity
//! depends on the direction the drum turns or is pushed and is self-energising by the capstan
//! relation ([`law`]). It proves the core's part-kind opening: the kind is a serde spec and a
//! builder ([`part::BandBrakeSpec`]) next to its law ([`law::BandBrakeLaw`], a
//! [`shiftlab::plant::FrictionLaw`]), registered by [`BandBrakePlugin`]; the core names neither.
//!
//! Its scene, `scenes/gm_a_body_440t4.ron`, models the THM 440-T4's 1-2 band and reverse band
//! with it.

pub mod law;
pub mod part;

pub use law::BandBrakeLaw;
pub use part::{BandBrakeSpec, Energising};

/// The plugin: the `BandBrake` part kind.
pub struct BandBrakePlugin;

impl shiftlab::Plugin for BandBrakePlugin {
    fn build(&self, app: &mut shiftlab::App) {
        app.add_part::<BandBrakeSpec>();
    }

    fn name(&self) -> &'static str {
        "band_brake"
    }
}

/// The core with this plugin.
pub fn app() -> shiftlab::App {
    shiftlab::App::new().with(BandBrakePlugin)
}
