//! The second-order response against numbers that do not come from the plant: on a flywheel
//! driven by a torque source whose torque channel has the dynamics (no mechanics that matter: the
//! flywheel only integrates the torque), the trace's channel column is the dynamics' output, and
//! it must follow the closed-form step response of an underdamped, a critically damped and an
//! overdamped second-order system tick by tick to 1e-6 relative, under both integrators; the
//! flywheel's speed must follow the closed-form integral of that torque. A held command gives no
//! motion of the channel, the energy balance closes, a bad value is rejected at its field, and the
//! plugin's closed-loop 1-2 upshift runs to the end and shifts.

use shiftlab::scene::SceneError;
use shiftlab::sim::{RunResult, Simulation};
use std::path::Path;

/// The step the command makes: from `BEFORE` to `AFTER` N·m at `STEP_S`.
const BEFORE: f64 = 50.0;
const AFTER: f64 = 250.0;
const STEP_S: f64 = 0.05;
/// The flywheel's inertia, kg·m².
const INERTIA: f64 = 2.0;

/// A flywheel of `INERTIA` at rest, driven by the channel `drive_Nm` written as `channel`.
/// Tolerances: rtol = atol = 1e-8, the tree's scenes' own; the global error of these 0.5 s runs
/// then stays near 1e-8 relative (worst 9e-9, the implicit method on ζ = 0.3), two orders below the
/// 1e-6 the tests ask for.
fn flywheel(method: &str, channel: &str) -> String {
    format!(
        r#"Scene(
    name: "second_order_flywheel",
    solver: (method: {method}, duration_s: 0.5, tick_s: 0.001, rtol: 1e-8, atol: 1e-8, max_step_s: 0.05),
    members: [(name: "wheel", inertia_kgm2: {INERTIA})],
    channels: [{channel}],
    parts: [TorqueSource(name: "drive", member: "wheel", torque: "drive_Nm")],
)"#
    )
}

/// The channel stepping from `BEFORE` to `AFTER` at `STEP_S` behind `SecondOrderLag(f, ζ)`.
fn stepped(f_hz: f64, zeta: f64) -> String {
    format!(
        r#"(name: "drive_Nm", signal: Step(time_s: {STEP_S}, before: {BEFORE}, after: {AFTER}),
         dynamics: SecondOrderLag(natural_frequency_hz: {f_hz}, damping_ratio: {zeta}))"#
    )
}

fn run(text: &str) -> RunResult {
    let loaded = shiftlab_actuator_dynamics::app()
        .load_str("flywheel.ron", text)
        .unwrap_or_else(|e| panic!("{e}"));
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    result
}

/// The closed form of `ë + 2ζω·ė + ω²·e = 0` from `e(0) = e0`, `ė(0) = 0` (the response's
/// distance from its new command after a step): `(e(s), ė(s))`, written out separately for each
/// damping regime.
fn free_response(omega: f64, zeta: f64, e0: f64, s: f64) -> (f64, f64) {
    if zeta < 1.0 {
        // Underdamped: e = e0·e^(−ζωs)·(cos ω_d s + ζω/ω_d · sin ω_d s), ω_d = ω·√(1 − ζ²).
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let decay = (-zeta * omega * s).exp();
        let e = e0 * decay * ((wd * s).cos() + zeta * omega / wd * (wd * s).sin());
        let de = -e0 * omega * omega / wd * decay * (wd * s).sin();
        (e, de)
    } else if zeta == 1.0 {
        // Critically damped: e = e0·(1 + ωs)·e^(−ωs).
        let decay = (-omega * s).exp();
        (
            e0 * (1.0 + omega * s) * decay,
            -e0 * omega * omega * s * decay,
        )
    } else {
        // Overdamped: real poles r1,2 = −ω·(ζ ∓ √(ζ² − 1)), e = e0·(r2·e^(r1 s) − r1·e^(r2 s))/(r2 − r1).
        let root = (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-omega * (zeta - root), -omega * (zeta + root));
        let (x1, x2) = ((r1 * s).exp(), (r2 * s).exp());
        let e = e0 * (r2 * x1 - r1 * x2) / (r2 - r1);
        let de = e0 * r1 * r2 * (x1 - x2) / (r2 - r1);
        (e, de)
    }
}

/// The exact channel value and flywheel speed at `t` for the step of [`stepped`].
fn exact(f_hz: f64, zeta: f64, t: f64) -> (f64, f64) {
    if t < STEP_S {
        return (BEFORE, BEFORE * t / INERTIA);
    }
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    let s = t - STEP_S;
    let e0 = BEFORE - AFTER;
    let (e, de) = free_response(omega, zeta, e0, s);
    // ∫₀ˢ e = (2ζω·(e0 − e(s)) − ė(s)) / ω², from integrating the ODE once (ė(0) = 0).
    let integral_e = (2.0 * zeta * omega * (e0 - e) - de) / (omega * omega);
    let impulse = BEFORE * STEP_S + AFTER * s + integral_e;
    (AFTER + e, impulse / INERTIA)
}

