//! The command line where a result cannot be trusted or data could be lost: exit codes, output
//! folders, temporary files. Each test runs the `shiftlab` binary as a user would.

mod support;
use support::{root, scratch};

use std::path::Path;
use std::process::{Command, Output};

fn shiftlab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("shiftlab runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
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

fn default_scene() -> String {
    root()
        .join("scenes/jeep_wj_45rfe_1_2.ron")
        .display()
        .to_string()
}

/// Names in `dir` that look like temporary files.
fn temporary_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".tmp"))
                .collect()
        })
        .unwrap_or_default()
}

/// Links planted where a run writes (the old fixed temporary names, the outputs themselves)
/// leave the files they point to alone: every output is written to a new file of its own and
/// renamed over the link.
#[cfg(unix)]
#[test]
fn planted_links_in_the_output_folder_are_never_followed() {
    let dir = scratch("links");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let planted = [
        "trace.tmp",
        "summary.tmp",
        "trace.csv",
        "summary.json",
        "output_torque.png",
    ];
    for name in planted {
        let victim = dir.join(format!("victim_{name}"));
        std::fs::write(&victim, "precious").unwrap();
        std::os::unix::fs::symlink(&victim, out.join(name)).unwrap();
    }
    let o = shiftlab(
        &["run", &default_scene(), "--out", out.to_str().unwrap()],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for name in planted {
        let victim = dir.join(format!("victim_{name}"));
        assert_eq!(
            std::fs::read_to_string(&victim).unwrap(),
            "precious",
            "{name} was followed"
        );
    }
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(trace.starts_with("time_s,phase,"));
    let mut left = temporary_files(&out);
    left.sort();
    assert_eq!(left, ["summary.tmp", "trace.tmp"], "only the planted links");
}

/// A write that fails half-way (here a file-size limit, as a full disk would) leaves no
/// temporary file behind and fails the run.
#[cfg(unix)]
#[test]
fn a_failed_write_leaves_no_temporary_file() {
    let dir = scratch("full");
    let out = dir.join("out");
    // 200 blocks of 512 or 1024 bytes: far less than the 3 MB trace. SIGXFSZ ignored, so the
    // write fails with EFBIG instead of killing the process.
    let script = format!(
        "ulimit -f 200; trap '' XFSZ; exec '{}' run '{}' --out '{}' --no-plots",
        env!("CARGO_BIN_EXE_shiftlab"),
        default_scene(),
        out.display()
    );
    let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    assert!(!o.status.success(), "the write cannot have succeeded");
    assert!(stderr(&o).contains("error"), "{}", stderr(&o));
    assert!(
        temporary_files(&out).is_empty(),
        "{:?}",
        temporary_files(&out)
    );
    assert!(
        !out.join("trace.csv").exists(),
        "no half trace under the real name"
    );
}

/// Four runs started at once into one folder: each either writes the whole run or stops at
/// once saying the folder is in use; none exits 0 with another's half-written files (they used
/// to share `trace.tmp`: ENOENT, or exit 0 with a trace cut short or full of NUL bytes).
#[test]
fn concurrent_runs_into_one_folder_never_mix() {
    let dir = scratch("concurrent");
    let reference = dir.join("reference");
    let o = shiftlab(
        &[
            "run",
            &default_scene(),
            "--out",
            reference.to_str().unwrap(),
            "--no-plots",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("shared");
    let children: Vec<std::process::Child> = (0..4)
        .map(|_| {
            Command::new(env!("CARGO_BIN_EXE_shiftlab"))
                .args(["run", &default_scene(), "--out", out.to_str().unwrap()])
                .arg("--no-plots")
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut succeeded = 0;
    for child in children {
        let o = child.wait_with_output().unwrap();
        if o.status.success() {
            succeeded += 1;
        } else {
            assert!(
                stderr(&o).contains("in use by another shiftlab"),
                "{}",
                stderr(&o)
            );
        }
    }
    assert!(succeeded >= 1);
    assert_eq!(
        std::fs::read(out.join("trace.csv")).unwrap(),
        std::fs::read(reference.join("trace.csv")).unwrap(),
        "trace.csv is one whole run's"
    );
    // summary.json, but for its wall-clock time.
    let summary = |dir: &Path| {
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        shiftlab::output::summary::without_wall_time(&text)
    };
    assert_eq!(
        summary(&out),
        summary(&reference),
        "summary.json is one whole run's"
    );
}

/// A folder held by another writer (here this test) is refused by `run`, `sweep` and `merge`
/// before they touch anything in it.
#[test]
fn a_folder_in_use_is_refused_before_anything_runs() {
    let dir = scratch("in_use");
    let out = dir.join("busy");
    let held = shiftlab::output::OutputLock::acquire(&out).unwrap();
    std::fs::write(out.join("journal.jsonl"), "earlier\n").unwrap();
    let spec = dir.join("spec.ron");
    std::fs::write(
        &spec,
        r#"(parameters: [(path: "bodies[vehicle].mass_kg", values: List([2000.0]))])"#,
    )
    .unwrap();
    let out_s = out.to_str().unwrap();
    let scene = default_scene();
    let commands: [Vec<&str>; 3] = [
        vec!["run", &scene, "--out", out_s],
        vec![
            "sweep",
            &scene,
            "--spec",
            spec.to_str().unwrap(),
            "--out",
            out_s,
        ],
        vec!["merge", dir.to_str().unwrap(), "--out", out_s],
    ];
    for args in commands {
        let o = shiftlab(&args, &dir);
        assert!(!o.status.success(), "{args:?}");
        assert!(
            stderr(&o).contains("in use by another shiftlab"),
            "{}",
            stderr(&o)
        );
        // Refused before it ran anything: no run's headline, no sweep progress.
        assert!(
            stdout(&o).is_empty(),
            "{args:?} ran before refusing: {}",
            stdout(&o)
        );
    }
    assert_eq!(
        std::fs::read_to_string(out.join("journal.jsonl")).unwrap(),
        "earlier\n"
    );
    assert!(!out.join("trace.csv").exists());
    drop(held);
}

/// An output folder that cannot be made is an error before the simulation, not after it.
#[test]
fn an_unwritable_output_folder_is_found_before_the_run() {
    let dir = scratch("unwritable");
    std::fs::write(dir.join("a_file"), "").unwrap();
    let out = dir.join("a_file").join("out");
    let o = shiftlab(
        &["run", &default_scene(), "--out", out.to_str().unwrap()],
        &dir,
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("cannot create the folder"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty(), "nothing was simulated");
}

/// Without `--out`, the scene's name picks the folder under `out/`; a name that is a path
/// (`../../x`, an absolute one) stays one plain folder there.
#[test]
fn the_default_folder_stays_inside_out() {
    let dir = scratch("names");
    let cwd = dir.join("a").join("b");
    std::fs::create_dir_all(&cwd).unwrap();
    let text = std::fs::read_to_string(default_scene()).unwrap();
    let absolute = dir.join("abs");
    for (name, folder) in [
        ("../../escaped".to_string(), "_.._escaped".to_string()),
        (
            absolute.display().to_string(),
            absolute.display().to_string().replace('/', "_"),
        ),
    ] {
        let scene = cwd.join("scene.ron");
        let renamed = text.replacen(
            r#"name: "jeep_wj_45rfe_1_2""#,
            &format!("name: {name:?}"),
            1,
        );
        std::fs::write(&scene, renamed).unwrap();
        let o = shiftlab(&["run", scene.to_str().unwrap(), "--no-plots"], &cwd);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            cwd.join("out").join(&folder).join("summary.json").exists(),
            "{name} -> out/{folder}"
        );
    }
    // out/../../escaped from a/b would be a/escaped.
    assert!(
        !dir.join("a").join("escaped").exists(),
        "a run wrote outside out/"
    );
    assert!(!absolute.exists(), "a run wrote to the absolute path");
}

/// The default scene with extra solver settings, written to `dir/name.ron`.
fn default_scene_with(dir: &Path, name: &str, solver_extra: &str) -> String {
    let text = std::fs::read_to_string(default_scene()).unwrap();
    let solver =
        "solver: (method: Implicit, duration_s: 6.0, tick_s: 0.001, rtol: 1e-6, atol: 1e-6";
    assert!(text.contains(solver));
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(
        &path,
        text.replacen(solver, &format!("{solver}{solver_extra}"), 1),
    )
    .unwrap();
    path.display().to_string()
}

/// A trace streamed to disk as it is recorded is byte for byte the held one, and so are the
/// summary and the plots (a trace this short is kept whole for them).
#[test]
fn a_streamed_trace_is_the_held_trace() {
    let dir = scratch("streamed");
    let held = dir.join("held");
    let o = shiftlab(
        &["run", &default_scene(), "--out", held.to_str().unwrap()],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = default_scene_with(&dir, "streamed", ", stream_trace: true");
    let streamed = dir.join("streamed");
    let o = shiftlab(&["run", &scene, "--out", streamed.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in ["trace.csv", "output_torque.png", "speeds.png"] {
        assert!(
            std::fs::read(held.join(file)).unwrap() == std::fs::read(streamed.join(file)).unwrap(),
            "{file} differs"
        );
    }
    // The summaries but for their `run` blocks (another scene file, `stream_trace` set, the
    // wall-clock time).
    let summary = |dir: &Path| {
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
        value
            .as_object_mut()
            .unwrap()
            .remove("run")
            .expect("a run block");
        value
    };
    assert_eq!(summary(&held), summary(&streamed));
}

/// A run of 1e8 ticks passed `check`, then reserved 24 GB for its trace (killed by the kernel),
/// and a 2e4 s run filled 5.1 GB. Both `check` and `run` now refuse such a run at once, saying
/// what would fit.
#[test]
fn a_run_too_large_for_memory_is_refused_before_it_allocates() {
    let dir = scratch("huge");
    // 1e7 ticks: a trace of 5 GB beside 480 MB of quality samples.
    let scene = default_scene_with(&dir, "huge", ", max_steps: 1000000000000");
    let text = std::fs::read_to_string(&scene).unwrap().replacen(
        "duration_s: 6.0",
        "duration_s: 10000.0",
        1,
    );
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("x");
    let commands = [
        vec!["check", scene.as_str()],
        vec!["run", scene.as_str(), "--out", out.to_str().unwrap()],
    ];
    for args in commands {
        let o = shiftlab(&args, &dir);
        assert!(!o.status.success(), "{args:?} accepted it");
        let e = stderr(&o);
        for says in [
            "solver.max_memory_MB",
            "solver.record_every:",
            "MB for its trace",
        ] {
            assert!(e.contains(says), "{args:?}: `{e}` should say `{says}`");
        }
        assert!(stdout(&o).is_empty(), "{args:?} ran: {}", stdout(&o));
    }
    assert!(!out.exists(), "run made no folder");
}

/// A streamed trace that cannot be written (a file-size limit, as a full disk) stops the run,
/// fails it, and leaves no temporary file.
#[cfg(unix)]
#[test]
fn a_streamed_trace_that_cannot_be_written_fails_the_run() {
    let dir = scratch("stream_full");
    let scene = default_scene_with(&dir, "long", ", stream_trace: true");
    let text = std::fs::read_to_string(&scene).unwrap().replacen(
        "duration_s: 6.0",
        "duration_s: 600.0",
        1,
    );
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let script = format!(
        "ulimit -f 2000; trap '' XFSZ; exec '{}' run '{scene}' --out '{}' --no-plots",
        env!("CARGO_BIN_EXE_shiftlab"),
        out.display()
    );
    let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("writing the trace failed"),
        "{}",
        stderr(&o)
    );
    assert!(
        temporary_files(&out).is_empty(),
        "{:?}",
        temporary_files(&out)
    );
    assert!(!out.join("trace.csv").exists());
    // It stopped soon after the file was full (2000 blocks, about 2 s of this trace), not at the
    // end of the 600 s: the message gives the time it stopped at.
    let e = stderr(&o);
    let stopped_s: f64 = e
        .split("at t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no stop time in {e}"));
    assert!(stopped_s < 60.0, "stopped at {stopped_s} s: {e}");
}
