//! `identify` on synthetic records whose truth is known: recovery with and
//! without noise, from mid-cycle and non-uniform samples, standard errors that
//! cover the truth, not-identifiable fits, and the records a rig cannot give.

use crate::common;
use crate::common::records::{record_csv, Rig};
use stickslip::identify::{identify, FitStatus, Identification};
use stickslip::problem::spec::ProblemSpec;

/// The reference paper's sample design in forces: F_s = 1.4715 N, F_c = 0.981 N,
/// c = 0.141 · 2 √(k m) N·s/m.
pub const TRUE_DAMPING: f64 = 0.141 * 2.0 * std::f64::consts::SQRT_2;

pub fn truth(damping: f64, static_force: f64, kinetic_force: f64) -> String {
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = {damping:?}\ndrive_velocity = 0.1\n\n\
         [friction]\nmodel = \"stiction\"\nstatic_force = {static_force:?}\nkinetic_force = {kinetic_force:?}\n"
    )
}

/// Identify `start` (a problem's system and friction) from a record taken by `rig`,
/// with the given `[measurement]` columns and extra `[identify]` lines.
pub fn identify_from(rig: &Rig, start: &str, columns: &str, identify_lines: &str) -> Identification {
    identify_record_text(&record_csv(rig), start, columns, identify_lines)
}

/// Identify `start` from the record `csv`, with the given `[measurement]` columns
/// and extra `[identify]` lines.
pub fn identify_record_text(csv: &str, start: &str, columns: &str, identify_lines: &str) -> Identification {
    let dir = common::tempdir().unwrap();
    std::fs::write(dir.path().join("record.csv"), csv).unwrap();
    let text = format!(
        "{start}\n[measurement]\nfile = \"record.csv\"\ntime = \"t\"\n{columns}\n\n[identify]\n{identify_lines}\n"
    );
    let spec = ProblemSpec::parse(&text, "test", &[]).unwrap();
    identify(&spec, dir.path()).unwrap()
}

pub fn value(answer: &Identification, path: &str) -> f64 {
    answer.parameters.iter().find(|p| p.0 == path).unwrap().1
}

pub fn error(answer: &Identification, path: &str) -> f64 {
    answer.standard_errors.iter().find(|p| p.0 == path).unwrap().1
}

fn rig(problem: &str, noise: f64) -> Rig<'_> {
    Rig {
        problem,
        skip: 11.3,
        duration: 30.0,
        rate: 200.0,
        noise,
        seed: 7,
        jitter: false,
    }
}

const OFF: &str = "";

/// The sample design with every unknown 30 % off: F_s high, F_c low, c high.
fn thirty_percent_off() -> String {
    truth(TRUE_DAMPING * 1.3, 1.4715 * 1.3, 0.981 * 0.7)
}

/// The fitted forces within 1 %, the damping within 3 %, each within 3 standard
/// errors of the truth.
fn assert_recovered(answer: &Identification, truth: &[(&str, f64)]) {
    assert_eq!(answer.status, FitStatus::Converged, "{answer:?}");
    for &(path, want) in truth {
        let (got, sigma) = (value(answer, path), error(answer, path));
        let tolerance = if path.contains("damping") || path.contains("sigma2") {
            0.03
        } else {
            0.01
        };
        assert!((got / want - 1.0).abs() < tolerance, "{path}: {got} vs {want}");
        assert!((got - want).abs() < 3.0 * sigma, "{path}: {got} ± {sigma} vs {want}");
        assert!(sigma > 0.0 && sigma < 0.05 * want, "{path}: σ = {sigma}");
    }
}

const SAMPLE_TRUTH: [(&str, f64); 3] = [
    ("friction.static_force", 1.4715),
    ("friction.kinetic_force", 0.981),
    ("system.damping", TRUE_DAMPING),
];

#[test]
fn a_clean_record_from_mid_cycle_gives_back_the_truth_to_1e_6() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    let answer = identify_from(
        &rig(&truth_toml, 0.0),
        &thirty_percent_off(),
        "spring_force = \"F\"",
        OFF,
    );
    assert_eq!(answer.status, FitStatus::Converged, "{answer:?}");
    for (path, want) in SAMPLE_TRUTH {
        let got = value(&answer, path);
        assert!((got / want - 1.0).abs() < 1e-6, "{path}: {got} vs {want}");
    }
    // The fitted model reproduces the record: its residual is rounding.
    assert!(answer.rms_residual[0].rms < 1e-7, "{:?}", answer.rms_residual);
    let period = answer.metrics.as_ref().unwrap().period.unwrap();
    assert!((period - 6.387456).abs() < 1e-5, "{period}");
}

