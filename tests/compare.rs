//! `compare` reaches every model from any file: `[compare.MODEL]` sections
//! (or `--set compare.MODEL.key=…`) carry the other models' friction keys, and
//! a model left out is named. Each compared column is checked against
//! `simulate` of the same design written by hand as a file of that model, and
//! a difference that rounds to zero is printed without a sign.

use crate::common;

use common::run::refused;
use common::{problem, stickslip};
use std::process::Output;

fn run(args: &[&str]) -> Output {
    stickslip().args(args).output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    out
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&ok(args).stdout).unwrap()
}

fn path(name: &str) -> String {
    problem(name).to_str().unwrap().to_string()
}

/// A problem file with `body` in a temporary directory (kept alive by the returned guard).
fn file(body: &str) -> (common::TempDir, String) {
    let dir = common::tempdir().unwrap();
    let p = dir.path().join("p.toml");
    std::fs::write(&p, body).unwrap();
    let s = p.to_str().unwrap().to_string();
    (dir, s)
}

/// The metrics `simulate --format json` prints for the problem text `body`.
fn simulated(body: &str) -> serde_json::Value {
    let (_dir, p) = file(body);
    json(&["simulate", &p, "--format", "json"])
}

/// Every metric of a compared model equals `simulate`'s value of the same name.
fn assert_same_metrics(compared: &serde_json::Value, simulated: &serde_json::Value, what: &str) {
    let compared = compared.as_object().unwrap();
    assert!(compared.len() >= 9, "{what}: {compared:?}");
    for (name, value) in compared {
        assert_eq!(Some(value), simulated.get(name), "{what}: {name}");
    }
}

const SAMPLE_SYSTEM: &str =
    "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\ndamper = \"drive\"\n";
const SAMPLE_FORCES: &str = "mu = 0.1\nstatic_ratio = 1.5\n";
const UNSTABLE_SYSTEM: &str =
    "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.4\ndrive_velocity = 0.1\ndamper = \"drive\"\n";
const UNSTABLE_FORCES: &str = "kinetic_force = 1.0\nstatic_force = 1.5\n";

#[test]
fn a_stiction_file_compares_with_stribeck_through_set() {
    let seed = path("seed-sample.toml");
    let args = [
        "compare",
        seed.as_str(),
        "--models",
        "stiction,stribeck",
        "--set",
        "compare.stribeck.stribeck_velocity=0.1",
    ];
    let table = text(&ok(&args).stdout);
    let header = table.lines().next().unwrap();
    assert!(header.contains("stiction") && header.contains("stribeck"), "{table}");
    let mut with_json = args.to_vec();
    with_json.extend(["--format", "json"]);
    let out = json(&with_json);
    assert_eq!(out["models"][0]["model"], "stiction");
    assert_eq!(out["models"][1]["model"], "stribeck");
    assert_same_metrics(
        &out["models"][0]["metrics"],
        &json(&["simulate", &seed, "--format", "json"]),
        "stiction",
    );
    let stribeck = simulated(&format!(
        "{SAMPLE_SYSTEM}[friction]\nmodel = \"stribeck\"\n{SAMPLE_FORCES}stribeck_velocity = 0.1\n"
    ));
    assert_same_metrics(&out["models"][1]["metrics"], &stribeck, "stribeck");
    // A different Stribeck velocity is a different column: the key is used.
    let other = json(&[
        "compare",
        &seed,
        "--models",
        "stribeck",
        "--set",
        "compare.stribeck.stribeck_velocity=0.01",
        "--format",
        "json",
    ]);
    assert_ne!(other["models"][0]["metrics"]["period"], stribeck["period"]);
}

