//! `sweep` end to end: grids in file order, shards that partition the
//! points, job-array variables and their refusals, thread counts, figures
//! whose boundary lies on zero margin, and the paper sweep against the engine
//! called directly.

use crate::common;

use common::run::{path_str, run_with, seed_sweep};
use common::{brute_force, motion, problem, simulate, stickslip};
use std::path::Path;
use stickslip::problem::fields::Field;
use stickslip::query::figures::FigureData;
use stickslip::query::margin::margin;
use stickslip::query::sweep::{Grid, Sweep};
use stickslip::report::shard::Shard;
use stickslip::{DamperPlacement, ProblemSpec};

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

/// Points of a sweep counted from its file: the product of the list lengths.
fn sweep_points(file: &Path) -> u64 {
    let table: toml::Table = std::fs::read_to_string(file).unwrap().parse().unwrap();
    fn leaves(value: &toml::Value) -> u64 {
        match value {
            toml::Value::Array(a) => a.len() as u64,
            toml::Value::Table(t) => t.values().map(leaves).product(),
            other => panic!("not a list: {other}"),
        }
    }
    leaves(&table["sweep"])
}

#[test]
fn a_slurm_task_says_how_to_run_a_shard_and_which_one_it_ran() {
    let file = problem("seed-sweep.toml");
    let total = sweep_points(&file);
    assert_eq!(total, 675);
    let env = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
    ];
    let (code, stdout, stderr) = run_with(&["sweep", path_str(&file)], &env);
    assert_eq!(code, 2, "{stderr}");
    assert!(stdout.is_empty());
    assert!(stderr.contains("shard 2/4"), "{stderr}");
    assert!(stderr.contains("--out results/shard-$SLURM_ARRAY_TASK_ID"), "{stderr}");
    assert!(
        stderr.contains("stickslip merge results/shard-* --out results/all"),
        "{stderr}"
    );
    // With --out: task 2 of 1..4 is shard 2/4; its points, as K/N of 675 by integer division.
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("shard-2");
    let (code, _, stderr) = run_with(&["sweep", path_str(&file), "--out", path_str(&out)], &env);
    assert_eq!(code, 0, "{stderr}");
    let points = 2 * total / 4 - total / 4;
    assert!(
        stderr.contains(&format!("(shard 2/4: {points} of {total} points)")),
        "{stderr}"
    );
    let rows = std::fs::read_to_string(out.join("sweep.csv")).unwrap().lines().count() as u64;
    assert_eq!(rows, points + 1, "a header and the shard's rows");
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
fn shards_zero_is_refused_as_such() {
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
fn a_task_id_beyond_the_shards_is_named_with_its_variable() {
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
fn two_job_array_variables_that_disagree_are_refused() {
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
fn threads_errors_give_one_range() {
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

#[test]
fn sweep_threads_are_capped() {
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

#[test]
fn shards_outside_a_job_array_is_refused() {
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
