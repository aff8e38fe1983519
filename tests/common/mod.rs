//! Independent references shared by the tests (and the benchmarks' baseline).
#![allow(dead_code)]

pub mod brute_force;

use stickslip::{DamperPlacement, Design, DesignSpec, FrictionModel, FrictionSpec, Metrics, Motion, SystemSpec};

/// The metrics of a stiction design by its own (exact) engine, which cannot fail.
pub fn simulate(design: &Design) -> Metrics {
    stickslip::simulate(design).expect("the exact engine solves every stiction design")
}

/// [`simulate`] for `duration` seconds.
pub fn simulate_for(design: &Design, duration: f64) -> Metrics {
    stickslip::simulate_for(design, duration).expect("the exact engine solves every stiction design")
}

/// The exact motion of a stiction design.
pub fn motion(design: &Design) -> Motion {
    Motion::new(design).expect("a stiction design")
}

/// A stiction design from the reference paper's parameters.
pub fn design(mass: f64, stiffness: f64, zeta: f64, u: f64, mu: f64, ratio: f64, damper: DamperPlacement) -> Design {
    DesignSpec {
        system: SystemSpec {
            mass: Some(mass),
            stiffness: Some(stiffness),
            damping_ratio: Some(zeta),
            drive_velocity: Some(u),
            damper: Some(damper),
            ..Default::default()
        },
        friction: FrictionSpec {
            model: Some(FrictionModel::Stiction),
            mu: Some(mu),
            static_ratio: Some(ratio),
            ..Default::default()
        },
    }
    .validate()
    .expect("valid test design")
}

/// The reference paper's sample design.
pub fn seed_design() -> Design {
    design(1.0, 2.0, 0.141, 0.1, 0.1, 1.5, DamperPlacement::Drive)
}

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
pub fn stickslip() -> assert_cmd::Command {
    let mut command = assert_cmd::Command::cargo_bin("stickslip").unwrap();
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
