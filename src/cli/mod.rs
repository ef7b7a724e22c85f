//! The `shiftlab` command line as a library function: any composition of plugins gets the whole
//! CLI (`run`, `check`, `compare`, `sweep`, `merge`, `adapt`, `schema`, `fmu`) from a one-function `main`:
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     shiftlab::cli::main(shiftlab::App::new() /* .with(MyPlugin) */)
//! }
//! ```

use crate::App;
use crate::output::files::safe_name;
use crate::output::{OutputLock, RunFolder, TraceFormat};
use crate::scene::Loaded;
use crate::sim::Simulation;
use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "shiftlab",
    version,
    about = "Simulate and control automatic-transmission drivetrains"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scene and write trace.csv, summary.json and plots.
    Run {
        /// The RON scene file.
        scene: PathBuf,
        /// Output folder (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
        /// The trace's file format: `csv` (trace.csv, streamed while the run goes) or `parquet`
        /// (trace.parquet, written after the run; needs a build with the `parquet` feature).
        #[arg(long, value_enum, default_value_t = TraceFormatArg::Csv)]
        format: TraceFormatArg,
        /// Add a scene controller (or monitor) the scene does not list, written as in its
        /// `controllers`, e.g. `--controller 'ShiftQuality(input: "turbine")'`; repeatable.
        #[arg(long = "controller", value_name = "KIND(...)")]
        controllers: Vec<String>,
    },
    /// Run a parameter sweep over a scene: one row per case in DIR/results.csv, plus plots.
    Sweep {
        /// The RON scene file the cases start from.
        scene: PathBuf,
        /// The RON sweep spec: parameters by path, their values, the sampling.
        #[arg(long)]
        spec: PathBuf,
        /// Output folder (default: out/sweeps/<spec file name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: the machine's cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only shard I of N (1-based), e.g. `--shard 2/8`; merge the folders afterwards.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Keep the cases already in DIR's journal and run only the rest.
        #[arg(long)]
        resume: bool,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Shift-to-shift adaptation: a series of runs of a closed-loop scene, one adapted 1-2
    /// shift per run (docs/adaptation.md); writes DIR/adaptation.csv and DIR/adaptation.png.
    Adapt {
        /// The RON scene file (a TorqueSensor shift with fill control).
        scene: PathBuf,
        /// The RON adaptation spec: adapted paths, learning rates, shifts, starting points.
        #[arg(long)]
        spec: PathBuf,
        /// Output folder (default: out/adapt/<spec file name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Skip the PNG plot.
        #[arg(long)]
        no_plots: bool,
    },
    /// Merge the folders of a sharded sweep into one results.csv.
    Merge {
        /// The shard output folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Folder for the merged results.
        #[arg(long)]
        out: PathBuf,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Run several scenes and compare their shifts (the thesis's Tables 4.1 and 4.2): jerk and
    /// clutch energy per phase against the first scene; writes compare.csv, compare.md and plots.
    Compare {
        /// The RON scene files; the first is the baseline.
        #[arg(required = true, num_args = 2..)]
        scenes: Vec<PathBuf>,
        /// Output folder (default: out/compare).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Legend names for the scenes, comma-separated (default: what each scene's name adds
        /// to the common part).
        #[arg(long, value_delimiter = ',')]
        labels: Option<Vec<String>>,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
        /// Which shift of each run to compare, numbered from 1 in command order, as `number` in
        /// the `shifts` of summary.json and in `shift_<N>.png` (a multi-shift launch's third
        /// shift is `--shift 3`).
        #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        shift: u64,
    },
    /// Load and validate a scene without simulating it; non-zero exit on a bad scene.
    Check {
        /// The RON scene files.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
    /// Print the JSON Schema (draft 2020-12) of the scene format, with the kinds this binary
    /// registers (its plugins' among them), for editors.
    Schema,
    /// Write an FMI 2.0 co-simulation FMU of the scene's plant (docs/fmu.md): inputs the
    /// channels the scene leaves to a controller and those freed with `--input`, outputs the
    /// plant's quantities, the bodies' masses, the road grade and constant signals as parameters.
    Fmu {
        /// The RON scene file.
        scene: PathBuf,
        /// The FMU file to write.
        #[arg(long)]
        out: PathBuf,
        /// Make this channel an input of the FMU: its signal, and the shift actuator or scene
        /// controller that names it, are dropped, so that the importer drives it; repeatable.
        #[arg(long = "input", value_name = "CHANNEL")]
        inputs: Vec<String>,
    },
}

/// The CLI's `main`: parses the process's arguments and runs the command with `app`'s kinds and
/// outputs. Call it first thing in a binary's `main` (it restores the default SIGPIPE action).
pub fn main(app: App) -> ExitCode {
    // Rust ignores SIGPIPE, so `shiftlab check scenes/*.ron | head -1` would panic in `println!`
    // once the reader has gone. A command-line tool should end quietly instead, as `cat` does.
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any other thread exists; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    run(&app, std::env::args_os())
}

/// Runs the command line `args` (the first is the program's name) with `app`; for tests and for
/// binaries that set up the process themselves.
pub fn run<I, T>(app: &App, args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match cli.command {
        Command::Run {
            scene,
            out,
            no_plots,
            format,
            controllers,
        } => run_scene(app, &scene, out, no_plots, format.into(), &controllers),
        Command::Sweep {
            scene,
            spec,
            out,
            jobs,
            shard,
            resume,
            no_plots,
        } => sweep(app, &scene, &spec, out, jobs, shard, resume, no_plots),
        Command::Merge {
            shards,
            out,
            no_plots,
        } => merge(app, &shards, &out, no_plots),
        Command::Adapt {
            scene,
            spec,
            out,
            no_plots,
        } => adapt(app, &scene, &spec, out, no_plots),
        Command::Compare {
            scenes,
            out,
            labels,
            no_plots,
            shift,
        } => compare(app, &scenes, out, labels, no_plots, shift),
        Command::Schema => {
            let text = crate::scene::json_schema::json_schema_text(app.kinds());
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("cannot write the schema: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Fmu { scene, out, inputs } => fmu(app, &scene, &out, &inputs),
        Command::Check { scenes } => {
            let mut failed = false;
            for path in scenes {
                match app.load_file(&path) {
                    Ok(Loaded { scene, resolved }) => {
                        // Spawning the world is part of the check: it must not fail either.
                        let sim = Simulation::new(resolved);
                        match sim.check_memory(scene.solver.stream_trace) {
                            Ok(()) => println!("ok: {} ({})", path.display(), scene.name),
                            Err(e) => {
                                eprintln!("{}", memory_error(&path, &e));
                                failed = true;
                            }
                        }
                    }
                    Err(e) => {
                        eprint!("{}", scene_error(&e));
                        failed = true;
                    }
                }
            }
            if failed {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            }
        }
    }
}

/// The environment variable that names the FMU's shared library, for `shiftlab fmu`.
const FMU_LIBRARY_VAR: &str = "SHIFTLAB_FMU_LIBRARY";

/// The FMU's shared library (crate `shiftlab-fmu`): `$SHIFTLAB_FMU_LIBRARY`, or
/// `libshiftlab_fmu.so` beside the running executable or in its folder's parent (a test's
/// executable runs from `target/<profile>/deps`).
fn fmu_library() -> Result<PathBuf, String> {
    if let Some(path) = std::env::var_os(FMU_LIBRARY_VAR) {
        let path = PathBuf::from(path);
        return if path.is_file() {
            Ok(path)
        } else {
            Err(format!(
                "{FMU_LIBRARY_VAR}={}: no such file",
                path.display()
            ))
        };
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let dir = exe.parent().unwrap_or(std::path::Path::new("."));
    let name = format!(
        "{}shiftlab_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    [dir.join(&name), dir.join("..").join(&name)]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| {
            format!(
                "the FMU's shared library {name} is not beside {} (build it with \
                 `cargo build --release`, which builds the workspace's interop/fmu crate, or \
                 name it with {FMU_LIBRARY_VAR}=PATH)",
                exe.display()
            )
        })
}

/// `shiftlab fmu`: writes the FMU of `path`'s plant to `out`.
fn fmu(app: &App, path: &std::path::Path, out: &std::path::Path, inputs: &[String]) -> ExitCode {
    use crate::interop::fmu::{Causality, Model};
    let loaded = match app.load_file(path) {
        Ok(x) => x,
        Err(e) => {
            eprint!("{}", scene_error(&e));
            return ExitCode::FAILURE;
        }
    };
    let model = match Model::export(app, &loaded, inputs) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    };
    let library = match fmu_library()
        .and_then(|p| std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display())))
    {
        Ok(bytes) => bytes,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = model.write_fmu(out, &library) {
        eprintln!("error: writing {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    let names = |c: Causality| {
        let list: Vec<&str> = model
            .variables
            .iter()
            .filter(|v| v.causality == c)
            .map(|v| v.name.as_str())
            .collect();
        if list.is_empty() {
            "none".to_string()
        } else {
            list.join(", ")
        }
    };
    let outputs = model
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    println!(
        "wrote {} (FMI 2.0 co-simulation, model {}): inputs {}; parameters {}; {outputs} outputs",
        out.display(),
        model.identifier,
        names(Causality::Input),
        names(Causality::Parameter),
    );
    ExitCode::SUCCESS
}

/// `--format` of `run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TraceFormatArg {
    /// trace.csv.
    Csv,
    /// trace.parquet.
    Parquet,
}

impl From<TraceFormatArg> for TraceFormat {
    fn from(f: TraceFormatArg) -> Self {
        match f {
            TraceFormatArg::Csv => TraceFormat::Csv,
            TraceFormatArg::Parquet => TraceFormat::Parquet,
        }
    }
}

fn run_scene(
    app: &App,
    path: &std::path::Path,
    out: Option<PathBuf>,
    no_plots: bool,
    format: TraceFormat,
    controllers: &[String],
) -> ExitCode {
    let loaded = app
        .load_file(path)
        .and_then(|loaded| with_controllers(app, loaded, controllers));
    let Loaded { scene, resolved } = match loaded {
        Ok(x) => x,
        Err(e) => {
            eprint!("{}", scene_error(&e));
            return ExitCode::FAILURE;
        }
    };
    let mut sim = Simulation::new(resolved);
    // A CSV trace is always streamed to its file as the run records it: the rows are formatted
    // while the run goes, and only those the plots draw stay in memory (none without plots). A
    // Parquet trace is held and written after the run.
    // The memory a run may take is checked as the scene asks (`solver.stream_trace`), so that
    // `run` refuses what `check` refuses: a scene that does not ask for a streamed trace must
    // fit in memory held (and so is not a file of many gigabytes either).
    let streamed = format == TraceFormat::Csv;
    if let Err(e) = sim.check_memory(scene.solver.stream_trace) {
        eprintln!("{}", memory_error(path, &e));
        return ExitCode::FAILURE;
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(safe_name(&scene.name)));
    // Locked until the files are written, and the trace file open: a busy or unwritable folder
    // stops the run here, before it simulates anything.
    let mut folder = match RunFolder::prepare_as(&dir, format) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if streamed && let Err(e) = folder.stream(&mut sim, !no_plots) {
        eprintln!("error: {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let started = std::time::Instant::now();
    let result = sim.run();
    let elapsed = started.elapsed();
    match app.write_run_into(folder, &scene, &result, !no_plots) {
        Ok((summary, files)) => {
            println!("{}", summary.headline());
            println!(
                "simulated {:.3} s in {:.1} ms; wrote {}",
                result.end_time_s,
                elapsed.as_secs_f64() * 1e3,
                files.join(", ")
            );
        }
        Err(e) => {
            if let Some(e) = &result.error {
                eprintln!("error: the run failed: {e}");
            }
            eprintln!("error: writing results to {}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
    }
    match &result.error {
        Some(e) => {
            eprintln!("error: the run failed: {e}");
            ExitCode::FAILURE
        }
        None => ExitCode::SUCCESS,
    }
}

/// The error of a scene whose recording would not fit `solver.max_memory_MB`, as printed.
fn memory_error(path: &std::path::Path, message: &str) -> String {
    format!(
        "error: {}: in `solver.max_memory_MB`: {message}",
        path.display()
    )
}

/// The scene with the command line's `--controller` entries added to its `controllers` (each
/// read as a scene's entry is, its errors placed in the argument), resolved again.
fn with_controllers(
    app: &App,
    loaded: Loaded,
    controllers: &[String],
) -> Result<Loaded, crate::scene::SceneError> {
    if controllers.is_empty() {
        return Ok(loaded);
    }
    let mut scene = loaded.scene;
    for (i, text) in controllers.iter().enumerate() {
        let entry: crate::shift::control::ControllerEntry = crate::scene::load::parse_with_kinds(
            app.kinds(),
            &format!("<--controller {}>", i + 1),
            text,
        )?;
        scene.controllers.push(entry);
    }
    app.rebuild(&scene)
}

/// A scene error as printed: a code frame over the scene's text (see `SceneError::render`),
/// coloured only when stderr is a terminal and `NO_COLOR` is unset. The frame itself is printed
/// always, also into pipes and CI logs, because the marked line is the most useful part of the
/// message there too; only the ANSI colours would be noise in a file.
fn scene_error(e: &crate::scene::SceneError) -> String {
    use std::io::IsTerminal;
    let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    e.render_file(color)
}

/// `I/N` with 1 ≤ I ≤ N, as a 0-based index and a count.
fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("expected I/N (e.g. 2/8), found `{text}`"))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("shard index `{i}` is not a number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("shard count `{n}` is not a number"))?;
    if n == 0 || i == 0 || i > n {
        return Err(format!("expected 1 ≤ I ≤ N in I/N, found {i}/{n}"));
    }
    Ok((i - 1, n))
}

#[allow(clippy::too_many_arguments)]
fn sweep(
    app: &App,
    scene_path: &std::path::Path,
    spec_path: &std::path::Path,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    shard: Option<(usize, usize)>,
    resume: bool,
    no_plots: bool,
) -> ExitCode {
    let (scene, spec) = match scene_and_spec(app, scene_path, spec_path, crate::batch::load_spec) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let out = out.unwrap_or_else(|| default_out(spec_path, "sweeps", "sweep"));
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C while the running cases finish ends the process at once; the journal
        // still holds every finished case.
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, std::sync::atomic::Ordering::Relaxed) {
                std::process::exit(130);
            }
            eprintln!("\nstopping: finishing the running cases (Ctrl-C again to quit now)");
        });
    }
    if let Err(e) = crate::batch::check_sweep(&scene, &spec) {
        eprintln!("error: sweep: {e}");
        return ExitCode::FAILURE;
    }
    // A baseline that cannot run is found now, not after the sweep.
    if let Err(e) = crate::batch::baseline::check_baseline(app, &spec) {
        eprintln!("error: sweep: {e}");
        return ExitCode::FAILURE;
    }
    // Held until the plots and the gain table are written too.
    let folder = match OutputLock::acquire(&out) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let opts = crate::batch::SweepOptions {
        out: out.clone(),
        jobs: jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        shard: shard.unwrap_or((0, 1)),
        resume,
        progress: true,
        stop: Some(stop),
    };
    let report = match crate::batch::run_sweep_in(app, &scene, &spec, &opts, &folder) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: sweep into {}: {e}", out.display());
            return ExitCode::FAILURE;
        }
    };
    println!(
        "{} cases ({} run now, {} failed) in {:.2} s; wrote {}",
        report.cases,
        report.ran,
        report.failed,
        report.seconds,
        report.results.display()
    );
    sweep_outputs(app, &spec, &out, !no_plots);
    if report.interrupted {
        eprintln!(
            "interrupted: {} of {} cases are in {}; run again with --resume to finish",
            report.finished,
            report.cases,
            out.display()
        );
        return ExitCode::from(130);
    }
    if report.all_failed() {
        eprintln!(
            "error: all {} cases failed (their errors are in the error column of {})",
            report.finished,
            report.results.display()
        );
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// The scene at `scene_path` and the spec at `spec_path` read by `load`; a failure's message
/// (file, line, column) printed and the exit code to end with.
fn scene_and_spec<T>(
    app: &App,
    scene_path: &std::path::Path,
    spec_path: &std::path::Path,
    load: impl FnOnce(&std::path::Path) -> Result<T, crate::scene::SceneError>,
) -> Result<(crate::scene::Scene, T), ExitCode> {
    let scene = app.load_file(scene_path).map_err(|e| {
        eprint!("{}", scene_error(&e));
        ExitCode::FAILURE
    })?;
    let spec = load(spec_path).map_err(|e| {
        eprint!("{}", scene_error(&e));
        ExitCode::FAILURE
    })?;
    Ok((scene.scene, spec))
}

/// `out/<folder>/<the spec file's name>` (`fallback` for a path without one).
fn default_out(spec_path: &std::path::Path, folder: &str, fallback: &str) -> PathBuf {
    let stem = spec_path
        .file_stem()
        .map_or(fallback.into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(folder).join(safe_name(&stem))
}

/// `shiftlab adapt`: the adaptation series of `spec_path` over `scene_path`.
fn adapt(
    app: &App,
    scene_path: &std::path::Path,
    spec_path: &std::path::Path,
    out: Option<PathBuf>,
    no_plots: bool,
) -> ExitCode {
    use crate::batch::adapt;
    let (scene, spec) = match scene_and_spec(app, scene_path, spec_path, adapt::load_adapt_spec) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let out = out.unwrap_or_else(|| default_out(spec_path, "adapt", "adapt"));
    let folder = match OutputLock::acquire(&out) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let report = match adapt::run_adaptation(app, &scene, &spec) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: {e}", spec_path.display());
            return ExitCode::FAILURE;
        }
    };
    let csv = folder.dir().join("adaptation.csv");
    if let Err(e) = adapt::write_csv(&csv, &report) {
        eprintln!("error: {}: {e}", csv.display());
        return ExitCode::FAILURE;
    }
    for r in report.reference.iter().chain(&report.rows) {
        let status = match &r.error {
            None => String::new(),
            Some(e) => format!("  FAILED: {e}"),
        };
        let gain = |g: f64| {
            if g.is_nan() {
                "kept".to_string()
            } else {
                format!("{g:.4}")
            }
        };
        println!(
            "{:>16} shift {:>2}: kiss belief {:7.2} kPa, delay {:7.1} ms, ff gains TP {} IP {}, jerk {:6.2} m²/s⁵, energy {:6.3} kJ{status}",
            r.series,
            r.shift,
            r.values.kiss_Pa / 1e3,
            r.delay_s() * 1e3,
            gain(r.values.torque_phase_gain),
            gain(r.values.inertia_phase_gain),
            r.figures.jerk_shift,
            r.figures.energy_shift_J / 1e3,
        );
    }
    println!("wrote {}", csv.display());
    if !no_plots {
        match adapt::write_plot(folder.dir(), &spec, &report) {
            Ok(files) => {
                for f in files {
                    println!("wrote {}", f.display());
                }
            }
            Err(e) => eprintln!("warning: adaptation plot: {e}"),
        }
    }
    let failed = report.failed();
    let reference_failed = report
        .reference
        .iter()
        .filter(|r| r.status != crate::batch::Status::Ok)
        .count();
    if reference_failed > 0 {
        eprintln!(
            "{reference_failed} of the calibrated controller's {} runs failed",
            report.reference.len()
        );
    }
    if failed > 0 {
        eprintln!(
            "{failed} of {} runs failed (their rows in {} say why)",
            report.rows.len(),
            csv.display()
        );
    }
    if !report.rows.is_empty() && failed == report.rows.len() {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// What a sweep folder gets besides results.csv: the best case per load case and the gain table
/// (with an objective), and the plots.
fn sweep_outputs(app: &App, spec: &crate::batch::SweepSpec, dir: &std::path::Path, plots: bool) {
    if !plots && spec.objective.is_none() {
        // Nothing to do that needs the rows in memory: results.csv is already written.
        return;
    }
    let rows = crate::batch::results::read_journal(&crate::batch::runner::journal_path(dir));
    // The objective's baseline: each load case's shift-time limit.
    let baseline = match spec.objective.as_ref().and_then(|o| o.baseline.as_ref()) {
        Some(b) => crate::batch::baseline_shifts(app, spec, b),
        None => Ok(Vec::new()),
    };
    // Without the baseline's limits no best case can be chosen; the plots are still drawn.
    let (objective, baseline) = match baseline {
        Ok(b) => (spec.objective.as_ref(), b),
        Err(e) => {
            eprintln!("warning: {e}; no best case chosen, no gain table written");
            (None, Vec::new())
        }
    };
    let limits: Vec<f64> = baseline.iter().map(|b| b.limit_s).collect();
    if let Some(objective) = objective {
        let best = crate::batch::best_per_load_case_within(spec, objective, &rows, &limits);
        let table = crate::batch::gain_table(spec, &best);
        let columns = spec.columns();
        let n_load = spec.load_cases.len();
        for (k, b) in baseline.iter().enumerate() {
            if !best.iter().any(|x| x.load_case == k) {
                let load: Vec<String> = columns
                    .iter()
                    .zip(&b.load)
                    .take(n_load)
                    .map(|(c, v)| format!("{c} = {v:.6}"))
                    .collect();
                println!(
                    "load case {k}: no candidate shifts within the baseline's {:.3} s + margin ({:.3} s): {}",
                    b.shift_time_s,
                    b.limit_s,
                    load.join(", ")
                );
            }
        }
        for b in &best {
            let values: Vec<String> = columns
                .iter()
                .zip(&b.params)
                .map(|(c, v)| format!("{c} = {v:.6}"))
                .collect();
            let against = baseline.get(b.load_case).map_or(String::new(), |x| {
                format!(" (baseline {:.3} s)", x.shift_time_s)
            });
            println!(
                "best of load case {} ({} candidates): case {}, cost {:.4}, jerk {:.2} m²/s⁵, clutch energy {:.2} kJ, shift {:.3} s{against}: {}",
                b.load_case,
                b.candidates,
                b.id,
                b.cost,
                b.figures.jerk_shift,
                b.figures.energy_shift_J / 1e3,
                b.figures.shift_time_s,
                values.join(", ")
            );
        }
        let pretty = ron::ser::PrettyConfig::default().struct_names(false);
        match ron::ser::to_string_pretty(&table, pretty) {
            Ok(text) => {
                let path = dir.join("gain_table.ron");
                match crate::output::write_atomically(&path, |w| w.write_all(text.as_bytes())) {
                    Ok(()) => println!("wrote {}", path.display()),
                    Err(e) => eprintln!("warning: {}: {e}", path.display()),
                }
            }
            Err(e) => eprintln!("warning: gain table not written: {e}"),
        }
    }
    if !plots {
        return;
    }
    match crate::batch::plots::write_sweep_plots(spec, &rows, &limits, dir) {
        Ok(files) if !files.is_empty() => println!(
            "plots: {}",
            files
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Ok(_) => {}
        Err(e) => eprintln!("warning: plots not drawn: {e}"),
    }
}

fn merge(app: &App, shards: &[PathBuf], out: &std::path::Path, no_plots: bool) -> ExitCode {
    let folder = match OutputLock::acquire(out) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    match crate::batch::merge_into(shards, &folder) {
        Ok(n) => {
            println!(
                "merged {n} cases from {} folders into {}",
                shards.len(),
                out.join("results.csv").display()
            );
            if let Ok(spec) = crate::batch::runner::read_folder_spec(out) {
                sweep_outputs(app, &spec, out, !no_plots);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: merge: {e}");
            ExitCode::FAILURE
        }
    }
}

fn compare(
    app: &App,
    paths: &[PathBuf],
    out: Option<PathBuf>,
    labels: Option<Vec<String>>,
    no_plots: bool,
    shift: u64,
) -> ExitCode {
    use crate::output::compare;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("compare"));
    // Held until the plots are written; taken before the runs, so a busy folder costs no run.
    let _folder = match OutputLock::acquire(&dir) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut runs = Vec::new();
    for path in paths {
        let Loaded { scene, resolved } = match app.load_file(path) {
            Ok(x) => x,
            Err(e) => {
                eprint!("{}", scene_error(&e));
                return ExitCode::FAILURE;
            }
        };
        let result = Simulation::new(resolved).run();
        if let Some(e) = &result.error {
            eprintln!("error: {}: the run failed: {e}", path.display());
            return ExitCode::FAILURE;
        }
        let mut summary = app.summary(&scene, &result);
        if !summary.score_shift(shift as usize - 1) {
            eprintln!(
                "error: {}: --shift {shift}: the run makes {} shift{} (numbered from 1)",
                path.display(),
                summary.shifts.len(),
                if summary.shifts.len() == 1 { "" } else { "s" }
            );
            return ExitCode::FAILURE;
        }
        runs.push((summary, result.trace));
    }
    let names: Vec<&str> = runs.iter().map(|(s, _)| s.scene.as_str()).collect();
    let labels = match labels {
        Some(l) if l.len() == runs.len() => l,
        Some(l) => {
            eprintln!("error: {} labels for {} scenes", l.len(), runs.len());
            return ExitCode::FAILURE;
        }
        None => compare::short_labels(&names),
    };
    let compared: Vec<compare::Compared> = runs
        .iter()
        .zip(labels)
        .map(|((summary, trace), label)| compare::Compared {
            label,
            summary,
            trace,
        })
        .collect();
    let rows = compare::rows(&compared);
    let markdown = compare::markdown(&rows);
    println!("{markdown}");
    let written = [
        ("compare.md", &markdown),
        ("compare.csv", &compare::csv(&rows)),
    ]
    .into_iter()
    .try_for_each(|(file, text)| {
        crate::output::write_atomically(&dir.join(file), |w| w.write_all(text.as_bytes()))
    });
    if let Err(e) = written {
        eprintln!("error: writing into {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let mut files = vec!["compare.md".to_string(), "compare.csv".to_string()];
    if !no_plots {
        match compare::write_plots(&compared, &dir) {
            Ok(p) => files.extend(
                p.iter()
                    .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())),
            ),
            Err(e) => eprintln!("warning: plots not drawn: {e}"),
        }
    }
    println!("wrote {} into {}", files.join(", "), dir.display());
    ExitCode::SUCCESS
}
