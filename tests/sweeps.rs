//! Sweeps: cases are a pure function of the spec, shards partition the cases, a resumed sweep
//! repeats no finished case and loses none, a failing case is recorded and the sweep completes,
//! and merged shards equal the unsharded run.

mod support {
    pub mod scratch;
    pub mod sweep;
}

use shiftlab::batch::cases::{case_count, case_values, shard_ids};
use shiftlab::batch::runner::journal_path;
use shiftlab::batch::{GainTable, Status, SweepSpec, best_per_load_case};
use std::path::{Path, PathBuf};

use support::sweep::{options, scene, sweep};

fn spec(text: &str) -> SweepSpec {
    let spec: SweepSpec = shiftlab::scene::parse_ron("<test spec>", text).expect("spec parses");
    spec.validate().expect("spec is valid");
    spec
}

/// Six short cases (the shift is over by 3.4 s) over the torque-phase slope and the mass.
const SPEC: &str = r#"(
    name: "test",
    sampling: Grid,
    set: [(path: "solver.duration_s", value: 3.4)],
    parameters: [
        (path: "transmission.shifts[0].actuator.torque_phase.slope_Nm_per_s",
         values: List([-1500.0, -3000.0, -4500.0]), label: "tp_slope"),
        (path: "bodies[vehicle].mass_kg", values: List([2000.0, 2300.0])),
    ],
)"#;

fn out(name: &str) -> support::scratch::Scratch {
    support::scratch::unmade("shiftlab_sweeps", name)
}

fn results(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("results.csv")).expect("results.csv")
}

#[test]
fn same_seed_same_cases_and_shards_partition_them() {
    let text = |seed: u64| {
        format!(
            r#"(sampling: LatinHypercube(count: 40, seed: {seed}),
                parameters: [(path: "a", values: Range(from: 0.0, to: 1.0, steps: 0)),
                             (path: "b", values: Range(from: -5.0, to: 5.0, steps: 0))])"#
        )
    };
    let (a, b, c) = (spec(&text(1)), spec(&text(1)), spec(&text(2)));
    let all = |s: &SweepSpec| {
        (0..case_count(s))
            .map(|i| case_values(s, i))
            .collect::<Vec<_>>()
    };
    assert_eq!(all(&a), all(&b));
    assert_ne!(all(&a), all(&c));
    for n in [1, 3, 7, 40, 41] {
        let mut ids: Vec<usize> = (0..n).flat_map(|i| shard_ids(40, i, n)).collect();
        ids.sort();
        assert_eq!(ids, (0..40).collect::<Vec<_>>(), "{n} shards");
    }
}

#[test]
fn merged_shards_equal_the_unsharded_run_for_any_jobs() {
    let (base, spec) = (scene(), spec(SPEC));
    let whole = out("whole");
    let report = sweep(&base, &spec, &options(&whole, 2, (0, 1), false)).unwrap();
    assert_eq!((report.cases, report.ran, report.failed), (6, 6, 0));
    let single = out("single");
    sweep(&base, &spec, &options(&single, 1, (0, 1), false)).unwrap();
    assert_eq!(
        results(&whole),
        results(&single),
        "1 job and 2 jobs agree bit for bit"
    );
    let shard_dirs: Vec<_> = (0..3)
        .map(|i| {
            let dir = out(&format!("shard{i}"));
            let r = sweep(&base, &spec, &options(&dir, 1, (i, 3), false)).unwrap();
            assert_eq!(r.cases, 2);
            dir
        })
        .collect();
    let shards: Vec<PathBuf> = shard_dirs.iter().map(|d| d.to_path_buf()).collect();
    let merged = out("merged");
    assert_eq!(shiftlab::batch::merge(&shards, &merged).unwrap(), 6);
    assert_eq!(results(&merged), results(&whole));
    // The figures vary with the parameters: a heavier vehicle shifts at another time.
    let rows = shiftlab::batch::results::read_journal(&journal_path(&whole));
    let by = |id: usize| rows.iter().find(|r| r.id == id).unwrap();
    assert_ne!(by(0).figures.shift_time_s, by(1).figures.shift_time_s);
}

