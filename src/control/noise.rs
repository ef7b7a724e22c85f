//! Band-limited white measurement noise, as the thesis added to the torque signal fed to
//! the controller (ch. 4.3.2, "band-limited white noise was added to the torque signal
//! used by the controller, to emulate the real world conditions better").
//!
//! The generator reproduces Simulink's *Band-Limited White Noise* block: a zero-mean
//! Gaussian sample drawn every `sample_time_s` and held in between (zero-order hold),
//! with variance
//!
//! ```text
//! σ² = power / sample_time_s
//! ```
//!
//! `power` is the height of the two-sided power spectral density of the white noise the
//! held sequence approximates, so the approximation has the right low-frequency
//! spectrum whatever the sample time (σ²·Ts = power). Its unit is the signal unit
//! squared per hertz, i.e. **N²·m²·s** for a torque in N·m.
//!
//! Optionally the held sequence is further passed through a continuous first-order
//! low-pass with cut-off `cutoff_hz` (time constant `τ = 1/(2π·f_c)`). Because its input
//! is piecewise constant the filter is solved exactly (zero-order-hold solution), so the
//! output is the exact continuous-time filter response at any query time, independent
//! of how often it is queried. Sampled at the hold boundaries it is the AR(1) process
//! `y_{k+1} = a·y_k + (1 − a)·w_k`, `a = exp(−Ts/τ)`, whose stationary variance is
//! `σ²·(1 − a)/(1 + a)`.
//!
//! # Reproducibility
//!
//! The random stream is ChaCha8 seeded from a `u64` via `SeedableRng::seed_from_u64`,
//! which is specified bit-exactly and independent of platform and endianness. Gaussian
//! samples come from `rand_distr::StandardNormal` (ziggurat), whose rare wedge/tail
//! branches call `exp`/`ln`; these are correctly rounded on all mainstream platforms, so
//! sequences match bit for bit there (the pinned `Cargo.lock` versions of `rand_chacha`
//! and `rand_distr` are part of that guarantee).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of a [`BandLimitedWhiteNoise`] source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoiseConfig {
    /// Seed of the ChaCha8 stream; equal seeds give identical noise.
    #[serde(default)]
    pub seed: u64,
    /// Noise power = PSD height \[signal²·s\], e.g. N²·m²·s for a torque. ≥ 0.
    pub power: f64,
    /// Hold time between new samples \[s\], > 0. Should be well below the time constants of
    /// interest (Simulink recommends about 1/100 of the fastest one).
    pub sample_time_s: f64,
    /// Cut-off frequency \[Hz\] of the optional first-order low-pass; 0 = none.
    #[serde(default)]
    pub cutoff_hz: f64,
}

impl NoiseConfig {
    /// Checks `power ≥ 0`, `sample_time_s > 0`, `cutoff_hz ≥ 0`, all finite.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.power.is_finite() && self.power >= 0.0) {
            return Err(format!(
                "noise power must be finite and >= 0, got {}",
                self.power
            ));
        }
        if !(self.sample_time_s.is_finite() && self.sample_time_s > 0.0) {
            return Err(format!(
                "noise sample_time_s must be finite and > 0, got {}",
                self.sample_time_s
            ));
        }
        if !(self.cutoff_hz.is_finite() && self.cutoff_hz >= 0.0) {
            return Err(format!(
                "noise cutoff_hz must be finite and >= 0, got {}",
                self.cutoff_hz
            ));
        }
        Ok(())
    }
}

/// Seeded, sample-and-hold Gaussian noise source with optional first-order band limit.
///
/// [`BandLimitedWhiteNoise::sample`] is a pure function of the seed and the query time:
/// the value in hold period `k = ⌊t/Ts⌋` is always built from the first `k + 1`
/// Gaussian draws of the stream, however the periods in between were (or were not)
/// queried.
#[derive(Debug, Clone)]
pub struct BandLimitedWhiteNoise {
    config: NoiseConfig,
    std_dev: f64,
    /// `exp(−Ts/τ)` of the band limit, `None` without one.
    filter_pole: Option<f64>,
    /// Band-limit time constant `τ = 1/(2π·f_c)` \[s\] (unused without a band limit).
    filter_tau_s: f64,
    rng: ChaCha8Rng,
    /// Hold period of `held`; `None` before the first draw.
    period: Option<u64>,
    /// Held white sample `w_k` of the current period.
    held: f64,
    /// Filter output at the start of the current period.
    filtered_at_period_start: f64,
}

