//! A slipping clutch whose engagement falls to exactly 0 and stays there is released where the
//! engagement reaches 0, whether that is a signal's breakpoint (the end of a ramp) or a time
//! inside a step (a ramp cut off by the channel's lower limit), and without any later event to
//! reveal it (issue 12, item 6; found against Modelica's SimpleGearShift).

use shiftlab::sim::Simulation;

/// A flywheel of 1 kg·m² at 10 rad/s braked by a normalised clutch (10 N·m per unit engagement,
/// so it keeps slipping) whose engagement channel is `channel`; `final_speed` is 10 rad/s less
/// the brake's impulse. The events of the run.
fn released(channel: &str, final_speed: f64) -> Vec<(f64, String)> {
    let scene = format!(
        r#"Scene(
    name: "release",
    solver: (duration_s: 1.0, tick_s: 0.001, rtol: 1e-9, atol: 1e-9),
    members: [(name: "J1", inertia_kgm2: 1.0, speed_rad_s: 10.0)],
    channels: [{channel}],
    parts: [
        Clutch(name: "brake", a: "J1", engagement: "f", mu: 0.5, peak: 1.1, geometry_m: 1.0, normal_force_max_N: 20.0),
    ],
)"#
    );
    let loaded = shiftlab::App::new()
        .load_str("release.ron", &scene)
        .unwrap();
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    let w = result.trace.column("J1_speed_rad_s").unwrap();
    let end = *w.last().unwrap();
    assert!((end - final_speed).abs() < 1e-6, "{end} rad/s at the end");
    result
        .events
        .iter()
        .map(|e| (e.time_s, format!("{:?}", e.kind)))
        .collect()
}

#[test]
fn a_ramp_to_exactly_zero_releases_at_its_end() {
    // f: 0.5 until 0.1 s, then down to exactly 0 at 0.3 s (a breakpoint), 0 from then on.
    // 5 N·m for 0.1 s and 2.5 N·m on average for 0.2 s take 1 rad/s.
    let events = released(
        r#"(name: "f", signal: Ramp(start_s: 0.1, duration_s: 0.2, from: 0.5, to: 0.0))"#,
        9.0,
    );
    assert_eq!(events.len(), 1, "{events:?}");
    let (t, kind) = &events[0];
    assert_eq!(kind, "Release");
    assert!((t - 0.3).abs() < 1e-9, "released at {t} s");
}

#[test]
fn a_ramp_cut_off_at_zero_by_the_limit_releases_where_it_reaches_zero() {
    // f: 0.5 down to −0.5 over 0.1..0.3 s, limited to ≥ 0: exactly 0 from 0.2 s on, which is
    // no breakpoint of the signal, so the release is found inside a step.
    // 5 N·m for 0.1 s and 2.5 N·m on average for 0.1 s take 0.75 rad/s.
    let events = released(
        r#"(name: "f", signal: Ramp(start_s: 0.1, duration_s: 0.2, from: 0.5, to: -0.5), min: 0.0)"#,
        9.25,
    );
    assert_eq!(events.len(), 1, "{events:?}");
    let (t, kind) = &events[0];
    assert_eq!(kind, "Release");
    assert!((t - 0.2).abs() < 1e-9, "released at {t} s");
}