#[test]
fn one_percent_noise_on_every_signal_recovers_forces_to_1_percent_and_damping_to_3() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    for seed in [1, 2] {
        let rig = Rig {
            seed,
            ..rig(&truth_toml, 0.01)
        };
        let all = "spring_force = \"F\"\nposition = \"x\"\ndrive_position = \"y\"";
        let answer = identify_from(&rig, &thirty_percent_off(), all, OFF);
        assert_recovered(&answer, &SAMPLE_TRUTH);
        // Each signal's residual is its noise: 1 % of its swing.
        let force = answer.rms_residual.iter().find(|r| r.signal == "spring_force").unwrap();
        let clean = record_csv(&Rig {
            noise: 0.0,
            ..rig.clone()
        });
        let f: Vec<f64> = clean
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
            .collect();
        let swing =
            f.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - f.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            (force.rms / (0.01 * swing) - 1.0).abs() < 0.1,
            "{force:?} against 1 % of {swing}"
        );
        let offset = answer.time_offset.unwrap();
        assert!((0.0..6.4).contains(&offset), "{offset}");
    }
}

#[test]
fn the_force_alone_and_the_positions_alone_each_suffice() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    for columns in ["spring_force = \"F\"", "position = \"x\"\ndrive_position = \"y\""] {
        let answer = identify_from(&rig(&truth_toml, 0.01), &thirty_percent_off(), columns, OFF);
        assert_recovered(&answer, &SAMPLE_TRUTH);
    }
}

#[test]
fn non_uniform_sample_times_from_mid_cycle_pass() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    let jittered = Rig {
        jitter: true,
        skip: 17.9,
        ..rig(&truth_toml, 0.0)
    };
    let answer = identify_from(&jittered, &thirty_percent_off(), "spring_force = \"F\"", OFF);
    for (path, want) in SAMPLE_TRUTH {
        assert!((value(&answer, path) / want - 1.0).abs() < 1e-6, "{path}");
    }
    let noisy = Rig {
        noise: 0.01,
        ..jittered
    };
    assert_recovered(
        &identify_from(&noisy, &thirty_percent_off(), "spring_force = \"F\"", OFF),
        &SAMPLE_TRUTH,
    );
}

#[test]
fn the_position_alone_from_rest_shares_the_models_time() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    let from_rest = Rig {
        skip: 0.0,
        ..rig(&truth_toml, 0.0)
    };
    let answer = identify_from(&from_rest, &thirty_percent_off(), "position = \"x\"", OFF);
    assert_eq!(answer.time_offset, None);
    for (path, want) in SAMPLE_TRUTH {
        assert!(
            (value(&answer, path) / want - 1.0).abs() < 1e-6,
            "{path}: {}",
            value(&answer, path)
        );
    }
    // The position alone, with noise of 1 % of the stretch's swing on the whole 3 m it
    // travels, tells the damping least: within 5 % here, and within 3 standard errors.
    let noisy = Rig {
        noise: 0.01,
        ..from_rest
    };
    let answer = identify_from(&noisy, &thirty_percent_off(), "position = \"x\"", OFF);
    assert_recovered(&answer, &SAMPLE_TRUTH[..2]);
    let damping = value(&answer, "system.damping");
    assert!((damping / TRUE_DAMPING - 1.0).abs() < 0.05, "{damping}");
    assert!((damping - TRUE_DAMPING).abs() < 3.0 * error(&answer, "system.damping"));
}

/// A Stribeck design whose steady sliding is unstable (the shipped stribeck-unstable.toml).
fn stribeck(damping: f64, static_force: f64, kinetic_force: f64) -> String {
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = {damping:?}\ndrive_velocity = 0.1\n\n\
         [friction]\nmodel = \"stribeck\"\nstatic_force = {static_force:?}\nkinetic_force = {kinetic_force:?}\n\
         stribeck_velocity = 0.1\nstribeck_exponent = 2.0\n"
    )
}