impl BandLimitedWhiteNoise {
    /// A source in its initial state (filter output 0 at t = 0, as in Simulink).
    ///
    /// # Panics
    /// If `config` fails [`NoiseConfig::validate`].
    pub fn new(config: NoiseConfig) -> Self {
        if let Err(msg) = config.validate() {
            panic!("invalid noise configuration: {msg}");
        }
        let filter_tau_s = if config.cutoff_hz > 0.0 {
            1.0 / (2.0 * std::f64::consts::PI * config.cutoff_hz)
        } else {
            0.0
        };
        let filter_pole =
            (config.cutoff_hz > 0.0).then(|| (-config.sample_time_s / filter_tau_s).exp());
        Self {
            config,
            std_dev: (config.power / config.sample_time_s).sqrt(),
            filter_pole,
            filter_tau_s,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            period: None,
            held: 0.0,
            filtered_at_period_start: 0.0,
        }
    }

    /// The noise value at time `t_s` \[s\] (signal unit, e.g. N·m).
    ///
    /// A time within 1e-9 of a period before a hold boundary counts as on the boundary,
    /// so that `t = k·dt` computed with rounding by the caller does not miss a sample hit.
    /// Querying an earlier time than the previous call is allowed but replays the stream
    /// from the seed (cost proportional to the number of periods).
    ///
    /// # Panics
    /// If `t_s` is negative or not finite.
    pub fn sample(&mut self, t_s: f64) -> f64 {
        assert!(
            t_s.is_finite() && t_s >= 0.0,
            "noise query time must be finite and >= 0, got {t_s}"
        );
        let ts = self.config.sample_time_s;
        let k = (t_s / ts + 1e-9).floor() as u64;
        if self.period.is_some_and(|p| p > k) {
            *self = Self::new(self.config);
        }
        while self.period.is_none_or(|p| p < k) {
            self.advance_period();
        }
        match self.filter_pole {
            None => self.held,
            Some(_) => {
                // Exact response inside the period to the held input.
                let elapsed = (t_s - k as f64 * ts).max(0.0);
                let decay = (-elapsed / self.filter_tau_s).exp();
                self.held + (self.filtered_at_period_start - self.held) * decay
            }
        }
    }

    /// Moves to the next hold period: propagates the filter over the finished period and
    /// draws the new held sample.
    fn advance_period(&mut self) {
        if let (Some(_), Some(a)) = (self.period, self.filter_pole) {
            self.filtered_at_period_start =
                self.held + (self.filtered_at_period_start - self.held) * a;
        }
        let z: f64 = StandardNormal.sample(&mut self.rng);
        self.held = self.std_dev * z;
        self.period = Some(self.period.map_or(0, |p| p + 1));
    }

    /// Standard deviation `√(power/Ts)` of the unfiltered held samples.
    pub fn std_dev(&self) -> f64 {
        self.std_dev
    }

    /// Variance `power/Ts` of the unfiltered held samples.
    pub fn variance(&self) -> f64 {
        self.config.power / self.config.sample_time_s
    }

    /// Stationary variance of the output sampled at the hold boundaries:
    /// `σ²·(1 − a)/(1 + a)` with the band limit, `σ²` without.
    pub fn boundary_variance(&self) -> f64 {
        let v = self.variance();
        match self.filter_pole {
            None => v,
            Some(a) => v * (1.0 - a) / (1.0 + a),
        }
    }

    /// The configuration this source was built from.
    pub fn config(&self) -> &NoiseConfig {
        &self.config
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(seed: u64, cutoff_hz: f64) -> NoiseConfig {
        NoiseConfig {
            seed,
            power: 0.5,
            sample_time_s: 0.001,
            cutoff_hz,
        }
    }

    #[test]
    fn same_seed_same_sequence_different_seed_differs() {
        let mut a = BandLimitedWhiteNoise::new(cfg(42, 0.0));
        let mut b = BandLimitedWhiteNoise::new(cfg(42, 0.0));
        let mut c = BandLimitedWhiteNoise::new(cfg(43, 0.0));
        let mut differs = 0;
        for k in 0..1000 {
            let t = k as f64 * 0.001;
            let (x, y, z) = (a.sample(t), b.sample(t), c.sample(t));
            assert_eq!(x.to_bits(), y.to_bits());
            differs += usize::from(x != z);
        }
        assert_eq!(differs, 1000);
    }

    #[test]
    fn held_within_period_and_query_pattern_independent() {
        let mut fine = BandLimitedWhiteNoise::new(cfg(7, 0.0));
        let mut coarse = BandLimitedWhiteNoise::new(cfg(7, 0.0));
        for k in 0..200 {
            let t0 = k as f64 * 0.001;
            let v = fine.sample(t0);
            for j in 1..10 {
                assert_eq!(fine.sample(t0 + j as f64 * 1e-4).to_bits(), v.to_bits());
            }
            if k % 17 == 0 {
                assert_eq!(coarse.sample(t0 + 5e-4).to_bits(), v.to_bits());
            }
        }
        // Going back in time replays the stream.
        let late = fine.sample(0.150);
        let early = fine.sample(0.010);
        let mut fresh = BandLimitedWhiteNoise::new(cfg(7, 0.0));
        assert_eq!(early.to_bits(), fresh.sample(0.010).to_bits());
        assert_eq!(late.to_bits(), fresh.sample(0.150).to_bits());
    }

    /// Mean and variance of `n` values.
    fn mean_var(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var)
    }

