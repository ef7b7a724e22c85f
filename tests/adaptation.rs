//! Issue 15 item 4: shift-to-shift adaptation (src/control/adaptation.rs, src/batch/adapt.rs) on
//! the lag-and-noise closed loop. From a kiss belief 30 % low and 30 % high the belief converges
//! on the plant's kiss point (read from the plant's clutch, not from the controller), the delay to
//! the torque phase falls to the calibrated controller's, and the shift's jerk and clutch energy
//! come back to the calibrated controller's; the inertia phase's feedforward gain, started 20 %
//! low, converges on the compound set's lever ratio; the series is deterministic, a failing run
//! is a row and the series goes on, a bad spec is an error with its place.

mod support {
    pub mod scratch;
}

use shiftlab::App;
use shiftlab::batch::Status;
use shiftlab::batch::adapt::{AdaptReport, AdaptRow, AdaptSpec, load_adapt_spec, run_adaptation};
use shiftlab::control::upshift::{ControlInputs, UpshiftControlSpec, UpshiftController};
use shiftlab::plant::ChannelId;
use shiftlab::plant::friction::WetClutchLaw;
use shiftlab::scene::Scene;
use shiftlab::shift::ShiftStage;
use std::path::{Path, PathBuf};
use support::scratch::scratch;

const SCENE: &str = "scenes/jeep_wj_45rfe_1_2_closed_loop_actuator_noise.ron";
const SPEC: &str = "calibration/adaptation_lag_noise.ron";

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn scene() -> Scene {
    App::new()
        .load_file(&root(SCENE))
        .expect("scene loads")
        .scene
}

fn study() -> AdaptReport {
    let spec = load_adapt_spec(&root(SPEC)).expect("spec loads");
    run_adaptation(&App::new(), &scene(), &spec).expect("the study runs")
}

/// The plant's kiss point: clutch 2's friction law in the scene (the controller never reads it).
fn plant_kiss(scene: &Scene) -> f64 {
    shiftlab::scene::paths::get(scene, &["parts[clutch2].kiss_pressure_Pa".to_string()]).unwrap()[0]
}

fn series<'r>(report: &'r AdaptReport, label: &str) -> Vec<&'r AdaptRow> {
    let rows: Vec<&AdaptRow> = report.rows.iter().filter(|r| r.series == label).collect();
    assert_eq!(rows.len(), 10, "{label}: ten shifts");
    for r in &rows {
        assert_eq!(
            r.status,
            Status::Ok,
            "{label} shift {}: {:?}",
            r.shift,
            r.error
        );
    }
    rows
}

/// Within 1 % of the plant's kiss point from the seventh shift on (six adapted shifts).
const KISS_TOLERANCE: f64 = 0.01;
const CONVERGED_BY: usize = 7;

#[test]
fn from_30_percent_low_and_high_the_kiss_belief_converges_on_the_plants_kiss_point() {
    let scene = scene();
    let truth = plant_kiss(&scene);
    assert_eq!(truth, 145_000.0);
    let report = study();
    assert_eq!(
        report.reference.len(),
        10,
        "the calibrated controller's shifts"
    );
    for r in &report.reference {
        assert_eq!(
            r.status,
            Status::Ok,
            "calibrated shift {}: {:?}",
            r.shift,
            r.error
        );
    }
    let d_cal = report.reference[9].delay_s();
    // The calibrated controller's torque phase begins a few ticks after its plan (the
    // feedforward lifts the pressure the hold margin's 5 kPa to the kiss point).
    assert!((0.0..=0.010).contains(&d_cal), "calibrated delay {d_cal} s");
    for (label, factor) in [("30 % low", 0.7), ("30 % high", 1.3)] {
        let rows = series(&report, label);
        assert_eq!(rows[0].values.kiss_Pa, factor * truth);
        let errors: Vec<f64> = rows
            .iter()
            .map(|r| (r.values.kiss_Pa - truth).abs() / truth)
            .collect();
        for (n, e) in errors.iter().enumerate().skip(CONVERGED_BY - 1) {
            assert!(
                *e <= KISS_TOLERANCE,
                "{label}: shift {}: kiss belief {} Pa, {:.2} % off",
                n + 1,
                rows[n].values.kiss_Pa,
                e * 100.0
            );
        }
        // Shift by shift towards it (the rate 0.5 halves the error), never overshooting by more
        // than the measurement's floor.
        for n in 1..CONVERGED_BY {
            assert!(
                errors[n] < 0.75 * errors[n - 1],
                "{label}: shift {}: {errors:?}",
                n + 1
            );
        }
        let first = rows[0].delay_s();
        let last = rows[9].delay_s();
        if factor < 1.0 {
            // Underfill: the hold sits 48.5 kPa short of the kiss point; the element engages
            // only once the feedforward has lifted it there.
            assert!(first > 0.040, "{label}: first delay {first} s");
        } else {
            // Overfill: the hold is above the kiss point, the element engages during the pulse.
            assert!(first < -0.050, "{label}: first delay {first} s");
            assert!(rows[0].early_engagement_s() > 0.050);
        }
        assert!(
            (last - d_cal).abs() <= 0.002,
            "{label}: last delay {last} s, calibrated {d_cal} s"
        );
        assert_eq!(rows[9].early_engagement_s(), 0.0);
        // The sprag off-going: no flare of the turbine in any shift.
        assert!(rows.iter().all(|r| r.flare_rad_s == 0.0));
    }
}