#[test]
fn a_stribeck_record_gives_back_its_forces_and_damping() {
    let truth_toml = stribeck(0.4, 1.5, 1.0);
    let start = stribeck(0.52, 1.95, 0.7);
    let want = [
        ("friction.static_force", 1.5),
        ("friction.kinetic_force", 1.0),
        ("system.damping", 0.4),
    ];
    let clean = identify_from(&rig(&truth_toml, 0.0), &start, "spring_force = \"F\"", OFF);
    assert_eq!(clean.status, FitStatus::Converged, "{clean:?}");
    for (path, v) in want {
        assert!(
            (value(&clean, path) / v - 1.0).abs() < 1e-6,
            "{path}: {}",
            value(&clean, path)
        );
    }
    let noisy = identify_from(&rig(&truth_toml, 0.01), &start, "spring_force = \"F\"", OFF);
    assert_recovered(&noisy, &want);
}

#[test]
fn a_lugre_fit_is_verified_against_the_records_own_noise() {
    // The bristles (σ0 = 1e5 N/m, σ1) act on a scale of microns and milliseconds that a
    // 200 Hz record of millimetres does not resolve: they are held, F_s, F_c and σ2 fitted.
    let lugre = |sigma2: f64, fs: f64, fc: f64| {
        format!(
            "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.0\ndrive_velocity = 0.1\ndamper = \"ground\"\n\n\
             [friction]\nmodel = \"lugre\"\nstatic_force = {fs:?}\nkinetic_force = {fc:?}\nsigma0 = 1.0e5\n\
             sigma1 = 316.22776601683796\nsigma2 = {sigma2:?}\nstribeck_velocity = 0.001\n"
        )
    };
    let truth_toml = lugre(0.4, 1.5, 1.0);
    let want = [
        ("friction.static_force", 1.5),
        ("friction.kinetic_force", 1.0),
        ("friction.sigma2", 0.4),
    ];
    let fit = "fit = [\"friction.static_force\", \"friction.kinetic_force\", \"friction.sigma2\"]";
    // Started at the truth, the noisy record's fit stays within 1 % (forces) and 3 % (σ2).
    // (Its standard errors, about 1e-5 relative, are below what the numerical engine
    // reproduces between two runs of different lengths, so they are not a bound here.)
    let near = identify_from(&rig(&truth_toml, 0.01), &truth_toml, "spring_force = \"F\"", fit);
    assert_eq!(near.status, FitStatus::Converged, "{near:?}");
    for (path, v) in want {
        let tolerance = if path.ends_with("sigma2") { 0.03 } else { 0.01 };
        assert!(
            (value(&near, path) / v - 1.0).abs() < tolerance,
            "{path}: {}",
            value(&near, path)
        );
    }
    // From 30 % off the LuGre fit finds a minimum of F_c and σ2 traded against each other
    // whose residual is far above the record's noise: that is refused, never printed as
    // converged with wrong values.
    let far = identify_from(
        &rig(&truth_toml, 0.01),
        &lugre(0.52, 1.95, 0.7),
        "spring_force = \"F\"",
        fit,
    );
    match far.status {
        FitStatus::Converged => assert_recovered(&far, &want),
        status => {
            assert_eq!(status, FitStatus::PoorFit);
            assert!(
                far.reason.as_ref().unwrap().contains("times the record's own noise"),
                "{far:?}"
            );
            assert!(far.standard_errors.is_empty());
        }
    }
}

#[test]
fn the_identified_models_least_damping_is_within_2_percent_of_the_truths() {
    use stickslip::query::advisor::Advisor;
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    let answer = identify_from(
        &rig(&truth_toml, 0.01),
        &thirty_percent_off(),
        "spring_force = \"F\"",
        OFF,
    );
    let least = |spec: &ProblemSpec| Advisor::from_spec(spec).unwrap().min_damping().unwrap().damping_ratio;
    let truth_spec = ProblemSpec::parse(&truth_toml, "truth", &[]).unwrap();
    let (identified, true_least) = (least(&answer.identified), least(&truth_spec));
    assert!((true_least - 0.24720375).abs() < 1e-7, "{true_least}");
    assert!(
        (identified / true_least - 1.0).abs() < 0.02,
        "{identified} vs {true_least}"
    );
}

