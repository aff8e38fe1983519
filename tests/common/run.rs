//! Small helpers that run the binary and read problems, shared by several
//! test files: a run's exit code and output, a refused run's message, a
//! problem's text or checked spec, a shipped problem loaded with overrides,
//! and what a run left behind.

use crate::common;

use common::{problem, stickslip, Command};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::process::Output;
use stickslip::{Problem, ProblemSpec};

pub fn stdout_of(args: &[&str]) -> String {
    let out = stickslip().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The stderr of a run that must exit 2.
pub fn refused(args: &[&str]) -> String {
    let run = stickslip().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr).to_string();
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("inf") && !stderr.contains("NaN"), "{stderr}");
    stderr
}

pub fn rng(salt: u64) -> (ChaCha8Rng, u64) {
    let seed = match std::env::var("PROPTEST_CASES") {
        Ok(_) => rand::random::<u64>(),
        Err(_) => 2026,
    } ^ salt;
    eprintln!("seed {seed}");
    (ChaCha8Rng::seed_from_u64(seed), seed)
}

/// Every temporary or backup file below `dir`.
pub fn leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return found;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') && (name.ends_with(".tmp") || name.ends_with(".old")) {
            found.push(path.clone());
        }
        if std::fs::symlink_metadata(&path).unwrap().is_dir() {
            found.extend(leftovers(&path));
        }
    }
    found
}

pub fn run_quiet(args: &[&std::ffi::OsStr]) -> Output {
    common::stickslip().arg("-q").args(args).output().unwrap()
}

/// Run the binary; (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    run_with(args, &[])
}

pub fn run_with(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = stickslip().args(args).envs(env.iter().copied()).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

pub fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

pub fn spec(text: &str) -> ProblemSpec {
    ProblemSpec::parse(text, "test", &[]).unwrap()
}

pub fn json_of(args: &[&str], file: &Path) -> serde_json::Value {
    let out = stickslip()
        .args(args)
        .arg(file)
        .arg("--format")
        .arg("json")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Run `stickslip args… FILE` on `text` written to a scratch file.
pub fn run_on(text: &str, args: &[&str]) -> std::process::Output {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(&file, text).unwrap();
    let mut cmd = stickslip();
    cmd.arg(args[0]).arg(&file).args(&args[1..]).current_dir(dir.path());
    cmd.output().unwrap()
}

pub fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub const SEED: &str = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
                    [friction]\nmu = 0.1\nstatic_ratio = 1.5\n";

pub fn problem_file(name: &str) -> String {
    std::fs::read_to_string(problem(name)).unwrap()
}

pub fn seed_sweep() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/seed-sweep.toml")
}

/// Run `command` in `dir`, expect exit 2 with both `output` and `input` in the message.
pub fn assert_refused(command: &mut Command, dir: &Path, output: &str, input: &str) {
    let out = command.current_dir(dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(output) && stderr.contains(input), "{stderr}");
    assert!(stderr.contains("the input file"), "{stderr}");
}

/// The problem file `name` with `--set` overrides, validated.
pub fn load(name: &str, sets: &[&str]) -> Problem {
    let overrides: Vec<stickslip::Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    Problem::load(&problem(name), &overrides).unwrap()
}

/// `stickslip simulate NAME ARGS…`: (exit code, stdout, stderr).
pub fn simulate(name: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::cargo_bin("stickslip")
        .unwrap()
        .arg("simulate")
        .arg(problem(name))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The metrics and a series of `problem`, from the same run settings.
pub fn metrics_and_series(
    problem: &Problem,
    step: f64,
) -> (stickslip::Metrics, Vec<stickslip::engine::trajectory::State>) {
    let metrics = problem.method().metrics(problem.design(), problem.duration()).unwrap();
    let series = problem
        .method()
        .sample(problem.design(), problem.duration(), step)
        .unwrap();
    (metrics, series)
}
