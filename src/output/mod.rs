//! What a run leaves behind for people and tools: `trace.csv`, `summary.json` and PNG plots.

pub mod compare;
pub mod files;
pub mod plots;
pub mod run_folder;
pub mod summary;
pub mod trace;
pub mod trace_budget;
pub mod trace_sink;

pub use files::{OutputLock, TempFile, write_atomically, write_atomically_synced};
pub use run_folder::RunFolder;
pub use summary::Summary;
pub use trace::{PhaseInterval, Trace};

use crate::sim::RunResult;
use std::path::Path;

/// Writes `trace.csv`, `summary.json` and (if `plots`) the PNG plots into `dir`, a folder inside
/// an output folder that is locked already (a sweep's case), or one no other writer uses;
/// returns the names of the files written. A run on its own writes through a [`RunFolder`].
pub fn write_run(
    dir: &Path,
    run: &RunResult,
    summary: &Summary,
    plots: bool,
) -> std::io::Result<Vec<String>> {
    RunFolder::prepare_inside_locked(dir)?.write(run, summary, plots)
}
