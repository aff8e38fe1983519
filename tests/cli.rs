//! The command line as a whole: every shipped problem runs, the same input
//! gives the same bytes, every command has help with a working example, and
//! `check`, completions, schema and `--verbose` behave.

use crate::common;

use common::run::{path_str, run};
use common::{names, problem, stickslip, Command};
use std::path::Path;

#[test]
fn every_problem_file_runs() {
    let mut count = 0;
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            stickslip().arg("simulate").arg(&path).assert().success();
            if text.contains("\n[measurement]") {
                let out = common::tempdir().unwrap();
                stickslip()
                    .arg("identify")
                    .arg(&path)
                    .arg("--out")
                    .arg(out.path())
                    .assert()
                    .success();
                assert!(out.path().join("identified.toml").exists(), "{}", path.display());
            }
            if text.contains("\n[sweep]") {
                let out = common::tempdir().unwrap();
                stickslip()
                    .arg("sweep")
                    .arg(&path)
                    .arg("--plot")
                    .arg("--out")
                    .arg(out.path())
                    .assert()
                    .success();
            }
            count += 1;
        }
    }
    assert!(count >= 2);
}

#[test]
fn verbose_lines_read_naturally_with_numbers_in_shortest_form() {
    let (_, _, lugre) = run(&["-v", "simulate", path_str(&problem("lugre-1995.toml"))]);
    assert!(
        lugre.contains("lugre friction, numerical engine (rtol 1e-8, atol 1e-8), simulated for 100 s"),
        "{lugre}"
    );
    let (_, _, exact) = run(&["-v", "simulate", path_str(&problem("seed-sample.toml"))]);
    assert!(
        exact.contains("stiction friction, exact engine (closed form, no tolerances)"),
        "{exact}"
    );
    for text in [&lugre, &exact] {
        assert!(
            !text.contains("0.00000001") && !text.contains("Exact") && !text.contains("Numerical"),
            "{text}"
        );
        assert!(text.contains("took "));
    }
}

#[test]
fn the_same_input_gives_byte_identical_output() {
    let dir = common::tempdir().unwrap();
    let runs: [(&str, &str, &[&str]); 7] = [
        ("simulate", "seed-sample.toml", &["--format", "json"]),
        ("simulate", "lugre-1995.toml", &["--format", "csv"]),
        ("min-damping", "design-slideway.toml", &["--format", "json"]),
        ("design", "design-slideway.toml", &["--format", "json"]),
        (
            "safe-region",
            "safe-region.toml",
            &[
                "--x",
                "friction.static_ratio",
                "--y",
                "system.damping_ratio",
                "--format",
                "csv",
            ],
        ),
        ("compare", "lugre-1995.toml", &["--format", "json"]),
        ("sweep", "seed-sweep.toml", &["--format", "json", "--threads", "2"]),
    ];
    for (command, file, args) in runs {
        let run = || {
            Command::cargo_bin("stickslip")
                .unwrap()
                .arg(command)
                .arg(problem(file))
                .args(args)
                .output()
                .unwrap()
                .stdout
        };
        let (a, b) = (run(), run());
        assert!(!a.is_empty());
        assert_eq!(a, b, "{command} {file}");
    }
    // A report, twice into the same directory: the same bytes in every file.
    let out = dir.path().join("report");
    let report = || {
        Command::cargo_bin("stickslip")
            .unwrap()
            .arg("report")
            .arg(problem("guideline-report.toml"))
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        names(&out)
            .into_iter()
            .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
            .collect::<Vec<_>>()
    };
    assert_eq!(report(), report());
}

#[test]
fn every_command_has_help_with_an_example() {
    for command in [
        "simulate",
        "sweep",
        "merge",
        "compare",
        "min-damping",
        "design",
        "safe-region",
        "report",
        "check",
        "completions",
        "schema",
    ] {
        let out = Command::cargo_bin("stickslip")
            .unwrap()
            .args([command, "--help"])
            .output()
            .unwrap();
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            out.status.success() && text.contains("Example"),
            "{command} --help has no example"
        );
    }
    // The examples work: run the simulate example as written.
    Command::cargo_bin("stickslip")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "simulate",
            "problems/seed-sample.toml",
            "--set",
            "system.damping_ratio=0.3",
            "--format",
            "json",
        ])
        .assert()
        .success();
}

#[test]
fn check_completions_and_schema_work() {
    Command::cargo_bin("stickslip")
        .unwrap()
        .arg("check")
        .arg(problem("design-slideway.toml"))
        .assert()
        .success()
        .stdout(common::contains(
            "valid (stiction design, exact engine, an envelope of 3 parameters, 3 design variables)",
        ));
    for shell in ["bash", "zsh", "fish"] {
        let out = Command::cargo_bin("stickslip")
            .unwrap()
            .args(["completions", shell])
            .output()
            .unwrap();
        assert!(
            out.status.success() && String::from_utf8_lossy(&out.stdout).contains("min-damping"),
            "{shell}"
        );
    }
    let out = Command::cargo_bin("stickslip").unwrap().arg("schema").output().unwrap();
    let schema: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(schema["title"], "ProblemSpec");
    assert_eq!(schema["additionalProperties"], false);
    for section in [
        "system",
        "friction",
        "simulation",
        "sweep",
        "envelope",
        "design",
        "report",
        "safe_region",
        "figure",
    ] {
        assert!(schema["properties"][section].is_object(), "schema lacks {section}");
    }
    assert_eq!(schema["$defs"]["SystemSpec"]["additionalProperties"], false);
    // --quiet silences notes; --verbose adds how the numbers were obtained.
    let dir = common::tempdir().unwrap();
    let quiet = Command::cargo_bin("stickslip")
        .unwrap()
        .arg("-q")
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(quiet.status.success() && quiet.stderr.is_empty());
    let verbose = Command::cargo_bin("stickslip")
        .unwrap()
        .arg("-v")
        .arg("simulate")
        .arg(problem("lugre-1995.toml"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&verbose.stderr);
    assert!(
        text.contains("lugre friction, numerical engine (rtol 1e-8, atol 1e-8)") && text.contains("took "),
        "{text}"
    );
}
