//! Inputs refused by name before any work: derived quantities that would
//! overflow (blamed on the fields the user gave, never printed as inf or
//! NaN), model parameters beyond what the numerical engine resolves, axes and
//! lists that repeat a value, and two axes of one either-or pair.

use crate::common;

use common::{problem, stickslip};

/// The stderr of a run that must exit 2.
fn refused(args: &[&str]) -> String {
    let run = stickslip().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr).to_string();
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("inf") && !stderr.contains("NaN"), "{stderr}");
    stderr
}

fn sample() -> String {
    problem("seed-sample.toml").display().to_string()
}

#[test]
fn critical_damping_of_a_huge_mass_and_stiffness_does_not_overflow() {
    let file = sample();
    stickslip()
        .args([
            "simulate",
            &file,
            "--set",
            "system.mass=1e155",
            "--set",
            "system.stiffness=1e155",
        ])
        .assert()
        .success();
}

#[test]
fn an_overflowing_derived_force_or_damping_names_the_fields_given() {
    let file = sample();
    // F_c = μ m g fits, F_s = 1.5 F_c does not: named by the ratio and F_c's sources.
    let stderr = refused(&[
        "simulate",
        &file,
        "--set",
        "system.mass=1.79e308",
        "--set",
        "system.damping_ratio=0",
    ]);
    assert!(
        stderr.contains(
            "--set system.mass=1.79e308: friction.static_ratio, friction.mu, system.mass = 1.5, 0.1, 1.79e308"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("friction.static_force"), "{stderr}");
    let stderr = refused(&[
        "simulate",
        &file,
        "--set",
        "system.damping_ratio=1e200",
        "--set",
        "system.mass=1e200",
        "--set",
        "system.stiffness=1e200",
    ]);
    assert!(
        stderr.contains("system.damping_ratio, system.stiffness, system.mass = 1e200, 1e200, 1e200"),
        "{stderr}"
    );
    assert!(
        stderr.contains("damping c = 2ζ √(k m) (here about 2e400 N·s/m)"),
        "{stderr}"
    );
    // Gravity is named only when it is written.
    let stderr = refused(&[
        "simulate",
        &file,
        "--set",
        "friction.mu=1e300",
        "--set",
        "system.mass=1e300",
    ]);
    assert!(
        stderr.contains("friction.mu, system.mass = 1e300, 1e300: must be"),
        "{stderr}"
    );
}

#[test]
fn viscous_friction_beyond_the_explicit_solver_is_refused_by_name() {
    let stribeck = problem("stribeck-unstable.toml").display().to_string();
    for value in ["1e5", "1e10"] {
        let set = format!("friction.viscous={value}");
        let stderr = refused(&["simulate", &stribeck, "--set", &set]);
        assert!(
            stderr.contains(&format!("--set {set}: friction.viscous = ")),
            "{stderr}"
        );
        assert!(
            stderr.contains("must be at most 28283.8712475 N·s/m for this design"),
            "{stderr}"
        );
        assert!(!stderr.contains("simulation.duration"), "{stderr}");
    }
    let lugre = problem("lugre-1995.toml").display().to_string();
    let stderr = refused(&["simulate", &lugre, "--set", "friction.sigma2=1e5"]);
    assert!(
        stderr.contains("--set friction.sigma2=1e5: friction.sigma2 = 100000: must be at most"),
        "{stderr}"
    );
    // A LuGre damper that stiff is refused too: its velocity margin is integrated explicitly.
    let stderr = refused(&["simulate", &lugre, "--set", "system.damping=1e7"]);
    assert!(stderr.contains("system.damping_ratio = "), "{stderr}");
}

#[test]
fn viscous_friction_just_inside_its_bound_is_simulated() {
    let stribeck = problem("stribeck-unstable.toml").display().to_string();
    stickslip()
        .args([
            "simulate",
            &stribeck,
            "--set",
            "friction.viscous=2e4",
            "--format",
            "json",
        ])
        .assert()
        .success();
}

#[test]
fn a_sweep_axis_with_repeated_values_is_refused() {
    let file = problem("seed-sweep.toml").display().to_string();
    let stderr = refused(&["sweep", &file, "--set", "sweep.friction.mu=[0.1,0.1,0.1]"]);
    assert!(
        stderr.contains("sweep.friction.mu = 0.1 listed twice: must be a list of distinct numbers"),
        "{stderr}"
    );
    // Zero and minus zero are one value.
    refused(&["sweep", &file, "--set", "sweep.friction.mu=[0.2,-0.0,0.0]"]);
    let stderr = refused(&["sweep", &file, "--set", "sweep.friction.mu={from=0.1,to=0.1,steps=3}"]);
    assert!(
        stderr.contains("sweep.friction.mu.steps = 3: must be 1 or as few steps"),
        "{stderr}"
    );
    // One value, and distinct ones, still sweep.
    stickslip()
        .args(["sweep", &file, "--set", "sweep.friction.mu={from=0.1,to=0.1,steps=1}"])
        .assert()
        .success();
}

#[test]
fn a_damping_table_with_a_repeated_value_is_refused() {
    let text = std::fs::read_to_string(problem("guideline-report.toml")).unwrap();
    let repeated = text.replace("[1.10, 1.25, 1.40, 1.55, 1.80]", "[1.10, 1.25, 1.10]");
    assert_ne!(repeated, text);
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(&file, repeated).unwrap();
    let out = dir.path().join("out");
    let stderr = refused(&["report", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(
        stderr.contains("report.damping_table.friction.static_ratio = 1.1 listed twice"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn compare_refuses_a_model_named_twice() {
    let file = problem("compare-models.toml").display().to_string();
    let stderr = refused(&["compare", &file, "--models", "stiction,stiction"]);
    assert!(
        stderr.contains("--models = stiction,stiction: must be each friction model once"),
        "{stderr}"
    );
}

#[test]
fn safe_region_refuses_two_axes_of_one_either_or_pair() {
    let file = problem("safe-region.toml").display().to_string();
    let stderr = refused(&[
        "safe-region",
        &file,
        "--x",
        "system.damping_ratio",
        "--y",
        "system.damping",
    ]);
    assert!(
        stderr.contains("--y = system.damping: must be a parameter other than --x = system.damping_ratio and its either-or partner system.damping"),
        "{stderr}"
    );
    refused(&[
        "safe-region",
        &file,
        "--x",
        "friction.static_force",
        "--y",
        "friction.static_ratio",
    ]);
    // From the file, the axis is named as the file writes it.
    let dir = common::tempdir().unwrap();
    let own = dir.path().join("p.toml");
    let text = std::fs::read_to_string(problem("seed-sample.toml")).unwrap();
    std::fs::write(
        &own,
        format!("{text}\n[safe_region]\nx = \"friction.mu\"\ny = \"friction.kinetic_force\"\n"),
    )
    .unwrap();
    let stderr = refused(&["safe-region", own.to_str().unwrap()]);
    assert!(
        stderr.contains(": safe_region.y = friction.kinetic_force: must be a parameter other than safe_region.x"),
        "{stderr}"
    );
}

#[test]
fn a_refused_default_duration_is_named_as_the_default() {
    use stickslip::engine::method::default_duration_named;
    use stickslip::error::{Error, InputError};
    let refusal = Error::from(InputError::new("simulation.duration", "59.35", "at most about 46 s"));
    let named = default_duration_named(refusal).to_string();
    assert!(
        named.starts_with("the default simulation.duration = 59.35: must be at most about 46 s"),
        "{named}"
    );
    assert!(named.contains("none is given"), "{named}");
    // Any other field stays as it is.
    let other = Error::from(InputError::new("system.mass", "-1", "> 0"));
    assert_eq!(
        default_duration_named(other).to_string(),
        "system.mass = -1: must be > 0"
    );
}
