//! Regression tests of issue #10's file defects: merge checks its inputs
//! (2, 14), writing never replaces what is not a regular file (3), no
//! temporary file survives any exit and output sets are committed whole (4),
//! input and thread counts are bounded (9), completions on a full device (11)
//! and --shards outside a job array (14).

use crate::common;

use common::{names, problem};

use common::stickslip;
use std::io::Write;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};

use stickslip::io::files as output;

/// The shards 1..=n of the seed sweep in `root/s1` … `root/sn`.
fn shards(root: &Path, n: u64, format: &str) -> Vec<PathBuf> {
    (1..=n)
        .map(|k| {
            let dir = root.join(format!("s{k}"));
            stickslip()
                .arg("-q")
                .arg("sweep")
                .arg(problem("seed-sweep.toml"))
                .args(["--format", format, "--shard", &format!("{k}/{n}"), "--out"])
                .arg(&dir)
                .assert()
                .success();
            dir
        })
        .collect()
}

/// Merge `dirs` into `root/merged`: the exit code and stderr; a refused merge writes nothing.
fn merge(root: &Path, dirs: &[PathBuf]) -> (i32, String) {
    let out = root.join("merged");
    let run = stickslip()
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let code = run.status.code().unwrap();
    if code != 0 {
        assert!(!out.exists(), "a refused merge left {}", out.display());
    }
    (code, String::from_utf8_lossy(&run.stderr).into_owned())
}

fn assert_refused(root: &Path, dirs: &[PathBuf], names_shard: &Path, says: &str) {
    let (code, stderr) = merge(root, dirs);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains(&format!("merge = {}: ", names_shard.display())) && stderr.contains(says),
        "{stderr}"
    );
}

#[test]
fn defect_02_merge_refuses_a_truncated_shard() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    let rows = dirs[1].join("sweep.csv");
    let bytes = std::fs::read(&rows).unwrap();
    std::fs::write(&rows, &bytes[..bytes.len() - 30]).unwrap();
    assert_refused(root.path(), &dirs, &dirs[1], "cut short");
    // Cut at a line end: a whole row is missing.
    let text = String::from_utf8(bytes).unwrap();
    let without_last = &text[..text[..text.len() - 1].rfind('\n').unwrap() + 1];
    std::fs::write(&rows, without_last).unwrap();
    assert_refused(root.path(), &dirs, &dirs[1], "sweep.csv has 224 rows: must be 225 rows");
}

#[test]
fn defect_02_merge_refuses_a_changed_byte() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "csv");
    let rows = dirs[0].join("sweep.csv");
    let text = std::fs::read_to_string(&rows).unwrap();
    // One digit of one value: the row still parses, only the checksum sees it.
    let at = text.find("\n0.1,").unwrap() + 3;
    let mut bytes = text.into_bytes();
    bytes[at] = b'7';
    std::fs::write(&rows, bytes).unwrap();
    assert_refused(
        root.path(),
        &dirs,
        &dirs[0],
        "the file changed after the sweep wrote it",
    );
}

#[test]
fn defect_02_merge_refuses_extra_or_duplicated_rows() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    // A directory holding another shard's rows.
    std::fs::copy(dirs[0].join("sweep.csv"), dirs[1].join("sweep.csv")).unwrap();
    assert_refused(root.path(), &dirs, &dirs[1], "checksum");
    // A row twice.
    let dirs = shards(&root.path().join("again"), 3, "csv");
    let rows = dirs[2].join("sweep.csv");
    let text = std::fs::read_to_string(&rows).unwrap();
    let last = text.lines().last().unwrap().to_string();
    std::fs::write(&rows, format!("{text}{last}\n")).unwrap();
    assert_refused(root.path(), &dirs, &dirs[2], "has more than 225 rows");
    // The same directory twice.
    let twice = [dirs[0].clone(), dirs[0].clone(), dirs[1].clone()];
    let (code, stderr) = merge(root.path(), &twice);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("merge = shards [1, 1, 2]: must be each of the shards 1 to 3 exactly once"),
        "{stderr}"
    );
}

#[test]
fn defect_02_merge_refuses_a_bad_json_row() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "json");
    let rows = dirs[1].join("sweep.json");
    let text = std::fs::read_to_string(&rows).unwrap();
    std::fs::write(&rows, text.replacen("\"sticking_time\":", "\"sticking_time\"", 1)).unwrap();
    assert_refused(
        root.path(),
        &dirs,
        &dirs[1],
        "line 2 of sweep.json is not a JSON object",
    );
    // Undamaged, the same shards merge into valid JSON.
    std::fs::write(&rows, text).unwrap();
    assert_eq!(merge(root.path(), &dirs).0, 0);
    let merged: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root.path().join("merged/sweep.json")).unwrap()).unwrap();
    assert_eq!(merged.as_array().unwrap().len(), 675);
}

