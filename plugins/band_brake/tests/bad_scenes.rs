//! A band brake with a bad value is rejected with an error at the field it is about (file, line
//! and column), saying what was expected; a good one builds.

/// A scene with one band; `band` is the part's fields after its name.
fn scene(band: &str) -> String {
    format!(
        r#"Scene(
    name: "bad_band",
    solver: (duration_s: 0.01, tick_s: 0.001),
    members: [(name: "drum", inertia_kgm2: 0.05)],
    channels: [(name: "servo_Pa", signal: Constant(500000))],
    parts: [
        BandBrake(name: "band",
            {band}),
    ],
)"#
    )
}

/// The good band's fields.
const GOOD: &str = r#"drum: "drum", pressure: "servo_Pa",
            servo_area_m2: 0.004, drum_radius_m: 0.08,
            wrap_angle_deg: 330,
            mu_static: 0.13, mu_kinetic: 0.11,
            mu_kinetic_slope_s_per_rad: 0.0002, mu_kinetic_max: 0.14,
            return_pressure_Pa: 35000, energising: Backward"#;

/// Loads the good band with `from` replaced by `to`; expects an error at the first character of
/// `to` (or of `at`, when given) that contains every one of `says`.
fn rejects(from: &str, to: &str, at: Option<&str>, says: &[&str]) {
    assert!(GOOD.contains(from), "`{from}` is not in the good band");
    let text = scene(&GOOD.replacen(from, to, 1));
    let err = shiftlab_band_brake::app()
        .load_str("bad_band.ron", &text)
        .err()
        .unwrap_or_else(|| panic!("accepted `{to}`"))
        .to_string();
    let offset = text
        .find(at.unwrap_or(to))
        .expect("the mark is in the text");
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    let place = format!("bad_band.ron:{line}:{column}");
    assert!(err.contains(&place), "`{to}`: no `{place}` in:\n{err}");
    for s in says {
        assert!(err.contains(s), "`{to}`: no `{s}` in:\n{err}");
    }
}

#[test]
fn a_good_band_builds() {
    let loaded = shiftlab_band_brake::app()
        .load_str("good_band.ron", &scene(GOOD))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(loaded.resolved.plant.network().friction("band").is_some());
}

#[test]
fn bad_geometry_is_placed_at_its_field() {
    rejects(
        "servo_area_m2: 0.004",
        "servo_area_m2: 0.0",
        None,
        &["band.servo_area_m2", "positive servo piston area"],
    );
    rejects(
        "drum_radius_m: 0.08",
        "drum_radius_m: -0.08",
        None,
        &["band.drum_radius_m", "positive drum radius"],
    );
    rejects(
        "wrap_angle_deg: 330",
        "wrap_angle_deg: 400",
        None,
        &["band.wrap_angle_deg", "(0, 360°]", "400°", "wraps"],
    );
    rejects(
        "wrap_angle_deg: 330",
        "wrap_angle_rad: 0.0",
        None,
        &["band.wrap_angle_rad", "(0, 360°]"],
    );
    rejects(
        "wrap_angle_deg: 330",
        "wrap_angle_deg: 800, wraps: 2",
        None,
        &["band.wrap_angle_deg", "(0, 720°]"],
    );
    rejects(
        "wrap_angle_deg: 330",
        "wrap_angle_deg: 330, wraps: 3",
        Some("wraps: 3"),
        &["band.wraps", "double-wrap"],
    );
    rejects(
        "wrap_angle_deg: 330",
        "wrap_angle_rad: 5.0, wrap_angle_deg: 330",
        Some("wrap_angle_deg: 330"),
        &["band.wrap_angle_deg", "given twice"],
    );
    // No wrap angle at all: the error is about the part.
    rejects(
        "wrap_angle_deg: 330,",
        "",
        Some("BandBrake("),
        &["missing the wrap angle"],
    );
}

#[test]
fn bad_friction_and_pressure_are_placed_at_their_field() {
    rejects(
        "mu_static: 0.13",
        "mu_static: 1.3",
        None,
        &["band.mu_static", "friction coefficient in (0, 1]"],
    );
    rejects(
        "mu_kinetic: 0.11",
        "mu_kinetic: 0",
        None,
        &["band.mu_kinetic", "friction coefficient"],
    );
    rejects(
        "mu_kinetic_max: 0.14",
        "mu_kinetic_max: 0.10",
        None,
        &["band.mu_kinetic_max", "below mu_kinetic"],
    );
    rejects(
        "mu_kinetic_slope_s_per_rad: 0.0002",
        "mu_kinetic_slope_s_per_rad: -0.0002",
        None,
        &["band.mu_kinetic_slope_s_per_rad", ">= 0"],
    );
    rejects(
        "mu_kinetic_slope_s_per_rad: 0.0002, mu_kinetic_max: 0.14",
        "mu_kinetic_slope_s_per_rad: 0.0002",
        None,
        &["band.mu_kinetic_slope_s_per_rad", "needs a cap"],
    );
    rejects(
        "return_pressure_Pa: 35000",
        "return_pressure_Pa: -1",
        None,
        &["band.return_pressure_Pa", "pressure >= 0"],
    );
}

#[test]
fn bad_names_and_directions_are_placed_at_their_field() {
    rejects(
        r#"drum: "drum""#,
        r#"drum: "drun""#,
        None,
        &["band.drum", "no member named `drun`", "did you mean `drum`"],
    );
    rejects(
        r#"pressure: "servo_Pa""#,
        r#"pressure: "servo_bar""#,
        None,
        &["no channel named `servo_bar`", "servo_Pa"],
    );
    rejects(
        "energising: Backward",
        "energising: Sideways",
        Some("Sideways"),
        &["Forward", "Backward"],
    );
}
