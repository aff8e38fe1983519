//! `identify` from a friction record (the friction force beside the measured
//! motion): each model recovered from records generated inside the test by an
//! independent route (the laws written out here; LuGre's bristles by RK4 with fine
//! substeps along the analytic velocity), the standard errors against a
//! Monte-Carlo spread, the model comparison picking the generator, scales and
//! units, and bad records refused by file, row and column.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::common;
use crate::common::cmd::{contains, Command};
use crate::common::records::normal;
use stickslip::identify::{identify, identify_models, FitStatus, Identification};
use stickslip::model::friction::FrictionModel;
use stickslip::ProblemSpec;

/// The samples per second and length (s) of every synthetic record.
const RATE: f64 = 1000.0;
const DURATION: f64 = 8.0;
/// Top sliding speed (m/s) of the profile.
const TOP: f64 = 0.05;
/// Force noise (N).
const NOISE: f64 = 0.01;

/// The velocity profile (m/s): at rest for 1 s, a half sine forward over 1 s, at
/// rest, a half sine back, every 4 s; and its position (m).
fn velocity(t: f64) -> f64 {
    let phase = t.rem_euclid(4.0);
    let half = |s: f64| TOP * (std::f64::consts::PI * s).sin();
    match phase {
        p if (1.0..2.0).contains(&p) => half(p - 1.0),
        p if (3.0..4.0).contains(&p) => -half(p - 3.0),
        _ => 0.0,
    }
}

fn position(t: f64) -> f64 {
    let stroke = 2.0 * TOP / std::f64::consts::PI;
    let cycles = (t / 4.0).floor();
    let phase = t - 4.0 * cycles;
    let part = |s: f64| TOP / std::f64::consts::PI * (1.0 - (std::f64::consts::PI * s).cos());
    match phase {
        p if p < 1.0 => 0.0,
        p if p < 2.0 => part(p - 1.0),
        p if p < 3.0 => stroke,
        p => stroke - part(p - 3.0),
    }
}

/// A law with true sticking: the sliding force with the velocity's sign; at rest
/// a ramp reaching `±F_s` at the last sample before the next slide.
struct Sticking {
    fc: f64,
    fs: f64,
    /// Stribeck velocity and exponent, viscous (None: stiction).
    stribeck: Option<(f64, f64, f64)>,
}

impl Sticking {
    fn sliding(&self, v: f64) -> f64 {
        let s = v.abs();
        let magnitude = match self.stribeck {
            None => self.fc,
            Some((vs, delta, viscous)) => self.fc + (self.fs - self.fc) * (-(s / vs).powf(delta)).exp() + viscous * s,
        };
        v.signum() * magnitude
    }

    fn force(&self, time: &[f64]) -> Vec<f64> {
        let n = time.len();
        let v: Vec<f64> = time.iter().map(|&t| velocity(t)).collect();
        let mut f = vec![0.0; n];
        let mut i = 0;
        while i < n {
            if v[i] != 0.0 {
                f[i] = self.sliding(v[i]);
                i += 1;
                continue;
            }
            let start = i;
            while i < n && v[i] == 0.0 {
                i += 1;
            }
            // The next slide's direction sets where the ramp goes.
            let sign = if i < n { v[i].signum() } else { 1.0 };
            let from = if start > 0 { f[start - 1] } else { -sign * 0.5 * self.fs };
            let len = (i - start).max(1) as f64;
            for (k, slot) in f[start..i].iter_mut().enumerate() {
                let s = (k + 1) as f64 / len;
                *slot = from + (sign * self.fs - from) * s;
            }
        }
        f
    }
}

/// LuGre by classical RK4 with `substeps` per sample along the analytic velocity.
struct Lugre {
    fc: f64,
    fs: f64,
    vs: f64,
    sigma0: f64,
    sigma1: f64,
    sigma2: f64,
}

impl Lugre {
    fn rate(&self, v: f64, z: f64) -> f64 {
        let g = self.fc + (self.fs - self.fc) * (-(v / self.vs).powi(2)).exp();
        v - self.sigma0 * v.abs() * z / g
    }

