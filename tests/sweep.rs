//! Sweeps end to end: the reference paper's study against the engine called
//! directly and against the brute-force reference; determinism across thread
//! counts and shards; grid parsing and its errors; figures and their boundary.

use crate::common;

use std::path::{Path, PathBuf};

use common::brute_force;
use common::Command;
use common::{motion, simulate};
use stickslip::problem::fields::Field;
use stickslip::query::figures::FigureData;
use stickslip::query::margin::margin;
use stickslip::query::sweep::{Grid, Sweep};
use stickslip::report::shard::Shard;
use stickslip::{DamperPlacement, ProblemSpec};

fn stickslip() -> Command {
    Command::cargo_bin("stickslip").expect("binary built")
}

fn seed_sweep() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/seed-sweep.toml")
}

fn run(args: &[&str]) -> Vec<u8> {
    let out = stickslip().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn the_paper_sweep_matches_the_engine_called_directly() {
    let csv = String::from_utf8(run(&["sweep", seed_sweep().to_str().unwrap()])).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..4],
        [
            "friction.mu",
            "friction.static_ratio",
            "system.damping_ratio",
            "system.drive_velocity"
        ]
    );
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap_or(f64::NAN)).collect())
        .collect();
    assert_eq!(rows.len(), 675);
    let mut with_stick_slip = 0;
    for (i, row) in rows.iter().enumerate() {
        let (mu, ratio, zeta, u) = (row[0], row[1], row[2], row[3]);
        let d = common::design(1.0, 2.0, zeta, u, mu, ratio, DamperPlacement::Drive);
        let m = simulate(&d);
        let rel = |a: f64, b: f64| (a - b).abs() <= 1e-11 * b.abs().max(1e-300);
        assert!(rel(row[col("sticking_time")], m.sticking_time.unwrap()), "row {i}");
        assert!(rel(row[col("freezing_time")], m.freezing_time), "row {i}");
        assert!(rel(row[col("velocity_margin")], m.velocity_margin), "row {i}");
        if m.stick_slip {
            with_stick_slip += 1;
            assert!(rel(row[col("period")], m.period.unwrap()), "row {i}");
        } else {
            assert!(row[col("period")].is_nan(), "row {i}: period should be empty");
        }
        // Spot checks against the brute force, one point in 45.
        if i % 45 == 7 {
            let h = 2.0 * std::f64::consts::PI / d.natural_frequency() * 1e-5;
            let brute = brute_force::simulate(&d, h, motion(&d).default_duration());
            assert!((brute.freezing_time().unwrap() - row[col("freezing_time")]).abs() < 1e-6);
            match brute.last_cycle() {
                Some((_, stick)) => assert!((stick - row[col("sticking_time")]).abs() < 1e-6, "row {i}"),
                None => assert_eq!(row[col("sticking_time")], 0.0, "row {i}"),
            }
        }
    }
    assert!(
        with_stick_slip > 100 && with_stick_slip < 675,
        "{with_stick_slip} points with stick-slip"
    );
}

