//! Integration tests of the plots: the expected files appear, are real PNGs with content and
//! SVGs that parse as XML with the series they should have, and degenerate traces (empty,
//! constant, NaN/inf) do not panic.

mod support {
    pub mod scratch;
}

use std::path::Path;

use shiftlab::output::plots::{Series, line_chart, write_run_plots};
use shiftlab::output::{PhaseInterval, Trace};

const PNG_MAGIC: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

fn temp_dir(name: &str) -> support::scratch::Scratch {
    support::scratch::scratch("shiftlab_plots", name)
}

fn phase(name: &str, start_s: f64, end_s: f64) -> PhaseInterval {
    PhaseInterval {
        name: name.to_string(),
        start_s,
        end_s,
    }
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(&PNG_MAGIC),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 5_000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
}

/// A 1→2 upshift, shaped like the thesis figures: torque dips in the torque phase and humps in the
/// inertia phase, the engine is pulled down to the second-gear speed in the inertia phase.
fn upshift_trace() -> (Trace, Vec<PhaseInterval>) {
    let names = [
        "time_s",
        "output_torque_Nm",
        "engine_speed_rpm",
        "turbine_speed_rpm",
        "output_speed_rpm",
        "accel_m_s2",
        "jerk_m_s3",
        "a_speed_rad_s",
        "b_speed_rad_s",
    ];
    let mut trace = Trace::new(names.iter().map(|s| s.to_string()).collect());
    let (t_torque, t_inertia, t_second) = (2.5, 2.8, 3.3);
    let phases = vec![
        phase("first", 0.0, t_torque),
        phase("torque_phase", t_torque, t_inertia),
        phase("inertia_phase", t_inertia, t_second),
        phase("second", t_second, 6.0),
    ];
    let dt = 0.002;
    let mut previous_accel = None;
    for i in 0..3000 {
        let t = i as f64 * dt;
        let output_rpm = 600.0 + 120.0 * t;
        let (torque, engine_rpm, name) = if t < t_torque {
            (900.0, output_rpm * 3.5, "first")
        } else if t < t_inertia {
            let f = (t - t_torque) / (t_inertia - t_torque);
            (900.0 - 450.0 * f, output_rpm * 3.5, "torque_phase")
        } else if t < t_second {
            let f = (t - t_inertia) / (t_second - t_inertia);
            let ratio = 3.5 - 1.5 * f;
            (
                450.0 + 350.0 * (std::f64::consts::PI * f).sin(),
                output_rpm * ratio,
                "inertia_phase",
            )
        } else {
            (500.0 + 5.0 * (40.0 * t).sin(), output_rpm * 2.0, "second")
        };
        let accel = torque / 400.0;
        let jerk = previous_accel.map_or(0.0, |a| (accel - a) / dt);
        previous_accel = Some(accel);
        let turbine_rpm = engine_rpm * 0.97;
        // A short NaN gap in one member speed: the plot must skip it, not fail.
        let b = if (1000..1010).contains(&i) {
            f64::NAN
        } else {
            42.0
        };
        let row = [
            t,
            torque,
            engine_rpm,
            turbine_rpm,
            output_rpm,
            accel,
            jerk,
            output_rpm * std::f64::consts::TAU / 60.0,
            b,
        ];
        trace.push_row(&row, name);
    }
    (trace, phases)
}

/// The text of every `<text>` element of the SVG `path`, in document order (after checking that
/// it parses as XML with an `<svg>` root).
fn svg_texts(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

/// The stroke colours of the data lines of the SVG `path`: polylines 2 px wide that lie left of
/// the legend strip (which starts at x = 960).
fn svg_line_colours(path: &Path) -> std::collections::BTreeSet<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
        .filter(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .all(|p| {
                    p.split(',')
                        .next()
                        .and_then(|x| x.parse::<f64>().ok())
                        .is_some_and(|x| x < 960.0)
                })
        })
        .filter_map(|n| n.attribute("stroke").map(str::to_string))
        .collect()
}

