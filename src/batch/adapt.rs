//! Shift-to-shift adaptation runs (issue 15 item 4): a series of runs of one closed-loop scene,
//! one adapted 1-2 shift per run, as a production TCU adapts once per shift. Each run's scene
//! gets the controller's current adaptive values (set by path, as a sweep sets its parameters);
//! after the run the controller's observation of its shift ([`ShiftObservation`]) updates them
//! through the law of [`crate::control::adaptation`], and the next run uses them.
//!
//! The spec (RON) names the paths of the adaptive values, the learning rates, the number of
//! shifts and the series' starting points (the kiss belief 30 % low and 30 % high, say):
//!
//! ```ron
//! AdaptSpec(
//!     name: "lag_noise",
//!     shifts: 10,
//!     kiss: (path: "transmission.shifts[0].actuator.actuator_model.kiss_pressure_Pa"),
//!     feedforward: (
//!         inertia_phase_gain: "transmission.shifts[0].actuator.feedforward.inertia_phase_gain",
//!     ),
//!     truth: "parts[clutch2].kiss_pressure_Pa",
//!     starts: [(label: "30 % low", kiss_factor: 0.7), (label: "30 % high", kiss_factor: 1.3)],
//! )
//! ```
//!
//! (`calibration/adaptation_lag_noise.ron` is the study of docs/adaptation.md.)
//!
//! A run that fails (the scene does not build after the values are set, the solver stops, the
//! shift shows no onset) is a row with its error; the values stay as they were for the next.

#![allow(non_snake_case)] // field names carry their units

use super::results::{Figures, Status, csv_field, status_name};
use super::spec::Setting;
use crate::App;
use crate::control::adaptation::{
    FeedforwardGains, KissGains, feedforward_ratio, kiss_step, next_gain, torque_gain_estimate,
};
use crate::control::torque_sensor::TorqueSensorControl;
use crate::control::upshift::ShiftObservation;
use crate::output::plots::{PlotError, Series, panel_chart};
use crate::scene::Scene;
use crate::sim::Simulation;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// An adaptation study over one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptSpec {
    /// Name (for the plot's title).
    #[serde(default)]
    pub name: String,
    /// Shifts (runs) per series, >= 1.
    pub shifts: usize,
    /// Fixed settings applied to every run first (as a sweep's `set`).
    #[serde(default)]
    pub set: Vec<Setting>,
    /// The kiss-pressure belief: its path and learning rate.
    pub kiss: KissAdaptation,
    /// The feedforward gains' paths and learning rate; `None`: not adapted.
    #[serde(default)]
    pub feedforward: Option<FeedforwardAdaptation>,
    /// Path of the plant's true kiss pressure (in the command's terms), for the CSV and the
    /// plot (the adaptation never reads it).
    #[serde(default)]
    pub truth: Option<String>,
    /// A path set to the shift's number (1, 2, …) in each run of a series, e.g. the torque
    /// sensor's noise seed, so that each shift sees other noise, as a car's shifts do (the
    /// calibrated reference's shift n sees the same as every series' shift n). `None`: every
    /// run alike.
    #[serde(default)]
    pub shift_number_path: Option<String>,
    /// The series: each starts from the scene's values times its factors.
    pub starts: Vec<Start>,
    /// Also run the scene as it is, shift by shift without adapting (the calibrated
    /// controller: the reference its shift quality is drawn against), as the series `calibrated`.
    #[serde(default = "yes")]
    pub reference: bool,
}

fn yes() -> bool {
    true
}

fn one() -> f64 {
    1.0
}

/// The kiss belief's path and gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KissAdaptation {
    /// Path of the controller's kiss pressure, e.g.
    /// `transmission.shifts[0].actuator.actuator_model.kiss_pressure_Pa`.
    pub path: String,
    /// Learning rate and step limit.
    #[serde(default)]
    pub gains: KissGains,
}