#[test]
fn defect_02_merge_refuses_huge_shard_counts() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "csv");
    let manifest = dirs[0].join("shard.json");
    let original = std::fs::read_to_string(&manifest).unwrap();
    for huge in ["18446744073709551615", "1000000000"] {
        for dir in &dirs {
            let path = dir.join("shard.json");
            let text = std::fs::read_to_string(&path).unwrap();
            let edited = text.lines().map(|l| {
                if l.trim_start().starts_with("\"shards\"") {
                    format!("  \"shards\": {huge},")
                } else {
                    l.to_string()
                }
            });
            std::fs::write(&path, edited.collect::<Vec<_>>().join("\n")).unwrap();
        }
        assert_refused(
            root.path(),
            &dirs,
            &dirs[0],
            &format!("shard 1 of {huge} of a sweep of 675 points"),
        );
    }
    std::fs::write(&manifest, original.replace("\"shards\": 2", "\"shards\": 1e9")).unwrap();
    let (code, stderr) = merge(root.path(), &dirs);
    assert_eq!(code, 2);
    assert!(
        stderr.contains(&format!("{}: not a shard manifest", manifest.display())),
        "{stderr}"
    );
}

#[test]
fn defect_02_merge_refuses_point_ranges_that_do_not_fit_the_shard() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    let manifest = dirs[1].join("shard.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, text.replace("\"first_point\": 225", "\"first_point\": 224")).unwrap();
    assert_refused(
        root.path(),
        &dirs,
        &dirs[1],
        "points 224 to 450 (225 rows): must be points 225 to 450 (225 rows), shard 2 of 3",
    );
    std::fs::write(&manifest, text.replace("\"shard\": 2", "\"shard\": 4")).unwrap();
    assert_refused(root.path(), &dirs, &dirs[1], "shard 4 of 3: must be a shard K of N");
    std::fs::write(&manifest, text.replace("\"format\": \"csv\"", "\"format\": \"../x\"")).unwrap();
    assert_refused(root.path(), &dirs, &dirs[1], "format \"../x\"");
}

#[test]
fn defect_14_merge_refuses_an_out_among_its_inputs() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "csv");
    let before = std::fs::read(dirs[0].join("sweep.csv")).unwrap();
    for out in [dirs[0].clone(), dirs[0].join("inside"), root.path().to_path_buf()] {
        stickslip()
            .arg("merge")
            .args(&dirs)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(common::contains(format!(
                "--out = {}: must be a directory apart from the shards'",
                out.display()
            )));
    }
    // Through a symbolic link to the shard, too.
    let link = root.path().join("link");
    std::os::unix::fs::symlink(&dirs[0], &link).unwrap();
    stickslip()
        .arg("merge")
        .args(&dirs)
        .arg("--out")
        .arg(&link)
        .assert()
        .code(2);
    assert_eq!(std::fs::read(dirs[0].join("sweep.csv")).unwrap(), before);
    assert!(!dirs[0].join("inside").exists());
}

#[test]
fn defect_03_special_files_stay_special() {
    let dir = common::tempdir().unwrap();
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .args(["--series", "/dev/null", "--plot", "/dev/null"])
        .assert()
        .code(2)
        .stderr(common::contains("also given as /dev/null"));
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .args(["--series", "/dev/null"])
        .assert()
        .success();
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    // A full device: an I/O error (exit 1), still a device.
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .args(["--series", "/dev/full"])
        .assert()
        .code(1)
        .stderr(common::contains("/dev/full: No space left on device"));
    assert!(std::fs::metadata("/dev/full").unwrap().file_type().is_char_device());
    assert!(names(Path::new("/dev")).iter().all(|n| !n.ends_with(".tmp")));
    let _ = dir;
}

#[test]
fn defect_03_a_symlink_stays_a_symlink_and_its_target_gets_the_content() {
    let dir = common::tempdir().unwrap();
    let target = dir.path().join("real.csv");
    let link = dir.path().join("series.csv");
    std::fs::write(&target, "old\n").unwrap();
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .arg("--series")
        .arg(&link)
        .assert()
        .success();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(std::fs::read_to_string(&target).unwrap().starts_with("t,x,v,"));
    // A dangling link: its target is created.
    std::fs::remove_file(&target).unwrap();
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .arg("--series")
        .arg(&link)
        .assert()
        .success();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(std::fs::read_to_string(&target).unwrap().starts_with("t,x,v,"));
    assert_eq!(names(dir.path()), ["real.csv", "series.csv"]);
}

#[test]
fn defect_03_an_existing_file_keeps_its_permissions() {
    let dir = common::tempdir().unwrap();
    let path = dir.path().join("series.csv");
    std::fs::write(&path, "old\n").unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .arg("--series")
        .arg(&path)
        .assert()
        .success();
    let meta = std::fs::metadata(&path).unwrap();
    assert_eq!(meta.permissions().mode() & 0o7777, 0o600);
    assert!(std::fs::read_to_string(&path).unwrap().starts_with("t,x,v,"));
}

