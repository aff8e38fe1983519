//! `identify` from a summary of the cycle and from a friction curve, at the
//! library level: round trips from known designs, noise within the standard
//! errors, inconsistent and bad measurements refused, a published friction map.

use std::path::Path;

use rand::{Rng, SeedableRng};

use crate::common;
use crate::common::brute_force;
use stickslip::identify::{identify, FitStatus, Identification};
use stickslip::{Error, ProblemSpec};

fn spec(text: &str) -> ProblemSpec {
    ProblemSpec::parse(text, "test.toml", &[]).expect("a valid problem")
}

fn run(text: &str, base: &Path) -> Result<Identification, Error> {
    identify(&spec(text), base)
}

fn value(id: &Identification, path: &str) -> f64 {
    id.parameters
        .iter()
        .find(|(p, _)| p == path)
        .unwrap_or_else(|| panic!("{path} not fitted: {:?}", id.parameters))
        .1
}

fn error_of(id: &Identification, path: &str) -> f64 {
    id.standard_errors
        .iter()
        .find(|(p, _)| p == path)
        .unwrap_or_else(|| panic!("no standard error of {path}: {:?}", id.standard_errors))
        .1
}

fn residual(id: &Identification, signal: &str) -> f64 {
    id.rms_residual
        .iter()
        .find(|r| r.signal == signal)
        .unwrap_or_else(|| panic!("no residual of {signal}"))
        .rms
}

fn input_error(result: Result<Identification, Error>) -> String {
    match result {
        Ok(id) => panic!("accepted: {:?} {:?}", id.status, id.parameters),
        Err(e) => {
            assert!(e.is_input_error(), "not bad input (exit 2): {e}");
            e.to_string()
        }
    }
}

// ---------------------------------------------------------------- summary

const SYSTEM: &str = "
[system]
mass = 1.0
stiffness = 2.0
drive_velocity = 0.1
damper = \"drive\"
";

/// The steady cycle (period, sticking time) of a stiction design, from the
/// exact engine's metrics of the problem.
fn cycle_of(static_force: f64, damping: f64, damper: &str) -> (f64, f64) {
    let text = format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndrive_velocity = 0.1\ndamper = \"{damper}\"\ndamping = {damping}\n\
         [friction]\nkinetic_force = 0.981\nstatic_force = {static_force}\n"
    );
    let metrics = spec(&text).validate().unwrap().metrics().unwrap();
    let of = |x: Option<f64>| x.unwrap_or_else(|| panic!("no cycle at F_s {static_force}, c {damping}"));
    (of(metrics.period), of(metrics.sticking_time))
}

fn summary_problem(period: f64, sticking: f64, start_fs: f64, start_c: f64, extra: &str) -> String {
    format!(
        "{SYSTEM}damping = {start_c}\n[friction]\nkinetic_force = 0.981\nstatic_force = {start_fs}\n\
         [measurement]\nperiod = {period:?}\nsticking_time = {sticking:?}\n{extra}"
    )
}

#[test]
fn summary_round_trip_recovers_the_static_force_and_the_damping() {
    for (fs, c, damper) in [
        (1.4715, 0.3988, "drive"),
        (1.4715, 0.0, "drive"),
        (1.1, 0.05, "ground"),
        (3.0, 1.2, "drive"),
        (1.05, 0.02, "drive"),
    ] {
        let (period, sticking) = cycle_of(fs, c, damper);
        let text = summary_problem(period, sticking, fs * 1.3, 0.3, "").replace("\"drive\"", &format!("\"{damper}\""));
        let id = run(&text, Path::new(".")).unwrap();
        assert_eq!(id.kind, "summary");
        assert_eq!(id.status, FitStatus::Converged, "F_s {fs}, c {c}: {:?}", id.reason);
        let (got_fs, got_c) = (value(&id, "friction.static_force"), value(&id, "system.damping"));
        assert!((got_fs - fs).abs() <= 1e-9 * fs, "F_s {got_fs} vs {fs}");
        assert!((got_c - c).abs() <= 1e-9 * c.max(1.0), "c {got_c} vs {c}");
        // The printed check: the identified design, simulated again, has the measured cycle.
        assert!(residual(&id, "period") < 1e-9 * period);
        assert!(residual(&id, "sticking_time") < 1e-9 * period);
        assert!(id.standard_errors.is_empty() && id.correlation.is_empty());
        let metrics = id.metrics.expect("metrics of the identified design");
        assert!(metrics.stick_slip);
    }
}

