//! What a run leaves behind for people and tools: `trace.csv`, `summary.json` and PNG plots.

pub mod compare;
pub mod files;
pub mod plots;
pub mod summary;
pub mod trace;

pub use files::{OutputLock, TempFile, write_atomically, write_atomically_synced};
pub use summary::Summary;
pub use trace::{PhaseInterval, Trace};

use crate::sim::RunResult;
use std::io::Write;
use std::path::Path;

/// Writes `trace.csv`, `summary.json` and (if `plots`) the PNG plots into `dir`; returns the
/// names of the files written.
pub fn write_run(
    dir: &Path,
    run: &RunResult,
    summary: &Summary,
    plots: bool,
) -> std::io::Result<Vec<String>> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    write_atomically(&dir.join("trace.csv"), |w| run.trace.write_csv_to(w))?;
    files.push("trace.csv".to_string());
    let json = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)?;
    write_atomically(&dir.join("summary.json"), |w| w.write_all(json.as_bytes()))?;
    files.push("summary.json".to_string());
    if plots {
        let phases: Vec<PhaseInterval> = summary
            .phase_intervals
            .iter()
            .filter(|p| p.name == "torque_phase" || p.name == "inertia_phase" || p.name == "fill")
            .cloned()
            .collect();
        let written = plots::write_run_plots(&run.trace, &phases, dir)
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        files.extend(
            written
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())),
        );
    }
    Ok(files)
}
