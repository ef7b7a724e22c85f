//! The report figures of real runs: one figure and one clutch panel per shift of the 545RFE
//! launch, the clutch panel's capacity against the law, and one colour per run across the
//! comparison's figures (read back from the SVGs).

mod support {
    pub mod scratch;
}

use shiftlab::app::App;
use shiftlab::output::compare::{Compared, write_plots};
use shiftlab::output::shift_plots::{capacity, shift_windows, write_shift_plots};
use shiftlab::sim::{RunResult, Simulation};
use std::collections::HashMap;
use std::path::Path;

fn temp_dir(name: &str) -> support::scratch::Scratch {
    support::scratch::scratch("shiftlab_report", name)
}

fn run(app: &App, scene: &str) -> (shiftlab::scene::Scene, RunResult) {
    let loaded = app.load_file(Path::new(scene)).expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{scene}: {:?}", result.error);
    (loaded.scene, result)
}

fn svg(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

/// Legend label → colour of the legend sample drawn just before it (a 3 px line).
fn legend_colours(doc: &roxmltree::Document) -> HashMap<String, String> {
    let mut colours = HashMap::new();
    let mut last_sample = None;
    for n in doc.descendants() {
        if n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("3") {
            last_sample = n.attribute("stroke").map(str::to_string);
        } else if n.has_tag_name("text")
            && let Some(colour) = last_sample.take()
        {
            colours.insert(n.text().unwrap_or("").trim().to_string(), colour);
        }
    }
    colours
}

#[test]
fn every_shift_of_the_545rfe_launch_has_its_figure_and_clutch_panel() {
    let app = App::new();
    let (_, result) = run(&app, "scenes/jeep_wj_545rfe.ron");
    let shift = result.shift.as_ref().expect("a transmission");
    let windows = shift_windows(shift, 0.0, result.end_time_s);
    assert_eq!(windows.len(), 4, "{windows:?}");
    let gears = ["first", "second", "third", "fourth", "fifth"];
    for (k, w) in windows.iter().enumerate() {
        assert_eq!((w.from.as_str(), w.to.as_str()), (gears[k], gears[k + 1]));
        assert!(w.finished);
        assert!(w.view.0 < w.commanded_s && w.end_s < w.view.1);
        // Each window holds its own shift only.
        if let Some(next) = windows.get(k + 1) {
            assert!(w.view.1 <= next.view.0 + 1e-12);
        }
        let names: Vec<&str> = w.phases.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["fill", "torque_phase", "inertia_phase"]);
    }

    let dir = temp_dir("545rfe");
    let written = write_shift_plots(&result, &dir).expect("plots");
    assert_eq!(written.len(), 4 * 2 * 2, "{written:?}");
    for (k, w) in windows.iter().enumerate() {
        let n = k + 1;
        let text = svg(&dir.join(format!("shift_{n}.svg")));
        let doc = roxmltree::Document::parse(&text).expect("XML");
        let t = texts(&doc);
        assert!(
            t.contains(&format!("Shift {n} of 4: {} → {}", w.from, w.to)),
            "{t:?}"
        );
        // The gears' names over the time in them, and the command among the markers.
        assert!(t.contains(&w.from) && t.contains(&w.to), "{t:?}");
        assert!(t.contains(&format!("{:.3} s: shift command", w.commanded_s)));
        // Every event in the view is marked.
        let events = result
            .events
            .iter()
            .filter(|e| e.time_s >= w.view.0 && e.time_s <= w.view.1)
            .count();
        let marked = t
            .iter()
            .filter(|s| s.contains(" s: ") && !s.contains("command"))
            .count();
        assert_eq!(marked, events, "{t:?}");
        assert!(dir.join(format!("shift_{n}_clutches.png")).exists());
    }
}

