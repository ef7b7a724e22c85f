//! The `SecondOrderLag(...)` channel dynamics kind: a channel's
//! `dynamics: SecondOrderLag(natural_frequency_hz: 10, damping_ratio: 0.7)`.

use crate::second_order::SecondOrderLag;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::plant::ChannelDynamics;
use shiftlab::scene::SceneError;
use shiftlab::scene::channel::{Dynamics, DynamicsCtx};
use std::f64::consts::TAU;

/// The highest pole the kind accepts, Hz. Two reasons give about the same number:
/// - the control tick. A TCU's loop, and the scenes' `tick_s`, run at 1 kHz (DESIGN.md, "Time"):
///   commands change once per tick, so a response faster than the tick's Nyquist frequency
///   (500 Hz) is one the controllers cannot see. Such an actuator is "no dynamics" to them; leave
///   `dynamics` out instead.
/// - stiffness. The plant's default integrator is explicit (Dormand–Prince 5(4), stable for
///   |h·λ| ≲ 3.3); a pole at 500 Hz (λ ≈ 3,140 1/s) holds its steps at about 1 ms, one tick, for
///   as long as the run lasts, even while nothing moves. Faster poles would force steps shorter
///   than the tick throughout, for no effect the rest of the scene could notice.
///
/// The bound is absolute (not relative to the scene's `tick_s`) because the dynamics' build does
/// not see the solver settings.
pub const MAX_POLE_HZ: f64 = 500.0;

/// A second-order response between a channel's command and its value (a pressure-control valve
/// and a clutch apply chamber, see [`SecondOrderLag`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "SecondOrderLag", deny_unknown_fields)]
pub struct SecondOrderLagSpec {
    /// Undamped natural frequency f_n = ω_n/2π, Hz (0 < f_n ≤ [`MAX_POLE_HZ`]).
    pub natural_frequency_hz: f64,
    /// Damping ratio ζ (≥ 0: 0 undamped, 1 critical; the faster pole of an overdamped response,
    /// `f_n·(ζ + √(ζ² − 1))`, at most [`MAX_POLE_HZ`]).
    pub damping_ratio: f64,
}

impl Dynamics for SecondOrderLagSpec {
    const KIND: &'static str = "SecondOrderLag";

    fn build(&self, ctx: &DynamicsCtx<'_>) -> Result<Box<dyn ChannelDynamics>, SceneError> {
        let (f, z) = (self.natural_frequency_hz, self.damping_ratio);
        ctx.positive("natural_frequency_hz", f, "natural frequency in Hz")?;
        if f > MAX_POLE_HZ {
            return Err(ctx.err(
                "natural_frequency_hz",
                format!(
                    "expected a natural frequency of at most {MAX_POLE_HZ} Hz, got {f}: a response \
                     faster than the 1 kHz control tick's Nyquist frequency is invisible to the \
                     controllers and only makes the plant stiff; leave `dynamics` out for an \
                     actuator that fast"
                ),
            ));
        }
        if !(z >= 0.0 && z.is_finite()) {
            return Err(ctx.err(
                "damping_ratio",
                format!(
                    "expected a damping ratio of 0 or more (0 undamped, below 1 overshooting, 1 \
                     critical, above 1 creeping), got {z}"
                ),
            ));
        }
        let model = SecondOrderLag::new(f, z);
        let fastest_hz = model.fastest_pole_rad_s() / TAU;
        if fastest_hz > MAX_POLE_HZ {
            // Only an overdamped response gets here: its poles split, one slow and one fast.
            let slow_tau_s = 1.0 / (TAU * f * (z - (z * z - 1.0).sqrt()));
            return Err(ctx.err(
                "damping_ratio",
                format!(
                    "damping ratio {z} at {f} Hz puts the faster pole at {fastest_hz:.4} Hz, above \
                     {MAX_POLE_HZ} Hz (it would make the plant stiff for nothing the controllers \
                     can see); the response is then nearly a first-order lag of the slow pole: use \
                     `FirstOrderLag(time_constant_s: {slow_tau_s:.6})`, or a lower damping ratio"
                ),
            ));
        }
        Ok(Box::new(model))
    }
}
