//! The tick's messages reach every reader once, whether it runs before or after the writer in
//! the tick: the network's events (written by the plant step) and the shift commands (written by
//! the shift schedule), on the default scene. Each writer turns over its buffer itself.

use bevy_ecs::prelude::*;
use shiftlab::shift::ShiftCommand;
use shiftlab::sim::resources::NetworkEvent;
use shiftlab::sim::{Simulation, TickSet};

/// Messages read by the early reader (controllers' stage) and the late one (recorders' stage).
#[derive(Resource, Default)]
struct Seen {
    events_early: Vec<f64>,
    events_late: Vec<f64>,
    commands_early: usize,
    commands_late: usize,
}

fn read_early(
    mut events: MessageReader<NetworkEvent>,
    mut commands: MessageReader<ShiftCommand>,
    mut seen: ResMut<Seen>,
) {
    for e in events.read() {
        seen.events_early.push(e.0.time_s);
    }
    seen.commands_early += commands.read().count();
}

fn read_late(
    mut events: MessageReader<NetworkEvent>,
    mut commands: MessageReader<ShiftCommand>,
    mut seen: ResMut<Seen>,
) {
    for e in events.read() {
        seen.events_late.push(e.0.time_s);
    }
    seen.commands_late += commands.read().count();
}

#[test]
fn readers_before_and_after_the_writer_see_each_message_once() {
    let mut sim = Simulation::from_file(std::path::Path::new("scenes/jeep_wj_45rfe_1_2.ron"))
        .expect("default scene builds");
    sim.world.init_resource::<Seen>();
    sim.schedule.add_systems((
        read_early.in_set(TickSet::Control),
        read_late.after(TickSet::Record),
    ));
    let total = sim.world.resource::<shiftlab::sim::Clock>().total_ticks();
    for _ in 0..total {
        sim.tick();
    }
    // Turned over every tick: nothing from the shift (seconds ago) is still buffered.
    assert!(sim.world.resource::<Messages<NetworkEvent>>().is_empty());
    assert!(sim.world.resource::<Messages<ShiftCommand>>().is_empty());
    let seen = sim.world.remove_resource::<Seen>().expect("seen");
    let result = sim.finish();
    let logged: Vec<f64> = result.events.iter().map(|e| e.time_s).collect();
    // The 1-2 upshift: clutch 2 locks after the sprag overruns, at least.
    assert!(logged.len() >= 2, "events: {logged:?}");
    assert_eq!(seen.events_late, logged);
    // The early reader sees the last tick's events in the next tick; none after the last tick.
    let last_tick_start = (total - 1) as f64 * 1e-3;
    let expected_early: Vec<f64> = logged
        .iter()
        .copied()
        .filter(|&t| t <= last_tick_start)
        .collect();
    assert_eq!(seen.events_early, expected_early);
    assert_eq!(seen.commands_early, 1);
    assert_eq!(seen.commands_late, 1);
}