#[test]
fn summary_identified_design_has_the_measured_cycle_in_a_brute_force_simulation() {
    // An independent route: fixed-step RK4 that knows nothing of the closed form.
    let (period, sticking) = (6.387456, 3.562297);
    let id = run(&summary_problem(period, sticking, 1.2, 0.2, ""), Path::new(".")).unwrap();
    let design = *id.identified.validate().unwrap().design();
    let brute = brute_force::simulate(&design, 1e-4, 40.0);
    let (slip, stick) = brute.last_cycle().expect("a stick-slip cycle");
    assert!((slip + stick - period).abs() < 1e-3, "period {}", slip + stick);
    assert!((stick - sticking).abs() < 1e-3, "sticking {stick}");
    // The reference paper's sample design: F_s = 1.4715 N, c = 0.141 · 2√2 N·s/m.
    assert!((value(&id, "friction.static_force") - 1.4715).abs() < 1e-5);
    assert!((value(&id, "system.damping") - 0.141 * 2.0 * 2f64.sqrt()).abs() < 1e-5);
}

#[test]
fn summary_checks_a_peak_velocity_against_the_identified_design() {
    let (fs, c) = (1.4715, 0.3988);
    let (period, sticking) = cycle_of(fs, c, "drive");
    let base = format!("{SYSTEM}damping = {c}\n[friction]\nkinetic_force = 0.981\nstatic_force = {fs}\n");
    let peak = spec(&base)
        .validate()
        .unwrap()
        .metrics()
        .unwrap()
        .peak_velocity
        .unwrap();
    let consistent = run(
        &summary_problem(period, sticking, 1.2, 0.2, &format!("peak_velocity = {peak:?}\n")),
        Path::new("."),
    )
    .unwrap();
    assert!(residual(&consistent, "peak_velocity") < 1e-9 * peak);
    assert!(consistent.reason.is_none(), "{:?}", consistent.reason);
    let off = run(
        &summary_problem(
            period,
            sticking,
            1.2,
            0.2,
            &format!("peak_velocity = {:?}\n", peak * 1.5),
        ),
        Path::new("."),
    )
    .unwrap();
    assert!((residual(&off, "peak_velocity") - 0.5 * peak).abs() < 1e-9);
    assert!(
        off.reason.as_deref().unwrap_or_default().contains("peak_velocity"),
        "{:?}",
        off.reason
    );
}

#[test]
fn summary_refuses_inconsistent_numbers_and_says_what_is_achievable() {
    let message = input_error(run(&summary_problem(3.0, 3.5, 1.2, 0.2, ""), Path::new(".")));
    assert!(
        message.starts_with("measurement.sticking_time = 3.5: must be a time < measurement.period = 3 s"),
        "{message}"
    );
    let message = input_error(run(&summary_problem(3.0, 3.0, 1.2, 0.2, ""), Path::new(".")));
    assert!(message.starts_with("measurement.sticking_time = 3:"), "{message}");
    // Natural period 2π/√2 = 4.44 s: every slip lasts more than half of it, so a
    // 0.5 s cycle is no stiction design's.
    let message = input_error(run(&summary_problem(0.5, 0.1, 1.2, 0.2, ""), Path::new(".")));
    assert!(
        message.starts_with("measurement.period = 0.5: must be a period that"),
        "{message}"
    );
    assert!(message.contains("between"), "{message}");
    // A sticking time of 0.1 % of a 60 s cycle: a tiny drop, so a period near the natural one.
    let message = input_error(run(&summary_problem(60.0, 0.06, 1.2, 0.2, ""), Path::new(".")));
    assert!(message.starts_with("measurement.period = 60:"), "{message}");
}

