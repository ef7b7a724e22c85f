//! The Modelica OneWayClutch and OneWayClutchDisengaged examples against the Modelica
//! Association's reference results: a freewheel in parallel with a clutch that is engaged
//! periodically (or never), so the pair locks when the driven side would overtake the driving
//! one, holds while engaged, and overruns when the torque reverses with the clutch open.
//! Tolerances: speeds within 1e-4 of the largest |w|, every lock and release within 1e-5 s.

mod support {
    pub mod reference_csv;
}

use shiftlab::network::PlantEventKind;
use shiftlab::sim::{RunResult, Simulation};
use std::path::Path;
use support::reference_csv::{ReferenceCsv, at_event};

/// A reference result: time, inertiaIn.w and inertiaOut.w per row (rows repeat at events).
struct Reference {
    time: Vec<f64>,
    speeds: Vec<[f64; 2]>,
    /// w_rel = inertiaOut.w − inertiaIn.w, rad/s.
    w_rel: Vec<f64>,
}

fn reference(text: &str) -> Reference {
    let csv = ReferenceCsv::parse(text);
    let (w_in, w_rel) = (csv.column("inertiaIn.w"), csv.column("oneWayClutch.w_rel"));
    Reference {
        time: csv.column("time"),
        speeds: w_in.iter().zip(&w_rel).map(|(a, r)| [*a, a + r]).collect(),
        w_rel,
    }
}

/// Where the reference's clutch is stuck: w_rel at zero (a locked w_rel stays within 1e-9 rad/s
/// of it; sliding it leaves at once).
const STUCK_RAD_S: f64 = 1e-9;

/// The reference's locks (first row of each stuck stretch) and releases (its last row), in
/// time order, as ("lock" | "release", time).
fn reference_events(r: &Reference) -> Vec<(&'static str, f64)> {
    let mut events = Vec::new();
    let stuck: Vec<bool> = r.w_rel.iter().map(|w| w.abs() < STUCK_RAD_S).collect();
    for k in 1..r.time.len() {
        if stuck[k] && !stuck[k - 1] {
            events.push(("lock", r.time[k]));
        } else if !stuck[k] && stuck[k - 1] {
            events.push(("release", r.time[k - 1]));
        }
    }
    events
}

fn run(scene: &str) -> RunResult {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene);
    let loaded = shiftlab::App::new().load_file(&path).expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    result
}

/// Our locks and releases of the one-way clutch, in time order.
fn our_events(result: &RunResult) -> Vec<(&'static str, f64)> {
    result
        .events
        .iter()
        .filter(|e| e.element == "oneWayClutch")
        .filter_map(|e| match e.kind {
            PlantEventKind::Lock => Some(("lock", e.time_s)),
            PlantEventKind::BreakLoose => Some(("release", e.time_s)),
            _ => None,
        })
        .collect()
}

