//! The design advisor (`min-damping`, `design`) against independent
//! references: the brute-force simulation, dense grids over envelopes, optima
//! known in (β, ζ). Every `optimal` answer is checked over its envelope before
//! it is printed, searches hold for bounds decades wide, and an infeasible
//! answer says what would help.

use crate::common;

use common::run::{json_of, path_str, problem_file, run, spec};
use common::{brute_force, motion, problem, simulate, stickslip, Command};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use stickslip::problem::fields::Field;
use stickslip::problem::scenario::Scenario;
use stickslip::query::advisor::{AdviceStatus, Advisor};
use stickslip::query::envelope::Envelope;
use stickslip::query::margin::{margin, sliding_mode_damping};
use stickslip::query::safe_region::critical_damping_ratio;
use stickslip::DamperPlacement;

const SEED: &str = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
                    [friction]\nmu = 0.1\nstatic_ratio = 1.5\n";

/// Brute force: does the design stick again after its first slip?
fn brute_sticks(mass: f64, k: f64, zeta: f64, u: f64, mu: f64, ratio: f64) -> bool {
    let d = common::design(mass, k, zeta, u, mu, ratio, DamperPlacement::Drive);
    let period = 2.0 * std::f64::consts::PI / d.natural_frequency();
    let duration = motion(&d).freezing_time + 3.0 * period;
    !brute_force::simulate(&d, period * 2e-5, duration).sticks.is_empty()
}

