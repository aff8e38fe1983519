//! A record driven by its measured drive: the driven engine against the exact and
//! numerical engines under a constant drive and against a brute-force RK4 written
//! here under a varying one; identification from records that RK4 generates, with
//! a drive whose speed swings between 40 % and 140 % of its mean; the shipped
//! example; and what is refused.

use crate::common;
use crate::common::run::refused;
use crate::identify::{assert_shipped, error, identify_record_text, value, TRUE_DAMPING};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use stickslip::engine::driven::{self, Drive, Start};
use stickslip::engine::exact::Motion;
use stickslip::identify::{FitStatus, Identification};
use stickslip::problem::spec::Problem;

/// Mean speed of the varying drive (m/s) and its swing's period (s).
const U: f64 = 0.1;
const SWING: f64 = 7.0;

/// The drive's speed: a slow sinusoid from 40 % to 140 % of `U` about its mean 0.9 `U`.
fn drive_speed(t: f64) -> f64 {
    U * (0.9 + 0.5 * (std::f64::consts::TAU * t / SWING).sin())
}

fn drive_position(t: f64) -> f64 {
    U * (0.9 * t + 0.5 * SWING / std::f64::consts::TAU * (1.0 - (std::f64::consts::TAU * t / SWING).cos()))
}

/// The laws the brute force knows.
#[derive(Debug, Clone, Copy)]
enum Law {
    Stiction,
    /// Stribeck velocity and exponent.
    Stribeck(f64, f64),
    /// σ0, σ1, σ2, Stribeck velocity.
    Lugre(f64, f64, f64, f64),
}

/// A load with the damper to the drive, as the problems below write it.
#[derive(Debug, Clone, Copy)]
struct Truth {
    m: f64,
    k: f64,
    c: f64,
    fs: f64,
    fc: f64,
    law: Law,
}

impl Truth {
    fn toml(&self, drive_velocity: f64) -> String {
        let (model, extra) = match self.law {
            Law::Stiction => ("stiction", String::new()),
            Law::Stribeck(vs, d) => (
                "stribeck",
                format!("stribeck_velocity = {vs:?}\nstribeck_exponent = {d:?}\nviscous = 0.0\n"),
            ),
            Law::Lugre(s0, s1, s2, vs) => (
                "lugre",
                format!("sigma0 = {s0:?}\nsigma1 = {s1:?}\nsigma2 = {s2:?}\nstribeck_velocity = {vs:?}\nstuck_velocity = 1e-4\n"),
            ),
        };
        format!(
            "[system]\nmass = {:?}\nstiffness = {:?}\ndamping = {:?}\ndrive_velocity = {drive_velocity:?}\n\
             damper = \"drive\"\n\n[friction]\nmodel = \"{model}\"\nstatic_force = {:?}\nkinetic_force = {:?}\n{extra}",
            self.m, self.k, self.c, self.fs, self.fc
        )
    }

    fn sliding(&self, speed: f64) -> f64 {
        match self.law {
            Law::Stribeck(vs, d) => self.fc + (self.fs - self.fc) * (-(speed / vs).powf(d)).exp(),
            _ => self.fc,
        }
    }
}

const SAMPLE: Truth = Truth {
    m: 1.0,
    k: 2.0,
    c: TRUE_DAMPING,
    fs: 1.4715,
    fc: 0.981,
    law: Law::Stiction,
};

const STRIBECK: Truth = Truth {
    m: 1.0,
    k: 2.0,
    c: 0.4,
    fs: 1.5,
    fc: 1.0,
    law: Law::Stribeck(0.1, 2.0),
};

/// Soft bristles (σ0 = 500 k), critically damped, so that a test's fit stays quick.
const LUGRE: Truth = Truth {
    m: 1.0,
    k: 2.0,
    c: 0.0,
    fs: 1.5,
    fc: 1.0,
    law: Law::Lugre(1000.0, 31.622776601683793, 0.4, 0.01),
};