#[test]
fn defect_03_a_directory_target_is_refused_and_leaves_no_temporary_file() {
    let dir = common::tempdir().unwrap();
    let target = dir.path().join("series.csv");
    std::fs::create_dir(&target).unwrap();
    stickslip()
        .arg("simulate")
        .arg(problem("seed-sample.toml"))
        .arg("--series")
        .arg(&target)
        .assert()
        .code(2)
        .stderr(common::contains(format!(
            "{} = a directory: must be a file to write",
            target.display()
        )));
    assert_eq!(names(dir.path()), ["series.csv"]);
    assert!(names(&target).is_empty());
}

#[test]
fn defect_04_a_failed_rename_restores_the_set_and_leaves_no_temporary_file() {
    let dir = common::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.txt"), dir.path().join("b.txt"));
    std::fs::write(&a, "old a").unwrap();
    let files = vec![
        output::AtomicFile::with_bytes(&a, b"new a").unwrap(),
        output::AtomicFile::with_bytes(&b, b"new b").unwrap(),
    ];
    // After the plan, b becomes a directory that no rename can replace.
    std::fs::create_dir(&b).unwrap();
    std::fs::write(b.join("keep"), "x").unwrap();
    assert!(output::commit_all(files).is_err());
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
    assert_eq!(names(dir.path()), ["a.txt", "b.txt"]);
    // Without the obstacle the set is written whole.
    std::fs::remove_dir_all(&b).unwrap();
    output::write_all(&[(&a, b"new a".to_vec()), (&b, b"new b".to_vec())]).unwrap();
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
    assert_eq!(names(dir.path()), ["a.txt", "b.txt"]);
}

#[test]
fn defect_04_sigint_during_sweep_leaves_no_temporary_file() {
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("results");
    common::run_into("sweep", "seed-sweep.toml", &out);
    let earlier = std::fs::read(out.join("sweep.csv")).unwrap();
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        // 2.7 million points: several seconds of rows after the temporary file appears.
        let mut child = std::process::Command::new(common::cargo_bin("stickslip"))
            .arg("sweep")
            .arg(problem("seed-sweep.toml"))
            .args([
                "--set",
                "sweep.friction.mu={ from = 0.1, to = 0.5, steps = 20000 }",
                "--out",
            ])
            .arg(&out)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while !names(&out).iter().any(|n| n.ends_with(".tmp")) {
            assert!(started.elapsed().as_secs() < 60, "no temporary file appeared");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let killed = std::process::Command::new("kill")
            .arg(signal)
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(killed.success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "{signal}");
        assert_eq!(names(&out), ["sweep.csv"], "{signal}: a temporary file was left behind");
        assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), earlier, "{signal}");
    }
}

#[test]
fn defect_04_a_report_that_cannot_be_written_leaves_the_earlier_report_intact() {
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("report");
    common::run_into("report", "guideline-report.toml", &out);
    let before: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();
    assert!(before.iter().filter(|(n, _)| n.ends_with(".svg")).count() >= 1);
    // report.html is a directory now; a changed problem would change every file.
    std::fs::remove_file(out.join("report.html")).unwrap();
    std::fs::create_dir(out.join("report.html")).unwrap();
    stickslip()
        .arg("report")
        .arg(problem("guideline-report.toml"))
        .args(["--set", "system.mass=2", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(common::contains("report.html = a directory"));
    let unchanged = || {
        for (name, bytes) in &before {
            if name != "report.html" {
                assert_eq!(&std::fs::read(out.join(name)).unwrap(), bytes, "{name} changed");
            }
        }
        assert_eq!(names(&out), before.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>());
    };
    unchanged();
    // report.html a link into a missing directory: its temporary file cannot be created (exit 1).
    std::fs::remove_dir(out.join("report.html")).unwrap();
    std::os::unix::fs::symlink(dir.path().join("missing").join("report.html"), out.join("report.html")).unwrap();
    stickslip()
        .arg("report")
        .arg(problem("guideline-report.toml"))
        .args(["--set", "system.mass=2", "--out"])
        .arg(&out)
        .assert()
        .code(1)
        .stderr(common::contains("report.html: No such file or directory"));
    unchanged();
}

#[test]
fn defect_09_problem_files_are_capped_at_16_mib() {
    stickslip()
        .args(["simulate", "/dev/zero"])
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .code(2)
        .stderr("error: /dev/zero = more than 16777216 bytes: must be a file of at most 16777216 bytes (16 MiB)\n");
    for command in [
        "check",
        "sweep",
        "report",
        "compare",
        "min-damping",
        "design",
        "safe-region",
    ] {
        let mut run = stickslip();
        run.args([command, "/dev/zero"]);
        if command == "report" {
            run.args(["--out", "/nonexistent/never-created"]);
        }
        run.timeout(std::time::Duration::from_secs(60))
            .assert()
            .code(2)
            .stderr(common::contains("16 MiB"));
    }
}

#[test]
fn defect_09_merge_reads_rows_a_bounded_line_at_a_time() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "csv");
    // 3 MiB without a line end after the header: refused after 1 MiB, not slurped.
    let rows = dirs[1].join("sweep.csv");
    let header = std::fs::read_to_string(&rows)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    let mut file = std::fs::File::create(&rows).unwrap();
    writeln!(file, "{header}").unwrap();
    file.write_all(&vec![b'1'; 3 << 20]).unwrap();
    drop(file);
    assert_refused(
        root.path(),
        &dirs,
        &dirs[1],
        "line 2 of sweep.csv is longer than 1048576 bytes",
    );
    // A manifest of 1 MiB is no manifest.
    std::fs::write(dirs[0].join("shard.json"), vec![b' '; 1 << 20]).unwrap();
    let (code, stderr) = merge(root.path(), &dirs);
    assert_eq!(code, 2);
    assert!(stderr.contains("shard.json = more than 65536 bytes"), "{stderr}");
}

