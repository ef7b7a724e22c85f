//! Gain scheduling from a table: a scene names a gain table (RON, written by a calibration
//! sweep) and takes the values of its scheduled parameters from the entry nearest to the scene's
//! own load case (its throttle, grade, mass, ... at the table's load paths).
//!
//! The lookup happens when the scene is built, from the scenario's load: in these scenes the load
//! is constant over a run, so this equals a TCU that looks the gains up at the shift command from
//! the throttle and from its estimates of grade and mass (which it would get from the measured
//! output torque and acceleration). Values are taken from the nearest calibrated load case, not
//! interpolated: each entry is a set of gains that was run and scored as a whole.

use schemars::JsonSchema;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A scene's gain schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GainScheduleSpec {
    /// The gain table's file, relative to the scene file.
    pub table: PathBuf,
}

/// A gain table: for each load case (values at the `load_paths`), the values of the tuned
/// `parameter_paths`. A scene names it in `gain_schedule` to take its controller settings from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainTable {
    /// Where the table came from (sweep name, objective).
    #[serde(default)]
    pub source: String,
    /// Scene paths of the load-case axes (e.g. the throttle, the grade, the mass).
    pub load_paths: Vec<String>,
    /// Scene paths of the scheduled parameters.
    pub parameter_paths: Vec<String>,
    /// One entry per load case.
    pub entries: Vec<GainEntry>,
}

/// One load case of a gain table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainEntry {
    /// The load case, in `load_paths` order.
    pub load: Vec<f64>,
    /// The tuned values, in `parameter_paths` order.
    pub values: Vec<f64>,
    /// The cost reached.
    pub cost: f64,
}

impl GainTable {
    /// Checks that every entry has a value per path.
    pub fn check(&self) -> Result<(), String> {
        for (i, e) in self.entries.iter().enumerate() {
            if e.load.len() != self.load_paths.len() || e.values.len() != self.parameter_paths.len()
            {
                return Err(format!(
                    "entry {i} has {} load values and {} parameter values; expected {} and {}",
                    e.load.len(),
                    e.values.len(),
                    self.load_paths.len(),
                    self.parameter_paths.len()
                ));
            }
        }
        Ok(())
    }

    /// The values for `load`: from the nearest load case, each axis measured relative to the
    /// table's span on it (the grid's axes have different units). `None` for an empty table.
    pub fn lookup(&self, load: &[f64]) -> Option<&GainEntry> {
        let spans: Vec<f64> = (0..self.load_paths.len())
            .map(|k| {
                let (lo, hi) = self
                    .entries
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
                        (lo.min(e.load[k]), hi.max(e.load[k]))
                    });
                if hi > lo { hi - lo } else { 1.0 }
            })
            .collect();
        let distance = |e: &GainEntry| -> f64 {
            e.load
                .iter()
                .zip(load)
                .zip(&spans)
                .map(|((a, b), s)| ((a - b) / s).powi(2))
                .sum()
        };
        self.entries
            .iter()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
    }
}

/// Applies a scene's gain schedule: the scene with the scheduled parameters set from the table
/// entry nearest to its load case (unchanged without a schedule). `base` is the folder that
/// relative table paths start from.
pub fn apply(
    kinds: &std::sync::Arc<super::kinds::KindRegistry>,
    scene: &super::Scene,
    base: &Path,
) -> Result<Option<super::Scene>, String> {
    let Some(schedule) = &scene.gain_schedule else {
        return Ok(None);
    };
    let path = base.join(&schedule.table);
    let text = super::table_file::read(&path, "gain table")?;
    let table: GainTable =
        super::parse_ron(&path.display().to_string(), &text).map_err(|e| e.to_string())?;
    table
        .check()
        .map_err(|m| format!("{}: {m}", path.display()))?;
    let load = super::paths::get(scene, &table.load_paths)
        .map_err(|m| format!("{}: load path {m}", path.display()))?;
    let entry = table
        .lookup(&load)
        .ok_or_else(|| format!("{}: the table has no entries", path.display()))?;
    let assignments: Vec<(&str, f64)> = table
        .parameter_paths
        .iter()
        .map(String::as_str)
        .zip(entry.values.iter().copied())
        .collect();
    super::paths::set(kinds, scene, &assignments)
        .map(Some)
        .map_err(|m| format!("{}: {m}", path.display()))
}
