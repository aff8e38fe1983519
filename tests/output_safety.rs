//! Files are written atomically, a failing run leaves earlier results intact
//! and nothing half-written, the same input gives byte-identical output, and
//! every command's help shows a working example.

use crate::common;

use common::{names, problem};

use common::Command;

#[test]
fn a_write_that_fails_midway_leaves_the_earlier_result_intact() {
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("results");
    Command::cargo_bin("stickslip")
        .unwrap()
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let earlier = std::fs::read(out.join("sweep.csv")).unwrap();
    assert!(earlier.len() < 60_000);
    // A sweep of 200 000 rows into a file-size limit of 64 KiB: the write fails
    // with EFBIG part-way (SIGXFSZ ignored, so the process sees the error).
    let binary = common::cargo_bin("stickslip");
    let status = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 64; exec '{}' sweep '{}' --set 'sweep.friction.mu={{ from = 0.1, to = 0.5, steps = 200000 }}' --out '{}'",
            binary.display(),
            problem("seed-sweep.toml").display(),
            out.display()
        ))
        .output()
        .unwrap();
    assert_eq!(
        status.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(
        String::from_utf8_lossy(&status.stderr).contains("File too large"),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert_eq!(
        std::fs::read(out.join("sweep.csv")).unwrap(),
        earlier,
        "the earlier result changed"
    );
    assert_eq!(names(&out), ["sweep.csv"], "a temporary file was left behind");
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

#[test]
fn an_out_directory_that_cannot_be_made_is_bad_input_naming_out() {
    // A dangling link and a path under a file were raw system errors (exit 1).
    let dir = common::tempdir().unwrap();
    std::os::unix::fs::symlink(dir.path().join("nowhere"), dir.path().join("dangling")).unwrap();
    let seed = problem("seed-sweep.toml");
    let under_a_file = seed.join("results");
    for (out, reason) in [
        (dir.path().join("dangling"), "is a link to nothing".to_string()),
        (
            under_a_file.clone(),
            format!("creating {} failed", under_a_file.display()),
        ),
    ] {
        let assert = common::stickslip()
            .arg("sweep")
            .arg(&seed)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2);
        let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
        assert!(stderr.contains(&format!("--out = {}", out.display())), "{stderr}");
        assert!(stderr.contains(&reason), "{stderr}");
    }
    assert_eq!(names(dir.path()), ["dangling"]);
}

#[test]
fn a_full_device_is_named_when_the_rows_fill_it() {
    // Rows past the first buffer's worth are written by the sweep itself; its
    // errors said "sweep output" instead of naming standard output.
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let out = std::process::Command::new(common::cargo_bin("stickslip"))
        .args(["sweep", problem("seed-sweep.toml").to_str().unwrap()])
        .args([
            "--set",
            "sweep.system.drive_velocity={ from = 0.05, to = 0.5, steps = 1200 }",
        ])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        stderr.trim(),
        "error: standard output: No space left on device (os error 28)"
    );
}
