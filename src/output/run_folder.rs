//! The output folder of one run, made ready before the run: created, locked, and its trace file
//! opened (as a temporary file), so that a folder that is busy or cannot be written is found
//! before the simulation rather than after it, and a streamed trace has its file.

use super::files::{OutputLock, TempFile, write_atomically};
use super::report::{Outputs, RunView};
use super::trace_sink::TraceSink;
use crate::sim::Simulation;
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

    /// Streams `sim`'s trace into this folder's `trace.csv` as it is recorded (see
    /// [`crate::sim::Simulation::stream_trace_to`]); [`RunFolder::write`] then only renames it
    /// into place.
    pub fn stream(&mut self, sim: &mut Simulation) -> std::io::Result<()> {
        let file = self.trace.file().try_clone()?;
        let rows = sim.recording_plan(true).rows;
        let sink = TraceSink::new(file, sim.column_names(), rows);
        sim.stream_trace_to(Box::new(sink));
        self.streamed = true;
        Ok(())
    }

    /// Writes `trace.csv` (unless it was streamed), `summary.json`, the reports and (if `plots`)
    /// the plots of `outputs`; returns the names of the files written. A streamed trace whose
    /// writing failed is an error, and the incomplete file is removed.
    pub fn write(
        mut self,
        outputs: &Outputs,
        view: &RunView<'_>,
        plots: bool,
    ) -> std::io::Result<Vec<String>> {
        let run = view.run;
        if self.streamed {
            if let Some(e) = run.trace_streamed.as_ref().and_then(|s| s.error.as_ref()) {
                return Err(std::io::Error::other(format!("writing the trace: {e}")));
            }
        } else {
            let mut out = std::io::BufWriter::new(self.trace.file());
            super::csv::write_trace_to(&run.trace, &mut out)?;
            out.flush()?;
        }
        self.trace.commit()?;
        let mut files = vec!["trace.csv".to_string()];
        let json = outputs.summary_json(view).map_err(std::io::Error::other)?;
        write_atomically(&self.dir.join("summary.json"), |w| {
            w.write_all(json.as_bytes())
        })?;
        files.push("summary.json".to_string());
        let names = |paths: Vec<PathBuf>| -> Vec<String> {
            paths
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect()
        };
        files.extend(names(outputs.write_reports(view, &self.dir)?));
        if plots {
            let written = outputs
                .draw(view, &self.dir)
                .map_err(|e| std::io::Error::other(e.to_string()))?;
            files.extend(names(written));
        }
        Ok(files)
    }
}
