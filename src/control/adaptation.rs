//! Shift-to-shift adaptation of the torque-sensor upshift controller (issue 15 item 4), as
//! production transmission controllers adapt their fill and feedforward once per shift.
//!
//! After each shift under fill control the controller's [`ShiftObservation`] says when the
//! on-coming element was seen to begin carrying torque, what the controller's own actuator model
//! said the pressure was then, and how much the correcting PIDs added to the feedforward. From
//! these the adaptive values of the next shift are computed:
//!
//! * **Kiss pressure** (the fill's hold `p_kiss − margin` and the feedforward's zero-torque
//!   command both follow it). The measured quantity is the delay `d = t_onset − t_plan` from the
//!   planned torque-phase start (command + `torque_phase_at_s`) to the onset: positive when the
//!   fill left the element short of its kiss point (it engages late, after the feedforward has
//!   lifted the pressure), negative when it engaged before the plan (an overfill: torque
//!   transfer during the fill, the tie-up of the fill). The delay is turned into a pressure
//!   through the controller's actuator model, stepped with the commands it sent: the model's
//!   output at the onset, `p̂(t_plan + d)` (at the middle of the tick the stage turned in), is
//!   the pressure at which the element began to carry torque, an estimate of the kiss point.
//!   This needs a model that predicts the fill's pressure, a lag whose fill time the controller
//!   computes; a model given its fill time (`fill_time_s`, a piston filling through an orifice)
//!   does not, and gives no step. The update moves the belief a fraction `rate` of
//!   the way there, limited to `max_step_Pa` a shift:
//!
//!   `p_kiss ← p_kiss + clamp(rate·(p̂(t_onset) − p_kiss), ±max_step_Pa)`.
//!
//!   With a correct model the error `e = p_kiss − p_true` shrinks by `(1 − rate)` a shift; the
//!   model's own bias (a lag or an onset seen a tick late) sets the floor it converges to.
//!
//! * **Feedforward gains**, per phase: the torque gain `g` the feedforward divides by
//!   (`T_c = T_des/g`, the gear's static gain: −1.33 and 1.67 for the 45RFE's clutch 2). Over
//!   the phase's ticks the controller has the clutch torque its own models give, `x = (p̂ −
//!   p_kiss)/(∂p/∂T_c)` (the actuator model's output above the kiss belief through the friction
//!   law), and the measured output torque's change `y` (torque phase: from its value at the
//!   onset; inertia phase: the torque itself). The least-squares gain `ĝ = Σxy / Σx²` is the one
//!   that best explains what the sensor saw by what the clutch was made to carry: the ratio of
//!   achieved to feedforward-predicted torque. The update moves `g` a fraction `rate` of the way
//!   to `ĝ`, `ĝ` limited to `[g/max_ratio, g·max_ratio]`:
//!
//!   `g ← g + rate·(clamp(ĝ) − g)`.
//!
//!   Where the estimate measures the plant and not the controller, the update's fixed point is
//!   the plant's gain, not wherever the PID stops correcting: so in the 45RFE's inertia phase
//!   (`ĝ` = 1.653 against the lever's 1.67, whatever `g`). In its torque phase, 0.2 s long, the
//!   drive shaft and the moving average delay the measured torque against the modelled clutch
//!   torque, `ĝ` comes out at −1.07 against −1.33 and follows `g`: adapting it drives the gain
//!   away, so the study adapts the inertia phase's gain only (docs/adaptation.md). A kiss error biases
//!   `x` (the pressure above the belief is not the pressure above the kiss point), so the gains
//!   adapt only in shifts whose kiss error was within `gate_Pa`: the fill is learnt first, and
//!   the two laws do not chase one error. The PID's share of the command, `1 + Σ(u − u_ff) /
//!   Σ(u_ff − p_kiss)`, is reported beside it ([`feedforward_ratio`]); it is not used, as it
//!   reads the plant's dynamics (the drive shaft's compliance, the inertia torques) as a gain
//!   error and, used as one, drives the gains away without end (docs/adaptation.md).
//!
//! Every function here is plain arithmetic on its arguments: the same observations give the same
//! values, bit for bit.

#![allow(non_snake_case)] // field names carry their units (`_Pa`, `_s`)

use super::upshift::{CorrectionSums, ShiftObservation};
use serde::{Deserialize, Serialize};

