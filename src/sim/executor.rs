//! The executor of a tick's schedule: bevy's single-threaded order without its bookkeeping for
//! run conditions.
//!
//! bevy's `SingleThreadedExecutor` keeps bit sets of evaluated sets, completed and unapplied
//! systems, and folds every system's conditions on each run. A tick's schedule here has no
//! conditions (systems for parts a scene lacks are simply not added), so all of that is a fixed
//! cost of about 700 instructions per tick for nothing (callgrind, default scene). This executor
//! runs the systems in the schedule's topological order, then applies their deferred buffers, as
//! bevy's does with `apply_final_deferred`. [`Simulation`](super::Simulation) uses it only for
//! schedules without run conditions ([`has_run_conditions`]) and keeps bevy's otherwise.

use bevy_ecs::error::{BevyError, ErrorContext};
use bevy_ecs::schedule::{ApplyDeferred, FixedBitSet, Schedule, SystemExecutor, SystemSchedule};
use bevy_ecs::system::{RunSystemError, System};
use bevy_ecs::world::World;
use std::any::TypeId;

/// Runs every system of a schedule once per run, in order, on one thread.
#[derive(Debug, Default)]
pub struct SequentialExecutor {
    /// Whether deferred buffers (commands) are applied after the last system (bevy's default).
    apply_final_deferred: bool,
}

impl SequentialExecutor {
    /// An executor that applies deferred buffers after the last system, as bevy's does.
    pub fn new() -> Self {
        SequentialExecutor {
            apply_final_deferred: true,
        }
    }
}

/// Whether any system or system set of the schedule has a run condition (which
/// [`SequentialExecutor`] would not evaluate).
pub fn has_run_conditions(schedule: &Schedule) -> bool {
    let graph = schedule.graph();
    graph.systems.iter().any(|(_, _, c)| !c.is_empty())
        || graph.system_sets.iter().any(|(_, _, c)| !c.is_empty())
}

impl SystemExecutor for SequentialExecutor {
    fn init(&mut self, _schedule: &SystemSchedule) {}

    fn run(
        &mut self,
        schedule: &mut SystemSchedule,
        world: &mut World,
        _skip_systems: Option<&FixedBitSet>,
        error_handler: fn(BevyError, ErrorContext),
    ) {
        // SAFETY: only methods of the `System` trait are called on the systems; none is replaced.
        let systems = unsafe { schedule.systems_mut() };
        let sync_point = TypeId::of::<ApplyDeferred>();
        // Systems run since their buffers were last applied start at `pending`.
        let mut pending = 0;
        for index in 0..systems.len() {
            if systems[index].system_type() == sync_point {
                for s in &mut systems[pending..index] {
                    s.apply_deferred(world);
                }
                pending = index + 1;
                continue;
            }
            let system = &mut systems[index];
            if let Err(RunSystemError::Failed(err)) =
                system.run_without_applying_deferred((), world)
            {
                error_handler(
                    err,
                    ErrorContext::System {
                        name: system.name(),
                        last_run: system.get_last_run(),
                    },
                );
            }
        }
        if self.apply_final_deferred {
            for s in &mut systems[pending..] {
                s.apply_deferred(world);
            }
        }
    }

    fn set_apply_final_deferred(&mut self, value: bool) {
        self.apply_final_deferred = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_ecs::prelude::*;

    #[derive(Resource, Default)]
    struct Log(Vec<&'static str>);

    #[derive(Component)]
    struct Marker;

    fn first(mut log: ResMut<Log>, mut commands: Commands) {
        log.0.push("first");
        commands.spawn(Marker);
    }

    fn second(mut log: ResMut<Log>, markers: Query<&Marker>) {
        log.0.push(if markers.is_empty() {
            "second, no marker yet"
        } else {
            "second, marker seen"
        });
    }

    fn world() -> World {
        let mut world = World::new();
        world.init_resource::<Log>();
        world
    }

    #[test]
    fn runs_in_order_and_applies_commands_at_the_end() {
        let mut world = world();
        let mut schedule = Schedule::default();
        schedule.set_executor(SequentialExecutor::new());
        // No sync point between them: `second` must not see the marker of this run yet.
        schedule.set_build_settings(bevy_ecs::schedule::ScheduleBuildSettings {
            auto_insert_apply_deferred: false,
            ..Default::default()
        });
        schedule.add_systems((first, second).chain());
        schedule.run(&mut world);
        assert_eq!(
            world.resource::<Log>().0,
            ["first", "second, no marker yet"]
        );
        assert_eq!(world.query::<&Marker>().iter(&world).count(), 1);
        schedule.run(&mut world);
        assert_eq!(world.resource::<Log>().0[3], "second, marker seen");
        assert_eq!(world.query::<&Marker>().iter(&world).count(), 2);
    }

    #[test]
    fn a_sync_point_applies_the_commands_before_it() {
        let mut world = world();
        let mut schedule = Schedule::default();
        schedule.set_executor(SequentialExecutor::new());
        schedule.add_systems((first, ApplyDeferred, second).chain());
        schedule.run(&mut world);
        assert_eq!(world.resource::<Log>().0, ["first", "second, marker seen"]);
        assert_eq!(world.query::<&Marker>().iter(&world).count(), 1);
    }

    #[test]
    fn run_conditions_on_systems_and_sets_are_found() {
        #[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
        struct Stage;
        let mut plain = Schedule::default();
        plain.add_systems((first, second.in_set(Stage)).chain());
        assert!(!has_run_conditions(&plain));
        let mut on_system = Schedule::default();
        on_system.add_systems((first, second.run_if(|| false)).chain());
        assert!(has_run_conditions(&on_system));
        let mut on_set = Schedule::default();
        on_set.add_systems((first, second.in_set(Stage)).chain());
        on_set.configure_sets(Stage.run_if(|| false));
        assert!(has_run_conditions(&on_set));
    }
}
