//! What a run leaves behind for people and tools: `trace.csv`, `summary.json` and PNG plots.

pub mod plots;
pub mod trace;

pub use trace::{PhaseInterval, Trace};