/// Learning rates and limits of the kiss-pressure adaptation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KissGains {
    /// Fraction of the measured kiss error taken per shift, in (0, 1]. 0.5 halves the error a
    /// shift (30 % off is within 1 % after six shifts) and halves the effect of one shift's
    /// bad measurement (a noisy onset), the usual compromise of per-shift fill adaptation.
    #[serde(default = "half")]
    pub rate: f64,
    /// Largest step of the belief in one shift, Pa (> 0): one outlier shift cannot move the
    /// fill far.
    #[serde(default = "default_max_step")]
    pub max_step_Pa: f64,
}

/// Learning rate and limits of the feedforward-gain adaptation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedforwardGains {
    /// Fraction of the way from the gain to the shift's least-squares estimate taken per shift,
    /// in (0, 1] (0.5: half the difference, so one shift's noisy estimate moves it half as far).
    #[serde(default = "half")]
    pub rate: f64,
    /// The gain adapts only in a shift whose kiss step (before the rate) was at most this, Pa.
    #[serde(default = "default_gate")]
    pub gate_Pa: f64,
    /// Largest ratio of a shift's estimate to the present gain (and smallest, its inverse), > 1:
    /// the estimate is limited to `[g/max_ratio, g·max_ratio]` before the rate.
    #[serde(default = "default_max_ratio")]
    pub max_ratio: f64,
}

fn half() -> f64 {
    0.5
}
fn default_max_step() -> f64 {
    50_000.0
}
fn default_gate() -> f64 {
    5_000.0
}
fn default_max_ratio() -> f64 {
    1.25
}

impl Default for KissGains {
    fn default() -> Self {
        KissGains {
            rate: half(),
            max_step_Pa: default_max_step(),
        }
    }
}

impl Default for FeedforwardGains {
    fn default() -> Self {
        FeedforwardGains {
            rate: half(),
            gate_Pa: default_gate(),
            max_ratio: default_max_ratio(),
        }
    }
}

impl KissGains {
    /// Checks the rates and limits; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rate > 0.0 && self.rate <= 1.0) {
            return Err(format!("kiss.rate must lie in (0, 1], got {}", self.rate));
        }
        if !(self.max_step_Pa > 0.0 && self.max_step_Pa.is_finite()) {
            return Err(format!(
                "kiss.max_step_Pa must be a positive pressure, got {}",
                self.max_step_Pa
            ));
        }
        Ok(())
    }
}

impl FeedforwardGains {
    /// Checks the rates and limits; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rate > 0.0 && self.rate <= 1.0) {
            return Err(format!(
                "feedforward.rate must lie in (0, 1], got {}",
                self.rate
            ));
        }
        if !(self.gate_Pa >= 0.0 && self.gate_Pa.is_finite()) {
            return Err(format!(
                "feedforward.gate_Pa must be a pressure >= 0, got {}",
                self.gate_Pa
            ));
        }
        if !(self.max_ratio > 1.0 && self.max_ratio.is_finite()) {
            return Err(format!(
                "feedforward.max_ratio must be finite and > 1, got {}",
                self.max_ratio
            ));
        }
        Ok(())
    }
}

/// The kiss-pressure step of one shift, Pa: `clamp(rate·(p̂(t_onset) − p_kiss), ±max_step)`,
/// with the error before the rate; `None` when the shift shows no onset, or when the model does
/// not predict the fill's pressure (a given fill time: then `p̂` at the onset is no measure of
/// the kiss point).
pub fn kiss_step(o: &ShiftObservation, g: &KissGains) -> Option<KissStep> {
    let estimate = o.modelled_pressure_at_onset_Pa;
    if !(estimate.is_finite() && o.onset_s.is_finite() && o.model_predicts_fill) {
        return None;
    }
    let error = estimate - o.kiss_belief_Pa;
    Some(KissStep {
        estimate_Pa: estimate,
        error_Pa: error,
        step_Pa: (g.rate * error).clamp(-g.max_step_Pa, g.max_step_Pa),
    })
}

/// One shift's kiss-pressure measurement and step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KissStep {
    /// The model's pressure at the onset: the kiss point as measured, Pa.
    pub estimate_Pa: f64,
    /// Estimate minus belief, Pa.
    pub error_Pa: f64,
    /// The step applied to the belief, Pa.
    pub step_Pa: f64,
}

/// The ratio of the pressure above the kiss point the plant took to what the feedforward gave
/// in one phase, `1 + Σ(u − u_ff)/Σ(u_ff − p_kiss)`; `None` without ticks or with a
/// feedforward that never left the kiss point.
pub fn feedforward_ratio(s: &CorrectionSums) -> Option<f64> {
    (s.ticks > 0 && s.feedforward_above_kiss_Pa > 0.0)
        .then(|| 1.0 + s.correction_Pa / s.feedforward_above_kiss_Pa)
        .filter(|r| r.is_finite())
}

