//! Identification of the shipped records end to end in process (read the
//! record, features, fit, standard errors, the identified design's metrics):
//! the stiction rig record (exact engine) and the Stribeck one (numerical); and
//! the measured tribometer record (42,579 rows) under each friction model, beside
//! reading its file alone in the same run (the fit's share is the difference).

use criterion::{criterion_group, criterion_main, Criterion};
use stickslip::identify::{identify, identify_models};
use stickslip::model::friction::FrictionModel;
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

    let file = "identify-tribometer.toml";
    let text = std::fs::read_to_string(problems.join(file)).unwrap();
    let spec = ProblemSpec::parse(&text, file, &[]).unwrap();
    let mut group = c.benchmark_group("identify_tribometer");
    group.sample_size(10);
    let measurement = spec.measurement.clone().unwrap();
    group.bench_function("read_record_only", |b| {
        b.iter(|| stickslip::problem::measurement::Measurement::read(&measurement, &problems).unwrap())
    });
    for model in FrictionModel::ALL {
        group.bench_function(model.name(), |b| {
            b.iter(|| identify_models(&spec, &problems, &[model]).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, identification);
criterion_main!(benches);