#[test]
fn mu_and_gravity_together_and_a_record_shorter_than_a_cycle_are_not_identifiable() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    let start = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.3\ndrive_velocity = 0.1\n\n\
                 [friction]\nmu = 0.12\nstatic_force = 1.3\n";
    let both = "fit = [\"friction.static_force\", \"friction.mu\", \"system.gravity\", \"system.damping\"]";
    let answer = identify_from(&rig(&truth_toml, 0.01), start, "spring_force = \"F\"", both);
    assert_eq!(answer.status, FitStatus::NotIdentifiable);
    let reason = answer.reason.unwrap();
    assert!(reason.contains("friction.mu and system.gravity"), "{reason}");
    assert!(answer.standard_errors.is_empty() && answer.metrics.is_none());
    // Either one alone is determined.
    let one = "fit = [\"friction.static_force\", \"friction.mu\", \"system.damping\"]";
    let answer = identify_from(&rig(&truth_toml, 0.01), start, "spring_force = \"F\"", one);
    assert_eq!(answer.status, FitStatus::Converged);
    assert!((value(&answer, "friction.mu") * 9.81 / 0.981 - 1.0).abs() < 0.01);
    // 8 s of a 6.39 s cycle hold a single break-away.
    let short = identify_from(
        &rig(&truth_toml, 0.01),
        start,
        "spring_force = \"F\"",
        "window = { from = 0, to = 8 }",
    );
    assert_eq!(short.status, FitStatus::NotIdentifiable);
    assert!(short.reason.unwrap().contains("1 break-away"));
}

/// The record shipped with problems/identify-rig.toml: the sample design with
/// 1 % noise, 200 Hz, 30 s, starting 11.3 s into the run.
pub fn rig_run() -> String {
    record_csv(&Rig {
        problem: &truth(TRUE_DAMPING, 1.4715, 0.981),
        skip: 11.3,
        duration: 30.0,
        rate: 200.0,
        noise: 0.01,
        seed: 3,
        jitter: false,
    })
}

#[test]
fn the_shipped_rig_record_is_reproducible() {
    let stribeck_run = record_csv(&Rig {
        seed: 4,
        ..rig(&stribeck(0.4, 1.5, 1.0), 0.01)
    });
    for (name, made) in [("data/rig-run.csv", rig_run()), ("data/stribeck-run.csv", stribeck_run)] {
        assert_shipped(name, &made);
    }
}

/// The shipped file `problems/{name}` is `made` by its generator (rewritten with `UPDATE_GOLDEN=1`).
pub fn assert_shipped(name: &str, made: &str) {
    let path = common::problem(name);
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, made).unwrap();
    }
    let shipped = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        shipped == made,
        "problems/{name} differs from its generator (UPDATE_GOLDEN=1 rewrites it)"
    );
}

// The command: its outputs and what it refuses.

use crate::common::{contains, stickslip};

