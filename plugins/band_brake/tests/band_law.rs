//! The band brake against numbers computed here from the capstan relation alone (Shigley §16-4:
//! `P1/P2 = e^(fφ)`, `T = (P1 − P2)·r`; the servo on the slack end when energising, on the tight
//! end otherwise), never from the plugin's own functions: the capacity ratio of the two
//! directions, drums held against torque sources just below and just above the capacity in each
//! direction, the sliding torque of a slipping band per direction, spinning drums stopped by the
//! band in closed-form times, and the inverse `command_for_torque`.

use shiftlab::plant::{Direction, FrictionLaw};
use shiftlab::sim::{RunResult, Simulation};
use shiftlab_band_brake::BandBrakeLaw;

/// Servo area, m².
const AREA: f64 = 0.004;
/// Drum radius, m.
const RADIUS: f64 = 0.08;
/// Wrap angle, degrees (the scenes write degrees; the law works in rad).
const WRAP_DEG: f64 = 320.0;
const MU_STATIC: f64 = 0.13;
const MU_KINETIC: f64 = 0.11;
/// Servo pressure, Pa.
const PRESSURE: f64 = 800e3;
/// Return-spring pressure, Pa.
const RETURN: f64 = 60e3;

fn theta() -> f64 {
    WRAP_DEG * std::f64::consts::PI / 180.0
}

/// Torque of the band with coefficient `mu`, from the band tensions: energising, the servo holds
/// the slack end (P2 = F, P1 = F·e^(μθ)); de-energising, the tight end (P1 = F, P2 = F·e^(−μθ)).
fn capstan_torque(energising: bool, mu: f64) -> f64 {
    // The servo force F = A · (P − P_return).
    let f = AREA * (PRESSURE - RETURN);
    let (p1, p2) = if energising {
        (f * (mu * theta()).exp(), f)
    } else {
        (f, f * (-mu * theta()).exp())
    };
    (p1 - p2) * RADIUS
}

/// A `BandBrake(...)` on `drum`, energising backward, with the constants above.
fn band(name: &str, drum: &str) -> String {
    format!(
        r#"BandBrake(name: "{name}", drum: "{drum}", pressure: "servo_Pa", servo_area_m2: {AREA},
            drum_radius_m: {RADIUS}, wrap_angle_deg: {WRAP_DEG}, mu_static: {MU_STATIC},
            mu_kinetic: {MU_KINETIC}, return_pressure_Pa: {RETURN}, energising: Backward),"#
    )
}

fn run(name: &str, scene: &str) -> RunResult {
    let loaded = shiftlab_band_brake::app()
        .load_str(&format!("{name}.ron"), scene)
        .unwrap_or_else(|e| panic!("{e}"));
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{name}: {:?}", result.error);
    result
}

fn last(result: &RunResult, column: &str) -> f64 {
    *result
        .trace
        .column(column)
        .unwrap_or_else(|| panic!("no column {column}"))
        .last()
        .unwrap()
}

/// The law a scene built, as the network holds it.
fn built_law() -> BandBrakeLaw {
    let scene = format!(
        r#"Scene(name: "one_band", solver: (duration_s: 0.01, tick_s: 0.001),
            members: [(name: "drum", inertia_kgm2: 0.05)],
            channels: [(name: "servo_Pa", signal: Constant({PRESSURE}))],
            parts: [{}],
        )"#,
        band("band", "drum")
    );
    let loaded = shiftlab_band_brake::app()
        .load_str("one_band.ron", &scene)
        .unwrap_or_else(|e| panic!("{e}"));
    let net = loaded.resolved.plant.network();
    let i = net
        .friction("band")
        .expect("the band is a friction element");
    net.frictions[i]
        .law
        .as_any()
        .downcast_ref::<BandBrakeLaw>()
        .expect("a band-brake law")
        .clone()
}

#[test]
fn the_capacity_ratio_between_the_directions_is_e_to_the_mu_theta() {
    let law = built_law();
    assert!((law.wrap_angle_rad - theta()).abs() < 1e-15);
    let inputs = [PRESSURE];
    let energising = law.static_capacity(Direction::Backward, &inputs);
    let de_energising = law.static_capacity(Direction::Forward, &inputs);
    let ratio = energising / de_energising;
    let closed = (MU_STATIC * theta()).exp();
    assert!(
        (ratio - closed).abs() <= 4.0 * f64::EPSILON * closed,
        "ratio {ratio} vs e^(μθ) = {closed}"
    );
    // Each capacity against the band tensions.
    for (cap, en) in [(energising, true), (de_energising, false)] {
        let t = capstan_torque(en, MU_STATIC);
        assert!((cap - t).abs() <= 1e-12 * t, "{cap} vs {t}");
    }
    // The sliding torques keep the same ratio at the sliding μ.
    let ratio_k = law.kinetic_torque(Direction::Backward, 7.0, &inputs)
        / law.kinetic_torque(Direction::Forward, 7.0, &inputs);
    let closed_k = (MU_KINETIC * theta()).exp();
    assert!((ratio_k - closed_k).abs() <= 4.0 * f64::EPSILON * closed_k);
}

