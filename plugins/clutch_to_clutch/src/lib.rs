//! A shiftlab plugin crate: clutch-to-clutch upshifts with a torque-sensor closed loop on the
//! off-going clutch ([`upshift::ClutchToClutch`], scenes write `ClutchToClutch(...)` as a shift's
//! actuator), power-on downshifts with engine-speed matching ([`downshift::PowerOnDownshift`],
//! `PowerOnDownshift(...)`), and the shift-quality monitor ([`quality::ShiftQualityMonitor`],
//! `ShiftQuality()` in a scene's controllers). The core never names any of them: a runner adds
//! [`ClutchToClutchPlugin`] to its [`shiftlab::App`].
//!
//! [`quality`] measures every shift of a run (phase times, jerk integral eq. 4.1, clutch energy
//! eq. 4.2, flare, tie-up, speed matching and the energy residual over the shift) into the
//! `shift_quality` section of `summary.json` and `shift_quality.md`.

pub mod common;
pub mod downshift;
pub mod quality;
pub mod upshift;

/// The plugin: both strategies, the monitor, its summary section and its report.
pub struct ClutchToClutchPlugin;

impl shiftlab::Plugin for ClutchToClutchPlugin {
    fn build(&self, app: &mut shiftlab::App) {
        app.add_shift_strategy::<upshift::ClutchToClutch>()
            .add_shift_strategy::<downshift::PowerOnDownshift>()
            .add_controller::<quality::ShiftQualityMonitor>()
            .add_summary_section(quality::ShiftQualitySection)
            .add_report(quality::ShiftQualityReport);
    }

    fn name(&self) -> &'static str {
        "clutch_to_clutch"
    }
}

/// The core with this plugin.
pub fn app() -> shiftlab::App {
    shiftlab::App::new().with(ClutchToClutchPlugin)
}
