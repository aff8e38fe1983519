//! Atomic output files, with no state of its own: a file is written into a
//! temporary sibling of its target, which is renamed over the target only
//! once everything of a run has been written, so a failed run never leaves a
//! half-written result and earlier results stay intact.
//!
//! What is at the output path decides how it is written: a new or regular
//! file is replaced by rename (keeping an existing file's permission bits and
//! owner); a symbolic link is followed and its final target replaced (the
//! link stays a link); a device, FIFO or socket is written in place where the
//! [`Run`] allows it and refused otherwise; a directory is refused.
//! Temporary files are removed on every exit path the writer sees (errors and
//! panics, by [`Drop`]), and so are the output directories a run created and
//! left empty ([`OutputDir`]). No output replaces a file without any write
//! permission, or one the [`Run`] names as its input.
//!
//! What a run records beyond that is its [`Run`]'s: the command line's
//! (`io::files`, feature `cli`) keeps its temporary files in a process-wide
//! registry that its signal handling empties, and protects the files it
//! reads; [`Library`] records nothing, for a caller inside another program
//! (the Python package).

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::marker::PhantomData;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, InputError};

/// What the run that writes keeps of its writing: the paths it has in progress
/// (temporary files, directories it created), which it may remove on its own
/// (on a signal), the files it reads, which no output may replace, and whether
/// it writes a device, FIFO or socket in place.
pub trait Run {
    /// Held while a recorded path is created, renamed or removed, so that a
    /// clean-up holding it sees a consistent set.
    type Guard;
    /// Whether an output at a device, FIFO or socket is written in place
    /// (a write to a FIFO without a reader waits for one) or refused.
    const SPECIAL_FILES_IN_PLACE: bool;
    /// Hold the record.
    fn lock() -> Self::Guard;
    /// Record `path` as in progress.
    fn add(guard: &mut Self::Guard, path: &Path);
    /// `path` is no longer in progress.
    fn forget(guard: &mut Self::Guard, path: &Path);
    /// The input of the run that the existing file `m` is, if any.
    fn input_at(m: &fs::Metadata) -> Option<PathBuf>;
}

/// A run that records nothing and refuses special files: a library call
/// inside a program with its own signal handling and threads.
#[derive(Debug)]
pub struct Library;

impl Run for Library {
    type Guard = ();
    const SPECIAL_FILES_IN_PLACE: bool = false;
    fn lock() {}
    fn add((): &mut (), _: &Path) {}
    fn forget((): &mut (), _: &Path) {}
    fn input_at(_: &fs::Metadata) -> Option<PathBuf> {
        None
    }
}

/// The longest chain of symbolic links followed (the kernel's own limit).
const MAX_LINKS: usize = 40;

/// How a path is written, decided by what is there now.
enum Plan {
    /// Replaced by rename: `target` is the path after following symbolic
    /// links; `existing` is the metadata of a regular file there.
    Replace {
        target: PathBuf,
        existing: Option<fs::Metadata>,
    },
    /// A device, FIFO or socket: written in place through the path as given.
    InPlace,
}

fn plan<R: Run>(path: &Path) -> Result<Plan, Error> {
    let directory = || {
        Error::from(InputError::path(
            path.display().to_string(),
            "a directory",
            "a file to write (a new or regular file, a symbolic link to one, or a device)",
        ))
    };
    // The followed metadata first: a link into /proc/self/fd names a pipe
    // that has no path of its own, which only the kernel can follow.
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => return Err(directory()),
        Ok(m) if !m.is_file() => return in_place::<R>(path),
        _ => {}
    }
    let mut target = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&target) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Plan::Replace { target, existing: None }),
            Err(e) => return Err(Error::io(path, e)),
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&target).map_err(|e| Error::io(path, e))?;
                target = match target.parent() {
                    Some(parent) if link.is_relative() => parent.join(link),
                    _ => link,
                };
            }
            Ok(m) if m.is_dir() => return Err(directory()),
            Ok(m) if m.is_file() => {
                refuse_to_replace::<R>(path, &target, &m)?;
                return Ok(Plan::Replace {
                    target,
                    existing: Some(m),
                });
            }
            Ok(_) => return in_place::<R>(path),
        }
    }
    Err(InputError::path(
        path.display().to_string(),
        format!("a chain of more than {MAX_LINKS} symbolic links"),
        "a file to write",
    )
    .into())
}

