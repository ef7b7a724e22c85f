//! Steps that run on across control ticks: while no system changes an input the plant takes
//! long steps and reads each tick's state from the step's dense output; a held value that a
//! system sets at a tick takes effect at exactly that tick. Checked on a flywheel driven by a
//! held torque, whose speed is known in closed form, for both integration methods.

use shiftlab::sim::Simulation;
use shiftlab::sim::resources::PlantRes;

fn flywheel(method: &str) -> String {
    format!(
        r#"Scene(
    name: "flywheel",
    solver: (method: {method}, duration_s: 0.3, tick_s: 0.001, rtol: 1e-9, atol: 1e-9, max_step_s: 0.05),
    members: [(name: "wheel", inertia_kgm2: 2.0, speed_rad_s: 1.0)],
    channels: [(name: "drive_Nm", initial: 4.0)],
    parts: [TorqueSource(name: "drive", member: "wheel", torque: "drive_Nm")],
)"#
    )
}

#[test]
fn a_held_input_set_at_a_tick_acts_from_that_tick_on() {
    for method in ["Explicit", "Implicit"] {
        let text = flywheel(method);
        let shiftlab::scene::Loaded {
            resolved: built, ..
        } = shiftlab::App::new()
            .load_str("flywheel.ron", &text)
            .unwrap();
        let mut sim = Simulation::new(built);
        // ω = 1 + 2t for 0.1 s (4 N·m on 2 kg·m²), then −6 N·m: ω = 1.2 − 3(t − 0.1).
        let exact = |t: f64| {
            if t <= 0.1 {
                1.0 + 2.0 * t
            } else {
                1.2 - 3.0 * (t - 0.1)
            }
        };
        let speed = |sim: &Simulation| {
            let p = &sim.world.resource::<PlantRes>().0;
            (p.time(), p.speeds()[0])
        };
        for tick in 1..=300 {
            if tick == 101 {
                let mut plant = sim.world.resource_mut::<PlantRes>();
                let id = plant.0.channels().find("drive_Nm").unwrap();
                plant.0.set_held(id, -6.0);
            }
            sim.tick();
            let (t, w) = speed(&sim);
            assert!(
                (w - exact(t)).abs() < 1e-9,
                "{method}: at t = {t} s the speed is {w}, exact {}",
                exact(t)
            );
            if tick == 100 {
                // 100 ticks in a few long steps, not one step per tick.
                let steps = sim.world.resource::<PlantRes>().0.stats().steps;
                assert!(steps <= 10, "{method}: {steps} steps for 100 ticks");
            }
        }
    }
}

#[test]
fn holding_the_same_value_again_keeps_the_step() {
    let text = flywheel("Explicit");
    let shiftlab::scene::Loaded {
        resolved: built, ..
    } = shiftlab::App::new()
        .load_str("flywheel.ron", &text)
        .unwrap();
    let mut sim = Simulation::new(built);
    for _ in 0..200 {
        let mut plant = sim.world.resource_mut::<PlantRes>();
        let id = plant.0.channels().find("drive_Nm").unwrap();
        plant.0.set_held(id, 4.0);
        sim.tick();
    }
    let p = &sim.world.resource::<PlantRes>().0;
    assert!((p.speeds()[0] - 1.4).abs() < 1e-9, "{}", p.speeds()[0]);
    assert!(
        p.stats().steps <= 10,
        "{} steps for 200 ticks",
        p.stats().steps
    );
}

