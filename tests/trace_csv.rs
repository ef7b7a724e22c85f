//! `trace.csv` of real runs, read back as a reader would: every value parses to the recorded
//! `f64` bit for bit, every number is spelt as a float (so that readers that infer column types,
//! such as polars, infer floats), column names are unique, and the trace streamed while the run
//! goes is byte for byte the one written from the held trace.

use shiftlab::output::csv::write_trace_to;
use shiftlab::output::{RunFolder, Trace};
use shiftlab::sim::Simulation;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

fn held_run(path: &Path) -> Trace {
    let loaded = shiftlab::App::new().load_file(path).expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    result.trace
}

/// A number as a type-inferring reader sees a float: digits with a point or an exponent, or one
/// of the special values. An integer-looking field (`0`, `-34`) is what made polars read a
/// column as i64 and then fail on its first fraction.
fn spelt_as_float(field: &str) -> bool {
    if matches!(field, "NaN" | "inf" | "-inf") {
        return true;
    }
    let digits = field.strip_prefix('-').unwrap_or(field);
    let (mantissa, exponent) = match digits.split_once('e') {
        Some((m, e)) => (m, Some(e.strip_prefix(['-', '+']).unwrap_or(e))),
        None => (digits, None),
    };
    let mantissa_ok = match mantissa.split_once('.') {
        Some((a, b)) => {
            !a.is_empty()
                && !b.is_empty()
                && (a.bytes().chain(b.bytes())).all(|c| c.is_ascii_digit())
        }
        None => !mantissa.is_empty() && mantissa.bytes().all(|c| c.is_ascii_digit()),
    };
    let exponent_ok =
        exponent.is_none_or(|e| !e.is_empty() && e.bytes().all(|c| c.is_ascii_digit()));
    mantissa_ok && exponent_ok && (mantissa.contains('.') || exponent.is_some())
}

#[test]
fn every_value_of_real_traces_reads_back_bit_for_bit() {
    for name in [
        "scenes/jeep_wj_45rfe_1_2.ron",
        "scenes/jeep_wj_545rfe.ron",
        "scenes/modelica_coupled_clutches.ron",
    ] {
        let trace = held_run(&scene(name));
        let mut bytes = Vec::new();
        write_trace_to(&trace, &mut bytes).unwrap();
        let text = String::from_utf8(bytes).expect("UTF-8");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[..2], ["time_s", "phase"], "{name}");
        let unique: HashSet<&str> = header.iter().copied().collect();
        assert_eq!(unique.len(), header.len(), "{name}: duplicate column names");
        // The file's columns are the trace's, the phase after the time.
        assert_eq!(header.len(), trace.names().len() + 1, "{name}");
        let mut rows = 0;
        for (row, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), header.len(), "{name} row {row}");
            assert_eq!(fields[1], trace.phase(row));
            let numbers = std::iter::once(fields[0]).chain(fields[2..].iter().copied());
            for (field, &value) in numbers.zip(trace.row(row)) {
                let back: f64 = field
                    .parse()
                    .unwrap_or_else(|e| panic!("{name} row {row}: {field}: {e}"));
                assert!(
                    back.to_bits() == value.to_bits() || (back.is_nan() && value.is_nan()),
                    "{name} row {row}: {value:?} written as {field}"
                );
                assert!(spelt_as_float(field), "{name} row {row}: {field}");
            }
            rows += 1;
        }
        assert_eq!(rows, trace.len(), "{name}");
        assert!(rows > 1000, "{name}: a real trace");
    }
}

#[test]
fn the_spelling_check_tells_floats_from_integers() {
    for f in ["0.0", "-34.0", "1e-7", "2.5e+20", "5e-324", "NaN", "-inf"] {
        assert!(spelt_as_float(f), "{f}");
    }
    for f in ["0", "-34", "1e", ".5", "1.", "abc", ""] {
        assert!(!spelt_as_float(f), "{f}");
    }
}

#[test]
fn a_streamed_trace_is_the_held_trace_byte_for_byte() {
    let path = scene("scenes/jeep_wj_545rfe.ron");
    let held = held_run(&path);
    let mut expected = Vec::new();
    write_trace_to(&held, &mut expected).unwrap();
    let dir = std::env::temp_dir().join(format!("shiftlab_trace_csv_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let app = shiftlab::App::new();
    let loaded = app.load_file(&path).unwrap();
    let mut sim = Simulation::new(loaded.resolved);
    let mut folder = RunFolder::prepare(&dir).unwrap();
    folder.stream(&mut sim, false).unwrap();
    let result = sim.run();
    assert!(result.error.is_none(), "{:?}", result.error);
    assert_eq!(
        result.trace.len(),
        1,
        "without plots the sink keeps the first row only"
    );
    app.write_run_into(folder, &loaded.scene, &result, false)
        .unwrap();
    let streamed = std::fs::read(dir.join("trace.csv")).unwrap();
    assert!(streamed == expected, "the streamed trace differs");
    let _ = std::fs::remove_dir_all(&dir);
}
