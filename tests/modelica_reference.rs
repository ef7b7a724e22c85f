//! The Modelica CoupledClutches example against the Modelica Association's reference result: the
//! classic test of stick/slip mode switching (three clutches that lock and break loose in turn).

mod support {
    pub mod reference_csv;
}

use shiftlab::sim::Simulation;
use std::path::Path;
use support::reference_csv::{ReferenceCsv, at_event};

struct Reference {
    time: Vec<f64>,
    /// J1..J4 speeds, rad/s.
    speeds: Vec<[f64; 4]>,
    /// Clutch modes per row (−1, 0, 1, 2).
    modes: Vec<[i32; 3]>,
}

fn reference() -> Reference {
    let csv = ReferenceCsv::parse(include_str!("data/CoupledClutches.csv"));
    let w1 = csv.column("J1.w");
    let rel = ["clutch1.w_rel", "clutch2.w_rel", "clutch3.w_rel"].map(|c| csv.column(c));
    let mode = ["clutch1.mode", "clutch2.mode", "clutch3.mode"].map(|c| csv.column(c));
    // J2 = J1 + w_rel1, J3 = J2 + w_rel2, J4 = J3 + w_rel3 (w_rel = flange_b − flange_a).
    let speeds = (0..w1.len())
        .map(|k| {
            let j2 = w1[k] + rel[0][k];
            let j3 = j2 + rel[1][k];
            [w1[k], j2, j3, j3 + rel[2][k]]
        })
        .collect();
    let modes = (0..w1.len())
        .map(|k| mode.each_ref().map(|m| m[k] as i32))
        .collect();
    Reference {
        time: csv.column("time"),
        speeds,
        modes,
    }
}

fn run() -> shiftlab::sim::RunResult {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/modelica_coupled_clutches.ron");
    let loaded = shiftlab::App::new().load_file(&path).expect("scene loads");
    let result = Simulation::new(loaded.resolved).run();
    assert!(result.error.is_none(), "{:?}", result.error);
    result
}

#[test]
fn speeds_follow_the_reference() {
    let r = reference();
    let result = run();
    let trace = &result.trace;
    let t = trace.time();
    let cols: Vec<&[f64]> = ["J1", "J2", "J3", "J4"]
        .iter()
        .map(|m| trace.column(&format!("{m}_speed_rad_s")).unwrap())
        .collect();
    let max_w = r
        .speeds
        .iter()
        .flat_map(|s| s.iter())
        .fold(0.0f64, |a, &b| a.max(b.abs()));
    let tol = 2e-3 * max_w;
    let mut compared = 0;
    let mut worst = (0.0f64, 0.0, 0);
    for (k, &tr) in r.time.iter().enumerate() {
        // Rows repeat at events (left and right limits); compare only plain grid rows.
        if at_event(&r.time, k) || tr > 1.5 {
            continue;
        }
        let Some(i) = t.iter().position(|&x| (x - tr).abs() < 1e-9) else {
            continue;
        };
        for (j, col) in cols.iter().enumerate() {
            let err = (col[i] - r.speeds[k][j]).abs();
            if err > worst.0 {
                worst = (err, tr, j + 1);
            }
        }
        compared += 1;
    }
    assert!(
        compared > 2900,
        "only {compared} rows matched the reference grid"
    );
    assert!(
        worst.0 <= tol,
        "J{} off by {} rad/s at t = {} s (tolerance {tol})",
        worst.2,
        worst.0,
        worst.1
    );
}

#[test]
fn lock_and_break_loose_times_match_the_reference() {
    let r = reference();
    // Reference transitions into and out of the stuck mode (0), per clutch.
    let mut expected: Vec<(usize, &str, f64)> = Vec::new();
    for k in 1..r.time.len() {
        for c in 0..3 {
            let (before, after) = (r.modes[k - 1][c], r.modes[k][c]);
            if before != 0 && after == 0 {
                expected.push((c, "lock", r.time[k]));
            } else if before == 0 && after != 0 {
                expected.push((c, "break_loose", r.time[k]));
            }
        }
    }
    assert_eq!(
        expected.len(),
        6,
        "the reference has 4 locks and 2 break-loose events: {expected:?}"
    );
    let result = run();
    let ours: Vec<(usize, String, f64)> = result
        .events
        .iter()
        .filter(|e| {
            matches!(
                e.kind,
                shiftlab::network::PlantEventKind::Lock
                    | shiftlab::network::PlantEventKind::BreakLoose
            )
        })
        .map(|e| {
            let c = e
                .element
                .trim_start_matches("clutch")
                .parse::<usize>()
                .unwrap()
                - 1;
            let kind = serde_json::to_value(e.kind)
                .unwrap()
                .as_str()
                .unwrap()
                .to_string();
            (c, kind, e.time_s)
        })
        .collect();
    assert_eq!(
        ours.len(),
        expected.len(),
        "ours: {ours:?}\nreference: {expected:?}"
    );
    for ((c, kind, t), (rc, rkind, rt)) in ours.iter().zip(&expected) {
        assert_eq!((c, kind.as_str()), (rc, *rkind));
        assert!(
            (t - rt).abs() < 1e-3,
            "clutch{} {kind} at {t} s, reference {rt} s",
            c + 1
        );
    }
}

#[test]
fn energy_balances() {
    let result = run();
    assert!(
        result.energy.relative_residual < 1e-6,
        "{:?}",
        result.energy
    );
}
