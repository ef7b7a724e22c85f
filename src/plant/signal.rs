//! Signals: functions of time that drive any input channel (throttle, clutch pressure or normalised
//! force, torque). They are written in scenes as RON, for example `Constant(0.75)` or
//! `Rise(delay_s: 0.1, p0: 650000, tau_s: 0.3)`.

use schemars::JsonSchema;

use serde::{Deserialize, Serialize};

/// A scalar function of time. Times are seconds since the signal was started (scene start for
/// scene signals, the command time for an actuator's profile).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum Signal {
    /// The same value at all times.
    Constant(f64),
    /// `before` until `time_s`, `after` from then on.
    Step {
        time_s: f64,
        #[serde(default)]
        before: f64,
        after: f64,
    },
    /// `from` until `start_s`, then linear to `to` over `duration_s`, then `to`.
    Ramp {
        start_s: f64,
        duration_s: f64,
        from: f64,
        to: f64,
    },
    /// `offset + amplitude · sin(2π · frequency_hz · t + phase_rad)`.
    Sine {
        amplitude: f64,
        frequency_hz: f64,
        #[serde(default)]
        phase_rad: f64,
        #[serde(default)]
        offset: f64,
    },
    /// `high` for `width_s` out of every `period_s`, starting at `start_s`; `low` otherwise.
    Pulse {
        start_s: f64,
        width_s: f64,
        period_s: f64,
        low: f64,
        high: f64,
    },
    /// Piecewise linear through `(time_s, value)` points, ends held.
    Table(Vec<(f64, f64)>),
    /// Zero until `delay_s`, then the first-order rise `p0 · (1 − e^(−(t − delay_s)/tau_s))`
    /// (thesis eq. 3.46, the open-loop clutch pressure profile after the fill delay).
    Rise { delay_s: f64, p0: f64, tau_s: f64 },
    /// The sum of the signals.
    Sum(Vec<Signal>),
    /// The product of the signals (1 for none): a source gated by a 0/1 signal, as Modelica's
    /// `Blocks.Math.Product` feeding a torque or force input.
    Product(Vec<Signal>),
    /// `factor · signal`.
    Scale { factor: f64, signal: Box<Signal> },
}

impl Signal {
    /// The value at time `t` (seconds since the signal started).
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Step {
                time_s,
                before,
                after,
            } => {
                if t < *time_s {
                    *before
                } else {
                    *after
                }
            }
            Signal::Ramp {
                start_s,
                duration_s,
                from,
                to,
            } => {
                if t <= *start_s {
                    *from
                } else if t >= start_s + duration_s {
                    *to
                } else {
                    from + (to - from) * (t - start_s) / duration_s
                }
            }
            Signal::Sine {
                amplitude,
                frequency_hz,
                phase_rad,
                offset,
            } => offset + amplitude * (std::f64::consts::TAU * frequency_hz * t + phase_rad).sin(),
            Signal::Pulse {
                start_s,
                width_s,
                period_s,
                low,
                high,
            } => {
                if t < *start_s {
                    return *low;
                }
                let phase = (t - start_s) % period_s;
                if phase < *width_s { *high } else { *low }
            }
            Signal::Table(points) => table_eval(points, t),
            Signal::Rise { delay_s, p0, tau_s } => {
                if t <= *delay_s {
                    0.0
                } else if *tau_s <= 0.0 {
                    *p0
                } else {
                    p0 * (1.0 - (-(t - delay_s) / tau_s).exp())
                }
            }
            Signal::Sum(parts) => parts.iter().map(|s| s.eval(t)).sum(),
            Signal::Product(parts) => parts.iter().map(|s| s.eval(t)).product(),
            Signal::Scale { factor, signal } => factor * signal.eval(t),
        }
    }

    /// The first time strictly after `t` at which the signal or its slope jumps, if any. The
    /// integrator ends a step there instead of stepping across the discontinuity.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let after = |x: f64| if x > t { Some(x) } else { None };
        match self {
            Signal::Constant(_) | Signal::Sine { .. } => None,
            Signal::Step { time_s, .. } => after(*time_s),
            Signal::Ramp {
                start_s,
                duration_s,
                ..
            } => after(*start_s).or_else(|| after(start_s + duration_s)),
            Signal::Pulse {
                start_s,
                width_s,
                period_s,
                ..
            } => {
                if t < *start_s {
                    return Some(*start_s);
                }
                let k = ((t - start_s) / period_s).floor();
                let base = start_s + k * period_s;
                [base + width_s, base + period_s, base + period_s + width_s]
                    .into_iter()
                    .find(|&x| x > t)
            }
            Signal::Table(points) => points.iter().map(|p| p.0).find(|&x| x > t),
            Signal::Rise { delay_s, .. } => after(*delay_s),
            Signal::Sum(parts) | Signal::Product(parts) => parts
                .iter()
                .filter_map(|s| s.next_breakpoint(t))
                .reduce(f64::min),
            Signal::Scale { signal, .. } => signal.next_breakpoint(t),
        }
    }

    /// The least and the greatest value the signal takes at any time (for a sum, the bounds of
    /// its parts added: never too narrow, possibly wide). In the signal's own unit.
    pub fn range(&self) -> (f64, f64) {
        let span = |a: f64, b: f64| (a.min(b), a.max(b));
        match self {
            Signal::Constant(v) => (*v, *v),
            Signal::Step { before, after, .. } => span(*before, *after),
            Signal::Ramp { from, to, .. } => span(*from, *to),
            Signal::Sine {
                amplitude, offset, ..
            } => (offset - amplitude.abs(), offset + amplitude.abs()),
            Signal::Pulse { low, high, .. } => span(*low, *high),
            Signal::Table(points) => points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.1), hi.max(p.1))
                }),
            Signal::Rise { p0, .. } => span(0.0, *p0),
            Signal::Sum(parts) => parts.iter().fold((0.0, 0.0), |(lo, hi), s| {
                let (a, b) = s.range();
                (lo + a, hi + b)
            }),
            // The extremes of a product of intervals are products of their ends.
            Signal::Product(parts) => parts.iter().fold((1.0, 1.0), |(lo, hi), s| {
                let (a, b) = s.range();
                let ends = [lo * a, lo * b, hi * a, hi * b];
                ends.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                        (l.min(x), h.max(x))
                    })
            }),
            Signal::Scale { factor, signal } => {
                let (a, b) = signal.range();
                span(factor * a, factor * b)
            }
        }
    }

    /// Checks what parses but cannot be evaluated; returns a description of the first problem.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            Signal::Ramp { duration_s, .. } if *duration_s < 0.0 => Err(format!(
                "Ramp duration_s = {duration_s} must not be negative"
            )),
            Signal::Pulse {
                period_s, width_s, ..
            } if *period_s <= 0.0 || *width_s < 0.0 => Err(format!(
                "Pulse needs period_s > 0 and width_s >= 0, got {period_s} and {width_s}"
            )),
            Signal::Table(points) => {
                if points.is_empty() {
                    return Err("Table needs at least one (time_s, value) point".into());
                }
                for i in 1..points.len() {
                    if points[i].0 <= points[i - 1].0 {
                        return Err(format!(
                            "Table times must increase: point {i} has time {} after {}",
                            points[i].0,
                            points[i - 1].0
                        ));
                    }
                }
                Ok(())
            }
            Signal::Rise { tau_s, .. } if *tau_s < 0.0 => {
                Err(format!("Rise tau_s = {tau_s} must not be negative"))
            }
            Signal::Sum(parts) | Signal::Product(parts) => {
                parts.iter().try_for_each(Signal::validate)
            }
            Signal::Scale { signal, .. } => signal.validate(),
            _ => Ok(()),
        }
    }
}

