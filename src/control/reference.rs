//! Per-phase torque reference signals of the closed-loop upshift (thesis ch. 4.3.1).
//!
//! Each upshift phase gets its own ramp-shaped reference `T_des:ds` for the pressure
//! controller (error eq. 4.3). A ramp starts at the *measured* output-shaft torque at the
//! phase onset, "to avoid abrupt changes in the control signal", and then moves with a
//! designed slope:
//!
//! * torque phase: a downward ramp, steep enough not to prolong the phase;
//! * inertia phase: a ramp from the measured torque towards the torque level of second
//!   gear, where it stops ([`Ramp::towards`]).
//!
//! With measurement noise the start value should be the five-sample moving average of
//! the torque signal (ch. 4.3.2, [`crate::control::filters::MovingAverage`]).

use schemars::JsonSchema;

use serde::{Deserialize, Serialize};

/// Linear reference `r(t) = start_value + slope_per_s·(t − start_s)` for `t ≥ start_s`,
/// optionally stopping at `target`.
///
/// Before `start_s` the ramp holds `start_value`, so evaluating a sample early (timing
/// jitter at the phase switch) never extrapolates backwards. When a `target` is given
/// the ramp stops there once it reaches it and holds it afterwards; a target lying
/// behind the ramp's direction of travel (or a zero slope) is never reached and has no
/// effect — use [`Ramp::towards`] to get the direction from the target instead.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Ramp {
    /// Phase onset time \[s\].
    pub start_s: f64,
    /// Value at the onset, normally the (filtered) measured torque \[N·m\].
    pub start_value: f64,
    /// Signed slope \[N·m/s\] (negative in the torque phase).
    pub slope_per_s: f64,
    /// Level at which the ramp stops \[N·m\], if any.
    #[serde(default)]
    pub target: Option<f64>,
}

impl Ramp {
    /// An unbounded ramp with a signed slope (torque phase).
    pub fn new(start_s: f64, start_value: f64, slope_per_s: f64) -> Self {
        Self {
            start_s,
            start_value,
            slope_per_s,
            target: None,
        }
    }

    /// A ramp from `start_value` towards `target` at rate `|rate_per_s|`, stopping there
    /// (inertia phase: from the measured torque to the second-gear level). The slope's
    /// sign follows from the target, so a noisy start value on either side of the target
    /// still gives a ramp that converges to it.
    pub fn towards(start_s: f64, start_value: f64, rate_per_s: f64, target: f64) -> Self {
        let slope = if target >= start_value {
            rate_per_s.abs()
        } else {
            -rate_per_s.abs()
        };
        Self {
            start_s,
            start_value,
            slope_per_s: slope,
            target: Some(target),
        }
    }

    /// Reference value at time `t_s` \[s\], in the unit of `start_value` (N·m).
    pub fn value(&self, t_s: f64) -> f64 {
        let elapsed = (t_s - self.start_s).max(0.0);
        let free = self.start_value + self.slope_per_s * elapsed;
        match self.target {
            // Stop only when the ramp has moved onto or past the target; a target behind
            // the direction of travel is ignored (see the type documentation).
            Some(target) if self.slope_per_s > 0.0 && target >= self.start_value => {
                free.min(target)
            }
            Some(target) if self.slope_per_s < 0.0 && target <= self.start_value => {
                free.max(target)
            }
            _ => free,
        }
    }

    /// Time \[s\] at which the ramp reaches its target, or `None` if it has no reachable
    /// target. A target equal to the start value is reached at `start_s`.
    pub fn target_reached_at(&self) -> Option<f64> {
        let target = self.target?;
        let gap = target - self.start_value;
        if gap == 0.0 {
            return Some(self.start_s);
        }
        let dt = gap / self.slope_per_s;
        (dt.is_finite() && dt > 0.0).then_some(self.start_s + dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }

    #[test]
    fn unbounded_ramp_values() {
        let r = Ramp::new(1.5, 800.0, -2000.0);
        assert_eq!(r.value(0.0), 800.0);
        assert_eq!(r.value(1.5), 800.0);
        assert_eq!(r.value(1.75), 300.0);
        assert_eq!(r.value(2.0), -200.0);
        assert_eq!(r.target_reached_at(), None);
    }

    #[test]
    fn ramp_stops_at_target() {
        let r = Ramp {
            start_s: 2.0,
            start_value: 400.0,
            slope_per_s: 1000.0,
            target: Some(650.0),
        };
        assert_close(r.value(2.1), 500.0);
        assert_eq!(r.value(2.25), 650.0);
        assert_eq!(r.value(2.3), 650.0);
        assert_eq!(r.value(10.0), 650.0);
        assert_eq!(r.target_reached_at(), Some(2.25));
    }

    #[test]
    fn towards_picks_direction() {
        let down = Ramp::towards(1.0, 900.0, 500.0, 700.0);
        assert_eq!(down.slope_per_s, -500.0);
        assert_close(down.value(1.2), 800.0);
        assert_eq!(down.value(2.0), 700.0);
        let up = Ramp::towards(1.0, 600.0, -500.0, 700.0);
        assert_close(up.value(1.1), 650.0);
        assert_eq!(up.value(5.0), 700.0);
        assert_eq!(up.target_reached_at(), Some(1.2));
    }

    #[test]
    fn target_behind_the_ramp_is_ignored() {
        let r = Ramp {
            target: Some(1000.0),
            ..Ramp::new(0.0, 500.0, -100.0)
        };
        assert_eq!(r.value(2.0), 300.0);
        assert_eq!(r.target_reached_at(), None);
    }

    #[test]
    fn deserialises() {
        let r: Ramp = ron::from_str(
            "(start_s: 1.0, start_value: 10.0, slope_per_s: -5.0, target: Some(2.0))",
        )
        .unwrap();
        assert_eq!(r.value(3.0), 2.0);
        let r: Ramp =
            serde_json::from_str(r#"{"start_s": 0, "start_value": 1, "slope_per_s": 2}"#).unwrap();
        assert_eq!(r.target, None);
    }
}
