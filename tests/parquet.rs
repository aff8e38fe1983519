//! `sweep --format parquet` and the join of Parquet shards: every cell read
//! back with the `parquet` crate's own record reader (not the tool's) and
//! checked against the library's metrics and the CSV of the same sweep;
//! identical bytes for any thread count and for merged shards; the refusals
//! of merge and of damaged or hostile files.

use crate::common;

use std::path::{Path, PathBuf};

use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use rand::{Rng, SeedableRng};
use stickslip::query::sweep::Sweep;
use stickslip::report::format_significant;
use stickslip::report::parquet::{ParquetSweep, PROBLEM_KEY, ROW_GROUP, SET_KEY, VERSION_KEY};
use stickslip::report::shard::hex_fnv1a;
use stickslip::Error;
use stickslip::ProblemSpec;

/// A Stribeck sweep whose short run leaves cycle metrics undetermined
/// (null) at some points and determined at others.
const STRIBECK: &str = "[system]
mass = 1.0
stiffness = 2.0
damping = 0.4
drive_velocity = 0.1
damper = \"drive\"
[friction]
model = \"stribeck\"
kinetic_force = 1.0
static_force = 1.5
stribeck_velocity = 0.1
stribeck_exponent = 2.0
viscous = 0.0
[simulation]
duration = 14.0
[sweep]
system.damping = [0.05, 0.1, 0.4, 3.0]
system.drive_velocity = [0.1, 0.6, 2.0]
";

/// More points than a row group: 10 × 10 × 40 × 40 = 160 000 exact designs.
const LARGE: &str = "[system]
mass = 1.0
stiffness = 2.0
damping_ratio = 0.141
drive_velocity = 0.1
damper = \"drive\"
[friction]
model = \"stiction\"
mu = 0.1
static_ratio = 1.5
[sweep]
friction.mu = { from = 0.1, to = 0.5, steps = 10 }
friction.static_ratio = { from = 1.1, to = 1.8, steps = 10 }
system.damping_ratio = { from = 0.0, to = 1.1, steps = 40 }
system.drive_velocity = { from = 0.05, to = 0.5, steps = 40 }
";

const OPTIONAL: [&str; 5] = ["sticking_time", "slip_time", "period", "frequency", "peak_velocity"];

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `sweep FILE --out OUT ARGS…`, which must succeed.
fn sweep(file: &Path, out: &Path, args: &[&str]) {
    common::stickslip()
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(args)
        .assert()
        .success();
}

