//! Checks of a transmission's application chart, shared by the core's `tests/gear_ratios.rs` and
//! the plugin crates whose scenes have a gear train (`plugins/band_brake/tests/gear_ratios.rs`
//! includes this file by path). Each takes the [`App`] that knows the scene's part kinds and the
//! scene's path.

use shiftlab::App;
use shiftlab::network::kinematics::{KinematicsError, gear_ratio};
use shiftlab::sim::RunResult;
use std::path::Path;

fn load(app: &App, path: &Path) -> (shiftlab::scene::Scene, shiftlab::scene::Resolved) {
    let loaded = app.load_file(path).unwrap_or_else(|e| panic!("{e}"));
    (loaded.scene, loaded.resolved)
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    )
}

/// Checks every gear of `chart` (gear, applied elements, ratio exact from tooth counts, ratio as
/// printed by the source to its two decimals) against the scene at `path`: the scene's gear list
/// is the chart, locking the chart's elements in the network gives the exact ratio (turbine speed
/// / output speed) to 1e-9, and each element is needed (without it the gearbox is in neutral),
/// except those the chart keeps applied while they carry nothing (`idle`: without them the ratio
/// stays).
pub fn check_chart(
    app: &App,
    path: &Path,
    chart: &[(&str, &[&str], f64, f64)],
    idle: &[(&str, &str)],
) {
    let file = file_name(path);
    let (scene, built) = load(app, path);
    let net = built.plant.network();
    let tx = scene.transmission.as_ref().expect("a transmission");
    let input = net.member("turbine").expect("turbine");
    let output = net.member(&tx.output).expect("output member");
    assert_eq!(
        tx.gears.len(),
        chart.len(),
        "{file}: the scene's gears are the chart's"
    );
    for &(gear, applied, published, rounded) in chart {
        // The scene's gear is the chart's.
        let g = tx
            .gears
            .iter()
            .find(|g| g.name == gear)
            .unwrap_or_else(|| panic!("{file}: no gear {gear}"));
        let mut scene_set: Vec<&str> = g.applied.iter().map(String::as_str).collect();
        let mut chart_set = applied.to_vec();
        scene_set.sort();
        chart_set.sort();
        assert_eq!(scene_set, chart_set, "{file}: applied elements of {gear}");
        // The network's ratio with the chart's elements locked.
        let locked: Vec<usize> = applied
            .iter()
            .map(|a| net.friction(a).unwrap_or_else(|| panic!("no element {a}")))
            .collect();
        let r = gear_ratio(net, &locked, input, output)
            .unwrap_or_else(|e| panic!("{file} {gear}: {e}"));
        assert!(
            (r - published).abs() <= 1e-9 * published.abs(),
            "{file} {gear}: network ratio {r:.12} vs published {published:.12}"
        );
        assert!(
            (published - rounded).abs() <= 0.005,
            "{file} {gear}: tooth-count ratio {published} vs printed {rounded}"
        );
        for (skip, name) in applied.iter().enumerate() {
            let fewer: Vec<usize> = locked
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != skip)
                .map(|(_, &e)| e)
                .collect();
            let without = gear_ratio(net, &fewer, input, output);
            if idle.contains(&(gear, *name)) {
                let r2 = without.expect("an idle element is not needed");
                assert!((r2 - published).abs() <= 1e-9 * published.abs());
            } else {
                assert_eq!(
                    without,
                    Err(KinematicsError::NotOneDof),
                    "{file} {gear}: still a gear without {name}"
                );
            }
        }
        println!("{file} {gear:>13}: ratio {r:+.12} (published {rounded:+.2})");
    }
}

/// Runs the launch of the scene at `path` and, in every gear it settles in, checks the plant
/// itself: the locked elements contain the chart's (any extra one is redundant, it leaves the
/// ratio unchanged), and the measured turbine / output speed ratio is the published one
/// (`ratios`). The run must end without error and with its energy balance closed to 1e-4
/// (relative). Returns the gears visited, in order, and the run.
pub fn launch_visits_gears_with_chart_locks(
    app: &App,
    path: &Path,
    ratios: &[(&str, f64)],
) -> (Vec<String>, RunResult) {
    use shiftlab::network::FrictionMode;
    use shiftlab::shift::{Phase, ShiftState};
    use shiftlab::sim::Simulation;
    use shiftlab::sim::resources::PlantRes;
    let file = file_name(path);
    let (scene, built) = load(app, path);
    let tx = scene.transmission.clone().expect("a transmission");
    let mut sim = Simulation::new(built);
    let total = (scene.solver.duration_s / scene.solver.tick_s).round() as usize;
    let mut visited: Vec<String> = Vec::new();
    let mut checked = 0;
    for _ in 0..total {
        sim.tick();
        let state = sim.world.resource::<ShiftState>();
        let Phase::Gear(gear) = state.phase.clone() else {
            continue;
        };
        let settled = sim.world.resource::<PlantRes>().0.time() - state.phase_start_s > 0.3;
        let plant = &sim.world.resource::<PlantRes>().0;
        let net = plant.network();
        let (input, output) = (
            net.member("turbine").unwrap(),
            net.member(&tx.output).unwrap(),
        );
        let w = plant.speeds();
        if !settled || w[output] < 20.0 {
            continue;
        }
        let chart = &tx.gears.iter().find(|g| g.name == gear).unwrap().applied;
        let locked: Vec<usize> = plant
            .modes()
            .iter()
            .enumerate()
            .filter(|(_, m)| **m == FrictionMode::Locked)
            .map(|(i, _)| i)
            .collect();
        for a in chart {
            let i = net.friction(a).unwrap();
            assert!(
                locked.contains(&i),
                "{file} {gear}: chart element {a} not locked"
            );
        }
        let published = ratios.iter().find(|r| r.0 == gear).unwrap().1;
        let r = gear_ratio(net, &locked, input, output).expect("the plant is in a gear");
        assert!(
            (r - published).abs() < 1e-9,
            "{file} {gear}: locked set ratio {r}"
        );
        let measured = w[input] / w[output];
        assert!(
            (measured - published).abs() < 1e-9 * published,
            "{file} {gear}: measured speed ratio {measured} vs {published}"
        );
        checked += 1;
        if !visited.contains(&gear) {
            visited.push(gear);
        }
    }
    assert!(checked > 0);
    let result = sim.finish();
    assert!(result.error.is_none(), "{file}: {:?}", result.error);
    let rel = result.energy.relative_residual;
    assert!(rel.abs() < 1e-4, "{file}: energy residual {rel}");
    (visited, result)
}