#[test]
fn summary_needs_the_stiction_model_and_exactly_two_unknowns() {
    let stribeck = summary_problem(6.39, 3.56, 1.2, 0.2, "").replace(
        "[friction]\n",
        "[friction]\nmodel = \"stribeck\"\nstribeck_velocity = 0.1\n",
    );
    let message = input_error(run(&stribeck, Path::new(".")));
    assert!(
        message.starts_with("friction.model = stribeck: must be \"stiction\""),
        "{message}"
    );
    let three = summary_problem(6.39, 3.56, 1.2, 0.2, "")
        + "[identify]\nfit = [\"friction.static_force\", \"system.damping\", \"friction.kinetic_force\"]\n";
    let message = input_error(run(&three, Path::new(".")));
    assert!(
        message.starts_with(
            "identify.fit = [friction.static_force, system.damping, friction.kinetic_force]: must be exactly two"
        ),
        "{message}"
    );
}

#[test]
fn summary_solves_two_other_unknowns_named_in_identify_fit() {
    // Stiffness and damping from the cycle, with F_s and F_c known.
    let (fs, c) = (1.4715, 0.3988);
    let (period, sticking) = cycle_of(fs, c, "drive");
    let text = summary_problem(period, sticking, fs, 0.3, "").replace("stiffness = 2.0", "stiffness = 2.5")
        + "[identify]\nfit = [\"system.stiffness\", \"system.damping\"]\n";
    let id = run(&text, Path::new(".")).unwrap();
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    assert!(
        (value(&id, "system.stiffness") - 2.0).abs() < 1e-8,
        "{:?}",
        id.parameters
    );
    assert!((value(&id, "system.damping") - c).abs() < 1e-8, "{:?}", id.parameters);
}

#[test]
fn summary_of_the_kinetic_and_static_forces_is_not_identifiable() {
    // Only F_s − F_c enters the cycle: the two forces are not determined separately.
    let (period, sticking) = cycle_of(1.4715, 0.3988, "drive");
    let text = summary_problem(period, sticking, 1.4715, 0.3988, "")
        + "[identify]\nfit = [\"friction.static_force\", \"friction.kinetic_force\"]\n";
    match run(&text, Path::new(".")) {
        Ok(id) => {
            assert_eq!(id.status, FitStatus::NotIdentifiable, "{:?}", id.parameters);
            assert!(id.metrics.is_none());
        }
        Err(e) => {
            assert!(e.is_input_error(), "{e}");
        }
    }
}

#[test]
fn shipped_summary_problem_gives_the_sample_design() {
    let path = common::problem("identify-summary.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let id = run(&text, path.parent().unwrap()).unwrap();
    assert_eq!(id.status, FitStatus::Converged);
    assert!((value(&id, "friction.static_force") - 1.4715).abs() < 1e-4);
    assert!((value(&id, "system.damping") - 0.3988).abs() < 1e-3);
}

// ---------------------------------------------------------------- curves

/// A standard normal sample (Box–Muller) from a seeded generator.
fn gaussian(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.gen_range(0.0..1.0f64).max(1e-300), rng.gen_range(0.0..1.0f64));
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The Stribeck curve, written out here as the reference.
fn stribeck(v: f64, fc: f64, fs: f64, vs: f64, delta: f64, sv: f64) -> f64 {
    v.signum() * (fc + (fs - fc) * (-(v.abs() / vs).powf(delta)).exp() + sv * v.abs())
}

/// `count` log-spaced speeds from `lo` to `hi`, each with both signs when `both`.
fn speeds(lo: f64, hi: f64, count: usize, both: bool) -> Vec<f64> {
    let mut v: Vec<f64> = (0..count)
        .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (count - 1) as f64).exp())
        .collect();
    if both {
        let negative: Vec<f64> = v.iter().map(|x| -x).collect();
        v.extend(negative);
    }
    v
}

fn write_curve(dir: &Path, name: &str, rows: &[(f64, f64)], breakaway: Option<&[f64]>) {
    let mut text = String::from(if breakaway.is_some() { "v,F,Fb\n" } else { "v,F\n" });
    for (i, (v, f)) in rows.iter().enumerate() {
        match breakaway {
            Some(b) => {
                text += &format!(
                    "{v:?},{f:?},{}\n",
                    b.get(i).map(|x| format!("{x:?}")).unwrap_or_default()
                )
            }
            None => text += &format!("{v:?},{f:?}\n"),
        }
    }
    std::fs::write(dir.join(name), text).unwrap();
}

