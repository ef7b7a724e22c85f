//! One row per case: its id, parameters, status and figures; written as JSON lines while a sweep
//! runs (the journal, which a resumed sweep reads back) and as `results.csv` at the end.

use crate::output::Summary;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// JSON has no NaN: serde_json writes it as `null`, and this reads `null` back as NaN, so that
/// a failed case's journal line survives a resume.
fn nan() -> f64 {
    f64::NAN
}

fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The figures of one case (NaN where a case has no shift or failed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)] // names carry their units
pub struct Figures {
    /// Shift command time, s.
    #[serde(deserialize_with = "nan_if_null")]
    pub command_s: f64,
    /// Torque-phase duration, s.
    #[serde(deserialize_with = "nan_if_null")]
    pub torque_phase_s: f64,
    /// Inertia-phase duration, s.
    #[serde(deserialize_with = "nan_if_null")]
    pub inertia_phase_s: f64,
    /// Shift time: torque-phase start to lock, s.
    #[serde(deserialize_with = "nan_if_null")]
    pub shift_time_s: f64,
    /// Jerk integral in the torque phase, m²/s⁵ (eq. 4.1).
    #[serde(deserialize_with = "nan_if_null")]
    pub jerk_tp: f64,
    /// Jerk integral in the inertia phase, m²/s⁵.
    #[serde(deserialize_with = "nan_if_null")]
    pub jerk_ip: f64,
    /// Jerk integral over both, m²/s⁵.
    #[serde(deserialize_with = "nan_if_null")]
    pub jerk_shift: f64,
    /// Jerk integral over the settling window after the lock, m²/s⁵.
    #[serde(deserialize_with = "nan_if_null", default = "nan")]
    pub jerk_after_lock: f64,
    /// Clutch energy in the torque phase, J (eq. 4.2).
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_tp_J: f64,
    /// Clutch energy in the inertia phase, J.
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_ip_J: f64,
    /// Clutch energy over both, J.
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_shift_J: f64,
    /// Peak-to-peak acceleration over the shift, m/s².
    #[serde(deserialize_with = "nan_if_null")]
    pub accel_p2p_m_s2: f64,
    /// Relative residual of the energy balance.
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_residual: f64,
}

impl Figures {
    /// The figures of a run's summary: of its scored shift (see [`Summary::score_shift`]).
    pub fn from_summary(s: &Summary) -> Self {
        let get = |phase: &str, f: fn(&crate::metrics::PhaseQuality) -> f64| {
            s.phases.get(phase).map_or(f64::NAN, f)
        };
        Figures {
            command_s: s.scored().map_or(f64::NAN, |c| c.command_s),
            torque_phase_s: get("torque_phase", |p| p.duration_s),
            inertia_phase_s: get("inertia_phase", |p| p.duration_s),
            shift_time_s: get("shift", |p| p.duration_s),
            jerk_tp: get("torque_phase", |p| p.jerk_integral_m2_s5),
            jerk_ip: get("inertia_phase", |p| p.jerk_integral_m2_s5),
            jerk_shift: get("shift", |p| p.jerk_integral_m2_s5),
            jerk_after_lock: get("after_lock", |p| p.jerk_integral_m2_s5),
            energy_tp_J: get("torque_phase", |p| p.clutch_energy_J),
            energy_ip_J: get("inertia_phase", |p| p.clutch_energy_J),
            energy_shift_J: get("shift", |p| p.clutch_energy_J),
            accel_p2p_m_s2: get("shift", |p| p.accel_peak_to_peak_m_s2),
            energy_residual: s.energy_balance.relative_residual,
        }
    }

    /// Every figure as NaN (a failed case).
    pub fn missing() -> Self {
        let n = f64::NAN;
        Figures {
            command_s: n,
            torque_phase_s: n,
            inertia_phase_s: n,
            shift_time_s: n,
            jerk_tp: n,
            jerk_ip: n,
            jerk_shift: n,
            jerk_after_lock: n,
            energy_tp_J: n,
            energy_ip_J: n,
            energy_shift_J: n,
            accel_p2p_m_s2: n,
            energy_residual: n,
        }
    }

    /// Column names, in `values` order.
    pub const COLUMNS: [&'static str; 13] = [
        "command_s",
        "torque_phase_s",
        "inertia_phase_s",
        "shift_time_s",
        "jerk_tp_m2_s5",
        "jerk_ip_m2_s5",
        "jerk_shift_m2_s5",
        "jerk_after_lock_m2_s5",
        "energy_tp_J",
        "energy_ip_J",
        "energy_shift_J",
        "accel_p2p_m_s2",
        "energy_residual",
    ];

    /// The figures in column order.
    pub fn values(&self) -> [f64; 13] {
        [
            self.command_s,
            self.torque_phase_s,
            self.inertia_phase_s,
            self.shift_time_s,
            self.jerk_tp,
            self.jerk_ip,
            self.jerk_shift,
            self.jerk_after_lock,
            self.energy_tp_J,
            self.energy_ip_J,
            self.energy_shift_J,
            self.accel_p2p_m_s2,
            self.energy_residual,
        ]
    }
}

