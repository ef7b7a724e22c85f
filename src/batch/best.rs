//! The best case of each load case under the spec's objective, and the gain table that holds
//! them: for each load case the values of the tuned parameters.

use super::cases::load_case_count;
use super::results::{CaseResult, Figures};
use super::spec::{Objective, SweepSpec};
use crate::scene::schedule::{GainEntry, GainTable};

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

/// The gain table of a sweep's best cases.
pub fn gain_table(spec: &SweepSpec, best: &[Best]) -> GainTable {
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