#[test]
fn a_resumed_sweep_repeats_no_finished_case_and_loses_none() {
    let (base, spec) = (scene(), spec(SPEC));
    let reference = out("reference");
    sweep(&base, &spec, &options(&reference, 2, (0, 1), false)).unwrap();
    // An interrupted sweep: its identity (sweep.json, written before any case), three cases in
    // the journal, the last line cut off mid-write (a kill -9), no results.csv yet.
    let dir = out("interrupted");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(reference.join("sweep.json"), dir.join("sweep.json")).unwrap();
    let journal = std::fs::read_to_string(journal_path(&reference)).unwrap();
    let lines: Vec<&str> = journal.lines().collect();
    let mut partial = lines[..3].join("\n");
    partial.push('\n');
    partial.push_str(&lines[3][..lines[3].len() / 2]);
    std::fs::write(journal_path(&dir), partial).unwrap();
    let report = sweep(&base, &spec, &options(&dir, 2, (0, 1), true)).unwrap();
    assert_eq!(report.ran, 3, "only the three unfinished cases run");
    assert_eq!(report.finished, 6);
    assert!(!report.interrupted);
    assert_eq!(results(&dir), results(&reference));
    // Resuming a finished sweep runs nothing.
    let again = sweep(&base, &spec, &options(&dir, 2, (0, 1), true)).unwrap();
    assert_eq!(again.ran, 0);
    assert_eq!(results(&dir), results(&reference));
}

#[test]
fn a_stopped_sweep_keeps_what_finished() {
    let (base, spec) = (scene(), spec(SPEC));
    let dir = out("stopped");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let mut opts = options(&dir, 1, (0, 1), false);
    opts.stop = Some(stop);
    let report = sweep(&base, &spec, &opts).unwrap();
    assert!(report.interrupted);
    assert_eq!(report.ran, 0);
    assert_eq!(results(&dir).lines().count(), 1, "a header and no rows");
    let report = sweep(&base, &spec, &options(&dir, 2, (0, 1), true)).unwrap();
    assert_eq!((report.ran, report.finished), (6, 6));
}

#[test]
fn a_failing_case_is_recorded_and_the_sweep_completes() {
    let base = scene();
    let spec = spec(
        r#"(set: [(path: "solver.duration_s", value: 3.4)],
            parameters: [(path: "bodies[vehicle].mass_kg", values: List([2100.0, -50.0, 2300.0]))])"#,
    );
    let dir = out("failing");
    let report = sweep(&base, &spec, &options(&dir, 2, (0, 1), false)).unwrap();
    assert_eq!((report.cases, report.failed), (3, 1));
    let rows = shiftlab::batch::results::read_journal(&journal_path(&dir));
    assert_eq!(
        rows.len(),
        3,
        "the failed case's line reads back (NaN figures as null)"
    );
    let bad = rows.iter().find(|r| r.id == 1).unwrap();
    assert_eq!(bad.status, Status::Failed);
    let message = bad.error.as_deref().unwrap();
    assert!(message.contains("mass"), "{message}");
    assert!(
        rows.iter()
            .filter(|r| r.id != 1)
            .all(|r| r.status == Status::Ok)
    );
    let csv = results(&dir);
    assert!(csv.lines().nth(2).unwrap().contains(",failed,"), "{csv}");
}

#[test]
fn a_misspelt_path_stops_the_sweep_before_it_starts() {
    let spec = spec(r#"(parameters: [(path: "bodies[vehicle].mass_kgg", values: List([1.0]))])"#);
    let dir = out("misspelt");
    let err = sweep(&scene(), &spec, &options(&dir, 1, (0, 1), false)).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("mass_kgg") && message.contains("mass_kg"),
        "{message}"
    );
}

