//! The best case of each load case under the spec's objective, and the gain table (RON) that
//! holds them: for each load case the values of the tuned parameters.

use super::cases::load_case_count;
use super::results::{CaseResult, Figures};
use super::spec::{Objective, SweepSpec};
use serde::{Deserialize, Serialize};

/// The best case of one load case.
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// The load case's index in the load-case grid.
    pub load_case: usize,
    /// The winning case's id.
    pub id: usize,
    /// Its cost under the objective.
    pub cost: f64,
    /// Its parameter values (load case first, as in results.csv).
    pub params: Vec<f64>,
    /// Its figures.
    pub figures: Figures,
    /// Candidates that ran in this load case.
    pub candidates: usize,
}

/// The lowest-cost candidate per load case (ties go to the lower id, so the choice does not
/// depend on the order cases finished in); load cases without a candidate are left out.
pub fn best_per_load_case(
    spec: &SweepSpec,
    objective: &Objective,
    rows: &[CaseResult],
) -> Vec<Best> {
    let loads = load_case_count(spec);
    let per_load = super::cases::case_count(spec) / loads.max(1);
    let mut best: Vec<Option<Best>> = vec![None; loads];
    let mut sorted: Vec<&CaseResult> = rows.iter().collect();
    sorted.sort_by_key(|r| r.id);
    for r in sorted {
        let load = r.id / per_load.max(1);
        if load >= loads || r.status != super::results::Status::Ok {
            continue;
        }
        let Some(cost) = objective.cost(&r.figures) else {
            continue;
        };
        let slot = &mut best[load];
        let candidates = slot.as_ref().map_or(0, |b| b.candidates) + 1;
        if slot.as_ref().is_none_or(|b| cost < b.cost) {
            *slot = Some(Best {
                load_case: load,
                id: r.id,
                cost,
                params: r.params.clone(),
                figures: r.figures.clone(),
                candidates,
            });
        } else if let Some(b) = slot {
            b.candidates = candidates;
        }
    }
    best.into_iter().flatten().collect()
}

/// A gain table: for each load case (values at the `load_paths`), the values of the tuned
/// `parameter_paths`. A scene names it in `gain_schedule` to take its controller settings from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainTable {
    /// Where the table came from (sweep name, objective).
    #[serde(default)]
    pub source: String,
    /// Scene paths of the load-case axes (e.g. the throttle, the grade, the mass).
    pub load_paths: Vec<String>,
    /// Scene paths of the scheduled parameters.
    pub parameter_paths: Vec<String>,
    /// One entry per load case.
    pub entries: Vec<GainEntry>,
}

/// One load case of a gain table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainEntry {
    /// The load case, in `load_paths` order.
    pub load: Vec<f64>,
    /// The tuned values, in `parameter_paths` order.
    pub values: Vec<f64>,
    /// The cost reached.
    pub cost: f64,
}

impl GainTable {
    /// The table of a sweep's best cases.
    pub fn from_best(spec: &SweepSpec, best: &[Best]) -> Self {
        let n_load = spec.load_cases.len();
        GainTable {
            source: format!("shiftlab sweep `{}`: best case per load case", spec.name),
            load_paths: spec.load_cases.iter().map(|p| p.path.clone()).collect(),
            parameter_paths: spec.parameters.iter().map(|p| p.path.clone()).collect(),
            entries: best
                .iter()
                .map(|b| GainEntry {
                    load: b.params[..n_load].to_vec(),
                    values: b.params[n_load..].to_vec(),
                    cost: b.cost,
                })
                .collect(),
        }
    }

    /// The values for `load`: from the nearest load case, each axis measured relative to the
    /// table's span on it (the grid's axes have different units). `None` for an empty table.
    pub fn lookup(&self, load: &[f64]) -> Option<&GainEntry> {
        let spans: Vec<f64> = (0..self.load_paths.len())
            .map(|k| {
                let (lo, hi) = self
                    .entries
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
                        (lo.min(e.load[k]), hi.max(e.load[k]))
                    });
                if hi > lo { hi - lo } else { 1.0 }
            })
            .collect();
        let distance = |e: &GainEntry| -> f64 {
            e.load
                .iter()
                .zip(load)
                .zip(&spans)
                .map(|((a, b), s)| ((a - b) / s).powi(2))
                .sum()
        };
        self.entries
            .iter()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
    }
}