#[test]
fn thread_counts_and_merged_shards_give_byte_identical_output() {
    let file = seed_sweep();
    let file = file.to_str().unwrap();
    for format in ["csv", "json"] {
        let one = run(&["sweep", file, "--format", format, "--threads", "1"]);
        let two = run(&["sweep", file, "--format", format, "--threads", "2"]);
        assert_eq!(one, two, "{format}: 1 vs 2 threads");
        let dir = common::tempdir().unwrap();
        let mut shard_dirs = Vec::new();
        for k in 1..=3 {
            let out = dir.path().join(format!("shard-{k}"));
            run(&[
                "sweep",
                file,
                "--format",
                format,
                "--shard",
                &format!("{k}/3"),
                "--out",
                out.to_str().unwrap(),
            ]);
            shard_dirs.push(out);
        }
        let merged = dir.path().join("all");
        let mut args = vec!["merge".to_string()];
        // Out of order on purpose: merge orders by the manifests.
        for d in shard_dirs.iter().rev() {
            args.push(d.display().to_string());
        }
        args.extend(["--out".to_string(), merged.display().to_string()]);
        stickslip().args(&args).assert().success();
        let joined = std::fs::read(merged.join(format!("sweep.{format}"))).unwrap();
        assert_eq!(joined, one, "{format}: merged shards differ from the unsharded run");
        if format == "json" {
            let parsed: serde_json::Value = serde_json::from_slice(&joined).unwrap();
            assert_eq!(parsed.as_array().unwrap().len(), 675);
            // Every shard is valid JSON on its own too.
            for d in &shard_dirs {
                let part: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(d.join("sweep.json")).unwrap()).unwrap();
                assert!(part.as_array().unwrap().len() >= 224);
            }
        }
    }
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
fn job_array_variables_pick_the_shard() {
    let file = seed_sweep();
    let dir = common::tempdir().unwrap();
    let by_flag = dir.path().join("flag");
    let by_slurm = dir.path().join("slurm");
    let by_k8s = dir.path().join("k8s");
    stickslip()
        .args(["sweep", file.to_str().unwrap(), "--shard", "2/4", "--out"])
        .arg(&by_flag)
        .assert()
        .success();
    stickslip()
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(&by_slurm)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .assert()
        .success();
    stickslip()
        .args(["sweep", file.to_str().unwrap(), "--shards", "4", "--out"])
        .arg(&by_k8s)
        .env("JOB_COMPLETION_INDEX", "1")
        .assert()
        .success();
    let read = |d: &Path| std::fs::read(d.join("sweep.csv")).unwrap();
    assert_eq!(read(&by_flag), read(&by_slurm));
    assert_eq!(read(&by_flag), read(&by_k8s));
    assert_eq!(
        String::from_utf8(read(&by_flag)).unwrap().lines().count(),
        1 + 675 / 2 - 675 / 4
    );
    stickslip()
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(dir.path().join("x"))
        .env("JOB_COMPLETION_INDEX", "1")
        .assert()
        .code(2)
        .stderr("error: --shards = missing: must be the number of shards of the job array (--shards N)\n");
}

#[test]
fn shards_partition_the_points() {
    for (total, n) in [(675u64, 3u64), (10, 4), (3, 5), (1 << 40, 7)] {
        let mut next = 0;
        for k in 1..=n {
            let r = Shard { index: k, count: n }.range(total);
            assert_eq!(r.start, next);
            next = r.end;
        }
        assert_eq!(next, total);
    }
}

fn grid(text: &str) -> Result<Grid, stickslip::InputError> {
    Grid::parse(&toml::from_str::<toml::Table>(text).unwrap())
}

