//! Synthetic measured records: a design's motion sampled like a test rig's
//! sensors (spring force, block and drive positions), starting anywhere in the
//! run, with Gaussian noise from a fixed seed and, on request, jittered sample
//! times. The stiction model's motion is the exact engine's at every sample
//! time; the other models' is the numerical engine's on a uniform grid; a
//! motor drive's is the independent reference's (`drive_train_reference`).

use crate::common::drive_train_reference;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stickslip::engine::exact::Motion;
use stickslip::problem::spec::Problem;

/// How a record is taken.
#[derive(Debug, Clone)]
pub struct Rig<'a> {
    /// The problem (TOML) whose design moves.
    pub problem: &'a str,
    /// Model time (s) at the record's t = 0: 0 starts from rest, later starts mid-run.
    pub skip: f64,
    /// Length of the record (s).
    pub duration: f64,
    /// Samples per second.
    pub rate: f64,
    /// Noise as a fraction of each signal's stick-slip swing (0.01 is 1 %).
    pub noise: f64,
    /// Seed of the noise (and of the jitter).
    pub seed: u64,
    /// Sample times moved by up to ±40 % of a step (stiction only).
    pub jitter: bool,
}

/// One clean sample: time, block position, spring force, drive position.
fn clean(rig: &Rig) -> Vec<[f64; 4]> {
    let problem = Problem::from_toml_str(rig.problem, "rig", &[]).unwrap();
    let design = problem.design();
    let (k, u) = (design.stiffness(), design.drive_velocity());
    let mut rng = ChaCha8Rng::seed_from_u64(rig.seed ^ 0x5eed);
    let step = 1.0 / rig.rate;
    let count = (rig.duration * rig.rate).round() as usize;
    let end = rig.skip + rig.duration + step;
    let states: Vec<(f64, f64)> = match Motion::new(design) {
        Ok(motion) => {
            let phases: Vec<_> = motion.phases(end).collect();
            (0..count)
                .map(|i| {
                    let wobble = if rig.jitter && i > 0 {
                        rng.gen_range(-0.4..0.4) * step
                    } else {
                        0.0
                    };
                    let t = rig.skip + i as f64 * step + wobble;
                    let phase = phases.iter().rev().find(|p| p.start <= t).unwrap();
                    (t, motion.state_in(phase, t).x)
                })
                .collect()
        }
        Err(_) => {
            assert!(!rig.jitter, "jittered times need the exact engine");
            let samples = problem.method().sample(design, end, step).unwrap();
            // The grid points only (events are inserted between them).
            let on_grid: Vec<_> = samples
                .iter()
                .filter(|s| ((s.t / step) - (s.t / step).round()).abs() < 1e-9)
                .collect();
            let first = on_grid.iter().position(|s| s.t >= rig.skip - 1e-9).unwrap();
            on_grid[first..first + count].iter().map(|s| (s.t, s.x)).collect()
        }
    };
    states
        .into_iter()
        .map(|(t, x)| [t - rig.skip, x, k * (u * t - x), u * t])
        .collect()
}

/// Standard normal numbers (Box–Muller).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (a, b): (f64, f64) = (rng.gen_range(f64::EPSILON..1.0), rng.gen_range(0.0..1.0));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

/// A motor drive's record, from the independent RK4 reference
/// (`drive_train_reference`, step 10⁻⁴ s): the drive position is the motor's
/// angle θ_m and the spring force `k (θ_m − x)`. Uniform times only.
fn clean_motor(rig: &Rig) -> Vec<[f64; 4]> {
    assert!(!rig.jitter, "the reference samples a uniform grid");
    let problem = Problem::from_toml_str(rig.problem, "rig", &[]).unwrap();
    let design = problem.design();
    let k = design.stiffness();
    let step = 1.0 / rig.rate;
    let count = (rig.duration * rig.rate).round() as usize;
    let first = (rig.skip * rig.rate).round() as usize;
    let end = (first + count) as f64 * step;
    let run = drive_train_reference::simulate(design, 1e-4, end, Some(step));
    run.samples[first..first + count]
        .iter()
        .map(|s| [s.t - first as f64 * step, s.y[3], k * (s.y[0] - s.y[3]), s.y[0]])
        .collect()
}

/// The record as CSV with columns `t,x,F,y`.
pub fn record_csv(rig: &Rig) -> String {
    noisy_csv(&clean(rig), rig)
}

/// A motor drive's record (the reference's motion) as CSV with columns `t,x,F,y`.
pub fn motor_record_csv(rig: &Rig) -> String {
    noisy_csv(&clean_motor(rig), rig)
}

/// Clean `rows` with the rig's noise, as CSV.
fn noisy_csv(rows: &[[f64; 4]], rig: &Rig) -> String {
    let swing = |f: &dyn Fn(&[f64; 4]) -> f64| {
        let (lo, hi) = rows
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        hi - lo
    };
    let stretch = swing(&|r| r[3] - r[1]);
    let sigma = [
        0.0,
        rig.noise * stretch,
        rig.noise * swing(&|r| r[2]),
        rig.noise * stretch,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(rig.seed);
    let mut csv = String::from("t,x,F,y\n");
    for row in rows {
        let cells: Vec<String> = (0..4)
            .map(|c| {
                let v = row[c] + if c == 0 { 0.0 } else { sigma[c] * normal(&mut rng) };
                format!("{v:.10e}")
            })
            .collect();
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    csv
}
