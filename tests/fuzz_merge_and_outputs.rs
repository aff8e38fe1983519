//! Fuzzing what the tool reads back and where it writes, through the binary:
//!
//! - `merge` of a real 2- or 3-shard sweep of problems/seed-sweep.toml after
//!   random damage (truncation, flipped bytes, duplicated or dropped lines,
//!   manifest numbers set to extremes, swapped or missing files, directories
//!   given twice or left out): either exit 0 with output byte-identical to
//!   the unsharded sweep, or exit 2 with a message naming a shard, and no
//!   output directory left behind; never a panic or anything else.
//! - Output paths of `simulate --series/--plot`, `sweep --out` and
//!   `report --out`: new and regular files, symbolic links (to files,
//!   dangling, to directories, chains, loops), /dev/null, FIFOs (with a
//!   reader), directories, and paths below a regular file (the tests run as
//!   root, so permissions cannot make a write fail). Whatever the outcome:
//!   exit 0, 1 or 2; a link stays a link, a device a device, a regular file
//!   keeps its mode; a failed run changes no earlier file and leaves no
//!   temporary file.
//!
//! `PROPTEST_CASES` sets the number of cases per property (CI: 160 merges,
//! 120 output paths, seed fixed); with it set, the seed is random and printed.

use crate::common;

use common::problem;