    fn force(&self, time: &[f64]) -> Vec<f64> {
        const SUBSTEPS: usize = 20;
        let mut z = 0.0;
        let mut out = Vec::with_capacity(time.len());
        for (i, &t) in time.iter().enumerate() {
            let v = velocity(t);
            out.push(self.sigma0 * z + self.sigma1 * self.rate(v, z) + self.sigma2 * v);
            if let Some(&next) = time.get(i + 1) {
                let h = (next - t) / SUBSTEPS as f64;
                for k in 0..SUBSTEPS {
                    let s = t + k as f64 * h;
                    let k1 = self.rate(velocity(s), z);
                    let k2 = self.rate(velocity(s + h / 2.0), z + h / 2.0 * k1);
                    let k3 = self.rate(velocity(s + h / 2.0), z + h / 2.0 * k2);
                    let k4 = self.rate(velocity(s + h), z + h * k3);
                    z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                }
            }
        }
        out
    }
}

const STICKING: Sticking = Sticking {
    fc: 1.0,
    fs: 1.5,
    stribeck: None,
};
const STRIBECK: Sticking = Sticking {
    fc: 1.0,
    fs: 1.5,
    stribeck: Some((0.01, 1.0, 2.0)),
};
const LUGRE: Lugre = Lugre {
    fc: 1.0,
    fs: 1.5,
    vs: 0.01,
    sigma0: 1000.0,
    sigma1: 5.0,
    sigma2: 2.0,
};

fn times() -> Vec<f64> {
    (0..(DURATION * RATE) as usize).map(|i| i as f64 / RATE).collect()
}

/// Write `force` (with noise of `seed`) beside the position and the velocity as a
/// CSV in `dir`.
fn write_record(dir: &Path, name: &str, force: &[f64], seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut text = String::from("t,x,v,F\n");
    for (t, f) in times().iter().zip(force) {
        text.push_str(&format!(
            "{t},{:.17e},{:.17e},{:.17e}\n",
            position(*t),
            velocity(*t),
            f + NOISE * normal(&mut rng)
        ));
    }
    std::fs::write(dir.join(name), text).unwrap();
}

/// The problem fitting `file` under `model`, starting 20 % off the truth, with the
/// other models' keys for a comparison. A law with true sticking reads the measured
/// velocity (its break-aways are then the last samples at rest), LuGre the position.
fn problem(file: &str, model: &str, extra: &str) -> String {
    let motion = if model == "lugre" {
        "position = \"x\""
    } else {
        "velocity = \"v\""
    };
    let compare = |name: &str, keys: &str| {
        if name == model {
            String::new()
        } else {
            format!("[compare.{name}]\n{keys}\n")
        }
    };
    format!(
        r#"
[system]
mass = 1.0
stiffness = 100.0
damping_ratio = 0.2
drive_velocity = 0.05
damper = "ground"

[friction]
model = "{model}"
kinetic_force = 1.2
static_force = 1.8
{keys}

{compare_stribeck}{compare_lugre}
[simulation]
duration = 20.0

[measurement]
file = "{file}"
time = "t"
{motion}
friction_force = "F"
stuck_velocity = 1e-9
{extra}
"#,
        compare_stribeck = compare("stribeck", STRIBECK_KEYS),
        compare_lugre = compare("lugre", LUGRE_KEYS),
        keys = match model {
            "stribeck" => STRIBECK_KEYS,
            "lugre" => LUGRE_KEYS,
            _ => "",
        }
    )
}

const STRIBECK_KEYS: &str = "stribeck_velocity = 0.012\nstribeck_exponent = 1.2\nviscous = 1.6";
const LUGRE_KEYS: &str = "sigma0 = 800.0\nsigma1 = 4.0\nsigma2 = 1.6\nstribeck_velocity = 0.012";

fn spec(text: &str) -> ProblemSpec {
    ProblemSpec::parse(text, "test.toml", &[]).expect("a valid problem")
}

fn value(id: &Identification, path: &str) -> f64 {
    id.parameters
        .iter()
        .find(|(p, _)| p == path)
        .unwrap_or_else(|| panic!("{path}: {:?}", id.parameters))
        .1
}

fn sigma(id: &Identification, path: &str) -> f64 {
    id.standard_errors
        .iter()
        .find(|(p, _)| p == path)
        .unwrap_or_else(|| panic!("{path}: {:?}", id.standard_errors))
        .1
}

fn within_three_sigma(id: &Identification, truth: &[(&str, f64)]) {
    for &(path, true_value) in truth {
        let (v, s) = (value(id, path), sigma(id, path));
        assert!(
            (v - true_value).abs() <= 3.0 * s,
            "{path} = {v} ± {s}, truth {true_value}: {:?}",
            id.reason
        );
    }
}

