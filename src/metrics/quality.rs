//! Jerk integral and clutch energy per phase.

use super::meter::QualityMeter;
use crate::record::Trace;
use crate::shift::PhaseInterval;
use crate::shift::ShiftState;

/// Quality figures of one phase.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[allow(non_snake_case)] // contract fields carry their units
pub struct PhaseQuality {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// `C = ∫ ȧ² dt` over the phase, m²/s⁵ (eq. 4.1).
    pub jerk_integral_m2_s5: f64,
    /// Peak-to-peak vehicle acceleration of the samples within the phase, m/s².
    pub accel_peak_to_peak_m_s2: f64,
    /// `Q = ∫ Δφ̇ · T dt` of the on-coming element over the phase, J (eq. 4.2).
    pub clutch_energy_J: f64,
}

/// `∫ ȧ² dt` over `[start, end]` from a trace's `jerk_m_s3` column (the same figure as the
/// online meter's, from recorded samples). The recorder's jerk is the
/// difference quotient of the acceleration over each sample interval, so it is constant on that
/// interval and the integral is exact for it.
pub fn jerk_integral(trace: &Trace, start: f64, end: f64) -> Option<f64> {
    let t = trace.time();
    let j = trace.column("jerk_m_s3")?;
    let mut sum = 0.0;
    for k in 1..t.len() {
        let (a, b) = (t[k - 1].max(start), t[k].min(end));
        if b > a {
            sum += j[k] * j[k] * (b - a);
        }
    }
    Some(sum)
}

/// Figures of the phase `interval` of a shift whose on-coming element is `on_coming`, from the
/// online meter (jerk) and the friction energies kept at the phase boundaries.
pub fn phase_quality(
    meter: &QualityMeter,
    shift: &ShiftState,
    interval: &PhaseInterval,
    on_coming: usize,
) -> PhaseQuality {
    let energy_at = |t: f64| shift.energies_at(t).and_then(|e| e.get(on_coming).copied());
    let clutch = match (energy_at(interval.start_s), energy_at(interval.end_s)) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    PhaseQuality {
        start_s: interval.start_s,
        end_s: interval.end_s,
        duration_s: interval.end_s - interval.start_s,
        jerk_integral_m2_s5: meter
            .jerk_integral(interval.start_s, interval.end_s)
            .unwrap_or(f64::NAN),
        accel_peak_to_peak_m_s2: meter
            .accel_peak_to_peak(interval.start_s, interval.end_s)
            .unwrap_or(f64::NAN),
        clutch_energy_J: clutch,
    }
}