#[test]
fn identify_writes_a_problem_that_min_damping_and_simulate_take_as_it_is() {
    let out = common::tempdir().unwrap();
    let rig = common::problem("identify-rig.toml");
    let output = stickslip()
        .args(["identify", "--format", "json", "--out"])
        .arg(out.path())
        .arg(&rig)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let answer: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(answer["status"], "converged");
    assert_eq!(common::names(out.path()), ["fit.csv", "fit.svg", "identified.toml"]);
    // The identified problem re-simulated is the design whose metrics were printed.
    let identified = out.path().join("identified.toml");
    let text = std::fs::read_to_string(&identified).unwrap();
    assert!(
        !text.contains("[measurement]") && !text.contains("[identify]"),
        "{text}"
    );
    let simulated = stickslip()
        .args(["simulate", "--format", "json"])
        .arg(&identified)
        .output()
        .unwrap();
    let metrics: serde_json::Value = serde_json::from_slice(&simulated.stdout).unwrap();
    assert_eq!(metrics, answer["metrics"]);
    for (path, value) in answer["parameters"].as_object().unwrap() {
        let (section, key) = path.split_once('.').unwrap();
        let table: toml::Table = toml::from_str(&text).unwrap();
        assert_eq!(table[section][key].as_float(), value.as_f64(), "{path}");
    }
    // fit.csv holds the record beside the fit; its residual column is measured − fitted.
    let csv = std::fs::read_to_string(out.path().join("fit.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(header, "t,spring_force_measured,spring_force_fitted,spring_force_residual,position_measured,position_fitted,position_residual,drive_position_measured,drive_position_fitted,drive_position_residual");
    assert_eq!(csv.lines().count(), 6001);
    let rms = {
        let r: Vec<f64> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
            .collect();
        (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
    };
    assert!((rms / answer["rms_residual"]["spring_force"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    let svg = std::fs::read_to_string(out.path().join("fit.svg")).unwrap();
    for label in [
        "spring force [N]",
        "residual [N]",
        "position [m]",
        "record time t [s]",
        "measured",
        "fitted",
    ] {
        assert!(svg.contains(label), "{label} missing from fit.svg");
    }
    // The least damping of the identified model, in the same call and from the written file.
    let both = stickslip()
        .args(["identify", "--then", "min-damping", "--format", "json"])
        .arg(&rig)
        .output()
        .unwrap();
    assert!(both.status.success());
    let both: serde_json::Value = serde_json::from_slice(&both.stdout).unwrap();
    assert_eq!(both["identify"], answer);
    let alone = stickslip()
        .args(["min-damping", "--format", "json"])
        .arg(&identified)
        .output()
        .unwrap();
    let alone: serde_json::Value = serde_json::from_slice(&alone.stdout).unwrap();
    assert_eq!(both["min_damping"], alone);
    let least = alone["damping_ratio"].as_f64().unwrap();
    assert!((least / 0.24720375 - 1.0).abs() < 0.02, "{least}");
    stickslip()
        .args(["identify", "--then", "design"])
        .arg(&rig)
        .assert()
        .code(2)
        .stderr(contains("design.vary"));
}

/// Run identify on a problem whose record is `csv`, with `[measurement]` lines `columns`.
fn identify_csv(csv: &str, columns: &str) -> (i32, String) {
    let dir = common::tempdir().unwrap();
    std::fs::write(dir.path().join("rec.csv"), csv).unwrap();
    let problem = dir.path().join("p.toml");
    std::fs::write(
        &problem,
        format!(
            "{}\n[measurement]\nfile = \"rec.csv\"\n{columns}\n",
            thirty_percent_off()
        ),
    )
    .unwrap();
    let out = stickslip().arg("identify").arg(&problem).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8(out.stderr).unwrap())
}

#[test]
fn bad_records_are_refused_naming_the_file_the_row_and_the_column() {
    let good = rig_run();
    let lines: Vec<&str> = good.lines().collect();
    let with_line = |i: usize, replacement: &str| {
        let mut l = lines.clone();
        l[i] = replacement;
        l.join("\n")
    };
    let columns = "time = \"t\"\nspring_force = \"F\"";
    let cases: Vec<(String, &str, &str)> = vec![
        (
            good.clone(),
            "time = \"t\"\nspring_force = \"force\"",
            "measurement.spring_force = \"force\": must be a column of",
        ),
        (
            good.clone(),
            "time = \"t\"\nspring_force = \"force\"",
            "(its columns: t, x, F, y)",
        ),
        (
            with_line(5, "0.02,1.0,abc,2.0"),
            columns,
            "row 6, column \"F\" = `abc`: must be a finite number",
        ),
        (
            with_line(5, "0.02,1.0,NaN,2.0"),
            columns,
            "row 6, column \"F\" = `NaN`: must be a finite number",
        ),
        (with_line(5, "0.02,1.0,inf,2.0"), columns, "column \"F\" = `inf`"),
        (
            with_line(7, "0.001,1.0,1.0,2.0"),
            columns,
            "row 8, column \"t\" = `0.001`: must be a time later than the row before",
        ),
        (
            with_line(7, "0.03,1.0"),
            columns,
            "row 8 has 2 cells but the header has 4 columns",
        ),
        (
            lines[..15].join("\n"),
            columns,
            "14 data rows: must have at least 20 samples",
        ),
        (String::new(), columns, "no header row"),
        (good.clone(), "spring_force = \"F\"", "measurement.time = missing"),
        (
            good.clone(),
            "time = \"t\"\ndrive_position = \"y\"",
            "measurement.position = missing",
        ),
        (
            good.clone(),
            "time = \"t\"\nspring_force = \"F\"\nperiod = 6.4",
            "measurement.period = given: must be absent",
        ),
    ];
    for (csv, columns, message) in cases {
        let (code, stderr) = identify_csv(&csv, columns);
        assert_eq!(code, 2, "{message}: {stderr}");
        assert!(stderr.contains(message), "wanted `{message}` in: {stderr}");
        if message.contains("row") || message.contains("samples") {
            assert!(stderr.contains("rec.csv"), "the file is named: {stderr}");
        }
    }
    // Steady sliding as measured: nothing to identify from, and said so.
    let flat: String = std::iter::once("t,F".to_string())
        .chain((0..400).map(|i| {
            format!(
                "{},{}",
                i as f64 * 0.005,
                0.981 + 1e-3 * ((i * i * 7919 + 13 * i) % 1009) as f64 / 1009.0
            )
        }))
        .collect::<Vec<_>>()
        .join("\n");
    let (code, stderr) = identify_csv(&flat, columns);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("no stick-slip in the record") && stderr.contains("already free of stick-slip as measured"),
        "{stderr}"
    );
    // A missing file is named.
    let dir = common::tempdir().unwrap();
    let problem = dir.path().join("p.toml");
    let text = format!(
        "{}\n[measurement]\nfile = \"nosuch.csv\"\n{columns}\n",
        thirty_percent_off()
    );
    std::fs::write(&problem, text).unwrap();
    stickslip()
        .arg("identify")
        .arg(&problem)
        .assert()
        .code(2)
        .stderr(contains("nosuch.csv"));
}

/// With `position` alone the offset of the position hides the friction level in a
/// record from mid-run: the fit's assumption (from rest, the spring relaxed) is
/// checked on the record, and a record that does not show it is not identifiable,
/// naming what would identify it. The shipped mid-run record once gave
/// F_s = 0.488, F_c = 3.6e-12 (truth 1.4715, 0.981) as `converged`.
#[test]
fn a_position_record_from_mid_run_is_not_identifiable_naming_what_is_missing() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    for skip in [11.3, 13.9, 17.2] {
        let mid_run = Rig {
            skip,
            ..rig(&truth_toml, 0.01)
        };
        let answer = identify_from(&mid_run, &thirty_percent_off(), "position = \"x\"", OFF);
        assert_eq!(answer.status, FitStatus::NotIdentifiable, "skip {skip}: {answer:?}");
        let reason = answer.reason.as_deref().unwrap();
        assert!(
            reason.contains("starting from rest with the spring relaxed"),
            "{reason}"
        );
        assert!(reason.contains("measurement.spring_force") && reason.contains("measurement.drive_position"));
        assert!(answer.standard_errors.is_empty() && answer.metrics.is_none());
    }
    let text = std::fs::read_to_string(common::problem("identify-rig.toml"))
        .unwrap()
        .replace("spring_force = \"F\"\n", "")
        .replace("drive_position = \"y\"\n", "");
    let spec = ProblemSpec::parse(&text, "identify-rig.toml", &[]).unwrap();
    let answer = identify(&spec, common::problem("identify-rig.toml").parent().unwrap()).unwrap();
    assert_eq!(answer.status, FitStatus::NotIdentifiable, "{answer:?}");
}

#[test]
fn the_identified_problem_writes_only_what_is_set_and_takes_appended_tables() {
    let out = common::tempdir().unwrap();
    // A summary to fit, and a [design] section without [[design.vary]].
    let summary = std::fs::read_to_string(common::problem("identify-summary.toml")).unwrap();
    let problem = out.path().join("summary.toml");
    std::fs::write(&problem, format!("{summary}\n[design]\nmargin = 0.0\n")).unwrap();
    let dir = out.path().join("fitted");
    stickslip()
        .args(["-q", "identify", "--out"])
        .arg(&dir)
        .arg(&problem)
        .assert()
        .success();
    let identified = dir.join("identified.toml");
    let text = std::fs::read_to_string(&identified).unwrap();
    for empty in ["vary = []", "[simulation]"] {
        assert!(!text.contains(empty), "{empty} in\n{text}");
    }
    // A user adds what the fit did not set: the tables parse where they are appended.
    let appended = format!(
        "{text}\n[simulation]\nduration = 50.0\n\n[[design.vary]]\nparam = \"system.damping\"\nmin = 0.01\nmax = 10.0\n"
    );
    std::fs::write(&identified, appended).unwrap();
    stickslip().arg("check").arg(&identified).assert().success();
}

/// A cell far outside its column's own magnitude (a `1e300` among forces of 1 N once
/// started the fit at F_c = 1e299) and a column that holds one value throughout (a
/// constant position once ended in exit 1, "numerical failure") are bad records:
/// exit 2, naming the file, the row and the column.
#[test]
fn a_cell_far_outside_its_column_and_a_constant_column_are_refused() {
    let good = rig_run();
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[101].split(',').map(str::to_string).collect();
    cells[2] = "1e300".into();
    lines[101] = cells.join(",");
    let (code, stderr) = identify_csv(&lines.join("\n"), "time = \"t\"\nspring_force = \"F\"");
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("rec.csv: row 102, column \"F\" = `1e300`: must be within the column's own range"),
        "{stderr}"
    );
    let constant: String = good
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut c: Vec<&str> = l.split(',').collect();
            if i > 0 {
                c[1] = "0.5";
            }
            c.join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let (code, stderr) = identify_csv(&constant, "time = \"t\"\nposition = \"x\"");
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("rec.csv: column \"x\" holds 0.5 in every one of its"),
        "{stderr}"
    );
    // Values spread over decades are a column's own range, not outliers.
    let decades: String = std::iter::once("v,F".to_string())
        .chain((0..40).map(|i| {
            let v = 1e-6 * 10f64.powf(i as f64 * 7.0 / 39.0);
            format!("{v:?},{:?}", 1.0 + 0.5 * v)
        }))
        .collect::<Vec<_>>()
        .join("\n");
    let (code, stderr) = identify_csv(&decades, "velocity = \"v\"\nfriction_force = \"F\"");
    assert!(!stderr.contains("own range"), "{code}: {stderr}");
}

/// Records are CSV as RFC 4180 has it: a quoted header cell may hold a comma, and a
/// header naming a column twice is ambiguous and refused.
#[test]
fn quoted_cells_are_read_as_csv_and_a_column_named_twice_is_refused() {
    let good = rig_run();
    let body: Vec<&str> = good.lines().skip(1).collect();
    let quoted = format!("\"t\",\"x, m\",\"F\",\"y\"\n{}", body.join("\n"));
    let (code, stderr) = identify_csv(&quoted, "time = \"t\"\nposition = \"x, m\"\ndrive_position = \"y\"");
    assert_eq!(code, 0, "{stderr}");
    let twice = format!("t,x,F,x\n{}", body.join("\n"));
    let (code, stderr) = identify_csv(&twice, "time = \"t\"\nspring_force = \"F\"");
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("rec.csv: the header names \"x\" twice (columns 2 and 4)"),
        "{stderr}"
    );
}

