//! The advisor's answers can be trusted: every `optimal` answer is checked
//! over its envelope before it is printed, searches hold for any bound, and
//! a lasting oscillation without sticking is not called cured. Tests are
//! named after the defects of issue #10 they pin.

use crate::common;

use common::problem;

use std::path::{Path, PathBuf};

use common::Command;
use rand::{Rng, SeedableRng};
use stickslip::problem::fields::Field;
use stickslip::problem::scenario::Scenario;
use stickslip::problem::spec::Criterion;
use stickslip::query::advisor::{AdviceStatus, Advisor};
use stickslip::query::margin::sliding_mode_damping;
use stickslip::ProblemSpec;

fn text_of(name: &str) -> String {
    std::fs::read_to_string(problem(name)).unwrap()
}

fn spec(text: &str) -> ProblemSpec {
    ProblemSpec::parse(text, "test", &[]).unwrap()
}

fn stickslip() -> Command {
    Command::cargo_bin("stickslip").unwrap()
}

fn json_of(args: &[&str], file: &Path) -> serde_json::Value {
    let out = stickslip()
        .args(args)
        .arg(file)
        .arg("--format")
        .arg("json")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The scenario with its damping (in the form the file gives it) set to the answer's.
fn with_damping(advisor: &Advisor, ratio: f64, coefficient: f64) -> Scenario {
    let mut s = advisor.base();
    if s.design.system.damping.is_some() {
        Field::Damping.set(&mut s, coefficient);
    } else {
        Field::DampingRatio.set(&mut s, ratio);
    }
    s
}

/// Re-simulated with the design's engine (not the margin): does the block
/// stick again after its first break-away?
fn sticks(scenario: &Scenario) -> bool {
    scenario.metrics().unwrap().stick_count > 0
}

/// The Stribeck file with the drive velocity held over 0.01–0.3 m/s.
fn stribeck_envelope(dir: &Path, extra: &str) -> PathBuf {
    let path = dir.join("stribeck-envelope.toml");
    let text = format!(
        "{}\n[envelope]\nsystem.drive_velocity = {{ from = 0.01, to = 0.3 }}\n{extra}",
        text_of("stribeck-unstable.toml")
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn defect_01_stribeck_envelope_min_damping_is_not_optimal_where_the_block_still_sticks() {
    let dir = common::tempdir().unwrap();
    // The old answer, c = 0.983 N·s/m with the worst point at u = 0.01, sticks at u = 0.03.
    let mut at_old = spec(&std::fs::read_to_string(stribeck_envelope(dir.path(), "")).unwrap()).scenario();
    Field::Damping.set(&mut at_old, 0.983);
    Field::DriveVelocity.set(&mut at_old, 0.03);
    assert!(sticks(&at_old));

    // Within ζ ≤ 1 no damping cures the envelope.
    let file = stribeck_envelope(dir.path(), "[design]\ncriterion = \"no_sticking\"\n");
    let answer = json_of(&["min-damping"], &file);
    assert_eq!(answer["status"], "infeasible");
    assert!(answer["margin"].as_f64().unwrap() < 0.0);

    // With room to ζ = 10 the answer is optimal, and free of sticking over the whole envelope.
    let file = stribeck_envelope(
        dir.path(),
        "[design]\ncriterion = \"no_sticking\"\nmax_damping_ratio = 10\n",
    );
    let answer = json_of(&["min-damping"], &file);
    assert_eq!(answer["status"], "optimal");
    assert!(answer["checked"]["points"].as_u64().unwrap() >= 65);
    let c = answer["damping"].as_f64().unwrap();
    assert!(c > 3.0 && c < 4.0, "c = {c}");
    let base = spec(&std::fs::read_to_string(&file).unwrap()).scenario();
    for k in 0..=40 {
        let mut s = base;
        Field::Damping.set(&mut s, c);
        Field::DriveVelocity.set(&mut s, 0.01 + 0.29 * k as f64 / 40.0);
        assert!(!sticks(&s), "sticks at u = {}", 0.01 + 0.29 * k as f64 / 40.0);
    }
    // Just below the answer, some point of the envelope sticks again.
    let below: Vec<bool> = (0..=200)
        .map(|k| {
            let mut s = base;
            Field::Damping.set(&mut s, 0.98 * c);
            Field::DriveVelocity.set(&mut s, 0.01 + 0.29 * k as f64 / 200.0);
            stickslip::query::margin::margin(&s).unwrap() <= 0.0
        })
        .collect();
    assert!(below.iter().any(|&b| b));
}

#[test]
fn defect_01_the_stiction_model_keeps_its_exact_worst_point_and_is_checked_the_same_way() {
    let answer = json_of(&["min-damping"], &problem("guideline-slideway.toml"));
    assert_eq!(answer["status"], "optimal");
    // Interval axes of 65 points each (and three listed values), plus refinements.
    assert!(answer["checked"]["points"].as_u64().unwrap() >= 65 * 65 * 3);
    assert_eq!(answer["checked"]["rounds"], 1);
    assert_eq!(answer["worst_point"]["system.drive_velocity"], 0.0005);
}

/// Random Stribeck and LuGre designs with an interval of drive velocities:
/// every `optimal` min-damping answer, under either criterion, is free of
/// sticking at 200 random points of its envelope, re-simulated with the engine.
#[test]
fn defect_01_property_every_optimal_answer_is_free_of_stick_slip_over_its_envelope() {
    // A fixed seed in CI; fresh inputs in long runs (PROPTEST_CASES), printed to reproduce.
    let seed = match std::env::var("PROPTEST_CASES") {
        Ok(_) => rand::random(),
        Err(_) => 10,
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let cases = common::cases(16) as usize;
    let (mut optimal, mut points) = (0, 0);
    for case in 0..cases {
        let lugre = case % 4 == 3;
        let fc = rng.gen_range(0.5..2.0);
        let ratio = rng.gen_range(1.2..2.0);
        let (u_lo, u_hi) = (rng.gen_range(0.02..0.1), rng.gen_range(0.15..0.4));
        let friction = if lugre {
            format!(
                "model = \"lugre\"\nkinetic_force = {fc}\nstatic_force = {}\nsigma0 = 1e5\nsigma1 = {}\nsigma2 = {}\nstribeck_velocity = {}\n",
                fc * ratio,
                rng.gen_range(100.0..400.0),
                rng.gen_range(0.0..0.2),
                rng.gen_range(0.05..0.2),
            )
        } else {
            format!(
                "model = \"stribeck\"\nkinetic_force = {fc}\nstatic_force = {}\nstribeck_velocity = {}\nstribeck_exponent = {}\nviscous = {}\n",
                fc * ratio,
                rng.gen_range(0.02..0.3),
                rng.gen_range(1.0..2.0),
                rng.gen_range(0.0..0.3),
            )
        };
        let criterion = if case % 2 == 0 { "no_sticking" } else { "steady_sliding" };
        let text = format!(
            "[system]\nmass = {}\nstiffness = {}\ndamping = 0.1\ndrive_velocity = {u_lo}\ndamper = \"{}\"\n\
             [friction]\n{friction}\
             [envelope]\nsystem.drive_velocity = {{ from = {u_lo}, to = {u_hi} }}\n\
             [design]\ncriterion = \"{criterion}\"\nmax_damping_ratio = 3\n",
            rng.gen_range(0.5..3.0),
            rng.gen_range(1.0..10.0),
            if rng.gen_bool(0.5) { "drive" } else { "ground" },
        );
        let advisor = Advisor::from_spec(&spec(&text)).unwrap();
        let answer = advisor.min_damping().unwrap();
        assert_ne!(answer.status, AdviceStatus::Unverified, "seed {seed}:\n{text}");
        if answer.status != AdviceStatus::Optimal {
            continue;
        }
        optimal += 1;
        let at_answer = with_damping(&advisor, answer.damping_ratio, answer.damping);
        for _ in 0..200 {
            let mut s = at_answer;
            Field::DriveVelocity.set(&mut s, rng.gen_range(u_lo..=u_hi));
            assert!(
                !sticks(&s),
                "{text}\nsticks at u = {:?}",
                s.design.system.drive_velocity
            );
            if criterion == "steady_sliding" {
                assert!(sliding_mode_damping(&s.validate().unwrap().0) > 0.0);
            }
            points += 1;
        }
    }
    eprintln!("seed {seed}: {cases} cases, {optimal} optimal answers, re-simulated at {points} points");
    assert!(optimal >= cases / 2, "only {optimal} of {cases} cases were optimal");
}

#[test]
fn defect_06_min_damping_holds_its_precision_for_any_bound() {
    let exact = 0.2472037545; // ζ* of the sample design, to 10 digits
    for bound in ["1e8", "1e15", "1e300"] {
        let out = stickslip()
            .arg("min-damping")
            .arg(problem("min-damping.toml"))
            .args([
                "--set",
                &format!("design.max_damping_ratio={bound}"),
                "--format",
                "json",
            ])
            .output()
            .unwrap();
        let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(answer["status"], "optimal");
        let z = answer["damping_ratio"].as_f64().unwrap();
        assert!((z - exact).abs() < 1e-9 * exact, "bound {bound}: ζ = {z}");
    }
}

#[test]
fn defect_06_a_flat_margin_gives_the_least_damping_not_the_bound() {
    // A margin of 1 (no undershoot at all) is met from ζ ≈ 1 on, where the
    // undershoot ρ = exp(−πζ/√(1−ζ²)) falls below double precision.
    let out = stickslip()
        .arg("min-damping")
        .arg(problem("min-damping.toml"))
        .args([
            "--margin",
            "1",
            "--set",
            "design.max_damping_ratio=100",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let z = answer["damping_ratio"].as_f64().unwrap();
    assert!((0.99..=1.0).contains(&z), "ζ = {z}");
    assert_eq!(answer["margin"], 1.0);
}

#[test]
fn defect_06_design_alternatives_hold_for_bounds_decades_wide() {
    let reference = json_of(&["design"], &problem("design-slideway.toml"));
    let cost = reference["cost"].as_f64().unwrap();
    let dir = common::tempdir().unwrap();
    for cost_model in ["log", "linear"] {
        let wide = text_of("design-slideway.toml").replacen(
            "min = 0.02\nmax = 0.7\ncost = 1.0",
            &format!("min = 1e-20\nmax = 1e20\ncost = 1.0\ncost_model = \"{cost_model}\""),
            1,
        );
        let file = dir.path().join("wide.toml");
        std::fs::write(&file, wide).unwrap();
        let answer = json_of(&["design"], &file);
        assert_eq!(answer["status"], "optimal");
        let damping = answer["alternatives"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["param"] == "system.damping_ratio")
            .unwrap()
            .clone();
        let new = damping["new"].as_f64().unwrap();
        let least = reference["changes"][0]["new"].as_f64().unwrap();
        assert!((new - least).abs() < 1e-9 * least, "{cost_model}: {new} vs {least}");
        if cost_model == "log" {
            assert!((answer["cost"].as_f64().unwrap() - cost).abs() < 1e-6 * cost);
        }
    }
}

#[test]
fn defect_07_design_with_large_costs_scales_its_subproblems() {
    let reference = json_of(&["design"], &problem("design-slideway.toml"));
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("costly.toml");
    let costly = text_of("design-slideway.toml")
        .replace("cost = 1.0", "cost = 1e8")
        .replace("cost = 3.0", "cost = 3e8")
        .replace("cost = 5.0", "cost = 5e8");
    std::fs::write(&file, costly).unwrap();
    let answer = json_of(&["design"], &file);
    assert_eq!(answer["status"], "optimal");
    let ratio = answer["cost"].as_f64().unwrap() / reference["cost"].as_f64().unwrap();
    assert!((ratio - 1e8).abs() < 1e-6 * 1e8, "ratio {ratio}");

    let single = format!(
        "{}[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.01\nmax = 1.0\ncost = 1e10\n",
        text_of("min-damping.toml")
    );
    std::fs::write(&file, single).unwrap();
    let answer = json_of(&["design"], &file);
    assert_eq!(answer["status"], "optimal");
    let z = answer["parameters"]["system.damping_ratio"].as_f64().unwrap();
    assert!((z - 0.2472037545).abs() < 1e-8, "ζ = {z}");
}

#[test]
fn defect_08_a_vary_whose_partner_is_held_in_the_envelope_is_refused() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("pair.toml");
    let text = format!(
        "{}[envelope]\nsystem.damping = [0.5, 0.7]\n[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.05\nmax = 1.0\n",
        text_of("min-damping.toml")
    );
    std::fs::write(&file, text).unwrap();
    stickslip().arg("design").arg(&file).assert().code(2).stderr(format!(
        "error: {}: design.vary[1].param = system.damping_ratio: must be a parameter whose other form \
         (system.damping) is not in [envelope]\n",
        file.display()
    ));
}

#[test]
fn defect_13_advisor_messages_name_values_the_user_wrote() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("bounds.toml");
    let vary = |body: &str| format!("{}[[design.vary]]\n{body}", text_of("min-damping.toml"));
    std::fs::write(
        &file,
        vary("param = \"system.damping_ratio\"\nmin = -1\nmax = 1\ncost_model = \"linear\"\n"),
    )
    .unwrap();
    stickslip().arg("design").arg(&file).assert().code(2).stderr(format!(
        "error: {}: design.vary[1].min = -1: must be a finite number ≥ 0 (dimensionless)\n",
        file.display()
    ));
    // Valid bounds decades apart, in either cost model: an answer, not an error.
    for model in ["log", "linear"] {
        std::fs::write(
            &file,
            vary(&format!(
                "param = \"system.mass\"\nmin = 1e-300\nmax = 1e300\ncost_model = \"{model}\"\n"
            )),
        )
        .unwrap();
        let answer = json_of(&["design"], &file);
        assert_ne!(answer["status"], "unverified", "{model}");
    }
}

#[test]
fn defect_16_a_lasting_oscillation_without_sticking_is_not_called_cured() {
    // c + dF/dv(u) = c − 3.68 N·s/m: steady sliding is unstable below c = 3.68.
    let text = text_of("stribeck-unstable.toml");
    let advisor = Advisor::from_spec(&spec(&text)).unwrap();
    assert_eq!(advisor.criterion(), Criterion::SteadySliding);
    let answer = json_of(&["min-damping"], &problem("stribeck-unstable.toml"));
    assert_eq!(answer["status"], "infeasible");
    assert_eq!(answer["criterion"], "steady_sliding");
    assert!(answer["worst_point"]["sliding_mode_damping"].as_f64().unwrap() < 0.0);

    // With room above ζ = 1 the answer is where steady sliding turns stable.
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("room.toml");
    std::fs::write(&file, format!("{text}\n[design]\nmax_damping_ratio = 2\n")).unwrap();
    let answer = json_of(&["min-damping"], &file);
    assert_eq!(answer["status"], "optimal");
    let design = advisor.base().validate().unwrap().0;
    let critical = -design.friction().sliding_slope(design.drive_velocity());
    let c = answer["damping"].as_f64().unwrap();
    assert!(
        (c - critical).abs() < 1e-9 * critical,
        "c = {c}, c + dF/dv = 0 at {critical}"
    );

    // The no-sticking answer still says the slide is unstable.
    let answer = json_of(
        &["min-damping", "--set", "design.criterion=no_sticking"],
        &problem("stribeck-unstable.toml"),
    );
    assert_eq!(answer["criterion"], "no_sticking");
    assert!((answer["damping"].as_f64().unwrap() - 2.83).abs() < 0.01);
    let table = stickslip()
        .arg("min-damping")
        .arg(problem("stribeck-unstable.toml"))
        .args(["--set", "design.criterion=no_sticking"])
        .output()
        .unwrap();
    assert!(String::from_utf8(table.stdout)
        .unwrap()
        .contains("criterion      no_sticking"));
}

#[test]
fn defect_16_the_sliding_mode_matches_the_closed_forms() {
    let seed = spec(&text_of("min-damping.toml")).scenario().validate().unwrap().0;
    // Stiction: the mode of m ẍ + c ẋ + k x, damping ratio ζ (capped at 1).
    assert!((sliding_mode_damping(&seed) - 0.141).abs() < 1e-12);
    // Stribeck: m λ² + (c + g′(u)) λ + k, the ratio (c + g′)/(2√(km)) while
    // the roots are complex, ±1 once they are real.
    let mut scenario = spec(&text_of("stribeck-unstable.toml")).scenario();
    for (c, expected) in [(3.0, None), (0.4, Some(-1.0)), (10.0, Some(1.0))] {
        Field::Damping.set(&mut scenario, c);
        let stribeck = scenario.validate().unwrap().0;
        let slope = stribeck.friction().sliding_slope(0.1);
        let expected = expected.unwrap_or((c + slope) / (2.0 * 2f64.sqrt()));
        assert!((sliding_mode_damping(&stribeck) - expected).abs() < 1e-12, "c = {c}");
    }
    // LuGre: with stiff bristles the slow pair approaches that of the
    // steady-state curve g(v) + σ2 v (the bristle mode, at −σ0 u / g, is fast).
    let lugre = spec(&text_of("lugre-1995.toml")).scenario().validate().unwrap().0;
    let f = lugre.friction();
    let quasi_static =
        (lugre.damping() + f.sliding_slope(lugre.drive_velocity())) / (2.0 * (lugre.stiffness() * lugre.mass()).sqrt());
    let mode = sliding_mode_damping(&lugre);
    assert!((mode - quasi_static).abs() < 0.05, "{mode} vs {quasi_static}");
}

/// The same for `design`: an `optimal` change of damping and stiffness is free
/// of sticking at 100 random points of its envelope.
#[test]
fn defect_01_property_every_optimal_design_is_free_of_stick_slip_over_its_envelope() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut optimal = 0;
    for case in 0..common::cases(3) {
        let lugre = case % 3 == 1;
        let friction = if lugre {
            "model = \"lugre\"\nkinetic_force = 1.0\nstatic_force = 1.5\nsigma0 = 1e5\nsigma1 = 316\nsigma2 = 0.4\nstribeck_velocity = 0.1\n"
                .to_string()
        } else {
            format!(
                "model = \"stribeck\"\nkinetic_force = 1.0\nstatic_force = {}\nstribeck_velocity = {}\nstribeck_exponent = 2.0\nviscous = 0.0\n",
                rng.gen_range(1.2..1.8),
                rng.gen_range(0.05..0.2)
            )
        };
        let (u_lo, u_hi) = (rng.gen_range(0.03..0.08), rng.gen_range(0.2..0.4));
        let text = format!(
            "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = 0.4\ndrive_velocity = 0.1\n[friction]\n{friction}\
             [envelope]\nsystem.drive_velocity = {{ from = {u_lo}, to = {u_hi} }}\n\
             [[design.vary]]\nparam = \"system.damping\"\nmin = 0.1\nmax = 10\n\
             [[design.vary]]\nparam = \"system.stiffness\"\nmin = 0.5\nmax = 50\ncost = 0.5\n"
        );
        let answer = Advisor::from_spec(&spec(&text)).unwrap().design().unwrap();
        assert_ne!(answer.status, AdviceStatus::Unverified, "{text}");
        if answer.status != AdviceStatus::Optimal {
            continue;
        }
        optimal += 1;
        for _ in 0..100 {
            let mut s = answer.scenario;
            Field::DriveVelocity.set(&mut s, rng.gen_range(u_lo..=u_hi));
            assert!(
                !sticks(&s),
                "{text}\nsticks at u = {:?}",
                s.design.system.drive_velocity
            );
        }
    }
    assert!(optimal >= 2, "only {optimal} optimal designs");
}

#[test]
fn finding_01_a_damping_ratio_held_over_a_mass_envelope_says_its_coefficient_is_nominal_only() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("mass.toml");
    std::fs::write(
        &file,
        format!(
            "{}[envelope]\nsystem.mass = {{ from = 0.5, to = 5.0 }}\n",
            text_of("min-damping.toml")
        ),
    )
    .unwrap();
    let answer = json_of(&["min-damping"], &file);
    assert_eq!(answer["held"], "system.damping_ratio");
    assert_eq!(answer["damping_at_nominal_only"], true);
    let table = stickslip().arg("min-damping").arg(&file).output().unwrap();
    assert!(String::from_utf8(table.stdout)
        .unwrap()
        .contains("at the nominal mass and stiffness only"));
    // The ratio it holds is free of sticking at the heaviest mass; the nominal coefficient is not.
    let mut s = spec(&std::fs::read_to_string(&file).unwrap()).scenario();
    Field::Mass.set(&mut s, 5.0);
    Field::DampingRatio.set(&mut s, answer["damping_ratio"].as_f64().unwrap() * (1.0 + 1e-9));
    assert!(!sticks(&s));
    Field::Damping.set(&mut s, answer["damping"].as_f64().unwrap());
    assert!(sticks(&s));
}

#[test]
fn finding_02_min_damping_refuses_the_damping_in_its_envelope() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("clash.toml");
    for axis in [
        "system.damping = { from = 0.1, to = 0.5 }",
        "system.damping_ratio = [0.1, 0.2]",
    ] {
        std::fs::write(&file, format!("{}[envelope]\n{axis}\n", text_of("min-damping.toml"))).unwrap();
        let path = axis.split(' ').next().unwrap();
        stickslip()
            .arg("min-damping")
            .arg(&file)
            .assert()
            .code(2)
            .stderr(format!(
                "error: {}: envelope.{path} = given: must be absent for min-damping, which searches the damping \
             itself (design can keep it in [envelope])\n",
                file.display()
            ));
    }
}

#[test]
fn finding_03_a_margin_not_monotone_in_the_damping_still_gets_a_verified_answer() {
    // A sharp Stribeck curve whose sticking band moves to higher u as c grows:
    // the search's answers fail their check round after round, and the check
    // itself then decides by bisection.
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("band.toml");
    std::fs::write(
        &file,
        format!(
            "{}\n[envelope]\nsystem.drive_velocity = {{ from = 0.001, to = 1.0 }}\n[design]\ncriterion = \"no_sticking\"\nmax_damping_ratio = 30\n",
            text_of("stribeck-unstable.toml")
                .replace("stribeck_exponent = 2.0", "stribeck_exponent = 8.0")
                .replace("stribeck_velocity = 0.1", "stribeck_velocity = 0.01")
        ),
    )
    .unwrap();
    let answer = json_of(&["min-damping"], &file);
    assert_eq!(answer["status"], "optimal");
    assert_eq!(answer["checked"]["rounds"], stickslip::query::advisor::CHECK_ROUNDS + 1);
    let base = spec(&std::fs::read_to_string(&file).unwrap()).scenario();
    let c = answer["damping"].as_f64().unwrap();
    for k in 0..=60 {
        let mut s = base;
        Field::Damping.set(&mut s, c);
        Field::DriveVelocity.set(&mut s, 0.001 * 1000f64.powf(k as f64 / 60.0));
        assert!(!sticks(&s), "sticks at u = {:?}", s.design.system.drive_velocity);
    }
}

#[test]
fn finding_04_a_no_sticking_answer_warns_of_a_lasting_oscillation() {
    let out = stickslip()
        .arg("min-damping")
        .arg(problem("stribeck-unstable.toml"))
        .args(["--set", "design.criterion=no_sticking"])
        .output()
        .unwrap();
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("warning        steady sliding is unstable there"),
        "{table}"
    );
    let answer = json_of(
        &["min-damping", "--set", "design.criterion=no_sticking"],
        &problem("stribeck-unstable.toml"),
    );
    assert!(answer["worst_point"]["sliding_mode_damping"].as_f64().unwrap() < 0.0);
}

