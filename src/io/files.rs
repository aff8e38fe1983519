//! The command line's files: the atomic writes of [`super::atomic`] for a run
//! that is the whole process, which records its temporary files and created
//! directories in a process-wide registry, so that SIGINT, SIGTERM and SIGHUP
//! remove them ([`clean_up_on_signals`]), and protects every file it reads
//! from being replaced by an output ([`protect_input`], [`read_input`]). A
//! device, FIFO or socket given as an output is written in place.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use super::atomic::{self, Run};
use crate::error::Error;

pub use super::atomic::{create_dir, resolved};

/// The command line's run: the process-wide registries below.
#[derive(Debug)]
pub struct Process;

/// An output file of the command line (see [`atomic::AtomicFile`]).
pub type AtomicFile = atomic::AtomicFile<Process>;

/// An output directory of the command line (see [`atomic::OutputDir`]).
pub type OutputDir = atomic::OutputDir<Process>;

/// Temporary files and created directories of this process that exist right
/// now. They are created, renamed and removed while holding the lock, so the
/// signal handler, which holds it until the process ends, sees a consistent set.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The files this run reads (device and inode, and the path as given):
/// an output that is one of them, directly or through links, is refused,
/// since replacing it would destroy the input.
static INPUTS: Mutex<Vec<(u64, u64, PathBuf)>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn inputs() -> MutexGuard<'static, Vec<(u64, u64, PathBuf)>> {
    INPUTS.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Run for Process {
    type Guard = MutexGuard<'static, Vec<PathBuf>>;
    const SPECIAL_FILES_IN_PLACE: bool = true;

    fn lock() -> Self::Guard {
        live()
    }

    fn add(guard: &mut Self::Guard, path: &Path) {
        guard.push(path.to_path_buf());
    }

    fn forget(guard: &mut Self::Guard, path: &Path) {
        guard.retain(|p| p != path);
    }

    fn input_at(m: &fs::Metadata) -> Option<PathBuf> {
        use std::os::unix::fs::MetadataExt;
        inputs()
            .iter()
            .find(|(dev, ino, _)| (*dev, *ino) == (m.dev(), m.ino()))
            .map(|(_, _, path)| path.clone())
    }
}

/// Protect the existing regular file at `path` (links followed) from being
/// written by this run: every file read is protected, and a command calls
/// this for inputs it reads only after its outputs are created.
pub fn protect_input(path: &Path) {
    use std::os::unix::fs::MetadataExt;
    if let Ok(m) = fs::metadata(path) {
        if m.is_file() {
            let mut inputs = inputs();
            if !inputs.iter().any(|(dev, ino, _)| (*dev, *ino) == (m.dev(), m.ino())) {
                inputs.push((m.dev(), m.ino(), path.to_path_buf()));
            }
        }
    }
}

/// Read an input of the run (UTF-8 text of at most `limit` bytes) and record it,
/// so that no output of the run replaces it.
pub fn read_input(path: &Path, limit: u64) -> Result<String, Error> {
    let text = crate::problem::spec::read_capped(path, limit)?;
    protect_input(path);
    Ok(text)
}

/// Check a set of output paths before anything is computed or written (see
/// [`atomic::check_outputs`]).
pub fn check_outputs(paths: &[&Path]) -> Result<(), Error> {
    atomic::check_outputs::<Process>(paths)
}

/// Commit several files as a set (see [`atomic::commit_all`]).
pub fn commit_all(files: Vec<AtomicFile>) -> Result<(), Error> {
    atomic::commit_all(files)
}

/// Write several files as a set (see [`atomic::write_all`]).
pub fn write_all<P: AsRef<Path>>(files: &[(P, Vec<u8>)]) -> Result<(), Error> {
    atomic::write_all::<Process, P>(files)
}

/// Remove what this process has in progress: temporary files, then the
/// directories created for them (newest first, so files go before their directory).
fn remove_live(live: &[PathBuf]) {
    for path in live.iter().rev() {
        if fs::remove_file(path).is_err() {
            let _ = fs::remove_dir(path);
        }
    }
}

/// Remove this process's temporary files and exit with 128 + the signal
/// number on SIGINT, SIGTERM or SIGHUP. Call it before any other thread
/// starts: the signals are blocked in every thread (threads inherit the
/// mask) and taken by one thread that waits for them, so the clean-up runs
/// as ordinary code rather than in a signal handler.
pub fn clean_up_on_signals() {
    // SAFETY: plain libc calls on a zeroed, then initialised, signal set.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, signal);
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        let waiter = std::thread::Builder::new().name("signals".into()).spawn(move || loop {
            let mut signal = 0;
            if libc::sigwait(&set, &mut signal) == 0 {
                // Held until the process ends: nothing new is created or renamed.
                let live = live();
                remove_live(&live);
                std::process::exit(128 + signal);
            }
        });
        if waiter.is_err() {
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        }
    }
}
