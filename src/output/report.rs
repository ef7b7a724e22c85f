//! What a run's outputs are made of: summary sections and plots, registered by the core and by
//! plugins alike ([`crate::app::App::add_summary_section`], [`crate::app::App::add_plot`]).
//! `summary.json` is the sections in registration order, each under its key; the plots are drawn
//! into the run's folder one after the other.

use super::plots::PlotError;
use super::summary::Summary;
use crate::scene::Scene;
use crate::sim::RunResult;
use serde::ser::{Serialize, SerializeMap, Serializer};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What an output reads of a finished run: the scene as it ran, the run (its recording, events,
/// shift state, energy, and the finished world with every plugin's components and resources) and
/// the core's figures.
pub struct RunView<'a> {
    /// The scene as it ran (its gain schedule applied).
    pub scene: &'a Scene,
    /// The run.
    pub run: &'a RunResult,
    /// The core's figures of the run.
    pub summary: &'a Summary,
}

/// A section of `summary.json`.
pub trait SummarySection: Send + Sync {
    /// Its key in `summary.json` (unique; a later section of the same key replaces the earlier).
    fn key(&self) -> &'static str;

    /// Its value for this run, or `None` to leave the section out.
    fn value<'a>(&self, view: &'a RunView<'a>) -> Option<Box<dyn erased_serde::Serialize + 'a>>;
}

/// A plot, or a set of plots, of a run.
pub trait Plot: Send + Sync {
    /// A name for messages.
    fn name(&self) -> &'static str;

    /// Draws into `dir`; returns the files written (none when the run lacks what it shows).
    fn draw(&self, view: &RunView<'_>, dir: &Path) -> Result<Vec<PathBuf>, PlotError>;
}

/// A file a run leaves besides its trace and summary (a table, a report), written whether or
/// not plots are drawn.
pub trait Report: Send + Sync {
    /// A name for messages.
    fn name(&self) -> &'static str;

    /// Writes into `dir`; returns the files written (none when the run lacks what it reports).
    fn write(&self, view: &RunView<'_>, dir: &Path) -> std::io::Result<Vec<PathBuf>>;
}

/// The registered outputs.
#[derive(Clone, Default)]
pub struct Outputs {
    sections: Vec<Arc<dyn SummarySection>>,
    plots: Vec<Arc<dyn Plot>>,
    reports: Vec<Arc<dyn Report>>,
}

impl std::fmt::Debug for Outputs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Outputs")
            .field(
                "sections",
                &self.sections.iter().map(|s| s.key()).collect::<Vec<_>>(),
            )
            .field(
                "plots",
                &self.plots.iter().map(|p| p.name()).collect::<Vec<_>>(),
            )
            .field(
                "reports",
                &self.reports.iter().map(|r| r.name()).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Outputs {
    /// Adds a section at the end, or in the place of the one with its key.
    pub fn add_section(&mut self, section: Arc<dyn SummarySection>) {
        match self.sections.iter().position(|s| s.key() == section.key()) {
            Some(i) => self.sections[i] = section,
            None => self.sections.push(section),
        }
    }

    /// Adds a plot.
    pub fn add_plot(&mut self, plot: Arc<dyn Plot>) {
        self.plots.push(plot);
    }

    /// Adds a report.
    pub fn add_report(&mut self, report: Arc<dyn Report>) {
        self.reports.push(report);
    }

    /// The keys of the sections, in order.
    pub fn section_keys(&self) -> Vec<&'static str> {
        self.sections.iter().map(|s| s.key()).collect()
    }

    /// `summary.json`'s text: every section that has a value, in registration order.
    pub fn summary_json(&self, view: &RunView<'_>) -> serde_json::Result<String> {
        let entries: Vec<(&'static str, Box<dyn erased_serde::Serialize + '_>)> = self
            .sections
            .iter()
            .filter_map(|s| s.value(view).map(|v| (s.key(), v)))
            .collect();
        serde_json::to_string_pretty(&Document(entries))
    }

    /// Writes every report into `dir`; returns the files written.
    pub fn write_reports(&self, view: &RunView<'_>, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
        let mut files = Vec::new();
        for r in &self.reports {
            files.extend(r.write(view, dir)?);
        }
        Ok(files)
    }

    /// Draws every plot into `dir`; returns the files written.
    pub fn draw(&self, view: &RunView<'_>, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
        let mut files = Vec::new();
        for p in &self.plots {
            files.extend(p.draw(view, dir)?);
        }
        Ok(files)
    }
}

/// The sections as one JSON object, keys in order.
struct Document<'a>(Vec<(&'static str, Box<dyn erased_serde::Serialize + 'a>)>);

impl Serialize for Document<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (key, value) in &self.0 {
            map.serialize_entry(key, value.as_ref())?;
        }
        map.end()
    }
}

/// A section that is one field of the core's [`Summary`].
pub struct SummaryField {
    key: &'static str,
    field: for<'a> fn(&'a Summary) -> &'a dyn erased_serde::Serialize,
}

impl SummaryField {
    /// The section `key`, read from the summary by `field`.
    pub fn new(
        key: &'static str,
        field: for<'a> fn(&'a Summary) -> &'a dyn erased_serde::Serialize,
    ) -> Self {
        SummaryField { key, field }
    }
}

impl SummarySection for SummaryField {
    fn key(&self) -> &'static str {
        self.key
    }

    fn value<'a>(&self, view: &'a RunView<'a>) -> Option<Box<dyn erased_serde::Serialize + 'a>> {
        Some(Box::new((self.field)(view.summary)))
    }
}

/// The core's sections: the fields of [`Summary`], `format_version` and `run` first.
pub fn core_sections() -> Vec<SummaryField> {
    vec![
        SummaryField::new("format_version", |s| &s.format_version),
        SummaryField::new("run", |s| &s.run),
        SummaryField::new("scene", |s| &s.scene),
        SummaryField::new("end_time_s", |s| &s.end_time_s),
        SummaryField::new("error", |s| &s.error),
        SummaryField::new("events", |s| &s.events),
        SummaryField::new("shift_commands", |s| &s.shift_commands),
        SummaryField::new("phase_intervals", |s| &s.phase_intervals),
        SummaryField::new("shifts", |s| &s.shifts),
        SummaryField::new("energy_balance", |s| &s.energy_balance),
        SummaryField::new("solver", |s| &s.solver),
    ]
}

/// The core's plots of a run: output torque (zoomed and whole), speeds, acceleration and jerk,
/// member speeds (see [`super::plots::write_run_plots`]).
pub struct RunPlots;

impl Plot for RunPlots {
    fn name(&self) -> &'static str {
        "run plots"
    }

    fn draw(&self, view: &RunView<'_>, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
        let phases: Vec<_> = view
            .summary
            .phase_intervals
            .iter()
            .filter(|p| p.name == "torque_phase" || p.name == "inertia_phase" || p.name == "fill")
            .cloned()
            .collect();
        super::plots::write_run_plots(&view.run.trace, &phases, dir)
    }
}
