//! `risk`'s draws per second: the stiction model's direct draws (each
//! classified on the level curve ζ_t(β), the slideway over its feed envelope),
//! its boundary method on a rare event, and the Stribeck model's draws (each
//! a simulated margin), all in process on every core rayon sees.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stickslip::query::risk::Risk;
use stickslip::ProblemSpec;

/// The risk query of `text` with `[risk]` replaced by `settings`.
fn query(text: &str, settings: &str) -> Risk {
    let text = match text.find("[risk]") {
        Some(at) => &text[..at],
        None => text,
    };
    let spec = ProblemSpec::parse(&format!("{text}\n[risk]\n{settings}"), "bench.toml", &[]).unwrap();
    Risk::from_spec(&spec).unwrap()
}

fn draws(c: &mut Criterion) {
    let problems = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../problems");
    let slideway = std::fs::read_to_string(problems.join("risk-slideway.toml")).unwrap();
    let mut group = c.benchmark_group("risk");
    group.sample_size(10);

    let draws = 1u64 << 20;
    // ζ = 0.35: about one draw in ten fails, so both sides of the curve are met.
    let stiction = query(
        &slideway.replace("damping_ratio = 0.4 ", "damping_ratio = 0.35 "),
        &format!("method = \"draws\"\ntolerance = 1e-9\nmax_samples = {draws}"),
    );
    group.throughput(Throughput::Elements(draws));
    group.bench_function("stiction_draws", |b| b.iter(|| stiction.estimate().unwrap()));

    // A rare event (P ≈ 5e-6) by the boundary, to 10 %.
    let rare = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.29\ndrive_velocity = 0.1\n\
                [friction]\nmodel = \"stiction\"\nmu = 0.1\nstatic_ratio = 1.5\n[uncertainty]\n\
                friction.mu = { normal = { mean = 0.1, sd = 0.004 } }\n\
                friction.static_ratio = { lognormal = { median = 1.5, sigma = 0.01 } }\n";
    let rare = query(rare, "max_samples = 262144");
    group.throughput(Throughput::Elements(1));
    group.bench_function("stiction_rare_boundary", |b| b.iter(|| rare.estimate().unwrap()));

    let stribeck_draws = 256;
    let stribeck = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.15\ndrive_velocity = 0.1\n\
                    [friction]\nmodel = \"stribeck\"\nmu = 0.1\nstatic_ratio = 1.5\nstribeck_velocity = 0.05\n\
                    [design]\ncriterion = \"no_sticking\"\n\
                    [uncertainty]\nfriction.static_ratio = { uniform = { from = 1.05, to = 1.6 } }\n";
    let stribeck = query(stribeck, &format!("tolerance = 1e-9\nmax_samples = {stribeck_draws}"));
    group.throughput(Throughput::Elements(stribeck_draws));
    group.bench_function("stribeck_draws", |b| b.iter(|| stribeck.estimate().unwrap()));
    group.finish();
}

criterion_group!(benches, draws);
criterion_main!(benches);
