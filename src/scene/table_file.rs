//! Reading a file that a scene names (a gain table): only a regular `.ron` file of bounded size,
//! so that a scene cannot make the loader block on a FIFO or a device, read a huge file into
//! memory, or show the start of an unrelated file (`/etc/passwd`) in its error message.

use std::io::Read;
use std::path::Path;

/// Largest file a scene may name, bytes. The calibration's gain table is about 20 kB.
pub const MAX_TABLE_BYTES: u64 = 16 << 20;

/// The text of the file at `path` that a scene names as its `what`, or why it may not be read.
pub fn read(path: &Path, what: &str) -> Result<String, String> {
    if path.extension().is_none_or(|e| e != "ron") {
        return Err(format!(
            "{}: a {what} is a `.ron` file; this one is not named so",
            path.display()
        ));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    // Opening a FIFO for reading waits for a writer; without blocking it opens at once, and the
    // check below turns it away. A regular file reads as usual.
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options
        .open(path)
        .map_err(|e| format!("{}: cannot read the {what}: {e}", path.display()))?;
    // The kind of what was opened, not of what the path named a moment before.
    let meta = file
        .metadata()
        .map_err(|e| format!("{}: cannot read the {what}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!(
            "{}: a {what} must be a regular file, and this is not (a folder, a FIFO or a device)",
            path.display()
        ));
    }
    if meta.len() > MAX_TABLE_BYTES {
        return Err(format!(
            "{}: the {what} is {} bytes, more than the {MAX_TABLE_BYTES} a {what} may have",
            path.display(),
            meta.len()
        ));
    }
    let mut text = String::new();
    file.take(MAX_TABLE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| format!("{}: cannot read the {what}: {e}", path.display()))?;
    Ok(text)
}