const STRIBECK_TRUTH: (f64, f64, f64, f64, f64) = (1.0, 1.5, 0.1, 2.0, 0.5);

fn stribeck_problem(start: (f64, f64, f64, f64, f64), file: &str, extra: &str) -> String {
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.4\ndrive_velocity = 0.1\n\
         [friction]\nmodel = \"stribeck\"\nkinetic_force = {}\nstatic_force = {}\nstribeck_velocity = {}\n\
         stribeck_exponent = {}\nviscous = {}\n\
         [measurement]\nfile = \"{file}\"\nvelocity = \"v\"\nfriction_force = \"F\"\n{extra}",
        start.0, start.1, start.2, start.3, start.4
    )
}

fn stribeck_rows(v: &[f64], noise: f64, seed: u64) -> Vec<(f64, f64)> {
    let (fc, fs, vs, d, sv) = STRIBECK_TRUTH;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    v.iter()
        .map(|&v| {
            let f = stribeck(v, fc, fs, vs, d, sv);
            (v, f * (1.0 + noise * gaussian(&mut rng)))
        })
        .collect()
}

const STRIBECK_PATHS: [&str; 5] = [
    "friction.kinetic_force",
    "friction.static_force",
    "friction.stribeck_velocity",
    "friction.stribeck_exponent",
    "friction.viscous",
];

fn truth(i: usize) -> f64 {
    let t = STRIBECK_TRUTH;
    [t.0, t.1, t.2, t.3, t.4][i]
}

#[test]
fn stribeck_curve_without_noise_is_recovered_from_starts_30_percent_off() {
    let dir = common::tempdir().unwrap();
    write_curve(
        dir.path(),
        "c.csv",
        &stribeck_rows(&speeds(0.005, 1.0, 25, true), 0.0, 1),
        None,
    );
    let t = STRIBECK_TRUTH;
    let start = (t.0 * 1.3, t.1 * 0.7 + 0.3, t.2 * 0.7, t.3 * 1.3, t.4 * 0.7);
    let id = run(&stribeck_problem(start, "c.csv", ""), dir.path()).unwrap();
    assert_eq!(id.kind, "curve");
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    for (i, path) in STRIBECK_PATHS.iter().enumerate() {
        let got = value(&id, path);
        assert!(
            (got - truth(i)).abs() <= 1e-6 * truth(i),
            "{path}: {got} vs {}",
            truth(i)
        );
    }
    assert!(residual(&id, "friction_force") < 1e-9);
    assert!(id.sides.is_empty(), "a symmetric curve has one fit");
    assert_eq!(id.correlation.len(), 5);
}

#[test]
fn stribeck_curve_with_one_percent_noise_lies_within_three_standard_errors() {
    let dir = common::tempdir().unwrap();
    let v = speeds(0.005, 1.0, 30, true);
    let rows = stribeck_rows(&v, 0.01, 2026);
    write_curve(dir.path(), "c.csv", &rows, None);
    let t = STRIBECK_TRUTH;
    let start = (t.0 * 0.7, t.1 * 1.3, t.2 * 1.3, t.3 * 0.7, t.4 * 1.3);
    let id = run(&stribeck_problem(start, "c.csv", ""), dir.path()).unwrap();
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    for (i, path) in STRIBECK_PATHS.iter().enumerate() {
        let (got, se) = (value(&id, path), error_of(&id, path));
        assert!(se > 0.0 && se < 0.2 * truth(i), "{path}: σ {se}");
        assert!(
            (got - truth(i)).abs() <= 3.0 * se,
            "{path}: {got} ± {se} vs {}",
            truth(i)
        );
    }
    // The residual is the noise: about 1 % of forces of 1–1.5 N.
    let rms = residual(&id, "friction_force");
    assert!(rms > 0.005 && rms < 0.02, "rms {rms}");
    // The correlation matrix is symmetric with a unit diagonal.
    for i in 0..5 {
        assert_eq!(id.correlation[i][i], 1.0);
        for j in 0..5 {
            assert!((id.correlation[i][j] - id.correlation[j][i]).abs() < 1e-12);
        }
    }
}