fn sticking_truth(law: &Sticking) -> Vec<(&'static str, f64)> {
    let mut truth = vec![("friction.kinetic_force", law.fc), ("friction.static_force", law.fs)];
    if let Some((vs, delta, viscous)) = law.stribeck {
        truth.extend([
            ("friction.stribeck_velocity", vs),
            ("friction.stribeck_exponent", delta),
            ("friction.viscous", viscous),
        ]);
    }
    truth
}

const LUGRE_TRUTH: [(&str, f64); 6] = [
    ("friction.kinetic_force", LUGRE.fc),
    ("friction.static_force", LUGRE.fs),
    ("friction.stribeck_velocity", LUGRE.vs),
    ("friction.sigma0", LUGRE.sigma0),
    ("friction.sigma1", LUGRE.sigma1),
    ("friction.sigma2", LUGRE.sigma2),
];

#[test]
fn each_model_is_recovered_within_three_sigma_and_its_fit_converges() {
    let dir = common::tempdir().unwrap();
    write_record(dir.path(), "stiction.csv", &STICKING.force(&times()), 1);
    write_record(dir.path(), "stribeck.csv", &STRIBECK.force(&times()), 2);
    write_record(dir.path(), "lugre.csv", &LUGRE.force(&times()), 3);
    for (model, truth) in [
        ("stiction", sticking_truth(&STICKING)),
        ("stribeck", sticking_truth(&STRIBECK)),
        ("lugre", LUGRE_TRUTH.to_vec()),
    ] {
        let id = identify(&spec(&problem(&format!("{model}.csv"), model, "")), dir.path()).unwrap();
        assert_eq!(id.status, FitStatus::Converged, "{model}: {:?}", id.reason);
        within_three_sigma(&id, &truth);
        let q = id.quality.unwrap();
        // The right law leaves the noise: rms at its level, R² near 1, no structure.
        assert!((q.rms / NOISE - 1.0).abs() < 0.1, "{model}: rms {}", q.rms);
        assert!(
            q.lag1_autocorrelation.abs() < 0.1,
            "{model}: {}",
            q.lag1_autocorrelation
        );
        assert!(q.r_squared > 0.999, "{model}: R² {}", q.r_squared);
        assert!((q.noise / NOISE - 1.0).abs() < 0.15, "{model}: noise {}", q.noise);
    }
}

#[test]
fn standard_errors_match_the_spread_over_fifty_noise_draws() {
    let dir = common::tempdir().unwrap();
    for (model, clean, paths) in [
        (
            "stribeck",
            STRIBECK.force(&times()),
            vec!["friction.kinetic_force", "friction.static_force", "friction.viscous"],
        ),
        (
            "lugre",
            LUGRE.force(&times()),
            LUGRE_TRUTH.iter().map(|t| t.0).collect(),
        ),
    ] {
        let mut draws: Vec<Vec<f64>> = Vec::new();
        let mut errors: Vec<Vec<f64>> = Vec::new();
        for seed in 0..50 {
            write_record(dir.path(), "draw.csv", &clean, 100 + seed);
            // From the truth: the spread of the minimum, not of the way to it.
            let text = problem("draw.csv", model, "")
                .replace("kinetic_force = 1.2", "kinetic_force = 1.0")
                .replace("static_force = 1.8", "static_force = 1.5")
                .replace(
                    STRIBECK_KEYS,
                    "stribeck_velocity = 0.01\nstribeck_exponent = 1.0\nviscous = 2.0",
                )
                .replace(
                    LUGRE_KEYS,
                    "sigma0 = 1000.0\nsigma1 = 5.0\nsigma2 = 2.0\nstribeck_velocity = 0.01",
                );
            let id = identify(&spec(&text), dir.path()).unwrap();
            assert_eq!(id.status, FitStatus::Converged, "{model} {seed}: {:?}", id.reason);
            draws.push(paths.iter().map(|p| value(&id, p)).collect());
            errors.push(paths.iter().map(|p| sigma(&id, p)).collect());
        }
        for (k, path) in paths.iter().enumerate() {
            let values: Vec<f64> = draws.iter().map(|d| d[k]).collect();
            let mean = values.iter().sum::<f64>() / 50.0;
            let spread = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 49.0).sqrt();
            let predicted = errors.iter().map(|e| e[k]).sum::<f64>() / 50.0;
            assert!(
                (predicted / spread - 1.0).abs() < 0.3,
                "{model} {path}: standard error {predicted} against a spread of {spread}"
            );
        }
    }
}

