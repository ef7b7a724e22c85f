//! The sweep spec (RON): which scene parameters vary, over which values, sampled how.

use serde::{Deserialize, Serialize};

/// A parameter sweep over one scene.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name of the sweep (for reports).
    #[serde(default)]
    pub name: String,
    /// How cases are drawn from the parameter ranges.
    #[serde(default)]
    pub sampling: Sampling,
    /// Fixed settings applied to every case before the varied parameters (e.g. the slopes found
    /// by an earlier sweep, or a shorter duration for speed).
    #[serde(default)]
    pub set: Vec<Setting>,
    /// Load cases (always a grid, e.g. throttle × grade × mass): every sampled case is run in
    /// each of them. Empty: one load case, the scene's own.
    #[serde(default)]
    pub load_cases: Vec<ParameterSpec>,
    /// The varied parameters (e.g. controller gains), sampled by `sampling`.
    pub parameters: Vec<ParameterSpec>,
    /// Candidates given by value, run in every load case before the sampled ones (e.g. the
    /// current tuning, so that a calibration can only improve on it): one value per parameter,
    /// in `parameters` order.
    #[serde(default)]
    pub candidates: Vec<Vec<f64>>,
    /// How to rank cases: with it the sweep writes the best case of each load case.
    #[serde(default)]
    pub objective: Option<Objective>,
    /// Keep each case's trace.csv under `DIR/cases/<id>/` (off: sweeps keep only figures).
    #[serde(default)]
    pub keep_traces: bool,
    /// Which shift of each case the figures (and so the objective) score, numbered from 1 in
    /// the order the case makes them, as `number` in the `shifts` of its `summary.json` and in
    /// its `shift_<n>.png` (`shift: 3` is the third shift of a multi-shift launch). A case that
    /// does not make that shift has NaN figures. Default: the first.
    #[serde(default)]
    pub shift: Option<usize>,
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

/// The cost a sweep minimises: `jerk_weight·J/jerk_scale + energy_weight·E/energy_scale`, with J
/// the jerk integral (eq. 4.1) over the torque and inertia phases plus, unless
/// `include_after_lock` is false, the settling window after the lock, and E the clutch energy
/// (eq. 4.2) over both phases. Without the window an optimiser learns to leave the transient for
/// after the lock, where eq. 4.1 does not look. Cases that failed, have no shift, or shift slower
/// than `max_shift_time_s` are not candidates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)] // names carry their units
pub struct Objective {
    /// Weight of the jerk term.
    #[serde(default = "one")]
    pub jerk_weight: f64,
    /// Weight of the clutch-energy term.
    #[serde(default = "one")]
    pub energy_weight: f64,
    /// Jerk that counts as 1 (e.g. the open-loop shift's), m²/s⁵.
    pub jerk_scale_m2_s5: f64,
    /// Clutch energy that counts as 1, J.
    pub energy_scale_J: f64,
    /// Longest acceptable shift (torque-phase start to lock), s.
    #[serde(default)]
    pub max_shift_time_s: Option<f64>,
    /// A shift-time limit per load case from another scene (e.g. open loop): a candidate that
    /// shifts slower than that scene in the same load case, plus a margin, is no candidate.
    #[serde(default)]
    pub baseline: Option<Baseline>,
    /// Count the jerk of the settling window after the lock too.
    #[serde(default = "yes")]
    pub include_after_lock: bool,
    /// Weight of each neighbouring load case (one grid step away on any axes) when a load
    /// case's candidate is picked. 0 (the default): the cheapest candidate of the load case
    /// alone. Above 0: a candidate must also be one in every neighbour where any candidate is,
    /// and the score is the weighted mean of its costs there and in the load case (weight 1):
    /// a gain set good around its grid point, not only at it, which is what a scene between the
    /// grid points gets from the nearest entry.
    #[serde(default)]
    pub neighbour_weight: f64,
}

/// The scene whose shift time, in each load case, bounds the candidates' (see
/// [`Objective::baseline`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)] // names carry their units
pub struct Baseline {
    /// The scene file, relative to the working directory (as the sweep's own scene). It runs
    /// with the sweep's fixed settings and each load case's values, so their paths must exist
    /// in it too.
    pub scene: String,
    /// How much slower than the baseline a candidate may shift, s (≥ 0).
    #[serde(default)]
    pub margin_s: f64,
}

fn yes() -> bool {
    true
}

fn one() -> f64 {
    1.0
}

impl Objective {
    /// The cost of a case's figures; `None` when the case is no candidate.
    pub fn cost(&self, f: &super::results::Figures) -> Option<f64> {
        self.cost_within(f, f64::INFINITY)
    }

    /// [`Objective::cost`] with the load case's own shift-time limit `limit_s` (s; infinite for
    /// none) besides `max_shift_time_s`.
    pub fn cost_within(&self, f: &super::results::Figures, limit_s: f64) -> Option<f64> {
        let jerk = if self.include_after_lock {
            f.jerk_shift + f.jerk_after_lock
        } else {
            f.jerk_shift
        };
        let c = self.jerk_weight * jerk / self.jerk_scale_m2_s5
            + self.energy_weight * f.energy_shift_J / self.energy_scale_J;
        let in_time = self.max_shift_time_s.is_none_or(|t| f.shift_time_s <= t)
            && (limit_s.is_infinite() || f.shift_time_s <= limit_s);
        (c.is_finite() && in_time).then_some(c)
    }
}

