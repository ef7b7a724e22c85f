//! Composition: an [`App`] is what a runner knows, built from [`Plugin`]s as a bevy `App` is. A
//! plugin registers part kinds, shift strategies, scene controllers, channel dynamics, summary
//! sections and plots; the core's own register through the same calls ([`CorePlugin`]), so a
//! scene names a plugin's part exactly as it names a core part. Trace columns are registered by
//! the strategies and controllers themselves when the world is built
//! ([`crate::shift::SpawnCtx::column`]).
//!
//! ```no_run
//! use shiftlab::app::{App, Plugin};
//! struct MyPlugin;
//! impl Plugin for MyPlugin {
//!     fn build(&self, app: &mut App) {
//!         // app.add_part::<MyPartSpec>().add_controller::<MyController>();
//!     }
//! }
//! let app = App::new().with(MyPlugin);
//! let loaded = app.load_file("scenes/jeep_wj_45rfe_1_2.ron".as_ref()).unwrap();
//! let run = shiftlab::sim::Simulation::new(loaded.resolved).run();
//! app.write_run("out/run".as_ref(), &loaded.scene, &run, true).unwrap();
//! ```

mod core;

pub use self::core::CorePlugin;

use crate::output::Summary;
use crate::output::report::{Outputs, Plot, Report, RunView, SummarySection};
use crate::scene::kinds::{Family, IntoSpec, Kind, KindRegistry};
use crate::scene::{Loaded, Scene, SceneError};
use crate::sim::RunResult;
use std::path::Path;
use std::sync::Arc;

/// A piece of composition: registers what it brings into an [`App`].
pub trait Plugin: 'static {
    /// Registers the plugin's kinds, sections and plots.
    fn build(&self, app: &mut App);

    /// The plugin's name, for messages and listings.
    fn name(&self) -> &'static str {
        std::any::type_name::<Self>()
    }
}

/// The registries a runner composes: kinds for scenes, outputs for runs.
#[derive(Clone, Debug)]
pub struct App {
    kinds: Arc<KindRegistry>,
    outputs: Outputs,
    plugins: Vec<&'static str>,
}

impl Default for App {
    /// [`App::new`].
    fn default() -> Self {
        App::new()
    }
}

impl App {
    /// An app with nothing registered.
    pub fn empty() -> Self {
        App {
            kinds: Arc::new(KindRegistry::default()),
            outputs: Outputs::default(),
            plugins: Vec::new(),
        }
    }

    /// An app with the core's parts, strategies, dynamics, sections and plots ([`CorePlugin`]).
    pub fn new() -> Self {
        App::empty().with(CorePlugin)
    }

    /// Adds a plugin (builder style).
    pub fn with(mut self, plugin: impl Plugin) -> Self {
        self.add_plugin(plugin);
        self
    }

    /// Adds a plugin: runs its [`Plugin::build`] (once; adding the same plugin again does nothing).
    pub fn add_plugin(&mut self, plugin: impl Plugin) -> &mut Self {
        let name = plugin.name();
        if !self.plugins.contains(&name) {
            self.plugins.push(name);
            plugin.build(self);
        }
        self
    }

    /// Names of the plugins added, in order.
    pub fn plugins(&self) -> &[&'static str] {
        &self.plugins
    }

    /// Registers kind `T` of family `F` under `name`.
    pub fn add_kind<F: Family, T: IntoSpec<F>>(&mut self, name: &'static str) -> &mut Self {
        Arc::make_mut(&mut self.kinds).add(Kind::<F>::of::<T>(name));
        self
    }

    /// Registers a part kind (a scene's `parts: [Kind(...)]`).
    pub fn add_part<T: crate::scene::part::Part>(&mut self) -> &mut Self {
        self.add_kind::<crate::scene::part::PartKinds, T>(T::KIND)
    }

    /// Registers a shift strategy (a shift's `actuator: Kind(...)`).
    pub fn add_shift_strategy<T: crate::shift::Control>(&mut self) -> &mut Self {
        self.add_kind::<crate::shift::ShiftStrategies, T>(T::KIND)
    }

