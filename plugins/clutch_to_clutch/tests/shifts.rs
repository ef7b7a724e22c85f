//! The plugin's strategies on the 545RFE: every closed-loop upshift of the 75 % launch is free of
//! flare and tie-up, power-on downshifts match speeds, and the energy balance closes over every
//! shift. Thresholds (stated here, reported in docs/shift_quality_545rfe.md):
//! - flare: turbine at most 30 rpm above its old-gear speed (upshifts) or its new-gear speed
//!   (downshifts);
//! - tie-up: the off-going clutch never carries more than 20 N·m against its old-gear sign while
//!   locked;
//! - speed matching: the on-coming element engages with at most 50 rpm of slip;
//! - energy: residual over each shift below 1e-4 of the source work over it.

use shiftlab::shift::ShiftDirection;
use shiftlab_clutch_to_clutch::app;
use shiftlab_clutch_to_clutch::quality::{self, ShiftQuality};
use std::path::Path;

const RPM: f64 = std::f64::consts::PI / 30.0;

fn run(file: &str) -> Vec<ShiftQuality> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(file);
    let app = app();
    let loaded = app.load_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let (result, shifts) = quality::run(&app, &loaded.scene).expect("builds");
    assert!(result.error.is_none(), "{file}: {:?}", result.error);
    assert!(result.energy.relative_residual < 1e-4);
    for q in &shifts {
        assert!(q.completed, "{file}: {} did not complete", q.shift);
        assert!(
            q.energy_residual < 1e-4,
            "{file}: {} energy residual {}",
            q.shift,
            q.energy_residual
        );
    }
    shifts
}

#[test]
fn closed_loop_upshifts_have_no_flare_and_no_tie_up() {
    let shifts = run("jeep_wj_545rfe_closed_loop.ron");
    let names: Vec<&str> = shifts.iter().map(|q| q.shift.as_str()).collect();
    assert_eq!(
        names,
        [
            "first->second",
            "second->third",
            "third->fourth",
            "fourth->fifth"
        ]
    );
    for q in &shifts {
        assert!(
            q.flare_rad_s < 30.0 * RPM,
            "{}: flare {} rad/s",
            q.shift,
            q.flare_rad_s
        );
        assert!(q.tieup_nm < 20.0, "{}: tie-up {} N·m", q.shift, q.tieup_nm);
    }
}

#[test]
fn the_core_rejects_the_plugin_scene_without_the_plugin() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join("jeep_wj_545rfe_closed_loop.ron");
    let err = shiftlab::App::new()
        .load_file(&path)
        .expect_err("an unregistered strategy is an error");
    // At the strategy's name, listing the core's strategies.
    let shown = err.to_string();
    assert!(shown.contains("`ClutchToClutch`"), "{shown}");
    assert!(shown.contains("`OpenLoop`"), "{shown}");
    assert!(err.line > 0, "{shown}");
}

fn downshift(file: &str, name: &str) -> ShiftQuality {
    let shifts = run(file);
    let q = shifts
        .iter()
        .find(|q| q.direction == ShiftDirection::Down)
        .unwrap_or_else(|| panic!("{file}: no downshift"))
        .clone();
    assert_eq!(q.shift, name);
    assert!(
        q.flare_rad_s < 30.0 * RPM,
        "{}: flare {} rpm",
        q.shift,
        q.flare_rad_s / RPM
    );
    let m = q.mismatch_rad_s.expect("the on-coming element engaged");
    assert!(
        m < 50.0 * RPM,
        "{}: engaged with {} rpm of slip",
        q.shift,
        m / RPM
    );
    q
}

#[test]
fn kick_down_4_2_through_second_prime_matches_speeds() {
    downshift("jeep_wj_545rfe_kickdown_4_2.ron", "fourth->second_prime");
}

#[test]
fn kick_down_3_2_matches_speeds() {
    downshift("jeep_wj_545rfe_kickdown_3_2.ron", "third->second");
}

#[test]
fn tip_in_2_1_hands_back_to_the_one_way_clutch() {
    downshift("jeep_wj_545rfe_tipin_2_1.ron", "second->first");
}

/// The 1-2 of a 545RFE launch, cut to its first 4 s (0.5 s past the 1-2 lock).
fn first_upshift(file: &Path) -> ShiftQuality {
    let source = std::fs::read_to_string(file).expect("reads");
    let source = source.replacen("duration_s: 30.0,", "duration_s: 4.0,", 1);
    let app = app();
    let loaded = app
        .load_str(&file.display().to_string(), &source)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.scene.solver.duration_s, 4.0);
    let (result, shifts) = quality::run(&app, &loaded.scene).expect("builds");
    assert!(result.error.is_none(), "{:?}", result.error);
    assert_eq!(shifts.len(), 1);
    let q = shifts[0].clone();
    assert_eq!(q.shift, "first->second");
    assert!(q.completed);
    assert!(
        q.energy_residual < 1e-4,
        "energy residual {}",
        q.energy_residual
    );
    q
}

