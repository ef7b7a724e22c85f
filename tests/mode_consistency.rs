//! Properties of whole runs over random shifts (throttle, apply-pressure profile, vehicle mass):
//! lock and unlock events are consistent (no element locks twice without unlocking between, only
//! a locked element breaks loose), a locked element's slip stays at zero until it unlocks, no
//! projection at a mode change creates energy, and the energy balance closes.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use shiftlab::network::PlantEventKind as K;

use shiftlab::sim::Simulation;
use std::collections::HashMap;

const JEEP: &str = include_str!("../scenes/jeep_wj_45rfe_1_2.ron");

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x10c4),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(16))]

    #[test]
    fn locks_and_unlocks_are_consistent_and_create_no_energy(
        throttle in 0.2f64..1.0,
        p0 in 300_000f64..1_100_000.0,
        tau in 0.05f64..0.6,
        mass in 1500f64..2600.0,
    ) {
        let text = JEEP
            .replacen("signal: Constant(0.75)", &format!("signal: Constant({throttle})"), 1)
            .replacen(
                "Rise(delay_s: 0.1, p0: 650000, tau_s: 0.3)",
                &format!("Rise(delay_s: 0.1, p0: {p0}, tau_s: {tau})"),
                1,
            )
            .replacen("mass_kg: 1950", &format!("mass_kg: {mass}"), 1)
            .replacen("duration_s: 6.0", "duration_s: 4.0", 1);
        let shiftlab::scene::Loaded { resolved: built, .. } = shiftlab::App::new().load_str("random.ron", &text).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let r = Simulation::new(built).run();
        prop_assert!(r.error.is_none(), "{:?}", r.error);

        // Lock/unlock bookkeeping per element.
        let mut locked: HashMap<&str, bool> = HashMap::new();
        for e in &r.events {
            let was = locked.get(e.element.as_str()).copied();
            match e.kind {
                K::Lock => {
                    prop_assert!(was != Some(true), "{} locked twice by {} s", e.element, e.time_s);
                    locked.insert(&e.element, true);
                }
                K::BreakLoose => {
                    prop_assert!(was != Some(false), "{} broke loose while not locked at {} s", e.element, e.time_s);
                    locked.insert(&e.element, false);
                }
                K::Overrun | K::Release | K::SlipReversal => {
                    locked.insert(&e.element, false);
                }
                // Engagement, and force elements' events (none in this scene), lock nothing.
                K::Engage | K::Force(_) => {}
            }
        }

        // While the on-coming clutch is locked (from its lock to its next event), its slip is
        // zero in every recorded sample.
        let t = r.trace.time();
        let slip = r.trace.column("clutch2_slip_rad_s").unwrap();
        let mine: Vec<_> = r.events.iter().filter(|e| e.element == "clutch2").collect();
        for (k, e) in mine.iter().enumerate() {
            if e.kind != K::Lock {
                continue;
            }
            let until = mine.get(k + 1).map_or(f64::INFINITY, |n| n.time_s);
            for i in 0..t.len() {
                if t[i] > e.time_s + 1e-9 && t[i] < until {
                    prop_assert!(slip[i].abs() < 1e-6, "slip {} rad/s at {} s while locked", slip[i], t[i]);
                }
            }
        }

        // Mode changes project speeds onto the new constraints: that may dissipate, never create.
        let projection = r
            .energy
            .losses_j
            .iter()
            .filter(|(name, _)| name.contains("projection"))
            .map(|(_, j)| *j)
            .sum::<f64>();
        prop_assert!(projection >= -1e-9, "projection created {projection} J");
        prop_assert!(r.energy.relative_residual.abs() < 1e-6, "{:?}", r.energy);
    }
}
