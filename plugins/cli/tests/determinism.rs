//! Determinism: the same scene (and seed) gives a bit-identical trace and summary on every run,
//! and a sweep's per-case traces and results do not depend on `--jobs`.

mod support;
use support::{root, scratch};

use std::path::Path;
use std::process::Command;

fn shiftlab(args: &[&std::ffi::OsStr]) {
    let out = Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "shiftlab {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A file's bytes; of a `summary.json`, with the value of `run.wall_time_s` taken out, the one
/// figure that is wall-clock time (see `shiftlab::output::summary::without_wall_time`).
fn bytes(path: &Path) -> Vec<u8> {
    let read = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.file_name().is_some_and(|n| n == "summary.json") {
        let text = String::from_utf8(read).expect("UTF-8");
        assert!(text.contains("\"wall_time_s\": "), "{}", path.display());
        shiftlab::output::summary::without_wall_time(&text).into_bytes()
    } else {
        read
    }
}

#[test]
fn repeated_runs_are_bit_identical() {
    // The scene with seeded actuator noise: the seed, not the run, decides the noise.
    let dir = scratch("runs");
    let scene = root().join("scenes/jeep_wj_45rfe_1_2_closed_loop_actuator_noise.ron");
    for i in 0..3 {
        let out = dir.join(i.to_string());
        shiftlab(&[
            "run".as_ref(),
            scene.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--no-plots".as_ref(),
        ]);
    }
    for file in ["trace.csv", "summary.json"] {
        let first = bytes(&dir.join("0").join(file));
        assert!(!first.is_empty());
        for i in 1..3 {
            assert!(
                bytes(&dir.join(i.to_string()).join(file)) == first,
                "run {i}'s {file} differs from run 0's"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_traces_and_results_do_not_depend_on_jobs() {
    let dir = scratch("jobs");
    let spec = dir.join("spec.ron");
    std::fs::write(
        &spec,
        r#"(
    name: "det",
    sampling: LatinHypercube(count: 6, seed: 4),
    keep_traces: true,
    set: [(path: "solver.duration_s", value: 3.4)],
    parameters: [
        (path: "transmission.shifts[0].actuator.torque_phase.slope_Nm_per_s",
         values: Range(from: -4500.0, to: -1500.0, steps: 0), label: "tp_slope"),
        (path: "bodies[vehicle].mass_kg", values: Range(from: 1900.0, to: 2400.0, steps: 0)),
    ],
)"#,
    )
    .unwrap();
    let scene = root().join("scenes/jeep_wj_45rfe_1_2_closed_loop_actuator_noise.ron");
    for jobs in ["1", "2"] {
        let out = dir.join(jobs);
        shiftlab(&[
            "sweep".as_ref(),
            scene.as_os_str(),
            "--spec".as_ref(),
            spec.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--jobs".as_ref(),
            jobs.as_ref(),
            "--no-plots".as_ref(),
        ]);
    }
    assert!(bytes(&dir.join("1/results.csv")) == bytes(&dir.join("2/results.csv")));
    for id in 0..6 {
        for file in ["trace.csv", "summary.json"] {
            let case =
                |jobs: &str| bytes(&dir.join(jobs).join("cases").join(id.to_string()).join(file));
            assert!(
                case("1") == case("2"),
                "case {id}'s {file} depends on --jobs"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