/// Compares `scene` with the reference `csv`, which has `expected_events` locks and releases.
/// `grazes` are times at which the exact solution's w_rel only touches zero (a minimum of 0, the
/// torque reversing at the same instant): a stuck stretch of zero length, which a solver with
/// a tolerance sees as a short lock (DASSL at 1e-6 locks 0.3 ms early there) or not at all. The
/// reference's events within 1 ms of a graze are not compared; there w_rel must come within
/// 1e-5 rad/s of zero instead.
fn check(scene: &str, csv: &str, expected_events: usize, grazes: &[f64]) {
    let r = reference(csv);
    let result = run(scene);

    // Speeds on the reference's plain grid rows (rows repeated at events are left and right
    // limits, not grid points).
    let trace = &result.trace;
    let t = trace.time();
    let cols = [
        trace.column("inertiaIn_speed_rad_s").unwrap(),
        trace.column("inertiaOut_speed_rad_s").unwrap(),
    ];
    let max_w = r
        .speeds
        .iter()
        .flat_map(|s| s.iter())
        .fold(0.0f64, |a, &b| a.max(b.abs()));
    let tol = 1e-4 * max_w;
    let (mut compared, mut worst) = (0, (0.0f64, 0.0, 0));
    for (k, &tr) in r.time.iter().enumerate() {
        if at_event(&r.time, k) {
            continue;
        }
        let Some(i) = t.iter().position(|&x| (x - tr).abs() < 1e-9) else {
            continue;
        };
        for (j, col) in cols.iter().enumerate() {
            let err = (col[i] - r.speeds[k][j]).abs();
            if err > worst.0 {
                worst = (err, tr, j);
            }
        }
        compared += 1;
    }
    assert!(compared > 3900, "{scene}: only {compared} rows compared");
    assert!(
        worst.0 <= tol,
        "{scene}: {} off by {} rad/s at t = {} s (tolerance {tol})",
        ["inertiaIn", "inertiaOut"][worst.2],
        worst.0,
        worst.1
    );

    // Every lock and release, in order, at the reference's times.
    let expected = reference_events(&r);
    assert_eq!(
        expected.len(),
        expected_events,
        "{scene}: the reference's events: {expected:?}"
    );
    let near_graze = |t: f64| grazes.iter().any(|g| (t - g).abs() < 1e-3);
    let expected: Vec<_> = expected.into_iter().filter(|e| !near_graze(e.1)).collect();
    let ours: Vec<_> = our_events(&result)
        .into_iter()
        .filter(|e| !near_graze(e.1))
        .collect();
    for &g in grazes {
        let closest = t
            .iter()
            .zip(cols[0].iter().zip(cols[1]))
            .filter(|(x, _)| (**x - g).abs() < 1e-3)
            .map(|(_, (w_in, w_out))| (w_out - w_in).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest < 1e-5,
            "{scene}: w_rel stays {closest} rad/s from zero near {g} s"
        );
    }
    assert_eq!(
        ours.iter().map(|e| e.0).collect::<Vec<_>>(),
        expected.iter().map(|e| e.0).collect::<Vec<_>>(),
        "{scene}:\nours {ours:?}\nreference {expected:?}"
    );
    let offset = ours
        .iter()
        .zip(&expected)
        .map(|(o, e)| (o.1 - e.1).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "{scene}: {compared} rows, largest speed error {:.2e} rad/s (tolerance {tol:.1e}); \
         {} events, largest offset {offset:.2e} s",
        worst.0,
        ours.len()
    );
    for (o, e) in ours.iter().zip(&expected) {
        assert!(
            (o.1 - e.1).abs() < 1e-5,
            "{scene}: {} at {} s, reference {} s",
            o.0,
            o.1,
            e.1
        );
    }

    assert!(
        result.energy.relative_residual < 1e-6,
        "{scene}: {:?}",
        result.energy
    );
}

#[test]
fn an_engaged_one_way_clutch_follows_the_reference() {
    // Locks at 0.080, 0.431, 1.050 and 1.756 s; releases at 0.167, 0.950 and 1.167 s; and a
    // graze at 1.5 s: released at 7/6 s with the clutch open, inertiaIn is driven by 10·sin(6πt)
    // alone, so w_rel = (10/6π)·(1 + cos 6πt) ≥ 0 touches zero at t = 1.5 s, where the torque
    // turns negative again (the reference locks at 1.4997 s and lets go at 1.5000 s).
    check(
        "modelica_one_way_clutch.ron",
        include_str!("data/OneWayClutch.csv"),
        9,
        &[1.5],
    );
}

#[test]
fn a_disengaged_one_way_clutch_is_a_freewheel_and_follows_the_reference() {
    check(
        "modelica_one_way_clutch_disengaged.ron",
        include_str!("data/OneWayClutchDisengaged.csv"),
        8,
        &[],
    );
}

/// The clutch of an engaged one-way clutch holds while its capacity (peak·μ·r·f_max·f = 37.5 N·m
/// here) exceeds the reversed torque, and the freewheel carries any driving torque: a clutch
/// with its capacity below the drive's amplitude lets go in the middle of an engagement.
#[test]
fn a_weak_clutch_lets_go_while_engaged() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/modelica_one_way_clutch.ron");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replacen("peak: 25.0", "peak: 2.0", 1);
    let loaded = shiftlab::App::new()
        .load_str("weak.ron", &text)
        .expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    // Capacity 2·0.5·3 = 3 N·m against a 10 N·m sine: inside the first engagement (0.3–0.95 s)
    // the clutch must break loose at least once, where the reversed torque passes 3 N·m.
    let releases: Vec<f64> = our_events(&result)
        .into_iter()
        .filter(|e| e.0 == "release" && e.1 > 0.3 && e.1 < 0.95)
        .map(|e| e.1)
        .collect();
    assert!(!releases.is_empty(), "{:?}", our_events(&result));
    for t in releases {
        // The torque on the locked pair splits evenly (equal inertias): the clutch carries half
        // the drive torque, −5·sin(2π·3·t) at the release, and lets go at −3 N·m.
        let carried = 0.5 * 10.0 * (std::f64::consts::TAU * 3.0 * t).sin();
        assert!(
            (carried + 3.0).abs() < 1e-3,
            "released at {t} s carrying {carried} N·m"
        );
    }
}