/// The torque gain a phase's sums measure, `Σxy / Σx²` (output torque per N·m of modelled
/// clutch torque); `None` when the clutch was modelled carrying no torque.
pub fn torque_gain_estimate(s: &CorrectionSums) -> Option<f64> {
    (s.clutch_torque_sq_Nm2 > 0.0)
        .then(|| s.clutch_times_output_Nm2 / s.clutch_torque_sq_Nm2)
        .filter(|g| g.is_finite())
}

/// The next torque gain of a phase: `g + rate·(ĝ − g)` with `ĝ` limited to
/// `[g/max_ratio, g·max_ratio]`; `g` itself when the gain is not measured, has the other sign,
/// or the shift's kiss error exceeded the gate.
pub fn next_gain(g: f64, estimate: Option<f64>, kiss_error_Pa: f64, f: &FeedforwardGains) -> f64 {
    match estimate {
        Some(e) if e * g > 0.0 && kiss_error_Pa.abs() <= f.gate_Pa => {
            let (a, b) = (g / f.max_ratio, g * f.max_ratio);
            let e = e.clamp(a.min(b), a.max(b));
            g + f.rate * (e - g)
        }
        _ => g,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(estimate: f64, belief: f64) -> ShiftObservation {
        ShiftObservation {
            command_s: 1.0,
            planned_torque_phase_s: 1.135,
            onset_s: 1.2,
            modelled_pressure_at_onset_Pa: estimate,
            kiss_belief_Pa: belief,
            fill_time_s: 0.05,
            model_predicts_fill: true,
            torque_phase: CorrectionSums::default(),
            inertia_phase: CorrectionSums::default(),
        }
    }

    #[test]
    fn the_kiss_step_is_the_rate_times_the_error_within_the_limit() {
        let g = KissGains {
            rate: 0.5,
            max_step_Pa: 20_000.0,
        };
        let s = kiss_step(&obs(145_000.0, 130_000.0), &g).unwrap();
        assert_eq!((s.error_Pa, s.step_Pa), (15_000.0, 7_500.0));
        let s = kiss_step(&obs(145_000.0, 101_500.0), &g).unwrap();
        assert_eq!(s.step_Pa, 20_000.0, "limited");
        let s = kiss_step(&obs(145_000.0, 188_500.0), &g).unwrap();
        assert_eq!(s.step_Pa, -20_000.0, "limited both ways");
        let mut none = obs(145_000.0, 100_000.0);
        none.onset_s = f64::NAN;
        assert!(kiss_step(&none, &g).is_none());
    }

    #[test]
    fn the_gain_moves_towards_the_measured_one_only_once_the_fill_is_learnt() {
        let f = FeedforwardGains::default();
        // y = 1.5·x exactly: the measured gain is 1.5.
        let mut sums = CorrectionSums::default();
        for x in [100.0, 200.0, 300.0] {
            sums.clutch_torque_sq_Nm2 += x * x;
            sums.clutch_times_output_Nm2 += x * 1.5 * x;
        }
        let e = torque_gain_estimate(&sums).unwrap();
        assert!((e - 1.5).abs() < 1e-12);
        assert!((next_gain(1.67, Some(e), 0.0, &f) - (1.67 + 0.5 * (1.5 - 1.67))).abs() < 1e-12);
        assert_eq!(next_gain(1.67, Some(e), 6000.0, &f), 1.67, "gated");
        assert_eq!(next_gain(1.67, None, 0.0, &f), 1.67);
        assert_eq!(next_gain(1.67, Some(-1.0), 0.0, &f), 1.67, "other sign");
        // Limited to max_ratio, either sign.
        assert!((next_gain(1.0, Some(4.0), 0.0, &f) - (1.0 + 0.5 * 0.25)).abs() < 1e-12);
        assert!((next_gain(-1.0, Some(-0.1), 0.0, &f) - (-1.0 + 0.5 * 0.2)).abs() < 1e-12);
        assert!(torque_gain_estimate(&CorrectionSums::default()).is_none());
        // The PID's share, reported beside it.
        let share = CorrectionSums {
            feedforward_above_kiss_Pa: 1000.0,
            correction_Pa: 210.0,
            ..CorrectionSums::default()
        };
        assert!(
            (feedforward_ratio(&CorrectionSums { ticks: 1, ..share }).unwrap() - 1.21).abs()
                < 1e-12
        );
    }
}
