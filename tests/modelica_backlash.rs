//! The Modelica Backlash example against the Modelica Association's reference result: an inertia
//! on a spring-damper and one on an ElastoBacklash (45° of lash), both let go from 90°. The
//! backlash's inertia swings through the band at constant speed, meets the far edge, and comes
//! back, 21 times in the second. Tolerances: speeds within 1e-4 of the largest |w| on the
//! reference's output grid, and every contact and separation within 1e-5 s of where the
//! reference's phi_rel crosses ±b/2.

mod support {
    pub mod reference_csv;
}

use shiftlab::network::PlantEventKind;
use shiftlab::sim::{RunResult, Simulation};
use std::path::Path;
use support::reference_csv::{ReferenceCsv, at_event};

/// Total backlash b of the example, rad (45°).
const LASH_RAD: f64 = std::f64::consts::FRAC_PI_4;

fn run() -> RunResult {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/modelica_backlash.ron");
    let loaded = shiftlab::App::new().load_file(&path).expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    result
}

/// The reference's contact changes in time order, as ("contact_forward" | "contact_backward" |
/// "separation", time): where phi_rel crosses b/2 or −b/2, interpolated linearly between the two
/// rows around the crossing. The CSV has rows at the reference's events (at phi_rel = ±b/2 to
/// 1e-15 rad), so the interpolation lands on an event row to within ~1e-15 s.
fn reference_contacts(time: &[f64], phi: &[f64]) -> Vec<(&'static str, f64)> {
    let h = 0.5 * LASH_RAD;
    let mut out = Vec::new();
    for k in 1..time.len() {
        for edge in [h, -h] {
            let (a, b) = (phi[k - 1] - edge, phi[k] - edge);
            if a * b >= 0.0 {
                continue;
            }
            let t = time[k - 1] + (time[k] - time[k - 1]) * a / (a - b);
            let entering = phi[k].abs() > h;
            let word = match (entering, edge > 0.0) {
                (false, _) => "separation",
                (true, true) => "contact_forward",
                (true, false) => "contact_backward",
            };
            out.push((word, t));
        }
    }
    out
}

#[test]
fn an_elastic_backlash_follows_the_reference() {
    let csv = ReferenceCsv::parse(include_str!("data/Backlash.csv"));
    let time = csv.column("time");
    let phi = csv.column("elastoBacklash.phi_rel");
    let reference = [
        ("elastoBacklash", csv.column("elastoBacklash.w_rel")),
        ("springDamper", csv.column("springDamper.w_rel")),
    ];
    let result = run();
    let trace = &result.trace;
    let t = trace.time();
    // w_rel = ω of the inertia: the other flange is the housing.
    let ours = [
        trace.column("elastoBacklash_w_rel_rad_s").unwrap(),
        trace.column("inertia1_speed_rad_s").unwrap(),
    ];

    // Speeds on the reference's plain grid rows.
    let max_w = reference
        .iter()
        .flat_map(|(_, w)| w.iter())
        .fold(0.0f64, |a, &b| a.max(b.abs()));
    let tol = 1e-4 * max_w;
    let (mut compared, mut worst) = (0, (0.0f64, 0.0, 0));
    for (k, &tr) in time.iter().enumerate() {
        if at_event(&time, k) {
            continue;
        }
        let Some(i) = t.iter().position(|&x| (x - tr).abs() < 1e-9) else {
            continue;
        };
        for (j, col) in ours.iter().enumerate() {
            let err = (col[i] - reference[j].1[k]).abs();
            if err > worst.0 {
                worst = (err, tr, j);
            }
        }
        compared += 1;
    }
    assert!(compared > 1990, "only {compared} rows compared");
    assert!(
        worst.0 <= tol,
        "{} w_rel off by {} rad/s at t = {} s (tolerance {tol})",
        reference[worst.2].0,
        worst.0,
        worst.1
    );

    // The spring-damper alone is a linear oscillator with a closed form, J·φ̈ + d·φ̇ + c·φ = 0
    // from φ = π/2 at rest: φ̇ = −φ0·(ω0²/ω_d)·e^(−a·t)·sin(ω_d·t), a = d/2J, ω0² = c/J,
    // ω_d² = ω0² − a². We follow it to 1e-6 rad/s; the reference (DASSL at 1e-6) is ~1e-3 off.
    let (j, c, d, phi0) = (5.0f64, 20e3f64, 50.0f64, std::f64::consts::FRAC_PI_2);
    let (a, w0_sq) = (d / (2.0 * j), c / j);
    let wd = (w0_sq - a * a).sqrt();
    let exact = |t: f64| -phi0 * (w0_sq / wd) * (-a * t).exp() * (wd * t).sin();
    let closed_form = t
        .iter()
        .zip(ours[1])
        .map(|(&t, &w)| (w - exact(t)).abs())
        .fold(0.0f64, f64::max);
    assert!(
        closed_form < 1e-6,
        "springDamper {closed_form} rad/s off its closed form"
    );

    // Every contact and separation, in order, where the reference's phi_rel crosses ±b/2.
    let expected = reference_contacts(&time, &phi);
    assert_eq!(
        expected.len(),
        21,
        "the reference's crossings: {expected:?}"
    );
    let contacts: Vec<(&'static str, f64)> = result
        .events
        .iter()
        .filter(|e| e.element == "elastoBacklash")
        .filter_map(|e| match e.kind {
            PlantEventKind::Force(
                word @ ("contact_forward" | "contact_backward" | "separation"),
            ) => Some((word, e.time_s)),
            _ => None,
        })
        .collect();
    assert_eq!(
        contacts.iter().map(|e| e.0).collect::<Vec<_>>(),
        expected.iter().map(|e| e.0).collect::<Vec<_>>(),
        "\nours {contacts:?}\nreference {expected:?}"
    );
    let offset = contacts
        .iter()
        .zip(&expected)
        .map(|(o, e)| (o.1 - e.1).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "{compared} rows, largest speed error {:.2e} rad/s (tolerance {tol:.1e}; springDamper \
         {closed_form:.1e} off its closed form); {} contact changes, largest offset {offset:.2e} \
         s; energy residual {:.3e} J (relative {:.2e})",
        worst.0,
        contacts.len(),
        result.energy.residual_j,
        result.energy.relative_residual
    );
    for (o, e) in contacts.iter().zip(&expected) {
        assert!(
            (o.1 - e.1).abs() < 1e-5,
            "{} at {} s, reference {} s",
            o.0,
            o.1,
            e.1
        );
    }

    // The torque never pulls: it has the contact's sign or is zero, and zero in the band.
    let torque = trace.column("elastoBacklash_torque_Nm").unwrap();
    let contact = trace.column("elastoBacklash_contact").unwrap();
    for (tq, c) in torque.iter().zip(contact) {
        assert!(
            tq * c >= 0.0 && (*c != 0.0 || *tq == 0.0),
            "{tq} N·m in {c}"
        );
    }

    // The springs start wound up (2·½·c·φ² less the lash's share) with nothing moving: the
    // balance is relative to that stored energy.
    assert!(
        result.energy.relative_residual < 1e-6,
        "{:?}",
        result.energy
    );
}
