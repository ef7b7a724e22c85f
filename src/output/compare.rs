//! The open- vs closed-loop comparison of the thesis's Tables 4.1 and 4.2: jerk integral (eq. 4.1)
//! and clutch energy (eq. 4.2) per phase for several runs, each against the first, and the plots
//! of figs 4.4–4.8 (output torque with its references; jerk of every run on one axis).

use super::Summary;
use super::plots::{PlotError, Series, panel_chart};
use crate::record::Trace;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The rows of the table, in order: the thesis's three, then the settling window after the lock
/// that eq. 4.1 leaves out.
pub const PHASES: [(&str, &str); 4] = [
    ("torque_phase", "TP"),
    ("inertia_phase", "IP"),
    ("shift", "TP+IP"),
    ("after_lock", "0.5 s after lock"),
];

/// One run in a comparison.
pub struct Compared<'a> {
    /// Its name in the plots' legends.
    pub label: String,
    /// Its summary.
    pub summary: &'a Summary,
    /// Its trace (for the plots).
    pub trace: &'a Trace,
}

/// One cell group of the table: a run's figures in one phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Scene name.
    pub scene: String,
    /// Phase key (`torque_phase`, ...).
    pub phase: String,
    /// Jerk integral, m²/s⁵.
    pub jerk_m2_s5: f64,
    /// Change of the jerk against the first run, % (negative: less).
    pub jerk_change_pct: f64,
    /// Clutch energy, J.
    pub clutch_energy_j: f64,
    /// Change of the clutch energy against the first run, %.
    pub energy_change_pct: f64,
    /// Phase duration, s (for `shift`: the shift time, torque-phase start to lock).
    pub duration_s: f64,
}

/// Short legend names for scenes: what each name adds to the names' common prefix (`_` as
/// spaces), or the whole name where that is nothing.
pub fn short_labels(names: &[&str]) -> Vec<String> {
    let first = names.first().copied().unwrap_or("");
    let mut common = names
        .iter()
        .map(|n| {
            first
                .bytes()
                .zip(n.bytes())
                .take_while(|(a, b)| a == b)
                .count()
        })
        .min()
        .unwrap_or(0);
    while !first.is_char_boundary(common) {
        common -= 1;
    }
    names
        .iter()
        .map(|n| {
            let rest = n[common..].trim_matches('_').replace('_', " ");
            if rest.is_empty() { n.to_string() } else { rest }
        })
        .collect()
}

fn change_pct(value: f64, base: f64) -> f64 {
    100.0 * (value - base) / base
}

/// The table rows: for each phase, each run (the first is the baseline).
pub fn rows(runs: &[Compared]) -> Vec<Row> {
    let mut out = Vec::new();
    let figures = |s: &Summary, phase: &str| {
        s.phases
            .get(phase)
            .map_or((f64::NAN, f64::NAN, f64::NAN), |q| {
                (q.jerk_integral_m2_s5, q.clutch_energy_J, q.duration_s)
            })
    };
    for (phase, _) in PHASES {
        let Some(base) = runs.first().map(|r| figures(r.summary, phase)) else {
            return out;
        };
        for r in runs {
            let (jerk, energy, duration) = figures(r.summary, phase);
            out.push(Row {
                scene: r.summary.scene.clone(),
                phase: phase.to_string(),
                jerk_m2_s5: jerk,
                jerk_change_pct: change_pct(jerk, base.0),
                clutch_energy_j: energy,
                energy_change_pct: change_pct(energy, base.1),
                duration_s: duration,
            });
        }
    }
    out
}

fn cell(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "–".into()
    }
}

fn signed(v: f64) -> String {
    if v.is_finite() {
        format!("{v:+.1} %")
    } else {
        "–".into()
    }
}

/// The table as Markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| phase | scene | jerk integral, m²/s⁵ | change | clutch energy, kJ | change | duration, s |\n\
         |---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let label = PHASES
            .iter()
            .find(|(k, _)| *k == r.phase)
            .map_or(r.phase.as_str(), |(_, l)| l);
        let _ = writeln!(
            s,
            "| {label} | {} | {} | {} | {} | {} | {} |",
            r.scene,
            cell(r.jerk_m2_s5, 2),
            signed(r.jerk_change_pct),
            cell(r.clutch_energy_j / 1e3, 2),
            signed(r.energy_change_pct),
            cell(r.duration_s, 3),
        );
    }
    s
}