/// The feedforward gains' paths and gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedforwardAdaptation {
    /// Path of the torque phase's torque gain (`feedforward.torque_phase_gain`); `None`: kept.
    #[serde(default)]
    pub torque_phase_gain: Option<String>,
    /// Path of the inertia phase's torque gain; `None`: kept.
    #[serde(default)]
    pub inertia_phase_gain: Option<String>,
    /// Learning rate, gate and ratio limit.
    #[serde(default)]
    pub gains: FeedforwardGains,
}

/// Where a series starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Legend and CSV name.
    pub label: String,
    /// Initial kiss belief as a factor on the scene's (0.7: 30 % low).
    #[serde(default = "one")]
    pub kiss_factor: f64,
    /// Initial feedforward gains as a factor on the scene's.
    #[serde(default = "one")]
    pub gain_factor: f64,
}

impl AdaptSpec {
    /// Checks what parses but cannot run; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        self.check().map_err(|(_, m)| m)
    }

    /// [`AdaptSpec::validate`] with where: the failing field's path in the spec
    /// (`starts[1].kiss_factor`, `kiss.gains.rate`) and the message.
    pub fn check(&self) -> Result<(), (String, String)> {
        let at = |path: &str, m: String| (path.to_string(), m);
        if self.shifts == 0 {
            return Err(at("shifts", "shifts must be >= 1".into()));
        }
        if self.shifts > 10_000 {
            return Err(at(
                "shifts",
                format!("shifts: {} is more than 10000", self.shifts),
            ));
        }
        // The gains' messages start with their field (`kiss.rate must ...`): the path is that
        // field under `gains`.
        let in_gains = |m: String| {
            let field = m.split_whitespace().next().unwrap_or_default();
            let path = match field.split_once('.') {
                Some((head, leaf)) => format!("{head}.gains.{leaf}"),
                None => field.to_string(),
            };
            (path, m)
        };
        self.kiss.gains.validate().map_err(in_gains)?;
        if let Some(f) = &self.feedforward {
            f.gains.validate().map_err(in_gains)?;
            if f.torque_phase_gain.is_none() && f.inertia_phase_gain.is_none() {
                return Err(at(
                    "feedforward",
                    "feedforward: name torque_phase_gain or inertia_phase_gain (or leave \
                     feedforward out)"
                        .into(),
                ));
            }
        }
        if self.starts.is_empty() {
            return Err(at("starts", "starts: name at least one series".into()));
        }
        for (k, s) in self.starts.iter().enumerate() {
            for (name, v) in [
                ("kiss_factor", s.kiss_factor),
                ("gain_factor", s.gain_factor),
            ] {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(at(
                        &format!("starts[{k}].{name}"),
                        format!(
                            "starts[{k}] ({}): {name} must be finite and > 0, got {v}",
                            s.label
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Every scene path the spec names.
    pub fn paths(&self) -> Vec<&str> {
        let mut p: Vec<&str> = self.set.iter().map(|s| s.path.as_str()).collect();
        p.push(&self.kiss.path);
        if let Some(f) = &self.feedforward {
            p.extend(f.torque_phase_gain.as_deref());
            p.extend(f.inertia_phase_gain.as_deref());
        }
        p.extend(self.truth.as_deref());
        p.extend(self.shift_number_path.as_deref());
        p
    }
}

/// Reads an adaptation spec; a parse error carries file, line and column, a bad value the field.
pub fn load_adapt_spec(path: &Path) -> Result<AdaptSpec, crate::scene::SceneError> {
    use crate::scene::error::{SourceMap, Step};
    let spec: AdaptSpec = crate::scene::read_ron(path, "adaptation spec")?;
    let Err((field, message)) = spec.check() else {
        return Ok(spec);
    };
    // At the field's place in the file (or the deepest part of its path written there).
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path).unwrap_or_default();
    let steps: Vec<Step> = field
        .split(['.', '['])
        .map(|s| match s.strip_suffix(']').map(str::parse::<usize>) {
            Some(Ok(i)) => Step::Index(i),
            _ => Step::Field(s),
        })
        .collect();
    Err(SourceMap::new(&file, &source).error_path(&steps, &field, message))
}

/// The controller's adaptive values in one shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveValues {
    /// Kiss-pressure belief, Pa.
    pub kiss_Pa: f64,
    /// Torque-phase torque gain of the feedforward (NaN where not adapted).
    pub torque_phase_gain: f64,
    /// Inertia-phase torque gain of the feedforward (NaN where not adapted).
    pub inertia_phase_gain: f64,
}

/// One shift of a series: the values it ran with, what was measured, its quality.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptRow {
    /// The series' label.
    pub series: String,
    /// Shift number in the series, from 1.
    pub shift: usize,
    /// The values the shift ran with.
    pub values: AdaptiveValues,
    /// The plant's true kiss pressure, Pa (NaN without `truth`).
    pub true_kiss_Pa: f64,
    /// The controller's observation (None: the run failed before one).
    pub observation: Option<ShiftObservation>,
    /// The kiss point as measured (the model's pressure at the onset), Pa.
    pub kiss_estimate_Pa: f64,
    /// Torque-phase and inertia-phase feedforward ratios (1 + PID correction / feedforward).
    pub ratios: (f64, f64),
    /// Torque-phase and inertia-phase torque gains measured (`Σxy/Σx²`).
    pub measured_gains: (f64, f64),
    /// Largest flare of the turbine over its old-gear speed, rad/s (NaN where it does not apply).
    pub flare_rad_s: f64,
    /// Largest tie-up torque, N·m (NaN where it does not apply: an off-going one-way clutch).
    pub tieup_Nm: f64,
    /// The run's shift figures.
    pub figures: Figures,
    /// How the run ended.
    pub status: Status,
    /// Why it failed.
    pub error: Option<String>,
}

impl AdaptRow {
    /// Onset minus planned torque-phase start, s (NaN without onset).
    pub fn delay_s(&self) -> f64 {
        self.observation.map_or(f64::NAN, |o| o.delay_s())
    }

    /// How long before the planned torque phase the element engaged (the fill's overfill,
    /// tie-up-like), s; 0 when it engaged on time or late.
    pub fn early_engagement_s(&self) -> f64 {
        (-self.delay_s()).max(0.0)
    }
}

/// Everything an adaptation study produced.
#[derive(Debug, Clone)]
pub struct AdaptReport {
    /// The calibrated controller's shifts (the scene as it is, not adapted), if asked for.
    pub reference: Vec<AdaptRow>,
    /// The series' rows, series after series, shift by shift.
    pub rows: Vec<AdaptRow>,
}

impl AdaptReport {
    /// The rows of runs that failed.
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| r.status != Status::Ok).count()
    }
}

