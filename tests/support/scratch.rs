//! Scratch folders for tests: one per test and process under the system's temp folder, removed
//! when the test passes and kept when it fails (to look into), so that no passing test leaves
//! files on a CI machine's or a developer's disk.
#![allow(dead_code)] // each test crate uses a part of it

use std::path::{Path, PathBuf};

/// A scratch folder that removes itself when dropped, unless the thread is panicking (a failed
/// assertion). Derefs to its path.
pub struct Scratch(PathBuf);

/// An empty scratch folder `<temp>/<prefix>_<pid>_<name>` (whatever was there removed first).
pub fn scratch(prefix: &str, name: &str) -> Scratch {
    let dir = unmade(prefix, name);
    std::fs::create_dir_all(&dir.0).expect("a scratch folder");
    dir
}

/// [`scratch`]'s folder not yet made (for code that must be the one to make it).
pub fn unmade(prefix: &str, name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("{prefix}_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    Scratch(dir)
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
