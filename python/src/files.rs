//! Files the package writes (a report, an identification's outputs): each
//! into a temporary file beside its target, all of them before any is renamed
//! over its target, so that a failure leaves no half-written file; a target that is not a regular file
//! (a directory, a device, a FIFO, a link) is refused, not replaced or written
//! through.

use std::fs;
use std::io::Write;
use std::path::Path;

use stickslip_core::error::{Error, InputError};

/// Write `files` (`(name, bytes)`) into the directory `dir`, made if missing;
/// the paths written, in order.
pub fn write_into(dir: &Path, files: Vec<(String, Vec<u8>)>) -> Result<Vec<String>, Error> {
    match fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(InputError::new(
                "out",
                dir.display(),
                "a directory, new or existing (this is another kind of file)",
            )
            .into())
        }
        Err(_) => fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?,
    }
    for (name, _) in &files {
        let path = dir.join(name);
        if let Ok(m) = fs::symlink_metadata(&path) {
            if !m.is_file() {
                return Err(InputError::new(
                    "out",
                    path.display(),
                    "a new file or a regular file to replace (this is a directory, a link or a special file)",
                )
                .into());
            }
        }
    }
    // Every temporary file is written before any target is replaced.
    let mut pending = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(&name);
        let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        let result = fs::File::create_new(&temporary).and_then(|mut f| f.write_all(&bytes).and_then(|()| f.sync_all()));
        pending.push((temporary, path));
        if let Err(e) = result {
            pending.iter().for_each(|(t, _)| drop(fs::remove_file(t)));
            return Err(Error::io(&pending[pending.len() - 1].1, e));
        }
    }
    let mut written = Vec::with_capacity(pending.len());
    for (k, (temporary, path)) in pending.iter().enumerate() {
        if let Err(e) = fs::rename(temporary, path) {
            pending[k..].iter().for_each(|(t, _)| drop(fs::remove_file(t)));
            return Err(Error::io(path, e));
        }
        written.push(path.display().to_string());
    }
    Ok(written)
}