/// Runs the study: the reference run, then each series of `spec.shifts` adapted shifts. Errors
/// only for a spec whose paths do not fit the scene; a failing run is a row.
pub fn run_adaptation(app: &App, base: &Scene, spec: &AdaptSpec) -> Result<AdaptReport, String> {
    spec.validate()?;
    crate::scene::paths::check_paths(base, spec.paths())?;
    let base = crate::scene::paths::set(
        app.kinds(),
        base,
        &spec
            .set
            .iter()
            .map(|s| (s.path.as_str(), s.value))
            .collect::<Vec<_>>(),
    )?;
    let get = |path: &str| -> Result<f64, String> {
        crate::scene::paths::get(&base, &[path.to_string()]).map(|v| v[0])
    };
    let kiss0 = get(&spec.kiss.path)?;
    let ff = spec.feedforward.as_ref();
    let tp0 = match ff.and_then(|f| f.torque_phase_gain.as_deref()) {
        Some(p) => get(p)?,
        None => f64::NAN,
    };
    let ip0 = match ff.and_then(|f| f.inertia_phase_gain.as_deref()) {
        Some(p) => get(p)?,
        None => f64::NAN,
    };
    let truth = match spec.truth.as_deref() {
        Some(p) => get(p)?,
        None => f64::NAN,
    };
    let calibrated = AdaptiveValues {
        kiss_Pa: kiss0,
        torque_phase_gain: tp0,
        inertia_phase_gain: ip0,
    };
    let mut reference = Vec::new();
    if spec.reference {
        for n in 1..=spec.shifts {
            // Without a per-shift path every run is alike: run one and repeat it.
            let row = match (&spec.shift_number_path, reference.first()) {
                (None, Some(first)) => AdaptRow {
                    shift: n,
                    ..AdaptRow::clone(first)
                },
                _ => run_one(app, &base, spec, "calibrated", n, calibrated, truth),
            };
            reference.push(row);
        }
    }
    let mut rows = Vec::new();
    for start in &spec.starts {
        let mut v = AdaptiveValues {
            kiss_Pa: kiss0 * start.kiss_factor,
            torque_phase_gain: tp0 * start.gain_factor,
            inertia_phase_gain: ip0 * start.gain_factor,
        };
        for n in 1..=spec.shifts {
            let row = run_one(app, &base, spec, &start.label, n, v, truth);
            v = next_values(spec, v, &row);
            rows.push(row);
        }
    }
    Ok(AdaptReport { reference, rows })
}

