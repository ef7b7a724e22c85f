//! A brake (a friction element to the housing) stops a driven inertia and then holds it: the stop
//! time follows from constant torques, and the locked brake carries the drive torque.

use shiftlab::sim::Simulation;

const SCENE: &str = r#"Scene(
    name: "brake",
    solver: (duration_s: 2.0, tick_s: 0.001, rtol: 1e-9, atol: 1e-9),
    members: [(name: "J1", inertia_kgm2: 1.0, speed_rad_s: 10.0)],
    channels: [
        (name: "drive_torque_Nm", signal: Constant(2.0)),
        (name: "brake_force", signal: Step(time_s: 0.1, after: 1.0)),
    ],
    parts: [
        TorqueSource(name: "drive", member: "J1", torque: "drive_torque_Nm"),
        Clutch(name: "brake", a: "J1", engagement: "brake_force", mu: 0.5, peak: 1.1, geometry_m: 1.0, normal_force_max_N: 20.0),
    ],
)"#;

#[test]
fn brake_stops_then_holds() {
    let shiftlab::scene::Loaded {
        resolved: built, ..
    } = shiftlab::App::new().load_str("brake.ron", SCENE).unwrap();
    let result = Simulation::new(built).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    // 2 N·m for 0.1 s gives 10.2 rad/s; then 2 − 10 = −8 N·m on 1 kg·m² stops it 1.275 s later.
    let lock = result
        .events
        .iter()
        .find(|e| e.element == "brake" && format!("{:?}", e.kind) == "Lock")
        .expect("the brake locks");
    assert!(
        (lock.time_s - 1.375).abs() < 1e-6,
        "locked at {}",
        lock.time_s
    );
    let w = result.trace.column("J1_speed_rad_s").unwrap();
    assert!(
        w.last().unwrap().abs() < 1e-9,
        "still turning at the end: {}",
        w.last().unwrap()
    );
    let torque = result.trace.column("brake_torque_Nm").unwrap();
    // Held: the brake carries the 2 N·m drive (from J1 to the housing).
    assert!(
        (torque.last().unwrap() - 2.0).abs() < 1e-9,
        "brake torque {}",
        torque.last().unwrap()
    );
    assert!(result.energy.relative_residual < 1e-9);
}