#[test]
fn falling_curve_at_the_drive_velocity_predicts_stick_slip_and_a_rising_one_does_not() {
    let dir = common::tempdir().unwrap();
    write_curve(
        dir.path(),
        "c.csv",
        &stribeck_rows(&speeds(0.005, 1.0, 25, false), 0.0, 1),
        None,
    );
    let t = STRIBECK_TRUTH;
    let id = run(&stribeck_problem(t, "c.csv", ""), dir.path()).unwrap();
    // c + dF/dv at u = 0.1: 0.4 − 0.5 · 2 · e⁻¹ / 0.1 + 0.5, by hand.
    let expected = 0.4 - 0.5 * 2.0 * (-1.0f64).exp() / 0.1 + 0.5;
    let margin = id.sliding_stability_margin.unwrap();
    assert!((margin - expected).abs() < 1e-6, "{margin} vs {expected}");
    assert!(margin < 0.0);
    // The identified design, simulated by its own (numerical) engine, sticks and slips.
    assert!(id.metrics.as_ref().unwrap().stick_slip);
    // Driven at 1 m/s the same curve rises (viscous 0.5 beats the Stribeck drop there).
    let fast = stribeck_problem(t, "c.csv", "").replace("drive_velocity = 0.1", "drive_velocity = 1.0");
    let id = run(&fast, dir.path()).unwrap();
    let margin = id.sliding_stability_margin.unwrap();
    assert!(margin > 0.0, "{margin}");
}

#[test]
fn curve_sides_that_differ_are_reported_each() {
    let dir = common::tempdir().unwrap();
    let v = speeds(0.005, 1.0, 20, true);
    let (fc, fs, vs, d, sv) = STRIBECK_TRUTH;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // The negative side has 20 % more Coulomb friction.
    let rows: Vec<(f64, f64)> = v
        .iter()
        .map(|&v| {
            let f = if v > 0.0 {
                stribeck(v, fc, fs, vs, d, sv)
            } else {
                stribeck(v, 1.2 * fc, fs + 0.2, vs, d, sv)
            };
            (v, f * (1.0 + 0.002 * gaussian(&mut rng)))
        })
        .collect();
    write_curve(dir.path(), "c.csv", &rows, None);
    let id = run(&stribeck_problem(STRIBECK_TRUTH, "c.csv", ""), dir.path()).unwrap();
    assert_eq!(id.sides.len(), 2, "{:?}", id.sides);
    let side = |name: &str| id.sides.iter().find(|s| s.side == name).unwrap();
    let fc_of = |name: &str| {
        side(name)
            .parameters
            .iter()
            .find(|(p, _)| p == "friction.kinetic_force")
            .unwrap()
            .1
    };
    assert!((fc_of("positive") - 1.0).abs() < 0.01, "{}", fc_of("positive"));
    assert!((fc_of("negative") - 1.2).abs() < 0.01, "{}", fc_of("negative"));
    assert_eq!(side("positive").points, 20);
    // A symmetric curve keeps one fit: the same noisy points mirrored, so the
    // sides' fits differ only by rounding (their standard errors are not zero).
    let half = stribeck_rows(&speeds(0.005, 1.0, 20, false), 0.002, 8);
    let mirrored: Vec<(f64, f64)> = half.iter().copied().chain(half.iter().map(|(v, f)| (-v, -f))).collect();
    write_curve(dir.path(), "s.csv", &mirrored, None);
    let id = run(&stribeck_problem(STRIBECK_TRUTH, "s.csv", ""), dir.path()).unwrap();
    assert!(id.sides.is_empty(), "{:?}", id.sides);
}

