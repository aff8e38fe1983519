//! The one place that writes files. Every file is written atomically: into a
//! temporary file in the same directory, which is then renamed over the
//! target, so a failed run never leaves a half-written result.

use std::io::Write;
use std::path::Path;

use crate::error::Error;

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".stickslip-").suffix(".tmp");
    // Results are ordinary files, readable by others (tempfile's default is 0600).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut file = builder.tempfile_in(dir).map_err(io)?;
    file.write_all(bytes).map_err(io)?;
    file.as_file().sync_all().map_err(io)?;
    file.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// Write several files, none of them before all their contents exist; each
/// one atomically.
pub fn write_all(files: &[(&Path, Vec<u8>)]) -> Result<(), Error> {
    for (path, bytes) in files {
        write_atomic(path, bytes)?;
    }
    Ok(())
}