#[test]
fn run_plots_are_written_as_pngs_and_svgs() {
    let (trace, phases) = upshift_trace();
    let dir = temp_dir("run");
    let written = write_run_plots(&trace, &phases, &dir).expect("plots");
    let expected = [
        "output_torque.png",
        "output_torque_full.png",
        "speeds.png",
        "accel_jerk.png",
        "member_speeds.png",
    ];
    for name in expected {
        let path = dir.join(name);
        assert!(
            written.contains(&path),
            "{name} not reported in {written:?}"
        );
        assert_png(&path);
        let svg = path.with_extension("svg");
        assert!(written.contains(&svg), "{svg:?} not reported");
        assert!(svg_texts(&svg).iter().any(|t| t.contains("time, s")));
    }
    assert_eq!(written.len(), 2 * expected.len());
    // One data line per series, each in its own colour, and each named in the legend.
    let speeds = dir.join("speeds.svg");
    assert_eq!(svg_line_colours(&speeds).len(), 3);
    let texts = svg_texts(&speeds);
    for label in [
        "engine",
        "turbine",
        "output shaft",
        "torque phase",
        "inertia phase",
    ] {
        assert!(texts.iter().any(|t| t == label), "{label} not in {texts:?}");
    }
    // Two panels of one series each.
    assert_eq!(svg_line_colours(&dir.join("accel_jerk.svg")).len(), 2);
    eprintln!("plots written to {}", dir.display());
}

#[test]
fn empty_traces_do_not_panic() {
    let dir = temp_dir("empty");
    let phases = [phase("torque_phase", 1.0, 2.0)];
    // A default trace has no columns at all, not even time_s.
    assert!(
        write_run_plots(&Trace::default(), &phases, &dir)
            .unwrap()
            .is_empty()
    );
    let names = [
        "time_s",
        "output_torque_Nm",
        "accel_m_s2",
        "jerk_m_s3",
        "x_speed_rad_s",
    ];
    let trace = Trace::new(names.iter().map(|s| s.to_string()).collect());
    assert!(write_run_plots(&trace, &phases, &dir).unwrap().is_empty());
    assert!(write_run_plots(&trace, &[], &dir).unwrap().is_empty());
    let path = dir.join("nothing.png");
    let err = line_chart(&path, "nothing", "x", "y", &[], &[]).unwrap_err();
    assert!(!err.to_string().is_empty());
}

#[test]
fn degenerate_data_does_not_panic() {
    let dir = temp_dir("degenerate");
    let names = [
        "time_s",
        "output_torque_Nm",
        "accel_m_s2",
        "jerk_m_s3",
        "x_speed_rad_s",
    ];
    let mut trace = Trace::new(names.iter().map(|s| s.to_string()).collect());
    for i in 0..200 {
        let t = i as f64 * 0.01;
        let odd = if i % 7 == 0 { f64::INFINITY } else { f64::NAN };
        // Constant torque, accel all NaN/inf, jerk constant zero.
        trace.push_row(&[t, 250.0, odd, 0.0, -3.0], "neutral");
    }
    // Phases that are inverted, non-finite or outside the run must not break the zoom.
    let phases = [
        phase("torque_phase", 1.5, 1.2),
        phase("inertia_phase", f64::NAN, 1.0),
        phase("late", 10.0, 11.0),
    ];
    let written = write_run_plots(&trace, &phases, &dir).unwrap();
    for path in &written {
        if path.extension().is_some_and(|e| e == "svg") {
            svg_texts(path);
        } else {
            assert_png(path);
        }
    }
    assert!(written.contains(&dir.join("output_torque.png")));
    assert!(written.contains(&dir.join("accel_jerk.png")));

    // More members than the legend has rows, with names too long for it.
    let mut member_names = vec!["time_s".to_string()];
    member_names
        .extend((0..30).map(|i| format!("planetary_set_{i}_ring_gear_carrier_speed_rad_s")));
    let mut crowded = Trace::new(member_names);
    for i in 0..100 {
        let t = i as f64 * 0.01;
        let row: Vec<f64> = std::iter::once(t)
            .chain((0..30).map(|k| k as f64 * t))
            .collect();
        crowded.push_row(&row, "neutral");
    }
    let written = write_run_plots(&crowded, &[], &dir.join("crowded")).unwrap();
    let crowded_png = dir.join("crowded").join("member_speeds.png");
    assert_eq!(
        written,
        vec![crowded_png.clone(), crowded_png.with_extension("svg")]
    );
    assert_png(&written[0]);

    // A single row: zero-width x and y ranges.
    let mut single = Trace::new(names.iter().map(|s| s.to_string()).collect());
    single.push_row(&[0.0, 1.0, 2.0, 3.0, 4.0], "neutral");
    write_run_plots(&single, &[], &dir.join("single")).unwrap();

    // line_chart with mismatched lengths and only non-finite x in one series.
    let x = [0.0, 1.0, 2.0, 3.0];
    let y = [1.0, f64::NAN, 3.0];
    let bad_x = [f64::NAN; 4];
    let series = [
        Series::line("short", &x, &y),
        Series::dots("no x", &bad_x, &x),
    ];
    line_chart(
        &dir.join("chart.png"),
        "chart",
        "x, -",
        "y, -",
        &series,
        &phases,
    )
    .unwrap();
    assert_png(&dir.join("chart.png"));
}
