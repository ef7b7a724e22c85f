//! `results.parquet` (feature `parquet`): read back with the parquet crate's reader, it holds the
//! rows of `results.csv` — ids, parameters, figures, status and error — for a hand-made result
//! set over several row groups, and for a sweep and its merge.
#![cfg(feature = "parquet")]

mod support {
    pub mod scratch;
}

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::{Field, RowAccessor};
use shiftlab::batch::{CaseResult, Figures, Status, SweepOptions, SweepSpec, merge, run_sweep};
use std::path::Path;

fn out(name: &str) -> support::scratch::Scratch {
    support::scratch::scratch("shiftlab_parquet", name)
}

/// The fields of one CSV line (quoted fields as `results.csv` writes them).
fn csv_fields(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut field)),
            c => field.push(c),
        }
    }
    fields.push(field);
    fields
}

/// A row as read from either file: id, doubles (parameters then figures), status, error.
type Row = (i64, Vec<f64>, String, Option<String>);

fn read_csv(path: &Path) -> (Vec<String>, Vec<Row>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = csv_fields(lines.next().unwrap());
    let rows = lines
        .map(|l| {
            let f = csv_fields(l);
            let n = f.len();
            let doubles = f[1..n - 2].iter().map(|v| v.parse().unwrap()).collect();
            let error = (!f[n - 1].is_empty()).then(|| f[n - 1].clone());
            (f[0].parse().unwrap(), doubles, f[n - 2].clone(), error)
        })
        .collect();
    (header, rows)
}

/// The column names, the rows and the number of row groups of a Parquet file.
fn read_parquet(path: &Path) -> (Vec<String>, Vec<Row>, usize) {
    let reader = SerializedFileReader::try_from(path).unwrap();
    let groups = reader.metadata().num_row_groups();
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let names: Vec<String> = schema.columns().iter().map(|c| c.name().into()).collect();
    let n = names.len();
    let rows = reader
        .get_row_iter(None)
        .unwrap()
        .map(|row| {
            let row = row.unwrap();
            let doubles = (1..n - 2).map(|i| row.get_double(i).unwrap()).collect();
            let error = match row.get_column_iter().nth(n - 1).unwrap().1 {
                Field::Null => None,
                Field::Str(s) => Some(s.clone()),
                other => panic!("error column holds {other:?}"),
            };
            let status = row.get_string(n - 2).unwrap().clone();
            (row.get_long(0).unwrap(), doubles, status, error)
        })
        .collect();
    (names, rows, groups)
}

/// Both files of `dir` hold the same columns and rows (NaN where the CSV says NaN); returns the
/// rows.
fn same_rows(dir: &Path) -> Vec<Row> {
    let (csv_header, csv) = read_csv(&dir.join("results.csv"));
    let (names, parquet, _) = read_parquet(&dir.join("results.parquet"));
    assert_eq!(names, csv_header);
    assert_eq!(parquet.len(), csv.len());
    for (p, c) in parquet.iter().zip(&csv) {
        assert_eq!((p.0, &p.2, &p.3), (c.0, &c.2, &c.3));
        assert_eq!(p.1.len(), c.1.len());
        for (a, b) in p.1.iter().zip(&c.1) {
            assert!(
                a == b || (a.is_nan() && b.is_nan()),
                "case {}: {a} vs {b}",
                p.0
            );
        }
    }
    parquet
}