/// The values after a shift: the law of [`crate::control::adaptation`] on its observation; the
/// same values after a failed run.
pub fn next_values(spec: &AdaptSpec, v: AdaptiveValues, row: &AdaptRow) -> AdaptiveValues {
    let Some(o) = row.observation.filter(|_| row.status == Status::Ok) else {
        return v;
    };
    let Some(step) = kiss_step(&o, &spec.kiss.gains) else {
        return v;
    };
    let mut next = v;
    next.kiss_Pa = v.kiss_Pa + step.step_Pa;
    if let Some(f) = &spec.feedforward {
        let g = &f.gains;
        if f.torque_phase_gain.is_some() {
            next.torque_phase_gain = next_gain(
                v.torque_phase_gain,
                torque_gain_estimate(&o.torque_phase),
                step.error_Pa,
                g,
            );
        }
        if f.inertia_phase_gain.is_some() {
            next.inertia_phase_gain = next_gain(
                v.inertia_phase_gain,
                torque_gain_estimate(&o.inertia_phase),
                step.error_Pa,
                g,
            );
        }
    }
    next
}

/// One run with `values`; never panics.
fn run_one(
    app: &App,
    base: &Scene,
    spec: &AdaptSpec,
    series: &str,
    shift: usize,
    values: AdaptiveValues,
    truth: f64,
) -> AdaptRow {
    let mut row = AdaptRow {
        series: series.to_string(),
        shift,
        values,
        true_kiss_Pa: truth,
        observation: None,
        kiss_estimate_Pa: f64::NAN,
        ratios: (f64::NAN, f64::NAN),
        measured_gains: (f64::NAN, f64::NAN),
        flare_rad_s: f64::NAN,
        tieup_Nm: f64::NAN,
        figures: Figures::missing(),
        status: Status::Failed,
        error: None,
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_body(app, base, spec, values, &mut row)
    }));
    match outcome {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            row.status = Status::Failed;
            row.error = Some(e);
        }
        Err(panic) => {
            row.status = Status::Panicked;
            row.error = Some(super::runner::panic_message(panic.as_ref()));
        }
    }
    row
}