#[test]
fn defect_09_threads_are_capped() {
    let cap = (4 * std::thread::available_parallelism().unwrap().get()).max(64);
    stickslip()
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .args(["--threads", "100000"])
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .code(2)
        .stdout("")
        .stderr(format!(
            "error: --threads = 100000: must be a whole number from 1 to {cap} (4 per core, at least 64)\n"
        ));
    stickslip()
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .args(["--threads", &cap.to_string()])
        .assert()
        .success();
}

/// Run the binary with stdout on /dev/full: the exit code and stderr.
fn into_full_device(args: &[&str]) -> (Option<i32>, String) {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let out = std::process::Command::new(common::cargo_bin("stickslip"))
        .args(args)
        .stdout(full)
        .output()
        .unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn defect_11_completions_into_a_full_device_is_an_error_not_a_panic() {
    assert_eq!(
        into_full_device(&["completions", "bash"]),
        (
            Some(1),
            "error: standard output: No space left on device (os error 28)\n".to_string()
        )
    );
    // A short output that sits in stdout's buffer until the end fails the same way.
    let sample = problem("seed-sample.toml");
    let (code, stderr) = into_full_device(&["simulate", sample.to_str().unwrap(), "--format", "json"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
}

#[test]
fn defect_14_shards_outside_a_job_array_is_refused() {
    let dir = common::tempdir().unwrap();
    stickslip()
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .args(["--shards", "4", "--out"])
        .arg(dir.path().join("x"))
        .assert()
        .code(2)
        .stderr(
            "error: --shards = 4: must be given inside a job array only (JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID set); use --shard K/N to run one part by hand\n",
        );
    assert!(!dir.path().join("x").exists());
    // --shard and --shards together: one of them would be ignored.
    stickslip()
        .arg("sweep")
        .arg(problem("seed-sweep.toml"))
        .args(["--shard", "1/2", "--shards", "4", "--out"])
        .arg(dir.path().join("x"))
        .assert()
        .code(2)
        .stderr(common::contains("cannot be used with"));
}

#[test]
fn merge_refuses_an_out_that_reaches_the_shards_through_a_missing_directory() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    // `missing/..` is the shards' parent once `missing` exists.
    let out = root.path().join("missing").join("..");
    stickslip()
        .arg("merge")
        .args(&dirs)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(common::contains("must be a directory apart from the shards'"));
    assert_eq!(names(root.path()), ["s1", "s2", "s3"]);
}

#[test]
fn an_output_directory_named_through_a_missing_level_leaves_only_itself() {
    let root = common::tempdir().unwrap();
    let out = root.path().join("new").join("..").join("out");
    stickslip()
        .args(["-q", "sweep"])
        .arg(problem("seed-sweep.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    assert_eq!(names(root.path()), ["out"]);
    assert!(root.path().join("out").join("sweep.csv").is_file());
}

#[test]
fn resolved_takes_dot_dot_past_a_missing_level_by_name() {
    let root = common::tempdir().unwrap();
    let real = std::fs::canonicalize(root.path()).unwrap();
    assert_eq!(output::resolved(&root.path().join("missing").join("..")), real);
    assert_eq!(
        output::resolved(&root.path().join("a").join(".").join("..").join("b")),
        real.join("b")
    );
    std::fs::create_dir(root.path().join("d")).unwrap();
    std::os::unix::fs::symlink(root.path().join("d"), root.path().join("link")).unwrap();
    assert_eq!(
        output::resolved(&root.path().join("link").join("x")),
        real.join("d").join("x")
    );
}