#[test]
fn the_parquet_file_holds_the_csv_rows_over_several_row_groups() {
    let columns = vec![
        "tp_slope".to_string(),
        "bodies[vehicle].mass_kg".to_string(),
    ];
    let n = 2 * shiftlab::batch::parquet::ROW_GROUP_ROWS + 1;
    // Out of id order, with one id twice (the first is kept, as in results.csv).
    let mut rows: Vec<CaseResult> = (0..n)
        .rev()
        .map(|id| {
            let failed = id % 7 == 3;
            let mut figures = Figures::missing();
            if !failed {
                figures.shift_time_s = 0.5 + id as f64 * 1e-6;
                figures.jerk_shift = id as f64 / 3.0;
            }
            CaseResult {
                id,
                params: vec![-1500.0 - id as f64, 2000.0 + 0.1 * id as f64],
                status: if failed { Status::Failed } else { Status::Ok },
                error: failed.then(|| format!("case {id}: mass must be > 0, \"got\" -50")),
                figures,
            }
        })
        .collect();
    let mut again = rows[5].clone();
    again.status = Status::Panicked;
    rows.push(again);
    let dir = out("handmade");
    shiftlab::batch::results::write_csv(&dir.join("results.csv"), &columns, &rows).unwrap();
    shiftlab::batch::parquet::write_parquet(&dir.join("results.parquet"), &columns, &rows).unwrap();
    assert!(!dir.join("results.parquet.tmp").exists());

    let (names, _, groups) = read_parquet(&dir.join("results.parquet"));
    assert_eq!(
        groups,
        3,
        "one row group per {} rows",
        shiftlab::batch::parquet::ROW_GROUP_ROWS
    );
    // Index among the doubles (the names start with `id`).
    let shift_time = names.iter().position(|c| c == "shift_time_s").unwrap() - 1;
    let read = same_rows(&dir);
    let ids: Vec<i64> = read.iter().map(|r| r.0).collect();
    assert_eq!(ids, (0..n as i64).collect::<Vec<_>>());
    // A parameter, a figure, a status and an error, checked against what went in.
    let r = &read[11];
    assert_eq!(r.1[0], -1511.0);
    assert_eq!(r.1[shift_time], 0.5 + 11.0 * 1e-6);
    assert_eq!((r.2.as_str(), r.3.as_deref()), ("ok", None));
    let bad = &read[3];
    assert!(bad.1[shift_time].is_nan());
    assert_eq!(bad.2, "failed");
    assert_eq!(
        bad.3.as_deref(),
        Some("case 3: mass must be > 0, \"got\" -50")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_and_its_merge_write_results_parquet() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_45rfe_1_2_closed_loop.ron");
    let base = shiftlab::App::new()
        .load_file(&path)
        .expect("scene loads")
        .scene;
    let spec: SweepSpec = shiftlab::scene::parse_ron(
        "<test spec>",
        r#"(set: [(path: "solver.duration_s", value: 3.4)],
            parameters: [(path: "bodies[vehicle].mass_kg", values: List([2100.0, -50.0, 2300.0]))])"#,
    )
    .unwrap();
    let dir = out("sweep");
    let opts = SweepOptions {
        out: dir.to_path_buf(),
        jobs: 2,
        shard: (0, 1),
        resume: false,
        progress: false,
        stop: None,
    };
    run_sweep(&shiftlab::App::new(), &base, &spec, &opts).unwrap();
    let rows = same_rows(&dir);
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(rows[1].1[0], -50.0);
    assert_eq!(rows[1].2, "failed");
    assert!(rows[1].3.as_deref().unwrap().contains("mass"));
    assert_eq!(rows[2].2, "ok");
    assert!(rows[2].1[1..].iter().any(|v| v.is_finite()));

    let merged = out("merged");
    assert_eq!(merge(&[dir.to_path_buf()], &merged).unwrap(), 3);
    let again = same_rows(&merged);
    assert_eq!(again.len(), rows.len());
    for (a, b) in again.iter().zip(&rows) {
        assert_eq!((a.0, &a.2, &a.3), (b.0, &b.2, &b.3));
        assert_eq!(
            a.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&merged);
}

/// `trace.parquet` of a real run (`RunFolder::prepare_as` with Parquet, as `shiftlab run
/// --format parquet` writes it) holds the held trace: the CSV's columns in order, every value
/// bit for bit, every row's phase.
#[test]
fn a_parquet_trace_holds_the_trace_bit_for_bit() {
    use shiftlab::output::{RunFolder, TraceFormat};
    let dir = out("trace");
    let app = shiftlab::App::new();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_545rfe.ron");
    let loaded = app.load_file(&scene).unwrap();
    let sim = shiftlab::sim::Simulation::new(loaded.resolved);
    let folder = RunFolder::prepare_as(&dir.join("run"), TraceFormat::Parquet).unwrap();
    let result = sim.run();
    let (_, files) = app
        .write_run_into(folder, &loaded.scene, &result, false)
        .unwrap();
    assert_eq!(files[0], "trace.parquet");
    assert!(!dir.join("run/trace.csv").exists());
    let trace = &result.trace;
    let reader = SerializedFileReader::try_from(dir.join("run/trace.parquet").as_path()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let names: Vec<String> = schema.columns().iter().map(|c| c.name().into()).collect();
    let mut expected = vec!["time_s".to_string(), "phase".to_string()];
    expected.extend(trace.names()[1..].iter().cloned());
    assert_eq!(names, expected);
    let mut rows = 0;
    for (r, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        assert_eq!(row.get_string(1).unwrap(), trace.phase(r));
        let values = trace.row(r);
        for (i, &v) in values.iter().enumerate() {
            let column = if i == 0 { 0 } else { i + 1 };
            let read = row.get_double(column).unwrap();
            assert!(
                read.to_bits() == v.to_bits() || (read.is_nan() && v.is_nan()),
                "row {r} column {}: {read} against {v}",
                names[column]
            );
        }
        rows += 1;
    }
    assert_eq!(rows, trace.len());
    assert!(rows > 1000);
}