#[test]
fn curve_far_above_the_stribeck_velocity_does_not_determine_it() {
    let dir = common::tempdir().unwrap();
    // Every speed ≥ 20 v_s: exp(−400) is below rounding, v_s and δ (and F_s) leave no trace.
    write_curve(
        dir.path(),
        "c.csv",
        &stribeck_rows(&speeds(2.0, 20.0, 25, false), 0.0, 1),
        None,
    );
    let id = run(&stribeck_problem(STRIBECK_TRUTH, "c.csv", ""), dir.path()).unwrap();
    assert_eq!(id.status, FitStatus::NotIdentifiable);
    let reason = id.reason.unwrap_or_default();
    assert!(
        reason.contains("stribeck_velocity") || reason.contains("stribeck_exponent"),
        "{reason}"
    );
    assert!(id.metrics.is_none());
    // Fitting only F_c and σ_v there is well determined.
    let subset = stribeck_problem(STRIBECK_TRUTH, "c.csv", "")
        + "[identify]\nfit = [\"friction.kinetic_force\", \"friction.viscous\"]\n";
    let id = run(&subset, dir.path()).unwrap();
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    assert!((value(&id, "friction.kinetic_force") - 1.0).abs() < 1e-9);
    assert!((value(&id, "friction.viscous") - 0.5).abs() < 1e-9);
}

#[test]
fn stiction_curve_is_coulomb_plus_viscous_with_the_static_force_from_break_away() {
    let dir = common::tempdir().unwrap();
    let v = speeds(0.01, 0.5, 24, true);
    let rows: Vec<(f64, f64)> = v.iter().map(|&v| (v, v.signum() * (2.0 + 0.3 * v.abs()))).collect();
    let breakaway = [2.9, 3.1, -3.0, 3.2, 2.8];
    write_curve(dir.path(), "c.csv", &rows, Some(&breakaway));
    let problem = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.1\ndrive_velocity = 0.1\n\
                   [friction]\nkinetic_force = 1.0\nstatic_force = 1.5\n\
                   [measurement]\nfile = \"c.csv\"\nvelocity = \"v\"\nfriction_force = \"F\"\nbreakaway_force = \"Fb\"\n";
    let id = run(problem, dir.path()).unwrap();
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    assert!((value(&id, "friction.kinetic_force") - 2.0).abs() < 1e-9);
    assert!((value(&id, "friction.viscous") - 0.3).abs() < 1e-9);
    assert!((value(&id, "friction.static_force") - 3.0).abs() < 1e-12);
    // The mean's standard error: sample sd / √n.
    let sd = (breakaway.iter().map(|f: &f64| (f.abs() - 3.0).powi(2)).sum::<f64>() / 4.0).sqrt() / 5f64.sqrt();
    assert!((error_of(&id, "friction.static_force") - sd).abs() < 1e-12);
    // The identified problem carries F_c and F_s; viscous friction is reported, and counted as sliding damping.
    let design = *id.identified.validate().unwrap().design();
    assert!((design.friction().kinetic_force() - 2.0).abs() < 1e-9);
    assert!((design.friction().static_force() - 3.0).abs() < 1e-12);
    assert!((id.sliding_stability_margin.unwrap() - 0.4).abs() < 1e-9);
    assert!(id.reason.unwrap_or_default().contains("viscous"));
    // Without a break-away column F_s stays as in the file.
    write_curve(dir.path(), "d.csv", &rows, None);
    let id = run(
        &problem
            .replace("c.csv", "d.csv")
            .replace("breakaway_force = \"Fb\"\n", "")
            .replace("static_force = 1.5", "static_force = 2.5"),
        dir.path(),
    )
    .unwrap();
    assert!(id.parameters.iter().all(|(p, _)| p != "friction.static_force"));
    assert_eq!(
        id.identified.validate().unwrap().design().friction().static_force(),
        2.5
    );
    assert!(id.reason.unwrap_or_default().contains("left as in the file"));
}