    #[test]
    fn white_statistics_within_five_sigma() {
        let c = cfg(2004, 0.0);
        let mut n = BandLimitedWhiteNoise::new(c);
        let count = 100_000;
        let xs: Vec<f64> = (0..count)
            .map(|k| n.sample(k as f64 * c.sample_time_s))
            .collect();
        let (mean, var) = mean_var(&xs);
        let sigma2 = c.power / c.sample_time_s; // 500
        assert_eq!(n.variance(), sigma2);
        // Standard errors: σ/√n for the mean, σ²·√(2/n) for the variance (Gaussian).
        let se_mean = (sigma2 / count as f64).sqrt();
        let se_var = sigma2 * (2.0 / count as f64).sqrt();
        assert!(
            mean.abs() < 5.0 * se_mean,
            "mean {mean}, 5σ = {}",
            5.0 * se_mean
        );
        assert!((var - sigma2).abs() < 5.0 * se_var, "var {var} vs {sigma2}");
    }

    #[test]
    fn band_limit_matches_ar1_recursion_and_variance() {
        // f_c chosen so that a = exp(−2π·f_c·Ts) = 1/2.
        let ts = 0.001;
        let fc = std::f64::consts::LN_2 / (2.0 * std::f64::consts::PI * ts);
        let mut white = BandLimitedWhiteNoise::new(cfg(5, 0.0));
        let mut lp = BandLimitedWhiteNoise::new(cfg(5, fc));
        let a = 0.5;
        let count = 100_000;
        let mut y_ref = 0.0;
        let mut ys = Vec::with_capacity(count);
        for k in 0..count {
            let t = k as f64 * ts;
            let y = lp.sample(t);
            // Independent recursion on the unfiltered stream of the same seed.
            assert!(
                (y - y_ref).abs() < 1e-9 * (1.0 + y_ref.abs()),
                "k={k}: {y} vs {y_ref}"
            );
            y_ref = a * y_ref + (1.0 - a) * white.sample(t);
            ys.push(y);
        }
        let (_, var) = mean_var(&ys[100..]);
        let sigma2 = 0.5 / ts;
        let predicted = sigma2 * (1.0 - a) / (1.0 + a);
        assert!((lp.boundary_variance() - predicted).abs() < 1e-9 * predicted);
        // AR(1): Var(sample variance) ≈ 2σ_y⁴/n·(1 + a²)/(1 − a²).
        let rel_se = (2.0 / count as f64 * (1.0 + a * a) / (1.0 - a * a)).sqrt();
        let ratio = var / sigma2;
        let expected = (1.0 - a) / (1.0 + a);
        assert!(
            (ratio / expected - 1.0).abs() < 5.0 * rel_se,
            "variance ratio {ratio} vs {expected} (5σ = {:.4})",
            5.0 * rel_se
        );
    }

    #[test]
    fn band_limited_output_is_continuous_across_boundaries() {
        let mut n = BandLimitedWhiteNoise::new(cfg(11, 50.0));
        let tau = 1.0 / (2.0 * std::f64::consts::PI * 50.0);
        // |y'| = |w − y|/τ, and |w − y| < 10σ in any realistic draw.
        let max_jump = 1e-7 / tau * 10.0 * n.std_dev();
        for k in 1..500 {
            let t = k as f64 * 0.001;
            let before = n.sample(t - 1e-7);
            let at = n.sample(t + 1e-12);
            assert!((at - before).abs() < max_jump, "k={k}: {before} -> {at}");
        }
    }

    #[test]
    fn zero_power_is_silent() {
        let mut n = BandLimitedWhiteNoise::new(NoiseConfig {
            power: 0.0,
            ..cfg(1, 10.0)
        });
        assert_eq!(n.sample(0.0), 0.0);
        assert_eq!(n.sample(1.2345), 0.0);
    }

    #[test]
    fn config_serde() {
        let c: NoiseConfig =
            serde_json::from_str(r#"{"seed": 9, "power": 0.1, "sample_time_s": 0.01}"#).unwrap();
        assert_eq!(c.cutoff_hz, 0.0);
        assert!(
            serde_json::from_str::<NoiseConfig>(r#"{"power": 0.1, "sample_time_s": 0.01, "x": 1}"#)
                .is_err()
        );
    }
}
