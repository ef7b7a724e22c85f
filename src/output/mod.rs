//! What a run leaves behind for people and tools: `trace.csv`, `summary.json` (its sections, see
//! [`report`]) and PNG plots; and the comparison of several runs. Every file is written through a
//! temporary file beside it ([`files`]), into a folder that one writer holds ([`RunFolder`],
//! [`OutputLock`]).

pub mod compare;
pub mod csv;
pub mod files;
pub mod plots;
pub mod report;
pub mod run_folder;
pub mod shift_plots;
pub mod summary;
#[cfg(feature = "parquet")]
pub mod trace_parquet;
pub mod trace_sink;

pub use crate::record::Trace;
pub use crate::shift::PhaseInterval;
pub use files::{OutputLock, TempFile, write_atomically, write_atomically_synced};
pub use report::{Outputs, Plot, Report, RunView, SummarySection};
pub use run_folder::RunFolder;
pub use summary::Summary;

use std::path::Path;

/// The file format of a run's trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceFormat {
    /// `trace.csv` (see [`csv`]).
    #[default]
    Csv,
    /// `trace.parquet`, with the cargo feature `parquet` (see `trace_parquet`).
    Parquet,
}

impl TraceFormat {
    /// The trace's file name.
    pub fn file_name(self) -> &'static str {
        match self {
            TraceFormat::Csv => "trace.csv",
            TraceFormat::Parquet => "trace.parquet",
        }
    }

    /// Whether this build writes the format (Parquet needs the `parquet` feature).
    pub fn available(self) -> bool {
        self == TraceFormat::Csv || cfg!(feature = "parquet")
    }
}

/// Writes `trace.csv`, `summary.json`, the registered reports and (if `plots`) the registered
/// plots into `dir`, a folder inside an output folder that is locked already (a sweep's case) or
/// one no other writer uses; returns the names of the files written. A run on its own writes
/// through a [`RunFolder`] it prepared before it ran.
pub fn write_run(
    dir: &Path,
    outputs: &Outputs,
    view: &RunView<'_>,
    plots: bool,
) -> std::io::Result<Vec<String>> {
    RunFolder::prepare_inside_locked(dir)?.write(outputs, view, plots)
}