/// The linearised criterion against an independent route: the LuGre bristle
/// model simulated for 300 s, whose measured oscillation either decays or lasts.
#[test]
fn defect_16_the_sliding_mode_agrees_with_the_simulated_lugre_oscillation() {
    let mut s = spec(&text_of("lugre-1995.toml")).scenario();
    // A Stribeck velocity of 0.1 m/s makes the steady curve fall at u = 0.1 m/s.
    s.design.friction.stribeck_velocity = Some(0.1);
    Field::Duration.set(&mut s, 300.0);
    let mut seen = (0, 0);
    for c in [2.5, 2.8, 3.0, 3.6, 4.0, 5.0] {
        Field::Damping.set(&mut s, c);
        let mode = sliding_mode_damping(&s.validate().unwrap().0);
        let metrics = s.metrics().unwrap();
        assert!(!metrics.stick_slip, "c = {c}");
        assert_eq!(metrics.steady_sliding, Some(mode > 0.0), "c = {c}: mode damping {mode}");
        if mode > 0.0 {
            seen.0 += 1;
        } else {
            seen.1 += 1;
        }
    }
    assert!(seen.0 >= 2 && seen.1 >= 2, "{seen:?}");
}

#[test]
fn finding_n7_commands_on_the_nominal_design_take_a_set_of_an_enveloped_parameter() {
    let slideway = problem("guideline-slideway.toml");
    // simulate works on the nominal design: the --set is what it simulates.
    let out = stickslip()
        .arg("simulate")
        .arg(&slideway)
        .args(["--set", "friction.static_ratio=1.3", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The advisor reads the envelope, where the value would be ignored.
    stickslip()
        .arg("min-damping")
        .arg(&slideway)
        .args(["--set", "friction.static_ratio=1.3"])
        .assert()
        .code(2);
}

#[test]
fn finding_n2_a_stribeck_report_names_its_criterion_and_keeps_the_stiction_chart_to_stiction() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("stribeck-report.toml");
    std::fs::write(
        &file,
        format!(
            "{}\n[report]\nrange.system.damping_ratio = {{ from = 0.0, to = 1.5 }}\nsamples = 11\n",
            text_of("stribeck-unstable.toml")
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    stickslip()
        .arg("-q")
        .arg("report")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("makes steady sliding stable"), "{md}");
    assert!(md.contains("holds for the stiction model only"), "{md}");
    assert!(!md.contains("so the design sticks") && !md.contains("so the design is free"));
}

#[test]
fn finding_n8_a_damping_ratio_beyond_its_scale_says_at_most() {
    stickslip()
        .arg("simulate")
        .arg(problem("min-damping.toml"))
        .args(["--set", "system.damping_ratio=1e200"])
        .assert()
        .code(2)
        .stderr(common::contains("is at most 1e150"));
}

#[test]
fn finding_n5_n6_points_the_numerical_engine_cannot_resolve_are_refused_at_once_by_check_and_every_command() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("limits.toml");
    // m = 1e-12 makes ζ = 1.4e5 > 1e4, beyond the explicit slip integration.
    std::fs::write(
        &file,
        format!(
            "{}\n[sweep]\nsystem.mass = [1.0, 1e-12]\n",
            text_of("stribeck-unstable.toml")
        ),
    )
    .unwrap();
    for command in ["check", "sweep"] {
        stickslip()
            .arg(command)
            .arg(&file)
            .assert()
            .code(2)
            .stderr(common::contains("must be at most 1e4 for the numerical engine"));
    }
    std::fs::write(
        &file,
        format!(
            "{}\n[envelope]\nsystem.mass = {{ from = 1e-9, to = 1.0 }}\n[design]\ncriterion = \"no_sticking\"\n",
            text_of("stribeck-unstable.toml")
        ),
    )
    .unwrap();
    stickslip()
        .arg("min-damping")
        .arg(&file)
        .assert()
        .code(2)
        .stderr(common::contains("for the numerical engine"));
}
