//! `trace.csv`: the recording as text. Numbers are written in Rust's shortest round-trip form, so
//! a rerun that produces the same numbers produces the same bytes; the `phase` column follows
//! `time_s`.

use crate::record::Trace;
use std::io::Write;
use std::path::Path;

/// Writes `trace` as CSV to `path`, through a temporary file beside it (see
/// [`super::files::write_atomically`]).
pub fn write_trace(trace: &Trace, path: &Path) -> std::io::Result<()> {
    super::files::write_atomically(path, |out| write_trace_to(trace, out))
}

/// Writes `trace` as CSV into `out`: a header row, then one row per sample.
pub fn write_trace_to(trace: &Trace, out: &mut impl Write) -> std::io::Result<()> {
    write_header(out, trace.names())?;
    for row in 0..trace.len() {
        write_row(out, trace.row(row), trace.phase(row))?;
    }
    out.flush()
}

/// The CSV header of a trace with the numeric columns `names` (`time_s` first).
pub(crate) fn write_header(out: &mut impl Write, names: &[String]) -> std::io::Result<()> {
    write!(out, "time_s,phase")?;
    for name in &names[1..] {
        write!(out, ",{name}")?;
    }
    writeln!(out)
}

/// One CSV row: `values` (`time_s` first), with the phase after the time.
pub(crate) fn write_row(out: &mut impl Write, values: &[f64], phase: &str) -> std::io::Result<()> {
    write!(out, "{},{phase}", values[0])?;
    for v in &values[1..] {
        write!(out, ",{v}")?;
    }
    writeln!(out)
}
