//! Kinematics of the GM THM 440-T4 (`scenes/gm_a_body_440t4.ron`, whose two bands are this
//! crate's `BandBrake` parts): for every gear of the application chart, locking the chart's
//! elements in the network gives the published ratio (turbine speed / output speed) to 1e-9, the
//! chart's elements are a minimal set, and the scene's gear list is the chart; the launch visits
//! every forward gear with the chart's elements locked, its energy balance closed. The published
//! ratios are computed here independently, from tooth counts with the formulas of the source, not
//! from the scene's couplings. The checks are the core's (`tests/support/gear_chart.rs`).

#[path = "../../../tests/support/gear_chart.rs"]
mod gear_chart;

use gear_chart::{check_chart, launch_visits_gears_with_chart_locks};
use std::path::{Path, PathBuf};

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/gm_a_body_440t4.ron")
}

/// Tooth counts (S, ATSG TSB 89-30): front (input) sun, rear (reaction) sun, front ring, rear ring.
const TEETH: (f64, f64, f64, f64) = (26.0, 42.0, 62.0, 74.0);

/// GM THM 440-T4. Source: ATSG TSB 89-30 "Transmission Math - Part II" (tooth counts front sun
/// 26, rear sun 42, front ring 62 on the rear carrier, rear ring 74 on the front carrier, and the
/// ratio formulas quoted below); printed 440-T4 ratios 2.92, 1.57, 1.00, 0.70, reverse 2.38.
#[test]
fn gm_440t4_every_gear_has_the_published_ratio() {
    let (sf, sr, rf, rr) = TEETH;
    check_chart(
        &shiftlab_band_brake::app(),
        &scene(),
        &[
            // "Front ring / front sun x rear sun + rear sun + rear ring, divided by rear ring".
            (
                "first",
                &["input_clutch", "input_sprag", "band_12"],
                (rf / sf * sr + sr + rr) / rr,
                2.92,
            ),
            // "Rear sun + rear ring divided by rear ring".
            (
                "second",
                &["input_clutch", "second_clutch", "band_12"],
                (sr + rr) / rr,
                1.57,
            ),
            (
                "third",
                &["input_clutch", "second_clutch", "third_clutch"],
                1.0,
                1.00,
            ),
            // "Front ring divided by (front sun + front ring)".
            (
                "fourth",
                &["second_clutch", "fourth_clutch"],
                rf / (sf + rf),
                0.70,
            ),
            // Front carrier held, front sun drives: the ring turns back at sun/ring.
            (
                "reverse",
                &["input_clutch", "input_sprag", "reverse_band"],
                -rf / sf,
                -2.38,
            ),
        ],
        // The input clutch stays applied in 2nd and 3rd (the sprag behind it overruns in 2nd, the
        // 3rd clutch drives the same sun in 3rd).
        &[("second", "input_clutch"), ("third", "input_clutch")],
    );
}

/// The second vehicle runs from RON and this plugin's band (no code of its own in the core): its
/// launch goes through all four gears on its chart, and its energy balance closes (< 1e-4
/// relative, checked by the launch helper).
#[test]
fn gm_440t4_launch_runs_through_fourth_on_the_chart() {
    let (sf, sr, rf, rr) = TEETH;
    let (visited, run) = launch_visits_gears_with_chart_locks(
        &shiftlab_band_brake::app(),
        &scene(),
        &[
            ("first", (rf / sf * sr + sr + rr) / rr),
            ("second", (sr + rr) / rr),
            ("third", 1.0),
            ("fourth", rf / (sf + rf)),
        ],
    );
    assert_eq!(visited, ["first", "second", "third", "fourth"]);
    println!(
        "gm_a_body_440t4: energy residual {:e} (relative)",
        run.energy.relative_residual
    );
}
