//! Regression tests of the hostile tester's findings on files and messages:
//! an output that is an input (F5), job-array messages (F7), messages that
//! name what the user wrote (F8), and leftovers and special outputs (F10).

use crate::common;

use common::{names, problem};

use common::stickslip;
use std::os::unix::fs::{symlink, PermissionsExt};
use std::path::{Path, PathBuf};

use common::Command;

/// A copy of the problem `name` in `dir`, and its text.
fn copy(name: &str, dir: &Path) -> (PathBuf, Vec<u8>) {
    let path = dir.join(name);
    std::fs::copy(problem(name), &path).unwrap();
    (path.clone(), std::fs::read(&path).unwrap())
}

/// Run `command` in `dir`, expect exit 2 with both `output` and `input` in the message.
fn assert_refused(command: &mut Command, dir: &Path, output: &str, input: &str) {
    let out = command.current_dir(dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(output) && stderr.contains(input), "{stderr}");
    assert!(stderr.contains("the input file"), "{stderr}");
}

#[test]
fn finding_05_an_output_equal_to_the_problem_file_is_refused() {
    let dir = common::tempdir().unwrap();
    let (mine, text) = copy("seed-sample.toml", dir.path());
    assert_refused(
        stickslip().args(["-q", "simulate", "seed-sample.toml", "--series", "seed-sample.toml"]),
        dir.path(),
        "seed-sample.toml = the input file seed-sample.toml",
        "seed-sample.toml",
    );
    assert_eq!(std::fs::read(&mine).unwrap(), text, "--series");
    // --plot is refused for the name alone (not .svg), and the file is kept too.
    let out = stickslip()
        .args(["-q", "simulate", "seed-sample.toml", "--plot", "seed-sample.toml"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--plot = seed-sample.toml"));
    assert_eq!(std::fs::read(&mine).unwrap(), text, "--plot");
    // Through a symbolic link and through a hard link.
    symlink("seed-sample.toml", dir.path().join("link.csv")).unwrap();
    std::fs::hard_link(&mine, dir.path().join("hard.svg")).unwrap();
    assert_refused(
        stickslip().args(["-q", "simulate", "seed-sample.toml", "--series", "link.csv"]),
        dir.path(),
        "link.csv",
        "seed-sample.toml",
    );
    assert_refused(
        stickslip().args(["-q", "simulate", "seed-sample.toml", "--plot", "hard.svg"]),
        dir.path(),
        "hard.svg",
        "seed-sample.toml",
    );
    assert_eq!(std::fs::read(&mine).unwrap(), text);
    assert!(std::fs::symlink_metadata(dir.path().join("link.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn finding_05_sweep_rows_figures_and_manifest_linked_to_the_problem_file_are_refused() {
    let dir = common::tempdir().unwrap();
    let (sw, text) = copy("seed-sweep.toml", dir.path());
    for (name, extra) in [
        ("sweep.csv", &[][..]),
        ("sticking_time-mu-damping_ratio-map.svg", &["--plot"][..]),
        ("shard.json", &["--shard", "1/2"][..]),
    ] {
        let out = dir.path().join(format!("o-{name}"));
        std::fs::create_dir(&out).unwrap();
        symlink("../seed-sweep.toml", out.join(name)).unwrap();
        assert_refused(
            stickslip()
                .args(["-q", "sweep", "seed-sweep.toml", "--out"])
                .arg(&out)
                .args(extra),
            dir.path(),
            name,
            "seed-sweep.toml",
        );
        assert_eq!(std::fs::read(&sw).unwrap(), text, "{name}");
        // Nothing was written beside the link.
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1, "{name}");
    }
}

#[test]
fn finding_05_report_and_safe_region_outputs_linked_to_the_problem_file_are_refused() {
    let dir = common::tempdir().unwrap();
    let (report, report_text) = copy("guideline-report.toml", dir.path());
    std::fs::create_dir(dir.path().join("r")).unwrap();
    symlink("../guideline-report.toml", dir.path().join("r/report.md")).unwrap();
    assert_refused(
        stickslip().args(["-q", "report", "guideline-report.toml", "--out", "r"]),
        dir.path(),
        "report.md",
        "guideline-report.toml",
    );
    assert_eq!(std::fs::read(&report).unwrap(), report_text);
    assert_eq!(std::fs::read_dir(dir.path().join("r")).unwrap().count(), 1);

    let (region, region_text) = copy("safe-region.toml", dir.path());
    std::fs::create_dir(dir.path().join("s")).unwrap();
    symlink("../safe-region.toml", dir.path().join("s/safe-intervals.csv")).unwrap();
    assert_refused(
        stickslip().args([
            "-q",
            "safe-region",
            "safe-region.toml",
            "--x",
            "system.drive_velocity",
            "--out",
            "s",
        ]),
        dir.path(),
        "safe-intervals.csv",
        "safe-region.toml",
    );
    assert_eq!(std::fs::read(&region).unwrap(), region_text);
}

#[test]
fn finding_05_merge_refuses_an_output_linked_to_a_shard_file() {
    let dir = common::tempdir().unwrap();
    for k in 1..=2 {
        stickslip()
            .args(["-q", "sweep"])
            .arg(problem("seed-sweep.toml"))
            .args(["--shard", &format!("{k}/2"), "--out", &format!("shard-{k}")])
            .current_dir(dir.path())
            .assert()
            .success();
    }
    let rows = std::fs::read(dir.path().join("shard-1/sweep.csv")).unwrap();
    std::fs::create_dir(dir.path().join("all")).unwrap();
    symlink("../shard-1/sweep.csv", dir.path().join("all/sweep.csv")).unwrap();
    assert_refused(
        stickslip().args(["-q", "merge", "shard-1", "shard-2", "--out", "all"]),
        dir.path(),
        "all/sweep.csv",
        "shard-1/sweep.csv",
    );
    assert_eq!(std::fs::read(dir.path().join("shard-1/sweep.csv")).unwrap(), rows);
}

/// A sweep of the sample file in a job array given by `env`: exit code and stderr.
fn job_array(env: &[(&str, &str)], args: &[&str]) -> (Option<i32>, String) {
    let dir = common::tempdir().unwrap();
    let out = stickslip()
        .args(["-q", "sweep"])
        .arg(problem("seed-sweep.toml"))
        .args(args)
        .args(["--out", "o"])
        .envs(env.iter().copied())
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(!dir.path().join("o").exists(), "an output directory was left");
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn finding_07_shards_zero_is_refused_as_such() {
    let expected = (Some(2), "error: --shards = 0: must be a whole number ≥ 1\n".to_string());
    assert_eq!(job_array(&[("SLURM_ARRAY_TASK_ID", "2")], &["--shards", "0"]), expected);
    assert_eq!(job_array(&[], &["--shards", "0"]), expected);
    assert_eq!(
        job_array(&[("SLURM_ARRAY_TASK_ID", "0"), ("SLURM_ARRAY_TASK_COUNT", "0")], &[]),
        (
            Some(2),
            "error: SLURM_ARRAY_TASK_COUNT = 0: must be a whole number ≥ 1\n".to_string()
        )
    );
}

#[test]
fn finding_07_a_task_id_beyond_the_shards_is_named_with_its_variable() {
    assert_eq!(
        job_array(&[("SLURM_ARRAY_TASK_ID", "4")], &["--shards", "4"]),
        (
            Some(2),
            "error: SLURM_ARRAY_TASK_ID = 4 (0-based, as SLURM_ARRAY_TASK_MIN is not set), which gives shard 5: must be a value from 0 to 3 (shards 1 to 4, as --shards = 4)\n"
                .to_string()
        )
    );
    assert_eq!(
        job_array(
            &[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "3")
            ],
            &[]
        ),
        (
            Some(2),
            "error: SLURM_ARRAY_TASK_ID = 4 (counted from SLURM_ARRAY_TASK_MIN = 1), which gives shard 4: must be a value from 1 to 3 (shards 1 to 3, as SLURM_ARRAY_TASK_COUNT = 3)\n"
                .to_string()
        )
    );
    assert_eq!(
        job_array(&[("JOB_COMPLETION_INDEX", "7")], &["--shards", "4"]),
        (
            Some(2),
            "error: JOB_COMPLETION_INDEX = 7 (0-based), which gives shard 8: must be a value from 0 to 3 (shards 1 to 4, as --shards = 4)\n"
                .to_string()
        )
    );
}

#[test]
fn finding_07_two_job_array_variables_that_disagree_are_refused() {
    assert_eq!(
        job_array(
            &[("SLURM_ARRAY_TASK_ID", "2"), ("JOB_COMPLETION_INDEX", "3")],
            &["--shards", "4"]
        ),
        (
            Some(2),
            "error: SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX = 2, 3 (shard 3, shard 4): must be the same shard from both (or only one of them set)\n"
                .to_string()
        )
    );
    // Agreeing, they pick that shard.
    let dir = common::tempdir().unwrap();
    stickslip()
        .args(["-q", "sweep"])
        .arg(problem("seed-sweep.toml"))
        .args(["--shards", "4", "--out", "o"])
        .envs([("SLURM_ARRAY_TASK_ID", "2"), ("JOB_COMPLETION_INDEX", "2")])
        .current_dir(dir.path())
        .assert()
        .success();
    let manifest = std::fs::read_to_string(dir.path().join("o/shard.json")).unwrap();
    assert!(manifest.contains("\"shard\": 3,"), "{manifest}");
}

#[test]
fn finding_08_margin_errors_name_the_flag_and_the_number_as_written() {
    for command in ["min-damping", "design"] {
        stickslip()
            .arg(command)
            .arg(problem("min-damping.toml"))
            .arg("--margin=-1e-9")
            .assert()
            .code(2)
            .stderr("error: --margin = -1e-9: must be a number from 0 to 1 (the velocity margin v_min/u)\n");
    }
    // From --set, the --set and the file's field are named.
    stickslip()
        .arg("min-damping")
        .arg(problem("min-damping.toml"))
        .args(["--set", "design.margin=2"])
        .assert()
        .code(2)
        .stderr(common::starts_with(
            "error: --set design.margin=2: design.margin = 2: must be a number from 0 to 1",
        ));
}

#[test]
fn finding_08_a_number_beyond_double_precision_is_called_one() {
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .args(["--set", "system.mass=1e400"])
        .assert()
        .code(2)
        .stderr(common::contains(
            "`1e400` is a number out of the range of double precision",
        ))
        .stderr(common::contains("string").not());
    // A string that is meant as one stays one (and is refused by its field).
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .args(["--set", "friction.model=infinite"])
        .assert()
        .code(2)
        .stderr(common::contains("out of the range").not());
}

#[test]
fn finding_08_sweep_out_an_existing_file_is_bad_input() {
    let dir = common::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "keep").unwrap();
    stickslip()
        .args(["-q", "sweep"])
        .arg(problem("seed-sweep.toml"))
        .args(["--out", "afile"])
        .current_dir(dir.path())
        .assert()
        .code(2)
        .stderr("error: --out = afile: must be a directory, new or existing (afile is an existing file)\n");
    assert_eq!(std::fs::read(dir.path().join("afile")).unwrap(), b"keep");
}

#[test]
fn finding_08_the_envelope_offers_only_parameters_it_accepts() {
    let base = std::fs::read_to_string(problem("seed-sample.toml")).unwrap();
    for (entry, value) in [
        ("friction.stribeck_velocity", "unknown parameter"),
        ("simulation.duration", "not a parameter of the design"),
    ] {
        let dir = common::tempdir().unwrap();
        let path = dir.path().join("p.toml");
        std::fs::write(&path, format!("{base}\n[envelope]\n{entry} = [1]\n")).unwrap();
        let out = stickslip().arg("min-damping").arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(
            stderr,
            format!(
                "error: {}: envelope.{entry} = {value}: must be a parameter of the design, one of system.mass, system.stiffness, system.damping_ratio, system.damping, system.drive_velocity, system.gravity, friction.mu, friction.kinetic_force, friction.static_ratio, friction.static_force\n",
                path.display()
            )
        );
    }
}

#[test]
fn finding_08_threads_errors_give_one_range() {
    let message = |n: &str| -> String {
        let out = stickslip()
            .args(["-q", "sweep"])
            .arg(problem("seed-sweep.toml"))
            .args(["--threads", n])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        stderr.split_once(": must be ").unwrap().1.to_string()
    };
    let zero = message("0");
    assert!(zero.starts_with("a whole number from 1 to "), "{zero}");
    assert_eq!(zero, message("100000"));
}

/// Interrupt a long sweep into `out` (relative to `dir`) once its rows file is being written.
fn interrupt_sweep(dir: &Path, out: &str) {
    // 2.7 million points: several seconds of rows after the temporary file appears.
    let mut child = std::process::Command::new(common::cargo_bin("stickslip"))
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .args([
            "--set",
            "sweep.friction.mu={ from = 0.1, to = 0.5, steps = 20000 }",
            "--out",
            out,
        ])
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deepest = dir.join(out);
    let started = std::time::Instant::now();
    while !deepest.exists() || !names(&deepest).iter().any(|n| n.ends_with(".tmp")) {
        assert!(started.elapsed().as_secs() < 60, "no temporary file appeared");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
}

#[test]
fn finding_10_sigint_removes_every_directory_level_the_sweep_created() {
    let dir = common::tempdir().unwrap();
    interrupt_sweep(dir.path(), "new/sub/deeper");
    assert!(names(dir.path()).is_empty(), "left: {:?}", names(dir.path()));
    // A level that existed before stays.
    std::fs::create_dir(dir.path().join("kept")).unwrap();
    interrupt_sweep(dir.path(), "kept/a/b");
    assert_eq!(names(dir.path()), ["kept"]);
    assert!(names(&dir.path().join("kept")).is_empty());
}

#[test]
fn finding_10_help_into_a_full_device_is_an_error() {
    for args in [&["--help"][..], &["--version"], &["simulate", "--help"]] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out = std::process::Command::new(common::cargo_bin("stickslip"))
            .args(args)
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr),
            "error: standard output: No space left on device (os error 28)\n"
        );
    }
    // Anywhere else, help is still a success.
    stickslip()
        .arg("--help")
        .assert()
        .success()
        .stdout(common::contains("Usage: stickslip"));
}

#[test]
fn finding_10_a_file_without_write_permission_is_not_overwritten() {
    let dir = common::tempdir().unwrap();
    let ro = dir.path().join("ro.csv");
    std::fs::write(&ro, "keep\n").unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o400)).unwrap();
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .args(["--series", "ro.csv"])
        .current_dir(dir.path())
        .assert()
        .code(2)
        .stdout("")
        .stderr("error: ro.csv = a read-only file (mode 0400): must be a new path or a file with write permission (remove it or make it writable first)\n");
    assert_eq!(std::fs::read(&ro).unwrap(), b"keep\n");
    assert_eq!(names(dir.path()), ["ro.csv"]);
    // A file writable by its owner only is still replaced (and keeps its mode).
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o600)).unwrap();
    stickslip()
        .args(["-q", "simulate"])
        .arg(problem("seed-sample.toml"))
        .args(["--series", "ro.csv"])
        .current_dir(dir.path())
        .assert()
        .success();
    assert!(std::fs::read_to_string(&ro).unwrap().starts_with("t,x,v"));
    assert_eq!(std::fs::metadata(&ro).unwrap().permissions().mode() & 0o777, 0o600);
}

#[test]
fn finding_10_design_lists_only_parameters_that_change() {
    let run = |format: &str| -> String {
        let out = stickslip()
            .arg("design")
            .arg(problem("design-slideway.toml"))
            .args(["--format", format])
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let table = run("table");
    assert!(!table.contains("+0.00%") && !table.contains("-0.00%"), "{table}");
    assert!(
        table.contains("(unchanged: system.stiffness = 5000000, system.mass = 250)"),
        "{table}"
    );
    let json: serde_json::Value = serde_json::from_str(&run("json")).unwrap();
    let changes = json["changes"].as_array().unwrap();
    assert_eq!(changes.len(), 1, "{json}");
    assert_eq!(changes[0]["param"], "system.damping_ratio");
    assert_eq!(
        json["unchanged"],
        serde_json::json!(["system.stiffness", "system.mass"])
    );
    // The CSV keeps a row per varied parameter (its alternative is on it), with the exact old value.
    let csv = run("csv");
    assert!(csv.contains("\nsystem.mass,250,250,0,0,"), "{csv}");
    assert!(csv.contains("\nsystem.stiffness,5000000,5000000,0,0,"), "{csv}");
}