#[test]
fn the_best_case_per_load_case_minimises_the_objective() {
    let base = scene();
    let spec = spec(
        r#"(set: [(path: "solver.duration_s", value: 4.5)],
            load_cases: [(path: "bodies[vehicle].mass_kg", values: List([1900.0, 2400.0]))],
            parameters: [(path: "transmission.shifts[0].actuator.torque_phase.slope_Nm_per_s",
                          values: List([-1000.0, -2500.0, -4500.0]))],
            objective: (jerk_scale_m2_s5: 50.0, energy_scale_J: 27000.0))"#,
    );
    let dir = out("best");
    sweep(&base, &spec, &options(&dir, 2, (0, 1), false)).unwrap();
    let rows = shiftlab::batch::results::read_journal(&journal_path(&dir));
    let objective = spec.objective.as_ref().unwrap();
    let best = best_per_load_case(&spec, objective, &rows);
    assert_eq!(best.len(), 2);
    for b in &best {
        // Independently: the lowest cost among the load case's three rows.
        let own: Vec<f64> = rows
            .iter()
            .filter(|r| r.id / 3 == b.load_case)
            .map(|r| {
                (r.figures.jerk_shift + r.figures.jerk_after_lock) / 50.0
                    + r.figures.energy_shift_J / 27000.0
            })
            .collect();
        let min = own.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(b.cost, min);
        assert_eq!(b.candidates, 3);
    }
    let table: GainTable = shiftlab::batch::gain_table(&spec, &best);
    assert_eq!(table.entries.len(), 2);
    assert_eq!(table.lookup(&[2000.0]).unwrap().load, vec![1900.0]);
    assert_eq!(table.lookup(&[2300.0]).unwrap().load, vec![2400.0]);
}

#[test]
fn a_light_throttle_heavy_case_finishes() {
    // Found by the calibration sweep: at 25 % throttle, −5 % grade and 2340 kg a signal's
    // breakpoint rounded onto the plant's time and the step loop never advanced.
    let app = shiftlab::App::new();
    let scene = shiftlab::scene::paths::set(
        app.kinds(),
        &scene(),
        &[
            ("channels[throttle].signal.Constant", 0.25),
            ("road.grade_rad", -0.05),
            ("bodies[vehicle].mass_kg", 2340.0),
        ],
    )
    .unwrap();
    let shiftlab::scene::Loaded {
        scene,
        resolved: built,
    } = app.rebuild(&scene).unwrap();
    let result = shiftlab::sim::Simulation::new(built).without_trace().run();
    assert!(result.error.is_none(), "{:?}", result.error);
    assert_eq!(result.end_time_s, scene.solver.duration_s);
    assert!(
        result.shift.is_some_and(|s| !s.commands.is_empty()),
        "the shift was commanded"
    );
}

#[test]
fn the_scheduled_scene_takes_the_nearest_entry_of_its_table() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let table: GainTable =
        shiftlab::scene::read_ron(&root.join("calibration/gain_table.ron"), "gain table").unwrap();
    let path = root.join("scenes/jeep_wj_45rfe_1_2_scheduled.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    for (throttle, grade, mass) in [
        (0.75, 0.0, 1950.0),
        (0.55, 0.06, 2300.0),
        (1.0, 0.1, 1500.0),
    ] {
        let changed = text
            .replace(
                "signal: Constant(0.75)",
                &format!("signal: Constant({throttle})"),
            )
            .replace("grade_rad: 0.0", &format!("grade_rad: {grade}"))
            .replace("mass_kg: 1950", &format!("mass_kg: {mass}"));
        let scene = shiftlab::App::new()
            .load_str(&path.display().to_string(), &changed)
            .unwrap()
            .scene;
        // The nearest entry, worked out here: axes scaled by the table's span on each.
        let span = |k: usize| {
            let v = table.entries.iter().map(|e| e.load[k]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        };
        let load = [throttle, grade, mass];
        let d = |e: &shiftlab::batch::GainEntry| -> f64 {
            (0..3)
                .map(|k| ((e.load[k] - load[k]) / span(k)).powi(2))
                .sum()
        };
        let nearest = table
            .entries
            .iter()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .unwrap();
        let got = shiftlab::scene::paths::get(&scene, &table.parameter_paths).unwrap();
        assert_eq!(got, nearest.values, "load {load:?}");
    }
}