#[test]
fn command_for_torque_inverts_capacity_and_sliding_torque_to_1e_12() {
    let law = built_law();
    for d in Direction::BOTH {
        for torque in [0.5, 40.0, 122.0, 252.0, 900.0] {
            let p = law.command_for_torque(d, torque, None).unwrap();
            let back = law.static_capacity(d, &[p]);
            assert!(
                (back - torque).abs() <= 1e-12 * torque,
                "{d:?}: capacity {back} for {torque}"
            );
            let p = law.command_for_torque(d, torque, Some(30.0)).unwrap();
            let back = law.kinetic_torque(d, 30.0, &[p]);
            assert!(
                (back - torque).abs() <= 1e-12 * torque,
                "{d:?}: sliding {back} for {torque}"
            );
        }
        // No torque is the return pressure: the band just touches.
        assert_eq!(law.command_for_torque(d, 0.0, None), Some(RETURN));
    }
}

/// Four drums, each held by a band and pushed by a constant torque: forward (de-energising) and
/// backward (energising), each 1e-6 below and 1e-6 above the closed-form capacity. Those below
/// stay locked and the band carries the source's torque; those above break loose and slide with
/// the direction's sliding torque, accelerating at the closed-form rate.
#[test]
fn a_held_drum_locks_up_to_the_capacity_and_breaks_loose_above_it_in_each_direction() {
    let de = capstan_torque(false, MU_STATIC);
    let en = capstan_torque(true, MU_STATIC);
    let cases = [
        ("fwd_below", de * (1.0 - 1e-6)),
        ("fwd_above", de * (1.0 + 1e-6)),
        ("bwd_below", -en * (1.0 - 1e-6)),
        ("bwd_above", -en * (1.0 + 1e-6)),
    ];
    let inertia = 0.05;
    let duration = 0.2;
    let members: String = cases
        .iter()
        .map(|(n, _)| format!(r#"(name: "{n}", inertia_kgm2: {inertia}),"#))
        .collect();
    let channels: String = cases
        .iter()
        .map(|(n, t)| format!(r#"(name: "{n}_Nm", signal: Constant({t:e})),"#))
        .collect();
    let parts: String = cases
        .iter()
        .map(|(n, _)| {
            format!(
                r#"TorqueSource(name: "{n}_push", member: "{n}", torque: "{n}_Nm"), {}"#,
                band(&format!("{n}_band"), n)
            )
        })
        .collect();
    let scene = format!(
        r#"Scene(name: "held", solver: (duration_s: {duration}, tick_s: 0.001, rtol: 1e-10, atol: 1e-10),
            members: [{members}],
            channels: [(name: "servo_Pa", signal: Constant({PRESSURE})), {channels}],
            parts: [{parts}],
        )"#
    );
    let result = run("held", &scene);
    for (n, t) in cases {
        let speed = result.trace.column(&format!("{n}_speed_rad_s")).unwrap();
        let carried = result.trace.column(&format!("{n}_band_torque_Nm")).unwrap();
        if n.ends_with("below") {
            assert!(
                speed.iter().all(|w| *w == 0.0),
                "{n}: the drum moved (last {})",
                speed.last().unwrap()
            );
            // Locked, the band passes the source's torque to the case.
            for c in &carried[1..] {
                assert!((c - t).abs() <= 1e-9 * t.abs(), "{n}: carried {c} vs {t}");
            }
        } else {
            // Broken loose at once, it slides in the push's direction with the sliding torque of
            // that direction (μ_kinetic, no slope): forward de-energising, backward energising.
            let forward = t > 0.0;
            let sliding = capstan_torque(!forward, MU_KINETIC);
            let signed = t.signum() * sliding;
            let c = *carried.last().unwrap();
            assert!((c - signed).abs() <= 1e-9 * sliding, "{n}: {c} vs {signed}");
            // Constant net torque: ω(t) = (T − T_sliding)·t / J.
            let w = *speed.last().unwrap();
            let expected = (t - signed) * duration / inertia;
            assert!(
                (w - expected).abs() <= 1e-7 * expected.abs(),
                "{n}: speed {w} vs {expected}"
            );
        }
    }
    // The modes at t = 0 are resolved without an event, and none changes afterwards: the held
    // drums never slip, the others never lock again.
    assert!(result.events.is_empty(), "{:?}", result.events);
}

/// Held drums whose push ramps through the closed-form capacity at 2 % of it per second,
/// crossing it at `t_cross` (forward de-energising, backward energising).
fn ramped_scene(cases: &[(&str, f64, f64)], duration: f64) -> String {
    let inertia = 0.05;
    let members: String = cases
        .iter()
        .map(|(n, _, _)| format!(r#"(name: "{n}", inertia_kgm2: {inertia}),"#))
        .collect();
    let channels: String = cases
        .iter()
        .map(|(n, c, t_cross)| {
            format!(
                r#"(name: "{n}_Nm", signal: Ramp(start_s: 0.0, duration_s: 1.0, from: {:e}, to: {:e})),"#,
                c * (1.0 - 0.02 * t_cross),
                c * (1.0 + 0.02 * (1.0 - t_cross))
            )
        })
        .collect();
    let parts: String = cases
        .iter()
        .map(|(n, _, _)| {
            format!(
                r#"TorqueSource(name: "{n}_push", member: "{n}", torque: "{n}_Nm"), {}"#,
                band(&format!("{n}_band"), n)
            )
        })
        .collect();
    format!(
        r#"Scene(name: "ramped", solver: (duration_s: {duration}, tick_s: 0.001, rtol: 1e-10, atol: 1e-10),
            members: [{members}],
            channels: [(name: "servo_Pa", signal: Constant({PRESSURE})), {channels}],
            parts: [{parts}],
        )"#
    )
}

/// The times at which `element` broke loose.
fn break_loose_times(result: &RunResult, element: &str) -> Vec<f64> {
    result
        .events
        .iter()
        .filter(|e| e.element == element && format!("{:?}", e.kind) == "BreakLoose")
        .map(|e| e.time_s)
        .collect()
}

/// A held drum whose push ramps through the closed-form capacity breaks loose (an event of the
/// locked band, located in time) when the push passes it, in each direction: at the crossing time
/// to 1e-6 s, so the break-loose torque matches the closed form to 2e-8 relative. Then it slides
/// the push's way.
#[test]
fn a_ramped_push_breaks_the_band_loose_at_the_closed_form_torque_in_each_direction() {
    let cases = [
        ("fwd", capstan_torque(false, MU_STATIC), 0.3),
        ("bwd", -capstan_torque(true, MU_STATIC), 0.6),
    ];
    let result = run("ramped", &ramped_scene(&cases, 0.8));
    for (n, c, t_cross) in cases {
        let breaks = break_loose_times(&result, &format!("{n}_band"));
        assert_eq!(breaks.len(), 1, "{n}: {:?}", result.events);
        assert!(
            (breaks[0] - t_cross).abs() < 1e-6,
            "{n}: broke loose at {} s, not {t_cross} s",
            breaks[0]
        );
        let w = last(&result, &format!("{n}_speed_rad_s"));
        assert!(w != 0.0 && w.signum() == c.signum(), "{n}: {w}");
    }
}

/// Two independent drums whose bands break loose at the same instant (here within a nanosecond)
/// must both slide on. The second event's mode search sees the first band still at zero slip and
/// may lock it again, but only where the locked guard allows it (the search tests a lock with the
/// guard's own `lock_margin`): it once accepted a carried torque up to `1e-9 · (1 + max |τ|)`
/// above the capacity against the guard's 1e-9 N·m, and the re-locked band, its guard negative
/// from the start, never saw a crossing and stayed locked while its push grew past the capacity.
/// Not specific to bands: any two elements whose events fall within the slip tolerance of each
/// other could do this.
#[test]
fn two_bands_breaking_loose_together_both_slide_on() {
    let cases = [
        ("fwd", capstan_torque(false, MU_STATIC), 0.5),
        ("bwd", -capstan_torque(true, MU_STATIC), 0.5),
    ];
    let result = run("together", &ramped_scene(&cases, 0.7));
    for (n, c, _) in cases {
        let w = last(&result, &format!("{n}_speed_rad_s"));
        assert!(
            w != 0.0 && w.signum() == c.signum(),
            "{n} is held at the end (speed {w}, band torque {}, capacity {c}); events {:?}",
            last(&result, &format!("{n}_band_torque_Nm")),
            result.events
        );
    }
}
