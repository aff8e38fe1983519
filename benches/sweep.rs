//! Sweep throughput of the exact engine: designs per second over 10^6
//! designs on 1 and 2 threads (rows formatted as CSV into memory, as a sweep
//! to a file does), and the reference paper's 675-point study in process.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stickslip::query::sweep::{Sweep, Workers};
use stickslip::report::rows::RowFormat;
use stickslip::ProblemSpec;

const MILLION: &str = r#"
[system]
mass = 1.0
stiffness = 2.0
damping_ratio = 0.1
drive_velocity = 0.1
[friction]
mu = 0.1
static_ratio = 1.5
[sweep]
friction.static_ratio = { from = 1.0, to = 2.0, steps = 100 }
system.damping_ratio = { from = 0.0, to = 1.2, steps = 100 }
system.drive_velocity = { from = 0.01, to = 1.0, steps = 100, scale = "log" }
"#;

fn sweep_of(text: &str) -> Sweep {
    Sweep::from_spec(&ProblemSpec::parse(text, "bench", &[]).unwrap()).unwrap()
}

fn throughput(c: &mut Criterion) {
    let million = sweep_of(MILLION);
    let points = million.grid().len();
    let mut group = c.benchmark_group("sweep_1e6");
    group.sample_size(10);
    group.throughput(Throughput::Elements(points));
    for threads in [1, 2] {
        let workers = Workers::new(Some(threads)).unwrap();
        let csv = RowFormat::Csv.rows(million.grid());
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_function(format!("csv_{threads}_threads"), |b| {
            b.iter(|| {
                let mut sink = std::io::sink();
                million
                    .write_rows(0..points, &csv, &mut sink, &|_| {}, &workers)
                    .unwrap();
            })
        });
        group.bench_function(format!("metrics_only_{threads}_threads"), |b| {
            b.iter(|| {
                pool.install(|| {
                    use rayon::prelude::*;
                    (0..points as usize)
                        .into_par_iter()
                        .with_min_len(4096)
                        .map(|i| million.metrics_at(i as u64).unwrap().sticking_time.unwrap_or(0.0))
                        .sum::<f64>()
                })
            })
        });
    }
    group.finish();

    let paper = sweep_of(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../problems/seed-sweep.toml")).unwrap(),
    );
    let workers = Workers::new(Some(2)).unwrap();
    let mut group = c.benchmark_group("paper_sweep_675");
    group.throughput(Throughput::Elements(paper.grid().len()));
    group.bench_function("validate_and_csv", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(1 << 17);
            paper.validate(0..paper.grid().len(), &workers).unwrap();
            paper
                .write_rows(
                    0..paper.grid().len(),
                    &RowFormat::Csv.rows(paper.grid()),
                    &mut out,
                    &|_| {},
                    &workers,
                )
                .unwrap();
            out
        })
    });
    group.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
