//! Identification of the shipped records end to end in process (read the
//! record, features, fit, standard errors, the identified design's metrics):
//! the stiction rig record (exact engine) and the Stribeck one (numerical).

use criterion::{criterion_group, criterion_main, Criterion};
use stickslip::identify::identify;
use stickslip::ProblemSpec;

fn identification(c: &mut Criterion) {
    let problems = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../problems");
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    for (name, file) in [
        ("stiction_rig_30s", "identify-rig.toml"),
        ("stribeck_30s", "identify-stribeck.toml"),
    ] {
        let text = std::fs::read_to_string(problems.join(file)).unwrap();
        let spec = ProblemSpec::parse(&text, file, &[]).unwrap();
        group.bench_function(name, |b| b.iter(|| identify(&spec, &problems).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, identification);
criterion_main!(benches);
