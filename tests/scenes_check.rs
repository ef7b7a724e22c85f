//! Every scene shipped in `scenes/` loads, resolves and becomes a simulation with the core alone
//! (the binary's check over every scene of the tree is `plugins/cli/tests/scenes_check.rs`).

use shiftlab::sim::Simulation;
use std::path::{Path, PathBuf};

/// The `*.ron` files in `scenes/`, listed now (not a fixed list), sorted.
fn scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    found.sort();
    assert!(!found.is_empty(), "no scenes in {}", dir.display());
    found
}

#[test]
fn every_core_scene_loads_resolves_and_constructs_a_simulation_with_the_core_alone() {
    let app = shiftlab::App::new();
    for path in scenes() {
        let loaded = app.load_file(&path).unwrap_or_else(|e| panic!("{e}"));
        drop(Simulation::new(loaded.resolved));
    }
}