/// Checks a run of the step behind `SecondOrderLag(f_hz, zeta)` against [`exact`], every tick.
fn check_step_response(f_hz: f64, zeta: f64) {
    for method in ["Explicit", "Implicit"] {
        let result = run(&flywheel(method, &stepped(f_hz, zeta)));
        let trace = &result.trace;
        let (time, value, speed) = (
            trace.time(),
            trace.column("drive_Nm").expect("the channel's column"),
            trace
                .column("wheel_speed_rad_s")
                .expect("the flywheel's speed"),
        );
        assert_eq!(time.len(), 501, "one row per tick and the start");
        let (mut worst_value, mut worst_speed): (f64, f64) = (0.0, 0.0);
        for k in 0..time.len() {
            let (p, w) = exact(f_hz, zeta, time[k]);
            let value_error = (value[k] - p).abs() / p.abs();
            assert!(
                value_error < 1e-6,
                "{method}, f = {f_hz} Hz, ζ = {zeta}: at t = {} s the channel is {}, exact {p}",
                time[k],
                value[k]
            );
            worst_value = worst_value.max(value_error);
            if k > 0 {
                let speed_error = (speed[k] - w).abs() / w.abs();
                assert!(
                    speed_error < 1e-6,
                    "{method}, f = {f_hz} Hz, ζ = {zeta}: at t = {} s the speed is {}, exact {w}",
                    time[k],
                    speed[k]
                );
                worst_speed = worst_speed.max(speed_error);
            }
        }
        // The response is a real one, not a step through: the value lags the command at first.
        let first_after = time.iter().position(|&t| t > STEP_S).unwrap();
        assert!(value[first_after] < BEFORE + 0.1 * (AFTER - BEFORE));
        // The balance of a flywheel and a source is the kinetic energy against the source's work.
        assert!(
            result.energy.relative_residual < 1e-9,
            "{method}: energy residual {}",
            result.energy.relative_residual
        );
        eprintln!(
            "{method}, f = {f_hz} Hz, ζ = {zeta}: worst relative error {worst_value:.2e} (channel), \
             {worst_speed:.2e} (speed); {} steps",
            result.stats.steps
        );
    }
}

#[test]
fn an_underdamped_step_response_matches_the_closed_form_tick_by_tick() {
    // ζ = 0.3: overshoot e^(−πζ/√(1−ζ²)) = 37 %, a few oscillations within the run.
    check_step_response(10.0, 0.3);
}

#[test]
fn a_critically_damped_step_response_matches_the_closed_form_tick_by_tick() {
    check_step_response(10.0, 1.0);
}

#[test]
fn an_overdamped_step_response_matches_the_closed_form_tick_by_tick() {
    // ζ = 2.5: poles at 2.1 Hz and 47.9 Hz, a slow creep after a fast start.
    check_step_response(10.0, 2.5);
}

#[test]
fn a_held_command_gives_no_motion() {
    for method in ["Explicit", "Implicit"] {
        let channel = r#"(name: "drive_Nm", initial: 120.0,
            dynamics: SecondOrderLag(natural_frequency_hz: 10.0, damping_ratio: 0.3))"#;
        let result = run(&flywheel(method, channel));
        let trace = &result.trace;
        let value = trace.column("drive_Nm").unwrap();
        // At rest at its command from the start, and the derivatives there are exactly zero:
        // not one bit of motion, however long the steps.
        assert!(
            value.iter().all(|&v| v == 120.0),
            "{method}: the channel moved under a held command"
        );
        // The flywheel sees the full torque from t = 0: ω = 120 t / 2.
        let (time, speed) = (trace.time(), trace.column("wheel_speed_rad_s").unwrap());
        for k in 0..time.len() {
            assert!((speed[k] - 60.0 * time[k]).abs() < 1e-9, "{method}");
        }
        assert!(result.energy.relative_residual < 1e-9);
    }
}

/// Loads `text` with the plugin; the error it must end in.
fn error_of(text: &str) -> SceneError {
    match shiftlab_actuator_dynamics::app().load_str("bad.ron", text) {
        Ok(_) => panic!("the bad scene was accepted"),
        Err(e) => e,
    }
}

/// Line and column (1-based, the column in characters) where `needle`, which must occur once, is
/// written in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    assert_eq!(
        text.matches(needle).count(),
        1,
        "`{needle}` must occur once"
    );
    let before = &text[..text.find(needle).unwrap()];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    (line, column)
}

