//! A shiftlab plugin crate: clutch-to-clutch upshifts with a torque-sensor closed loop on the
//! off-going clutch ([`upshift::ClutchToClutch`], scenes name it `"clutch_to_clutch"`) and power-on
//! downshifts with engine-speed matching ([`downshift::PowerOnDownshift`],
//! `"power_on_downshift"`). The core crate never names either: a runner registers them with
//! [`register`] and builds its worlds with `Simulation::with_registry`.
//!
//! [`quality`] measures every shift of a run (phase times, jerk integral eq. 4.1, clutch energy
//! eq. 4.2, flare, tie-up, speed matching and the energy residual over the shift).

pub mod common;
pub mod downshift;
pub mod quality;
pub mod upshift;

use shiftlab::shift::Registry;

/// Adds this crate's strategies to `registry`.
pub fn register(registry: &mut Registry) {
    registry.register(upshift::ClutchToClutch);
    registry.register(downshift::PowerOnDownshift);
}

/// A registry with this crate's strategies.
pub fn registry() -> Registry {
    let mut r = Registry::new();
    register(&mut r);
    r
}
