//! What the CLI tests share: the repository's root, its scenes and a scratch folder per test.
#![allow(dead_code)] // each test crate uses a part of it

use std::path::{Path, PathBuf};

/// The repository's root (this crate sits in `plugins/cli`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[path = "../../../../tests/support/scratch.rs"]
mod scratch_folder;
pub use scratch_folder::Scratch;

/// An empty scratch folder of this test process, named `name` (removed when the test passes).
pub fn scratch(name: &str) -> Scratch {
    scratch_folder::scratch("shiftlab_cli", name)
}

/// The `*.ron` files in `dir`, sorted.
pub fn ron_files(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    found.sort();
    found
}

/// The scenes of every plugin in `plugins/`, listed now (not a fixed list).
pub fn plugin_scenes() -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(root().join("plugins")).expect("plugins/") {
        let scenes = entry.expect("directory entry").path().join("scenes");
        if scenes.is_dir() {
            found.extend(ron_files(&scenes));
        }
    }
    found.sort();
    found
}

/// Every scene of the tree: `scenes/` and each plugin's.
pub fn scenes() -> Vec<PathBuf> {
    let mut found = ron_files(&root().join("scenes"));
    assert!(!found.is_empty(), "no scenes in scenes/");
    found.extend(plugin_scenes());
    found
}