#[test]
fn lugre_curve_is_its_steady_friction() {
    let dir = common::tempdir().unwrap();
    let v = speeds(0.002, 0.5, 25, true);
    // LuGre's steady friction g(v) + σ2 v, g with exponent 2.
    let rows: Vec<(f64, f64)> = v.iter().map(|&v| (v, stribeck(v, 1.0, 1.5, 0.01, 2.0, 0.4))).collect();
    write_curve(dir.path(), "c.csv", &rows, None);
    let problem = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.0\ndrive_velocity = 0.1\ndamper = \"ground\"\n\
                   [friction]\nmodel = \"lugre\"\nkinetic_force = 0.8\nstatic_force = 1.8\nstribeck_velocity = 0.013\n\
                   sigma0 = 1e5\nsigma1 = 316.0\nsigma2 = 0.3\n\
                   [measurement]\nfile = \"c.csv\"\nvelocity = \"v\"\nfriction_force = \"F\"\n";
    let id = run(problem, dir.path()).unwrap();
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    for (path, want) in [
        ("friction.kinetic_force", 1.0),
        ("friction.static_force", 1.5),
        ("friction.stribeck_velocity", 0.01),
        ("friction.sigma2", 0.4),
    ] {
        assert!(
            (value(&id, path) - want).abs() < 1e-6 * want,
            "{path} {}",
            value(&id, path)
        );
    }
}

#[test]
fn bad_curves_are_refused_naming_the_field() {
    let dir = common::tempdir().unwrap();
    let problem = stribeck_problem(STRIBECK_TRUTH, "c.csv", "");
    let zeros: Vec<(f64, f64)> = (0..25).map(|_| (0.0, 1.0)).collect();
    write_curve(dir.path(), "c.csv", &zeros, None);
    let message = input_error(run(&problem, dir.path()));
    assert!(
        message.starts_with("measurement.velocity = 0 at all 25 points"),
        "{message}"
    );
    // Two negative points cannot be fitted on their own with five parameters.
    let mut rows = stribeck_rows(&speeds(0.005, 1.0, 25, false), 0.0, 1);
    rows.push((-0.1, -1.4));
    rows.push((-0.2, -1.3));
    write_curve(dir.path(), "c.csv", &rows, None);
    let message = input_error(run(&problem, dir.path()));
    assert!(
        message
            .starts_with("measurement.velocity = 2 negative velocities: must be no negative velocities or at least 6"),
        "{message}"
    );
    // Magnitudes where signed forces are expected.
    let rows: Vec<(f64, f64)> = stribeck_rows(&speeds(0.005, 1.0, 12, true), 0.0, 1)
        .into_iter()
        .map(|(v, f)| (v, f.abs()))
        .collect();
    write_curve(dir.path(), "c.csv", &rows, None);
    let message = input_error(run(&problem, dir.path()));
    assert!(
        message.starts_with("measurement.friction_force = ≤ 0 at every negative velocity"),
        "{message}"
    );
    // A parameter that is not on the curve.
    write_curve(
        dir.path(),
        "c.csv",
        &stribeck_rows(&speeds(0.005, 1.0, 25, false), 0.0, 1),
        None,
    );
    let message = input_error(run(
        &(problem.clone() + "[identify]\nfit = [\"system.damping\"]\n"),
        dir.path(),
    ));
    assert!(
        message.starts_with("identify.fit[0] = system.damping: must be a parameter of the stribeck friction curve"),
        "{message}"
    );
}

// ---------------------------------------------------------------- shipped curve example

/// The shipped friction curve `problems/data/stribeck-curve.csv`: the Stribeck
/// curve of `STRIBECK_TRUTH` at 20 speeds per side from 5 mm/s to 1 m/s, with
/// 1 % Gaussian noise from seed 14. `STICKSLIP_WRITE_DATA=1` writes it.
fn shipped_curve_text() -> String {
    let mut text = String::from(
        "# Synthetic friction curve, not a measurement: generated by tests/identify_models.rs\n\
         # (shipped_curve_data_is_reproducible) from the Stribeck curve F_c = 1 N, F_s = 1.5 N,\n\
         # v_s = 0.1 m/s, delta = 2, sigma_v = 0.5 N s/m, with 1 % Gaussian noise (seed 14).\n\
         v,F\n",
    );
    for (v, f) in stribeck_rows(&speeds(0.005, 1.0, 20, true), 0.01, 14) {
        text += &format!("{v:.7},{f:.6}\n");
    }
    text
}

