//! The output-shaft torque sensor (thesis ch. 4.3 and appendix A): sampled once per control tick,
//! with optional band-limited white noise from a seeded generator and the five-sample moving
//! average of ch. 4.3.2.

use super::filters::MovingAverage;
use super::noise::{BandLimitedWhiteNoise, NoiseConfig};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How the torque sensor is configured in a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TorqueSensorSpec {
    /// Part whose `<part>_torque_Nm` output is measured (the drive shaft).
    pub part: String,
    /// Length of the moving average, samples (the thesis: 5; 1 = none).
    #[serde(default = "five")]
    pub moving_average: usize,
    /// Measurement noise, if any.
    #[serde(default)]
    pub noise: Option<NoiseConfig>,
}

fn five() -> usize {
    5
}

/// A torque sensor's state.
#[derive(Debug, Clone)]
pub struct TorqueSensor {
    noise: Option<BandLimitedWhiteNoise>,
    average: MovingAverage,
    /// Last sample with noise, before the average, N·m.
    pub raw: f64,
    /// Last filtered value, N·m.
    pub filtered: f64,
}

impl TorqueSensor {
    /// A sensor as the spec says (the spec must have been validated).
    pub fn new(spec: &TorqueSensorSpec) -> Self {
        TorqueSensor {
            noise: spec.noise.map(BandLimitedWhiteNoise::new),
            average: MovingAverage::new(spec.moving_average.max(1)),
            raw: 0.0,
            filtered: 0.0,
        }
    }

    /// Takes the sample of the true torque `true_torque` at time `t_s` and returns the filtered
    /// measurement.
    pub fn sample(&mut self, t_s: f64, true_torque: f64) -> f64 {
        let noise = self.noise.as_mut().map_or(0.0, |n| n.sample(t_s));
        self.raw = true_torque + noise;
        self.filtered = self.average.push(self.raw);
        self.filtered
    }
}

impl TorqueSensorSpec {
    /// Checks what parses but cannot work.
    pub fn validate(&self) -> Result<(), String> {
        if self.moving_average == 0 {
            return Err("moving_average must be at least 1 sample".into());
        }
        if let Some(n) = &self.noise {
            n.validate()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_the_last_five_samples() {
        let mut s = TorqueSensor::new(&TorqueSensorSpec {
            part: "x".into(),
            moving_average: 5,
            noise: None,
        });
        for (k, v) in [10.0, 20.0, 30.0, 40.0, 50.0, 60.0].iter().enumerate() {
            s.sample(k as f64 * 1e-3, *v);
        }
        assert_eq!(s.filtered, 40.0);
        assert_eq!(s.raw, 60.0);
    }
}