/// The plan for a device, FIFO or socket at `path`, where the run writes one in place.
fn in_place<R: Run>(path: &Path) -> Result<Plan, Error> {
    match R::SPECIAL_FILES_IN_PLACE {
        true => Ok(Plan::InPlace),
        false => Err(InputError::path(
            path.display().to_string(),
            "a special file (a device, FIFO or socket)",
            "a new file or a regular file to replace (or a symbolic link to one)",
        )
        .into()),
    }
}

/// An existing regular file that may not be replaced: an input of this run,
/// or one that nobody may write (mode without any write bit; root could
/// replace it, but a file made read-only is meant to stay as it is).
fn refuse_to_replace<R: Run>(path: &Path, target: &Path, m: &fs::Metadata) -> Result<(), Error> {
    use std::os::unix::fs::PermissionsExt;
    if let Some(input) = R::input_at(m) {
        let through = if target == path {
            String::new()
        } else {
            format!(" (through symbolic links: {})", target.display())
        };
        return Err(InputError::path(
            path.display().to_string(),
            format!("the input file {}{through}", input.display()),
            format!(
                "an output apart from the command's inputs (writing it would destroy {})",
                input.display()
            ),
        )
        .into());
    }
    let mode = m.permissions().mode() & 0o7777;
    if mode & 0o222 == 0 {
        return Err(InputError::path(
            path.display().to_string(),
            format!("a read-only file (mode {mode:04o})"),
            "a new path or a file with write permission (remove it or make it writable first)",
        )
        .into());
    }
    Ok(())
}

/// Check a set of output paths before anything is computed or written:
/// each can be written (see [`AtomicFile::create`]) and none is given twice.
pub fn check_outputs<R: Run>(paths: &[&Path]) -> Result<(), Error> {
    let mut targets: Vec<(PathBuf, &Path)> = Vec::with_capacity(paths.len());
    for &path in paths {
        let target = match plan::<R>(path)? {
            Plan::Replace { target, .. } => target,
            Plan::InPlace => path.to_path_buf(),
        };
        refuse_twice(path, &target, targets.iter().map(|(t, p)| (t.as_path(), *p)))?;
        targets.push((target, path));
    }
    Ok(())
}

/// The error for `path` (whose target is `target`) when an earlier output already has that target.
fn refuse_twice<'a>(
    path: &Path,
    target: &Path,
    mut earlier: impl Iterator<Item = (&'a Path, &'a Path)>,
) -> Result<(), Error> {
    match earlier.find(|(t, _)| *t == target) {
        Some((_, other)) => Err(InputError::path(
            path.display().to_string(),
            format!("also given as {}", other.display()),
            "a different file for every output",
        )
        .into()),
        None => Ok(()),
    }
}

/// A file being written: bytes go to a temporary sibling of the target until
/// [`commit`] (or [`commit_all`]) renames it over the target. Dropped
/// without a commit, it removes itself.
///
/// [`commit`]: AtomicFile::commit
pub struct AtomicFile<R: Run> {
    /// The path as given, for messages.
    path: PathBuf,
    /// The path the temporary file replaces (links followed).
    target: PathBuf,
    /// `None` for a file written in place.
    temporary: Option<PathBuf>,
    writer: Option<BufWriter<File>>,
    /// Bytes written, and how many of them when the disk was last asked to sync.
    written: u64,
    synced: u64,
    /// Syncs the data written so far while more is written (a large file).
    background: Option<BackgroundSync>,
    /// Whether a regular file was at the target before.
    replaces: bool,
    run: PhantomData<R>,
}

/// A name in `path`'s directory that no other writer of this process or any
/// other uses at the same time.
fn temporary_sibling(path: &Path, suffix: &str) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().map_or("output".into(), |n| n.to_string_lossy());
    let unique = format!(
        ".{name}.{}.{}.{suffix}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    path.with_file_name(unique)
}