#[test]
fn a_stribeck_file_compares_with_lugre_through_set() {
    let unstable = path("stribeck-unstable.toml");
    let sigma = [
        "--set",
        "compare.lugre.sigma0=1e5",
        "--set",
        "compare.lugre.sigma1=316.2",
    ];
    let lugre_file = |vs: f64| {
        simulated(&format!(
            "{UNSTABLE_SYSTEM}[friction]\nmodel = \"lugre\"\n{UNSTABLE_FORCES}sigma0 = 1e5\nsigma1 = 316.2\n\
             sigma2 = 0.0\nstribeck_velocity = {vs}\n"
        ))
    };
    // The Stribeck velocity carries over from the file's own law…
    let mut args = vec![
        "compare",
        unstable.as_str(),
        "--models",
        "stribeck,lugre",
        "--format",
        "json",
    ];
    args.extend(sigma);
    let out = json(&args);
    assert_eq!(out["models"][1]["model"], "lugre");
    assert_same_metrics(&out["models"][1]["metrics"], &lugre_file(0.1), "lugre, v_s carried");
    assert_same_metrics(
        &out["models"][0]["metrics"],
        &json(&["simulate", &unstable, "--format", "json"]),
        "stribeck",
    );
    // …unless [compare.lugre] gives its own.
    args.extend(["--set", "compare.lugre.stribeck_velocity=0.05"]);
    let out = json(&args);
    assert_same_metrics(&out["models"][1]["metrics"], &lugre_file(0.05), "lugre, v_s given");
    assert_ne!(lugre_file(0.05)["period"], lugre_file(0.1)["period"]);
}

#[test]
fn a_viscous_key_of_the_target_replaces_the_carried_viscous_term() {
    // lugre-1995's σ2 = 0.4 becomes Stribeck's σ_v unless [compare.stribeck] gives one.
    let lugre = path("lugre-1995.toml");
    let stribeck_file = |viscous: f64| {
        simulated(&format!(
            "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.0\ndrive_velocity = 0.1\ndamper = \"ground\"\n\
             [friction]\nmodel = \"stribeck\"\nkinetic_force = 1.0\nstatic_force = 1.5\n\
             stribeck_velocity = 0.001\nviscous = {viscous}\n[simulation]\nduration = 100.0\n"
        ))
    };
    let carried = json(&["compare", &lugre, "--models", "stribeck", "--format", "json"]);
    assert_same_metrics(&carried["models"][0]["metrics"], &stribeck_file(0.4), "σ2 carried");
    let given = json(&[
        "compare",
        &lugre,
        "--models",
        "stribeck",
        "--set",
        "compare.stribeck.viscous=0.1",
        "--format",
        "json",
    ]);
    assert_same_metrics(&given["models"][0]["metrics"], &stribeck_file(0.1), "σ_v given");
}

#[test]
fn the_shipped_comparison_file_runs_all_three_models() {
    let file = path("compare-models.toml");
    let out = ok(&["compare", &file]);
    assert!(out.stderr.is_empty(), "{}", text(&out.stderr));
    let header = text(&out.stdout).lines().next().unwrap().to_string();
    let columns: Vec<&str> = header.split_whitespace().collect();
    assert_eq!(
        columns,
        ["metric", "stiction", "stribeck", "Δ", "rel", "lugre", "Δ", "rel"]
    );
    let out = json(&["compare", &file, "--format", "json"]);
    // [compare] changes nothing for the file's own model.
    let seed = json(&["simulate", &path("seed-sample.toml"), "--format", "json"]);
    assert_eq!(json(&["simulate", &file, "--format", "json"]), seed);
    assert_same_metrics(&out["models"][0]["metrics"], &seed, "stiction");
    let stribeck = simulated(&format!(
        "{SAMPLE_SYSTEM}[friction]\nmodel = \"stribeck\"\n{SAMPLE_FORCES}stribeck_velocity = 0.001\n\
         stribeck_exponent = 2.0\nviscous = 0.0\n"
    ));
    assert_same_metrics(&out["models"][1]["metrics"], &stribeck, "stribeck");
    let lugre = simulated(&format!(
        "{SAMPLE_SYSTEM}[friction]\nmodel = \"lugre\"\n{SAMPLE_FORCES}sigma0 = 1.0e5\nsigma1 = 316.22776601683796\n\
         sigma2 = 0.0\nstribeck_velocity = 0.001\nstuck_velocity = 1.0e-4\n"
    ));
    assert_same_metrics(&out["models"][2]["metrics"], &lugre, "lugre");
    let check = text(&ok(&["check", &file]).stdout);
    assert!(
        check.contains("valid") && check.contains("compare keys of stribeck and lugre"),
        "{check}"
    );
}

