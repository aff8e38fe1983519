//! `merge` of sweep shards: a damaged, truncated, extra, foreign or hostile
//! shard is refused naming it, an output among or linked to its inputs is
//! refused, rows are read a bounded line at a time, and random damage either
//! merges to the unsharded bytes or is refused by name.

use crate::common;

use common::run::{assert_refused, leftovers, rng, run_quiet, seed_sweep};
use common::{names, problem, stickslip};
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};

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

fn assert_merge_refused(root: &Path, dirs: &[PathBuf], names_shard: &Path, says: &str) {
    let (code, stderr) = merge(root, dirs);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains(&format!("merge = {}: ", names_shard.display())) && stderr.contains(says),
        "{stderr}"
    );
}

#[test]
fn merge_refuses_a_truncated_shard() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    let rows = dirs[1].join("sweep.csv");
    let bytes = std::fs::read(&rows).unwrap();
    std::fs::write(&rows, &bytes[..bytes.len() - 30]).unwrap();
    assert_merge_refused(root.path(), &dirs, &dirs[1], "cut short");
    // Cut at a line end: a whole row is missing.
    let text = String::from_utf8(bytes).unwrap();
    let without_last = &text[..text[..text.len() - 1].rfind('\n').unwrap() + 1];
    std::fs::write(&rows, without_last).unwrap();
    assert_merge_refused(root.path(), &dirs, &dirs[1], "sweep.csv has 224 rows: must be 225 rows");
}

#[test]
fn merge_refuses_a_changed_byte() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "csv");
    let rows = dirs[0].join("sweep.csv");
    let text = std::fs::read_to_string(&rows).unwrap();
    // One digit of one value: the row still parses, only the checksum sees it.
    let at = text.find("\n0.1,").unwrap() + 3;
    let mut bytes = text.into_bytes();
    bytes[at] = b'7';
    std::fs::write(&rows, bytes).unwrap();
    assert_merge_refused(
        root.path(),
        &dirs,
        &dirs[0],
        "the file changed after the sweep wrote it",
    );
}

#[test]
fn merge_refuses_extra_or_duplicated_rows() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    // A directory holding another shard's rows.
    std::fs::copy(dirs[0].join("sweep.csv"), dirs[1].join("sweep.csv")).unwrap();
    assert_merge_refused(root.path(), &dirs, &dirs[1], "checksum");
    // A row twice.
    let dirs = shards(&root.path().join("again"), 3, "csv");
    let rows = dirs[2].join("sweep.csv");
    let text = std::fs::read_to_string(&rows).unwrap();
    let last = text.lines().last().unwrap().to_string();
    std::fs::write(&rows, format!("{text}{last}\n")).unwrap();
    assert_merge_refused(root.path(), &dirs, &dirs[2], "has more than 225 rows");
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
fn merge_refuses_a_bad_json_row() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 2, "json");
    let rows = dirs[1].join("sweep.json");
    let text = std::fs::read_to_string(&rows).unwrap();
    std::fs::write(&rows, text.replacen("\"sticking_time\":", "\"sticking_time\"", 1)).unwrap();
    assert_merge_refused(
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
fn merge_refuses_huge_shard_counts() {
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
        assert_merge_refused(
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
fn merge_refuses_point_ranges_that_do_not_fit_the_shard() {
    let root = common::tempdir().unwrap();
    let dirs = shards(root.path(), 3, "csv");
    let manifest = dirs[1].join("shard.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, text.replace("\"first_point\": 225", "\"first_point\": 224")).unwrap();
    assert_merge_refused(
        root.path(),
        &dirs,
        &dirs[1],
        "points 224 to 450 (225 rows): must be points 225 to 450 (225 rows), shard 2 of 3",
    );
    std::fs::write(&manifest, text.replace("\"shard\": 2", "\"shard\": 4")).unwrap();
    assert_merge_refused(root.path(), &dirs, &dirs[1], "shard 4 of 3: must be a shard K of N");
    std::fs::write(&manifest, text.replace("\"format\": \"csv\"", "\"format\": \"../x\"")).unwrap();
    assert_merge_refused(root.path(), &dirs, &dirs[1], "format \"../x\"");
}

#[test]
fn merge_refuses_an_out_among_its_inputs() {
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
fn merge_reads_rows_a_bounded_line_at_a_time() {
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
    assert_merge_refused(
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
            assert!(run_quiet(&args).status.success());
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
                    assert!(run_quiet(&args).status.success());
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
        let result = run_quiet(&argv);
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

#[test]
fn merge_refuses_incomplete_or_foreign_shards() {
    let file = seed_sweep();
    let dir = common::tempdir().unwrap();
    let shard = |k: u64, n: u64, extra: &[&str]| {
        let out = dir.path().join(format!("s{k}of{n}{}", extra.len()));
        let mut args = vec![
            "sweep".to_string(),
            file.display().to_string(),
            "--shard".into(),
            format!("{k}/{n}"),
        ];
        args.extend(["--out".to_string(), out.display().to_string()]);
        args.extend(extra.iter().map(|s| s.to_string()));
        stickslip().args(&args).assert().success();
        out
    };
    let (a, b) = (shard(1, 3, &[]), shard(3, 3, &[]));
    stickslip()
        .arg("merge")
        .args([&a, &b])
        .arg("--out")
        .arg(dir.path().join("m"))
        .assert()
        .code(2)
        .stderr(common::contains(
            "merge = shards [1, 3]: must be each of the shards 1 to 3 exactly once",
        ));
    let foreign = shard(2, 3, &["--set", "system.mass=2"]);
    stickslip()
        .arg("merge")
        .args([&a, &foreign, &b])
        .arg("--out")
        .arg(dir.path().join("m"))
        .assert()
        .code(2)
        .stderr(common::contains("must be shards of the same sweep"));
    assert!(!dir.path().join("m").join("sweep.csv").exists());
}

#[test]
fn merge_refuses_an_output_linked_to_a_shard_file() {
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
