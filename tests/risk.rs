//! `stickslip risk` against independent estimates written here: brute-force
//! Monte Carlo over the engines, the normal CDF at a boundary found by root
//! finding, and integrals over the stick-slip boundary by quadrature.

use std::f64::consts::{PI, SQRT_2};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use stickslip::problem::spec::ProblemSpec;
use stickslip::query::risk::answer::RiskAnswer;
use stickslip::query::risk::{Risk, Stop};
use stickslip::DamperPlacement;

use crate::common::{self, contains, stickslip};

/// `Φ(z)` by erf's series of positive terms (Abramowitz–Stegun 7.1.6), not the library's erfc.
fn phi(z: f64) -> f64 {
    if z.abs() > 30.0 {
        // Beyond 1e-197 of either tail.
        return if z > 0.0 { 1.0 } else { 0.0 };
    }
    let x = z.abs() / SQRT_2;
    let (mut term, mut sum, mut n) = (x, x, 0.0);
    while term > 1e-18 * sum {
        n += 1.0;
        term *= 2.0 * x * x / (2.0 * n + 1.0);
        sum += term;
    }
    let erf = 2.0 / PI.sqrt() * (-x * x).exp() * sum;
    if z >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// Whether the exact engine's steady cycle sticks.
fn sticks(m: f64, k: f64, zeta: f64, u: f64, mu: f64, ratio: f64) -> bool {
    let d = common::design(m, k, zeta, u, mu, ratio, DamperPlacement::Drive);
    common::simulate(&d).sticking_time.unwrap_or(0.0) > 0.0
}

/// The value in `[lo, hi]` where `sticks_at` changes, by bisection to the last bit.
fn boundary(sticks_at: impl Fn(f64) -> bool, mut lo: f64, mut hi: f64) -> f64 {
    let at_lo = sticks_at(lo);
    assert_ne!(at_lo, sticks_at(hi), "no change of verdict in [{lo}, {hi}]");
    while hi - lo > 4.0 * f64::EPSILON * hi.abs() {
        let mid = 0.5 * (lo + hi);
        if sticks_at(mid) == at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn answer(text: &str) -> RiskAnswer {
    let spec = ProblemSpec::parse(text, "test.toml", &[]).unwrap();
    Risk::from_spec(&spec).unwrap().answer().unwrap()
}

fn meet((a, b): (f64, f64), (c, d): (f64, f64)) -> bool {
    a <= d && c <= b
}

/// The sample design with `uncertainty` (the body of `[uncertainty]`) and `extra` sections.
fn sample(zeta: f64, uncertainty: &str, extra: &str) -> String {
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = {zeta}\ndrive_velocity = 0.1\n\
         [friction]\nmodel = \"stiction\"\nmu = 0.1\nstatic_ratio = 1.5\n[uncertainty]\n{uncertainty}\n{extra}"
    )
}

#[test]
fn one_normal_parameter_is_the_normal_tail_at_the_boundary() {
    let (mean, sd, zeta) = (0.1, 0.01, 0.25);
    let a = answer(&sample(
        zeta,
        &format!("friction.mu = {{ normal = {{ mean = {mean}, sd = {sd} }} }}"),
        "",
    ));
    let mu_star = boundary(|mu| sticks(1.0, 2.0, zeta, 0.1, mu, 1.5), 0.01, 1.0);
    let expected = phi(-(mu_star - mean) / sd);
    assert!((0.05..0.95).contains(&expected), "{expected}");
    assert_eq!(a.estimate.stopped, Stop::Exact);
    assert!(
        (a.estimate.probability - expected).abs() < 1e-9,
        "risk {} against Φ at the boundary μ* = {mu_star}: {expected}",
        a.estimate.probability
    );
    // Its check by direct draws agrees.
    assert_eq!(a.agrees, Some(true));
    let check = a.check.unwrap();
    assert!(
        meet(check.interval, (expected, expected)),
        "{check:?} against {expected}"
    );
}

/// A random number from a normal by Box–Muller.
fn normal(rng: &mut ChaCha8Rng, mean: f64, sd: f64) -> f64 {
    let (u, v): (f64, f64) = (rng.r#gen::<f64>().max(1e-300), rng.r#gen());
    mean + sd * (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
}

/// Wilson's interval at `z` standard errors, written here.
fn wilson_at(k: u64, n: u64, z: f64) -> (f64, f64) {
    let (p, n) = (k as f64 / n as f64, n as f64);
    let c = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / (1.0 + z * z / n);
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// Wilson's 95 % interval.
fn wilson(k: u64, n: u64) -> (f64, f64) {
    wilson_at(k, n, 1.959964)
}

#[test]
fn brute_force_monte_carlo_agrees_on_random_stiction_problems() {
    let mut rng = ChaCha8Rng::seed_from_u64(29);
    let draws = 4000;
    for case in 0..20 {
        let m: f64 = rng.gen_range(0.5..5.0);
        let k = rng.gen_range(1.0..100.0);
        let zeta = rng.gen_range(0.05..0.4);
        let u = rng.gen_range(0.02..1.0);
        let mu_mean: f64 = rng.gen_range(0.1..0.3);
        let mu_sd = mu_mean * rng.gen_range(0.05..0.3);
        let median: f64 = rng.gen_range(1.2..2.0);
        let sigma = rng.gen_range(0.05..0.2);
        let envelope = case % 4 == 3;
        let (u_lo, u_hi) = (0.5 * u, 2.0 * u);
        let mut text = format!(
            "[system]\nmass = {m}\nstiffness = {k}\ndamping_ratio = {zeta}\ndrive_velocity = {u}\n\
             [friction]\nmodel = \"stiction\"\nmu = {mu_mean}\nstatic_ratio = {median}\n\
             [uncertainty]\nseed = {case}\nfriction.mu = {{ normal = {{ mean = {mu_mean}, sd = {mu_sd} }}, truncated = {{ from = 0.01, to = 1 }} }}\n\
             friction.static_ratio = {{ lognormal = {{ median = {median}, sigma = {sigma} }}, truncated = {{ from = 1, to = 3 }} }}\n\
             "
        );
        if envelope {
            text += &format!("[envelope]\nsystem.drive_velocity = {{ from = {u_lo}, to = {u_hi} }}\n");
        }
        text += "[risk]\ntolerance = 0.05\nmax_samples = 200000\nsensitivity_samples = 64\n";
        // The brute force: draws of its own, each run by the exact engine (over a grid of the envelope).
        let speeds: Vec<f64> = if envelope {
            (0..16).map(|i| u_lo + (u_hi - u_lo) * i as f64 / 15.0).collect()
        } else {
            vec![u]
        };
        let mut failures = 0;
        for _ in 0..draws {
            let mu = loop {
                let x = normal(&mut rng, mu_mean, mu_sd);
                if (0.01..=1.0).contains(&x) {
                    break x;
                }
            };
            let ratio = loop {
                let x = normal(&mut rng, median.ln(), sigma).exp();
                if (1.0..=3.0).contains(&x) {
                    break x;
                }
            };
            failures += u64::from(speeds.iter().any(|&v| sticks(m, k, zeta, v, mu, ratio)));
        }
        // 40 comparisons: at 95 % the brute force's own interval would miss about twice by
        // chance, so it is taken at 99.9 % (3.29 standard errors); risk's stays at 95 %.
        let brute = wilson_at(failures, draws, 3.290527);
        for method in ["boundary", "draws"] {
            let a = answer(&format!("{text}method = \"{method}\"\n"));
            assert_eq!(a.method, method);
            assert!(
                meet(a.estimate.interval, brute),
                "case {case} ({method}): risk {:?} against brute force {failures}/{draws} {brute:?}\n{text}",
                a.estimate
            );
            if let Some(agrees) = a.agrees {
                assert!(agrees, "case {case}: the boundary's own check disagrees: {a:?}");
            }
        }
    }
}

/// The integral over static_ratio (lognormal, `median`, `sigma`) of the tail of μ
/// (normal, `mean`, `sd`) above the stick-slip boundary μ*(r), by the midpoint rule
/// in ln r over ±8σ; μ*(r) by bisection on the exact engine.
fn boundary_integral(zeta: f64, (mean, sd): (f64, f64), (median, sigma): (f64, f64), nodes: usize) -> f64 {
    let (lo, hi) = (median.ln() - 8.0 * sigma, median.ln() + 8.0 * sigma);
    let h = (hi - lo) / nodes as f64;
    (0..nodes)
        .map(|i| {
            let y = lo + (i as f64 + 0.5) * h;
            let r = y.exp();
            let density = (-0.5 * ((y - median.ln()) / sigma).powi(2)).exp() / (sigma * (2.0 * PI).sqrt());
            let mu_star = boundary(|mu| sticks(1.0, 2.0, zeta, 0.1, mu, r), 1e-3, 10.0);
            density * phi(-(mu_star - mean) / sd) * h
        })
        .sum()
}

#[test]
fn a_rare_event_is_reached_and_matches_the_boundary_integral() {
    let (mean, sd, median, sigma, zeta) = (0.1, 0.004, 1.5, 0.01, 0.29);
    let uncertainty = format!(
        "friction.mu = {{ normal = {{ mean = {mean}, sd = {sd} }} }}\n\
         friction.static_ratio = {{ lognormal = {{ median = {median}, sigma = {sigma} }} }}"
    );
    let a = answer(&sample(zeta, &uncertainty, "[risk]\nmax_samples = 262144\n"));
    let reference = boundary_integral(zeta, (mean, sd), (median, sigma), 400);
    assert!((1e-7..1e-5).contains(&reference), "the case is rare: {reference}");
    assert_eq!(a.estimate.stopped, Stop::Tolerance);
    assert!(
        meet(a.estimate.interval, (reference, reference)),
        "risk {:?} against the boundary integral {reference}",
        a.estimate
    );
    let (lo, hi) = a.estimate.interval;
    assert!(hi - lo <= 0.2 * a.estimate.probability * 1.0001);
    // Direct draws (2^20) find a handful at most, and agree.
    assert_eq!(a.agrees, Some(true));
}

#[test]
fn sobol_indices_and_derivatives_match_integrals_over_the_boundary() {
    // Two spreads, μ's the larger in effect; failing is common enough to apportion.
    let (mean, sd, median, sigma, zeta) = (0.1, 0.01, 1.5, 0.05, 0.25);
    let uncertainty = format!(
        "friction.mu = {{ normal = {{ mean = {mean}, sd = {sd} }} }}\n\
         friction.static_ratio = {{ lognormal = {{ median = {median}, sigma = {sigma} }} }}"
    );
    let a = answer(&sample(zeta, &uncertainty, "[risk]\ntolerance = 0.01\n"));
    let p = boundary_integral(zeta, (mean, sd), (median, sigma), 200);
    assert!(meet(a.estimate.interval, (p, p)), "{:?} against {p}", a.estimate);
    // First-order index of the ratio: Var_r(P(fail | r)) / P(1 − P), by the same quadrature.
    let (lo, hi, nodes) = (median.ln() - 8.0 * sigma, median.ln() + 8.0 * sigma, 200);
    let h = (hi - lo) / nodes as f64;
    let mut second = 0.0;
    for i in 0..nodes {
        let y = lo + (i as f64 + 0.5) * h;
        let density = (-0.5 * ((y - median.ln()) / sigma).powi(2)).exp() / (sigma * (2.0 * PI).sqrt());
        let mu_star = boundary(|mu| sticks(1.0, 2.0, zeta, 0.1, mu, y.exp()), 1e-3, 10.0);
        second += density * phi(-(mu_star - mean) / sd).powi(2) * h;
    }
    let s_ratio = (second - p * p) / (p * (1.0 - p));
    let s = &a.sensitivity;
    assert_eq!(s.sobol.len(), 2);
    let ratio = &s.sobol[1];
    assert!(
        meet(ratio.first_order_interval, (s_ratio, s_ratio)),
        "S_ratio {ratio:?} against {s_ratio}"
    );
    // For two parameters the total index of μ is 1 − S_ratio.
    let mu = &s.sobol[0];
    assert!(
        meet(mu.total_interval, (1.0 - s_ratio, 1.0 - s_ratio)),
        "S_T,mu {mu:?} against {}",
        1.0 - s_ratio
    );
    // ∂P/∂mean of μ against a central difference of the integral.
    let step = 1e-3;
    let slope = (boundary_integral(zeta, (mean + step, sd), (median, sigma), 200)
        - boundary_integral(zeta, (mean - step, sd), (median, sigma), 200))
        / (2.0 * step);
    let d = &s.derivatives[0];
    let (lo, hi) = d.mean_interval;
    let widened = (lo - 0.02 * slope.abs(), hi + 0.02 * slope.abs());
    assert!(meet(widened, (slope, slope)), "∂P/∂mean {d:?} against {slope}");
    assert!(
        d.mean > 0.0 && s.derivatives[1].mean > 0.0,
        "more friction, more sticking"
    );
}

/// A Stribeck (or LuGre) problem whose friction coefficient scatters.
fn simulated(model: &str, keys: &str) -> String {
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.15\ndrive_velocity = 0.1\n\
         [friction]\nmodel = \"{model}\"\nmu = 0.1\nstatic_ratio = 1.5\n{keys}\n\
         [design]\ncriterion = \"no_sticking\"\n\
         [uncertainty]\nfriction.static_ratio = {{ uniform = {{ from = 1.05, to = 1.6 }} }}\n\
         [risk]\nmax_samples = 400\nsensitivity_samples = 64\n"
    )
}

#[test]
fn stribeck_and_lugre_agree_with_brute_force_simulation() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (model, keys) in [
        ("stribeck", "stribeck_velocity = 0.05\n"),
        (
            "lugre",
            "stribeck_velocity = 0.05\nsigma0 = 1e4\nsigma1 = 141\nsigma2 = 0.0\n",
        ),
    ] {
        let text = simulated(model, keys);
        let a = answer(&text);
        assert_eq!((a.method, a.estimate.samples), ("draws", 400));
        // The brute force: its own uniform draws, each simulated; stuck again after the first break-away.
        let spec = ProblemSpec::parse(&text, "test.toml", &[]).unwrap();
        let draws = 200;
        let mut failures = 0;
        for _ in 0..draws {
            let ratio = rng.gen_range(1.05..1.6);
            let mut s = spec.clone();
            s.friction.static_ratio = Some(ratio);
            let metrics = s.validate().unwrap().metrics().unwrap();
            failures += u64::from(metrics.stick_count > 0);
        }
        let brute = wilson(failures, draws);
        assert!(
            meet(a.estimate.interval, brute),
            "{model}: risk {:?} against brute force {failures}/{draws} {brute:?}",
            a.estimate
        );
        assert!(
            a.estimate.probability > 0.05 && a.estimate.probability < 0.95,
            "{model}: {:?}",
            a.estimate
        );
    }
}

#[test]
fn bad_uncertainty_is_refused_naming_the_field() {
    let dir = common::tempdir().unwrap();
    let cases = [
        (
            "friction.mu = { normal = { mean = 0.1, sd = -1 } }",
            "uncertainty.friction.mu.normal.sd",
        ),
        (
            "friction.mu = { normal = { mean = 0.1, sd = 0.05 } }",
            "a draw at the 1e-12 quantiles",
        ),
        ("friction.mu = { beta = { a = 1 } }", "uncertainty.friction.mu.beta"),
        (
            "system.drive_velocity = { normal = { mean = 0.1, sd = 0.001 } }",
            "also in [envelope]",
        ),
    ];
    for (i, (body, expected)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad-{i}.toml"));
        let text = sample(
            0.2,
            body,
            "[envelope]\nsystem.drive_velocity = { from = 0.05, to = 0.2 }\n",
        );
        std::fs::write(&path, text).unwrap();
        stickslip()
            .arg("risk")
            .arg(&path)
            .assert()
            .code(2)
            .stderr(contains(*expected));
    }
    // No [uncertainty] at all.
    stickslip()
        .args(["risk", "problems/min-damping.toml"])
        .assert()
        .code(2)
        .stderr(contains("uncertainty"));
    // An override of a drawn parameter would be ignored: refused.
    stickslip()
        .args(["risk", "problems/risk-slideway.toml", "--set", "friction.mu=0.1"])
        .assert()
        .code(2)
        .stderr(contains("[uncertainty] friction.mu draws this parameter"));
}

#[test]
fn the_shipped_problem_answers_and_its_json_carries_the_interval() {
    let out = stickslip()
        .args(["risk", "problems/risk-slideway.toml", "--format", "json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let json: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let p = json["probability"].as_f64().unwrap();
    let (lo, hi) = (
        json["interval"][0].as_f64().unwrap(),
        json["interval"][1].as_f64().unwrap(),
    );
    assert!(lo <= p && p <= hi && p > 0.0 && p < 1.0, "{json}");
    assert_eq!(json["method"], "boundary");
    assert_eq!(json["agrees"], true);
    stickslip()
        .args(["check", "problems/risk-slideway.toml"])
        .assert()
        .success()
        .stdout(contains("2 parameters with a distribution"));
}

/// The slideway of `problems/risk-slideway.toml` with `[[design.vary]]` damping and stiffness,
/// the target `max_probability`, and `system` values replaced.
fn slideway(zeta: f64, stiffness: f64, seed: u64, target: f64) -> String {
    let text = std::fs::read_to_string("problems/risk-slideway.toml").unwrap();
    // The file's own [[design.vary]] entries out (up to [risk]), these in.
    let (start, end) = (text.find("[[design.vary]]").unwrap(), text.find("[risk]").unwrap());
    let text = format!("{}{}", &text[..start], &text[end..]);
    let text = text
        .replace("damping_ratio = 0.36\n", &format!("damping_ratio = {zeta}\n"))
        .replace("stiffness = 5.0e6", &format!("stiffness = {stiffness}"))
        .replace("[uncertainty]\n", &format!("[uncertainty]\nseed = {seed}\n"))
        .replace("max_probability = 1e-3 ", &format!("max_probability = {target} "));
    assert!(text.contains(&format!("damping_ratio = {zeta}\n")) && text.contains("max_probability"));
    text + "\n[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.02\nmax = 0.7\ncost = 1.0\n\
            [[design.vary]]\nparam = \"system.stiffness\"\nmin = 2.0e6\nmax = 2.0e7\ncost = 1.0\n"
}

/// The probability's estimate of a problem text by its own seed.
fn estimate(text: &str) -> stickslip::query::risk::Estimate {
    Risk::from_spec(&ProblemSpec::parse(text, "test.toml", &[]).unwrap())
        .unwrap()
        .estimate()
        .unwrap()
}

#[test]
fn a_design_for_a_target_probability_is_checked_and_no_costlier_than_a_grid() {
    let target = 1e-3;
    let spec = ProblemSpec::parse(&slideway(0.05, 5e6, 1, target), "test.toml", &[]).unwrap();
    let risk = Risk::from_spec(&spec).unwrap();
    let answer = risk.design_for(target).unwrap();
    assert_eq!(
        answer.status,
        stickslip::query::advisor::AdviceStatus::Optimal,
        "{answer:?}"
    );
    let (zeta, k) = (answer.changes[0].new, answer.changes[1].new);
    // An independent set (another seed) at the answer: its interval lies below the target.
    let at_answer = estimate(&slideway(zeta, k, 424_242, target));
    assert!(at_answer.interval.1 < target, "{at_answer:?}");
    // A grid search over the two parameters (11 × 11, log-spaced over the bounds),
    // each point judged by its own estimate: none that meets is cheaper.
    let cost = |z: f64, s: f64| (z / 0.05).ln().abs() + (s / 5e6).ln().abs();
    let answer_cost = answer.cost.unwrap();
    assert!((answer_cost - cost(zeta, k)).abs() < 1e-9);
    let nodes = |lo: f64, hi: f64| (0..11).map(move |i| lo * (hi / lo).powf(i as f64 / 10.0));
    let mut cheapest = f64::INFINITY;
    for z in nodes(0.02, 0.7) {
        for s in nodes(2e6, 2e7) {
            if cost(z, s) < cheapest && estimate(&slideway(z, s, 99, target)).interval.1 < target {
                cheapest = cost(z, s);
            }
        }
    }
    assert!(cheapest.is_finite());
    assert!(
        answer_cost <= cheapest * (1.0 + 1e-9),
        "the design costs {answer_cost}, a grid point meeting the target {cheapest}"
    );
}

#[test]
fn the_least_damping_for_a_target_probability_is_the_least() {
    let target = 1e-4;
    let spec = ProblemSpec::parse(&slideway(0.05, 5e6, 1, target), "test.toml", &[]).unwrap();
    let answer = Risk::from_spec(&spec).unwrap().min_damping_for(target).unwrap();
    assert_eq!(
        answer.status,
        stickslip::query::advisor::AdviceStatus::Optimal,
        "{answer:?}"
    );
    assert!(answer.checked.estimate.interval.1 < target);
    let zeta = answer.changes[0].new;
    assert!(estimate(&slideway(zeta, 5e6, 31, target)).interval.1 < target);
    // 2 % less damping misses the target on an independent set.
    assert!(estimate(&slideway(0.98 * zeta, 5e6, 31, target)).probability > target);
    // Through the command line: the same answer, status optimal, exit 0.
    let dir = common::tempdir().unwrap();
    let path = dir.path().join("target.toml");
    std::fs::write(&path, slideway(0.05, 5e6, 1, target)).unwrap();
    stickslip()
        .arg("min-damping")
        .arg(&path)
        .assert()
        .success()
        .stdout(contains("status         optimal"));
}

#[test]
fn the_figures_are_written_where_asked_and_nothing_on_a_refusal() {
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("figures");
    stickslip()
        .args(["risk", "problems/risk-slideway.toml", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stderr(contains("probability.svg").and(contains("boundary.svg")));
    for name in ["probability.svg", "boundary.svg"] {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{name}");
    }
    let boundary = std::fs::read_to_string(out.join("boundary.svg")).unwrap();
    assert!(boundary.contains("friction.static_ratio") && boundary.contains("draw that fails"));
    let curve = std::fs::read_to_string(out.join("probability.svg")).unwrap();
    assert!(curve.contains("target 0.001") && curve.contains("least damping for it: 0.3787"));
    // A bad problem: refused before any figure.
    let bad = dir.path().join("bad");
    stickslip()
        .args([
            "risk",
            "problems/risk-slideway.toml",
            "--set",
            "risk.tolerance=2",
            "--out",
        ])
        .arg(&bad)
        .assert()
        .code(2)
        .stderr(contains("risk.tolerance"));
    assert!(!bad.exists());
}