/// Checks `DIR/sweep.parquet` of the problem `file` cell by cell: against the
/// library's metrics bit for bit, against the CSV of the same sweep in
/// `csv_dir` as text; returns the number of null cells.
fn check_against_csv_and_library(file: &Path, parquet_dir: &Path, csv_dir: &Path) -> usize {
    let text = std::fs::read_to_string(file).unwrap();
    let spec = ProblemSpec::parse(&text, "problem", &[]).unwrap();
    let library = Sweep::from_spec(&spec).unwrap();
    let csv = std::fs::read_to_string(csv_dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();

    let reader = SerializedFileReader::new(std::fs::File::open(parquet_dir.join("sweep.parquet")).unwrap()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let names: Vec<&str> = schema.columns().iter().map(|c| c.name()).collect();
    assert_eq!(names, header, "the columns are the CSV header's, in its order");
    for column in schema.columns() {
        let (physical, repetition) = (column.physical_type(), column.self_type().get_basic_info().repetition());
        let expected = match column.name() {
            "stick_count" => {
                assert_eq!(column.logical_type_ref(), Some(&LogicalType::integer(64, false)));
                (PhysicalType::INT64, Repetition::REQUIRED)
            }
            "stick_slip" => (PhysicalType::BOOLEAN, Repetition::REQUIRED),
            name if OPTIONAL.contains(&name) => (PhysicalType::DOUBLE, Repetition::OPTIONAL),
            _ => (PhysicalType::DOUBLE, Repetition::REQUIRED),
        };
        assert_eq!((physical, repetition), expected, "{}", column.name());
    }
    assert_eq!(reader.metadata().file_metadata().num_rows() as usize, rows.len());

    let axes = library.grid().axes().len();
    let mut values = vec![0.0; axes];
    let mut nulls = 0;
    let mut count = 0;
    for (i, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        let cells = &rows[i];
        let metrics = library.metrics_at(i as u64).unwrap();
        library.grid().values_at(i as u64, &mut values);
        for (c, (name, field)) in row.get_column_iter().enumerate() {
            let cell = cells[c];
            let at = format!("row {i}, {name}");
            match field {
                Field::Double(x) => {
                    let exact = if c < axes { Some(values[c]) } else { metrics.value(name) };
                    assert_eq!(Some(x.to_bits()), exact.map(f64::to_bits), "{at}");
                    assert_eq!(format_significant(*x, 12), cell, "{at}");
                }
                Field::Null => {
                    assert!(OPTIONAL.contains(&name.as_str()), "{at}: null in a required column");
                    assert_eq!(metrics.value(name), None, "{at}");
                    assert_eq!(cell, "", "{at}: null where the CSV has a value");
                    nulls += 1;
                }
                Field::ULong(n) => {
                    assert_eq!(*n, metrics.stick_count, "{at}");
                    assert_eq!(cell.parse::<u64>().unwrap(), *n, "{at}");
                }
                Field::Bool(b) => {
                    assert_eq!(*b, metrics.stick_slip, "{at}");
                    assert_eq!(cell, if *b { "true" } else { "false" }, "{at}");
                }
                other => panic!("{at}: unexpected field {other:?}"),
            }
        }
        count += 1;
    }
    assert_eq!(count, rows.len());
    nulls
}

#[test]
fn every_cell_matches_the_library_bit_for_bit_and_the_csv_as_text() {
    let dir = common::tempdir().unwrap();
    let seed = common::problem("seed-sweep.toml");
    let stribeck = write(dir.path(), "stribeck.toml", STRIBECK);
    for (file, nulls) in [(&seed, false), (&stribeck, true)] {
        let (pq, csv) = (dir.path().join("pq"), dir.path().join("csv"));
        sweep(file, &pq, &["--format", "parquet"]);
        sweep(file, &csv, &[]);
        let found = check_against_csv_and_library(file, &pq, &csv);
        // The seed sweep's designs without stick-slip have no period; the short
        // Stribeck runs leave even sticking_time and peak_velocity undetermined.
        assert!(found > 0, "{}: no null cell to check", file.display());
        if nulls {
            let csv = std::fs::read_to_string(csv.join("sweep.csv")).unwrap();
            let sticking = csv.lines().skip(1).filter(|l| l.split(',').nth(3) == Some("")).count();
            assert!(sticking > 0, "no undetermined sticking_time in the Stribeck sweep");
            assert!(
                csv.lines().skip(1).any(|l| l.split(',').nth(4) != Some("")),
                "no determined cycle"
            );
        }
    }
}

#[test]
fn metadata_holds_the_problem_text_the_version_and_the_overrides() {
    let dir = common::tempdir().unwrap();
    let seed = common::problem("seed-sweep.toml");
    let text = std::fs::read_to_string(&seed).unwrap();
    sweep(&seed, &dir.path().join("a"), &["--format", "parquet"]);
    let file = open_parquet(&dir.path().join("a/sweep.parquet")).unwrap();
    assert_eq!(file.metadata_value(PROBLEM_KEY), Some(text.as_str()));
    assert_eq!(file.metadata_value(VERSION_KEY), Some(env!("CARGO_PKG_VERSION")));
    assert_eq!(file.metadata_value(SET_KEY), None, "no --set given");
    assert_eq!(file.rows(), 675);
    sweep(
        &seed,
        &dir.path().join("b"),
        &[
            "--format",
            "parquet",
            "--set",
            "system.mass=2",
            "--set",
            "system.stiffness = 3",
        ],
    );
    let file = open_parquet(&dir.path().join("b/sweep.parquet")).unwrap();
    assert_eq!(
        file.metadata_value(SET_KEY),
        Some(r#"["system.mass=2","system.stiffness = 3"]"#)
    );
}

#[test]
fn bytes_do_not_depend_on_threads_and_merged_shards_are_the_unsharded_file() {
    let dir = common::tempdir().unwrap();
    let large = write(dir.path(), "large.toml", LARGE);
    let out = |name: &str| dir.path().join(name);
    sweep(&large, &out("t1"), &["--format", "parquet", "--threads", "1"]);
    sweep(&large, &out("t2"), &["--format", "parquet", "--threads", "2"]);
    let one = std::fs::read(out("t1/sweep.parquet")).unwrap();
    assert_eq!(
        one,
        std::fs::read(out("t2/sweep.parquet")).unwrap(),
        "--threads 1 and 2 differ"
    );
    let reader = SerializedFileReader::new(std::fs::File::open(out("t1/sweep.parquet")).unwrap()).unwrap();
    let groups = 160_000usize.div_ceil(ROW_GROUP);
    assert!(
        groups >= 2 && 160_000 % ROW_GROUP != 0,
        "full row groups and a shorter one"
    );
    assert_eq!(reader.metadata().num_row_groups(), groups);

    let mut args = vec!["merge".to_string()];
    for k in [3, 1, 2] {
        let shard = out(&format!("s{k}"));
        sweep(&large, &shard, &["--format", "parquet", "--shard", &format!("{k}/3")]);
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(shard.join("shard.json")).unwrap()).unwrap();
        assert_eq!(manifest["format"], "parquet");
        assert_eq!(
            manifest["checksum"].as_str().unwrap(),
            hex_fnv1a(&std::fs::read(shard.join("sweep.parquet")).unwrap())
        );
        args.push(shard.display().to_string());
    }
    args.extend(["--out".into(), out("all").display().to_string()]);
    common::stickslip().args(&args).assert().success();
    assert!(
        std::fs::read(out("all/sweep.parquet")).unwrap() == one,
        "merged shards differ from the unsharded file"
    );
}

#[test]
fn merge_refuses_mixed_formats_other_problems_and_damaged_files() {
    let dir = common::tempdir().unwrap();
    let seed = common::problem("seed-sweep.toml");
    let out = |name: &str| dir.path().join(name);
    let shard = |name: &str, k: u64, extra: &[&str]| {
        let mut args = vec!["--shard".to_string(), format!("{k}/3")];
        args.extend(extra.iter().map(|s| s.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        sweep(&seed, &out(name), &args);
        out(name)
    };
    let parquet = ["--format", "parquet"];
    let (a, b, c) = (
        shard("a", 1, &parquet),
        shard("b", 2, &parquet),
        shard("c", 3, &parquet),
    );
    let merge = |dirs: &[&PathBuf]| {
        let mut command = common::stickslip();
        command.arg("merge").args(dirs).arg("--out").arg(out("m"));
        command.assert().code(2)
    };
    let csv = shard("c-csv", 3, &[]);
    merge(&[&a, &b, &csv]).stderr(common::contains(format!(
        "{} holds parquet rows, {} holds csv rows: must be shards of one format",
        a.display(),
        csv.display()
    )));
    let other = shard("b-other", 2, &["--format", "parquet", "--set", "system.mass=2"]);
    merge(&[&a, &other, &c]).stderr(common::contains("must be shards of the same sweep"));

    // A changed byte: refused by the checksum before the file is parsed.
    let damaged = out("b-damaged");
    std::fs::create_dir(&damaged).unwrap();
    std::fs::copy(b.join("shard.json"), damaged.join("shard.json")).unwrap();
    let mut bytes = std::fs::read(b.join("sweep.parquet")).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(damaged.join("sweep.parquet"), &bytes).unwrap();
    merge(&[&a, &damaged, &c]).stderr(common::contains(format!(
        "merge = {}: sweep.parquet has checksum",
        damaged.display()
    )));

    // A file cut short or a footer replaced, with a manifest made to match
    // (as a hostile shard would be): refused by the Parquet reader, naming the file.
    let manifest = std::fs::read_to_string(b.join("shard.json")).unwrap();
    let original = std::fs::read(b.join("sweep.parquet")).unwrap();
    let mut footer = original.clone();
    let n = footer.len();
    footer[n - 8..n - 4].copy_from_slice(&(1u32 << 31).to_le_bytes());
    let mut garbage = original.clone();
    let start = n - 8 - u32::from_le_bytes(original[n - 8..n - 4].try_into().unwrap()) as usize;
    for (i, byte) in garbage[start..n - 8].iter_mut().enumerate() {
        *byte = (i as u8).wrapping_mul(37) ^ 0xa5;
    }
    for (name, bytes) in [
        ("cut", &original[..n / 2]),
        ("footer", &footer[..]),
        ("garbage", &garbage[..]),
    ] {
        let hostile = out(&format!("b-{name}"));
        std::fs::create_dir(&hostile).unwrap();
        let checksum = hex_fnv1a(bytes);
        let old: serde_json::Value = serde_json::from_str(&manifest).unwrap();
        let forged = manifest.replace(old["checksum"].as_str().unwrap(), &checksum);
        std::fs::write(hostile.join("shard.json"), forged).unwrap();
        std::fs::write(hostile.join("sweep.parquet"), bytes).unwrap();
        let path = hostile.join("sweep.parquet");
        let assert = merge(&[&a, &hostile, &c]).stderr(common::contains(format!(
            "{}: not a Parquet file of `stickslip sweep --format parquet`",
            path.display()
        )));
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
    assert!(
        !out("m").join("sweep.parquet").exists(),
        "nothing written by a refused merge"
    );
    // The three good shards still merge.
    common::stickslip()
        .arg("merge")
        .args([&a, &b, &c])
        .arg("--out")
        .arg(out("m"))
        .assert()
        .success();
    let unsharded = out("whole");
    sweep(&seed, &unsharded, &parquet);
    assert!(std::fs::read(out("m/sweep.parquet")).unwrap() == std::fs::read(unsharded.join("sweep.parquet")).unwrap());
}

/// Hostile files given to the reader: it must return an error (or, for a
/// file it can read, rows), never panic. Random bytes ending in `PAR1`,
/// footers claiming 2^31 bytes, and random changes to a real file's footer.
#[test]
fn the_reader_refuses_hostile_files_without_panicking() {
    let dir = common::tempdir().unwrap();
    let seed = common::problem("seed-sweep.toml");
    sweep(&seed, &dir.path().join("ok"), &["--format", "parquet"]);
    let real = std::fs::read(dir.path().join("ok/sweep.parquet")).unwrap();
    let n = real.len();
    let footer_len = u32::from_le_bytes(real[n - 8..n - 4].try_into().unwrap()) as usize;
    let path = dir.path().join("hostile.parquet");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let (refused, tried) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    let attempt = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        tried.set(tried.get() + 1);
        match open_parquet(&path) {
            Err(e) => {
                assert!(e.is_input_error(), "{e}");
                assert!(e.to_string().contains("hostile.parquet"), "{e}");
                refused.set(refused.get() + 1);
            }
            Ok(file) => {
                if file.for_each_row(|_, _| Ok(())).is_err() {
                    refused.set(refused.get() + 1);
                }
            }
        }
    };
    let mut huge = b"PAR1".to_vec();
    huge.extend_from_slice(&[0u8; 64]);
    huge.extend_from_slice(&(1u32 << 31).to_le_bytes());
    huge.extend_from_slice(b"PAR1");
    attempt(&huge);
    // The footer's list of row groups said to hold 2^31 - 1 of them (the
    // parquet crate alone allocates 200 GB for it and aborts).
    let footer = &real[n - 8 - footer_len..n - 8];
    // num_rows = 675 (field 3, zigzag varint), then field 4: a list of 1 structure.
    let pattern = [0x16, 0xc6, 0x0a, 0x19, 0x1c];
    let at = footer
        .windows(5)
        .position(|w| w == pattern)
        .expect("the row-group list of a 675-row file");
    let mut forged = footer[..at + 4].to_vec();
    forged.extend_from_slice(&[0xfc, 0xff, 0xff, 0xff, 0xff, 0x07]);
    forged.extend_from_slice(&footer[at + 5..]);
    let mut bytes = real[..n - 8 - footer_len].to_vec();
    bytes.extend_from_slice(&forged);
    bytes.extend_from_slice(&(forged.len() as u32).to_le_bytes());
    bytes.extend_from_slice(b"PAR1");
    std::fs::write(&path, &bytes).unwrap();
    let error = open_parquet(&path).unwrap_err().to_string();
    assert!(error.contains("a Thrift list of 2147483647 elements"), "{error}");
    attempt(b"PAR1");
    attempt(b"");
    for _ in 0..200 {
        let len = rng.gen_range(8..4096);
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.r#gen()).collect();
        let at = len - 4;
        bytes[at..].copy_from_slice(b"PAR1");
        if rng.gen_bool(0.5) {
            // A footer length that fits in the file.
            let claimed = rng.gen_range(0..(len - 8) as u32);
            bytes[len - 8..len - 4].copy_from_slice(&claimed.to_le_bytes());
        }
        attempt(&bytes);
    }
    for _ in 0..400 {
        let mut bytes = real.clone();
        for _ in 0..rng.gen_range(1..4) {
            let at = rng.gen_range(n - 8 - footer_len..n - 8);
            bytes[at] = rng.r#gen();
        }
        attempt(&bytes);
    }
    let footer_refused = refused.get();
    // Changed page headers and values: a changed value is read as another
    // value (the shard's checksum is what catches it), a header must not
    // make the reader panic or allocate without bound.
    for _ in 0..300 {
        let mut bytes = real.clone();
        for _ in 0..rng.gen_range(1..8) {
            let at = rng.gen_range(4..n - 8 - footer_len);
            bytes[at] = rng.r#gen();
        }
        attempt(&bytes);
    }
    // Most changes to a footer are caught; every attempt returned instead of panicking.
    assert_eq!(tried.get(), 903);
    assert!(
        footer_refused > 300,
        "only {footer_refused} of 603 hostile footers refused"
    );
    eprintln!("{} of {} hostile files refused", refused.get(), tried.get());
}

#[test]
fn parquet_needs_out_and_keeps_the_figures_and_other_commands_refuse_it() {
    let dir = common::tempdir().unwrap();
    let seed = common::problem("seed-sweep.toml");
    common::stickslip()
        .arg("sweep")
        .arg(&seed)
        .args(["--format", "parquet"])
        .assert()
        .code(2)
        .stdout("")
        .stderr(common::contains(
            "error: --out = missing: must be a directory for --format parquet",
        ));
    let out = dir.path().join("plots");
    sweep(&seed, &out, &["--format", "parquet", "--plot"]);
    let names = common::names(&out);
    assert!(names.contains(&"sweep.parquet".to_string()), "{names:?}");
    let svgs: Vec<&String> = names.iter().filter(|n| n.ends_with(".svg")).collect();
    assert_eq!(svgs.len(), 6, "{names:?}");
    for svg in svgs {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(text.starts_with("<svg") && text.contains("</svg>"), "{svg}");
    }
    // Figures are computed apart from the rows: the same as with CSV.
    let csv = dir.path().join("plots-csv");
    sweep(&seed, &csv, &["--plot"]);
    for name in names.iter().filter(|n| n.ends_with(".svg")) {
        assert_eq!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(csv.join(name)).unwrap(),
            "{name}"
        );
    }
    common::stickslip()
        .arg("simulate")
        .arg(common::problem("seed-sample.toml"))
        .args(["--format", "parquet"])
        .assert()
        .code(2)
        .stderr(common::contains("invalid value 'parquet' for '--format <FORMAT>'"));
}

/// The Parquet rows file at `path`, opened and checked.
fn open_parquet(path: &Path) -> Result<ParquetSweep, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    ParquetSweep::read(file, path)
}