/// One fixed setting: a scene path and its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setting {
    /// Path into the scene, as for [`ParameterSpec::path`].
    pub path: String,
    /// The value, in the field's unit.
    pub value: f64,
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
    /// Every case's assignments: the fixed settings, then the varied parameters with `values`.
    pub fn assignments<'s>(&'s self, values: &[f64]) -> Vec<(&'s str, f64)> {
        self.set
            .iter()
            .map(|s| (s.path.as_str(), s.value))
            .chain(
                self.all_parameters()
                    .map(|p| p.path.as_str())
                    .zip(values.iter().copied()),
            )
            .collect()
    }

    /// The load-case parameters, then the sampled ones: the order of a case's values.
    pub fn all_parameters(&self) -> impl Iterator<Item = &ParameterSpec> {
        self.load_cases.iter().chain(&self.parameters)
    }

    /// The parameter columns of results.csv.
    pub fn columns(&self) -> Vec<String> {
        self.all_parameters().map(ParameterSpec::column).collect()
    }

    /// Checks what parses but cannot make a sweep.
    pub fn validate(&self) -> Result<(), String> {
        if self.parameters.is_empty() && self.load_cases.is_empty() {
            return Err("a sweep needs at least one parameter or load case".into());
        }
        for s in &self.set {
            if !s.value.is_finite() {
                return Err(format!("set {}: the value must be finite", s.path));
            }
        }
        if self.shift == Some(0) {
            return Err("shift: shifts are numbered from 1".into());
        }
        if let Some(o) = &self.objective {
            let positive = |v: f64| v.is_finite() && v > 0.0;
            if !positive(o.jerk_scale_m2_s5) || !positive(o.energy_scale_J) {
                return Err("objective: the scales must be positive".into());
            }
            if !(o.jerk_weight >= 0.0 && o.energy_weight >= 0.0) {
                return Err("objective: the weights must not be negative".into());
            }
        }
        for p in &self.load_cases {
            if let Values::Range { steps: 0, .. } = p.values {
                return Err(format!("{}: a load-case range needs steps >= 1", p.path));
            }
        }
        if let Some(o) = &self.objective
            && !(o.neighbour_weight >= 0.0 && o.neighbour_weight.is_finite())
        {
            return Err(format!(
                "objective: neighbour_weight must be a finite number >= 0, got {}",
                o.neighbour_weight
            ));
        }
        if let Some(b) = self.objective.as_ref().and_then(|o| o.baseline.as_ref())
            && !(b.margin_s >= 0.0 && b.margin_s.is_finite())
        {
            return Err(format!(
                "objective: baseline.margin_s must be a finite time >= 0 in s, got {}",
                b.margin_s
            ));
        }
        for (k, c) in self.candidates.iter().enumerate() {
            if c.len() != self.parameters.len() {
                return Err(format!(
                    "candidates[{k}] has {} values; it needs one per parameter ({})",
                    c.len(),
                    self.parameters.len()
                ));
            }
            if let Some((i, x)) = c.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(format!(
                    "candidates[{k}]: value {i} is {x}; every value must be a finite number"
                ));
            }
        }
        if let Some(t) = self.objective.as_ref().and_then(|o| o.max_shift_time_s)
            && !(t > 0.0 && t.is_finite())
        {
            return Err(format!(
                "objective: max_shift_time_s must be a positive time in s, got {t}"
            ));
        }
        for p in self.all_parameters() {
            match &p.values {
                Values::Range { from, to, steps } => {
                    if !from.is_finite() || !to.is_finite() {
                        return Err(format!(
                            "{}: range ends must be finite numbers, got {from} and {to}",
                            p.path
                        ));
                    }
                    // Values are `from + (to - from)·u`: a span that overflows makes them ±inf.
                    if !(to - from).is_finite() {
                        return Err(format!(
                            "{}: the range from {from} to {to} spans more than the largest \
                             number; narrow it",
                            p.path
                        ));
                    }
                    if matches!(self.sampling, Sampling::Grid) && *steps == 0 {
                        return Err(format!("{}: a grid range needs steps >= 1", p.path));
                    }
                }
                Values::List(v) if v.is_empty() => {
                    return Err(format!("{}: empty list of values", p.path));
                }
                Values::List(v) => {
                    if let Some((k, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                        return Err(format!(
                            "{}: value {k} of the list is {x}; every value must be a finite \
                             number",
                            p.path
                        ));
                    }
                }
            }
        }
        if let Sampling::Random { count: 0, .. } | Sampling::LatinHypercube { count: 0, .. } =
            self.sampling
        {
            return Err("sampling needs count >= 1".into());
        }
        super::cases::checked_case_count(self).map(|_| ())
    }
}
