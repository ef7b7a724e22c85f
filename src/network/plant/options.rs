//! The plant step's accuracy and budgets, and the counters of the work it did.

use crate::integrate::{Method, Tolerance};

/// Accuracy and budgets of the plant step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Error tolerances of the adaptive integration.
    pub tolerance: Tolerance,
    /// The integration method.
    pub method: Method,
    /// Largest step, s. Steps go on across control ticks while no system changes an input (the
    /// state at a tick is then read from the step's dense output).
    pub max_step_s: f64,
    /// Most integration steps in one tick before the run is stopped.
    pub max_steps_per_tick: usize,
    /// Most mode changes in one tick before the run is stopped (Zeno behaviour).
    pub max_events_per_tick: usize,
    /// Speeds beyond this are taken as a runaway, rad/s (m/s for a translating body).
    pub max_speed: f64,
    /// Most integration steps (accepted and rejected) in the whole run: a budget that keeps any
    /// run from going on for ever, whatever its tick count.
    pub max_steps_total: u64,
    /// Most mode changes within any window of `zeno_window_s` before the run is stopped as Zeno
    /// behaviour (events piling up in time, also across ticks).
    pub zeno_events: usize,
    /// Length of that window, s.
    pub zeno_window_s: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            tolerance: Tolerance {
                rtol: 1e-7,
                atol: 1e-7,
            },
            method: Method::Explicit,
            max_step_s: 1.0,
            max_steps_per_tick: 200_000,
            max_events_per_tick: 200,
            max_speed: 2000.0,
            max_steps_total: 50_000_000,
            zeno_events: 100,
            zeno_window_s: 0.01,
        }
    }
}

/// Counters of the work done, for benchmarks and reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SolverStats {
    /// Accepted integration steps.
    pub steps: u64,
    /// Rejected integration steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Mode changes.
    pub mode_changes: u64,
    /// Distinct modes factored.
    pub modes_factored: u64,
}