#[test]
fn the_adapted_shifts_jerk_and_energy_come_back_to_the_calibrated_controllers() {
    let report = study();
    // Shift n of a series against the calibrated controller's shift n: the same sensor noise.
    let (cal_first, cal) = (&report.reference[0].figures, &report.reference[9].figures);
    // Each shift saw other noise (the seed is the shift's number, set by path as an integer).
    assert_ne!(cal_first.jerk_shift, cal.jerk_shift);
    for label in ["30 % low", "30 % high", "30 % low, IP gain -20 %"] {
        let rows = series(&report, label);
        let (first, last) = (&rows[0].figures, &rows[9].figures);
        let off = |a: f64, b: f64| (a - b).abs() / b;
        // The closed loop keeps a 30 % kiss error's cost small (2-5 % of jerk, 2 % of energy);
        // the adaptation takes most of what there is away.
        assert!(
            off(first.jerk_shift, cal_first.jerk_shift) > 0.02,
            "{label}: the first shift is off the calibrated one: {} vs {}",
            first.jerk_shift,
            cal_first.jerk_shift
        );
        assert!(off(first.energy_shift_J, cal_first.energy_shift_J) > 0.015);
        assert!(
            off(last.jerk_shift, cal.jerk_shift) < 0.01
                && off(last.jerk_shift, cal.jerk_shift)
                    < 0.3 * off(first.jerk_shift, cal_first.jerk_shift),
            "{label}: jerk {} -> {} (calibrated {})",
            first.jerk_shift,
            last.jerk_shift,
            cal.jerk_shift
        );
        assert!(
            off(last.energy_shift_J, cal.energy_shift_J) < 0.005
                && off(last.energy_shift_J, cal.energy_shift_J)
                    < 0.3 * off(first.energy_shift_J, cal_first.energy_shift_J),
            "{label}: energy {} -> {} J (calibrated {})",
            first.energy_shift_J,
            last.energy_shift_J,
            cal.energy_shift_J
        );
    }
}

#[test]
fn the_inertia_phase_gain_converges_on_the_lever_ratio() {
    // The compound set's lever: clutch 2 drives the input carrier at 1.67 × the output.
    let scene = scene();
    let lever =
        shiftlab::scene::paths::get(&scene, &["couplings[compound_set].members[3][1]".into()])
            .unwrap()[0];
    assert_eq!(lever, 1.67);
    let report = study();
    // The calibrated controller's shifts measure it within 2 %.
    for r in &report.reference {
        let measured = r.measured_gains.1;
        assert!(
            (measured / lever - 1.0).abs() < 0.02,
            "shift {}: {measured}",
            r.shift
        );
    }
    let rows = series(&report, "30 % low, IP gain -20 %");
    assert!((rows[0].values.inertia_phase_gain - 0.8 * lever).abs() < 1e-12);
    // Held while the fill is being learnt (the gate), then towards the plant's gain.
    let gate_open = rows
        .iter()
        .position(|r| r.values.inertia_phase_gain != rows[0].values.inertia_phase_gain)
        .expect("the gain adapts");
    assert!(gate_open >= 3, "gain moved at shift {}", gate_open + 1);
    let g = rows[9].values.inertia_phase_gain;
    assert!((g / lever - 1.0).abs() < 0.03, "gain after ten shifts {g}");
    // The other series start at the lever and stay within 2 % of it.
    for label in ["30 % low", "30 % high"] {
        for r in series(&report, label) {
            let g = r.values.inertia_phase_gain;
            assert!(
                (g / lever - 1.0).abs() < 0.02,
                "{label} shift {}: {g}",
                r.shift
            );
        }
    }
}