fn run_body(
    app: &App,
    base: &Scene,
    spec: &AdaptSpec,
    v: AdaptiveValues,
    row: &mut AdaptRow,
) -> Result<(), String> {
    let mut assignments: Vec<(&str, f64)> = vec![(spec.kiss.path.as_str(), v.kiss_Pa)];
    if let Some(p) = spec.shift_number_path.as_deref() {
        assignments.push((p, row.shift as f64));
    }
    if let Some(f) = &spec.feedforward {
        if let Some(p) = f.torque_phase_gain.as_deref() {
            assignments.push((p, v.torque_phase_gain));
        }
        if let Some(p) = f.inertia_phase_gain.as_deref() {
            assignments.push((p, v.inertia_phase_gain));
        }
    }
    let scene = crate::scene::paths::set(app.kinds(), base, &assignments)?;
    let loaded = app.rebuild(&scene).map_err(|e| e.to_string())?;
    let scene = loaded.scene;
    let mut result = Simulation::new(loaded.resolved).without_trace().run();
    let observation = {
        let mut q = result.world.query::<&TorqueSensorControl>();
        q.iter(&result.world)
            .find_map(|c| c.controller.observations().first().copied())
    };
    let mut summary = app.summary(&scene, &result);
    summary.score_shift(0);
    row.figures = Figures::from_summary(&summary);
    row.flare_rad_s = summary
        .shifts
        .first()
        .and_then(|s| s.flare_rad_s)
        .unwrap_or(f64::NAN);
    row.tieup_Nm = summary
        .shifts
        .first()
        .and_then(|s| s.tieup_Nm)
        .unwrap_or(f64::NAN);
    row.observation = observation;
    if let Some(e) = result.error.take() {
        return Err(e);
    }
    let o = observation.ok_or_else(|| {
        "the run has no fill-controlled shift (a TorqueSensor actuator with fill_control)"
            .to_string()
    })?;
    if !o.model_predicts_fill {
        return Err(
            "the controller's actuator model is given its fill time (fill_time_s), not \
                    a lag whose fill it predicts: its pressure at the onset is no measure of \
                    the kiss point, so the kiss cannot adapt here (docs/adaptation.md)"
                .into(),
        );
    }
    let step = kiss_step(&o, &spec.kiss.gains)
        .ok_or_else(|| "the on-coming element never carried torque in this shift".to_string())?;
    row.kiss_estimate_Pa = step.estimate_Pa;
    row.ratios = (
        feedforward_ratio(&o.torque_phase).unwrap_or(f64::NAN),
        feedforward_ratio(&o.inertia_phase).unwrap_or(f64::NAN),
    );
    row.measured_gains = (
        torque_gain_estimate(&o.torque_phase).unwrap_or(f64::NAN),
        torque_gain_estimate(&o.inertia_phase).unwrap_or(f64::NAN),
    );
    row.status = Status::Ok;
    Ok(())
}

/// The CSV columns, in [`write_csv`]'s order.
pub const COLUMNS: [&str; 24] = [
    "series",
    "shift",
    "kiss_belief_Pa",
    "true_kiss_Pa",
    "fill_time_s",
    "torque_phase_gain",
    "inertia_phase_gain",
    "planned_torque_phase_s",
    "onset_s",
    "delay_s",
    "kiss_estimate_Pa",
    "early_engagement_s",
    "flare_rad_s",
    "tieup_Nm",
    "tp_feedforward_ratio",
    "ip_feedforward_ratio",
    "tp_measured_gain",
    "ip_measured_gain",
    "jerk_shift_m2_s5",
    "jerk_after_lock_m2_s5",
    "energy_shift_J",
    "shift_time_s",
    "status",
    "error",
];

/// Writes `adaptation.csv`: the calibrated controller's shifts first, then every series'.
pub fn write_csv(path: &Path, report: &AdaptReport) -> std::io::Result<()> {
    crate::output::write_atomically(path, |out| {
        writeln!(out, "{}", COLUMNS.join(","))?;
        for r in report.reference.iter().chain(&report.rows) {
            let o = r.observation;
            let f = |g: fn(&ShiftObservation) -> f64| o.as_ref().map_or(f64::NAN, g);
            let numbers = [
                r.values.kiss_Pa,
                r.true_kiss_Pa,
                f(|o| o.fill_time_s),
                r.values.torque_phase_gain,
                r.values.inertia_phase_gain,
                f(|o| o.planned_torque_phase_s),
                f(|o| o.onset_s),
                r.delay_s(),
                r.kiss_estimate_Pa,
                r.early_engagement_s(),
                r.flare_rad_s,
                r.tieup_Nm,
                r.ratios.0,
                r.ratios.1,
                r.measured_gains.0,
                r.measured_gains.1,
                r.figures.jerk_shift,
                r.figures.jerk_after_lock,
                r.figures.energy_shift_J,
                r.figures.shift_time_s,
            ];
            write!(out, "{},{}", csv_field(&r.series), r.shift)?;
            for x in numbers {
                write!(out, ",{x}")?;
            }
            writeln!(
                out,
                ",{},{}",
                status_name(r.status),
                csv_field(r.error.as_deref().unwrap_or(""))
            )?;
        }
        Ok(())
    })
}