fn table_eval(points: &[(f64, f64)], t: f64) -> f64 {
    let last = points.len() - 1;
    if t <= points[0].0 {
        return points[0].1;
    }
    if t >= points[last].0 {
        return points[last].1;
    }
    let i = points.partition_point(|p| p.0 <= t);
    let (a, b) = (points[i - 1], points[i]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rise_matches_eq_3_46() {
        let s = Signal::Rise {
            delay_s: 0.1,
            p0: 650e3,
            tau_s: 0.3,
        };
        assert_eq!(s.eval(0.05), 0.0);
        let expected = 650e3 * (1.0 - (-0.2f64 / 0.3).exp());
        assert!((s.eval(0.3) - expected).abs() < 1e-9);
        assert_eq!(s.next_breakpoint(0.0), Some(0.1));
        assert_eq!(s.next_breakpoint(0.1), None);
    }

    #[test]
    fn a_product_gates_a_source_and_keeps_every_edge() {
        // A 10 N·m sine gated on between 0.3 s and 0.95 s of every 1.3 s.
        let gate = Signal::Pulse {
            start_s: 0.3,
            width_s: 0.65,
            period_s: 1.3,
            low: 0.0,
            high: 1.0,
        };
        let sine = Signal::Sine {
            amplitude: 10.0,
            frequency_hz: 3.0,
            phase_rad: 0.0,
            offset: 0.0,
        };
        let p = Signal::Product(vec![sine.clone(), gate.clone()]);
        for t in [0.1, 0.35, 0.5, 0.94, 0.96, 1.7] {
            assert_eq!(p.eval(t), sine.eval(t) * gate.eval(t), "t = {t}");
        }
        assert_eq!(p.eval(0.2), 0.0);
        assert_eq!(p.next_breakpoint(0.0), Some(0.3));
        assert_eq!(p.next_breakpoint(0.3), gate.next_breakpoint(0.3));
        assert_eq!(p.range(), (-10.0, 10.0));
        // A product of two ranges that straddle zero: −2·3 and 2·3 are the extremes.
        let q = Signal::Product(vec![
            Signal::Ramp {
                start_s: 0.0,
                duration_s: 1.0,
                from: -2.0,
                to: 1.0,
            },
            Signal::Ramp {
                start_s: 0.0,
                duration_s: 1.0,
                from: 3.0,
                to: -3.0,
            },
        ]);
        assert_eq!(q.range(), (-6.0, 6.0));
        assert_eq!(Signal::Product(Vec::new()).eval(1.0), 1.0);
    }

    #[test]
    fn pulse_edges() {
        let s = Signal::Pulse {
            start_s: 1.0,
            width_s: 0.2,
            period_s: 1.0,
            low: 0.0,
            high: 5.0,
        };
        assert_eq!(s.eval(0.5), 0.0);
        assert_eq!(s.eval(1.1), 5.0);
        assert_eq!(s.eval(1.5), 0.0);
        assert_eq!(s.eval(2.1), 5.0);
        assert_eq!(s.next_breakpoint(1.1), Some(1.2));
        assert_eq!(s.next_breakpoint(1.5), Some(2.0));
    }

    #[test]
    fn sum_and_scale() {
        let s = Signal::Sum(vec![
            Signal::Constant(1.0),
            Signal::Scale {
                factor: 2.0,
                signal: Box::new(Signal::Step {
                    time_s: 1.0,
                    before: 0.0,
                    after: 3.0,
                }),
            },
        ]);
        assert_eq!(s.eval(0.0), 1.0);
        assert_eq!(s.eval(2.0), 7.0);
        assert_eq!(s.next_breakpoint(0.0), Some(1.0));
    }
}
