//! The default scene, the thesis's open-loop 1-2 upshift, against the figures of the parameter
//! sheet (shared/params/jeep_wj_45rfe.md, "What these numbers produce"), which come from an
//! independent implementation of chapter 3 with the same numbers: shift command at 2.54 s, torque
//! phase 0.165 s, inertia phase 0.500 s, clutch-2 energy 4.9 kJ (TP) and 22.1 kJ (IP).

use shiftlab::output::Summary;
use shiftlab::sim::Simulation;
use std::path::Path;

fn summary() -> (Summary, shiftlab::sim::RunResult) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_45rfe_1_2.ron");
    let shiftlab::scene::Loaded {
        scene,
        resolved: built,
    } = shiftlab::App::new().load_file(&path).expect("scene loads");
    let result = Simulation::new(built).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    (Summary::from_run(&scene, &result), result)
}

fn within(value: f64, reference: f64, relative: f64) -> bool {
    ((value - reference) / reference).abs() <= relative
}

#[test]
fn phases_and_clutch_energies_match_the_parameter_sheet() {
    let (s, _) = summary();
    let command = s
        .shift_commands
        .first()
        .expect("a shift was commanded")
        .time_s;
    assert!((command - 2.54).abs() < 0.01, "command at {command} s");
    let tp = &s.phases["torque_phase"];
    let ip = &s.phases["inertia_phase"];
    assert!(
        within(tp.duration_s, 0.165, 0.02),
        "torque phase {} s",
        tp.duration_s
    );
    assert!(
        within(ip.duration_s, 0.500, 0.02),
        "inertia phase {} s",
        ip.duration_s
    );
    assert!(
        within(tp.clutch_energy_J, 4.9e3, 0.03),
        "TP clutch energy {} J",
        tp.clutch_energy_J
    );
    assert!(
        within(ip.clutch_energy_J, 22.1e3, 0.03),
        "IP clutch energy {} J",
        ip.clutch_energy_J
    );
    // Jerk integrals are not part of the acceptance figures, but the sheet gives them (20.2, 15.7).
    assert!(
        within(tp.jerk_integral_m2_s5, 20.2, 0.1),
        "TP jerk {}",
        tp.jerk_integral_m2_s5
    );
    assert!(
        within(ip.jerk_integral_m2_s5, 15.7, 0.1),
        "IP jerk {}",
        ip.jerk_integral_m2_s5
    );
}

#[test]
fn phases_come_in_the_thesis_order_from_network_events() {
    let (s, _) = summary();
    let names: Vec<&str> = s.phase_intervals.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["first", "fill", "torque_phase", "inertia_phase", "second"]
    );
    let kinds: Vec<(String, String)> = s
        .events
        .iter()
        .map(|e| {
            (
                serde_json::to_value(e.kind)
                    .unwrap()
                    .as_str()
                    .unwrap()
                    .to_string(),
                e.element.clone(),
            )
        })
        .collect();
    let expect = [
        ("engage", "clutch2"),
        ("overrun", "sprag"),
        ("lock", "clutch2"),
    ];
    assert_eq!(kinds.len(), expect.len(), "{kinds:?}");
    for (k, e) in kinds.iter().zip(expect) {
        assert_eq!((k.0.as_str(), k.1.as_str()), e);
    }
}

#[test]
fn output_torque_dips_in_the_torque_phase_and_humps_in_the_inertia_phase() {
    let (s, r) = summary();
    let t = r.trace.time();
    let torque = r.trace.column("output_torque_Nm").unwrap();
    let tp = &s.phases["torque_phase"];
    let ip = &s.phases["inertia_phase"];
    let at = |x: f64| torque[t.iter().position(|&y| y >= x).unwrap()];
    let before = at(tp.start_s - 0.01);
    let dip = at(tp.end_s - 0.001);
    let hump = (0..t.len())
        .filter(|&i| t[i] > ip.start_s && t[i] < ip.end_s)
        .map(|i| torque[i])
        .fold(f64::MIN, f64::max);
    let after = at(ip.end_s + 0.3);
    assert!(dip < 0.8 * before, "no dip: {before} -> {dip}");
    assert!(
        hump > after && hump > dip,
        "no hump: {dip} -> {hump} -> {after}"
    );
    // In second gear the output torque is lower than in first (ratio 1.67 instead of 3.00).
    assert!(
        after < before,
        "second-gear torque {after} not below first-gear {before}"
    );
}

#[test]
fn energy_balance_closes() {
    let (s, _) = summary();
    let e = &s.energy_balance;
    assert!(e.relative_residual < 1e-4, "{e:?}");
    // Every loss is dissipation, never a gain.
    for (name, loss) in &e.losses_j {
        assert!(*loss >= -1e-6, "{name} gained {loss} J");
    }
}

#[test]
fn same_scene_same_numbers_bit_for_bit() {
    let (a, ra) = summary();
    let (b, rb) = summary();
    // All but the wall-clock time of the simulation.
    let text = |s: &shiftlab::output::Summary| {
        shiftlab::output::summary::without_wall_time(&serde_json::to_string(s).unwrap())
    };
    assert_eq!(text(&a), text(&b));
    for name in ra.trace.names() {
        let (x, y) = (
            ra.trace.column(name).unwrap(),
            rb.trace.column(name).unwrap(),
        );
        assert!(
            x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()),
            "column {name} differs"
        );
    }
}

/// The default scene's implicit integration at its tolerance against the explicit method at a
/// far tighter one: two different methods on the same equations must give the same figures.
#[test]
fn implicit_run_agrees_with_a_tight_explicit_run() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_45rfe_1_2.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("solver:"))
        .unwrap();
    assert!(line.contains("method: Implicit"), "{line}");
    let tight = text.replacen(
        line,
        "    solver: (method: Explicit, duration_s: 6.0, tick_s: 0.001, rtol: 1e-10, atol: 1e-10),",
        1,
    );
    let run = |text: &str| {
        let shiftlab::scene::Loaded {
            scene,
            resolved: built,
        } = shiftlab::App::new().load_str("jeep.ron", text).unwrap();
        let r = Simulation::new(built).run();
        assert!(r.error.is_none(), "{:?}", r.error);
        (Summary::from_run(&scene, &r), r.stats.steps)
    };
    let (implicit, implicit_steps) = run(&text);
    let (explicit, explicit_steps) = run(&tight);
    for phase in ["torque_phase", "inertia_phase"] {
        let (a, b) = (&implicit.phases[phase], &explicit.phases[phase]);
        assert!(
            (a.duration_s - b.duration_s).abs() < 2e-5,
            "{phase}: {a:?} vs {b:?}"
        );
        assert!(
            within(a.clutch_energy_J, b.clutch_energy_J, 1e-4),
            "{phase}: {a:?} vs {b:?}"
        );
        assert!(
            within(a.jerk_integral_m2_s5, b.jerk_integral_m2_s5, 1e-3),
            "{phase}: {a:?} vs {b:?}"
        );
    }
    // The point of the implicit method: far fewer steps through the stiff launch.
    assert!(
        implicit_steps * 3 < explicit_steps,
        "{implicit_steps} implicit vs {explicit_steps} explicit steps"
    );
}
