//! What the sweep tests share: a sweep with the core composition, and the scene they sweep.
#![allow(dead_code)] // each test crate uses a part of it

use shiftlab::batch::{SweepOptions, SweepReport, SweepSpec, run_sweep};
use shiftlab::scene::Scene;
use std::path::Path;

/// [`run_sweep`] with the core composition.
pub fn sweep(base: &Scene, spec: &SweepSpec, opts: &SweepOptions) -> std::io::Result<SweepReport> {
    run_sweep(&shiftlab::App::new(), base, spec, opts)
}

/// The closed-loop 1-2 scene, loaded.
pub fn scene() -> Scene {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_45rfe_1_2_closed_loop.ron");
    shiftlab::App::new()
        .load_file(&path)
        .expect("scene loads")
        .scene
}

/// Options for a quiet sweep into `dir` (no progress line, no stop flag).
pub fn options(dir: &Path, jobs: usize, shard: (usize, usize), resume: bool) -> SweepOptions {
    SweepOptions {
        out: dir.to_path_buf(),
        jobs,
        shard,
        resume,
        progress: false,
        stop: None,
    }
}
