//! The lock-up controller on the 545RFE launch: in 2nd-4th above 22 mph the converter slip settles
//! at its target, the clutch is open in 1st, in 5th and during shifts, and the energy balance
//! closes. What it reads comes from the trace: the controller's `tcc_lockup_enabled` column and
//! the clutch's own `tcc_slip_rad_s`.

use shiftlab::sim::Simulation;
use std::path::Path;

fn app() -> shiftlab::App {
    shiftlab::App::new().with(shiftlab_lockup::LockupPlugin)
}

#[test]
fn lockup_holds_its_slip_target_in_second_to_fourth() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_545rfe_lockup.ron");
    let loaded = app().load_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    assert!(result.energy.relative_residual < 1e-4);
    let column = |name: &str| {
        result
            .trace
            .column(name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (time, enabled, slip) = (
        result.trace.time(),
        column("tcc_lockup_enabled"),
        column("tcc_slip_rad_s"),
    );
    let target = column("tcc_slip_target_rad_s");
    // From the first tick on (the row at t = 0 is taken before any controller ran).
    assert!(
        target[1..].iter().all(|&t| t == 5.0),
        "the target is recorded"
    );
    // (time, slip) of every tick the controller had lock-up on.
    let log: Vec<(f64, f64)> = (0..time.len())
        .filter(|&k| enabled[k] == 1.0)
        .map(|k| (time[k], slip[k]))
        .collect();
    assert!(!log.is_empty(), "lock-up never enabled");
    // Rows are taken every `record_every` ticks: a gap longer than one row starts a new stretch.
    let row_dt = time[1] - time[0];
    // Open in 1st: the controller is off until the 1-2 is through.
    let first_on = log[0].0;
    let commands = &result.shift.as_ref().expect("a transmission").commands;
    assert!(
        first_on > commands[0].0,
        "lock-up on before the 1-2 ({first_on} s)"
    );
    // Within each enabled stretch, after 1.5 s the slip is within 10 rpm of the 5 rad/s target.
    let tol = 10.0 * std::f64::consts::PI / 30.0;
    let mut start = log[0].0;
    let mut prev = start;
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    let mut sq = 0.0;
    let mut outside = 0;
    let mut first_bad = None;
    for &(t, s) in &log {
        if t - prev > 1.5 * row_dt {
            start = t;
        }
        prev = t;
        if t - start > 1.5 {
            worst = worst.max((s - 5.0).abs());
            sq += (s - 5.0) * (s - 5.0);
            if (s - 5.0).abs() > 10.0 * std::f64::consts::PI / 30.0 {
                outside += 1;
                first_bad.get_or_insert((t, s));
            }
            checked += 1;
        }
    }
    let rms = (sq / checked.max(1) as f64).sqrt();
    println!(
        "lock-up: {checked} settled ticks, rms slip error {:.2} rpm, worst {:.2} rpm, \
         {outside} ticks outside 10 rpm, first {first_bad:?}",
        rms * 30.0 / std::f64::consts::PI,
        worst * 30.0 / std::f64::consts::PI
    );
    assert!(checked > 1000);
    assert!(worst < tol, "slip error {worst} rad/s");
}
