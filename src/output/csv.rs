//! `trace.csv`: the recording as text. Every number is written in its shortest round-trip form
//! by [`zmij`] (the formatter serde_json uses), so that parsing a field gives back the recorded
//! `f64` bit for bit, a rerun that produces the same numbers produces the same bytes, and every
//! number reads as a float: a whole number keeps its `.0` (`0.0`, `1500.0`), a very large or
//! small one is written with an exponent (`1e-7`, `2.5e+20`), and a value never written is
//! `NaN` (`inf`, `-inf` for infinities). The `phase` column follows `time_s`.
//!
//! Rows are formatted straight into one byte buffer, which is written out whenever it holds
//! [`CHUNK_BYTES`], so writing a trace allocates once whatever its length.

use crate::record::Trace;
use std::io::Write;
use std::path::Path;

/// Bytes of formatted rows gathered before they are written out.
pub const CHUNK_BYTES: usize = 1 << 16;

/// Most bytes one number takes in the file, its separator included (`-2.2250738585072014e-308,`
/// is 25).
const MAX_FIELD_BYTES: usize = 26;

/// Writes `trace` as CSV to `path`, through a temporary file beside it (see
/// [`super::files::write_atomically`]).
pub fn write_trace(trace: &Trace, path: &Path) -> std::io::Result<()> {
    super::files::write_atomically(path, |out| write_trace_to(trace, out))
}

/// Writes `trace` as CSV into `out`: a header row, then one row per sample, in chunks of
/// [`CHUNK_BYTES`] (`out` needs no buffering of its own).
pub fn write_trace_to(trace: &Trace, out: &mut impl Write) -> std::io::Result<()> {
    let mut buffer = Vec::with_capacity(chunk_capacity(trace.names().len()));
    write_header(&mut buffer, trace.names());
    for row in 0..trace.len() {
        write_row(&mut buffer, trace.row(row), trace.phase(row));
        if buffer.len() >= CHUNK_BYTES {
            out.write_all(&buffer)?;
            buffer.clear();
        }
    }
    out.write_all(&buffer)?;
    out.flush()
}

/// Capacity of a chunk buffer for rows of `width` numbers: a chunk and one more row (the row
/// that takes it past [`CHUNK_BYTES`]), with room for a long phase name.
pub(crate) fn chunk_capacity(width: usize) -> usize {
    CHUNK_BYTES + width * MAX_FIELD_BYTES + 256
}

/// Appends the CSV header of a trace with the numeric columns `names` (`time_s` first).
pub(crate) fn write_header(out: &mut Vec<u8>, names: &[String]) {
    out.extend_from_slice(b"time_s,phase");
    for name in &names[1..] {
        out.push(b',');
        out.extend_from_slice(name.as_bytes());
    }
    out.push(b'\n');
}

/// Appends one CSV row: `values` (`time_s` first), with the phase after the time.
#[inline]
pub(crate) fn write_row(out: &mut Vec<u8>, values: &[f64], phase: &str) {
    let mut number = zmij::Buffer::new();
    out.reserve(values.len() * MAX_FIELD_BYTES + phase.len() + 2);
    out.extend_from_slice(number.format(values[0]).as_bytes());
    out.push(b',');
    out.extend_from_slice(phase.as_bytes());
    for &v in &values[1..] {
        out.push(b',');
        out.extend_from_slice(number.format(v).as_bytes());
    }
    out.push(b'\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values whose shortest form is awkward: zeros, whole numbers, exponents, subnormals and
    /// the special values.
    const AWKWARD: [f64; 16] = [
        0.0,
        -0.0,
        1.0,
        -34.0,
        1500.0,
        0.1,
        1e-7,
        2.5e20,
        1e16,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        699.9999999999999,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];

    #[test]
    fn every_value_reads_back_bit_for_bit_and_as_a_float() {
        let names: Vec<String> = (0..AWKWARD.len()).map(|i| format!("c{i}")).collect();
        let mut trace = Trace::new(names);
        let mut row = vec![0.25];
        row.extend(AWKWARD);
        trace.push_row(&row, "first");
        let mut text = Vec::new();
        write_trace_to(&trace, &mut text).unwrap();
        let text = String::from_utf8(text).unwrap();
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("time_s,phase,c0,c1,"));
        let fields: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(fields[1], "first");
        for (field, value) in fields[2..].iter().zip(&AWKWARD) {
            let back: f64 = field.parse().unwrap();
            assert!(
                back.to_bits() == value.to_bits() || (back.is_nan() && value.is_nan()),
                "{value:?} written {field}"
            );
            assert!(
                field.contains(['.', 'e']) || ["NaN", "inf", "-inf"].contains(field),
                "{field} would read as an integer"
            );
        }
        assert_eq!(fields[2], "0.0");
        assert_eq!(fields[5], "-34.0");
    }
}