#[test]
fn a_model_without_its_keys_is_refused_when_asked_for_and_named_when_left_out() {
    let seed = path("seed-sample.toml");
    let out = run(&["compare", &seed, "--models", "stiction,stribeck"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let stderr = text(&out.stderr);
    assert_eq!(
        stderr,
        format!("error: {seed}: ")
            + "compare.stribeck.stribeck_velocity = missing: must be a finite number > 0 (m/s), needed to \
         compare with model stribeck (add a [compare.stribeck] section or --set compare.stribeck.stribeck_velocity=…)\n"
    );
    // Every missing key of LuGre at once.
    let out = run(&["compare", &seed, "--models", "lugre"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    for key in ["sigma0", "sigma1", "stribeck_velocity"] {
        assert!(stderr.contains(&format!("compare.lugre.{key} = missing")), "{stderr}");
    }
    assert!(!stderr.contains("friction."), "{stderr}");

    // The default list runs what it can and names the rest.
    let out = ok(&["compare", &seed]);
    let header = text(&out.stdout).lines().next().unwrap().to_string();
    assert_eq!(header.split_whitespace().collect::<Vec<_>>(), ["metric", "stiction"]);
    assert_eq!(
        text(&out.stderr),
        "compare: stribeck left out: needs compare.stribeck.stribeck_velocity (add a [compare.stribeck] section \
         or --set compare.stribeck.stribeck_velocity=…)\n\
         compare: lugre left out: needs compare.lugre.sigma0, compare.lugre.sigma1 and \
         compare.lugre.stribeck_velocity (add a [compare.lugre] section or --set compare.lugre.sigma0=…)\n"
    );
    let quiet = ok(&["-q", "compare", &seed]);
    assert!(quiet.stderr.is_empty(), "{}", text(&quiet.stderr));
    assert_eq!(quiet.stdout, out.stdout);

    // A Stribeck file's Stribeck velocity carries over, so LuGre lacks only the bristles.
    let out = ok(&["compare", &path("stribeck-unstable.toml")]);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("compare: lugre left out: needs compare.lugre.sigma0 and compare.lugre.sigma1 ("),
        "{stderr}"
    );
    // Given the keys, the default list takes the model in.
    let out = ok(&["compare", &seed, "--set", "compare.stribeck.stribeck_velocity=0.1"]);
    assert!(text(&out.stdout).lines().next().unwrap().contains("stribeck"));
    let stderr = text(&out.stderr);
    assert!(
        !stderr.contains("stribeck left out") && stderr.contains("lugre left out"),
        "{stderr}"
    );
}

#[test]
fn a_model_that_cannot_be_converted_is_named_too() {
    // The viscous term of a LuGre law cannot join a damper at the drive.
    let (_dir, p) = file(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.3\ndrive_velocity = 0.1\ndamper = \"drive\"\n\
         [friction]\nmodel = \"lugre\"\nkinetic_force = 1.0\nstatic_force = 1.5\nsigma0 = 1e5\nsigma1 = 316.0\n\
         sigma2 = 0.4\nstribeck_velocity = 0.001\n[simulation]\nduration = 20.0\n",
    );
    let out = ok(&["compare", &p]);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("compare: stiction left out: system.damper = drive: must be \"ground\""),
        "{stderr}"
    );
    assert!(!text(&out.stdout).lines().next().unwrap().contains("stiction"));
}

#[test]
fn bad_compare_sections_are_refused_naming_the_key() {
    let base = format!("{SAMPLE_SYSTEM}[friction]\n{SAMPLE_FORCES}");
    // A key of another law: unknown, with its line and column.
    let (_d, p) = file(&format!("{base}[compare.stribeck]\nsigma0 = 1\n"));
    let out = run(&["compare", &p]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("line 11, column 1"), "{stderr}");
    assert!(
        stderr.contains("unknown field `sigma0`, expected one of `stribeck_velocity`"),
        "{stderr}"
    );
    // The stiction model has no keys of its own.
    let (_d, p) = file(&format!("{base}[compare.stiction]\n"));
    let out = run(&["check", &p]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("unknown field `stiction`, expected `stribeck` or `lugre`"));

    // The file's own model's keys belong in [friction].
    let out = run(&[
        "compare",
        &path("stribeck-unstable.toml"),
        "--set",
        "compare.stribeck.stribeck_velocity=0.2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr),
        "error: --set compare.stribeck.stribeck_velocity=0.2: compare.stribeck.stribeck_velocity = 0.2: must be \
         absent with model = \"stribeck\": \
         [friction] holds the file's own model's keys (friction.stribeck_velocity)\n"
    );
    let (_d, p) = file(&format!("{base}[compare.lugre]\nsigma0 = 1e5\n"));
    let out = run(&["simulate", &p, "--set", "friction.model=lugre"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("compare.lugre.sigma0 = 100000: must be absent with model = \"lugre\""));

    // A bad value: refused by every command that reads the file, listed by check.
    let (_d, p) = file(&format!("{base}[compare.stribeck]\nstribeck_velocity = -1\n"));
    let message = "compare.stribeck.stribeck_velocity = -1: must be a finite number > 0 (m/s)";
    for command in ["compare", "simulate", "check"] {
        let out = run(&[command, &p]);
        assert_eq!(out.status.code(), Some(2), "{command}");
        assert!(out.stdout.is_empty(), "{command}");
        let expected = match command {
            // check lists its problems, however many.
            "check" => format!("error: {p}: 1 problem:\n  {message}\n"),
            _ => format!("error: {p}: {message}\n"),
        };
        assert_eq!(text(&out.stderr), expected, "{command}");
    }
    let out = run(&[
        "check",
        &p,
        "--set",
        "friction.mu=0",
        "--set",
        "compare.lugre.sigma1=nan",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    for expected in [
        "3 problems",
        "friction.mu = 0: must be",
        message,
        "compare.lugre.sigma1 = NaN: must be a finite number ≥ 0 (N·s/m)",
    ] {
        assert!(stderr.contains(expected), "{expected}: {stderr}");
    }
    let out = run(&[
        "simulate",
        &path("seed-sample.toml"),
        "--set",
        "compare.lugre.stuck_velocity=0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr),
        "error: --set compare.lugre.stuck_velocity=0: compare.lugre.stuck_velocity = 0: must be a finite number > 0 \
         (m/s)\n"
    );
}

#[test]
fn limits_of_the_converted_design_name_the_compare_key() {
    let out = run(&[
        "compare",
        &path("seed-sample.toml"),
        "--models",
        "lugre",
        "--set",
        "compare.lugre.sigma0=1e12",
        "--set",
        "compare.lugre.sigma1=1",
        "--set",
        "compare.lugre.stribeck_velocity=0.001",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.starts_with("error: --set compare.lugre.sigma0=1e12: compare.lugre.sigma0 = 1000000000000: must be"),
        "{stderr}"
    );
    assert!(stderr.contains("1e9 × system.stiffness"), "{stderr}");
    // A default of [compare.lugre] that the design does not allow is named there too.
    let out = run(&[
        "compare",
        &path("seed-sample.toml"),
        "--models",
        "lugre",
        "--set",
        "compare.lugre.sigma0=1e5",
        "--set",
        "compare.lugre.sigma1=316.2",
        "--set",
        "compare.lugre.stribeck_velocity=1e-5",
        "--set",
        "system.drive_velocity=5e-4",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("seed-sample.toml: compare.lugre.stuck_velocity = 0.0001: must be"),
        "{stderr}"
    );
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
fn a_difference_that_rounds_to_zero_is_printed_without_a_sign() {
    use stickslip::model::design::DamperPlacement;
    use stickslip::model::friction::FrictionModel;
    // Two designs 1e-12 apart: every difference rounds to 0.000%, some of them from below.
    let a = common::simulate(&common::design(1.0, 2.0, 0.141, 0.1, 0.1, 1.5, DamperPlacement::Drive));
    let b = common::simulate(&common::design(
        1.0 + 1e-12,
        2.0,
        0.141,
        0.1,
        0.1,
        1.5,
        DamperPlacement::Drive,
    ));
    let results = [(FrictionModel::Stiction, a), (FrictionModel::Stiction, b)];
    let differences = stickslip::query::compare::relative_differences(&results);
    assert!(differences[1]
        .iter()
        .flatten()
        .flatten()
        .any(|d| *d < 0.0 && d.abs() < 5e-6));
    let table = stickslip::report::table::comparison_table(&results, stickslip::model::units::Units::Linear);
    assert!(!table.contains("-0.000%") && !table.contains("+0.000%"), "{table}");
    assert!(table.matches("0.000%").count() >= 5, "{table}");
}