#[test]
fn the_comparison_picks_the_generating_model_and_refuses_stiction_on_hysteresis() {
    let dir = common::tempdir().unwrap();
    write_record(dir.path(), "stiction.csv", &STICKING.force(&times()), 11);
    write_record(dir.path(), "stribeck.csv", &STRIBECK.force(&times()), 12);
    write_record(dir.path(), "lugre.csv", &LUGRE.force(&times()), 13);
    for generator in FrictionModel::ALL {
        let file = format!("{}.csv", generator.name());
        let comparison =
            identify_models(&spec(&problem(&file, "stiction", "")), dir.path(), &FrictionModel::ALL).unwrap();
        assert_eq!(
            comparison.recommended,
            Some(generator),
            "{generator}: {}",
            comparison.verdict
        );
        let fit = comparison.recommended_fit().unwrap();
        assert_eq!(fit.answer.status, FitStatus::Converged, "{generator}");
        assert!(!fit.structured, "{generator}");
    }
    // The LuGre record's hysteresis (the bristles' lag after each reversal) is
    // structure no static law leaves white: stiction is a poor fit, not a success.
    let comparison = identify_models(
        &spec(&problem("lugre.csv", "stiction", "")),
        dir.path(),
        &[FrictionModel::Stiction],
    )
    .unwrap();
    let stiction = &comparison.fits[0];
    assert_eq!(
        stiction.answer.status,
        FitStatus::PoorFit,
        "{:?}",
        stiction.answer.reason
    );
    assert!(stiction.structured);
    assert!(comparison.verdict.contains("poor_fit"), "{}", comparison.verdict);
}

#[test]
fn scaled_columns_in_other_units_identify_as_the_si_record() {
    let dir = common::tempdir().unwrap();
    write_record(dir.path(), "si.csv", &LUGRE.force(&times()), 21);
    // The same record in mm, µN with the opposite sign and ms, tab-separated.
    let si = std::fs::read_to_string(dir.path().join("si.csv")).unwrap();
    let mut other = String::from("time_ms\tx_mm\tF_uN\n");
    for line in si.lines().skip(1) {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        other.push_str(&format!(
            "{:.17e}\t{:.17e}\t{:.17e}\n",
            cells[0] * 1e3,
            cells[1] * 1e3,
            -cells[3] * 1e6
        ));
    }
    std::fs::write(dir.path().join("other.tsv"), other).unwrap();
    let a = identify(&spec(&problem("si.csv", "lugre", "")), dir.path()).unwrap();
    let text = problem(
        "other.tsv",
        "lugre",
        "scale.time = 1e-3\nscale.position = 1e-3\nscale.friction_force = -1e-6\n",
    )
    .replace("time = \"t\"", "time = \"time_ms\"")
    .replace("position = \"x\"", "position = \"x_mm\"")
    .replace("friction_force = \"F\"", "friction_force = \"F_uN\"");
    let b = identify(&spec(&text), dir.path()).unwrap();
    for (path, _) in LUGRE_TRUTH {
        let (x, y) = (value(&a, path), value(&b, path));
        assert!((x - y).abs() <= 1e-6 * x.abs(), "{path}: {x} against {y}");
    }
    assert!(b.reason.unwrap().contains("friction_force multiplied by -1e-6"));
}

#[test]
fn a_measured_normal_force_scales_the_friction_law() {
    // F = μ N(t) with N swinging 20 % around m g: fitted per unit load, the
    // forces come back at m g, and without the column the fit is poor.
    let dir = common::tempdir().unwrap();
    let time = times();
    let load: Vec<f64> = time.iter().map(|t| 1.0 + 0.2 * (0.7 * t).sin()).collect();
    // The law's forces scale with the load, its viscous term does not.
    let weight = 9.81;
    let viscous = STRIBECK.stribeck.unwrap().2;
    let force: Vec<f64> = STRIBECK
        .force(&time)
        .iter()
        .zip(&load)
        .zip(&time)
        .map(|((f, n), t)| (f - viscous * velocity(*t)) * n + viscous * velocity(*t))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut text = String::from("t,x,v,F,N\n");
    for ((t, f), n) in time.iter().zip(&force).zip(&load) {
        let noisy = f + NOISE * normal(&mut rng);
        text.push_str(&format!(
            "{t},{:.17e},{:.17e},{noisy:.17e},{:.17e}\n",
            position(*t),
            velocity(*t),
            n * weight
        ));
    }
    std::fs::write(dir.path().join("loaded.csv"), text).unwrap();
    // Mass 1 kg at the default gravity: the law's forces are at N = 9.81 N.
    let stribeck_truth = sticking_truth(&STRIBECK);
    let loaded = identify(
        &spec(&problem("loaded.csv", "stribeck", "normal_force = \"N\"")),
        dir.path(),
    )
    .unwrap();
    assert_eq!(loaded.status, FitStatus::Converged, "{:?}", loaded.reason);
    within_three_sigma(&loaded, &stribeck_truth[..2]);
    assert!(
        loaded.reason.as_ref().unwrap().contains("μ_c = 0.10"),
        "{:?}",
        loaded.reason
    );
    let unloaded = identify(&spec(&problem("loaded.csv", "stribeck", "")), dir.path()).unwrap();
    assert_eq!(unloaded.status, FitStatus::PoorFit);
}

