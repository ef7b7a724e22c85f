//! The tick's messages reach every reader once, whether it runs before or after the writer in
//! the tick: the network's events (written by the plant step) and the shift commands (written by
//! the shift schedule), on the default scene. Each writer turns over its buffer itself.

use bevy_ecs::prelude::*;
use shiftlab::shift::ShiftCommand;
use shiftlab::sim::resources::NetworkEvent;
use shiftlab::sim::{Simulation, TickSet};

/// Times of the network events and count of the shift commands one reader saw.
#[derive(Default)]
struct Read {
    events: Vec<f64>,
    commands: usize,
}

/// What the early reader (controllers' stage, `Seen.0`) and the late one (after the recorders,
/// `Seen.1`) saw.
#[derive(Resource, Default)]
struct Seen(Read, Read);

/// A reader of both message types; `LATE` says which record it fills.
fn reader<const LATE: bool>(
    mut events: MessageReader<NetworkEvent>,
    mut commands: MessageReader<ShiftCommand>,
    mut seen: ResMut<Seen>,
) {
    let read = if LATE { &mut seen.1 } else { &mut seen.0 };
    read.events.extend(events.read().map(|e| e.0.time_s));
    read.commands += commands.read().count();
}

#[test]
fn readers_before_and_after_the_writer_see_each_message_once() {
    let loaded = shiftlab::App::new()
        .load_file(std::path::Path::new("scenes/jeep_wj_45rfe_1_2.ron"))
        .expect("default scene loads");
    let mut sim = Simulation::new(loaded.resolved);
    sim.world.init_resource::<Seen>();
    sim.schedule.add_systems((
        reader::<false>.in_set(TickSet::Control),
        reader::<true>.after(TickSet::Record),
    ));
    let clock = *sim.world.resource::<shiftlab::sim::Clock>();
    let total = clock.total_ticks();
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
    assert_eq!(seen.1.events, logged);
    // The early reader sees the last tick's events in the next tick; none after the last tick.
    let last_tick_start = (total - 1) as f64 * clock.tick_s;
    let expected_early: Vec<f64> = logged
        .iter()
        .copied()
        .filter(|&t| t <= last_tick_start)
        .collect();
    assert_eq!(seen.0.events, expected_early);
    assert_eq!(seen.0.commands, 1);
    assert_eq!(seen.1.commands, 1);
}