/// The scene with the channel behind `SecondOrderLag(natural_frequency_hz: f, damping_ratio: z)`
/// (as written), and the error it gives: at `field`'s `field: value` text, reported as
/// `bad.ron:line:column: in `drive_Nm.dynamics.<field>``, saying each of `says`.
#[track_caller]
fn assert_rejected(f: &str, z: &str, field: &str, says: &[&str]) {
    let channel = format!(
        r#"(name: "drive_Nm", initial: 1.0, dynamics: SecondOrderLag(natural_frequency_hz: {f}, damping_ratio: {z}))"#
    );
    let text = flywheel("Explicit", &channel);
    let e = error_of(&text);
    let value = if field == "natural_frequency_hz" {
        f
    } else {
        z
    };
    let at = position_of(&text, &format!("{field}: {value}"));
    let label = format!("drive_Nm.dynamics.{field}");
    let shown = e.to_string();
    assert_eq!((e.line, e.column), at, "position of: {shown}");
    assert_eq!(e.field, label, "{shown}");
    let prefix = format!("bad.ron:{}:{}: in `{label}`: ", at.0, at.1);
    assert!(
        shown.starts_with(&prefix),
        "`{shown}` should start with `{prefix}`"
    );
    for s in says {
        assert!(e.message.contains(s), "`{shown}` should say `{s}`");
    }
}

#[test]
fn bad_values_are_rejected_at_their_field() {
    assert_rejected(
        "0.0",
        "0.7",
        "natural_frequency_hz",
        &["expected a positive natural frequency in Hz", "got 0"],
    );
    assert_rejected(
        "-10.0",
        "0.7",
        "natural_frequency_hz",
        &["expected a positive natural frequency in Hz", "got -10"],
    );
    assert_rejected(
        "800.0",
        "0.7",
        "natural_frequency_hz",
        &["at most 500 Hz", "got 800", "leave `dynamics` out"],
    );
    assert_rejected(
        "10.0",
        "-0.1",
        "damping_ratio",
        &["expected a damping ratio of 0 or more", "got -0.1"],
    );
    // Overdamped at 100 Hz with ζ = 5: the faster pole at 100·(5 + √24) = 989.9 Hz.
    assert_rejected(
        "100.0",
        "5.0",
        "damping_ratio",
        &[
            "faster pole at 989.8979 Hz",
            "above 500 Hz",
            "FirstOrderLag",
        ],
    );
    // At the bounds themselves the scene loads: 500 Hz, and no damping at all.
    for (f, z) in [("500.0", "0.7"), ("10.0", "0.0"), ("100.0", "2.5")] {
        let channel = format!(
            r#"(name: "drive_Nm", initial: 1.0, dynamics: SecondOrderLag(natural_frequency_hz: {f}, damping_ratio: {z}))"#
        );
        shiftlab_actuator_dynamics::app()
            .load_str("good.ron", &flywheel("Explicit", &channel))
            .unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn a_misspelt_field_or_a_missing_plugin_is_named() {
    let channel = r#"(name: "drive_Nm", initial: 1.0, dynamics: SecondOrderLag(natural_frequency: 10.0, damping_ratio: 0.7))"#;
    let text = flywheel("Explicit", channel);
    let e = error_of(&text);
    let shown = e.to_string();
    assert_eq!(
        (e.line, e.column),
        position_of(&text, "natural_frequency:"),
        "{shown}"
    );
    assert!(shown.contains("natural_frequency_hz"), "{shown}");

    // Without the plugin the kind is unknown, and the message lists what is registered.
    let channel = r#"(name: "drive_Nm", initial: 1.0, dynamics: SecondOrderLag(natural_frequency_hz: 10.0, damping_ratio: 0.7))"#;
    let text = flywheel("Explicit", channel);
    let e = match shiftlab::App::new().load_str("bad.ron", &text) {
        Ok(_) => panic!("a scene with an unregistered kind was accepted"),
        Err(e) => e,
    };
    let shown = e.to_string();
    assert_eq!(
        (e.line, e.column),
        position_of(&text, "SecondOrderLag"),
        "{shown}"
    );
    assert!(
        shown.contains("SecondOrderLag") && shown.contains("FirstOrderLag"),
        "{shown}"
    );
}

#[test]
fn the_closed_loop_upshift_behind_the_second_order_response_runs_and_shifts() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/jeep_wj_45rfe_1_2_closed_loop_second_order.ron");
    let loaded = shiftlab_actuator_dynamics::app()
        .load_file(&path)
        .unwrap_or_else(|e| panic!("{e}"));
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    assert_eq!(result.end_time_s, 6.0, "the run stops early");
    assert!(result.energy.relative_residual < 1e-9);
    let shift = result.shift.as_ref().expect("a transmission");
    assert_eq!(shift.commands.len(), 1, "one 1-2 command");
    let names: Vec<&str> = shift.intervals.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(
        names,
        ["first", "fill", "torque_phase", "inertia_phase", "second"],
        "phases"
    );
    assert_eq!(
        shift.phase.name(),
        "second",
        "the shift ends in second gear"
    );
    // The clutch sees the response, not the command: at the start of the fill the pressure
    // trails the controller's command by the response's few tens of milliseconds.
    let trace = &result.trace;
    let (time, pressure, command) = (
        trace.time(),
        trace.column("clutch2_pressure_Pa").unwrap(),
        trace.column("clutch2_pressure_command_Pa").unwrap(),
    );
    let k = time.iter().position(|&t| t >= 2.70).unwrap();
    assert!(
        pressure[k] < 0.8 * command[k],
        "at {} s: pressure {} for command {}",
        time[k],
        pressure[k],
        command[k]
    );
}
