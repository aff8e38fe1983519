//! Independent references shared by the tests: designs and their exact
//! metrics, a brute-force simulation (also the benchmarks' baseline), an HTML
//! tree reader, a command runner, golden files and temporary directories.
#![allow(dead_code)]

pub mod brute_force;
pub mod cmd;
pub mod designs;
pub mod drive_train_reference;
pub mod html;
pub mod records;
pub mod run;

pub use cmd::{cargo_bin, contains, starts_with, Command};
pub use designs::*;

/// Cases per property test: `PROPTEST_CASES` if set (long runs), else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// CI runs a fixed set of inputs (reproducible); a long run with
/// `PROPTEST_CASES` set explores new ones each time.
pub fn seed() -> proptest::test_runner::RngSeed {
    match std::env::var("PROPTEST_CASES") {
        Ok(_) => proptest::test_runner::RngSeed::Random,
        Err(_) => proptest::test_runner::RngSeed::Fixed(2026),
    }
}

/// The binary, outside any job array whatever the test's environment.
pub fn stickslip() -> cmd::Command {
    let mut command = cmd::Command::cargo_bin("stickslip").unwrap();
    for name in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
    ] {
        command.env_remove(name);
    }
    command
}

/// A shipped problem file.
pub fn problem(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name)
}

/// The names in a directory, sorted.
pub fn names(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Run `stickslip -q COMMAND problems/PROBLEM --out OUT`, which must succeed:
/// the earlier result that a failing run must leave intact.
pub fn run_into(command: &str, problem_name: &str, out: &std::path::Path) {
    stickslip()
        .arg("-q")
        .arg(command)
        .arg(problem(problem_name))
        .arg("--out")
        .arg(out)
        .assert()
        .success();
}

/// Compares `actual` with the expected text in `tests/golden/NAME.txt`, byte for byte;
/// with `UPDATE_GOLDEN=1` in the environment it writes the file instead (review the diff).
pub fn assert_golden(name: &str, actual: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.txt"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        actual == expected,
        "{name}: output differs from {} (UPDATE_GOLDEN=1 rewrites it)\n--- expected\n{expected}\n--- actual\n{actual}",
        path.display()
    );
}

/// A fresh directory under the system's temporary directory, removed with everything in it
/// when dropped (std only: the `tempfile` crate would turn on `bitflags/std`, which rebuilds
/// the linear-algebra stack for `cargo test`).
pub struct TempDir(std::path::PathBuf);

impl TempDir {
    /// The directory.
    pub fn path(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A new, empty [`TempDir`].
pub fn tempdir() -> std::io::Result<TempDir> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    loop {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("stickslip-test-{}-{nanos}-{n}", std::process::id()));
        match std::fs::create_dir(&path) {
            Ok(()) => return Ok(TempDir(path)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}
