//! Sweep throughput: the whole process against the engine alone, in one run.
//!
//! On the 10^6-design sweep of `benches/problems/million-designs.toml` it
//! measures, per design, with 1 and 2 threads (the median of [`RUNS`] runs):
//! - **engine**: the metrics of every design in process
//!   (`Sweep::evaluate_points`, the sweep's own evaluation), nothing written;
//! - **rows in memory**: `Sweep::write_rows` into `io::sink`, the output path
//!   without files;
//! - **whole process**: the `stickslip` binary with `--out DIR` in a temporary
//!   directory (read the problem, validate, compute, format, write, sync and
//!   rename), for each output format;
//!
//! and prints each figure's ratio to the engine's. The goal is a
//! whole process within about 2× of the engine (≤ 500 ns per design on one
//! thread, ≤ 300 ns on two, on a 2-core machine). It builds the binary first
//! (`cargo build --release --bin stickslip`).
//!
//! `cargo bench -p stickslip-benches --bench sweep`

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use stickslip::query::sweep::{EvaluatedPoints, Sweep, Workers};
use stickslip::report::rows::RowFormat;
use stickslip::ProblemSpec;

/// Runs of each measurement; the median is reported.
const RUNS: usize = 5;

/// The output formats of `sweep --out`, as `--format` takes them.
const FORMATS: [&str; 2] = ["csv", "parquet"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times[times.len() / 2]
}

fn time(mut run: impl FnMut()) -> Duration {
    run(); // warm up caches, the page cache and the thread pool
    median(
        (0..RUNS)
            .map(|_| {
                let start = Instant::now();
                run();
                start.elapsed()
            })
            .collect(),
    )
}

/// The release binary, built (or found up to date) by cargo.
fn binary() -> PathBuf {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "--bin", "stickslip"])
        .current_dir(root())
        .status()
        .expect("cargo runs");
    assert!(status.success(), "cargo build --release --bin stickslip failed");
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root().join("target"), PathBuf::from);
    target.join("release").join("stickslip")
}

fn main() {
    let problem = root().join("benches/problems/million-designs.toml");
    let text = std::fs::read_to_string(&problem).expect("the benchmark's problem file");
    let sweep = Sweep::from_spec(&ProblemSpec::parse(&text, "million-designs.toml", &[]).unwrap()).unwrap();
    let points = sweep.grid().len();
    let rows = RowFormat::Csv.rows(&sweep);
    let binary = binary();
    let out = std::env::temp_dir().join(format!("stickslip-bench-{}", std::process::id()));

    println!(
        "sweep of {points} designs ({}), median of {RUNS} runs",
        problem.display()
    );
    println!(
        "{:<36} {:>8} {:>14} {:>10}",
        "measurement", "threads", "ns per design", "× engine"
    );
    for threads in [1, 2] {
        let workers = Workers::new(Some(threads)).unwrap();
        let engine = time(|| {
            let mut evaluated = 0;
            let mut count = |chunk: &EvaluatedPoints| {
                evaluated += chunk.len();
                Ok(())
            };
            sweep.evaluate_points(0..points, &workers, &mut count, &|_| {}).unwrap();
            assert_eq!(evaluated as u64, points);
        });
        let in_memory = time(|| {
            sweep
                .write_rows(0..points, &rows, &mut std::io::sink(), &|_| {}, &workers)
                .unwrap();
        });
        let per_design = |d: Duration| d.as_secs_f64() * 1e9 / points as f64;
        let line = |name: &str, d: Duration| {
            println!(
                "{name:<36} {threads:>8} {:>14.0} {:>10.2}",
                per_design(d),
                d.as_secs_f64() / engine.as_secs_f64()
            );
        };
        line("engine (evaluate_points, no output)", engine);
        line("csv rows in memory (no files)", in_memory);
        for format in FORMATS {
            let whole = time(|| {
                let status = Command::new(&binary)
                    .args(["-q", "sweep"])
                    .arg(&problem)
                    .args(["--format", format, "--threads", &threads.to_string(), "--out"])
                    .arg(&out)
                    .status()
                    .expect("the binary runs");
                assert!(status.success(), "stickslip sweep --format {format} failed");
            });
            line(&format!("whole process, --format {format}"), whole);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}