#[test]
fn shipped_curve_data_is_reproducible() {
    let path = common::problem("data").join("stribeck-curve.csv");
    if std::env::var_os("STICKSLIP_WRITE_DATA").is_some() {
        std::fs::write(&path, shipped_curve_text()).unwrap();
    }
    assert_eq!(std::fs::read_to_string(&path).unwrap(), shipped_curve_text());
}

#[test]
fn shipped_curve_problem_predicts_stick_slip_from_the_falling_curve() {
    let path = common::problem("identify-curve.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let id = run(&text, path.parent().unwrap()).unwrap();
    assert_eq!(id.status, FitStatus::Converged, "{:?}", id.reason);
    for (i, p) in STRIBECK_PATHS.iter().enumerate() {
        let (got, se) = (value(&id, p), error_of(&id, p));
        assert!((got - truth(i)).abs() <= 3.0 * se, "{p}: {got} ± {se}");
    }
    assert!(id.sliding_stability_margin.unwrap() < 0.0);
    assert!(id.metrics.as_ref().unwrap().stick_slip);
}

/// A Coulomb plus viscous curve, `F = sgn(v) (1 + 0.5 |v|)`, fitted with the Stribeck
/// model has no drop whose shape could be known: never `converged` with a Stribeck
/// velocity of 4e-19 ± 1.65, but not identifiable, naming the simpler fit it supports.
#[test]
fn a_curve_without_a_stribeck_drop_does_not_determine_its_shape() {
    let dir = common::tempdir().unwrap();
    let mut named_coulomb = 0;
    let even = |count: usize| -> Vec<f64> {
        let v: Vec<f64> = (0..count)
            .map(|i| 0.01 + 0.99 * i as f64 / (count - 1) as f64)
            .collect();
        v.iter().copied().chain(v.iter().map(|x| -x)).collect()
    };
    let cases = [
        (speeds(0.01, 1.0, 40, true), 0.001, 1),
        (speeds(0.01, 1.0, 40, true), 0.01, 2),
        (speeds(0.01, 1.0, 25, true), 0.01, 5),
        (even(40), 0.001, 2),
        (even(40), 0.01, 2),
        (even(60), 0.003, 9),
    ];
    for (v, noise, seed) in cases {
        let count = v.len();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let rows: Vec<(f64, f64)> = v
            .into_iter()
            .map(|v| {
                (
                    v,
                    v.signum() * (1.0 + 0.5 * v.abs()) * (1.0 + noise * gaussian(&mut rng)),
                )
            })
            .collect();
        write_curve(dir.path(), "coulomb.csv", &rows, None);
        let id = run(
            &stribeck_problem((0.8, 1.8, 0.05, 1.5, 0.3), "coulomb.csv", ""),
            dir.path(),
        )
        .unwrap();
        assert_eq!(id.status, FitStatus::NotIdentifiable, "{count} {noise} {seed}: {id:?}");
        let reason = id.reason.unwrap();
        if reason.contains("no Stribeck drop") {
            named_coulomb += 1;
            assert!(reason.contains("Coulomb plus viscous friction, F_c = "), "{reason}");
        }
        assert!(id.metrics.is_none() && id.sliding_stability_margin.is_none_or(f64::is_finite));
    }
    assert!(named_coulomb > 0);
}

/// A summary whose peak velocity no design of its period and sticking time has is
/// not reproduced: `poor_fit`, never `converged` beside a reason saying so.
#[test]
fn a_summary_no_design_reproduces_is_a_poor_fit() {
    let text = std::fs::read_to_string(common::problem("identify-summary.toml")).unwrap();
    let id = run(&format!("{text}\npeak_velocity = 5.0\n"), Path::new(".")).unwrap();
    assert_eq!(id.status, FitStatus::PoorFit, "{id:?}");
    assert!(id.reason.as_deref().unwrap().contains("peak_velocity = 5 m/s"));
    assert!(residual(&id, "peak_velocity") > 4.0);
    common::stickslip()
        .arg("identify")
        .arg(common::problem("identify-summary.toml"))
        .args(["--set", "measurement.peak_velocity=5"])
        .assert()
        .stdout(common::starts_with("identification from a cycle summary: poor_fit"));
}
