//! One LuGre simulation of 100 s on the LuGre paper's example: diffsol's BDF
//! with event location, beside a hand-written fixed-step backward-Euler
//! integrator (the simplest scheme that is stable at σ0 = 1e5) whose step is
//! chosen so that its metrics agree with diffsol's to 1%. Both feed the
//! library's own metric assembly, so they are measured by one definition.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use stickslip::engine::numerical::{metrics_of, Event, EventKind, Run};
use stickslip::model::friction::FrictionLaw;
use stickslip::{Metrics, ProblemSpec};

/// The largest step tried (5e-4, 1e-3, 2e-3, 5e-3, 1e-2 s) that reaches every
/// metric to 1%: at 2e-3 s the worst is sticking time, 0.43%; at 5e-3 s the
/// period is off by 2.2%.
const STEP: f64 = 2e-3;

/// Backward Euler at a fixed step, Newton on the 3×3 system each step;
/// threshold crossings and velocity extrema by linear interpolation.
fn fixed_step(spec: &ProblemSpec, duration: f64, h: f64) -> Metrics {
    let (design, _) = spec.scenario().validate().unwrap();
    let FrictionLaw::Lugre { stuck_velocity, .. } = design.friction().law() else {
        panic!("LuGre")
    };
    let u = design.drive_velocity();
    // The library's own LuGre equations: only the integrator differs.
    let (derivatives, _) = stickslip::engine::numerical::lugre_system(&design).unwrap();
    let rhs = |t: f64, y: [f64; 3]| derivatives(t, &y);
    let mut run = Run::default();
    let mut y = [0.0; 3];
    let (mut previous_v, mut previous_a) = (0.0, 0.0);
    let steps = (duration / h).round() as u64;
    for n in 1..=steps {
        let t = n as f64 * h;
        let mut next = y;
        for _ in 0..6 {
            let f0 = rhs(t, next);
            let residual: Vec<f64> = (0..3).map(|i| next[i] - y[i] - h * f0[i]).collect();
            let mut jacobian = [[0.0; 3]; 3];
            for j in 0..3 {
                let mut shifted = next;
                let e = 1e-8 * next[j].abs().max([1e-3, 1e-3, 1e-8][j]);
                shifted[j] += e;
                let f1 = rhs(t, shifted);
                for i in 0..3 {
                    jacobian[i][j] = f64::from(u8::from(i == j)) - h * (f1[i] - f0[i]) / e;
                }
            }
            let delta = solve3(jacobian, [residual[0], residual[1], residual[2]]);
            for i in 0..3 {
                next[i] -= delta[i];
            }
            if delta.iter().map(|d| d.abs()).fold(0.0, f64::max) < 1e-14 {
                break;
            }
        }
        let a = rhs(t, next)[1];
        let v = next[1];
        if (previous_v - stuck_velocity) * (v - stuck_velocity) < 0.0 {
            let at = t - h + h * (stuck_velocity - previous_v) / (v - previous_v);
            let kind = if v > previous_v {
                EventKind::BreakAway
            } else {
                EventKind::Stick
            };
            run.events.push(Event {
                t: at,
                kind,
                v: stuck_velocity,
            });
        }
        if previous_a > 0.0 && a <= 0.0 {
            run.events.push(Event {
                t,
                kind: EventKind::Peak,
                v,
            });
        }
        run.max_velocity = run.max_velocity.max(v);
        (previous_v, previous_a, y) = (v, a, next);
    }
    metrics_of(&run, duration, u, 0.0).unwrap()
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let mut x = [0.0; 3];
    for (col, slot) in x.iter_mut().enumerate() {
        let mut m = a;
        for row in 0..3 {
            m[row][col] = b[row];
        }
        *slot = det(m) / d;
    }
    x
}

fn lugre(c: &mut Criterion) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../problems/lugre-1995.toml")).unwrap();
    let spec = ProblemSpec::parse(&text, "bench", &[]).unwrap();
    let reference = spec.scenario().metrics().unwrap();
    let baseline = fixed_step(&spec, 100.0, STEP);
    // The baseline must reach the same metrics to 1% to be a fair baseline.
    for (name, a, b) in [
        ("period", reference.period.unwrap(), baseline.period.unwrap()),
        (
            "peak_velocity",
            reference.peak_velocity.unwrap(),
            baseline.peak_velocity.unwrap(),
        ),
        (
            "sticking_time",
            reference.sticking_time.unwrap(),
            baseline.sticking_time.unwrap(),
        ),
        ("slip_time", reference.slip_time.unwrap(), baseline.slip_time.unwrap()),
        ("freezing_time", reference.freezing_time, baseline.freezing_time),
    ] {
        let error = (b / a - 1.0).abs();
        eprintln!("fixed step {STEP} s: {name} {b} vs diffsol {a} ({:.3}%)", 100.0 * error);
        assert!(
            error < 0.01,
            "the fixed-step baseline misses {name} by {:.2}%",
            100.0 * error
        );
    }
    let mut group = c.benchmark_group("lugre_100s");
    group.sample_size(20);
    group.bench_function("diffsol_bdf", |b| {
        b.iter(|| black_box(&spec).scenario().metrics().unwrap())
    });
    group.sample_size(10);
    group.bench_function("fixed_step_backward_euler", |b| {
        b.iter(|| fixed_step(black_box(&spec), 100.0, STEP))
    });
    group.finish();
}

criterion_group!(benches, lugre);
criterion_main!(benches);
