//! Time per design of the exact engine (metrics only, no series), beside a
//! fixed-step step-and-check baseline that computes the same metrics, in the
//! same run. The baseline is the brute-force reference of the tests, at the
//! step that reproduces the exact metrics to about 1e-6 s on the seed design.

#[allow(dead_code)] // the tests use more of the reference than the baseline needs
#[path = "../tests/common/brute_force.rs"]
mod brute_force;
#[path = "../tests/common/designs.rs"]
mod designs;

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stickslip::{simulate, DamperPlacement, Design, Motion};

/// Designs spread over damping regimes and friction drops.
fn designs() -> Vec<Design> {
    let mut out = Vec::new();
    for zeta in [0.0, 0.05, 0.141, 0.3, 0.6, 0.9, 1.0, 1.5] {
        for ratio in [1.1, 1.25, 1.5, 1.8] {
            for u in [0.05, 0.1, 0.3] {
                out.push(designs::design(1.0, 2.0, zeta, u, 0.1, ratio, DamperPlacement::Drive));
            }
        }
    }
    out
}

fn per_design(c: &mut Criterion) {
    let designs = designs();
    let mut group = c.benchmark_group("per_design");
    group.throughput(Throughput::Elements(designs.len() as u64));
    group.bench_function("exact", |b| {
        b.iter(|| {
            for d in &designs {
                black_box(simulate(black_box(d)).unwrap());
            }
        })
    });
    group.finish();

    let seed = designs::seed_design();
    let duration = Motion::new(&seed).unwrap().default_duration();
    let period_scale = 2.0 * std::f64::consts::PI / seed.natural_frequency();
    let mut baseline = c.benchmark_group("per_design_baseline");
    baseline.sample_size(10);
    baseline.throughput(Throughput::Elements(1));
    for steps_per_period in [1e3, 1e4] {
        baseline.bench_with_input(
            BenchmarkId::new("fixed_step", steps_per_period),
            &(period_scale / steps_per_period),
            |b, &h| b.iter(|| black_box(brute_force::simulate(black_box(&seed), h, duration))),
        );
    }
    baseline.bench_function("exact_seed", |b| {
        b.iter(|| black_box(simulate(black_box(&seed)).unwrap()))
    });
    baseline.finish();
}

criterion_group!(benches, per_design);
criterion_main!(benches);