/// Torque- and inertia-phase jerk (eq. 4.1), m²/s⁵, and clutch energy (eq. 4.2), J.
fn tp_ip(q: &ShiftQuality) -> (f64, f64) {
    let phases = q
        .phases
        .iter()
        .filter(|p| p.name == "torque_phase" || p.name == "inertia_phase");
    phases.fold((0.0, 0.0), |(j, e), p| {
        (j + p.jerk_m2_s5, e + p.on_coming_j + p.off_going_j)
    })
}

#[test]
fn the_tuning_scene_is_the_closed_loop_scene_up_to_its_1_2() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let app = app();
    let full = app
        .load_file(&dir.join("scenes/jeep_wj_545rfe_closed_loop.ron"))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let cut = app
        .load_file(&dir.join("tuning/jeep_wj_545rfe_1_2_closed_loop.ron"))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let mut expect = full.clone();
    expect.name = cut.name.clone();
    expect.description = cut.description.clone();
    expect.solver.duration_s = cut.solver.duration_s;
    expect
        .transmission
        .as_mut()
        .expect("a transmission")
        .shifts
        .truncate(1);
    assert_eq!(expect, cut);
}

#[test]
fn closed_loop_1_2_beats_the_open_loop_1_2() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let open = first_upshift(&dir.join("../../scenes/jeep_wj_545rfe.ron"));
    let closed = first_upshift(&dir.join("scenes/jeep_wj_545rfe_closed_loop.ron"));
    let ((j_open, e_open), (j_closed, e_closed)) = (tp_ip(&open), tp_ip(&closed));
    // Measured: jerk 62.15 -> 3.52 m²/s⁵, clutch energy 20.64 -> 12.40 kJ.
    assert!(j_closed < j_open, "jerk {j_closed} vs open loop {j_open}");
    assert!(e_closed < e_open, "energy {e_closed} vs open loop {e_open}");
    let shift_s = |q: &ShiftQuality| {
        q.phases
            .iter()
            .filter(|p| p.name != "fill")
            .map(|p| p.duration_s)
            .sum::<f64>()
    };
    assert!(
        shift_s(&closed) <= shift_s(&open),
        "no slower than open loop"
    );
}

/// The engine-torque reduction acts on a brake-type on-coming element: the 545RFE's 1-2 applies
/// 2C against the case, whose slip is negative in 1st and runs up to zero. With a throttle
/// controller added to that shift, its command rises above zero in the inertia phase and the
/// engine's effective throttle falls below the driver's 0.75. (While the controller read
/// `slip + δ` instead of the slip still to go, the command stayed at zero.)
#[test]
fn throttle_reduction_acts_on_a_brake_type_on_coming_element() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_545rfe_closed_loop.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let spark = "spark: (channel: \"spark_cut\", pid: (kp: 0.0172601, u_min: 0.0, u_max: 0.3)),";
    let with_throttle = text.replacen(
        spark,
        &format!(
            "{spark}\n throttle: (channel: \"throttle_reduction\", pid: (kp: 0.001, u_min: 0.0, u_max: 0.3)),"
        ),
        1,
    );
    assert_ne!(
        with_throttle, text,
        "the 1-2's spark controller is where the test expects it"
    );
    let app = app();
    let loaded = app
        .load_str(path.to_str().unwrap(), &with_throttle)
        .unwrap_or_else(|e| panic!("{e}"));
    let result = shiftlab::sim::Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    let trace = &result.trace;
    let command = trace
        .column("c2_throttle_reduction_command")
        .expect("the controller's command column");
    let effective = trace
        .column("engine_throttle_effective")
        .expect("the engine's effective throttle");
    let time = trace.column("time_s").unwrap();
    // The first shift's inertia phase, and 0.3 s after it for the engine's dead time and lag.
    let in_inertia = |r: &usize| trace.phase(*r) == "inertia_phase";
    let start = (0..trace.len()).find(in_inertia).expect("an inertia phase");
    let inertia: Vec<usize> = (start..trace.len()).take_while(in_inertia).collect();
    let (first, last) = (inertia[0], *inertia.last().unwrap());
    let peak_command = inertia.iter().map(|&r| command[r]).fold(0.0, f64::max);
    assert!(
        peak_command > 0.01,
        "throttle reduction command peaked at {peak_command} in the 1-2's inertia phase ({} s to {} s)",
        time[first],
        time[last]
    );
    let until = time[last] + 0.3;
    let lowest = (first..trace.len())
        .take_while(|&r| time[r] <= until)
        .map(|r| effective[r])
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < 0.75 - 0.01,
        "the effective throttle stayed at {lowest} through the 1-2"
    );
}
