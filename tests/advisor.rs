//! The design advisor against independent references: the brute-force
//! simulation, dense grids over envelopes, and optima known in (β, ζ).

use crate::common;

use std::path::Path;

use common::brute_force;
use common::Command;
use common::{motion, simulate};
use stickslip::problem::fields::Field;
use stickslip::problem::scenario::Scenario;
use stickslip::query::advisor::{AdviceStatus, Advisor};
use stickslip::query::envelope::Envelope;
use stickslip::query::margin::margin;
use stickslip::query::safe_region::{axis_range, boundary_2d, critical_damping_ratio, safe_intervals};
use stickslip::{DamperPlacement, ProblemSpec};

fn spec(text: &str) -> ProblemSpec {
    ProblemSpec::parse(text, "test", &[]).unwrap()
}

const SEED: &str = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
                    [friction]\nmu = 0.1\nstatic_ratio = 1.5\n";

fn problem_file(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name)).unwrap()
}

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
fn safe_region_boundaries_lie_on_zero_margin() {
    let s = spec(&problem_file("safe-region.toml"));
    let x = axis_range(&s, "friction.static_ratio", "--x").unwrap();
    let y = axis_range(&s, "system.damping_ratio", "--y").unwrap();
    let region = boundary_2d(&s.scenario(), x, y, 0.0);
    assert_eq!(region.branches.len(), 1);
    for &(xv, yv) in &region.branches[0] {
        let mut p = s.scenario();
        x.field.set(&mut p, xv);
        y.field.set(&mut p, yv);
        assert!(
            margin(&p).unwrap().abs() < 1e-9,
            "M({xv}, {yv}) = {}",
            margin(&p).unwrap()
        );
    }
    let u = axis_range(&s, "system.drive_velocity", "--x").unwrap();
    let intervals = safe_intervals(&s.scenario(), &u, 0.0).unwrap();
    assert_eq!(intervals.len(), 1);
    let (from, to) = intervals[0];
    assert_eq!(to, 1.0);
    let mut edge = s.scenario();
    Field::DriveVelocity.set(&mut edge, from);
    assert!(margin(&edge).unwrap().abs() < 1e-9);
    // ζ*(β) is universal: designs with the same β share it.
    let beta = common::seed_design().friction_drop();
    // β ∝ √(m/k)/u: m = 4, k = 0.5 (4 × √(m/k)) at 4 × the speed.
    let scaled = common::design(
        4.0,
        0.5,
        critical_damping_ratio(beta).unwrap(),
        0.4,
        0.1,
        1.5,
        DamperPlacement::Ground,
    );
    assert!((scaled.friction_drop() - beta).abs() < 1e-12 * beta);
    assert!(simulate(&scaled).velocity_margin.abs() < 1e-9);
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
