//! The output contract of `shiftlab run` and `compare`, checked as a reader of the files would:
//! summary.json against its JSON Schema (schemas/summary.schema.json), its per-shift entries
//! against the trace's own phase column, the headline's line per shift, `compare --shift`, and a
//! rerun into a folder that holds another scene's results.

mod support;
use support::{root, scratch};

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn shiftlab(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "shiftlab {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn scene(name: &str) -> String {
    root().join(name).display().to_string()
}

fn run(scene_file: &str, out: &Path, plots: bool) -> (Value, String) {
    let mut args = vec!["run", scene_file, "--out", out.to_str().unwrap()];
    if !plots {
        args.push("--no-plots");
    }
    let o = shiftlab(&args);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    (
        serde_json::from_str(&text).unwrap(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

fn validator() -> jsonschema::Validator {
    let text = std::fs::read_to_string(root().join("schemas/summary.schema.json")).unwrap();
    let schema: Value = serde_json::from_str(&text).unwrap();
    jsonschema::validator_for(&schema).expect("the schema is a valid JSON Schema")
}

fn errors(validator: &jsonschema::Validator, summary: &Value) -> Vec<String> {
    validator
        .iter_errors(summary)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect()
}

/// The shifts the trace's `phase` column shows: each run of shift phases (fill, torque phase,
/// inertia phase) between two gears, as (gear before, gear after or `None` at the end).
fn shifts_in_trace(trace: &Path) -> Vec<(String, Option<String>)> {
    let text = std::fs::read_to_string(trace).unwrap();
    let stages = ["fill", "torque_phase", "inertia_phase"];
    let mut shifts = Vec::new();
    let mut gear: Option<String> = None;
    let mut shifting = false;
    for line in text.lines().skip(1) {
        let phase = line.split(',').nth(1).unwrap();
        if stages.contains(&phase) {
            if !shifting {
                shifts.push((gear.clone().unwrap_or_default(), None));
                shifting = true;
            }
        } else {
            if shifting {
                shifts.last_mut().unwrap().1 = Some(phase.to_string());
                shifting = false;
            }
            gear = Some(phase.to_string());
        }
    }
    shifts
}

#[test]
fn summaries_of_real_runs_follow_the_schema_and_list_every_shift() {
    let validator = validator();
    let dir = scratch("schema");
    // (scene, shifts it makes): the launches' counts are the issue's (4 for the 545RFE, 3 for
    // the 440-T4); the trace's phase column says the same independently below.
    for (file, count) in [
        ("scenes/jeep_wj_45rfe_1_2.ron", 1),
        ("scenes/jeep_wj_545rfe.ron", 4),
        ("plugins/band_brake/scenes/gm_a_body_440t4.ron", 3),
        (
            "plugins/clutch_to_clutch/scenes/jeep_wj_545rfe_kickdown_3_2.ron",
            3,
        ),
        ("scenes/modelica_coupled_clutches.ron", 0),
        // A force element's events (a backlash's contacts) are listed with the others.
        ("scenes/modelica_backlash.ron", 0),
    ] {
        let out = dir.join(Path::new(file).file_stem().unwrap());
        let path = scene(file);
        let (summary, stdout) = run(&path, &out, false);
        let errs = errors(&validator, &summary);
        assert!(errs.is_empty(), "{file}: {errs:#?}");
        let shifts = summary["shifts"].as_array().unwrap();
        assert_eq!(shifts.len(), count, "{file}");
        let in_trace = shifts_in_trace(&out.join("trace.csv"));
        assert_eq!(in_trace.len(), count, "{file}: the trace's phases");
        for (i, (s, (from, to))) in shifts.iter().zip(&in_trace).enumerate() {
            assert_eq!(s["number"], i + 1, "{file}");
            assert_eq!(s["from"], from.as_str(), "{file} shift {i}");
            assert_eq!(s["to"].as_str(), to.as_deref(), "{file} shift {i}");
            assert_eq!(s["completed"], true, "{file} shift {i}");
            let phases = &s["phases"];
            let command = s["command_s"].as_f64().unwrap();
            assert_eq!(phases["fill"]["start_s"].as_f64(), Some(command));
            for phase in ["fill", "inertia_phase", "shift", "after_lock"] {
                assert!(phases[phase].is_object(), "{file} shift {i}: {phase}");
            }
            // The shift ends at the lock, where the window after it starts.
            assert_eq!(phases["shift"]["end_s"], phases["inertia_phase"]["end_s"]);
            assert_eq!(phases["after_lock"]["start_s"], phases["shift"]["end_s"]);
            assert!(phases["after_lock"]["clutch_energy_J"].is_null());
            if s["direction"] == "Up" {
                // An upshift hands the torque over first.
                let tp = &phases["torque_phase"];
                assert_eq!(
                    tp["end_s"], phases["inertia_phase"]["start_s"],
                    "{file} {i}"
                );
                assert_eq!(tp["start_s"], phases["shift"]["start_s"], "{file} {i}");
                assert!(tp["clutch_energy_J"].as_f64().unwrap() > 0.0, "{file} {i}");
            }
        }
        // The headline: a line for the run and one per shift.
        let lines = stdout.lines().filter(|l| l.starts_with("  shift ")).count();
        assert_eq!(lines, count, "{file}: {stdout}");
        // The run block names the file and its content.
        assert_eq!(summary["run"]["scene_file"], path.as_str());
        let digest = summary["run"]["scene_sha256"].as_str().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(
            digest,
            shiftlab::scene::origin::sha256_hex(&bytes),
            "{file}"
        );
        assert_eq!(summary["run"]["tool_version"], env!("CARGO_PKG_VERSION"));
        // Losses by name, in J.
        let losses = summary["energy_balance"]["losses_J"].as_object().unwrap();
        assert!(losses.contains_key("lock_projection"), "{file}");
    }
    // The 545RFE's first shift hands over from a one-way clutch (no tie-up); its others from
    // clutches. The 45RFE's scene has a turbine, so flare is measured.
    let (summary, _) = run(
        &scene("scenes/jeep_wj_545rfe.ron"),
        &dir.join("again"),
        false,
    );
    assert!(summary["shifts"][0]["tieup_Nm"].is_null());
    assert!(summary["shifts"][1]["tieup_Nm"].as_f64().unwrap() > 0.0);
    assert!(summary["shifts"][0]["flare_rad_s"].as_f64().unwrap() >= 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A change that breaks a summary.
type Breaking = fn(&mut Value);

#[test]
fn the_schema_rejects_a_summary_that_breaks_the_contract() {
    let validator = validator();
    let dir = scratch("reject");
    let (good, _) = run(&scene("scenes/jeep_wj_45rfe_1_2.ron"), &dir, false);
    assert!(errors(&validator, &good).is_empty());
    let breakages: [(&str, Breaking); 5] = [
        ("losses as pairs", |s| {
            s["energy_balance"]["losses_J"] = serde_json::json!([["engine", 1.0]])
        }),
        ("old unit spelling", |s| {
            let eb = s["energy_balance"].as_object_mut().unwrap();
            let v = eb.remove("residual_J").unwrap();
            eb.insert("residual_j".into(), v);
        }),
        ("no run block", |s| {
            s.as_object_mut().unwrap().remove("run");
        }),
        ("an old format", |s| s["format_version"] = 1.into()),
        ("an unknown phase", |s| {
            s["shifts"][0]["phases"]["coast"] = s["shifts"][0]["phases"]["fill"].clone()
        }),
    ];
    for (what, breaking) in breakages {
        let mut bad = good.clone();
        breaking(&mut bad);
        assert!(!errors(&validator, &bad).is_empty(), "{what} passed");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_rerun_into_another_scenes_folder_leaves_none_of_its_files() {
    let dir = scratch("rerun");
    let out = dir.join("out");
    // The 545RFE launch with plots, then the 1-2 upshift without into the same folder.
    run(&scene("scenes/jeep_wj_545rfe.ron"), &out, true);
    let pngs = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
            .collect();
        names.sort();
        names
    };
    assert!(!pngs(&out).is_empty(), "the first run drew plots");
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (summary, _) = run(&scene("scenes/jeep_wj_45rfe_1_2.ron"), &out, false);
    assert_eq!(summary["scene"], "jeep_wj_45rfe_1_2");
    assert_eq!(pngs(&out), Vec::<String>::new(), "stale plots survived");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine",
        "a file no run wrote is left alone"
    );
    // A folder an older shiftlab wrote (no list of files) loses its results too.
    let old = dir.join("old");
    std::fs::create_dir_all(&old).unwrap();
    for f in ["summary.json", "trace.csv", "output_torque.png", "keep.md"] {
        std::fs::write(old.join(f), "old").unwrap();
    }
    run(&scene("scenes/jeep_wj_45rfe_1_2.ron"), &old, false);
    assert!(!old.join("output_torque.png").exists());
    assert_eq!(std::fs::read_to_string(old.join("keep.md")).unwrap(), "old");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_scores_the_shift_it_is_told() {
    let dir = scratch("compare");
    let (a, b) = (
        scene("scenes/jeep_wj_545rfe.ron"),
        scene("plugins/clutch_to_clutch/scenes/jeep_wj_545rfe_closed_loop.ron"),
    );
    let (summary_a, _) = run(&a, &dir.join("a"), false);
    let out = dir.join("cmp");
    shiftlab(&[
        "compare",
        &a,
        &b,
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--shift",
        "3",
    ]);
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let row = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|r| r[col("phase")] == "inertia_phase" && r[col("scene")] == "jeep_wj_545rfe")
        .expect("the baseline's inertia phase row");
    // Shift 3 is the third in the summary's list.
    assert_eq!(summary_a["shifts"][2]["number"], 3);
    let expected = summary_a["shifts"][2]["phases"]["inertia_phase"]["jerk_integral_m2_s5"]
        .as_f64()
        .unwrap();
    let written: f64 = row[col("jerk_m2_s5")].parse().unwrap();
    assert!(
        (written - expected).abs() <= 1e-9 * expected.abs(),
        "{written} against shift 3's {expected}"
    );
    let first = summary_a["shifts"][0]["phases"]["inertia_phase"]["jerk_integral_m2_s5"]
        .as_f64()
        .unwrap();
    assert!((written - first).abs() > 1e-6, "shift 1's figure");
    // A shift the runs do not make is an error, not a table of NaN.
    let o = Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args(["compare", &a, &b, "--no-plots", "--shift", "7", "--out"])
        .arg(dir.join("cmp7"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shift 7"));
    // Shifts are numbered from 1.
    let o = Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args(["compare", &a, &b, "--no-plots", "--shift", "0", "--out"])
        .arg(dir.join("cmp0"))
        .output()
        .unwrap();
    assert!(!o.status.success(), "--shift 0 accepted");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_scores_the_shift_its_spec_names() {
    let dir = scratch("sweep_shift");
    let launch = scene("scenes/jeep_wj_545rfe.ron");
    let (summary, _) = run(&launch, &dir.join("run"), false);
    let spec = dir.join("spec.ron");
    // One case, the scene as it is (its own vehicle mass), scored on its third shift
    // (`shifts[2]`, number 3).
    let mass = 1950.0;
    std::fs::write(
        &spec,
        format!(
            r#"(shift: 3, parameters: [(path: "bodies[vehicle].mass_kg", values: List([{mass:?}]))])"#
        ),
    )
    .unwrap();
    let text = std::fs::read_to_string(&launch).unwrap();
    assert!(
        text.contains("mass_kg: 1950)"),
        "the scene's own mass, so the case is the run above"
    );
    let out = dir.join("sweep");
    shiftlab(&[
        "sweep",
        &launch,
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--jobs",
        "1",
    ]);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let value = |name: &str| -> f64 {
        row[header.iter().position(|h| *h == name).unwrap()]
            .parse()
            .unwrap()
    };
    let third = &summary["shifts"][2];
    assert_eq!(value("command_s"), third["command_s"].as_f64().unwrap());
    let ip = third["phases"]["inertia_phase"]["jerk_integral_m2_s5"]
        .as_f64()
        .unwrap();
    assert!(
        (value("jerk_ip_m2_s5") - ip).abs() <= 1e-9 * ip,
        "{} against {ip}",
        value("jerk_ip_m2_s5")
    );
    // Shifts are numbered from 1: a spec's `shift: 0` is refused.
    std::fs::write(
        &spec,
        r#"(shift: 0, parameters: [(path: "bodies[vehicle].mass_kg", values: List([1950.0]))])"#,
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_shiftlab"))
        .args([
            "sweep",
            &launch,
            "--spec",
            spec.to_str().unwrap(),
            "--no-plots",
            "--out",
        ])
        .arg(dir.join("sweep0"))
        .output()
        .unwrap();
    assert!(!o.status.success(), "shift: 0 accepted");
    assert!(String::from_utf8_lossy(&o.stderr).contains("numbered from 1"));
    let _ = std::fs::remove_dir_all(&dir);
}
