//! Kinematics of the core's multi-speed vehicle, the Jeep WJ 545RFE: for every gear of the
//! application chart, locking the chart's elements in the network gives the published ratio
//! (turbine speed / output speed) to 1e-9, the chart's elements are a minimal set (each one is
//! needed), and the scene's gear list is the chart. The published ratios are computed here
//! independently, from the source's ratios and annulus/sun ratio, not from the scene's couplings.
//! The checks themselves are in `tests/support/gear_chart.rs`, shared with the plugin crates
//! (the THM 440-T4, whose bands are a plugin's part, is `plugins/band_brake/tests/gear_ratios.rs`).

mod support {
    pub mod gear_chart;
}

use std::path::{Path, PathBuf};
use support::gear_chart::{check_chart, launch_visits_gears_with_chart_locks};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// Jeep WJ 545RFE. Source: shared/params/jeep_wj_45rfe.md, "Gear train": ratios 3.00, 1.67, 1.50,
/// 1.00, 0.75, 0.67, reverse -3.00 (S); all three sets have annulus/sun = 2 (S); the application
/// chart UD + one-way, UD + 2C, UD + 4C, UD + OD, OD + 4C, OD + 2C, Reverse + L/R (S). Exact
/// ratios with k = annulus/sun from the Willis equation of each set (derived by hand here):
/// 1st 1 + k, 2nd (1 + 2k)/(1 + k), 2nd-prime (1 + k)/k, 3rd 1, 4th (1 + k)(k − 1)/k²,
/// 5th k/(1 + k), reverse (1 + k)(1 − k).
#[test]
fn jeep_545rfe_every_gear_has_the_published_ratio() {
    let k: f64 = 2.0;
    check_chart(
        &shiftlab::App::new(),
        &scene("jeep_wj_545rfe.ron"),
        &[
            ("first", &["ud", "owc"], 1.0 + k, 3.00),
            ("second", &["ud", "c2"], (1.0 + 2.0 * k) / (1.0 + k), 1.67),
            ("second_prime", &["ud", "c4"], (1.0 + k) / k, 1.50),
            ("third", &["ud", "od"], 1.0, 1.00),
            (
                "fourth",
                &["od", "c4"],
                (1.0 + k) * (k - 1.0) / (k * k),
                0.75,
            ),
            ("fifth", &["od", "c2"], k / (1.0 + k), 0.67),
            ("reverse", &["rev", "lr"], (1.0 + k) * (1.0 - k), -3.00),
        ],
        &[],
    );
}

/// The 545RFE launch at 75 % throttle goes through all five forward gears, each with the chart's
/// elements locked and the published ratio.
#[test]
fn jeep_545rfe_launch_runs_through_fifth_on_the_chart() {
    let (visited, _) = launch_visits_gears_with_chart_locks(
        &shiftlab::App::new(),
        &scene("jeep_wj_545rfe.ron"),
        &[
            ("first", 3.0),
            ("second", 5.0 / 3.0),
            ("third", 1.0),
            ("fourth", 0.75),
            ("fifth", 2.0 / 3.0),
        ],
    );
    assert_eq!(visited, ["first", "second", "third", "fourth", "fifth"]);
}
