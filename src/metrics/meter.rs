//! Shift quality measured while the run goes, so that a sweep needs no trace: the cumulative jerk
//! integral `∫ ȧ² dt` (eq. 4.1) and the acceleration extremes, kept at every phase boundary.

use bevy_ecs::prelude::*;

/// The online meter of the vehicle's acceleration.
#[derive(Resource, Debug, Clone, Default)]
pub struct QualityMeter {
    /// Time and acceleration of the last sample, s and m/s².
    last: Option<(f64, f64)>,
    /// Jerk integral from the start to the last sample, m²/s⁵.
    cumulative: f64,
    /// Samples of (time, cumulative jerk integral) at phase boundaries.
    marks: Vec<(f64, f64)>,
    /// Acceleration samples (time, value), kept only while the extremes are asked for.
    accel: Vec<(f64, f64)>,
    /// ∫ j² dt from the first sample to each sample, m²/s⁵ (parallel to `accel`).
    cumulative_at: Vec<f64>,
}

impl QualityMeter {
    /// Takes the acceleration sample `a` at time `t`, with the phase boundaries that fell since
    /// the last sample. The jerk over the sample interval is the difference quotient, constant
    /// on the interval, so a boundary inside it gets the share up to its time.
    pub fn sample(&mut self, t: f64, a: f64, new_boundaries: impl Iterator<Item = f64>) {
        match self.last {
            None => {
                for b in new_boundaries {
                    self.marks.push((b, 0.0));
                }
            }
            Some((t0, a0)) => {
                let j = if t > t0 { (a - a0) / (t - t0) } else { 0.0 };
                for b in new_boundaries {
                    let share = (b.clamp(t0, t) - t0) * j * j;
                    self.marks.push((b, self.cumulative + share));
                }
                self.cumulative += j * j * (t - t0);
            }
        }
        self.cumulative_at.push(self.cumulative);
        self.accel.push((t, a));
        self.last = Some((t, a));
    }

    /// Jerk integral over `[start, end]` (both phase boundaries or the run's end), m²/s⁵.
    pub fn jerk_integral(&self, start: f64, end: f64) -> Option<f64> {
        let at = |t: f64| -> Option<f64> {
            if let Some(&(_, c)) = self.marks.iter().find(|(b, _)| *b == t) {
                return Some(c);
            }
            match self.last {
                Some((tl, _)) if t >= tl => Some(self.cumulative),
                _ => self.cumulative_between_samples(t),
            }
        };
        Some(at(end)? - at(start)?)
    }

    /// Peak-to-peak acceleration of the samples within `[start, end]`, m/s².
    /// ∫ j² dt up to a time between two samples: the jerk is constant between samples, so the
    /// integral grows linearly there. `None` before the first sample.
    fn cumulative_between_samples(&self, t: f64) -> Option<f64> {
        let k = self.accel.partition_point(|&(ts, _)| ts <= t);
        if k == 0 || k >= self.accel.len() {
            return None;
        }
        let ((t0, a0), (t1, a1)) = (self.accel[k - 1], self.accel[k]);
        let j = (a1 - a0) / (t1 - t0);
        Some(self.cumulative_at[k - 1] + j * j * (t - t0))
    }

    pub fn accel_peak_to_peak(&self, start: f64, end: f64) -> Option<f64> {
        let inside = self
            .accel
            .iter()
            .filter(|(t, _)| *t >= start && *t <= end)
            .map(|p| p.1);
        let (lo, hi) = inside.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a), hi.max(a))
        });
        (hi >= lo).then_some(hi - lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_boundary_inside_an_interval_gets_its_share() {
        let mut m = QualityMeter::default();
        m.sample(0.0, 0.0, std::iter::empty());
        // Constant jerk 2 m/s³ over [0, 1]: ∫ ȧ² = 4 per second.
        m.sample(1.0, 2.0, [0.25].into_iter());
        m.sample(2.0, 4.0, std::iter::empty());
        assert!((m.jerk_integral(0.25, 2.0).unwrap() - 7.0).abs() < 1e-12);
        assert_eq!(m.accel_peak_to_peak(0.5, 2.0), Some(2.0));
        // Between samples without a boundary: j = 2 on (1, 2), so 0.5 s of it is 2.
        assert!((m.jerk_integral(1.25, 1.75).unwrap() - 2.0).abs() < 1e-12);
    }
}
