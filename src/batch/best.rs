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
    best_per_load_case_within(spec, objective, rows, &[])
}

/// [`best_per_load_case`] with a shift-time limit per load case (s, in load-case order; a load
/// case past the slice's end has none), as [`super::baseline::baseline_shifts`] gives. With the
/// objective's `neighbour_weight` above zero a load case's candidate is scored on its
/// neighbourhood too (see [`Objective::neighbour_weight`]); `cost` stays its own cost.
pub fn best_per_load_case_within(
    spec: &SweepSpec,
    objective: &Objective,
    rows: &[CaseResult],
    limits_s: &[f64],
) -> Vec<Best> {
    let loads = load_case_count(spec);
    let per_load = (super::cases::case_count(spec) / loads.max(1)).max(1);
    // Each finished case, and its cost where it is a candidate, by load case and candidate.
    let mut cases: Vec<Vec<Option<Scored>>> = vec![vec![None; per_load]; loads];
    for r in rows {
        let (load, k) = (r.id / per_load, r.id % per_load);
        if load >= loads || r.status != super::results::Status::Ok {
            continue;
        }
        let limit = limits_s.get(load).copied().unwrap_or(f64::INFINITY);
        cases[load][k] = Some((r, objective.cost_within(&r.figures, limit)));
    }
    let cost = |load: usize, k: usize| cases[load][k].and_then(|(_, c)| c);
    let has_candidate: Vec<bool> = (0..loads)
        .map(|l| (0..per_load).any(|k| cost(l, k).is_some()))
        .collect();
    let w = objective.neighbour_weight;
    let mut best = Vec::new();
    for (load, own_cases) in cases.iter().enumerate() {
        let neighbours: Vec<usize> = if w > 0.0 {
            neighbour_load_cases(spec, load)
                .into_iter()
                .filter(|&n| has_candidate[n])
                .collect()
        } else {
            Vec::new()
        };
        // Ties go to the lower id: candidates are tried in id order and only a lower score wins.
        let mut winner: Option<(f64, usize)> = None;
        for k in 0..per_load {
            let Some(own) = cost(load, k) else { continue };
            let around: Option<f64> = neighbours.iter().map(|&n| cost(n, k)).sum();
            let Some(around) = around else { continue };
            let score = (own + w * around) / (1.0 + w * neighbours.len() as f64);
            if winner.is_none_or(|(s, _)| score < s) {
                winner = Some((score, k));
            }
        }
        if let Some((_, k)) = winner {
            let (r, own) = own_cases[k].expect("a winner ran");
            best.push(Best {
                load_case: load,
                id: r.id,
                cost: own.expect("a winner is a candidate"),
                params: r.params.clone(),
                figures: r.figures.clone(),
                candidates: cases[load]
                    .iter()
                    .flatten()
                    .filter(|(_, c)| c.is_some())
                    .count(),
            });
        }
    }
    best
}

/// A finished case and its cost where it is a candidate.
type Scored<'r> = (&'r CaseResult, Option<f64>);

/// The load cases one grid step from `load` on one or more axes (the 3 × 3 × ... block around
/// it, without it), in load-case order.
fn neighbour_load_cases(spec: &SweepSpec, load: usize) -> Vec<usize> {
    let sizes: Vec<usize> = spec
        .load_cases
        .iter()
        .map(|p| p.values.grid_len())
        .collect();
    // Grid indices of a load case, the last axis fastest (as the case values are drawn).
    let index_of = |mut l: usize| {
        let mut ix = vec![0; sizes.len()];
        for (i, n) in sizes.iter().enumerate().rev() {
            ix[i] = l % n;
            l /= n;
        }
        ix
    };
    let here = index_of(load);
    (0..load_case_count(spec))
        .filter(|&l| {
            l != load
                && index_of(l)
                    .iter()
                    .zip(&here)
                    .all(|(a, b)| a.abs_diff(*b) <= 1)
        })
        .collect()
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