/// NaN, an infinity or a range whose span overflows made values that the journal wrote as `null`;
/// those rows then read back as nothing, vanished from results.csv, and every `--resume` ran them
/// again. They are errors when the spec is read.
#[test]
fn non_finite_values_are_rejected_when_the_spec_is_read() {
    let mass = |values: &str| {
        format!(r#"(parameters: [(path: "bodies[vehicle].mass_kg", values: {values})])"#)
    };
    let bad = [
        (mass("List([2000.0, NaN])"), "value 1 of the list is NaN"),
        (mass("List([inf])"), "value 0 of the list is inf"),
        (
            mass("Range(from: -inf, to: 1.0, steps: 3)"),
            "range ends must be finite",
        ),
        (
            mass("Range(from: -1e308, to: 1e308, steps: 3)"),
            "spans more than the largest number",
        ),
        (
            r#"(sampling: LatinHypercube(count: 4, seed: 1),
                load_cases: [(path: "road.grade_rad", values: List([0.0, NaN]))],
                parameters: [(path: "bodies[vehicle].mass_kg", values: Range(from: 1e3, to: 2e3, steps: 0))])"#
                .to_string(),
            "value 1 of the list is NaN",
        ),
        (
            r#"(parameters: [(path: "bodies[vehicle].mass_kg", values: List([2000.0]))],
                objective: (jerk_scale_m2_s5: 1.0, energy_scale_J: 1.0, max_shift_time_s: NaN))"#
                .to_string(),
            "max_shift_time_s",
        ),
    ];
    let dir = out("non_finite");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (text, says)) in bad.iter().enumerate() {
        let path = dir.join(format!("spec{i}.ron"));
        std::fs::write(&path, text).unwrap();
        let e = shiftlab::batch::load_spec(&path).expect_err(text);
        assert!(e.message.contains(says), "{text}: {e}");
    }
}

#[test]
fn given_candidates_run_first_and_the_drawn_ones_keep_their_values() {
    let drawn = spec(
        r#"(sampling: LatinHypercube(count: 5, seed: 3),
            load_cases: [(path: "m", values: List([1.0, 2.0]))],
            parameters: [(path: "a", values: Range(from: 0.0, to: 1.0, steps: 0)),
                         (path: "b", values: Range(from: -5.0, to: 5.0, steps: 0))])"#,
    );
    let mut given = drawn.clone();
    given.candidates = vec![vec![7.0, 70.0], vec![8.0, 80.0]];
    given.validate().unwrap();
    assert_eq!(case_count(&given), 2 * 7);
    for load in 0..2 {
        let m = [1.0, 2.0][load];
        assert_eq!(case_values(&given, load * 7), vec![m, 7.0, 70.0]);
        assert_eq!(case_values(&given, load * 7 + 1), vec![m, 8.0, 80.0]);
        for k in 0..5 {
            assert_eq!(
                case_values(&given, load * 7 + 2 + k),
                case_values(&drawn, load * 5 + k)
            );
        }
    }
    let mut short = drawn.clone();
    short.candidates = vec![vec![1.0]];
    let e = short.validate().unwrap_err();
    assert!(e.contains("candidates[0] has 1 values"), "{e}");
}

/// A row of load case `load` and candidate `k` (of `per_load`) with cost `cost` under an
/// objective of unit scales and no after-lock window, shifting in `shift_s`.
fn row(
    load: usize,
    k: usize,
    per_load: usize,
    cost: f64,
    shift_s: f64,
) -> shiftlab::batch::CaseResult {
    let mut figures = shiftlab::batch::Figures::missing();
    figures.jerk_shift = cost;
    figures.energy_shift_J = 0.0;
    figures.shift_time_s = shift_s;
    shiftlab::batch::CaseResult {
        id: load * per_load + k,
        params: vec![load as f64, k as f64],
        status: Status::Ok,
        error: None,
        figures,
    }
}