    /// Registers a scene controller (a scene's `controllers: [Kind(...)]`).
    pub fn add_controller<T: crate::shift::Control>(&mut self) -> &mut Self {
        self.add_kind::<crate::shift::Controllers, T>(T::KIND)
    }

    /// Registers channel dynamics (a channel's `dynamics: Kind(...)`).
    pub fn add_channel_dynamics<T: crate::scene::channel::Dynamics>(&mut self) -> &mut Self {
        self.add_kind::<crate::scene::channel::DynamicsKinds, T>(T::KIND)
    }

    /// Adds a section of `summary.json` (after those added before; a section of a key already
    /// there takes its place).
    pub fn add_summary_section(&mut self, section: impl SummarySection + 'static) -> &mut Self {
        self.outputs.add_section(Arc::new(section));
        self
    }

    /// Adds a plot drawn into every run's folder.
    pub fn add_plot(&mut self, plot: impl Plot + 'static) -> &mut Self {
        self.outputs.add_plot(Arc::new(plot));
        self
    }

    /// Adds a report (a file written into every run's folder, plots or not).
    pub fn add_report(&mut self, report: impl Report + 'static) -> &mut Self {
        self.outputs.add_report(Arc::new(report));
        self
    }

    /// The kinds scenes are read with.
    pub fn kinds(&self) -> &Arc<KindRegistry> {
        &self.kinds
    }

    /// The registered outputs.
    pub fn outputs(&self) -> &Outputs {
        &self.outputs
    }

    /// Reads, parses and resolves a scene file.
    pub fn load_file(&self, path: &Path) -> Result<Loaded, SceneError> {
        crate::scene::load::load_file(&self.kinds, path)
    }

    /// Parses and resolves a scene from text; `file` names it in errors (and a gain table is
    /// found relative to its folder).
    pub fn load_str(&self, file: &str, source: &str) -> Result<Loaded, SceneError> {
        crate::scene::load::load_str(&self.kinds, file, source)
    }

    /// Resolves a scene changed in memory (a sweep's case).
    pub fn rebuild(&self, scene: &Scene) -> Result<Loaded, SceneError> {
        crate::scene::load::rebuild(&self.kinds, scene)
    }

    /// Runs `f` with this app's kinds in scope, for reading scene values outside a load (a
    /// scene set from JSON, see [`crate::scene::paths`]).
    pub fn in_scope<R>(&self, f: impl FnOnce() -> R) -> R {
        crate::scene::kinds::with_kinds(&self.kinds, f)
    }

    /// The core's figures of a run.
    pub fn summary(&self, scene: &Scene, run: &RunResult) -> Summary {
        Summary::from_run(scene, run)
    }

    /// `summary.json`'s text for a run.
    pub fn summary_json(&self, scene: &Scene, run: &RunResult) -> serde_json::Result<String> {
        let summary = self.summary(scene, run);
        let view = RunView {
            scene,
            run,
            summary: &summary,
        };
        self.outputs.summary_json(&view)
    }

    /// Writes a run's trace, summary, reports and (if `plots`) plots into `dir`, a folder no
    /// other writer uses (see [`crate::output::write_run`]); returns the core's figures and the
    /// names of the files written.
    pub fn write_run(
        &self,
        dir: &Path,
        scene: &Scene,
        run: &RunResult,
        plots: bool,
    ) -> std::io::Result<(Summary, Vec<String>)> {
        let folder = crate::output::RunFolder::prepare_inside_locked(dir)?;
        self.write_run_into(folder, scene, run, plots)
    }

    /// As [`App::write_run`], into a folder prepared (and locked) before the run.
    pub fn write_run_into(
        &self,
        folder: crate::output::RunFolder,
        scene: &Scene,
        run: &RunResult,
        plots: bool,
    ) -> std::io::Result<(Summary, Vec<String>)> {
        let summary = self.summary(scene, run);
        let view = RunView {
            scene,
            run,
            summary: &summary,
        };
        let files = folder.write(&self.outputs, &view, plots)?;
        Ok((summary, files))
    }
}
