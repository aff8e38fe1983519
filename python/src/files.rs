//! Files the package writes (a report, an identification's outputs): through
//! the library's atomic writes ([`atomic`]) as a [`Library`] run, so every file
//! of a call is written before any is renamed over its target, and a failure
//! leaves no half-written file; no registry of the process, and a target that
//! is a device, FIFO or socket is refused rather than written (or waited for).

use std::path::Path;

use stickslip_core::error::{Error, InputError};
use stickslip_core::io::atomic::{self, Library, OutputDir};

/// Refuse an empty output path (it would mean the current directory).
pub fn refuse_empty(dir: &Path) -> Result<(), Error> {
    if dir.as_os_str().is_empty() {
        return Err(InputError::option("out", "\"\"", "a directory path (\".\" for the current directory)").into());
    }
    Ok(())
}

/// Write `files` (`(name, bytes)`) into the directory `dir`, made if missing
/// (and removed again if the writes fail); the paths written, in order.
pub fn write_into(dir: &Path, files: Vec<(String, Vec<u8>)>) -> Result<Vec<String>, Error> {
    let out = OutputDir::<Library>::create("out", dir)?;
    let files: Vec<_> = files.into_iter().map(|(name, bytes)| (dir.join(name), bytes)).collect();
    atomic::write_all::<Library, _>(&files)?;
    out.keep();
    Ok(files.iter().map(|(path, _)| path.display().to_string()).collect())
}
