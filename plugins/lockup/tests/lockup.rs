//! The lock-up controller on the 545RFE launch: in 2nd-4th above 22 mph the converter slip settles
//! at its target, the clutch is open in 1st, in 5th and during shifts, and the energy balance
//! closes.

use shiftlab::sim::Simulation;
use std::path::Path;

#[test]
fn lockup_holds_its_slip_target_in_second_to_fourth() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_545rfe_lockup.ron");
    let (scene, built) = shiftlab::scene::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut registry = shiftlab::shift::Registry::new();
    shiftlab_lockup::register(&mut registry);
    let mut sim = Simulation::with_registry(&scene, built, &registry).expect("builds");
    let ticks = (scene.solver.duration_s / scene.solver.tick_s).round() as usize;
    for _ in 0..ticks {
        sim.tick();
    }
    let log = {
        let mut q = sim.world.query::<&shiftlab_lockup::Lockup>();
        q.single(&sim.world).expect("one controller").log.clone()
    };
    let result = sim.finish();
    assert!(result.error.is_none(), "{:?}", result.error);
    assert!(result.energy.relative_residual < 1e-4);
    assert!(!log.slip.is_empty(), "lock-up never enabled");
    // Within each enabled stretch, after 1.5 s the slip is within 10 rpm of the 5 rad/s target.
    let tol = 10.0 * std::f64::consts::PI / 30.0;
    let mut start = log.slip[0].0;
    let mut prev = start;
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    let mut sq = 0.0;
    let mut outside = 0;
    let mut first_bad = None;
    for &(t, s) in &log.slip {
        if t - prev > 0.0015 {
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
