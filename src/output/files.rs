//! Writing into output folders so that nothing is lost, mixed or written elsewhere:
//! - an [`OutputLock`] holds a folder for one writer (a run, a sweep, a merge), so a second
//!   writer into the same folder stops at once instead of interleaving its files with the first's;
//! - a [`TempFile`] is created beside its target under a name no other writer uses, exclusively
//!   (never an existing file, never through a link someone planted there), and replaces the
//!   target by a rename only when it is complete; dropped before that (an error, a full disk), it
//!   is removed.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Name of the lock file in a locked output folder. It stays there between runs (removing it
/// while another process waits for it would let two writers in).
pub const LOCK_FILE: &str = ".shiftlab.lock";

/// An output folder held by this process: created if missing, then locked with an advisory
/// lock on [`LOCK_FILE`] that the system releases when this value is dropped or the process ends
/// however it ends (also by `kill -9`), so a killed run never leaves a stale lock behind.
#[derive(Debug)]
pub struct OutputLock {
    dir: PathBuf,
    _file: File,
}

impl OutputLock {
    /// Creates `dir` if need be and locks it; an error naming the folder if another process
    /// holds it or it cannot be created.
    pub fn acquire(dir: &Path) -> std::io::Result<OutputLock> {
        std::fs::create_dir_all(dir).map_err(|e| in_folder(dir, "cannot create the folder", e))?;
        let path = dir.join(LOCK_FILE);
        let mut options = OpenOptions::new();
        options.read(true).write(true).create(true).truncate(false);
        no_follow(&mut options);
        let file = options
            .open(&path)
            .map_err(|e| in_folder(dir, "cannot write into the folder", e))?;
        match file.try_lock() {
            Ok(()) => Ok(OutputLock {
                dir: dir.to_path_buf(),
                _file: file,
            }),
            Err(std::fs::TryLockError::WouldBlock) => Err(std::io::Error::new(
                std::io::ErrorKind::WouldBlock,
                format!(
                    "{} is in use by another shiftlab process (a run, sweep or merge writing \
                     there): wait for it to finish, or write elsewhere with --out",
                    dir.display()
                ),
            )),
            Err(std::fs::TryLockError::Error(e)) => {
                Err(in_folder(dir, "cannot lock the folder", e))
            }
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Longest folder name [`safe_name`] gives, in characters.
const MAX_NAME_CHARS: usize = 100;

/// `name` (a scene's name, a spec file's stem) as one plain folder name: letters, digits, `_`,
/// `-` and `.` kept, every other character (`/`, `\`, `:`, blanks, controls) made `_`, leading
/// dots dropped (no `..`, no hidden folder), at most 100 characters; `unnamed` if nothing is
/// left. A default output folder is `out/<safe name>`, so a scene named `../../x` or `/etc`
/// cannot send a run's files outside `out/`.
pub fn safe_name(name: &str) -> String {
    let kept: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let kept: String = kept
        .trim_start_matches('.')
        .chars()
        .take(MAX_NAME_CHARS)
        .collect();
    if kept.is_empty() {
        "unnamed".into()
    } else {
        kept
    }
}

fn in_folder(dir: &Path, what: &str, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {what}: {e}", dir.display()))
}

/// Makes `options` refuse to open a symbolic link (the last component of the path).
fn no_follow(options: &mut OpenOptions) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    #[cfg(not(unix))]
    let _ = options;
}

/// Opens `path` to append to it, refusing a symbolic link there.
pub fn open_append(path: &Path) -> std::io::Result<File> {
    let mut options = OpenOptions::new();
    options.append(true);
    no_follow(&mut options);
    options.open(path)
}

/// Temporary files made by this process so far: with the process id, a name no other writer
/// uses.
static TEMP_SERIAL: AtomicU64 = AtomicU64::new(0);

/// A file being written beside `target`, as `.<target name>.<pid>-<n>.tmp` in the same folder
/// (so that the rename stays on one file system), created exclusively: an existing file or a
/// link of that name is never opened. [`TempFile::commit`] renames it over the target (a link at
/// the target is replaced, not followed); dropped uncommitted, it is removed.
#[derive(Debug)]
pub struct TempFile {
    path: PathBuf,
    target: PathBuf,
    file: Option<File>,
}

impl TempFile {
    /// A new, empty temporary file for `target`.
    pub fn create(target: &Path) -> std::io::Result<TempFile> {
        let dir = target.parent().unwrap_or(Path::new(""));
        let name = target
            .file_name()
            .map_or("file".into(), |n| n.to_string_lossy().into_owned());
        let mut tries = 0;
        loop {
            let n = TEMP_SERIAL.fetch_add(1, Ordering::Relaxed);
            let path = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
            // create_new is O_CREAT | O_EXCL: it fails on any existing entry, a dangling link
            // included, instead of opening it.
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    return Ok(TempFile {
                        path,
                        target: target.to_path_buf(),
                        file: Some(file),
                    });
                }
                // A file left by an earlier process of the same id: take the next name.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && tries < 100 => {
                    tries += 1;
                }
                Err(e) => {
                    return Err(std::io::Error::new(
                        e.kind(),
                        format!("{}: cannot create a file there: {e}", path.display()),
                    ));
                }
            }
        }
    }

    /// The open file.
    pub fn file(&mut self) -> &mut File {
        self.file
            .as_mut()
            .expect("a temporary file is open until committed")
    }

    /// Where the file is being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file it will replace.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the file over its target.
    pub fn commit(mut self) -> std::io::Result<()> {
        drop(self.file.take());
        std::fs::rename(&self.path, &self.target)?;
        self.path = PathBuf::new();
        Ok(())
    }

    /// Syncs the file to the disk, then renames it over its target: after a crash the target is
    /// the old file or the whole new one.
    pub fn commit_synced(mut self) -> std::io::Result<()> {
        self.file().sync_all()?;
        self.commit()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.path.as_os_str().is_empty() {
            drop(self.file.take());
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Writes `path` through a [`TempFile`] (buffered) and renames it into place, so a reader never
/// sees half a file and a failed write leaves no temporary file behind.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut tmp = TempFile::create(path)?;
    write_buffered(&mut tmp, write)?;
    tmp.commit()
}

/// [`write_atomically`], synced to the disk before the rename.
pub fn write_atomically_synced(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut tmp = TempFile::create(path)?;
    write_buffered(&mut tmp, write)?;
    tmp.commit_synced()
}

fn write_buffered(
    tmp: &mut TempFile,
    write: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut out = BufWriter::new(tmp.file());
    write(&mut out)?;
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("shiftlab_files_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_safe_name_stays_one_folder_below_out() {
        for (name, safe) in [
            ("jeep_wj_45rfe_1_2", "jeep_wj_45rfe_1_2"),
            ("../../x", "_.._x"),
            ("/etc/cron.d", "_etc_cron.d"),
            ("..", "unnamed"),
            ("", "unnamed"),
            (".hidden", "hidden"),
            ("a b\\c:d\n", "a_b_c_d_"),
            ("växellåda", "växellåda"),
        ] {
            assert_eq!(safe_name(name), safe, "{name:?}");
            let path = Path::new("out").join(safe_name(name));
            assert_eq!(path.components().count(), 2, "{name:?}");
            assert_eq!(path.parent(), Some(Path::new("out")));
        }
        assert_eq!(safe_name(&"x".repeat(500)).len(), 100);
    }

    #[test]
    fn a_locked_folder_refuses_a_second_writer_until_released() {
        let dir = scratch("lock").join("out");
        let first = OutputLock::acquire(&dir).expect("free folder");
        let e = OutputLock::acquire(&dir).expect_err("held");
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
        assert!(e.to_string().contains("in use by another shiftlab"), "{e}");
        drop(first);
        OutputLock::acquire(&dir).expect("released");
    }

    #[test]
    fn a_temporary_file_is_exclusive_and_gone_unless_committed() {
        let dir = scratch("temp");
        let target = dir.join("summary.json");
        let mut a = TempFile::create(&target).unwrap();
        let b = TempFile::create(&target).unwrap();
        assert_ne!(a.path(), b.path(), "every writer has its own name");
        a.file().write_all(b"{}").unwrap();
        let leftover = b.path().to_path_buf();
        drop(b);
        assert!(!leftover.exists(), "an uncommitted file is removed");
        a.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "{}");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file is left");
        // A failed write leaves nothing either.
        let failed = write_atomically(&dir.join("trace.csv"), |_| {
            Err(std::io::Error::other("disk full"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_is_replaced_never_followed() {
        let dir = scratch("link");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        let target = dir.join("summary.json");
        std::os::unix::fs::symlink(&victim, &target).unwrap();
        write_atomically(&target, |w| w.write_all(b"{}")).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "{}");
        assert!(!target.symlink_metadata().unwrap().file_type().is_symlink());
        // A link planted as the lock file is refused.
        let locked = dir.join("locked");
        std::fs::create_dir_all(&locked).unwrap();
        std::os::unix::fs::symlink(&victim, locked.join(LOCK_FILE)).unwrap();
        assert!(OutputLock::acquire(&locked).is_err());
        assert!(open_append(&target).is_ok());
        assert!(open_append(&locked.join(LOCK_FILE)).is_err());
    }
}