/// The brute force: fixed RK4 steps of `h` from rest with the spring relaxed at
/// t = 0 under the drive `y(t)`, a stick where the velocity changes sign (at the
/// step's linear interpolation), sampled every `per` steps: (t, x, v, y, ẏ).
fn brute_force(
    truth: &Truth,
    h: f64,
    per: usize,
    count: usize,
    y: &dyn Fn(f64) -> f64,
    yd: &dyn Fn(f64) -> f64,
) -> Vec<[f64; 5]> {
    let (m, k, c) = (truth.m, truth.k, truth.c);
    let applied = |t: f64, x: f64, v: f64| k * (y(t) - x) + c * (yd(t) - v);
    let (mut x, mut v, mut z) = (0.0f64, 0.0f64, 0.0f64);
    let mut sign = 0.0f64; // 0 while stuck
    let mut out = Vec::with_capacity(count);
    for i in 0..count * per {
        let t = i as f64 * h;
        if i % per == 0 {
            out.push([t, x, v, y(t), yd(t)]);
        }
        match truth.law {
            Law::Lugre(s0, s1, s2, vs) => {
                let g = |v: f64| truth.fc + (truth.fs - truth.fc) * (-(v / vs).powi(2)).exp();
                let rate = |t: f64, s: [f64; 3]| {
                    let zr = s[1] - s0 * s[1].abs() * s[2] / g(s[1]);
                    [s[1], (applied(t, s[0], s[1]) - s0 * s[2] - s1 * zr - s2 * s[1]) / m, zr]
                };
                let add = |s: [f64; 3], d: [f64; 3], f: f64| [s[0] + f * d[0], s[1] + f * d[1], s[2] + f * d[2]];
                let s = [x, v, z];
                let k1 = rate(t, s);
                let k2 = rate(t + h / 2.0, add(s, k1, h / 2.0));
                let k3 = rate(t + h / 2.0, add(s, k2, h / 2.0));
                let k4 = rate(t + h, add(s, k3, h));
                let n: Vec<f64> = (0..3)
                    .map(|j| s[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]))
                    .collect();
                (x, v, z) = (n[0], n[1], n[2]);
            }
            _ => {
                if sign == 0.0 {
                    let f = applied(t, x, 0.0);
                    if f.abs() < truth.fs {
                        continue;
                    }
                    sign = f.signum();
                }
                let acc = |t: f64, x: f64, v: f64| (applied(t, x, v) - sign * truth.sliding(v.abs())) / m;
                let (a1, b1) = (v, acc(t, x, v));
                let (a2, b2) = (v + h / 2.0 * b1, acc(t + h / 2.0, x + h / 2.0 * a1, v + h / 2.0 * b1));
                let (a3, b3) = (v + h / 2.0 * b2, acc(t + h / 2.0, x + h / 2.0 * a2, v + h / 2.0 * b2));
                let (a4, b4) = (v + h * b3, acc(t + h, x + h * a3, v + h * b3));
                let xn = x + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
                let vn = v + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
                if sign * vn <= 0.0 && v != 0.0 {
                    x += (xn - x) * v / (v - vn);
                    v = 0.0;
                    sign = 0.0;
                } else {
                    (x, v) = (xn, vn);
                }
            }
        }
    }
    out
}

/// The problem of a truth's text.
fn problem_of(text: &str) -> Problem {
    Problem::from_toml_str(text, "truth", &[]).unwrap()
}

fn grid(count: usize, step: f64) -> Vec<f64> {
    (0..count).map(|i| i as f64 * step).collect()
}

#[test]
fn a_constant_measured_drive_moves_the_load_as_the_exact_engine_does() {
    let problem = problem_of(&SAMPLE.toml(U));
    let design = problem.design();
    let motion = Motion::new(design).unwrap();
    let (count, step) = (2001, 0.01);
    let t = grid(count, step);
    let phases: Vec<_> = motion.phases(t[count - 1] + 1.0).collect();
    let exact: Vec<f64> = t
        .iter()
        .map(|&t| {
            let phase = phases.iter().rev().find(|p| p.start <= t).unwrap();
            motion.state_in(phase, t).x
        })
        .collect();
    let scale = SAMPLE.fs / SAMPLE.k;
    let start = Start {
        stretch: 0.0,
        bristle: None,
    };
    for drive in [
        Drive::from_velocity(&t, &vec![U; count]).unwrap(),
        Drive::from_position(&t, &t.iter().map(|t| U * t).collect::<Vec<_>>()).unwrap(),
    ] {
        let states = driven::simulate(design, &drive, start, count).unwrap();
        let worst = states
            .iter()
            .zip(&exact)
            .map(|(s, x)| (s.x - x).abs())
            .fold(0.0, f64::max);
        // Three stick-slip cycles, each break-away and stick located.
        eprintln!("{:?}: worst {worst} m", drive.interpolation());
        assert!(worst < 1e-9 * scale, "{:?}: {worst}", drive.interpolation());
    }
}