use std::os::unix::fs::{FileTypeExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::Output;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn run(args: &[&std::ffi::OsStr]) -> Output {
    common::stickslip().arg("-q").args(args).output().unwrap()
}

fn rng(salt: u64) -> (ChaCha8Rng, u64) {
    let seed = match std::env::var("PROPTEST_CASES") {
        Ok(_) => rand::random::<u64>(),
        Err(_) => 2026,
    } ^ salt;
    eprintln!("seed {seed}");
    (ChaCha8Rng::seed_from_u64(seed), seed)
}

/// Every temporary or backup file below `dir`.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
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

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

/// The unsharded sweep and its 2- and 3-shard runs, in csv and json.
struct Reference {
    root: common::TempDir,
}

impl Reference {
    fn new() -> Reference {
        let root = common::tempdir().unwrap();
        for format in ["csv", "json"] {
            let sweep = problem("seed-sweep.toml");
            let whole = root.path().join(format!("whole-{format}"));
            let args = [
                "sweep".as_ref(),
                sweep.as_os_str(),
                "--format".as_ref(),
                format.as_ref(),
                "--out".as_ref(),
                whole.as_os_str(),
            ];
            assert!(run(&args).status.success());
            for n in [2u64, 3] {
                for k in 1..=n {
                    let dir = root.path().join(format!("{format}-{n}")).join(format!("s{k}"));
                    let shard = format!("{k}/{n}");
                    let args = [
                        "sweep".as_ref(),
                        sweep.as_os_str(),
                        "--format".as_ref(),
                        format.as_ref(),
                        "--shard".as_ref(),
                        shard.as_ref(),
                        "--out".as_ref(),
                        dir.as_os_str(),
                    ];
                    assert!(run(&args).status.success());
                }
            }
        }
        Reference { root }
    }

    fn whole(&self, format: &str) -> Vec<u8> {
        std::fs::read(
            self.root
                .path()
                .join(format!("whole-{format}"))
                .join(format!("sweep.{format}")),
        )
        .unwrap()
    }

    fn shards(&self, format: &str, n: u64) -> PathBuf {
        self.root.path().join(format!("{format}-{n}"))
    }
}

const MANIFEST_FIELDS: [&str; 6] = ["shard", "shards", "points", "first_point", "end_point", "rows"];
const EXTREMES: [&str; 10] = [
    "0",
    "1",
    "2",
    "675",
    "18446744073709551615",
    "18446744073709551616",
    "1e9",
    "-1",
    "1000000000",
    "\"3\"",
];

/// One random damage to the shard directories `dirs` (format `format`) or to the argument list.
fn damage(rng: &mut ChaCha8Rng, dirs: &[PathBuf], args: &mut Vec<PathBuf>, format: &str) -> String {
    let dir = dirs.choose(rng).unwrap();
    let rows = dir.join(format!("sweep.{format}"));
    let manifest = dir.join("shard.json");
    let read = |p: &Path| std::fs::read(p).unwrap_or_default();
    let lines = |bytes: &[u8]| -> Vec<Vec<u8>> { bytes.split_inclusive(|&b| b == b'\n').map(<[u8]>::to_vec).collect() };
    match rng.gen_range(0..13) {
        0 => {
            let bytes = read(&rows);
            let at = rng.gen_range(0..=bytes.len());
            std::fs::write(&rows, &bytes[..at]).unwrap();
            format!("truncate {} at {at}", rows.display())
        }
        1 | 2 => {
            let path = if rng.gen_bool(0.7) { &rows } else { &manifest };
            let mut bytes = read(path);
            if bytes.is_empty() {
                return "nothing".into();
            }
            let at = rng.gen_range(0..bytes.len());
            bytes[at] ^= rng.gen_range(1..=255u8);
            std::fs::write(path, bytes).unwrap();
            format!("flip byte {at} of {}", path.display())
        }
        3 => {
            let mut l = lines(&read(&rows));
            if l.is_empty() {
                return "nothing".into();
            }
            let i = rng.gen_range(0..l.len());
            let copy = l[i].clone();
            l.insert(i, copy);
            std::fs::write(&rows, l.concat()).unwrap();
            format!("duplicate line {i} of {}", rows.display())
        }
        4 => {
            let mut l = lines(&read(&rows));
            if l.is_empty() {
                return "nothing".into();
            }
            let i = rng.gen_range(0..l.len());
            l.remove(i);
            std::fs::write(&rows, l.concat()).unwrap();
            format!("drop line {i} of {}", rows.display())
        }
        5 | 6 => {
            let field = MANIFEST_FIELDS.choose(rng).unwrap();
            let value = EXTREMES.choose(rng).unwrap();
            let text = String::from_utf8_lossy(&read(&manifest)).into_owned();
            let edited: Vec<String> = text
                .lines()
                .map(|l| {
                    if l.trim_start().starts_with(&format!("\"{field}\":")) {
                        format!("  \"{field}\": {value},")
                    } else {
                        l.to_string()
                    }
                })
                .collect();
            std::fs::write(&manifest, edited.join("\n")).unwrap();
            format!("{field} = {value} in {}", manifest.display())
        }
        7 | 8 => {
            let other = dirs.choose(rng).unwrap();
            let name = if rng.gen_bool(0.5) {
                format!("sweep.{format}")
            } else {
                "shard.json".into()
            };
            let (a, b) = (dir.join(&name), other.join(&name));
            let (x, y) = (read(&a), read(&b));
            std::fs::write(&a, y).unwrap();
            std::fs::write(&b, x).unwrap();
            format!("swap {name} of {} and {}", dir.display(), other.display())
        }
        9 => {
            let path = if rng.gen_bool(0.5) { &rows } else { &manifest };
            let _ = std::fs::remove_file(path);
            format!("remove {}", path.display())
        }
        10 => {
            if rng.gen_bool(0.5) && args.len() > 1 {
                let i = rng.gen_range(0..args.len());
                let gone = args.remove(i);
                format!("leave out {}", gone.display())
            } else {
                args.push(dir.clone());
                format!("give {} twice", dir.display())
            }
        }
        11 => {
            args.shuffle(rng);
            "shuffle the arguments".into()
        }
        _ => {
            let junk: Vec<u8> = (0..rng.gen_range(1..64)).map(|_| rng.r#gen()).collect();
            let mut bytes = read(&rows);
            bytes.extend(junk);
            std::fs::write(&rows, bytes).unwrap();
            format!("append junk to {}", rows.display())
        }
    }
}

#[test]
fn damaged_shards_merge_identically_or_are_refused_by_name() {
    let reference = Reference::new();
    let cases = common::cases(160);
    let (mut rng, seed) = rng(1);
    let (mut merged, mut refused) = (0, 0);
    for case in 0..cases {
        let format = *["csv", "json"].choose(&mut rng).unwrap();
        let n = rng.gen_range(2..=3u64);
        let scratch = common::tempdir().unwrap();
        let dirs: Vec<PathBuf> = (1..=n).map(|k| scratch.path().join(format!("s{k}"))).collect();
        for (k, dir) in dirs.iter().enumerate() {
            copy_dir(&reference.shards(format, n).join(format!("s{}", k + 1)), dir);
        }
        let mut args = dirs.clone();
        let damages: Vec<String> = (0..rng.gen_range(1..=3))
            .map(|_| damage(&mut rng, &dirs, &mut args, format))
            .collect();
        let out = scratch.path().join("merged");
        let mut argv: Vec<&std::ffi::OsStr> = vec!["merge".as_ref()];
        argv.extend(args.iter().map(|a| a.as_os_str()));
        argv.extend(["--out".as_ref(), out.as_os_str()]);
        let result = run(&argv);
        let stderr = String::from_utf8_lossy(&result.stderr);
        let context = format!(
            "seed {seed}, case {case}: {damages:?}: exit {:?}, {stderr}",
            result.status.code()
        );
        match result.status.code() {
            Some(0) => {
                merged += 1;
                let joined = std::fs::read(out.join(format!("sweep.{format}"))).unwrap();
                assert!(
                    joined == reference.whole(format),
                    "{context}: merged output differs from the unsharded sweep"
                );
            }
            Some(2) => {
                refused += 1;
                let names_a_shard = dirs.iter().any(|d| stderr.contains(&d.display().to_string()))
                    || stderr.starts_with("error: merge = shards [");
                assert!(names_a_shard && stderr.starts_with("error: "), "{context}");
                assert!(!out.exists(), "{context}: a refused merge left its output directory");
            }
            _ => panic!("{context}"),
        }
        assert!(leftovers(scratch.path()).is_empty(), "{context}: temporary files left");
    }
    eprintln!("merge fuzz: {cases} cases, {merged} merged, {refused} refused");
    assert!(
        refused > cases / 2,
        "the damage rarely hit: {refused} of {cases} refused"
    );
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
    assert!(run(&args).status.success());
    let sweep_dir = dir.join("sweep");
    let sweep = problem("seed-sweep.toml");
    assert!(run(&[
        "sweep".as_ref(),
        sweep.as_os_str(),
        "--out".as_ref(),
        sweep_dir.as_os_str()
    ])
    .status
    .success());
    let report_dir = dir.join("report");
    let report = problem("guideline-report.toml");
    assert!(run(&[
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
        let result = run(&argv_ref);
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