/// Status of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Ran to the end.
    Ok,
    /// The parameters made no valid scene, or the run stopped on a solver error.
    Failed,
    /// The case panicked (caught; the sweep went on).
    Panicked,
}

/// One case's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Case id.
    pub id: usize,
    /// Parameter values, in the spec's order.
    pub params: Vec<f64>,
    /// How it ended.
    pub status: Status,
    /// The error, for a failed or panicked case.
    pub error: Option<String>,
    /// Its figures.
    pub figures: Figures,
}

/// Reads the journal lines of a sweep folder (a cut-off last line is ignored).
pub fn read_journal(path: &Path) -> Vec<CaseResult> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    text.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// A CSV field: quoted (inner quotes doubled) where it holds a comma, a quote or a newline.
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes `results.csv`: rows sorted by id, one column per parameter then the figures; written
/// to a temporary file and renamed, so a reader never sees half a file.
pub fn write_csv(
    path: &Path,
    parameter_columns: &[String],
    rows: &[CaseResult],
) -> std::io::Result<()> {
    let sorted = sorted_rows(rows);
    write_csv_rows(path, parameter_columns, sorted.into_iter().cloned().map(Ok))
}

/// Writes `results.csv` from a journal without holding its rows: the first line of each case
/// in `keep`, sorted by id. Memory grows with the number of cases by a few words each, not by
/// their rows.
pub fn write_csv_from_journal(
    journal: &Path,
    keep: impl Fn(usize) -> bool,
    path: &Path,
    parameter_columns: &[String],
) -> std::io::Result<()> {
    write_csv_rows(path, parameter_columns, journal_rows(journal, keep)?)
}

/// The rows of a journal one at a time, without holding them: the first complete line of each
/// case in `keep`, sorted by id. The journal is read once to find where each kept case's line
/// starts, then each line is read again where it is, in id order.
pub fn journal_rows(
    journal: &Path,
    keep: impl Fn(usize) -> bool,
) -> std::io::Result<impl Iterator<Item = std::io::Result<CaseResult>>> {
    use std::io::{BufRead, Read, Seek};
    // Pass 1: where each kept case's line starts.
    let mut index: Vec<(usize, u64, usize)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    {
        let mut reader = std::io::BufReader::new(std::fs::File::open(journal)?);
        let mut line = String::new();
        let mut offset = 0u64;
        loop {
            line.clear();
            let n = reader.read_line(&mut line)?;
            if n == 0 {
                break;
            }
            #[derive(Deserialize)]
            struct IdOnly {
                id: usize,
            }
            if let Ok(r) = serde_json::from_str::<IdOnly>(&line)
                && keep(r.id)
                && seen.insert(r.id)
                && serde_json::from_str::<CaseResult>(&line).is_ok()
            {
                index.push((r.id, offset, n));
            }
            offset += n as u64;
        }
    }
    index.sort_by_key(|e| e.0);
    // Pass 2: read each line again where it is, in id order.
    let mut file = std::fs::File::open(journal)?;
    Ok(index.into_iter().map(move |(_, offset, n)| {
        file.seek(std::io::SeekFrom::Start(offset))?;
        let mut buf = vec![0; n];
        file.read_exact(&mut buf)?;
        serde_json::from_slice::<CaseResult>(&buf).map_err(std::io::Error::other)
    }))
}

/// The rows of `rows` sorted by id, the first of each id kept (what `write_csv` writes).
pub fn sorted_rows(rows: &[CaseResult]) -> Vec<&CaseResult> {
    let mut sorted: Vec<&CaseResult> = rows.iter().collect();
    sorted.sort_by_key(|r| r.id);
    sorted.dedup_by_key(|r| r.id);
    sorted
}

/// A status as written in the results files: `ok`, `failed` or `panicked`.
pub fn status_name(status: Status) -> String {
    serde_json::to_value(status)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

fn write_csv_rows(
    path: &Path,
    parameter_columns: &[String],
    rows: impl Iterator<Item = std::io::Result<CaseResult>>,
) -> std::io::Result<()> {
    crate::output::write_atomically_synced(path, |out| {
        write!(out, "id")?;
        for c in parameter_columns {
            write!(out, ",{}", csv_field(c))?;
        }
        for c in Figures::COLUMNS {
            write!(out, ",{c}")?;
        }
        writeln!(out, ",status,error")?;
        for r in rows {
            let r = r?;
            write!(out, "{}", r.id)?;
            for v in &r.params {
                write!(out, ",{v}")?;
            }
            for v in r.figures.values() {
                write!(out, ",{v}")?;
            }
            let status = status_name(r.status);
            writeln!(
                out,
                ",{status},{}",
                csv_field(r.error.as_deref().unwrap_or(""))
            )?;
        }
        Ok(())
    })
}
