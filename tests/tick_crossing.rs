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
        let (scene, built) = shiftlab::scene::load_str("flywheel.ron", &text).unwrap();
        let mut sim = Simulation::new(&scene, built).unwrap();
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
                let id = plant.0.channels.find("drive_Nm").unwrap();
                plant.0.channels.set_held(id, -6.0);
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
        // Setting the same value again is no change: stepping goes on across ticks.
        let steps_before = sim.world.resource::<PlantRes>().0.stats().steps;
        let result = sim.run();
        assert!(result.error.is_none(), "{:?}", result.error);
        assert!(result.stats.steps >= steps_before);
    }
}

#[test]
fn holding_the_same_value_again_keeps_the_step() {
    let text = flywheel("Explicit");
    let (scene, built) = shiftlab::scene::load_str("flywheel.ron", &text).unwrap();
    let mut sim = Simulation::new(&scene, built).unwrap();
    for _ in 0..200 {
        let mut plant = sim.world.resource_mut::<PlantRes>();
        let id = plant.0.channels.find("drive_Nm").unwrap();
        plant.0.channels.set_held(id, 4.0);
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