/// `cycles_used` is a count of whole cycles of the fitted model: a record whose
/// times are in the wrong unit (scaled by 1e-300) holds none, never "6.2e-300".
#[test]
fn cycles_used_counts_whole_cycles_of_the_fitted_model() {
    let truth_toml = truth(TRUE_DAMPING, 1.4715, 0.981);
    let answer = identify_from(
        &rig(&truth_toml, 0.01),
        &thirty_percent_off(),
        "spring_force = \"F\"",
        OFF,
    );
    let period = answer.metrics.as_ref().unwrap().period.unwrap();
    assert_eq!(
        answer.cycles_used,
        Some((30.0f64 / period).floor() as u64),
        "{answer:?}"
    );
    let scaled: String = rig_run()
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return l.to_string();
            }
            let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
            c[0] = format!("{:?}", c[0].parse::<f64>().unwrap() * 1e-300);
            c.join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = common::tempdir().unwrap();
    std::fs::write(dir.path().join("rec.csv"), scaled).unwrap();
    let text = format!(
        "{}\n[measurement]\nfile = \"rec.csv\"\ntime = \"t\"\nspring_force = \"F\"\n",
        thirty_percent_off()
    );
    let spec = ProblemSpec::parse(&text, "test", &[]).unwrap();
    let answer = identify(&spec, dir.path()).unwrap();
    assert_ne!(answer.status, FitStatus::Converged, "{answer:?}");
    assert!(answer.cycles_used.is_some_and(|c| c <= 4), "{answer:?}");
}