#[test]
fn grids_from_lists_and_ranges_keep_file_order() {
    let g = grid(
        "system.drive_velocity = { from = 0.01, to = 1.0, steps = 3, scale = \"log\" }\n\
         friction.mu = [0.1, 0.2]\nsystem.damping_ratio = { from = 0, to = 1, steps = 5 }",
    )
    .unwrap();
    // TOML groups dotted keys by section: `system` (first seen) holds both of its keys.
    let fields: Vec<Field> = g.axes().iter().map(|a| a.field).collect();
    assert_eq!(fields, [Field::DriveVelocity, Field::DampingRatio, Field::Mu]);
    assert_eq!(g.axes()[0].values, [0.01, (0.01f64.ln() * 0.5).exp(), 1.0]);
    assert_eq!(g.axes()[1].values, [0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(g.len(), 30);
    let mut values = [0.0; 3];
    g.values_at(7, &mut values);
    // Last axis fastest: 7 = 0·10 + 3·2 + 1.
    assert_eq!(values, [0.01, 0.75, 0.2]);
}

#[test]
fn bad_grids_name_the_field() {
    let cases = [
        (
            "system.masss = [1]",
            "sweep.system.masss = unknown parameter: must be a numeric parameter path",
        ),
        ("friction.mu = []", "sweep.friction.mu = []: must be a non-empty list"),
        (
            "friction.mu = [0.1, \"a\"]",
            "sweep.friction.mu = \"a\": must be a non-empty list",
        ),
        ("friction.mu = 0.1", "sweep.friction.mu = 0.1: must be a non-empty list"),
        (
            "friction.mu = { from = 0.1, to = 0.2, steps = 0 }",
            "sweep.friction.mu.steps = 0: must be a whole number from 1 to 10^7",
        ),
        (
            "friction.mu = { from = 0.1, to = 0.2, steps = 2.5 }",
            "sweep.friction.mu.steps = 2.5: must be a whole number",
        ),
        (
            "friction.mu = { from = 0, to = 0.2, steps = 3, scale = \"log\" }",
            "sweep.friction.mu.from = 0: must be a number > 0 on a log scale",
        ),
        (
            "friction.mu = { from = 0.1, to = 0.2 }",
            "sweep.friction.mu.steps = missing",
        ),
        (
            "friction.mu = { from = 0.1, to = 0.2, steps = 2, by = 1 }",
            "sweep.friction.mu.by = unknown key: must be one of from, to, steps, scale",
        ),
        (
            "friction.mu = { from = 0.1, to = 0.2, steps = 2, scale = \"ln\" }",
            "sweep.friction.mu.scale = \"ln\": must be \"linear\" or \"log\"",
        ),
    ];
    for (text, message) in cases {
        let error = grid(text).unwrap_err().to_string();
        assert!(error.starts_with(message), "{text}: {error}");
    }
}

#[test]
fn an_invalid_point_is_reported_before_any_work_with_its_parameters() {
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("out");
    stickslip()
        .args([
            "sweep",
            seed_sweep().to_str().unwrap(),
            "--set",
            "sweep.friction.static_ratio=[1.2, 0.9]",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(2)
        .stdout("")
        .stderr(
            "error: --set sweep.friction.static_ratio=[1.2, 0.9]: sweep point 27 (friction.mu = 0.1, \
             friction.static_ratio = 0.9, system.damping_ratio = 0, system.drive_velocity = 0.1): \
             friction.static_ratio = 0.9: must be a finite number ≥ 1 (F_s/F_c)\n",
        );
    assert!(!out.join("sweep.csv").exists());
    stickslip()
        .args(["sweep", seed_sweep().to_str().unwrap(), "--format", "table"])
        .assert()
        .code(2)
        .stderr("error: --format = table: must be csv, json or parquet (a sweep writes rows)\n");
    stickslip()
        .args([
            "sweep",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("problems/seed-sample.toml")
                .to_str()
                .unwrap(),
        ])
        .assert()
        .code(2)
        .stderr(format!(
            "error: {}: sweep = missing: must be a [sweep] section mapping parameter paths to values\n",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("problems/seed-sample.toml")
                .display()
        ));
}

#[test]
fn figures_are_written_and_their_boundary_lies_on_zero_margin() {
    let dir = common::tempdir().unwrap();
    stickslip()
        .args(["sweep", seed_sweep().to_str().unwrap(), "--plot", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    for name in [
        "static_ratio-damping_ratio",
        "drive_velocity-damping_ratio",
        "mu-damping_ratio",
    ] {
        for kind in ["surface", "map"] {
            let svg = std::fs::read_to_string(dir.path().join(format!("sticking_time-{name}-{kind}.svg"))).unwrap();
            assert!(svg.contains("sticking_time [s]"), "{name} {kind}");
            assert!(svg.contains("system.damping_ratio [–]"), "{name} {kind}");
        }
    }
    let spec = ProblemSpec::parse(&std::fs::read_to_string(seed_sweep()).unwrap(), "seed", &[]).unwrap();
    let sweep = Sweep::from_spec(&spec).unwrap();
    for (i, figure) in spec.figure.iter().enumerate() {
        let data = FigureData::compute(&sweep, figure, i + 1).unwrap();
        assert_eq!(data.boundary.len(), 1, "one boundary curve");
        assert!(data.boundary[0].len() > 100, "{} points", data.boundary[0].len());
        let mut base = sweep.base();
        for &(f, v) in &data.fixed {
            f.set(&mut base, v);
        }
        for &(x, y) in &data.boundary[0] {
            let mut point = base;
            data.x.field.set(&mut point, x);
            data.y.field.set(&mut point, y);
            assert!(margin(&point).unwrap().abs() < 1e-9, "M({x}, {y})");
        }
        // The surface holds the engine's sticking times at the sweep's points.
        let mut point = base;
        data.x.field.set(&mut point, data.x.values[1]);
        data.y.field.set(&mut point, data.y.values[0]);
        assert_eq!(data.surface[1][0], point.metrics().unwrap().sticking_time.unwrap());
    }
}