#[test]
fn a_constant_measured_drive_moves_stribeck_and_lugre_as_the_numerical_engine_does() {
    for (truth, duration) in [(STRIBECK, 20.0), (LUGRE, 15.0)] {
        let problem = problem_of(&truth.toml(U));
        let design = problem.design();
        let step = 0.01;
        let samples = problem.method().sample(design, duration, step).unwrap();
        let mut on_grid: Vec<_> = samples
            .iter()
            .filter(|s| ((s.t / step) - (s.t / step).round()).abs() < 1e-9)
            .collect();
        // An event on a grid time is sampled twice.
        on_grid.dedup_by(|a, b| a.t == b.t);
        let t: Vec<f64> = on_grid.iter().map(|s| s.t).collect();
        let drive = Drive::from_velocity(&t, &vec![U; t.len()]).unwrap();
        // The numerical engine starts LuGre's bristles at rest.
        let start = Start {
            stretch: 0.0,
            bristle: Some(0.0),
        };
        let states = driven::simulate(design, &drive, start, t.len()).unwrap();
        let worst = states
            .iter()
            .zip(&on_grid)
            .map(|(s, n)| (s.x - n.x).abs())
            .fold(0.0, f64::max);
        eprintln!("{:?}: worst {worst} m", truth.law);
        assert!(worst < 1e-5 * truth.fs / truth.k, "{:?}: {worst}", truth.law);
    }
}

#[test]
fn a_varying_measured_drive_moves_the_load_as_a_brute_force_rk4_does() {
    for truth in [SAMPLE, STRIBECK, LUGRE] {
        let reference = brute_force(&truth, 1e-5, 1000, 2001, &drive_position, &drive_speed);
        let problem = problem_of(&truth.toml(U));
        let design = problem.design();
        let t: Vec<f64> = reference.iter().map(|r| r[0]).collect();
        for drive in [
            Drive::from_velocity(&t, &reference.iter().map(|r| r[4]).collect::<Vec<_>>()).unwrap(),
            Drive::from_position(&t, &reference.iter().map(|r| r[3]).collect::<Vec<_>>()).unwrap(),
        ] {
            let start = Start {
                stretch: 0.0,
                bristle: Some(0.0),
            };
            let states = driven::simulate(design, &drive, start, t.len()).unwrap();
            // Linear in position, the drive's speed steps at each sample: its damper
            // force is off by c ÿ Δt/2, which moves the block by much less than 1e-3 of F_s/k.
            let tolerance = match drive.interpolation() {
                driven::Interpolation::Velocity => 1e-4,
                driven::Interpolation::Position => 1e-3,
            };
            let worst = states
                .iter()
                .zip(&reference)
                .map(|(s, r)| ((s.y - s.x) - (r[3] - r[1])).abs())
                .fold(0.0, f64::max);
            eprintln!("{:?} {:?}: worst {worst} m", truth.law, drive.interpolation());
            assert!(
                worst < tolerance * truth.fs / truth.k,
                "{:?} {:?}: {worst}",
                truth.law,
                drive.interpolation()
            );
        }
    }
}

