//! The sweep spec (RON): which scene parameters vary, over which values, sampled how.

use serde::{Deserialize, Serialize};

/// A parameter sweep over one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name of the sweep (for reports).
    #[serde(default)]
    pub name: String,
    /// How cases are drawn from the parameter ranges.
    #[serde(default)]
    pub sampling: Sampling,
    /// The varied parameters.
    pub parameters: Vec<ParameterSpec>,
    /// Keep each case's trace.csv under `DIR/cases/<id>/` (off: sweeps keep only figures).
    #[serde(default)]
    pub keep_traces: bool,
}

/// How the cases of a sweep are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Sampling {
    /// Every combination of the parameters' values (the last parameter varies fastest).
    #[default]
    Grid,
    /// `count` cases, each parameter drawn uniformly and independently (seeded).
    Random { count: usize, seed: u64 },
    /// `count` cases, each parameter's range cut into `count` strata with one case in each,
    /// strata shuffled independently per parameter (seeded Latin hypercube).
    LatinHypercube { count: usize, seed: u64 },
}

/// One varied parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Path into the scene, e.g. `bodies[vehicle].mass_kg`, `road.grade_rad`,
    /// `transmission.shifts[0].actuator.torque_phase.pid.kp`, `channels[throttle].signal.Constant`.
    /// `[i]` picks a list element by index, `[name]` the element whose `name` is `name`; a
    /// part's kind (`Engine`, `WetClutch`, ...) need not be written.
    pub path: String,
    /// The values it takes.
    pub values: Values,
    /// Column name in results.csv (default: the path).
    #[serde(default)]
    pub label: Option<String>,
}

/// The values of a parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Values {
    /// `steps` values evenly from `from` to `to` (grid); the interval `[from, to]` (random).
    Range { from: f64, to: f64, steps: usize },
    /// These values (grid); one of them, uniformly (random).
    List(Vec<f64>),
}

impl ParameterSpec {
    /// The results.csv column of this parameter.
    pub fn column(&self) -> String {
        self.label.clone().unwrap_or_else(|| self.path.clone())
    }
}

impl Values {
    /// Number of grid values.
    pub fn grid_len(&self) -> usize {
        match self {
            Values::Range { steps, .. } => *steps,
            Values::List(v) => v.len(),
        }
    }

    /// Grid value `k`.
    pub fn grid_value(&self, k: usize) -> f64 {
        match self {
            Values::Range { from, to, steps } => {
                if *steps <= 1 {
                    *from
                } else {
                    from + (to - from) * k as f64 / (*steps - 1) as f64
                }
            }
            Values::List(v) => v[k],
        }
    }

    /// The value at fraction `u` in [0, 1) of the range (random sampling).
    pub fn at_fraction(&self, u: f64) -> f64 {
        match self {
            Values::Range { from, to, .. } => from + (to - from) * u,
            Values::List(v) => v[((u * v.len() as f64) as usize).min(v.len() - 1)],
        }
    }
}

impl SweepSpec {
    /// Checks what parses but cannot make a sweep.
    pub fn validate(&self) -> Result<(), String> {
        if self.parameters.is_empty() {
            return Err("a sweep needs at least one parameter".into());
        }
        for p in &self.parameters {
            match &p.values {
                Values::Range { from, to, steps } => {
                    if !from.is_finite() || !to.is_finite() {
                        return Err(format!("{}: range ends must be finite", p.path));
                    }
                    if matches!(self.sampling, Sampling::Grid) && *steps == 0 {
                        return Err(format!("{}: a grid range needs steps >= 1", p.path));
                    }
                }
                Values::List(v) if v.is_empty() => {
                    return Err(format!("{}: empty list of values", p.path));
                }
                Values::List(_) => {}
            }
        }
        match self.sampling {
            Sampling::Random { count: 0, .. } | Sampling::LatinHypercube { count: 0, .. } => {
                Err("sampling needs count >= 1".into())
            }
            _ => Ok(()),
        }
    }
}