/// The table as CSV (numbers in full precision).
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "phase,scene,jerk_m2_s5,jerk_change_pct,clutch_energy_J,energy_change_pct,duration_s\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.phase,
            r.scene,
            r.jerk_m2_s5,
            r.jerk_change_pct,
            r.clutch_energy_j,
            r.energy_change_pct,
            r.duration_s
        );
    }
    s
}

/// Time window of the plots: from 0.3 s before the earliest torque-phase start to 0.7 s after
/// the latest lock, s.
fn window(runs: &[Compared]) -> Option<(f64, f64)> {
    let starts = runs
        .iter()
        .filter_map(|r| r.summary.phases.get("shift").map(|q| q.start_s));
    let ends = runs
        .iter()
        .filter_map(|r| r.summary.phases.get("shift").map(|q| q.end_s));
    let lo = starts.fold(f64::INFINITY, f64::min);
    let hi = ends.fold(f64::NEG_INFINITY, f64::max);
    (lo.is_finite() && hi.is_finite()).then_some((lo - 0.3, hi + 0.7))
}

/// A column of a trace cut to `window`, as (time, value) vectors.
fn cut(trace: &Trace, column: &str, (lo, hi): (f64, f64)) -> Option<(Vec<f64>, Vec<f64>)> {
    let t = trace.column("time_s")?;
    let y = trace.column(column)?;
    let (x, y): (Vec<f64>, Vec<f64>) = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= lo && **t <= hi)
        .map(|(t, y)| (*t, *y))
        .unzip();
    Some((x, y))
}

/// Writes `output_torque.png` (every run's output-shaft torque and the closed-loop runs'
/// references, figs 4.4 and 4.7) and `jerk.png` (every run's acceleration and jerk, figs 4.5, 4.6
/// and 4.8) into `dir`, each with its SVG beside it; returns the files. Run `i` has palette colour
/// `i` in every figure, its reference the same colour dashed.
pub fn write_plots(runs: &[Compared], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let Some(win) = window(runs) else {
        return Ok(Vec::new());
    };
    // (run index, label, time, values, dashed)
    type Cut = (usize, String, Vec<f64>, Vec<f64>, bool);
    let mut torque: Vec<Cut> = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        if let Some((x, y)) = cut(r.trace, "output_torque_Nm", win) {
            torque.push((i, r.label.clone(), x, y, false));
        }
        let reference = r
            .trace
            .names()
            .iter()
            .find(|n| n.ends_with("_torque_reference_Nm"))
            .cloned();
        if let Some(name) = reference
            && let Some((x, y)) = cut(r.trace, &name, win)
        {
            torque.push((i, format!("reference, {}", r.label), x, y, true));
        }
    }
    fn series(d: &[Cut]) -> Vec<Series<'_>> {
        d.iter()
            .map(|(i, label, x, y, dashed)| {
                let s = Series::line(label.clone(), x, y).with_colour(*i);
                if *dashed { s.with_dashes() } else { s }
            })
            .collect()
    }
    let column = |name: &str| -> Vec<Cut> {
        runs.iter()
            .enumerate()
            .filter_map(|(i, r)| {
                cut(r.trace, name, win).map(|(x, y)| (i, r.label.clone(), x, y, false))
            })
            .collect()
    };
    let mut written = panel_chart(
        &dir.join("output_torque.png"),
        "Output-shaft torque and its references",
        "time, s",
        &[("output-shaft torque, N·m", series(&torque))],
    )?;
    let (accel, jerk) = (column("accel_m_s2"), column("jerk_m_s3"));
    written.extend(panel_chart(
        &dir.join("jerk.png"),
        "Vehicle acceleration and jerk",
        "time, s",
        &[
            ("acceleration, m/s²", series(&accel)),
            ("jerk, m/s³", series(&jerk)),
        ],
    )?);
    Ok(written)
}
