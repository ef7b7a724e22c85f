//! The command line where a result cannot be trusted or data could be lost: exit codes, output
//! folders, temporary files. Each test runs the `shiftlab` binary as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An empty scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shiftlab_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn shiftlab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("shiftlab runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The closed-loop scene (its cases are the sweeps' usual ones).
fn closed_loop() -> String {
    root()
        .join("scenes/jeep_wj_45rfe_1_2_closed_loop.ron")
        .display()
        .to_string()
}

#[test]
fn a_sweep_whose_every_case_fails_exits_non_zero() {
    let dir = scratch("all_failed");
    let spec = dir.join("spec.ron");
    std::fs::write(
        &spec,
        r#"(set: [(path: "solver.duration_s", value: 0.01)],
            parameters: [(path: "bodies[vehicle].mass_kg", values: List([-50.0, -60.0]))])"#,
    )
    .unwrap();
    let out = dir.join("out");
    let args = [
        "sweep",
        &closed_loop(),
        "--spec",
        spec.to_str().unwrap(),
        "--out",
    ];
    let o = shiftlab(
        &[&args[..], &[out.to_str().unwrap(), "--no-plots"]].concat(),
        &dir,
    );
    assert!(!o.status.success(), "exit 0 for a sweep with no result");
    assert!(stderr(&o).contains("all 2 cases failed"), "{}", stderr(&o));
    // One good case among them is a result: exit 0.
    std::fs::write(
        &spec,
        r#"(set: [(path: "solver.duration_s", value: 0.01)],
            parameters: [(path: "bodies[vehicle].mass_kg", values: List([-50.0, 2000.0]))])"#,
    )
    .unwrap();
    let out = dir.join("out2");
    let o = shiftlab(
        &[&args[..], &[out.to_str().unwrap(), "--no-plots"]].concat(),
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}