/// Writes `adaptation.png` (and `.svg`) into `dir`: per series, shift by shift, the kiss belief
/// against the true kiss point, the measured delay to the torque phase, and the shift's jerk and
/// clutch energy against the calibrated controller's; returns the files.
pub fn write_plot(
    dir: &Path,
    spec: &AdaptSpec,
    report: &AdaptReport,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut labels: Vec<&str> = Vec::new();
    for r in &report.rows {
        if !labels.contains(&r.series.as_str()) {
            labels.push(&r.series);
        }
    }
    type Columns = (Vec<f64>, [Vec<f64>; 4]);
    let columns: Vec<Columns> = labels
        .iter()
        .map(|l| {
            let rows: Vec<&AdaptRow> = report.rows.iter().filter(|r| r.series == *l).collect();
            let x = rows.iter().map(|r| r.shift as f64).collect();
            let y = [
                rows.iter().map(|r| r.values.kiss_Pa / 1e3).collect(),
                rows.iter().map(|r| r.delay_s() * 1e3).collect(),
                rows.iter().map(|r| r.figures.jerk_shift).collect(),
                rows.iter()
                    .map(|r| r.figures.energy_shift_J / 1e3)
                    .collect(),
            ];
            (x, y)
        })
        .collect();
    let n = spec.shifts as f64;
    let span = vec![1.0, n];
    let truth = report
        .rows
        .first()
        .map_or(f64::NAN, |r| r.true_kiss_Pa / 1e3);
    let truth_line = vec![truth, truth];
    let ref_x: Vec<f64> = report.reference.iter().map(|r| r.shift as f64).collect();
    let refs = |f: fn(&AdaptRow) -> f64| report.reference.iter().map(f).collect::<Vec<f64>>();
    let ref_delay = refs(|r| r.delay_s() * 1e3);
    let ref_jerk = refs(|r| r.figures.jerk_shift);
    let ref_energy = refs(|r| r.figures.energy_shift_J / 1e3);
    // The same labels in every panel, so that the legend names each series once: the dashed
    // reference is the plant's true kiss point in the first panel, the calibrated controller's
    // shifts (the scene as it is, the same noise shift by shift) in the others.
    let mut panels: Vec<(&str, Vec<Series>)> = vec![
        ("kiss belief, kPa", vec![]),
        ("delay, ms", vec![]),
        ("TP+IP jerk, m²/s⁵", vec![]),
        ("clutch energy, kJ", vec![]),
    ];
    for (k, (label, (x, y))) in labels.iter().zip(&columns).enumerate() {
        for (p, ys) in panels.iter_mut().zip(y) {
            p.1.push(Series::line(label.to_string(), x, ys).with_colour(k));
        }
    }
    let c = labels.len();
    let reference_label = "true kiss / calibrated";
    panels[0].1.push(
        Series::line(reference_label, &span, &truth_line)
            .with_colour(c)
            .with_dashes(),
    );
    for (p, r) in panels[1..]
        .iter_mut()
        .zip([&ref_delay, &ref_jerk, &ref_energy])
    {
        p.1.push(
            Series::line(reference_label, &ref_x, r)
                .with_colour(c)
                .with_dashes(),
        );
    }
    let title = if spec.name.is_empty() {
        "Shift-to-shift adaptation".to_string()
    } else {
        format!("Shift-to-shift adaptation: {}", spec.name)
    };
    panel_chart(&dir.join("adaptation.png"), &title, "shift", &panels)
}
