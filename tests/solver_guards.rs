//! Solver guards: a run that goes wrong stops with a message that says when (simulated time), in
//! which mode and at which element, instead of hanging or writing NaN into the results.

use shiftlab::sim::{RunResult, Simulation};

const JEEP: &str = include_str!("../scenes/jeep_wj_45rfe_1_2.ron");
const SOLVER: &str =
    "solver: (method: Implicit, duration_s: 6.0, tick_s: 0.001, rtol: 1e-6, atol: 1e-6)";

/// The default scene with `from` (which must occur exactly once) replaced by `to`.
fn variant(from: &str, to: &str) -> String {
    assert_eq!(JEEP.matches(from).count(), 1, "`{from}` must occur once");
    JEEP.replacen(from, to, 1)
}

/// The default scene with extra solver settings (`, key: value, ...`).
fn with_solver(extra: &str) -> String {
    variant(SOLVER, &format!("{}{extra})", &SOLVER[..SOLVER.len() - 1]))
}

fn run(text: &str) -> RunResult {
    let shiftlab::scene::Loaded {
        resolved: built, ..
    } = shiftlab::App::new()
        .load_str("guard.ron", text)
        .unwrap_or_else(|e| panic!("{e}"));
    Simulation::new(built).run()
}

/// The simulated time a plant error names (`at t = 1.234567 s ...`).
fn time_of(error: &str) -> f64 {
    let rest = error
        .strip_prefix("at t = ")
        .unwrap_or_else(|| panic!("no time in `{error}`"));
    rest.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn a_runaway_speed_stops_the_run_at_the_step_where_it_first_appears() {
    // The engine revs past 250 rad/s during the launch; a limit of 250 rad/s makes that a
    // runaway.
    let limit = 250.0;
    let free = run(JEEP);
    assert!(free.error.is_none(), "{:?}", free.error);
    let t = free.trace.time();
    let w = free.trace.column("engine_speed_rad_s").unwrap();
    let first_above = (0..t.len())
        .find(|&i| w[i] > limit)
        .expect("the engine passes 250 rad/s");
    assert!(first_above > 0);

    let stopped = run(&with_solver(&format!(", max_speed_rad_s: {limit}")));
    let e = stopped.error.expect("the runaway must stop the run");
    eprintln!("{e}");
    for says in [
        "member 'engine'",
        "ran away",
        "limit of ±250",
        "rad/s",
        "(mode: ",
    ] {
        assert!(e.contains(says), "`{e}` should say `{says}`");
    }
    // Stopped within the tick in which the speed first exceeded the limit: after the last sample
    // below it, no later than the first sample above it (samples every 1 ms tick).
    let at = time_of(&e);
    assert!(
        at > t[first_above - 1] && at <= t[first_above] + 1e-6,
        "stopped at {at} s; the trace crosses between {} s and {} s",
        t[first_above - 1],
        t[first_above]
    );
    assert!(stopped.end_time_s <= t[first_above] + 1e-3);
    // Everything recorded before the stop is finite.
    for name in stopped.trace.names() {
        let col = stopped.trace.column(name).unwrap();
        assert!(
            col.iter().all(|v| v.is_finite()),
            "{name} holds a non-finite value"
        );
    }
}

#[test]
fn an_infinite_acceleration_names_the_member_and_the_forces_on_it() {
    // A finite but absurd torque on a light member gives an acceleration that overflows to
    // infinity: no step size can help, so the run stops at once instead of shrinking its step.
    let text = variant(
        r#"(name: "clutch2_pressure_Pa", min: 0.0, max: 1140000.0),"#,
        r#"(name: "clutch2_pressure_Pa", min: 0.0, max: 1140000.0),
        (name: "kick_Nm", signal: Step(time_s: 1.0, after: 1e308)),"#,
    );
    let text = text.replacen(
        "    road: (grade_rad: 0.0),",
        "    road: (grade_rad: 0.0),\n",
        1,
    );
    let text = text.replacen(
        r#"        RoadLoad("#,
        r#"        TorqueSource(name: "kick", member: "input_sun", torque: "kick_Nm"),
        RoadLoad("#,
        1,
    );
    let r = run(&text);
    let e = r.error.expect("an infinite acceleration must stop the run");
    eprintln!("{e}");
    assert!(
        e.contains("is inf") || e.contains("is NaN") || e.contains("is -inf"),
        "{e}"
    );
    assert!(e.contains("(mode: "), "{e}");
    // Where the torque comes in: at the step of the signal, 1 s, not after a search for a step
    // size that cannot exist.
    let at = time_of(&e);
    assert!((1.0..1.001).contains(&at), "stopped at {at} s: {e}");
    assert!(e.contains("kick"), "the force element should be named: {e}");
}

#[test]
fn the_run_step_budget_stops_a_run_that_would_go_on_for_ever() {
    let r = run(&with_solver(", max_steps: 500"));
    let e = r.error.expect("the budget must stop the run");
    assert!(e.contains("budget of 500 integration steps"), "{e}");
    assert!(e.contains("solver.max_steps"), "{e}");
    assert!(r.end_time_s < 6.0);
    assert!(r.stats.steps + r.stats.rejected <= 500);
}

#[test]
fn a_step_size_underflow_is_reported_with_the_mode() {
    // A drive shaft stiff beyond any step double precision can take near t = 0, for the explicit
    // method (the implicit one is stable on it).
    let text = variant("stiffness_Nm_per_rad: 1600", "stiffness_Nm_per_rad: 1e36").replacen(
        "method: Implicit",
        "method: Explicit",
        1,
    );
    let r = run(&text);
    let e = r.error.expect("the step must underflow");
    eprintln!("{e}");
    assert!(e.contains("step size underflowed"), "{e}");
    assert!(e.contains("(mode: sprag locked, clutch2 free)"), "{e}");
}

#[test]
fn mode_changes_piling_up_in_time_are_reported_as_zeno_behaviour() {
    // A torque on the turbine that alternates at 20 kHz locks and frees the sprag twice a
    // period: events far denser in time than any real shift.
    let text = variant(
        r#"(name: "clutch2_pressure_Pa", min: 0.0, max: 1140000.0),"#,
        r#"(name: "clutch2_pressure_Pa", min: 0.0, max: 1140000.0),
        (name: "buzz_Nm", signal: Sine(amplitude: 2000.0, frequency_hz: 20000.0)),"#,
    );
    let text = text.replacen(
        r#"        RoadLoad("#,
        r#"        TorqueSource(name: "buzz", member: "input_sun", torque: "buzz_Nm"),
        RoadLoad("#,
        1,
    );
    let r = run(&text);
    let e = r.error.expect("the chattering must stop the run");
    eprintln!("{e}");
    assert!(e.contains("Zeno"), "{e}");
    assert!(e.contains("sprag"), "the element should be named: {e}");

    // The same detection, with a tight window, on the default scene's own three events: it is
    // the count within the window that matters.
    let r = run(&with_solver(", zeno_events: 1, zeno_window_s: 1.0"));
    let e = r
        .error
        .expect("two events within a second exceed a limit of one");
    assert!(
        e.contains("more than 1 mode changes happened within 1000.000 ms"),
        "{e}"
    );
    // The defaults leave the scene alone.
    assert!(run(JEEP).error.is_none());
}

#[test]
fn solver_limits_out_of_range_are_scene_errors() {
    for (extra, field) in [
        (", max_speed_rad_s: 0", "solver.max_speed_rad_s"),
        (", max_steps: 0", "solver.max_steps"),
        (", zeno_events: 0", "solver.zeno_events"),
        (", zeno_window_s: -1", "solver.zeno_window_s"),
    ] {
        let text = with_solver(extra);
        let Err(e) = shiftlab::App::new().load_str("bad.ron", &text) else {
            panic!("must be rejected")
        };
        assert_eq!(e.field, field, "{e}");
        assert!(e.message.starts_with("expected"), "{e}");
        let solver_line = JEEP.lines().position(|l| l.contains(SOLVER)).unwrap() + 1;
        assert_eq!(e.line, solver_line, "{e}");
    }
    // A run that could never finish in reasonable time: 1e12 ticks.
    let text = variant("duration_s: 6.0", "duration_s: 1e9");
    let Err(e) = shiftlab::App::new().load_str("bad.ron", &text) else {
        panic!("must be rejected")
    };
    assert_eq!(e.field, "solver.duration_s", "{e}");
    assert!(e.message.contains("at most 1e8 control ticks"), "{e}");
}

#[test]
fn a_run_whose_energy_balance_does_not_close_fails() {
    // Dormand–Prince at rtol 0.09 over the stiff launch: the run reaches its end, but 170 % of
    // the engine's work is unaccounted for. It used to exit 0, printing the residual itself.
    let loose = variant(
        SOLVER,
        "solver: (method: Explicit, duration_s: 6.0, tick_s: 0.001, rtol: 0.09, atol: 0.9)",
    );
    let r = run(&loose);
    assert!(r.energy.relative_residual > 0.5, "{:?}", r.energy);
    assert_eq!(r.end_time_s, 6.0, "the run reached its end");
    let e = r.error.expect("the result cannot be trusted");
    assert_eq!(time_of(&e), 6.0);
    for says in [
        "energy balance does not close",
        "solver.max_energy_residual",
        "rtol",
    ] {
        assert!(e.contains(says), "`{e}` should say `{says}`");
    }
    // The scene may accept it, knowingly.
    let accepted = run(&loose.replace("atol: 0.9)", "atol: 0.9, max_energy_residual: 10.0)"));
    assert_eq!(accepted.error, None);
    // The default scene is far inside the default limit.
    assert_eq!(run(JEEP).error, None);
}

#[test]
fn a_long_dead_time_costs_no_more_steps() {
    // A 10 s dead time holds the throttle the cylinders see at its initial 0 for the whole run:
    // the engine stalls within 0.6 s. Its friction torque then flipped sign about zero speed and
    // the integrator took 31 M steps for the 6 s (35 s of wall time instead of 7 ms).
    let text = variant("dead_time_s: 0.05", "dead_time_s: 10.0");
    let text = text.replacen("duration_s: 6.0", "duration_s: 2.0", 1);
    let r = run(&text);
    assert_eq!(r.error, None);
    let engine = r.trace.column("engine_speed_rad_s").unwrap();
    assert!(engine.last().unwrap().abs() < 0.1, "the engine stalled");
    assert!(r.stats.steps < 20_000, "{} steps", r.stats.steps);
}