impl<R: Run> AtomicFile<R> {
    /// Start writing the output file `path`: a temporary sibling of its
    /// target (recorded by the run), or the file itself for a device, FIFO or
    /// socket. A directory or a file without write permission is refused.
    pub fn create(path: &Path) -> Result<AtomicFile<R>, Error> {
        let (file, target, temporary, replaces) = match plan::<R>(path)? {
            Plan::InPlace => {
                let file = OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| Error::io(path, e))?;
                (file, path.to_path_buf(), None, false)
            }
            Plan::Replace { target, existing } => {
                let temporary = temporary_sibling(&target, "tmp");
                let mut live = R::lock();
                let file = OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(&temporary)
                    .map_err(|e| Error::io(path, e))?;
                R::add(&mut live, &temporary);
                drop(live);
                if let Some(existing) = &existing {
                    keep_permissions(&file, existing).map_err(|e| Error::io(path, e))?;
                }
                (file, target, Some(temporary), existing.is_some())
            }
        };
        Ok(AtomicFile {
            path: path.to_path_buf(),
            target,
            temporary,
            // Writes of a buffer's size or more (a sweep's chunks) go straight to the file.
            writer: Some(BufWriter::with_capacity(64 << 10, file)),
            written: 0,
            synced: 0,
            background: None,
            replaces,
            run: PhantomData,
        })
    }

    /// A file holding `bytes`, not yet committed.
    pub fn with_bytes(path: &Path, bytes: &[u8]) -> Result<AtomicFile<R>, Error> {
        let mut file = AtomicFile::create(path)?;
        file.write_all(bytes).map_err(|e| file.io(e))?;
        Ok(file)
    }

    fn io(&self, source: std::io::Error) -> Error {
        Error::io(&self.path, source)
    }

    /// Flush (and sync a temporary file), so that only the rename is left.
    fn finish(&mut self) -> Result<(), Error> {
        let writer = self.writer.as_mut().expect("not yet committed");
        writer.flush().map_err(|e| Error::io(&self.path, e))?;
        if let Some(mut background) = self.background.take() {
            background.stop();
        }
        if self.temporary.is_some() {
            writer.get_ref().sync_all().map_err(|e| Error::io(&self.path, e))?;
        }
        Ok(())
    }

    /// Flush, sync and rename over the target.
    pub fn commit(self) -> Result<(), Error> {
        commit_all(vec![self])
    }
}

/// The existing file's permission bits and (where allowed) owner on its replacement.
fn keep_permissions(file: &File, existing: &fs::Metadata) -> std::io::Result<()> {
    use std::os::unix::fs::MetadataExt;
    file.set_permissions(existing.permissions())?;
    let now = file.metadata()?;
    if (now.uid(), now.gid()) != (existing.uid(), existing.gid()) {
        // Only root may give a file away; anyone else keeps their own.
        let _ = std::os::unix::fs::fchown(file, Some(existing.uid()), Some(existing.gid()));
    }
    Ok(())
}

impl<R: Run> Write for AtomicFile<R> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let writer = self.writer.as_mut().expect("not yet committed");
        let n = writer.write(buf)?;
        self.written += n as u64;
        if self.temporary.is_some() && self.written - self.synced >= SYNC_STEP {
            self.background
                .get_or_insert_with(|| BackgroundSync::start(writer.get_ref()))
                .request();
            self.synced = self.written;
        }
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.as_mut().expect("not yet committed").flush()
    }
}

/// How many bytes a large output writes between syncs in the background.
const SYNC_STEP: u64 = 16 << 20;

