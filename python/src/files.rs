//! Files the package writes (a report, an identification's outputs): each
//! into a temporary file beside its target, all of them before any is renamed
//! over its target, so that a failure leaves no half-written file; a target that is not a regular file
//! (a directory, a device, a FIFO, a link) is refused, not replaced or written
//! through.

use std::fs;
use std::io::Write;
use std::path::Path;

use std::sync::atomic::{AtomicU64, Ordering};

use stickslip_core::error::{Error, InputError};

/// Numbers the temporary files of this process, so that two threads writing
/// into one directory never share one.
static TEMPORARY: AtomicU64 = AtomicU64::new(0);

/// Refuse an empty output path (it would mean the current directory).
pub fn refuse_empty(dir: &Path) -> Result<(), Error> {
    if dir.as_os_str().is_empty() {
        return Err(InputError::option("out", "\"\"", "a directory path (\".\" for the current directory)").into());
    }
    Ok(())
}

/// Write `files` (`(name, bytes)`) into the directory `dir`, made if missing;
/// the paths written, in order.
pub fn write_into(dir: &Path, files: Vec<(String, Vec<u8>)>) -> Result<Vec<String>, Error> {
    match fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(InputError::option(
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
                let what = if m.is_dir() {
                    "a directory"
                } else {
                    "a link or a special file"
                };
                let allowed = format!("a new file or a regular file to replace ({} is {what})", path.display());
                return Err(InputError::option("out", path.display(), allowed).into());
            }
        }
    }
    // Every temporary file is written before any target is replaced.
    let mut pending = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(&name);
        let number = TEMPORARY.fetch_add(1, Ordering::Relaxed);
        let temporary = dir.join(format!(".{name}.{}-{number}.tmp", std::process::id()));
        let created = fs::File::create_new(&temporary);
        let result = created.and_then(|mut f| {
            let written = f.write_all(&bytes).and_then(|()| f.sync_all());
            if written.is_err() {
                let _ = fs::remove_file(&temporary);
            }
            written
        });
        if let Err(e) = result {
            // Only the temporary files made here are removed.
            pending.iter().for_each(|(t, _)| drop(fs::remove_file(t)));
            return Err(Error::io(&path, e));
        }
        pending.push((temporary, path));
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
