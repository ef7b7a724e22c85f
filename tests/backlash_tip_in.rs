//! The tip-in clunk of scenes/jeep_wj_45rfe_tip_in_backlash.ron: after the tip-in at 5 s the
//! driveshaft's lash is crossed from its coast side to its drive side, with no output torque in
//! between, and the contact takes the torque up harder than the plain elastic shaft does.

use shiftlab::network::PlantEventKind;
use shiftlab::sim::{RunResult, Simulation};
use std::path::Path;

fn run(text: &str) -> RunResult {
    let loaded = shiftlab::App::new()
        .load_str("tip_in.ron", text)
        .expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    assert!(
        result.energy.relative_residual < 1e-6,
        "{:?}",
        result.energy
    );
    result
}

/// The largest jerk, m/s³, between 5.0 and 5.6 s.
fn peak_jerk(r: &RunResult) -> f64 {
    let t = r.trace.time();
    let jerk = r.trace.column("jerk_m_s3").unwrap();
    t.iter()
        .zip(jerk)
        .filter(|(t, _)| (5.0..=5.6).contains(*t))
        .map(|(_, j)| *j)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn a_tip_in_crosses_the_lash_with_no_torque_and_then_clunks() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_45rfe_tip_in_backlash.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let lash = run(&text);
    let after_tip_in: Vec<(&str, f64)> = lash
        .events
        .iter()
        .filter(|e| e.element == "driveshaft" && e.time_s > 5.0)
        .filter_map(|e| match e.kind {
            PlantEventKind::Force(w @ ("separation" | "contact_forward")) => Some((w, e.time_s)),
            _ => None,
        })
        .collect();
    let [("separation", open), ("contact_forward", closed)] = after_tip_in[..] else {
        panic!("{after_tip_in:?}");
    };
    assert!(closed - open > 5e-3, "{open} {closed}");
    // No torque while the lash is crossed (rows strictly inside), and the contact's sign after.
    let t = lash.trace.time();
    let torque = lash.trace.column("output_torque_Nm").unwrap();
    for (t, tq) in t.iter().zip(torque) {
        if *t > open + 1e-6 && *t < closed - 1e-6 {
            assert_eq!(*tq, 0.0, "{tq} N·m at {t} s");
        }
        if *t > closed && *t < closed + 0.1 {
            assert!(*tq >= 0.0, "{tq} N·m at {t} s");
        }
    }

    // The same scene with the plain shaft: a softer take-up.
    let shaft = text.replace(
        "ElastoBacklash(name: \"driveshaft\", a: \"reaction_carrier\", b: \"axle_input\", \
         stiffness_Nm_per_rad: 1600, damping_Nms_per_rad: 7.2,\n            lash_rad: 0.035)",
        "ElasticShaft(name: \"driveshaft\", a: \"reaction_carrier\", b: \"axle_input\", \
         stiffness_Nm_per_rad: 1600, damping_Nms_per_rad: 7.2)",
    );
    assert_ne!(shaft, text);
    let plain = run(&shaft);
    let (with_lash, without) = (peak_jerk(&lash), peak_jerk(&plain));
    eprintln!(
        "lash crossed {open:.4} to {closed:.4} s; peak jerk {with_lash:.1} m/s³ with the lash, \
         {without:.1} without"
    );
    assert!(with_lash > 1.2 * without, "{with_lash} {without}");
}