#[test]
fn the_neighbour_weight_picks_a_candidate_good_around_its_load_case() {
    let mut spec = spec(
        r#"(load_cases: [(path: "m", values: List([1.0, 2.0, 3.0]))],
            parameters: [(path: "a", values: List([0.0, 1.0]))],
            objective: (jerk_scale_m2_s5: 1.0, energy_scale_J: 1.0, include_after_lock: false))"#,
    );
    // Candidate 0 is best in the middle load case alone, candidate 1 across all three.
    let mut rows = vec![];
    for (load, costs) in [[1.0, 0.6], [0.5, 0.6], [1.0, 0.6]].iter().enumerate() {
        for (k, c) in costs.iter().enumerate() {
            rows.push(row(load, k, 2, *c, 0.3));
        }
    }
    let pick = |spec: &SweepSpec, rows: &[shiftlab::batch::CaseResult], limits: &[f64]| {
        shiftlab::batch::best_per_load_case_within(
            spec,
            spec.objective.as_ref().unwrap(),
            rows,
            limits,
        )
        .iter()
        .map(|b| (b.load_case, b.id % 2, b.cost))
        .collect::<Vec<_>>()
    };
    assert_eq!(
        pick(&spec, &rows, &[]),
        vec![(0, 1, 0.6), (1, 0, 0.5), (2, 1, 0.6)]
    );
    spec.objective.as_mut().unwrap().neighbour_weight = 1.0;
    // Middle: candidate 0 scores (0.5 + 1 + 1)/3, candidate 1 scores 0.6; the cost reported is
    // the load case's own.
    assert_eq!(
        pick(&spec, &rows, &[]),
        vec![(0, 1, 0.6), (1, 1, 0.6), (2, 1, 0.6)]
    );
    // Candidate 1 too slow for load case 2's limit: it is no candidate there, so not in the
    // middle either (a neighbour with a candidate must admit it); load case 2 takes candidate 0.
    rows[5].figures.shift_time_s = 0.5;
    assert_eq!(
        pick(&spec, &rows, &[1.0, 1.0, 0.4]),
        vec![(0, 1, 0.6), (1, 0, 0.5), (2, 0, 1.0)]
    );
    spec.objective.as_mut().unwrap().neighbour_weight = f64::NAN;
    assert!(spec.validate().unwrap_err().contains("neighbour_weight"));
}

#[test]
fn the_baseline_gives_each_load_case_its_own_shift_time_limit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let open_loop = root.join("scenes/jeep_wj_45rfe_1_2.ron");
    let spec = spec(&format!(
        r#"(set: [(path: "solver.duration_s", value: 3.6)],
            load_cases: [(path: "channels[throttle].signal.Constant", values: List([0.5, 1.0]))],
            parameters: [(path: "transmission.shifts[0].actuator.torque_phase.slope_Nm_per_s",
                          values: List([-4000.0]))],
            objective: (jerk_scale_m2_s5: 1.0, energy_scale_J: 1.0,
                        baseline: (scene: {:?}, margin_s: 0.1)))"#,
        open_loop.display().to_string()
    ));
    let app = shiftlab::App::new();
    let b = spec.objective.as_ref().unwrap().baseline.as_ref().unwrap();
    let shifts = shiftlab::batch::baseline_shifts(&app, &spec, b).unwrap();
    assert_eq!(shifts.len(), 2);
    // Independently: the open-loop scene run at each throttle.
    for (s, throttle) in shifts.iter().zip([0.5, 1.0]) {
        let text = std::fs::read_to_string(&open_loop)
            .unwrap()
            .replace("Constant(0.75)", &format!("Constant({throttle:?})"))
            .replace("duration_s: 6.0", "duration_s: 3.6");
        let scene = app.load_str("open loop", &text).unwrap();
        let result = shiftlab::sim::Simulation::new(scene.resolved).run();
        let mut summary = app.summary(&scene.scene, &result);
        summary.score_shift(0);
        let direct = shiftlab::batch::Figures::from_summary(&summary).shift_time_s;
        assert_eq!(s.load, vec![throttle]);
        assert_eq!(s.shift_time_s, direct);
        assert_eq!(s.limit_s, direct + 0.1);
    }
    // More throttle, a longer open-loop shift (0.44 s and 0.78 s at 9 s runs, docs/sweeps.md).
    assert!(shifts[0].shift_time_s < shifts[1].shift_time_s);
    // A baseline that lacks a path of the sweep is an error naming its file.
    let mut bad = spec.clone();
    bad.set.push(shiftlab::batch::Setting {
        path: "no_such.field".into(),
        value: 1.0,
    });
    let e = shiftlab::batch::baseline_shifts(&app, &bad, b).unwrap_err();
    assert!(e.contains("jeep_wj_45rfe_1_2.ron"), "{e}");
}
