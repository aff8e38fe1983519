//! Where the tool writes: files are written atomically and a failing run
//! leaves earlier results intact, symbolic links, special files and
//! permissions are kept, an output that is (or is linked to) an input is
//! refused, a full device is an error, SIGINT leaves nothing half-written,
//! and output paths of every kind are written through or refused cleanly.

use crate::common;

use common::run::{assert_refused, leftovers, path_str, rng, run, run_quiet};
use common::{names, problem, stickslip, Command};
use rand::seq::SliceRandom;
use rand::Rng;
use std::os::unix::fs::{symlink, FileTypeExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use stickslip::io::files as output;

#[test]
fn special_files_stay_special() {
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
fn a_symlink_stays_a_symlink_and_its_target_gets_the_content() {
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
fn an_existing_file_keeps_its_permissions() {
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
fn a_directory_target_is_refused_and_leaves_no_temporary_file() {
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
fn a_failed_rename_restores_the_set_and_leaves_no_temporary_file() {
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
fn sigint_during_sweep_leaves_no_temporary_file() {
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
fn a_report_that_cannot_be_written_leaves_the_earlier_report_intact() {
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
fn completions_into_a_full_device_is_an_error_not_a_panic() {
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

#[test]
fn io_failures_exit_1_and_leave_nothing_behind() {
    let dir = common::tempdir().unwrap();
    let seed = problem("seed-sample.toml");
    stickslip()
        .arg("simulate")
        .arg(dir.path().join("absent.toml"))
        .assert()
        // A problem file that cannot be read is bad input, like a bad value in it.
        .code(2)
        .stderr(common::contains("No such file or directory"));
    // A path below a regular file cannot be created, even by root.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    stickslip()
        .arg("simulate")
        .arg(&seed)
        .arg("--series")
        .arg(blocker.join("series.csv"))
        .assert()
        .code(1)
        .stdout("")
        .stderr(format!(
            "error: {}: Not a directory (os error 20)\n",
            blocker.join("series.csv").display()
        ));
    // A run that fails leaves the earlier result of the same name intact.
    let series = dir.path().join("series.csv");
    std::fs::write(&series, "earlier result").unwrap();
    stickslip()
        .arg("simulate")
        .arg(&seed)
        .arg("--set")
        .arg("simulation.output_step=1e-9")
        .arg("--series")
        .arg(&series)
        .assert()
        .code(2)
        .stderr(common::contains(
            "simulation.output_step = 0.000000001: must be a step ≥",
        ));
    assert_eq!(std::fs::read_to_string(&series).unwrap(), "earlier result");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// What can be at an output path.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Missing,
    Regular(u32),
    LinkToRegular,
    Dangling,
    DanglingIntoMissingDir,
    LinkToDir,
    Chain,
    Loop,
    Dir,
    NonEmptyDir,
    DevNull,
    LinkToDevNull,
    Fifo,
    BelowAFile,
}

const KINDS: [Kind; 16] = [
    Kind::Missing,
    Kind::Regular(0o644),
    Kind::Regular(0o600),
    Kind::Regular(0o444),
    Kind::LinkToRegular,
    Kind::Dangling,
    Kind::DanglingIntoMissingDir,
    Kind::LinkToDir,
    Kind::Chain,
    Kind::Loop,
    Kind::Dir,
    Kind::NonEmptyDir,
    Kind::DevNull,
    Kind::LinkToDevNull,
    Kind::Fifo,
    Kind::BelowAFile,
];

/// Make `path` (in a scratch directory) a `kind`; the path to pass on the command line.
fn make(kind: Kind, path: &Path) -> PathBuf {
    let dir = path.parent().unwrap();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let symlink = |to: &Path, at: &Path| std::os::unix::fs::symlink(to, at).unwrap();
    match kind {
        Kind::Missing => {}
        Kind::Regular(mode) => {
            std::fs::write(path, "earlier\n").unwrap();
            std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
        }
        Kind::LinkToRegular => {
            std::fs::write(dir.join(format!("{name}.target")), "earlier\n").unwrap();
            symlink(Path::new(&format!("{name}.target")), path);
        }
        Kind::Dangling => symlink(Path::new(&format!("{name}.target")), path),
        Kind::DanglingIntoMissingDir => symlink(&dir.join("no-such-dir").join("x"), path),
        Kind::LinkToDir => {
            std::fs::create_dir(dir.join(format!("{name}.d"))).unwrap();
            symlink(&dir.join(format!("{name}.d")), path);
        }
        Kind::Chain => {
            std::fs::write(dir.join(format!("{name}.c2")), "earlier\n").unwrap();
            symlink(Path::new(&format!("{name}.c2")), &dir.join(format!("{name}.c1")));
            symlink(Path::new(&format!("{name}.c1")), path);
        }
        Kind::Loop => {
            symlink(Path::new(&format!("{name}.l")), path);
            symlink(Path::new(&name), &dir.join(format!("{name}.l")));
        }
        Kind::Dir => std::fs::create_dir(path).unwrap(),
        Kind::NonEmptyDir => {
            std::fs::create_dir(path).unwrap();
            std::fs::write(path.join("inside"), "x").unwrap();
        }
        Kind::DevNull => return PathBuf::from("/dev/null"),
        Kind::LinkToDevNull => symlink(Path::new("/dev/null"), path),
        Kind::Fifo => {
            let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
            // SAFETY: a valid NUL-terminated path.
            assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        }
        Kind::BelowAFile => {
            std::fs::write(dir.join(format!("{name}.file")), "x").unwrap();
            return dir.join(format!("{name}.file")).join(name);
        }
    }
    path.to_path_buf()
}

/// Everything below `dir` that a failed run must leave as it was: (path, type, mode, content).
fn snapshot(dir: &Path) -> Vec<(PathBuf, String, u32, Vec<u8>)> {
    let mut all = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for path in entries {
        let meta = std::fs::symlink_metadata(&path).unwrap();
        let t = meta.file_type();
        let (kind, content) = if t.is_symlink() {
            (
                "link".to_string(),
                std::fs::read_link(&path).unwrap().into_os_string().into_encoded_bytes(),
            )
        } else if t.is_file() {
            ("file".to_string(), std::fs::read(&path).unwrap())
        } else if t.is_dir() {
            all.extend(snapshot(&path));
            ("dir".to_string(), Vec::new())
        } else {
            (format!("{t:?}"), Vec::new())
        };
        all.push((path, kind, meta.permissions().mode(), content));
    }
    all
}

/// A reader for every FIFO in `fifos` until `stop` is set; what each one read.
fn readers(fifos: Vec<PathBuf>) -> Vec<(PathBuf, std::thread::JoinHandle<Vec<u8>>)> {
    fifos
        .into_iter()
        .map(|fifo| {
            let path = fifo.clone();
            let handle = std::thread::spawn(move || {
                let mut bytes = Vec::new();
                let mut file = std::fs::File::open(&path).unwrap();
                std::io::Read::read_to_end(&mut file, &mut bytes).unwrap();
                bytes
            });
            (fifo, handle)
        })
        .collect()
}

/// Let readers still waiting for a writer finish: open and close the write end.
fn release(readers: Vec<(PathBuf, std::thread::JoinHandle<Vec<u8>>)>) -> Vec<(PathBuf, Vec<u8>)> {
    readers
        .into_iter()
        .map(|(fifo, handle)| {
            while !handle.is_finished() {
                let _ = std::fs::OpenOptions::new()
                    .write(true)
                    .custom_flags(libc::O_NONBLOCK)
                    .open(&fifo);
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
            (fifo, handle.join().unwrap())
        })
        .collect()
}

/// `bytes` with the output directory `dir` (which a report quotes in its command line) replaced by OUT.
fn unplaced(bytes: &[u8], dir: &Path) -> Vec<u8> {
    String::from_utf8_lossy(bytes)
        .replace(&dir.display().to_string(), "OUT")
        .into_bytes()
}

/// The reference outputs of each command, written to plain new files.
struct Expected {
    series: Vec<u8>,
    plot: Vec<u8>,
    sweep: Vec<u8>,
    report_md: Vec<u8>,
}

fn expected(dir: &Path) -> Expected {
    let sample = problem("seed-sample.toml");
    let (series, plot) = (dir.join("series.csv"), dir.join("plot.svg"));
    let args = [
        "simulate".as_ref(),
        sample.as_os_str(),
        "--series".as_ref(),
        series.as_os_str(),
        "--plot".as_ref(),
        plot.as_os_str(),
    ];
    assert!(run_quiet(&args).status.success());
    let sweep_dir = dir.join("sweep");
    let sweep = problem("seed-sweep.toml");
    assert!(run_quiet(&[
        "sweep".as_ref(),
        sweep.as_os_str(),
        "--out".as_ref(),
        sweep_dir.as_os_str()
    ])
    .status
    .success());
    let report_dir = dir.join("report");
    let report = problem("guideline-report.toml");
    assert!(run_quiet(&[
        "report".as_ref(),
        report.as_os_str(),
        "--out".as_ref(),
        report_dir.as_os_str()
    ])
    .status
    .success());
    Expected {
        series: std::fs::read(series).unwrap(),
        plot: std::fs::read(plot).unwrap(),
        sweep: std::fs::read(sweep_dir.join("sweep.csv")).unwrap(),
        report_md: unplaced(&std::fs::read(report_dir.join("report.md")).unwrap(), &report_dir),
    }
}

#[test]
fn output_paths_of_every_kind_are_written_through_or_refused_cleanly() {
    let reference = common::tempdir().unwrap();
    let want = expected(reference.path());
    let cases = common::cases(120);
    let (mut rng, seed) = rng(2);
    let mut outcomes = [0u32; 3];
    for case in 0..cases {
        let scratch = common::tempdir().unwrap();
        let root = scratch.path();
        // (command line, the outputs: (path as given, its kind, the content expected through it))
        let command = rng.gen_range(0..8);
        let mut outputs: Vec<(PathBuf, Kind, Vec<u8>)> = Vec::new();
        let mut argv: Vec<std::ffi::OsString> = Vec::new();
        // Where a report's text quotes its output directory.
        let mut quoted = PathBuf::from("/nonexistent");
        let sample = problem("seed-sample.toml");
        match command {
            0..=4 => {
                argv.extend(["simulate".into(), sample.into_os_string()]);
                let flags: &[(&str, &Vec<u8>)] = match command {
                    0 | 1 => &[("--series", &want.series)],
                    2 => &[("--plot", &want.plot)],
                    _ => &[("--series", &want.series), ("--plot", &want.plot)],
                };
                for (i, (flag, content)) in flags.iter().enumerate() {
                    let kind = *KINDS.choose(&mut rng).unwrap();
                    let path = make(kind, &root.join(format!("out{i}")));
                    argv.extend([flag.into(), path.clone().into_os_string()]);
                    outputs.push((path, kind, (*content).clone()));
                }
            }
            5 | 6 => {
                let out = root.join("results");
                std::fs::create_dir(&out).unwrap();
                let kind = *KINDS.choose(&mut rng).unwrap();
                let path = make(kind, &out.join("sweep.csv"));
                if !matches!(kind, Kind::DevNull | Kind::BelowAFile) {
                    outputs.push((path, kind, want.sweep.clone()));
                }
                argv.extend([
                    "sweep".into(),
                    problem("seed-sweep.toml").into_os_string(),
                    "--out".into(),
                    out.into_os_string(),
                ]);
            }
            _ => {
                let out = root.join("report");
                std::fs::create_dir(&out).unwrap();
                quoted = out.clone();
                let kind = *KINDS.choose(&mut rng).unwrap();
                let path = make(kind, &out.join("report.md"));
                if !matches!(kind, Kind::DevNull | Kind::BelowAFile) {
                    outputs.push((path, kind, want.report_md.clone()));
                }
                argv.extend([
                    "report".into(),
                    problem("guideline-report.toml").into_os_string(),
                    "--out".into(),
                    out.into_os_string(),
                ]);
            }
        }
        let before = snapshot(root);
        let fifos: Vec<PathBuf> = outputs
            .iter()
            .filter(|(_, k, _)| matches!(k, Kind::Fifo))
            .map(|(p, _, _)| p.clone())
            .collect();
        let waiting = readers(fifos);
        let argv_ref: Vec<&std::ffi::OsStr> = argv.iter().map(|a| a.as_os_str()).collect();
        let result = run_quiet(&argv_ref);
        let read_by_fifos = release(waiting);
        let kinds: Vec<Kind> = outputs.iter().map(|(_, k, _)| *k).collect();
        let stderr = String::from_utf8_lossy(&result.stderr);
        let context = format!(
            "seed {seed}, case {case}: {argv:?} {kinds:?}: exit {:?}, {stderr}",
            result.status.code()
        );
        let code = result.status.code().unwrap_or_else(|| panic!("{context}"));
        assert!((0..=2).contains(&code), "{context}");
        outcomes[code as usize] += 1;
        assert!(
            leftovers(root).is_empty(),
            "{context}: temporary files left: {:?}",
            leftovers(root)
        );
        if code != 0 {
            assert!(stderr.starts_with("error: "), "{context}");
            // A failed run changes nothing it found (a FIFO's reader may have seen part of it).
            assert_eq!(snapshot(root), before, "{context}: a failed run changed earlier files");
        }
        // 0 when another output may fail first.
        let alone = u8::from(outputs.len() == 1);
        for (path, kind, content) in &outputs {
            let meta = std::fs::symlink_metadata(path);
            match kind {
                // Alone, each failure has its own exit code; beside another, the first one found wins.
                Kind::Dir | Kind::NonEmptyDir | Kind::LinkToDir => {
                    assert!(
                        code == 2 || (code != 0 && alone == 0),
                        "{context}: a directory must be refused"
                    );
                }
                Kind::Loop => assert_ne!(code, 0, "{context}"),
                Kind::Fifo => {
                    assert!(meta.unwrap().file_type().is_fifo(), "{context}: the FIFO was replaced");
                    if code == 0 {
                        let read = &read_by_fifos.iter().find(|(f, _)| f == path).unwrap().1;
                        assert!(
                            &unplaced(read, &quoted) == content,
                            "{context}: the FIFO's reader got other bytes"
                        );
                    }
                }
                Kind::DevNull | Kind::LinkToDevNull => {
                    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
                    if matches!(kind, Kind::LinkToDevNull) {
                        assert!(meta.unwrap().file_type().is_symlink(), "{context}");
                    }
                }
                Kind::LinkToRegular | Kind::Dangling | Kind::Chain => {
                    assert!(
                        meta.unwrap().file_type().is_symlink(),
                        "{context}: the link was replaced"
                    );
                    if code == 0 {
                        assert!(
                            &unplaced(&std::fs::read(path).unwrap(), &quoted) == content,
                            "{context}"
                        );
                    }
                }
                Kind::Regular(mode) => {
                    let meta = meta.unwrap();
                    assert!(
                        meta.is_file() && meta.permissions().mode() & 0o7777 == *mode,
                        "{context}"
                    );
                    if code == 0 {
                        assert!(
                            &unplaced(&std::fs::read(path).unwrap(), &quoted) == content,
                            "{context}"
                        );
                    }
                }
                Kind::Missing if code == 0 => {
                    assert!(
                        &unplaced(&std::fs::read(path).unwrap(), &quoted) == content,
                        "{context}"
                    );
                }
                Kind::DanglingIntoMissingDir | Kind::BelowAFile => {
                    assert!(code == 1 || (code != 0 && alone == 0), "{context}")
                }
                Kind::Missing => {}
            }
        }
    }
    eprintln!(
        "output path fuzz: {cases} cases: {} written, {} I/O errors, {} refused",
        outcomes[0], outcomes[1], outcomes[2]
    );
}

#[test]
fn a_plot_name_other_than_svg_is_refused_and_nothing_is_written() {
    let dir = common::tempdir().unwrap();
    let seed = problem("seed-sample.toml");
    for name in ["out.png", "out.PDF", "out.svg.png"] {
        let plot = dir.path().join(name);
        let series = dir.path().join("series.csv");
        let (code, stdout, stderr) = run(&[
            "simulate",
            path_str(&seed),
            "--plot",
            path_str(&plot),
            "--series",
            path_str(&series),
        ]);
        assert_eq!(code, 2, "{stderr}");
        assert!(stdout.is_empty());
        assert!(
            stderr.contains(&format!("--plot = {}", plot.display())) && stderr.contains(".svg"),
            "{stderr}"
        );
        assert!(common::names(dir.path()).is_empty(), "{:?}", common::names(dir.path()));
    }
    // .svg in any case is written, and it is SVG.
    let plot = dir.path().join("out.SVG");
    let (code, _, stderr) = run(&["simulate", path_str(&seed), "--plot", path_str(&plot)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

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

#[test]
fn a_file_larger_than_the_sync_step_is_written_whole() {
    // Past 16 MB the output file is synced in the background while rows are
    // still written; the file must equal the rows printed to stdout.
    let dir = crate::common::tempdir().unwrap();
    let problem = crate::common::problem("seed-sweep.toml");
    let widen = "sweep.system.drive_velocity={ from = 0.05, to = 0.5, steps = 1200 }";
    let args = ["sweep", problem.to_str().unwrap(), "--set", widen];
    let printed = crate::common::stickslip()
        .args(args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    assert!(printed.len() > 20 << 20, "{} bytes", printed.len());
    crate::common::stickslip()
        .args(args)
        .args(["--out", dir.path().to_str().unwrap()])
        .assert()
        .success();
    let written = std::fs::read(dir.path().join("sweep.csv")).unwrap();
    assert!(written == printed, "the file differs from the printed rows");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers, ["sweep.csv"]);
}

/// A copy of the problem `name` in `dir`, and its text.
fn copy(name: &str, dir: &Path) -> (PathBuf, Vec<u8>) {
    let path = dir.join(name);
    std::fs::copy(problem(name), &path).unwrap();
    (path.clone(), std::fs::read(&path).unwrap())
}

#[test]
fn an_output_equal_to_the_problem_file_is_refused() {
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
fn sweep_rows_figures_and_manifest_linked_to_the_problem_file_are_refused() {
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
fn report_and_safe_region_outputs_linked_to_the_problem_file_are_refused() {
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
fn a_sweep_out_that_is_an_existing_file_is_bad_input() {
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
fn sigint_removes_every_directory_level_the_sweep_created() {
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
fn help_into_a_full_device_is_an_error() {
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
fn a_file_without_write_permission_is_not_overwritten() {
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