/// A record of `truth` under the varying drive: 30 s at 100 Hz from 2 s after the
/// drive started (the block still stuck), columns `t,F,x,y,v`, 1 % noise on the
/// spring force and the block's position (of their swing), the drive's own
/// columns clean (an encoder's).
fn record(truth: &Truth, seed: u64) -> String {
    let h: f64 = if matches!(truth.law, Law::Lugre(..)) {
        2e-5
    } else {
        1e-4
    };
    let per = (0.01 / h).round() as usize;
    let rows = brute_force(truth, h, per, 3200, &drive_position, &drive_speed);
    let rows = &rows[200..];
    let swing = |f: &dyn Fn(&[f64; 5]) -> f64| {
        let (lo, hi) = rows
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        hi - lo
    };
    let force_sigma = 0.01 * swing(&|r| truth.k * (r[3] - r[1]));
    let position_sigma = 0.01 * swing(&|r| r[3] - r[1]);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = || {
        use rand::Rng;
        let (a, b): (f64, f64) = (rng.gen_range(f64::EPSILON..1.0), rng.gen_range(0.0..1.0));
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let mut csv = String::from("t,F,x,y,v\n");
    for r in rows {
        let force = truth.k * (r[3] - r[1]) + force_sigma * normal();
        let x = r[1] + position_sigma * normal();
        csv.push_str(&format!(
            "{:.10e},{force:.10e},{x:.10e},{:.10e},{:.10e}\n",
            r[0] - 2.0,
            r[3],
            r[4]
        ));
    }
    csv
}

/// The fitted values within 3 standard errors of the truth, each σ small.
fn assert_recovered(answer: &Identification, truth: &[(&str, f64)]) {
    assert_eq!(answer.status, FitStatus::Converged, "{answer:?}");
    for &(path, want) in truth {
        let (got, sigma) = (value(answer, path), error(answer, path));
        eprintln!("{path}: {got} ± {sigma} (truth {want})");
        assert!((got - want).abs() < 3.0 * sigma, "{path}: {got} ± {sigma} vs {want}");
        assert!(sigma > 0.0 && sigma < 0.05 * want.abs(), "{path}: σ = {sigma}");
    }
}

fn off(truth: &Truth, factor: f64) -> Truth {
    Truth {
        c: truth.c * factor,
        fs: truth.fs * factor,
        fc: truth.fc / factor,
        ..*truth
    }
}

#[test]
fn stiction_under_a_measured_drive_velocity_is_recovered_and_a_constant_drive_fits_worse() {
    let csv = record(&SAMPLE, 1);
    let start = off(&SAMPLE, 1.2).toml(0.09);
    let driven = identify_record_text(&csv, &start, "spring_force = \"F\"\ndrive_velocity = \"v\"", "");
    assert_recovered(
        &driven,
        &[
            ("friction.static_force", SAMPLE.fs),
            ("friction.kinetic_force", SAMPLE.fc),
            ("system.damping", SAMPLE.c),
        ],
    );
    // The block starts at rest 2 s into the drive: F = k y(2).
    let initial = driven.initial_spring_force.unwrap();
    assert!((initial - SAMPLE.k * drive_position(2.0)).abs() < 0.01, "{initial}");
    let reason = driven.reason.as_deref().unwrap();
    assert!(
        reason.contains("system.drive_velocity is not used by the fit"),
        "{reason}"
    );
    // The same record fitted as a steady cycle at the mean speed: not this motion.
    let steady = identify_record_text(&csv, &start, "spring_force = \"F\"", "");
    assert!(
        steady.status == FitStatus::PoorFit || steady.rms_residual[0].rms > 2.0 * driven.rms_residual[0].rms,
        "{steady:?}"
    );
    eprintln!(
        "rms: driven {} N, steady {} N ({})",
        driven.rms_residual[0].rms,
        steady.rms_residual[0].rms,
        steady.status.name()
    );
}

#[test]
fn stribeck_under_a_measured_drive_position_is_recovered_with_its_stribeck_velocity() {
    let csv = record(&STRIBECK, 2);
    let start = Truth {
        law: Law::Stribeck(0.12, 2.0),
        ..off(&STRIBECK, 1.15)
    }
    .toml(0.09);
    let answer = identify_record_text(
        &csv,
        &start,
        "spring_force = \"F\"\nposition = \"x\"\ndrive_position = \"y\"\ndrive = \"input\"",
        "fit = [\"friction.static_force\", \"friction.kinetic_force\", \"system.damping\", \"friction.stribeck_velocity\"]",
    );
    assert_recovered(
        &answer,
        &[
            ("friction.static_force", STRIBECK.fs),
            ("friction.kinetic_force", STRIBECK.fc),
            ("system.damping", STRIBECK.c),
            ("friction.stribeck_velocity", 0.1),
        ],
    );
}

#[test]
fn lugre_under_a_measured_drive_velocity_is_recovered_with_its_viscous_term() {
    let csv = record(&LUGRE, 3);
    let start = Truth {
        law: Law::Lugre(1000.0, 31.622776601683793, 0.5, 0.01),
        ..off(&LUGRE, 1.1)
    }
    .toml(0.09);
    let answer = identify_record_text(
        &csv,
        &start,
        "spring_force = \"F\"\ndrive_velocity = \"v\"",
        "fit = [\"friction.static_force\", \"friction.kinetic_force\", \"friction.sigma2\"]",
    );
    assert_recovered(
        &answer,
        &[
            ("friction.static_force", LUGRE.fs),
            ("friction.kinetic_force", LUGRE.fc),
            ("friction.sigma2", 0.4),
        ],
    );
}

/// The record shipped with problems/identify-driven.toml.
#[test]
fn the_shipped_driven_record_is_reproducible() {
    assert_shipped("data/driven-run.csv", &record(&SAMPLE, 11));
    let path = common::problem("identify-driven.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let spec = stickslip::problem::spec::ProblemSpec::parse(&text, "identify-driven.toml", &[]).unwrap();
    let answer = stickslip::identify::identify(&spec, path.parent().unwrap()).unwrap();
    assert_eq!(answer.status, FitStatus::Converged, "{answer:?}");
    for (path, want) in [
        ("friction.static_force", SAMPLE.fs),
        ("friction.kinetic_force", SAMPLE.fc),
        ("system.damping", SAMPLE.c),
    ] {
        let (got, sigma) = (value(&answer, path), error(&answer, path));
        assert!((got - want).abs() < 3.0 * sigma, "{path}: {got} ± {sigma} vs {want}");
    }
}

/// A problem beside a record in a temporary folder; its path.
fn problem_with(dir: &std::path::Path, csv: &str, measurement: &str, extra: &str) -> String {
    std::fs::write(dir.join("record.csv"), csv).unwrap();
    let text = format!(
        "{}{extra}\n[measurement]\nfile = \"record.csv\"\ntime = \"t\"\n{measurement}\n",
        SAMPLE.toml(U)
    );
    let path = dir.join("p.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn what_a_measured_drive_cannot_be_is_refused_by_name() {
    let dir = common::tempdir().unwrap();
    let csv = record(&SAMPLE, 5);
    let identify = |measurement: &str, extra: &str, csv: &str| {
        let path = problem_with(dir.path(), csv, measurement, extra);
        refused(&["identify", &path])
    };
    // The drive's column is not in the file.
    let stderr = identify("spring_force = \"F\"\ndrive_velocity = \"speed\"", "", &csv);
    assert!(
        stderr.contains("measurement.drive_velocity")
            && stderr.contains("\"speed\"")
            && stderr.contains("t, F, x, y, v"),
        "{stderr}"
    );
    // A drive cell that is not a number.
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[10].split(',').map(str::to_string).collect();
    cells[4] = "nan".into();
    lines[10] = cells.join(",");
    let stderr = identify(
        "spring_force = \"F\"\ndrive_velocity = \"v\"",
        "",
        &(lines.join("\n") + "\n"),
    );
    assert!(
        stderr.contains("row 11, column \"v\" = `nan`: must be a finite number"),
        "{stderr}"
    );
    // `drive = "input"` names the drive's position column, which is missing.
    let stderr = identify("spring_force = \"F\"\ndrive = \"input\"", "", &csv);
    assert!(
        stderr.contains("measurement.drive") && stderr.contains("drive_position"),
        "{stderr}"
    );
    // Both a velocity and a position as the drive.
    let stderr = identify(
        "spring_force = \"F\"\ndrive_velocity = \"v\"\ndrive_position = \"y\"",
        "",
        &csv,
    );
    assert!(stderr.contains("measurement.drive_position"), "{stderr}");
    // A velocity's drive shares no zero with the block's position.
    let stderr = identify("position = \"x\"\ndrive_velocity = \"v\"", "", &csv);
    assert!(
        stderr.contains("measurement.spring_force") && stderr.contains("friction level"),
        "{stderr}"
    );
    // The measured drive replaces a motor.
    let motor = "\n[drive]\nmodel = \"motor\"\ninertia = 1.0\nkp = 10.0\nki = 10.0\n";
    let stderr = identify("spring_force = \"F\"\ndrive_velocity = \"v\"", motor, &csv);
    assert!(
        stderr.contains("drive.model") && stderr.contains("replaces the motor"),
        "{stderr}"
    );
}
