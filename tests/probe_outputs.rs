//! `Probe::output` gives each output exactly as `Probe::outputs` writes it.

use shiftlab::sim::Simulation;
use shiftlab::sim::resources::PlantRes;

#[test]
fn single_outputs_match_the_full_list() {
    let source = include_str!("../scenes/jeep_wj_45rfe_1_2_closed_loop.ron");
    let shiftlab::scene::Loaded {
        resolved: built, ..
    } = shiftlab::App::new()
        .load_str("closed_loop.ron", source)
        .expect("scene loads");
    let mut sim = Simulation::new(built);
    // Into the shift, where the clutch slips and the controller runs.
    for tick in 0..2700 {
        sim.tick();
        if tick % 300 != 299 {
            continue;
        }
        let mut plant = sim.world.resource_mut::<PlantRes>();
        let probe = plant.0.probe();
        let mut all = Vec::new();
        probe.outputs(&mut all);
        let mut scratch = Vec::new();
        for (k, v) in all.iter().enumerate() {
            assert_eq!(
                probe.output(k, &mut scratch).to_bits(),
                v.to_bits(),
                "output {k}"
            );
        }
    }
}

/// The outputs the evaluation at a tick's state writes on the way (shared work of a part's torque
/// and its outputs) are bit for bit what observing each part anew gives, at every tick of the
/// default scene (launch, shift, second gear) and of the closed loop.
#[test]
fn outputs_shared_with_the_evaluation_equal_fresh_observations() {
    for source in [
        include_str!("../scenes/jeep_wj_45rfe_1_2.ron"),
        include_str!("../scenes/jeep_wj_45rfe_1_2_closed_loop.ron"),
    ] {
        let shiftlab::scene::Loaded {
            scene,
            resolved: built,
        } = shiftlab::App::new()
            .load_str("scene.ron", source)
            .expect("scene loads");
        let mut sim = Simulation::new(built);
        for _ in 0..4000 {
            sim.tick();
            let mut plant = sim.world.resource_mut::<PlantRes>();
            let probe = plant.0.probe();
            let (mut shared, mut fresh) = (Vec::new(), Vec::new());
            probe.outputs(&mut shared);
            probe.observed_outputs(&mut fresh);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&shared), bits(&fresh), "{}", scene.name);
        }
    }
}
