//! The `shiftlab` command line: run a scene, check a scene.

use clap::{Parser, Subcommand};
use shiftlab::output::summary::Summary;
use shiftlab::sim::Simulation;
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
    },
    /// Load and validate a scene without simulating it; non-zero exit on a bad scene.
    Check {
        /// The RON scene files.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            out,
            no_plots,
        } => run(&scene, out, no_plots),
        Command::Check { scenes } => {
            let mut failed = false;
            for path in scenes {
                match shiftlab::scene::load_file(&path)
                    .and_then(|(s, b)| Simulation::new(&s, b).map(|_| s))
                {
                    Ok(s) => println!("ok: {} ({})", path.display(), s.name),
                    Err(e) => {
                        eprintln!("error: {e}");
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

fn run(path: &std::path::Path, out: Option<PathBuf>, no_plots: bool) -> ExitCode {
    let (scene, built) = match shiftlab::scene::load_file(path) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let sim = match Simulation::new(&scene, built) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let started = std::time::Instant::now();
    let result = sim.run();
    let elapsed = started.elapsed();
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    let summary = Summary::from_run(&scene, &result);
    match shiftlab::output::write_run(&dir, &result, &summary, !no_plots) {
        Ok(files) => {
            println!("{}", summary.headline());
            println!(
                "simulated {:.3} s in {:.1} ms; wrote {}",
                result.end_time_s,
                elapsed.as_secs_f64() * 1e3,
                files.join(", ")
            );
        }
        Err(e) => {
            eprintln!("error: writing results to {}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
    }
    match &result.error {
        Some(e) => {
            eprintln!("error: the run stopped early: {e}");
            ExitCode::FAILURE
        }
        None => ExitCode::SUCCESS,
    }
}
