//! Unit tests of the plant on small hand-built networks: its limits, and a law with drag.

use super::*;
use crate::network::Member;
use crate::plant::sources::TorqueSource;
use crate::plant::{
    Channel, ChannelId, ChannelSource, FrictionElement, FrictionLaw, NormalisedClutchLaw, Signal,
};
use std::any::Any;

/// `n` flywheels of 1 kg·m² at `speed`, each braked to the housing by a friction element with
/// law `law`, and one held channel at `engagement`.
fn braked_flywheels(n: usize, speed: f64, law: &dyn FrictionLaw, engagement: f64) -> Plant {
    let mut net = Network::default();
    for i in 0..n {
        net.members.push(Member {
            name: format!("m{i}"),
            inertia: 1.0,
            translating: false,
        });
        net.frictions.push(FrictionElement {
            name: format!("brake{i}"),
            a: i,
            b: None,
            law: law.clone_box(),
        });
    }
    let mut channels = Channels::default();
    channels.add(Channel {
        name: "engagement".into(),
        source: ChannelSource::Held(engagement),
        limits: (f64::NEG_INFINITY, f64::INFINITY),
        dynamics: None,
    });
    Plant::new(net, channels, &vec![speed; n], SolverOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn dry_clutch() -> NormalisedClutchLaw {
    NormalisedClutchLaw {
        mu: 0.5,
        peak: 1.1,
        geometry_m: 0.1,
        normal_force_max_n: 100.0,
        engagement: ChannelId(0),
    }
}

#[test]
fn a_network_of_more_than_64_friction_elements_is_refused_with_the_names_beyond() {
    let mut net = Network::default();
    net.members.push(Member {
        name: "m".into(),
        inertia: 1.0,
        translating: false,
    });
    for i in 0..66 {
        net.frictions.push(FrictionElement {
            name: format!("f{i}"),
            a: 0,
            b: None,
            law: Box::new(dry_clutch()),
        });
    }
    let e = Plant::new(net, Channels::default(), &[0.0], SolverOptions::default()).unwrap_err();
    let PlantError::TooManyFrictionElements(too_many) = &e else {
        panic!("{e}");
    };
    assert_eq!(too_many.count, 66);
    assert_eq!(too_many.beyond, ["f64", "f65"]);
    assert!(e.to_string().contains("beyond the 64th: f64, f65"), "{e}");
}

#[test]
fn more_mode_candidates_than_the_search_tries_are_an_error_naming_the_elements() {
    // Ten engaged brakes at rest: each may lock or slip either way, 3¹⁰ candidates.
    let mut net = Network::default();
    for i in 0..10 {
        net.members.push(Member {
            name: format!("m{i}"),
            inertia: 1.0,
            translating: false,
        });
        net.frictions.push(FrictionElement {
            name: format!("brake{i}"),
            a: i,
            b: None,
            law: Box::new(dry_clutch()),
        });
    }
    let mut channels = Channels::default();
    channels.add(Channel {
        name: "engagement".into(),
        source: ChannelSource::Held(1.0),
        limits: (f64::NEG_INFINITY, f64::INFINITY),
        dynamics: None,
    });
    let e = Plant::new(net, channels, &[0.0; 10], SolverOptions::default()).unwrap_err();
    let PlantError::TooManyModeCombinations {
        elements,
        combinations,
        ..
    } = &e
    else {
        panic!("{e}");
    };
    assert_eq!(elements.len(), 10);
    assert_eq!(elements[0], "brake0");
    assert_eq!(*combinations, Some(59049));
    let shown = e.to_string();
    assert!(
        shown.contains("brake0, brake1") && shown.contains("16384"),
        "{shown}"
    );
    // Eight of them are searched, and all lock.
    let plant = braked_flywheels(8, 0.0, &dry_clutch(), 1.0);
    assert!(plant.modes().iter().all(|m| *m == FrictionMode::Locked));
}

/// An open element with viscous drag `c·slip` and no engagement.
#[derive(Debug, Clone)]
struct Drag {
    c: f64,
}

impl FrictionLaw for Drag {
    fn engagement(&self, _: &[f64]) -> f64 {
        -1.0
    }
    fn kinetic_torque(&self, _: Direction, _: f64, _: &[f64]) -> f64 {
        0.0
    }
    fn static_capacity(&self, _: Direction, _: &[f64]) -> f64 {
        0.0
    }
    fn free_torque(&self, slip: f64, _: &[f64]) -> f64 {
        self.c * slip
    }
    fn has_free_torque(&self) -> bool {
        true
    }
    fn channel(&self) -> Option<ChannelId> {
        None
    }
    fn command_for_torque(&self, _: Direction, _: f64, _: Option<f64>) -> Option<f64> {
        None
    }
    fn clone_box(&self) -> Box<dyn FrictionLaw> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

#[test]
fn an_open_element_with_drag_slows_its_member_and_the_energy_balance_closes() {
    // ω(t) = ω0·e^(−c·t/I) with I = 1 kg·m².
    let mut plant = braked_flywheels(1, 100.0, &Drag { c: 0.5 }, 0.0);
    assert_eq!(plant.modes(), [FrictionMode::Free]);
    for tick in 1..=1000 {
        plant.begin_tick().unwrap();
        plant.step_to(tick as f64 * 1e-3).unwrap();
    }
    let expected = 100.0 * (-0.5_f64).exp();
    assert!(
        (plant.speeds()[0] - expected).abs() < 1e-5,
        "{}",
        plant.speeds()[0]
    );
    // The typed readouts agree with the slices in id order.
    let (m, f) = (MemberId::new(0), FrictionId::new(0));
    assert_eq!(plant.network().member_id("m0"), Some(m));
    assert_eq!(plant.network().friction_id("brake0"), Some(f));
    assert_eq!(plant.network()[f].name, "brake0");
    assert_eq!(plant.speed(m), plant.speeds()[0]);
    assert_eq!(plant.slip(f), plant.speed(m));
    assert_eq!(plant.mode(f), FrictionMode::Free);
    let probe = plant.probe();
    let torque = probe.friction_torque(f);
    assert!(
        (torque - 0.5 * probe.plant_speeds()[0]).abs() < 1e-12,
        "{torque}"
    );
    assert!((probe.acceleration(m) + torque).abs() < 1e-9);
    let balance = plant.energy_balance();
    let lost = balance.losses_j.iter().find(|l| l.0 == "brake0").unwrap().1;
    assert!(
        (lost - 0.5 * (100.0f64.powi(2) - expected * expected)).abs() < 1e-3,
        "{lost}"
    );
    assert!(balance.relative_residual < 1e-6, "{balance:?}");
}

/// A flywheel of 1 kg·m² turning at 1e-7 rad/s (zero slip to the mode search) in a brake of
/// capacity C, pushed by C + 5e-9 N·m, with a drag of 0.1 N·m·s/rad·ω to the housing. At that
/// speed the drag takes 1e-8 N·m of the push, so the search may lock the brake: its margin is
/// 6e-9 N·m. Locked, the flywheel stands still, the drag is gone and the brake would carry 5e-9
/// N·m beyond C, its guard at −4e-9 N·m from the start, which no crossing follows. The brake
/// slips at once instead (with the rest of the push, 0.5 N·m, accelerating the flywheel).
#[test]
fn a_lock_whose_guard_starts_below_zero_after_the_projection_is_resolved_again_at_once() {
    let brake = dry_clutch();
    let capacity = brake.static_capacity(Direction::Forward, &[1.0]);
    let mut net = Network::default();
    net.members.push(Member {
        name: "m0".into(),
        inertia: 1.0,
        translating: false,
    });
    for (name, law) in [
        ("brake", brake.clone_box()),
        ("drag", Drag { c: 0.1 }.clone_box()),
    ] {
        net.frictions.push(FrictionElement {
            name: name.into(),
            a: 0,
            b: None,
            law,
        });
    }
    net.forces.push(Box::new(TorqueSource {
        name: "push".into(),
        member: 0,
        reaction: None,
        torque: ChannelId(1),
    }));
    let mut channels = Channels::default();
    for (name, value) in [("engagement", 1.0), ("push_Nm", capacity + 5e-9)] {
        channels.add(Channel {
            name: name.into(),
            source: ChannelSource::Held(value),
            limits: (f64::NEG_INFINITY, f64::INFINITY),
            dynamics: None,
        });
    }
    let mut plant = Plant::new(net, channels, &[1e-7], SolverOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    use FrictionMode::{Free, Slipping};
    assert_eq!(plant.modes(), [Slipping(Direction::Forward), Free]);
    for tick in 1..=10 {
        plant.begin_tick().unwrap();
        plant.step_to(tick as f64 * 1e-3).unwrap();
    }
    // ω̇ = 0.5 − 0.1·ω N·m / 1 kg·m², ω ≈ 0.5·t.
    let speed = plant.speeds()[0];
    assert!((speed - 0.005).abs() < 1e-5, "{speed}");
    assert_eq!(plant.modes(), [Slipping(Direction::Forward), Free]);
}

/// A flywheel of 0.2 kg·m² driven by 50·sin(2π·3·t) N·m, joined through an elastic backlash (c =
/// 2000 N·m/rad, d = 5 N·m·s/rad, 0.2 rad of lash) to a flywheel of 1 kg·m² that a clutch brakes
/// to the housing with 30 N·m while slipping (and up to 33 N·m locked). The backlash closes
/// and opens on both sides as the drive reverses, the brake locks and lets go in between: the
/// contact events are located and reported, and the energy balance closes with the backlash's
/// spring energy counted as stored and its losses as losses.
#[test]
fn the_energy_balance_closes_through_a_backlash_that_closes_and_opens() {
    use crate::plant::backlash::ElastoBacklash;
    let mut net = Network::default();
    for (name, inertia) in [("drive", 0.2), ("load", 1.0)] {
        net.members.push(Member {
            name: name.into(),
            inertia,
            translating: false,
        });
    }
    net.forces.push(Box::new(TorqueSource {
        name: "push".into(),
        member: 0,
        reaction: None,
        torque: ChannelId(1),
    }));
    net.forces.push(Box::new(ElastoBacklash::new(
        "lash",
        (0, 1, 1.0),
        2000.0,
        5.0,
        0.2,
        0.0,
    )));
    net.frictions.push(FrictionElement {
        name: "brake".into(),
        a: 1,
        b: None,
        law: NormalisedClutchLaw {
            mu: 0.5,
            peak: 1.1,
            geometry_m: 1.0,
            normal_force_max_n: 60.0,
            engagement: ChannelId(0),
        }
        .clone_box(),
    });
    let mut channels = Channels::default();
    channels.add(Channel {
        name: "engagement".into(),
        source: ChannelSource::Held(1.0),
        limits: (f64::NEG_INFINITY, f64::INFINITY),
        dynamics: None,
    });
    channels.add(Channel {
        name: "push_Nm".into(),
        source: ChannelSource::Signal {
            signal: Signal::Sine {
                amplitude: 50.0,
                frequency_hz: 3.0,
                phase_rad: 0.0,
                offset: 0.0,
            },
            started_s: 0.0,
        },
        limits: (f64::NEG_INFINITY, f64::INFINITY),
        dynamics: None,
    });
    let opts = SolverOptions {
        tolerance: crate::integrate::Tolerance {
            rtol: 1e-9,
            atol: 1e-9,
        },
        ..SolverOptions::default()
    };
    let mut plant = Plant::new(net, channels, &[0.0, 0.0], opts).unwrap_or_else(|e| panic!("{e}"));
    let mut events = Vec::new();
    for tick in 1..=1000 {
        events.extend(plant.begin_tick().unwrap());
        events.extend(plant.step_to(tick as f64 * 1e-3).unwrap());
    }
    let count = |word: &'static str| {
        events
            .iter()
            .filter(|e| e.kind == PlantEventKind::Force(word))
            .count()
    };
    let lash = EventElement::Force(crate::network::ForceId::new(1));
    assert!(count("contact_forward") >= 2, "{events:?}");
    assert!(count("contact_backward") >= 2, "{events:?}");
    assert!(count("separation") >= 4, "{events:?}");
    assert!(
        events
            .iter()
            .filter(|e| matches!(e.kind, PlantEventKind::Force(_)))
            .all(|e| e.element == lash)
    );
    assert!(
        events
            .iter()
            .any(|e| e.kind == PlantEventKind::Lock && e.element.friction().is_some()),
        "{events:?}"
    );
    let balance = plant.energy_balance();
    let lost = |name: &str| balance.losses_j.iter().find(|l| l.0 == name).unwrap().1;
    assert!(lost("lash") > 0.0 && lost("brake") > 0.0, "{balance:?}");
    assert!(balance.source_work_j > 1.0, "{balance:?}");
    assert!(balance.relative_residual < 1e-7, "{balance:?}");
    eprintln!(
        "{} events; residual {:.3e} J of {:.3e} J brought in (relative {:.2e})",
        events.len(),
        balance.residual_j,
        balance.source_work_j,
        balance.relative_residual
    );
}
