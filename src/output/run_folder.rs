//! The output folder of one run, made ready before the run: created, locked, cleared of the
//! previous run's files, and its trace file opened (as a temporary file), so that a folder that
//! is busy or cannot be written is found before the simulation rather than after it, and a
//! streamed trace has its file.
//!
//! A rerun into a folder that holds an earlier run's results (of the same scene or another)
//! **cleans** it: every run lists the files it wrote in [`MANIFEST_FILE`], and the next run into
//! the folder removes exactly those before it writes, so no plot of an earlier run (of another
//! scene, or of a shift this run does not make) survives beside the new results. A folder an
//! older shiftlab wrote (a `summary.json` and no list) loses the files a run writes there:
//! `trace.csv`, `trace.parquet`, `summary.json`, `shift_quality.md` and every `.png` and `.svg`.
//! Anything else in the folder is left alone.

use super::TraceFormat;
use super::files::{OutputLock, TempFile, write_atomically};
use super::report::{Outputs, RunView};
use super::trace_sink::TraceSink;
use crate::sim::Simulation;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The list of the files the last run wrote into its folder, one name a line.
pub const MANIFEST_FILE: &str = ".shiftlab.files";

/// A run's output folder, ready for its files.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    /// The folder's lock, unless the folder lies inside one locked already (a sweep's case).
    _lock: Option<OutputLock>,
    /// The trace file being written.
    trace: TempFile,
    /// Its format.
    format: TraceFormat,
    /// The trace goes to `trace` as the run records it.
    streamed: bool,
}

impl RunFolder {
    /// Creates and locks `dir` and opens its trace file, `trace.csv`.
    pub fn prepare(dir: &Path) -> std::io::Result<RunFolder> {
        Self::prepare_as(dir, TraceFormat::Csv)
    }

    /// Creates and locks `dir` and opens its trace file in `format`; an error for a format
    /// this build does not write.
    pub fn prepare_as(dir: &Path, format: TraceFormat) -> std::io::Result<RunFolder> {
        if !format.available() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::Unsupported,
                "this shiftlab was built without Parquet: build it with the cargo feature \
                 `parquet` (cargo build --release --features parquet, at the repository root)",
            ));
        }
        let lock = OutputLock::acquire(dir)?;
        Self::open(dir, Some(lock), format)
    }

    /// Creates `dir`, a folder inside an output folder locked already (a sweep's `cases/<id>`),
    /// and opens its trace file.
    pub fn prepare_inside_locked(dir: &Path) -> std::io::Result<RunFolder> {
        std::fs::create_dir_all(dir)?;
        Self::open(dir, None, TraceFormat::Csv)
    }

    fn open(
        dir: &Path,
        lock: Option<OutputLock>,
        format: TraceFormat,
    ) -> std::io::Result<RunFolder> {
        remove_previous_run(dir)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            _lock: lock,
            trace: TempFile::create(&dir.join(format.file_name()))?,
            format,
            streamed: false,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Streams `sim`'s trace into this folder's `trace.csv` as it is recorded (see
    /// [`crate::sim::Simulation::stream_trace_to`]); [`RunFolder::write`] then only renames it
    /// into place. With `plots`, every k-th row stays in memory for them (all of a run of up to
    /// [`crate::record::budget::PLOT_ROWS`] rows); without, none does.
    pub fn stream(&mut self, sim: &mut Simulation, plots: bool) -> std::io::Result<()> {
        if self.format != TraceFormat::Csv {
            return Err(std::io::Error::new(
                std::io::ErrorKind::Unsupported,
                "only a CSV trace is streamed (a Parquet trace is written after the run)",
            ));
        }
        let file = self.trace.file().try_clone()?;
        let rows = sim.recording_plan(true).rows;
        let names = sim.column_names();
        let sink = if plots {
            TraceSink::new(file, names, rows)
        } else {
            TraceSink::without_plots(file, names)
        };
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
            match self.format {
                TraceFormat::Csv => super::csv::write_trace_to(&run.trace, self.trace.file())?,
                #[cfg(feature = "parquet")]
                TraceFormat::Parquet => {
                    super::trace_parquet::write_trace_parquet(&run.trace, self.trace.file())?
                }
                #[cfg(not(feature = "parquet"))]
                TraceFormat::Parquet => unreachable!("refused by RunFolder::prepare_as"),
            }
        }
        self.trace.commit()?;
        let mut files = vec![self.format.file_name().to_string()];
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
        let list: String = files.iter().map(|f| format!("{f}\n")).collect();
        write_atomically(&self.dir.join(MANIFEST_FILE), |w| {
            w.write_all(list.as_bytes())
        })?;
        Ok(files)
    }
}

/// Removes the files of the run that wrote into `dir` before (see the module's text).
fn remove_previous_run(dir: &Path) -> std::io::Result<()> {
    let manifest = dir.join(MANIFEST_FILE);
    let listed = match std::fs::read_to_string(&manifest) {
        Ok(text) => text.lines().map(str::to_string).collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if !dir.join("summary.json").exists() {
                return Ok(());
            }
            older_run_files(dir)?
        }
        Err(e) => return Err(e),
    };
    for name in listed {
        // Only plain names of this folder; never a path, a hidden file or the lock.
        let plain = !name.is_empty()
            && !name.starts_with('.')
            && Path::new(&name).file_name() == Some(std::ffi::OsStr::new(&name));
        if !plain {
            continue;
        }
        match std::fs::remove_file(dir.join(&name)) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(std::io::Error::new(
                    e.kind(),
                    format!(
                        "{}: cannot remove the earlier run's {name}: {e}",
                        dir.display()
                    ),
                ));
            }
        }
    }
    match std::fs::remove_file(&manifest) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// The files in `dir` a run of an older shiftlab (which kept no list) wrote.
fn older_run_files(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let name = entry?.file_name().to_string_lossy().into_owned();
        let ours = matches!(
            name.as_str(),
            "trace.csv" | "trace.parquet" | "summary.json" | "shift_quality.md"
        ) || name.ends_with(".png")
            || name.ends_with(".svg");
        if ours {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}