#[test]
fn min_damping_agrees_with_a_brute_force_bisection_and_sits_on_the_boundary() {
    for (mu, ratio, u) in [
        (0.1, 1.5, 0.1),
        (0.2, 1.1, 0.3),
        (0.4, 1.8, 0.2),
        (0.1, 1.25, 0.05),
        (0.5, 1.4, 0.1),
    ] {
        let text = format!(
            "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.1\ndrive_velocity = {u}\n\
             [friction]\nmu = {mu}\nstatic_ratio = {ratio}\n"
        );
        let answer = Advisor::from_spec(&spec(&text)).unwrap().min_damping().unwrap();
        assert_eq!(answer.status, AdviceStatus::Optimal);
        let zeta = answer.damping_ratio;
        // Exact to 1e-9: the engine's verdict flips within ±1e-7.
        let at = |z: f64| simulate(&common::design(1.0, 2.0, z, u, mu, ratio, DamperPlacement::Drive));
        assert!(
            at(zeta - 1e-7).stick_slip,
            "ζ_min − 1e-7 must stick ({mu}, {ratio}, {u})"
        );
        assert!(
            !at(zeta + 1e-7).stick_slip,
            "ζ_min + 1e-7 must not stick ({mu}, {ratio}, {u})"
        );
        // Independent: bisection on the brute force's "sticks again".
        let (mut lo, mut hi) = (0.0, 1.0);
        while hi - lo > 2e-5 {
            let mid = 0.5 * (lo + hi);
            if brute_sticks(1.0, 2.0, mid, u, mu, ratio) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        assert!(
            zeta >= lo - 1e-6 && zeta <= hi + 1e-6,
            "({mu}, {ratio}, {u}): {zeta} not in [{lo}, {hi}]"
        );
        assert_eq!(answer.damping, zeta * 2.0 * 2f64.sqrt());
    }
}

#[test]
fn min_damping_with_a_margin_reaches_it_exactly() {
    let mut s = spec(SEED);
    s.design = Some(stickslip::problem::spec::AdvisorSpec {
        margin: Some(0.1),
        ..Default::default()
    });
    let answer = Advisor::from_spec(&s).unwrap().min_damping().unwrap();
    assert!((answer.margin - 0.1).abs() < 1e-12);
    let d = common::design(1.0, 2.0, answer.damping_ratio, 0.1, 0.1, 1.5, DamperPlacement::Drive);
    assert!((simulate(&d).velocity_margin - 0.1).abs() < 1e-12);
    // The critical damping of the same β, from the universal chart's root.
    let unsafe_answer = Advisor::from_spec(&spec(SEED)).unwrap().min_damping().unwrap();
    let beta = d.friction_drop();
    assert!((critical_damping_ratio(beta).unwrap() - unsafe_answer.damping_ratio).abs() < 1e-12);
}

#[test]
fn min_damping_says_infeasible_as_a_result() {
    let text = format!("{SEED}[design]\nmax_damping_ratio = 0.2\n");
    let answer = Advisor::from_spec(&spec(&text)).unwrap().min_damping().unwrap();
    assert_eq!(answer.status, AdviceStatus::Infeasible);
    assert_eq!(answer.damping_ratio, 0.2);
    assert!(answer.margin < 0.0);
    // Equal static and kinetic friction needs no damping at all.
    let none_needed = SEED.replace("static_ratio = 1.5", "static_ratio = 1.0");
    let answer = Advisor::from_spec(&spec(&none_needed)).unwrap().min_damping().unwrap();
    assert_eq!((answer.status, answer.damping_ratio), (AdviceStatus::Optimal, 0.0));
}

/// The lowest margin over a dense grid of an envelope of intervals.
fn grid_minimum(scenario: &Scenario, axes: &[(Field, f64, f64)], n: usize) -> f64 {
    let mut worst = f64::INFINITY;
    let total = n.pow(axes.len() as u32);
    for index in 0..total {
        let mut point = *scenario;
        let mut rest = index;
        for &(field, lo, hi) in axes {
            let i = rest % n;
            rest /= n;
            field.set(&mut point, lo + (hi - lo) * i as f64 / (n - 1) as f64);
        }
        worst = worst.min(margin(&point).unwrap());
    }
    worst
}

#[test]
fn worst_points_are_no_better_than_dense_grids() {
    let cases = [
        // Monotone axes: the worst corner is known exactly.
        (SEED.to_string(), "system.drive_velocity = { from = 0.05, to = 0.3 }\nfriction.mu = { from = 0.1, to = 0.15 }\nfriction.static_ratio = { from = 1.2, to = 1.6 }\n"),
        // A damping coefficient fixed while the stiffness varies: ζ and β both
        // fall with k, so the worst point must be searched.
        (SEED.replace("damping_ratio = 0.141", "damping = 0.3"), "system.stiffness = { from = 0.2, to = 20.0 }\nsystem.drive_velocity = { from = 0.08, to = 0.12 }\n"),
        (SEED.replace("damping_ratio = 0.141", "damping = 1.2"), "system.stiffness = { from = 0.5, to = 60.0 }\n"),
    ];
    for (base, envelope) in cases {
        let s = spec(&format!("{base}[envelope]\n{envelope}"));
        let env = Envelope::parse(s.envelope.as_ref().unwrap()).unwrap();
        let axes: Vec<(Field, f64, f64)> = env
            .axes()
            .iter()
            .map(|a| match a.extent {
                stickslip::query::envelope::Extent::Interval(lo, hi) => (a.field, lo, hi),
                _ => unreachable!(),
            })
            .collect();
        let worst = env.worst_point(&s.scenario()).unwrap();
        let grid = grid_minimum(&s.scenario(), &axes, if axes.len() == 1 { 2001 } else { 41 });
        assert!(
            worst.margin <= grid + 1e-12,
            "{envelope}: worst {} above the grid's {grid}",
            worst.margin
        );
        assert!(
            worst.margin >= grid - 0.05 * grid.abs().max(0.01),
            "{envelope}: {} far below the grid's {grid}",
            worst.margin
        );
        // The reported point is inside the envelope and has that margin.
        let mut point = s.scenario();
        for (&(field, v), &(_, lo, hi)) in worst.values.iter().zip(&axes) {
            assert!(v >= lo && v <= hi);
            field.set(&mut point, v);
        }
        assert_eq!(margin(&point).unwrap(), worst.margin);
    }
}

#[test]
fn the_margin_falls_with_beta_and_rises_with_zeta() {
    // The monotonicity the worst-point search relies on, on a dense (β, ζ) grid.
    let unit = |beta: f64, zeta: f64| {
        let text = format!(
            "[system]\nmass = 1.0\nstiffness = 1.0\ndamping_ratio = {zeta}\ndrive_velocity = 1.0\n\
             [friction]\nkinetic_force = 1.0\nstatic_force = {}\n",
            1.0 + beta
        );
        margin(&spec(&text).scenario()).unwrap()
    };
    for i in 0..60 {
        let beta = 0.1 * i as f64;
        for j in 0..99 {
            let zeta = 0.01 * j as f64;
            let m = unit(beta, zeta);
            assert!(
                unit(beta + 0.1, zeta) <= m + 1e-14,
                "M rises with β at ({beta}, {zeta})"
            );
            assert!(
                unit(beta, zeta + 0.01) >= m - 1e-14,
                "M falls with ζ at ({beta}, {zeta})"
            );
        }
    }
}

#[test]
fn design_with_one_parameter_is_its_exact_root() {
    let text = format!(
        "{SEED}[design]\nmargin = 0.05\n[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.05\nmax = 0.9\ncost = 2.0\n"
    );
    let advisor = Advisor::from_spec(&spec(&text)).unwrap();
    let answer = advisor.design().unwrap();
    let reference = Advisor::from_spec(&spec(&text)).unwrap().min_damping().unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let new = answer.changes[0].new;
    assert!(
        (new - reference.damping_ratio).abs() < 1e-9,
        "{new} vs {}",
        reference.damping_ratio
    );
    assert!((answer.cost - 2.0 * (new / 0.141).ln()).abs() < 1e-12);
    assert!(answer.margin >= 0.05 && answer.margin < 0.05 + 1e-9);
}

/// The cheapest (ζ, u) change in closed form: the margin depends on (β, ζ)
/// with β ∝ 1/u, so with log costs the optimum minimises
/// `w_ζ ln(ζ*(β)/ζ0) + w_u ln(β0/β)` over β ≤ β0 — one variable.
fn two_parameter_reference(beta0: f64, zeta0: f64, w_zeta: f64, w_u: f64, u_max_factor: f64) -> f64 {
    let cost =
        |beta: f64| w_zeta * (critical_damping_ratio(beta).unwrap() / zeta0).ln().max(0.0) + w_u * (beta0 / beta).ln();
    let beta_min = beta0 / u_max_factor;
    let n = 4000;
    let mut best = (f64::INFINITY, beta0);
    for i in 0..=n {
        let beta = beta_min * (beta0 / beta_min).powf(i as f64 / n as f64);
        if cost(beta) < best.0 {
            best = (cost(beta), beta);
        }
    }
    // Golden-section refinement around the best sample.
    let (mut a, mut b) = (best.1 / 1.01, (best.1 * 1.01).min(beta0));
    for _ in 0..100 {
        let (c, d) = (b - 0.618 * (b - a), a + 0.618 * (b - a));
        if cost(c) < cost(d) {
            b = d;
        } else {
            a = c;
        }
    }
    cost(0.5 * (a + b)).min(best.0)
}

#[test]
fn design_with_two_parameters_matches_the_optimum_known_in_beta_and_zeta() {
    for (w_zeta, w_u) in [(1.0, 1.0), (1.0, 3.0), (3.0, 1.0), (1.0, 0.3)] {
        let text = format!(
            "{SEED}[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.01\nmax = 1.0\ncost = {w_zeta}\n\
             [[design.vary]]\nparam = \"system.drive_velocity\"\nmin = 0.01\nmax = 1.0\ncost = {w_u}\n"
        );
        let advisor = Advisor::from_spec(&spec(&text)).unwrap();
        let answer = advisor.design().unwrap();
        assert_eq!(answer.status, AdviceStatus::Optimal, "w = ({w_zeta}, {w_u})");
        let beta0 = common::seed_design().friction_drop();
        let reference = two_parameter_reference(beta0, 0.141, w_zeta, w_u, 10.0);
        assert!(
            (answer.cost - reference).abs() <= 1e-6 * reference,
            "w = ({w_zeta}, {w_u}): SQP cost {} vs the (β, ζ) optimum {reference}",
            answer.cost
        );
        let best_alternative = answer
            .alternatives
            .iter()
            .filter(|a| a.status == AdviceStatus::Optimal)
            .map(|a| a.cost)
            .fold(f64::INFINITY, f64::min);
        assert!(answer.cost <= best_alternative + 1e-12);
        // Re-simulated: safe, and exactly at the boundary's safe side.
        assert!(!answer.metrics.stick_slip);
        assert!(answer.margin > 0.0 && answer.margin < 1e-8, "margin {}", answer.margin);
    }
}

#[test]
fn infeasible_bounds_are_a_result_with_the_best_margin_reachable() {
    let text = format!("{SEED}[[design.vary]]\nparam = \"system.mass\"\nmin = 0.9\nmax = 1.1\n");
    let answer = Advisor::from_spec(&spec(&text)).unwrap().design().unwrap();
    assert_eq!(answer.status, AdviceStatus::Infeasible);
    // β ∝ √m: the lightest allowed mass has the best margin.
    let lightest = common::design(0.9, 2.0, 0.141, 0.1, 0.1, 1.5, DamperPlacement::Drive);
    assert!((answer.margin - simulate(&lightest).velocity_margin).abs() < 1e-12);
    assert_eq!(answer.alternatives[0].status, AdviceStatus::Infeasible);
}

#[test]
fn the_slideway_design_is_safe_over_its_whole_envelope() {
    let s = spec(&problem_file("design-slideway.toml"));
    let advisor = Advisor::from_spec(&s).unwrap();
    let answer = advisor.design().unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    assert!(answer.cost <= answer.alternatives[0].cost + 1e-12);
    // Independent check: a dense grid over the envelope at the new design.
    let mut scenario = s.scenario();
    for c in &answer.changes {
        Field::from_path(c.param, "test").unwrap().set(&mut scenario, c.new);
    }
    let mut worst = f64::INFINITY;
    for ratio in [1.3, 1.4, 1.5] {
        let mut at_ratio = scenario;
        Field::StaticRatio.set(&mut at_ratio, ratio);
        worst = worst.min(grid_minimum(
            &at_ratio,
            &[(Field::DriveVelocity, 0.0005, 0.01), (Field::Mu, 0.07, 0.09)],
            31,
        ));
    }
    assert!(worst >= 0.1 - 1e-12, "worst margin {worst} over the envelope");
    assert!((worst - answer.margin).abs() < 1e-9);
    // The original design sticks at low feed.
    assert!(advisor.envelope().worst_point(&s.scenario()).unwrap().margin < 0.0);
}

#[test]
fn advisor_commands_print_the_documented_keys_and_reject_bad_queries() {
    let file = |name: &str| Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name);
    let json = |args: &[&str]| -> serde_json::Value {
        let out = Command::cargo_bin("stickslip").unwrap().args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let md = json(&[
        "min-damping",
        file("min-damping.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    for key in ["status", "damping_ratio", "damping", "margin", "worst_point"] {
        assert!(md.get(key).is_some(), "min-damping lacks {key}");
    }
    let d = json(&[
        "design",
        file("design-slideway.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    for key in [
        "status",
        "parameters",
        "changes",
        "cost",
        "margin",
        "worst_point",
        "alternatives",
        "metrics",
    ] {
        assert!(d.get(key).is_some(), "design lacks {key}");
    }
    assert!(d["parameters"]["system.damping_ratio"].is_number());
    let dir = common::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let cases = [
        ("[design]\nmargin = 1.5\n", "error: design.margin = 1.5: must be a number from 0 to 1 (the velocity margin v_min/u)\n"),
        ("[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.0\nmax = 1.0\n", "error: design.vary[1].min = 0: must be a number > 0 with cost_model = \"log\" (or use cost_model = \"linear\")\n"),
        ("[[design.vary]]\nparam = \"system.mass\"\nmin = 2.0\nmax = 1.0\n", "error: design.vary[1].max = 1: must be a finite number > min = 2\n"),
        ("[[design.vary]]\nparam = \"system.mass\"\nmin = 0.5\nmax = 1.0\ncost = -1\n", "error: design.vary[1].cost = -1: must be a finite number > 0\n"),
        ("[envelope]\nsystem.drive_velocity = { from = 0.2, to = 0.1 }\n", "error: envelope.system.drive_velocity.to = 0.1: must be a number ≥ from = 0.2\n"),
        ("[envelope]\nsystem.drive_velocity = { from = -0.1, to = 0.1 }\n", "error: envelope corner: system.drive_velocity = -0.1: must be a finite number > 0 (m/s)\n"),
        ("[envelope]\nfriction.mu = [0.1]\n[[design.vary]]\nparam = \"friction.mu\"\nmin = 0.05\nmax = 0.2\n", "error: design.vary[1].param = friction.mu: must be a parameter that is not also in [envelope]\n"),
    ];
    for (extra, message) in cases {
        std::fs::write(&bad, format!("{SEED}{extra}")).unwrap();
        let command = if extra.contains("vary") {
            "design"
        } else {
            "min-damping"
        };
        Command::cargo_bin("stickslip")
            .unwrap()
            .arg(command)
            .arg(&bad)
            .assert()
            .code(2)
            // A bad value names the file it came from.
            .stderr(message.replacen("error: ", &format!("error: {}: ", bad.display()), 1));
    }
}

#[test]
fn the_margin_gradient_in_log_parameters_matches_the_beta_zeta_chain_rule() {
    // M depends on (β, ζ) only, with β ∝ μ (r − 1) √(m/k) / u and ζ fixed as a
    // ratio: so ∂M/∂ln m = −∂M/∂ln k = ½ ∂M/∂ln μ = −½ ∂M/∂ln u, and
    // ∂M/∂ln r = r/(r − 1) · ∂M/∂ln μ. Each derivative is also checked against
    // a wide-step Richardson estimate along its own parameter.
    let s = spec(SEED).scenario();
    let fields = [
        Field::Mass,
        Field::Stiffness,
        Field::Mu,
        Field::DriveVelocity,
        Field::StaticRatio,
        Field::DampingRatio,
    ];
    let (m, g) = stickslip::query::margin::log_gradient(&s, &fields).unwrap();
    assert!((m - simulate(&common::seed_design()).velocity_margin).abs() < 1e-15);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs());
    assert!(close(g[0], -g[1]) && close(g[2], 2.0 * g[0]) && close(g[3], -g[2]));
    assert!(close(g[4], 1.5 / 0.5 * g[2]));
    assert!(g[0] < 0.0 && g[5] > 0.0, "heavier is worse, more damping is better");
    for (i, field) in fields.iter().enumerate() {
        let at = |h: f64| {
            let mut p = s;
            let (design, _) = p.validate().unwrap();
            field.set(&mut p, field.value_in(&design, 0.0) * h.exp());
            margin(&p).unwrap()
        };
        let (d1, d2) = ((at(1e-3) - at(-1e-3)) / 2e-3, (at(5e-4) - at(-5e-4)) / 1e-3);
        let richardson = (4.0 * d2 - d1) / 3.0;
        assert!(
            (g[i] - richardson).abs() <= 1e-6 * g[i].abs().max(1e-9),
            "{field}: {} vs {richardson}",
            g[i]
        );
    }
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, stdout, stderr) = run(args);
    assert_eq!(code, 0, "{stderr}");
    serde_json::from_str(&stdout).unwrap()
}

/// The velocity margin `simulate` reports for `file` with `sets`.
fn simulated_margin(file: &str, sets: &[String]) -> f64 {
    let mut args = vec!["simulate", file, "--format", "json"];
    for s in sets {
        args.extend(["--set", s.as_str()]);
    }
    json(&args)["velocity_margin"].as_f64().unwrap()
}

/// The value of a dotted path in a TOML file.
fn toml_value(file: &Path, path: &str) -> f64 {
    let table: toml::Table = std::fs::read_to_string(file).unwrap().parse().unwrap();
    let (section, key) = path.split_once('.').unwrap();
    let v = &table[section][key];
    v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap()
}

#[test]
fn design_leaves_unchanged_parameters_out_of_changes_and_prints_them_exactly() {
    let file = problem("design-slideway.toml");
    let answer = json(&["design", path_str(&file), "--format", "json"]);
    let unchanged: Vec<&str> = answer["unchanged"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(!unchanged.is_empty(), "the slideway keeps some parameters: {answer}");
    for change in answer["changes"].as_array().unwrap() {
        assert_ne!(change["old"], change["new"], "a change that changes nothing: {change}");
        assert!(!unchanged.contains(&change["param"].as_str().unwrap()));
    }
    // Unchanged values are the file's, exactly.
    for param in &unchanged {
        assert_eq!(
            answer["parameters"][param].as_f64().unwrap(),
            toml_value(&file, param),
            "{param}"
        );
    }
    let (_, table, _) = run(&["design", path_str(&file)]);
    let changes = table.split("changes:\n").nth(1).unwrap().split("\n\n").next().unwrap();
    assert!(
        !changes.contains("(+0.00%)") && !changes.contains("(-0.00%)"),
        "{changes}"
    );
    let listed = changes
        .split("(unchanged: ")
        .nth(1)
        .unwrap()
        .trim_end()
        .trim_end_matches(')');
    for item in listed.split(", ") {
        let (param, value) = item.split_once(" = ").unwrap();
        assert!(unchanged.contains(&param), "{item}");
        assert_eq!(value.parse::<f64>().unwrap(), toml_value(&file, param), "{item}");
        for line in changes.lines().filter(|l| l.contains('→')) {
            assert!(!line.contains(param), "{param} among the changes: {line}");
        }
    }
}

/// The lowest velocity margin `simulate` finds over a grid of the slideway's
/// envelope (5 values per interval, the listed ratios) with `change` applied.
fn slideway_envelope_margin(change: &str) -> f64 {
    let file = problem("design-slideway.toml");
    let spread = |lo: f64, hi: f64| (0..5).map(move |i| lo + (hi - lo) * i as f64 / 4.0);
    let mut lowest = f64::INFINITY;
    for u in spread(0.0005, 0.01) {
        for mu in spread(0.07, 0.09) {
            for ratio in [1.3, 1.4, 1.5] {
                let sets = [
                    change.to_string(),
                    format!("system.drive_velocity={u:?}"),
                    format!("friction.mu={mu:?}"),
                    format!("friction.static_ratio={ratio:?}"),
                ];
                lowest = lowest.min(simulated_margin(path_str(&file), &sets));
            }
        }
    }
    lowest
}

#[test]
fn an_alternative_that_reaches_its_bound_reports_the_bound_exactly() {
    // The slideway's mass and stiffness alone are not enough within their bounds: each ends at
    // the bound written in the file, to the last digit (exp(ln max) need not give max back).
    let file = common::problem("design-slideway.toml");
    let answer = json(&["design", path_str(&file), "--format", "json"]);
    let text = std::fs::read_to_string(&file).unwrap();
    let spec: toml::Table = text.parse().unwrap();
    let bound = |param: &str, key: &str| -> f64 {
        let vary = spec["design"]["vary"].as_array().unwrap();
        let entry = vary.iter().find(|v| v["param"].as_str() == Some(param)).unwrap();
        entry[key].as_float().unwrap()
    };
    let mut seen = 0;
    for alternative in answer["alternatives"].as_array().unwrap() {
        let param = alternative["param"].as_str().unwrap();
        if alternative["status"] == "infeasible" {
            let new = alternative["new"].as_f64().unwrap();
            let (min, max) = (bound(param, "min"), bound(param, "max"));
            assert!(new == min || new == max, "{param}: {new} is not exactly {min} or {max}");
            seen += 1;
        }
    }
    assert_eq!(seen, 2, "{answer}");
}

#[test]
fn design_alternatives_are_feasible_first_and_the_first_is_feasible_by_simulation() {
    let file = problem("design-slideway.toml");
    let answer = json(&["design", path_str(&file), "--format", "json"]);
    let alternatives = answer["alternatives"].as_array().unwrap();
    let feasible: Vec<bool> = alternatives.iter().map(|a| a["status"] == "optimal").collect();
    let first_infeasible = feasible.iter().position(|f| !f).unwrap_or(feasible.len());
    assert!(
        feasible[first_infeasible..].iter().all(|f| !f),
        "a feasible alternative after an infeasible one: {feasible:?}"
    );
    assert!(
        first_infeasible > 0 && first_infeasible < feasible.len(),
        "{feasible:?}"
    );
    // Within each group, cheapest first.
    let costs: Vec<f64> = alternatives.iter().map(|a| a["cost"].as_f64().unwrap()).collect();
    for group in [&costs[..first_infeasible], &costs[first_infeasible..]] {
        assert!(group.windows(2).all(|w| w[0] <= w[1]), "{costs:?}");
    }
    // The first meets the margin of 0.1 everywhere on the envelope, by simulation;
    // an infeasible one misses it somewhere.
    let change = |a: &serde_json::Value| format!("{}={:?}", a["param"].as_str().unwrap(), a["new"].as_f64().unwrap());
    let required = 0.1;
    let first = slideway_envelope_margin(&change(&alternatives[0]));
    assert!(first >= required - 1e-9, "first alternative's margin {first}");
    assert!(alternatives[0]["margin"].as_f64().unwrap() >= required - 1e-12);
    let infeasible = slideway_envelope_margin(&change(&alternatives[first_infeasible]));
    assert!(infeasible < required, "an infeasible alternative reaches {infeasible}");
    let reported = alternatives[first_infeasible]["margin"].as_f64().unwrap();
    assert!(reported < required && (infeasible - reported).abs() <= 1e-6 * reported.abs().max(1.0));
    let (_, table, _) = run(&["design", path_str(&file)]);
    assert!(table.contains("one-parameter alternatives, feasible ones first, each group cheapest first:"));
}

/// The number after `marker` in `text`.
fn number_after(text: &str, marker: &str) -> f64 {
    let rest = text
        .split(marker)
        .nth(1)
        .unwrap_or_else(|| panic!("no {marker:?} in {text}"));
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.e".contains(c)))
        .unwrap_or(rest.len());
    rest[..end].parse().unwrap()
}

#[test]
fn an_infeasible_min_damping_says_what_would_help() {
    let file = problem("min-damping.toml");
    let f = path_str(&file);
    let (code, table, _) = run(&["min-damping", f, "--set", "design.max_damping_ratio=0.1"]);
    assert_eq!(code, 0);
    assert!(
        table.contains("no damping within the bound meets the requirement"),
        "{table}"
    );
    // The margin reached at the bound, against simulate at the bound.
    let reached = number_after(&table, "at design.max_damping_ratio = 0.1 the worst-case margin is ");
    let simulated = simulated_margin(f, &["system.damping_ratio=0.1".into()]);
    assert!(
        (reached - simulated).abs() <= 1e-6 * simulated.abs(),
        "{reached} vs {simulated}"
    );
    assert!(reached < 0.0);
    // The bound that would do: met there, not met just below it, and a checked answer with it.
    let raise = number_after(&table, "raise design.max_damping_ratio to at least ");
    assert!(simulated_margin(f, &[format!("system.damping_ratio={raise:?}")]) > 0.0);
    assert!(simulated_margin(f, &[format!("system.damping_ratio={:?}", raise * (1.0 - 1e-5))]) <= 0.0);
    let bound = format!("design.max_damping_ratio={raise:?}");
    let answer = json(&["min-damping", f, "--set", &bound, "--format", "json"]);
    assert_eq!(answer["status"], "optimal", "{answer}");
    let hint = json(&[
        "min-damping",
        f,
        "--set",
        "design.max_damping_ratio=0.1",
        "--format",
        "json",
    ]);
    assert_eq!(hint["max_damping_ratio"], 0.1);
    assert!((hint["would_meet_at_damping_ratio"].as_f64().unwrap() - raise).abs() <= 1e-6 * raise);
    // A stricter requirement moves the bound that would do, and the margin stays the one at the bound.
    let (_, strict, _) = run(&[
        "min-damping",
        f,
        "--set",
        "design.max_damping_ratio=0.1",
        "--margin",
        "0.5",
    ]);
    assert!((number_after(&strict, "the worst-case margin is ") - simulated).abs() <= 1e-6 * simulated.abs());
    assert!(strict.contains("(required ≥ 0.5)"), "{strict}");
    let stricter = number_after(&strict, "raise design.max_damping_ratio to at least ");
    assert!(stricter > raise);
    assert!(simulated_margin(f, &[format!("system.damping_ratio={stricter:?}")]) >= 0.5);
}

#[test]
fn an_infeasible_numerical_min_damping_names_the_bound_without_a_search_past_it() {
    // Stribeck's default criterion (steady sliding) is out of reach within ζ ≤ 1 here; a search
    // past the bound would cost a whole query of the numerical engine, so the hint says what to
    // raise without claiming a value, and JSON says it was not searched.
    let f = path_str(&common::problem("stribeck-unstable.toml")).to_string();
    let (code, table, _) = run(&["min-damping", &f]);
    assert_eq!(code, 0);
    assert!(
        table.contains("no damping within the bound meets the requirement"),
        "{table}"
    );
    assert!(
        table.contains("at design.max_damping_ratio = 1 the worst-case margin is"),
        "{table}"
    );
    assert!(
        table.contains("raise design.max_damping_ratio (--set design.max_damping_ratio=…)"),
        "{table}"
    );
    assert!(!table.contains("no damping ratio up to"), "{table}");
    let answer = json(&["min-damping", &f, "--format", "json"]);
    assert_eq!(answer["status"], "infeasible");
    assert_eq!(answer["would_meet_searched"], false);
    assert!(answer["would_meet_at_damping_ratio"].is_null());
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
        problem_file("stribeck-unstable.toml")
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_stribeck_envelopes_least_damping_is_not_optimal_where_the_block_still_sticks() {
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
fn the_stiction_model_keeps_its_exact_worst_point_and_is_checked_the_same_way() {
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
fn every_optimal_min_damping_answer_is_free_of_stick_slip_over_its_envelope() {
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
fn min_damping_holds_its_precision_for_any_bound() {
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
fn a_flat_margin_gives_the_least_damping_not_the_bound() {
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
fn design_alternatives_hold_for_bounds_decades_wide() {
    let reference = json_of(&["design"], &problem("design-slideway.toml"));
    let cost = reference["cost"].as_f64().unwrap();
    let dir = common::tempdir().unwrap();
    for cost_model in ["log", "linear"] {
        let wide = problem_file("design-slideway.toml").replacen(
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
fn design_with_large_costs_scales_its_subproblems() {
    let reference = json_of(&["design"], &problem("design-slideway.toml"));
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("costly.toml");
    let costly = problem_file("design-slideway.toml")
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
        problem_file("min-damping.toml")
    );
    std::fs::write(&file, single).unwrap();
    let answer = json_of(&["design"], &file);
    assert_eq!(answer["status"], "optimal");
    let z = answer["parameters"]["system.damping_ratio"].as_f64().unwrap();
    assert!((z - 0.2472037545).abs() < 1e-8, "ζ = {z}");
}

#[test]
fn a_vary_whose_partner_is_held_in_the_envelope_is_refused() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("pair.toml");
    let text = format!(
        "{}[envelope]\nsystem.damping = [0.5, 0.7]\n[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.05\nmax = 1.0\n",
        problem_file("min-damping.toml")
    );
    std::fs::write(&file, text).unwrap();
    stickslip().arg("design").arg(&file).assert().code(2).stderr(format!(
        "error: {}: design.vary[1].param = system.damping_ratio: must be a parameter whose other form \
         (system.damping) is not in [envelope]\n",
        file.display()
    ));
}

/// The same for `design`: an `optimal` change of damping and stiffness is free
/// of sticking at 100 random points of its envelope.
#[test]
fn every_optimal_design_is_free_of_stick_slip_over_its_envelope() {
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
fn a_damping_ratio_held_over_a_mass_envelope_says_its_coefficient_is_nominal_only() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("mass.toml");
    std::fs::write(
        &file,
        format!(
            "{}[envelope]\nsystem.mass = {{ from = 0.5, to = 5.0 }}\n",
            problem_file("min-damping.toml")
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
fn min_damping_refuses_the_damping_in_its_envelope() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("clash.toml");
    for axis in [
        "system.damping = { from = 0.1, to = 0.5 }",
        "system.damping_ratio = [0.1, 0.2]",
    ] {
        std::fs::write(
            &file,
            format!("{}[envelope]\n{axis}\n", problem_file("min-damping.toml")),
        )
        .unwrap();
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
fn a_margin_not_monotone_in_the_damping_still_gets_a_verified_answer() {
    // A sharp Stribeck curve whose sticking band moves to higher u as c grows:
    // the search's answers fail their check round after round, and the check
    // itself then decides by bisection.
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("band.toml");
    std::fs::write(
        &file,
        format!(
            "{}\n[envelope]\nsystem.drive_velocity = {{ from = 0.001, to = 1.0 }}\n[design]\ncriterion = \"no_sticking\"\nmax_damping_ratio = 30\n",
            problem_file("stribeck-unstable.toml")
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
fn a_damping_ratio_beyond_its_scale_says_at_most() {
    stickslip()
        .arg("simulate")
        .arg(problem("min-damping.toml"))
        .args(["--set", "system.damping_ratio=1e200"])
        .assert()
        .code(2)
        .stderr(common::contains("is at most 1e150"));
}

#[test]
fn design_lists_only_parameters_that_change() {
    let run = |format: &str| -> String {
        let out = stickslip()
            .arg("design")
            .arg(problem("design-slideway.toml"))
            .args(["--format", format])
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let table = run("table");
    assert!(!table.contains("+0.00%") && !table.contains("-0.00%"), "{table}");
    assert!(
        table.contains("(unchanged: system.stiffness = 5000000, system.mass = 250)"),
        "{table}"
    );
    let json: serde_json::Value = serde_json::from_str(&run("json")).unwrap();
    let changes = json["changes"].as_array().unwrap();
    assert_eq!(changes.len(), 1, "{json}");
    assert_eq!(changes[0]["param"], "system.damping_ratio");
    assert_eq!(
        json["unchanged"],
        serde_json::json!(["system.stiffness", "system.mass"])
    );
    // The CSV keeps a row per varied parameter (its alternative is on it), with the exact old value.
    let csv = run("csv");
    assert!(csv.contains("\nsystem.mass,250,250,0,0,"), "{csv}");
    assert!(csv.contains("\nsystem.stiffness,5000000,5000000,0,0,"), "{csv}");
}