#[test]
fn two_series_give_the_same_numbers_bit_for_bit() {
    let spec = load_adapt_spec(&root(SPEC)).unwrap();
    let (a, b) = (scratch("adapt", "det_a"), scratch("adapt", "det_b"));
    for dir in [&a, &b] {
        let report = run_adaptation(&App::new(), &scene(), &spec).unwrap();
        shiftlab::batch::adapt::write_csv(&dir.join("adaptation.csv"), &report).unwrap();
    }
    let (x, y) = (
        std::fs::read(a.join("adaptation.csv")).unwrap(),
        std::fs::read(b.join("adaptation.csv")).unwrap(),
    );
    assert!(x.len() > 1000);
    assert_eq!(x, y);
}

/// `shiftlab adapt SCENE --spec spec --out out extra...` through the CLI's library function.
fn adapt_cli(spec: &Path, out: &Path, extra: &[&str]) -> std::process::ExitCode {
    let scene = root(SCENE);
    let mut args = vec![
        "shiftlab",
        "adapt",
        scene.to_str().unwrap(),
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    shiftlab::cli::run(&App::new(), args)
}

fn spec_text(extra: &str) -> String {
    format!(
        "AdaptSpec(
            shifts: 3,
            kiss: (path: \"transmission.shifts[0].actuator.actuator_model.kiss_pressure_Pa\"),
            starts: [(label: \"low\", kiss_factor: 0.7)],
            {extra}
        )"
    )
}

#[test]
fn a_failing_run_is_a_row_and_the_series_goes_on() {
    let dir = scratch("adapt", "failing");
    let path = dir.join("spec.ron");
    // A kiss belief above the line pressure: the controller's spec no longer validates, so the
    // scene does not build; every run of the series fails, each recorded with its error.
    std::fs::write(&path, spec_text("reference: false")).unwrap();
    let mut spec = load_adapt_spec(&path).unwrap();
    spec.starts[0].kiss_factor = 10.0;
    let report = run_adaptation(&App::new(), &scene(), &spec).unwrap();
    assert_eq!(report.rows.len(), 3);
    assert_eq!(report.failed(), 3);
    for r in &report.rows {
        assert_eq!(r.status, Status::Failed);
        let e = r.error.as_deref().unwrap();
        assert!(e.contains("kiss_pressure_Pa"), "{e}");
        // The values stay as they were.
        assert_eq!(r.values.kiss_Pa, 1_450_000.0);
    }
    // Through the CLI: the rows are written, the exit is a failure (every run failed).
    let mut text = spec_text("reference: false");
    text = text.replace("kiss_factor: 0.7", "kiss_factor: 10.0");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let code = adapt_cli(&path, &out, &["--no-plots"]);
    assert_eq!(code, std::process::ExitCode::FAILURE);
    let csv = std::fs::read_to_string(out.join("adaptation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.contains(",failed,")), "{csv}");
}

#[test]
fn a_model_given_its_fill_time_does_not_adapt_the_kiss() {
    // With `fill_time_s` the model does not predict the fill's pressure (the hydraulic
    // actuator's piston fill): every run says so, and the belief stays where it started.
    let dir = scratch("adapt", "fill_time");
    let path = dir.join("spec.ron");
    std::fs::write(
        &path,
        spec_text(
            "set: [(path: \"transmission.shifts[0].actuator.actuator_model.fill_time_s\", \
             value: 0.059)], reference: false",
        ),
    )
    .unwrap();
    let spec = load_adapt_spec(&path).unwrap();
    let report = run_adaptation(&App::new(), &scene(), &spec).unwrap();
    assert_eq!(report.failed(), 3);
    for r in &report.rows {
        assert!(
            r.error.as_deref().unwrap().contains("fill_time_s"),
            "{:?}",
            r.error
        );
        assert_eq!(r.values.kiss_Pa, 0.7 * 145_000.0);
        assert!(r.figures.jerk_shift.is_finite(), "the run itself ran");
    }
}

#[test]
fn the_cli_writes_the_csv_and_the_convergence_plot() {
    let dir = scratch("adapt", "cli");
    let path = dir.join("spec.ron");
    std::fs::write(
        &path,
        spec_text("truth: \"parts[clutch2].kiss_pressure_Pa\""),
    )
    .unwrap();
    let out = dir.join("out");
    let code = adapt_cli(&path, &out, &[]);
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let csv = std::fs::read_to_string(out.join("adaptation.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header, shiftlab::batch::adapt::COLUMNS);
    // The calibrated controller's three shifts and the series' three.
    assert_eq!(csv.lines().count(), 7);
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .starts_with("calibrated,1,145000,145000,")
    );
    assert!(
        csv.lines()
            .nth(4)
            .unwrap()
            .starts_with("low,1,101500,145000,")
    );
    for f in ["adaptation.png", "adaptation.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn a_bad_spec_is_an_error_with_its_place() {
    let dir = scratch("adapt", "bad");
    let path = dir.join("spec.ron");
    // A misspelt field on line 3.
    std::fs::write(
        &path,
        "AdaptSpec(\n    shifts: 3,\n    kis: (path: \"x\"),\n    starts: [],\n)\n",
    )
    .unwrap();
    let e = load_adapt_spec(&path).unwrap_err();
    assert_eq!(e.line, 3, "{e}");
    assert!(e.column > 0, "{e}");
    assert!(e.file.ends_with("spec.ron"));
    // Values that parse but cannot run name their field.
    for (extra, field) in [("", "shifts: 0"), ("", "kiss_factor: -1"), ("", "rate: 2")] {
        let text = match field {
            "shifts: 0" => spec_text(extra).replace("shifts: 3", field),
            "kiss_factor: -1" => spec_text(extra).replace("kiss_factor: 0.7", field),
            _ => spec_text(extra).replace(
                "kiss_pressure_Pa\")",
                "kiss_pressure_Pa\", gains: (rate: 2))",
            ),
        };
        std::fs::write(&path, &text).unwrap();
        let e = load_adapt_spec(&path).unwrap_err();
        let name = field.split(':').next().unwrap();
        assert!(e.message.contains(name), "{field}: {e}");
        // At the line and column of the field in the file.
        let line = text.lines().position(|l| l.contains(name)).unwrap() + 1;
        let column = text.lines().nth(line - 1).unwrap().find(name).unwrap() + 1;
        assert_eq!((e.line, e.column), (line, column), "{field}: {e}");
    }
    // A path that does not lead into the scene stops the study before any run.
    std::fs::write(
        &path,
        spec_text("truth: \"parts[clutch9].kiss_pressure_Pa\""),
    )
    .unwrap();
    let spec: AdaptSpec = load_adapt_spec(&path).unwrap();
    let e = run_adaptation(&App::new(), &scene(), &spec).unwrap_err();
    assert!(e.contains("clutch9"), "{e}");
}

#[test]
fn the_feedforward_zero_follows_the_kiss_belief() {
    // The feedforward's zero-torque command is the controller's kiss belief, not the law's: a
    // belief 45 kPa low moves the whole command 45 kPa down.
    let law = WetClutchLaw {
        area_radius_faces_m3: 0.009452,
        mu1: 0.11,
        mu2_s_per_rad: 0.0002,
        mu_max: 0.14,
        mu_static: 0.13,
        kiss_pressure_pa: 145_000.0,
        pressure: ChannelId(0),
    };
    let command = |kiss: f64| -> Vec<f64> {
        let text = format!(
            "(channel: \"p\", fill: Rise(delay_s: 0.1, p0: 650000, tau_s: 0.3),
              sensor: (part: \"shaft\", moving_average: 1),
              torque_phase: (slope_Nm_per_s: -1000, pid: (kp: 0)),
              inertia_phase: (slope_Nm_per_s: 500, target_fraction: 0.7, pid: (kp: 0)),
              actuator_model: (time_constant_s: 0.45, kiss_pressure_Pa: {kiss}, line_pressure_Pa: 1140000),
              feedforward: (torque_phase_gain: -1.33, inertia_phase_gain: 1.67))"
        );
        let spec: UpshiftControlSpec = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(&text)
            .unwrap();
        spec.validate().unwrap();
        let mut c = UpshiftController::new(spec, 0.001).with_law(Box::new(law.clone()));
        (0..100)
            .map(|k| {
                let stage = if k < 50 {
                    ShiftStage::Torque
                } else {
                    ShiftStage::Inertia
                };
                c.tick(ControlInputs {
                    t_s: k as f64 * 0.001,
                    stage,
                    torque_Nm: 1000.0,
                    slip_rad_s: 100.0,
                    pressure_now_Pa: 145_000.0,
                    pressure_output_Pa: 145_000.0,
                })
                .pressure_Pa
                .unwrap()
            })
            .collect()
    };
    let (right, low) = (command(145_000.0), command(100_000.0));
    for (k, (a, b)) in right.iter().zip(&low).enumerate() {
        assert!((a - b - 45_000.0).abs() < 1e-6, "tick {k}: {a} vs {b}");
    }
    assert!(right.iter().any(|p| *p > 200_000.0), "the feedforward acts");
}
