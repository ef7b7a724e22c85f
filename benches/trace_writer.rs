//! The trace writer alone: the default scene's 6 s trace (6001 rows of 30 numbers, 3 MB of text)
//! formatted as `trace.csv` into memory, by shiftlab's writer (`output::csv::write_trace_to`:
//! shortest round-trip numbers by zmij, straight into one byte buffer) and, beside it, by the
//! writer of 7495bbd (each number through `core::fmt`'s `Display` into a `BufWriter`), so that
//! the ratio of the two is the writer's speed-up. The file system is left out: both write to a
//! `Vec<u8>`.

use criterion::{Criterion, criterion_group, criterion_main};
use shiftlab::record::Trace;
use shiftlab::sim::Simulation;
use std::hint::black_box;
use std::io::Write;

/// The trace as 7495bbd wrote it (`Trace::write_csv` there), into `out`.
fn write_with_core_fmt(trace: &Trace, out: &mut Vec<u8>) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(out);
    write!(out, "time_s,phase")?;
    for name in &trace.names()[1..] {
        write!(out, ",{name}")?;
    }
    writeln!(out)?;
    for row in 0..trace.len() {
        let values = trace.row(row);
        write!(out, "{},{}", values[0], trace.phase(row))?;
        for v in &values[1..] {
            write!(out, ",{v}")?;
        }
        writeln!(out)?;
    }
    out.flush()
}

fn bench(c: &mut Criterion) {
    let app = shiftlab::App::new();
    let source = include_str!("../scenes/jeep_wj_45rfe_1_2.ron");
    let loaded = app.load_str("jeep.ron", source).expect("scene loads");
    let trace = Simulation::new(loaded.resolved).run().trace;
    let bytes = {
        let mut out = Vec::new();
        shiftlab::output::csv::write_trace_to(&trace, &mut out).expect("writes");
        out.len()
    };
    let mut group = c.benchmark_group("trace_writer");
    group.sample_size(30);
    group.throughput(criterion::Throughput::Bytes(bytes as u64));
    group.bench_function("shiftlab_zmij", |b| {
        let mut out = Vec::with_capacity(bytes);
        b.iter(|| {
            out.clear();
            shiftlab::output::csv::write_trace_to(black_box(&trace), &mut out).expect("writes");
            black_box(out.len())
        })
    });
    group.bench_function("7495bbd_core_fmt", |b| {
        let mut out = Vec::with_capacity(bytes);
        b.iter(|| {
            out.clear();
            write_with_core_fmt(black_box(&trace), &mut out).expect("writes");
            black_box(out.len())
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
