//! The calibration over load cases against open loop (issue 15's targets): in each of the 48
//! calibration load cases and the 12 validation load cases (between the grid points) the
//! single-tuned and the gain-scheduled closed loops shift no slower than the open-loop shift of
//! the same load case plus 0.1 s, and on the validation cases the scheduled controller's mean
//! cost is below the single-tuned one's. The open-loop runs are the independent yardstick; the
//! gain table is the one in the tree (calibration/gain_table.ron, written by the sweep of
//! calibration/load_cases.ron).
//!
//! `cargo test --release --test calibration -- --nocapture` prints every case and the worst.

mod support {
    pub mod scratch;
    pub mod sweep;
}

use shiftlab::batch::results::read_journal;
use shiftlab::batch::runner::journal_path;
use shiftlab::batch::{CaseResult, SweepSpec};
use std::path::Path;

const MARGIN_S: f64 = 0.1;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The load cases of a calibration spec, without its tuned parameters: one case per load case.
fn loads_of(spec_file: &str) -> SweepSpec {
    let mut spec = shiftlab::batch::load_spec(&root().join(spec_file)).expect("spec loads");
    spec.parameters.clear();
    spec.candidates.clear();
    spec.sampling = shiftlab::batch::Sampling::Grid;
    spec.objective = None;
    spec
}

/// Every load case of `spec` run on `scene`, in load-case order.
fn run(scene: &str, spec: &SweepSpec, tag: &str) -> Vec<CaseResult> {
    let base = shiftlab::App::new()
        .load_file(&root().join(scene))
        .expect("scene loads")
        .scene;
    let dir = support::scratch::unmade("shiftlab_calibration", tag);
    support::sweep::sweep(
        &base,
        spec,
        &support::sweep::options(&dir, 2, (0, 1), false),
    )
    .expect("sweep runs");
    let mut rows = read_journal(&journal_path(&dir));
    rows.sort_by_key(|r| r.id);
    assert_eq!(rows.len(), shiftlab::batch::cases::case_count(spec));
    rows
}

/// The calibration's cost of a case (calibration/load_cases.ron's objective, written out).
fn cost(r: &CaseResult) -> f64 {
    let f = &r.figures;
    (f.jerk_shift + f.jerk_after_lock) / 52.89 + f.energy_shift_J / 26970.0
}

/// Checks every load case of `spec_file` and gives the (single-tuned, scheduled) costs of the
/// cases that shift.
fn check_shift_times(spec_file: &str, tag: &str) -> Vec<(f64, f64)> {
    let spec = loads_of(spec_file);
    let open = run(
        "scenes/jeep_wj_45rfe_1_2.ron",
        &spec,
        &format!("{tag}_open"),
    );
    let single = run(
        "scenes/jeep_wj_45rfe_1_2_closed_loop.ron",
        &spec,
        &format!("{tag}_single"),
    );
    let scheduled = run(
        "scenes/jeep_wj_45rfe_1_2_scheduled.ron",
        &spec,
        &format!("{tag}_scheduled"),
    );
    let mut costs = Vec::new();
    let mut worst: (f64, String) = (f64::NEG_INFINITY, String::new());
    println!(
        "{spec_file}: throttle, grade, mass | shift time s: open, single, scheduled | cost: single, scheduled"
    );
    for ((o, s), c) in open.iter().zip(&single).zip(&scheduled) {
        let load = format!("{:?}", o.params);
        let t_open = o.figures.shift_time_s;
        if !t_open.is_finite() {
            // No 1-2 shift in open loop: the vehicle never reaches the shift point. The closed
            // loops share the schedule, so they make none either.
            assert!(
                o.figures.command_s.is_nan(),
                "{load}: open loop commanded but did not shift"
            );
            for r in [s, c] {
                assert!(
                    r.figures.command_s.is_nan(),
                    "{load}: a closed loop shifted where open loop does not"
                );
            }
            println!("  {load}: no 1-2 shift (the shift point is never reached)");
            continue;
        }
        for (name, r) in [("single-tuned", s), ("scheduled", c)] {
            let t = r.figures.shift_time_s;
            assert!(
                t <= t_open + MARGIN_S,
                "{load}: the {name} closed loop shifts in {t:.3} s, open loop in {t_open:.3} s"
            );
            if t - t_open > worst.0 {
                worst = (
                    t - t_open,
                    format!("{name} at {load}: {t:.3} s against {t_open:.3} s"),
                );
            }
        }
        println!(
            "  {load} | {t_open:.3} {:.3} {:.3} | {:.4} {:.4}",
            s.figures.shift_time_s,
            c.figures.shift_time_s,
            cost(s),
            cost(c)
        );
        costs.push((cost(s), cost(c)));
    }
    println!(
        "  slowest against open loop: {} ({:+.3} s)",
        worst.1, worst.0
    );
    costs
}

#[test]
fn every_calibration_load_case_shifts_within_open_loop_plus_a_tenth() {
    let costs = check_shift_times("calibration/load_cases.ron", "grid");
    // 48 load cases; at 25 % throttle, +10 % grade and 2340 kg the vehicle never reaches the
    // 1-2 shift point, in open loop as in closed.
    assert_eq!(costs.len(), 47);
}

#[test]
fn on_the_validation_cases_the_schedule_beats_the_single_tuning() {
    let costs = check_shift_times("calibration/validation.ron", "validation");
    assert_eq!(costs.len(), 12);
    let n = costs.len() as f64;
    let single = costs.iter().map(|c| c.0).sum::<f64>() / n;
    let scheduled = costs.iter().map(|c| c.1).sum::<f64>() / n;
    let worst = costs.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
    println!(
        "mean cost: single-tuned {single:.4}, scheduled {scheduled:.4}; scheduled worst case {worst:.4}"
    );
    assert!(
        scheduled < single,
        "scheduled mean cost {scheduled:.4} is not below the single-tuned {single:.4}"
    );
}