/// Held values behind a first-order lag (an actuator, eq. 4.5): the lag state's slope depends on
/// the target from the tick it is set, although the channel's value (the lag state) does not jump.
/// Targets X1 from t1 and X2 from t2 = t1 + one tick, the second set right after a step that ended
/// on the tick; closed form of x' = (X − x)/τ, J ω' = x, piece by piece. (The error control mends
/// a stale first slope here within tolerance; the lag-and-noise test below is the one that caught
/// it, on a controller that moves the target every tick.)
#[test]
fn a_new_target_behind_a_lag_acts_from_its_tick() {
    for method in ["Explicit", "Implicit"] {
        // A tick of 2⁻¹⁰ s: tick times and a step's end add up exactly, so the step that ends on
        // the first setting's next tick leaves its slope for the second setting's tick to reuse.
        let text = flywheel(method)
            .replace(
                r#"(name: "drive_Nm", initial: 4.0)"#,
                r#"(name: "drive_Nm", initial: 0.0, dynamics: FirstOrderLag(time_constant_s: 0.1))"#,
            )
            .replace("tick_s: 0.001", "tick_s: 0.0009765625");
        let shiftlab::scene::Loaded {
            resolved: built, ..
        } = shiftlab::App::new()
            .load_str("flywheel.ron", &text)
            .unwrap();
        let mut sim = Simulation::new(built);
        let (tau, inertia) = (0.1, 2.0);
        let tick_s = 0.0009765625;
        let pieces = [(50.0 * tick_s, 10.0), (51.0 * tick_s, 20.0)];
        // From (t0, x0, w0) towards target X: x and ω at t0 + s.
        let piece = |x0: f64, w0: f64, target: f64, s: f64| {
            let decay = (-s / tau).exp();
            let x = target + (x0 - target) * decay;
            let w = w0 + (target * s + (x0 - target) * tau * (1.0 - decay)) / inertia;
            (x, w)
        };
        let exact = |t: f64| {
            if t <= pieces[0].0 {
                return 1.0;
            }
            let (t1, x1) = pieces[0];
            let (t2, x2) = pieces[1];
            if t <= t2 {
                return piece(0.0, 1.0, x1, t - t1).1;
            }
            let (x_at_t2, w_at_t2) = piece(0.0, 1.0, x1, t2 - t1);
            piece(x_at_t2, w_at_t2, x2, t - t2).1
        };
        for tick in 1..=300 {
            for (k, &(_, target)) in [51, 52].iter().zip(&pieces) {
                if tick == *k {
                    let mut plant = sim.world.resource_mut::<PlantRes>();
                    let id = plant.0.channels().find("drive_Nm").unwrap();
                    plant.0.set_held(id, target);
                }
            }
            sim.tick();
            let p = &sim.world.resource::<PlantRes>().0;
            let (t, w) = (p.time(), p.speeds()[0]);
            assert!(
                (w - exact(t)).abs() < 1e-7,
                "{method}: at t = {t} s the speed is {w}, exact {}",
                exact(t)
            );
        }
    }
}

/// The closed loop with a lagged pressure channel and a noisy sensor moves the lag's target every
/// tick. Both methods, at their tolerances, must give the same shift. (A stale slope of the lag
/// state after a new target once cost the implicit method 2.5 ms of torque phase here.)
#[test]
fn lag_and_noise_closed_loop_agrees_across_methods() {
    use shiftlab::output::Summary;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/jeep_wj_45rfe_1_2_closed_loop_actuator_noise.ron");
    let text = std::fs::read_to_string(path).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("solver:"))
        .unwrap();
    let run = |solver: &str| {
        let text = text.replacen(line, solver, 1);
        let shiftlab::scene::Loaded {
            scene,
            resolved: built,
        } = shiftlab::App::new().load_str("noise.ron", &text).unwrap();
        let r = Simulation::new(built).without_trace().run();
        assert!(r.error.is_none(), "{:?}", r.error);
        Summary::from_run(&scene, &r)
    };
    let explicit =
        run("solver: (method: Explicit, duration_s: 6.0, tick_s: 0.001, rtol: 1e-9, atol: 1e-9),");
    let implicit =
        run("solver: (method: Implicit, duration_s: 6.0, tick_s: 0.001, rtol: 1e-6, atol: 1e-6),");
    for phase in ["torque_phase", "inertia_phase"] {
        let (a, b) = (&implicit.phases[phase], &explicit.phases[phase]);
        assert!(
            (a.duration_s - b.duration_s).abs() < 2e-5,
            "{phase}: {} s implicit vs {} s explicit",
            a.duration_s,
            b.duration_s
        );
        assert!(
            ((a.clutch_energy_J - b.clutch_energy_J) / b.clutch_energy_J).abs() < 1e-4,
            "{phase}: {} J vs {} J",
            a.clutch_energy_J,
            b.clutch_energy_J
        );
    }
}
