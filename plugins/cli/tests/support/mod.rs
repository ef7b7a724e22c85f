//! What the CLI tests share: the repository's root and a scratch folder per test.
#![allow(dead_code)] // each test crate uses a part of it

use std::path::{Path, PathBuf};

/// The repository's root (this crate sits in `plugins/cli`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// An empty scratch folder of this test process, named `name`.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shiftlab_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