/// Syncs a file's data to the disk on a thread of its own while the file is
/// still being written, so that the sync before the rename has little left:
/// a virtual machine's disk takes about 1 ms per MB to sync, and a 120 MB
/// sweep waited 0.12 s at its end, with the workers done. A sync already
/// asked for and not yet started absorbs a new request.
struct BackgroundSync {
    requests: Option<std::sync::mpsc::SyncSender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl BackgroundSync {
    /// A thread that syncs `file`; without one (no handle or thread to be
    /// had) requests do nothing and the final sync does all the work.
    fn start(file: &File) -> BackgroundSync {
        let (requests, received) = std::sync::mpsc::sync_channel::<()>(1);
        let thread = file.try_clone().ok().and_then(|file| {
            std::thread::Builder::new()
                .name("sync".into())
                .spawn(move || {
                    // A failure here is not the file's: the final sync reports it.
                    for () in received {
                        let _ = file.sync_data();
                    }
                })
                .ok()
        });
        BackgroundSync {
            requests: thread.is_some().then_some(requests),
            thread,
        }
    }

    fn request(&self) {
        if let Some(requests) = &self.requests {
            let _ = requests.try_send(());
        }
    }

    /// Wait for the sync under way, if any, and end the thread.
    fn stop(&mut self) {
        self.requests.take();
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl Drop for BackgroundSync {
    fn drop(&mut self) {
        self.stop();
    }
}

impl<R: Run> Drop for AtomicFile<R> {
    fn drop(&mut self) {
        self.writer.take();
        if let Some(temporary) = self.temporary.take() {
            let mut live = R::lock();
            let _ = fs::remove_file(&temporary);
            R::forget(&mut live, &temporary);
        }
    }
}

/// Commit several files as a set: all are flushed first (any failure leaves
/// every target as it was), then all are renamed; if a rename fails, the
/// targets already replaced get their earlier content back. Files written
/// in place (devices, FIFOs) have no earlier content to keep.
pub fn commit_all<R: Run>(mut files: Vec<AtomicFile<R>>) -> Result<(), Error> {
    for (i, file) in files.iter().enumerate() {
        let earlier = files[..i].iter().map(|o| (o.target.as_path(), o.path.as_path()));
        refuse_twice(&file.path, &file.target, earlier)?;
    }
    for file in &mut files {
        file.finish()?;
    }
    // Renamed under the lock: a signal arriving now waits until the set is whole.
    let mut live = R::lock();
    let mut backups: Vec<Option<PathBuf>> = Vec::new();
    let mut failure = None;
    for file in &files {
        let Some(temporary) = &file.temporary else {
            backups.push(None);
            continue;
        };
        // A hard link keeps the earlier content reachable for a roll-back.
        let backup = file
            .replaces
            .then(|| temporary_sibling(&file.target, "old"))
            .and_then(|backup| fs::hard_link(&file.target, &backup).ok().map(|()| backup));
        if let Err(e) = fs::rename(temporary, &file.target) {
            if let Some(backup) = backup {
                let _ = fs::remove_file(backup);
            }
            failure = Some(file.io(e));
            break;
        }
        backups.push(backup);
    }
    let renamed = backups.len();
    for (file, backup) in files.iter().zip(&backups) {
        match (failure.is_some(), backup) {
            (true, Some(backup)) => {
                let _ = fs::rename(backup, &file.target);
            }
            (true, None) if file.temporary.is_some() && !file.replaces => {
                let _ = fs::remove_file(&file.target);
            }
            (false, Some(backup)) => {
                let _ = fs::remove_file(backup);
            }
            _ => {}
        }
    }
    for (k, file) in files.iter_mut().enumerate() {
        file.writer.take();
        if let Some(temporary) = file.temporary.take() {
            if k >= renamed {
                let _ = fs::remove_file(&temporary);
            }
            R::forget(&mut live, &temporary);
        }
    }
    failure.map_or(Ok(()), Err)
}

/// Write several files as a set: every temporary file is written before any
/// target is replaced (see [`commit_all`]).
pub fn write_all<R: Run, P: AsRef<Path>>(files: &[(P, Vec<u8>)]) -> Result<(), Error> {
    // Every path is checked before anything is written, even in place.
    check_outputs::<R>(&files.iter().map(|(path, _)| path.as_ref()).collect::<Vec<_>>())?;
    let mut pending = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        pending.push(AtomicFile::<R>::with_bytes(path.as_ref(), bytes)?);
    }
    commit_all(pending)
}

/// The error for an output directory (given with `flag`, e.g. `--out`) whose
/// path holds something other than a directory.
fn not_a_directory(flag: &str, path: &Path) -> Option<Error> {
    let what = match fs::metadata(path) {
        Ok(m) if m.is_dir() => return None,
        Ok(m) if m.is_file() => "an existing file",
        Ok(_) => "an existing special file",
        // Nothing there (or a dangling link, which create_dir reports with its path).
        Err(_) => return None,
    };
    Some(
        InputError::option(
            flag,
            path.display(),
            format!("a directory, new or existing ({} is {what})", path.display()),
        )
        .into(),
    )
}

/// Check that the output directory `path` (given with `flag`) is a directory or can be one.
fn check_dir(flag: &str, path: &Path) -> Result<(), Error> {
    not_a_directory(flag, path).map_or(Ok(()), Err)
}

/// Create the output directory `path` (given with `flag`) and its parents.
pub fn create_dir(flag: &str, path: &Path) -> Result<(), Error> {
    check_dir(flag, path)?;
    fs::create_dir_all(path).map_err(|source| not_creatable(flag, path, path, &source))
}

/// The error for an output directory `path` (given with `flag`) whose level
/// `level` could not be created: the path is the user's to change, so it is
/// bad input (exit 2), with the system's reason; a dangling link is named as one.
fn not_creatable(flag: &str, path: &Path, level: &Path, source: &std::io::Error) -> Error {
    let dangling =
        fs::symlink_metadata(level).is_ok_and(|m| m.file_type().is_symlink()) && fs::metadata(level).is_err();
    let reason = if dangling {
        format!("{} is a link to nothing", level.display())
    } else {
        format!("creating {} failed: {source}", level.display())
    };
    InputError::option(
        flag,
        path.display(),
        format!("a directory this run can create or write into ({reason})"),
    )
    .into()
}

/// `path` as the kernel reaches it once its missing levels exist: absolute,
/// links resolved as far as it exists, and `.` and `..` taken past that by
/// name (a level still to be created is a plain directory, so `new/..` is
/// where `new` is made). Compare outputs with inputs on this, not on the path
/// as written: `missing/..` is the current directory.
pub fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for component in absolute.components() {
        match component {
            Component::CurDir => {}
            // `out` has its links resolved, so its parent by name is the real one.
            Component::ParentDir => {
                out.pop();
            }
            other => {
                out.push(other);
                if let Ok(canonical) = fs::canonicalize(&out) {
                    out = canonical;
                }
            }
        }
    }
    out
}

/// An output directory, created if missing; the levels this run created are
/// removed again, if still empty, when the run fails or is interrupted, unless kept.
pub struct OutputDir<R: Run> {
    /// The directories created, outermost first.
    created: Vec<PathBuf>,
    /// The directory itself, [`resolved`].
    target: PathBuf,
    run: PhantomData<R>,
}

impl<R: Run> OutputDir<R> {
    /// Create the output directory `path` (given with the option `flag`, for
    /// messages) and its missing parents, remembering the levels created.
    pub fn create(flag: &str, path: &Path) -> Result<OutputDir<R>, Error> {
        check_dir(flag, path)?;
        // The levels missing now, outermost first: each is created (and
        // recorded by the run) one at a time.
        let mut missing: Vec<&Path> = path
            .ancestors()
            .take_while(|p| !p.as_os_str().is_empty() && fs::symlink_metadata(p).is_err())
            .collect();
        missing.reverse();
        let mut dir = OutputDir {
            created: Vec::new(),
            target: resolved(path),
            run: PhantomData,
        };
        for level in missing {
            let mut live = R::lock();
            match fs::create_dir(level) {
                Ok(()) => {
                    R::add(&mut live, level);
                    dir.created.push(level.to_path_buf());
                }
                // Made by another process meanwhile: not ours to remove.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(source) => return Err(not_creatable(flag, path, level, &source)),
            }
        }
        create_dir(flag, path)?;
        Ok(dir)
    }

    /// The run succeeded: the directories on the way to the output stay; a
    /// level created only to be left by `..` (`new` of `new/../out`) goes.
    pub fn keep(mut self) {
        let mut live = R::lock();
        for path in self.created.drain(..).rev() {
            if !self.target.starts_with(resolved(&path)) {
                let _ = fs::remove_dir(&path);
            }
            R::forget(&mut live, &path);
        }
    }
}

impl<R: Run> Drop for OutputDir<R> {
    fn drop(&mut self) {
        let mut live = R::lock();
        // Innermost first: a parent is empty only once its child is gone.
        for path in self.created.drain(..).rev() {
            let _ = fs::remove_dir(&path);
            R::forget(&mut live, &path);
        }
    }
}
