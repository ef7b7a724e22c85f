//! One end-to-end run of a scene for profilers (callgrind, perf): parse, build the world,
//! simulate and summarise, `REPEAT` times (default 1). With `--no-trace` the run records no trace,
//! as a sweep case does.
//!
//! ```sh
//! cargo build --release --example profile_run
//! valgrind --tool=callgrind ./target/release/examples/profile_run scenes/jeep_wj_45rfe_1_2.ron
//! ```

use shiftlab::App;
use shiftlab::sim::Simulation;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let no_trace = args.iter().any(|a| a == "--no-trace");
    args.retain(|a| a != "--no-trace");
    let path = args
        .first()
        .cloned()
        .unwrap_or_else(|| "scenes/jeep_wj_45rfe_1_2.ron".into());
    let repeat: usize = args.get(1).and_then(|r| r.parse().ok()).unwrap_or(1);
    let source = std::fs::read_to_string(&path).expect("scene file reads");
    let app = App::new();
    let start = std::time::Instant::now();
    let mut last = None;
    for _ in 0..repeat {
        let loaded = app.load_str(&path, &source).expect("scene loads");
        let mut sim = Simulation::new(loaded.resolved);
        if no_trace {
            sim = sim.without_trace();
        }
        let result = sim.run();
        last = Some(app.summary(&loaded.scene, &result));
    }
    let per_run = start.elapsed().as_secs_f64() / repeat as f64;
    let summary = last.expect("at least one run");
    eprintln!(
        "{}: {:.3} ms per run, {} steps, {} rhs evals",
        summary.scene,
        per_run * 1e3,
        summary.solver.steps,
        summary.solver.rhs_evals
    );
}
