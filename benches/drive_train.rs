//! The drive train's numerical engine: a 100 s run of the sample design
//! driven by a motor under PI speed control (J = 0.5 kg, kp = 60, ki = 900),
//! with stiction and with Stribeck friction, beside the ideal drive's
//! numerical run of the same design in the same run; and the 100 × 100
//! controller map `drive.kp × drive.ki` of the safe region
//! (`query::safe_region::boundary_2d_on` for the boundary M = 0, the CLI's map
//! on a 100-node grid).
//!
//! `cargo bench -p stickslip-benches --bench drive_train`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use stickslip::engine::method::{Engine, Method, SimulationSpec};
use stickslip::query::safe_region::{axis_range, boundary_2d_on};
use stickslip::{Design, Drive, FrictionModel, Motor, ProblemSpec};

fn map_problem() -> ProblemSpec {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/seed-motor-map.toml");
    ProblemSpec::parse(&std::fs::read_to_string(path).unwrap(), "seed-motor-map.toml", &[]).unwrap()
}

/// The sample design with `friction` (stiction, or Stribeck with the falling
/// curve of `problems/stribeck-unstable.toml`) and the ideal drive.
fn sample(friction: FrictionModel) -> Design {
    let mut spec = map_problem();
    spec.drive = Default::default();
    if friction == FrictionModel::Stribeck {
        spec.friction.model = Some(FrictionModel::Stribeck);
        spec.friction.stribeck_velocity = Some(0.1);
    }
    spec.scenario().validate().unwrap().0
}

fn motor(design: Design) -> Design {
    design.with_drive(Drive::Motor(Motor {
        inertia: 0.5,
        kp: 60.0,
        ki: 900.0,
        torque_limit: None,
    }))
}

fn runs(c: &mut Criterion) {
    let numerical = SimulationSpec {
        engine: Some(Engine::Numerical),
        ..Default::default()
    };
    let mut group = c.benchmark_group("100 s run");
    for (name, friction) in [
        ("stiction", FrictionModel::Stiction),
        ("stribeck", FrictionModel::Stribeck),
    ] {
        let ideal = sample(friction);
        let train = motor(ideal);
        let ideal_method = Method::of(&numerical, &ideal).unwrap();
        let train_method = Method::of(&numerical, &train).unwrap();
        group.bench_function(format!("{name}, ideal drive"), |b| {
            b.iter(|| ideal_method.metrics(black_box(&ideal), 100.0).unwrap())
        });
        group.bench_function(format!("{name}, motor drive"), |b| {
            b.iter(|| train_method.metrics(black_box(&train), 100.0).unwrap())
        });
    }
    group.finish();
}

fn controller_map(c: &mut Criterion) {
    let spec = map_problem();
    let scenario = spec.scenario();
    let (x, y) = (
        axis_range(&spec, "drive.kp", "x").unwrap(),
        axis_range(&spec, "drive.ki", "y").unwrap(),
    );
    let mut group = c.benchmark_group("safe region");
    group.sample_size(10);
    group.bench_function("100 × 100 drive.kp × drive.ki", |b| {
        b.iter(|| boundary_2d_on(black_box(&scenario), x, y, 0.0, 100))
    });
    group.finish();
}

criterion_group!(benches, runs, controller_map);
criterion_main!(benches);
