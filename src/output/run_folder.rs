//! The output folder of one run, made ready before the run: created, locked, and its trace file
//! opened (as a temporary file), so that a folder that is busy or cannot be written is found
//! before the simulation rather than after it, and a streamed trace has its file.

use super::files::{OutputLock, TempFile, write_atomically};
use super::{PhaseInterval, Summary, plots};
use crate::sim::RunResult;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A run's output folder, ready for its files.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    /// The folder's lock, unless the folder lies inside one locked already (a sweep's case).
    _lock: Option<OutputLock>,
    /// `trace.csv` being written.
    trace: TempFile,
    /// The trace goes to `trace` as the run records it.
    streamed: bool,
}

impl RunFolder {
    /// Creates and locks `dir` and opens its trace file.
    pub fn prepare(dir: &Path) -> std::io::Result<RunFolder> {
        let lock = OutputLock::acquire(dir)?;
        Self::open(dir, Some(lock))
    }

    /// Creates `dir`, a folder inside an output folder locked already (a sweep's `cases/<id>`),
    /// and opens its trace file.
    pub fn prepare_inside_locked(dir: &Path) -> std::io::Result<RunFolder> {
        std::fs::create_dir_all(dir)?;
        Self::open(dir, None)
    }

    fn open(dir: &Path, lock: Option<OutputLock>) -> std::io::Result<RunFolder> {
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            _lock: lock,
            trace: TempFile::create(&dir.join("trace.csv"))?,
            streamed: false,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A handle on the trace file for [`crate::sim::Simulation::stream_trace_to`]: the run
    /// writes its rows there, and [`RunFolder::write`] then only renames it into place.
    pub fn stream_trace(&mut self) -> std::io::Result<std::fs::File> {
        let file = self.trace.file().try_clone()?;
        self.streamed = true;
        Ok(file)
    }

    /// Writes `trace.csv` (unless it was streamed), `summary.json` and (if `plots`) the PNG
    /// plots; returns the names of the files written. A streamed trace whose writing failed is
    /// an error, and the incomplete file is removed.
    pub fn write(
        mut self,
        run: &RunResult,
        summary: &Summary,
        plots: bool,
    ) -> std::io::Result<Vec<String>> {
        if self.streamed {
            if let Some(e) = run.trace_streamed.as_ref().and_then(|s| s.error.as_ref()) {
                return Err(std::io::Error::other(format!("writing the trace: {e}")));
            }
        } else {
            let mut out = std::io::BufWriter::new(self.trace.file());
            run.trace.write_csv_to(&mut out)?;
            out.flush()?;
        }
        self.trace.commit()?;
        let mut files = vec!["trace.csv".to_string()];
        let json = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)?;
        write_atomically(&self.dir.join("summary.json"), |w| {
            w.write_all(json.as_bytes())
        })?;
        files.push("summary.json".to_string());
        if plots {
            let phases: Vec<PhaseInterval> = summary
                .phase_intervals
                .iter()
                .filter(|p| {
                    p.name == "torque_phase" || p.name == "inertia_phase" || p.name == "fill"
                })
                .cloned()
                .collect();
            let written = plots::write_run_plots(&run.trace, &phases, &self.dir)
                .map_err(|e| std::io::Error::other(e.to_string()))?;
            files.extend(
                written
                    .iter()
                    .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())),
            );
        }
        Ok(files)
    }
}
