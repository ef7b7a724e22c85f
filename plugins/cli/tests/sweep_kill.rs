//! A sweep killed with SIGKILL (no chance to clean up) and resumed loses no finished case and
//! changes none: the resumed results equal an uninterrupted run's, byte for byte, and every case
//! the journal held before the kill is still there, unchanged.

mod support;
use support::scratch;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// 40 cases of the closed-loop scene, each stopped at 3.4 s (the shift is over by then).
const SPEC: &str = r#"(
    name: "kill_test",
    sampling: LatinHypercube(count: 40, seed: 9),
    set: [(path: "solver.duration_s", value: 3.4)],
    parameters: [
        (path: "transmission.shifts[0].actuator.torque_phase.slope_Nm_per_s",
         values: Range(from: -4500.0, to: -1500.0, steps: 0), label: "tp_slope"),
        (path: "bodies[vehicle].mass_kg", values: Range(from: 1900.0, to: 2400.0, steps: 0)),
    ],
)"#;

fn sweep(spec: &Path, out: &Path, jobs: usize, resume: bool) -> Command {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/jeep_wj_45rfe_1_2_closed_loop.ron");
    let mut c = Command::new(env!("CARGO_BIN_EXE_shiftlab"));
    c.arg("sweep")
        .arg(scene)
        .arg("--spec")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .arg("--jobs")
        .arg(jobs.to_string())
        .arg("--no-plots")
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if resume {
        c.arg("--resume");
    }
    c
}

/// The complete lines of a journal by case id.
fn journal(dir: &Path) -> BTreeMap<u64, String> {
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap_or_default();
    let complete = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    complete
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a complete journal line");
            (v["id"].as_u64().expect("an id"), l.to_string())
        })
        .collect()
}

#[test]
fn a_sweep_killed_with_sigkill_and_resumed_loses_and_changes_no_case() {
    let dir = scratch("run");
    let spec = dir.join("spec.ron");
    std::fs::write(&spec, SPEC).unwrap();

    // The uninterrupted reference.
    let reference = dir.join("reference");
    let status = sweep(&spec, &reference, 2, false).status().unwrap();
    assert!(status.success());
    let expected = std::fs::read_to_string(reference.join("results.csv")).unwrap();
    assert_eq!(expected.lines().count(), 41, "a header and 40 rows");

    // Killed once some cases (but not all) are in the journal.
    let killed = dir.join("killed");
    let mut child = sweep(&spec, &killed, 2, false).spawn().unwrap();
    let started = Instant::now();
    loop {
        let n = journal(&killed).len();
        if n >= 8 {
            break;
        }
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the sweep ended ({s}) before it could be killed, with {n} cases");
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the sweep makes no progress"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let before = journal(&killed);
    eprintln!("killed with {} of 40 cases in the journal", before.len());
    assert!(
        before.len() < 40,
        "the kill came too late to test anything ({} cases done)",
        before.len()
    );
    assert!(
        !killed.join("results.csv").exists()
            || std::fs::read_to_string(killed.join("results.csv"))
                .unwrap()
                .lines()
                .count()
                >= 1,
        "results.csv, if there, is a whole file"
    );

    // Resumed with another job count: only the missing cases run.
    let status = sweep(&spec, &killed, 1, true).status().unwrap();
    assert!(status.success());
    let after = journal(&killed);
    assert_eq!(after.len(), 40, "every case is in the journal once");
    for (id, line) in &before {
        assert_eq!(after.get(id), Some(line), "case {id} changed or was lost");
    }
    let got = std::fs::read_to_string(killed.join("results.csv")).unwrap();
    assert_eq!(
        got, expected,
        "the resumed results differ from the uninterrupted run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