#[test]
fn the_clutch_panel_shows_pressure_capacity_torque_and_slip() {
    let app = App::new();
    let (_, result) = run(&app, "scenes/jeep_wj_45rfe_1_2.ron");
    let dir = temp_dir("clutches");
    write_shift_plots(&result, &dir).expect("plots");
    let text = svg(&dir.join("shift_1_clutches.svg"));
    let doc = roxmltree::Document::parse(&text).expect("XML");
    let legend = legend_colours(&doc);
    for label in [
        "clutch2 pressure",
        "clutch2 capacity",
        "clutch2 |torque|",
        "clutch2 slip",
        "sprag |torque|",
        "sprag slip",
    ] {
        assert!(legend.contains_key(label), "{label} not in {legend:?}");
    }
    // One colour per element in all three panels.
    assert_eq!(legend["clutch2 pressure"], legend["clutch2 slip"]);
    assert_eq!(legend["clutch2 capacity"], legend["clutch2 |torque|"]);
    assert_ne!(legend["clutch2 slip"], legend["sprag slip"]);
    // A one-way clutch has no finite capacity to draw.
    assert!(!legend.contains_key("sprag capacity"));

    // The capacity is the law on the recorded pressure: zero below the kiss point, and never
    // below the torque the clutch carries while it is locked.
    let id = result
        .friction_names
        .iter()
        .position(|n| n == "clutch2")
        .unwrap();
    let (time, cap) = capacity(&result, id, (0.0, result.end_time_s)).expect("a wet clutch");
    let column = |name: &str| result.trace.column(name).unwrap();
    let (pressure, torque, slip) = (
        column("clutch2_pressure_Pa"),
        column("clutch2_torque_Nm"),
        column("clutch2_slip_rad_s"),
    );
    assert_eq!(time.len(), pressure.len());
    let lock_s = result
        .events
        .iter()
        .find(|e| e.element == "clutch2" && e.kind == shiftlab::network::PlantEventKind::Lock)
        .expect("clutch2 locks")
        .time_s;
    let mut locked_rows = 0;
    for i in 0..time.len() {
        if pressure[i] == 0.0 {
            assert_eq!(cap[i], 0.0);
        }
        if time[i] > lock_s {
            locked_rows += 1;
            assert!(torque[i].abs() <= cap[i] * (1.0 + 1e-9), "row {i}");
        }
    }
    assert!(
        locked_rows > 100,
        "the clutch locks for the rest of the run"
    );
    // While it slips, torque over capacity is the sliding μ over the static μ (the scene's
    // clutch2: μ1 0.11, μ2 0.0002 s/rad, μ_max 0.14, μ_static 0.13).
    let mut slipping_rows = 0;
    for i in (0..time.len()).filter(|&i| slip[i] > 1.0 && cap[i] > 100.0) {
        let mu = (0.11 + 0.0002 * slip[i]).min(0.14);
        let ratio = torque[i].abs() / cap[i];
        assert!(
            (ratio - mu / 0.13).abs() < 1e-9,
            "row {i}: {ratio} vs {}",
            mu / 0.13
        );
        slipping_rows += 1;
    }
    assert!(slipping_rows > 100);
}

#[test]
fn each_run_keeps_its_colour_across_the_comparison_figures() {
    let app = App::new();
    let scenes = [
        "scenes/jeep_wj_45rfe_1_2.ron",
        "scenes/jeep_wj_45rfe_1_2_closed_loop.ron",
        "scenes/jeep_wj_45rfe_1_2_closed_loop_actuator_noise.ron",
    ];
    let runs: Vec<_> = scenes
        .iter()
        .map(|s| {
            let (scene, result) = run(&app, s);
            let summary = app.summary(&scene, &result);
            (summary, result.trace)
        })
        .collect();
    let labels = ["open loop", "closed loop", "noisy"];
    let compared: Vec<Compared> = runs
        .iter()
        .zip(labels)
        .map(|((summary, trace), label)| Compared {
            label: label.to_string(),
            summary,
            trace,
        })
        .collect();
    let dir = temp_dir("compare");
    let written = write_plots(&compared, &dir).expect("plots");
    assert_eq!(written.len(), 4, "{written:?}");
    let torque_text = svg(&dir.join("output_torque.svg"));
    let jerk_text = svg(&dir.join("jerk.svg"));
    let torque = legend_colours(&roxmltree::Document::parse(&torque_text).unwrap());
    let jerk = legend_colours(&roxmltree::Document::parse(&jerk_text).unwrap());
    let mut seen = Vec::new();
    for label in labels {
        let colour = &torque[label];
        assert_eq!(colour, &jerk[label], "{label}");
        assert!(!seen.contains(colour), "{label} shares a colour");
        seen.push(colour.clone());
    }
    // A closed loop's reference has its run's colour (dashed).
    assert_eq!(torque["reference, closed loop"], torque["closed loop"]);
    assert_eq!(torque["reference, noisy"], torque["noisy"]);
}