#[test]
fn bad_friction_records_are_refused_by_file_row_and_column() {
    let dir = common::tempdir().unwrap();
    write_record(dir.path(), "good.csv", &STICKING.force(&times()), 41);
    let good = std::fs::read_to_string(dir.path().join("good.csv")).unwrap();
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    lines[7] = "0.006,0,0,inf".into();
    std::fs::write(dir.path().join("inf.csv"), lines.join("\n")).unwrap();
    let mut loaded = String::from("t,x,v,F,N\n");
    for (i, line) in good.lines().skip(1).enumerate() {
        loaded.push_str(&format!("{line},{}\n", if i == 99 { -1.0 } else { 9.8 }));
    }
    std::fs::write(dir.path().join("loaded.csv"), loaded).unwrap();
    let cases: [(&str, &str, &[&str]); 6] = [
        ("inf.csv", "", &["inf.csv", "row 8", "column \"F\"", "a finite number"]),
        (
            "loaded.csv",
            "normal_force = \"N\"",
            &["loaded.csv", "row 101", "column \"N\"", "-1", "> 0"],
        ),
        (
            "good.csv",
            "position = \"x\"",
            &["measurement.velocity", "given with position"],
        ),
        (
            "good.csv",
            "velocity_window = 5",
            &["measurement.velocity_window", "the velocity is measured"],
        ),
        (
            "good.csv",
            "scale.position = 2.0",
            &["measurement.scale.position", "time, velocity, friction_force"],
        ),
        (
            "good.csv",
            "scale.velocity = 0.0",
            &["measurement.scale.velocity", "≠ 0"],
        ),
    ];
    for (file, extra, parts) in cases {
        let path = dir.path().join("problem.toml");
        std::fs::write(&path, problem(file, "stiction", extra)).unwrap();
        let out = Command::cargo_bin("stickslip")
            .unwrap()
            .arg("identify")
            .arg(&path)
            .assert()
            .code(2);
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        for part in parts {
            assert!(stderr.contains(part), "{file} {extra}: {part:?} not in {stderr}");
        }
    }
    let path = dir.path().join("problem.toml");
    std::fs::write(&path, problem("good.csv", "lugre", "velocity_window = 4")).unwrap();
    Command::cargo_bin("stickslip")
        .unwrap()
        .arg("identify")
        .arg(&path)
        .assert()
        .code(2)
        .stderr(contains("measurement.velocity_window = 4").and(contains("odd")));
    // A comparison asked of a time record is refused by name.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/identify-rig.toml");
    Command::cargo_bin("stickslip")
        .unwrap()
        .args(["identify", "--models", "stiction,lugre"])
        .arg(&path)
        .assert()
        .code(2)
        .stderr(contains("identify.models"));
}

#[test]
fn the_tribometer_record_is_explained_best_by_lugre_and_by_no_static_law() {
    let problems = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let text = std::fs::read_to_string(problems.join("identify-tribometer.toml")).unwrap();
    let spec = ProblemSpec::parse(&text, "identify-tribometer.toml", &[]).unwrap();
    let comparison = identify_models(&spec, &problems, &FrictionModel::ALL).unwrap();
    assert_eq!(
        comparison.recommended,
        Some(FrictionModel::Lugre),
        "{}",
        comparison.verdict
    );
    let r2 = |m: FrictionModel| {
        comparison
            .fits
            .iter()
            .find(|f| f.model == m)
            .and_then(|f| f.answer.quality)
            .map(|q| q.r_squared)
    };
    assert!(r2(FrictionModel::Lugre).unwrap() > 0.97);
    assert!(r2(FrictionModel::Stiction).unwrap() < 0.5);
    // The force reverses over a tenth of a millimetre at one sliding speed: no
    // static law explains it, and the LuGre fit leaves structure too.
    let lugre = comparison.recommended_fit().unwrap();
    assert_eq!(lugre.answer.status, FitStatus::PoorFit);
    assert!(lugre.structured);
}
