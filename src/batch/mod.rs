//! Headless batch runs: parameter sweeps over a scene, parallel over cases (one World per case),
//! reproducible (case id → parameters is a pure function), resumable and shardable.

pub mod adapt;
pub mod baseline;
pub mod best;
pub mod cases;
pub mod identity;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod plots;
pub mod results;
pub mod runner;
pub mod spec;

pub use crate::scene::schedule::{GainEntry, GainTable};
pub use baseline::{BaselineShift, baseline_shifts};
pub use best::{Best, best_per_load_case, best_per_load_case_within, gain_table};
pub use results::{CaseResult, Figures, Status};
pub use runner::{
    SweepOptions, SweepReport, check_sweep, merge, merge_into, run_case, run_sweep, run_sweep_in,
};
pub use spec::{ParameterSpec, Sampling, Setting, SweepSpec, Values};

/// Reads a sweep spec file; errors carry file, line, column and field.
pub fn load_spec(path: &std::path::Path) -> Result<SweepSpec, crate::scene::SceneError> {
    let spec: SweepSpec = crate::scene::read_ron(path, "sweep spec")?;
    spec.validate().map_err(|m| crate::scene::SceneError {
        file: path.display().to_string(),
        line: 0,
        column: 0,
        field: String::new(),
        message: m,
    })?;
    Ok(spec)
}
