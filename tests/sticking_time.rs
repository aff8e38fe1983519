//! Sticking time as a requirement and as the objective (issue 17): the floor
//! `ΔF/(k u)` as the limit of the sticking time below the stick-slip boundary
//! with the `√(ζ* − ζ)` law, `max_sticking_time` answers re-simulated over
//! the envelope, `objective = "sticking_time"` against dense grid searches,
//! the least-bad design, and the floor in the guideline report.

use crate::common;

use common::{problem, stickslip};
use stickslip::query::advisor::sticking::Branch;
use stickslip::query::advisor::{AdviceStatus, Advisor};
use stickslip::{DamperPlacement, ProblemSpec};

const G: f64 = 9.81;

/// The steady sticking time of a stiction design by the exact engine (0 without stick-slip).
fn stick(m: f64, k: f64, zeta: f64, u: f64, mu: f64, ratio: f64, damper: DamperPlacement) -> f64 {
    let d = common::design(m, k, zeta, u, mu, ratio, damper);
    common::motion(&d).steady_cycle().map_or(0.0, |c| c.sticking_time)
}

/// The least damping ratio without stick-slip, by bisection on the exact engine's verdict.
fn boundary(m: f64, k: f64, u: f64, mu: f64, ratio: f64, damper: DamperPlacement) -> f64 {
    let (mut a, mut b) = (0.0, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if stick(m, k, mid, u, mu, ratio, damper) > 0.0 {
            a = mid;
        } else {
            b = mid;
        }
    }
    a
}

fn spec(name: &str) -> ProblemSpec {
    let text = std::fs::read_to_string(problem(name)).unwrap();
    ProblemSpec::parse(&text, name, &[]).unwrap()
}

#[test]
fn the_floor_is_the_limit_below_the_boundary_with_the_square_root_law() {
    let designs = [
        (1.0, 2.0, 0.1, 0.1, 1.5, DamperPlacement::Drive),
        (2.0, 50.0, 0.05, 0.3, 1.2, DamperPlacement::Ground),
        (0.5, 10.0, 0.2, 0.2, 2.0, DamperPlacement::Drive),
        (250.0, 5e6, 0.0005, 0.09, 1.5, DamperPlacement::Drive),
    ];
    for (i, &(m, k, u, mu, ratio, damper)) in designs.iter().enumerate() {
        let floor = mu * m * G * (ratio - 1.0) / (k * u);
        let at = |zeta: f64| stick(m, k, zeta, u, mu, ratio, damper);
        // From 2ΔF/(k u) without damping.
        assert!(
            (at(0.0) / (2.0 * floor) - 1.0).abs() < 1e-9,
            "design {i}: t(0) = {}",
            at(0.0)
        );
        let z = boundary(m, k, u, mu, ratio, damper);
        assert_eq!(at(z * (1.0 + 1e-9)), 0.0, "design {i}: stick-slip above ζ*");
        let excess: Vec<f64> = [1e-4, 1e-6, 1e-8].iter().map(|&d| at(z - d) - floor).collect();
        assert!(excess.iter().all(|&e| e > 0.0), "design {i}: {excess:?}");
        // √ law: a hundred times closer, ten times smaller.
        assert!(
            (excess[0] / excess[1] / 10.0 - 1.0).abs() < 0.02,
            "design {i}: {excess:?}"
        );
        assert!(
            (excess[1] / excess[2] / 10.0 - 1.0).abs() < 0.002,
            "design {i}: {excess:?}"
        );
        assert!(excess[2] < 1e-3 * floor, "design {i}: {excess:?} against {floor}");
        if i == 0 {
            // The sample: ζ* = 0.24720375, 2.452655 s there, 0.0231, 0.00230, 0.000230 s.
            assert!((z - 0.24720375).abs() < 5e-9, "{z}");
            assert!((floor - 2.4525).abs() < 1e-12);
            assert!((at(0.24720375) - 2.452655).abs() < 5e-7, "{}", at(0.24720375));
            assert!((excess[0] - 0.0231).abs() < 5e-5, "{}", excess[0]);
            assert!((excess[1] - 0.00230).abs() < 5e-6, "{}", excess[1]);
            assert!((excess[2] - 0.000230).abs() < 5e-7, "{}", excess[2]);
        }
    }
    // The exact sticking time agrees with a brute-force simulation near the boundary.
    let d = common::design(1.0, 2.0, 0.24, 0.1, 0.1, 1.5, DamperPlacement::Drive);
    let (_, brute) = common::brute_force::simulate(&d, 1e-5, 60.0).last_cycle().unwrap();
    let exact = stick(1.0, 2.0, 0.24, 0.1, 0.1, 1.5, DamperPlacement::Drive);
    assert!((brute - exact).abs() < 1e-3, "{brute} vs {exact}");
}

#[test]
fn min_damping_with_a_limit_is_the_root_of_the_sticking_time_or_the_boundary() {
    let seed = |limit: f64| {
        let mut s = spec("min-damping.toml");
        s.design.as_mut().unwrap().max_sticking_time = Some(limit);
        Advisor::from_spec(&s).unwrap().min_damping().unwrap()
    };
    let at = |zeta: f64| stick(1.0, 2.0, zeta, 0.1, 0.1, 1.5, DamperPlacement::Drive);
    // Above the floor: the least ζ whose stick is at most 2.5 s.
    let answer = seed(2.5);
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let z = answer.damping_ratio;
    assert!(at(z) <= 2.5 + 1e-12 && at(z * (1.0 - 1e-9)) > 2.5, "{z}: {}", at(z));
    let sticking = answer.sticking.as_ref().unwrap();
    assert_eq!(sticking.branch, Branch::Tolerable);
    assert!((sticking.sticking_time - at(z)).abs() < 1e-12);
    assert!((sticking.floor - 2.4525).abs() < 1e-12 && !sticking.below_floor);
    // Below the floor: the no-stick boundary, and why.
    let below = seed(2.0);
    let plain = Advisor::from_spec(&spec("min-damping.toml"))
        .unwrap()
        .min_damping()
        .unwrap();
    assert_eq!(below.status, AdviceStatus::Optimal);
    assert!((below.damping_ratio - plain.damping_ratio).abs() < 1e-12);
    assert!((below.damping_ratio - boundary(1.0, 2.0, 0.1, 0.1, 1.5, DamperPlacement::Drive)).abs() < 1e-9);
    let s = below.sticking.as_ref().unwrap();
    assert!(s.below_floor && s.branch == Branch::NoStickSlip && s.sticking_time == 0.0);
    // The plain answer states the floor too.
    assert!((plain.sticking.as_ref().unwrap().floor - 2.4525).abs() < 1e-12);
}

/// The worst-case sticking time of the tolerable-stick slideway at (ζ, k), on
/// an envelope grid of its own (ends included).
fn slideway_worst(zeta: f64, k: f64) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..9 {
        let u = 0.0005 + (0.01 - 0.0005) * i as f64 / 8.0;
        for j in 0..5 {
            let mu = 0.07 + 0.02 * j as f64 / 4.0;
            for ratio in [1.3, 1.4, 1.5] {
                worst = worst.max(stick(250.0, k, zeta, u, mu, ratio, DamperPlacement::Drive));
            }
        }
    }
    worst
}

fn slideway_cost(zeta: f64, k: f64) -> f64 {
    (zeta / 0.05).ln().abs() + 3.0 * (k / 5e6).ln().abs()
}

fn parameter(answer: &stickslip::query::advisor::design::DesignAnswer, path: &str) -> f64 {
    answer.parameters.iter().find(|(p, _)| *p == path).unwrap().1
}

#[test]
fn min_damping_with_a_limit_is_re_simulated_over_the_envelope() {
    let answer = Advisor::from_spec(&spec("tolerable-stick.toml"))
        .unwrap()
        .min_damping()
        .unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let z = answer.damping_ratio;
    assert!(slideway_worst(z, 5e6) <= 0.05 + 1e-12, "{}", slideway_worst(z, 5e6));
    assert!(slideway_worst(z * (1.0 - 1e-7), 5e6) > 0.05);
    let s = answer.sticking.unwrap();
    assert_eq!(s.branch, Branch::Tolerable);
    // ΔF/(k u) at the slowest feed, the largest friction and F_s/F_c.
    assert!(
        (s.floor - 0.09 * 250.0 * G * 0.5 / (5e6 * 0.0005)).abs() < 1e-12,
        "{}",
        s.floor
    );
}

#[test]
fn design_with_a_limit_is_re_simulated_and_no_costlier_than_a_dense_grid() {
    let answer = Advisor::from_spec(&spec("tolerable-stick.toml"))
        .unwrap()
        .design()
        .unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let (zeta, k) = (
        parameter(&answer, "system.damping_ratio"),
        parameter(&answer, "system.stiffness"),
    );
    let w = slideway_worst(zeta, k);
    assert!(w <= 0.05 + 1e-12, "{w}");
    let s = answer.sticking.as_ref().unwrap();
    assert_eq!(s.branch, Branch::Tolerable);
    assert!((s.sticking_time - w).abs() < 1e-9, "{} vs {w}", s.sticking_time);
    assert!((answer.cost - slideway_cost(zeta, k)).abs() < 1e-9);
    // The cheapest point of a log grid over the bounds that keeps every stick ≤ 0.05 s.
    let n = 61;
    let mut best = f64::INFINITY;
    for i in 0..n {
        let z = 0.02 * (0.25f64 / 0.02).powf(i as f64 / (n - 1) as f64);
        for j in 0..n {
            let kk = 2e6 * (1e7f64 / 2e6).powf(j as f64 / (n - 1) as f64);
            if slideway_worst(z, kk) <= 0.05 {
                best = best.min(slideway_cost(z, kk));
            }
        }
    }
    // The cost of one grid cell.
    let step = (0.25f64 / 0.02).ln() / (n - 1) as f64 + 3.0 * (5.0f64).ln() / (n - 1) as f64;
    assert!(answer.cost <= best + 1e-9, "{} vs grid {best}", answer.cost);
    assert!(answer.cost >= best - step, "{} vs grid {best}", answer.cost);
}

/// The design of least worst-case sticking time within a budget: on the
/// budget's boundary, compared with a scan along it and a grid over the box.
#[test]
fn objective_sticking_time_equals_a_dense_grid_search() {
    let mut s = spec("tolerable-stick.toml");
    let section = s.design.as_mut().unwrap();
    section.max_sticking_time = None;
    section.objective = Some("sticking_time".into());
    section.budget = Some(2.0);
    let answer = Advisor::from_spec(&s).unwrap().design().unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let (zeta, k) = (
        parameter(&answer, "system.damping_ratio"),
        parameter(&answer, "system.stiffness"),
    );
    let sticking = answer.sticking.as_ref().unwrap();
    let w = slideway_worst(zeta, k);
    assert!(
        (sticking.sticking_time - w).abs() < 1e-9 * w,
        "{} vs {w}",
        sticking.sticking_time
    );
    assert!(answer.cost <= 2.0 + 1e-9);
    // A grid over the box, within the budget.
    let n = 81;
    let mut grid = f64::INFINITY;
    for i in 0..n {
        let z = 0.02 * (0.25f64 / 0.02).powf(i as f64 / (n - 1) as f64);
        for j in 0..n {
            let kk = 2e6 * (1e7f64 / 2e6).powf(j as f64 / (n - 1) as f64);
            if slideway_cost(z, kk) <= 2.0 {
                grid = grid.min(slideway_worst(z, kk));
            }
        }
    }
    assert!(w <= grid * (1.0 + 1e-9), "{w} vs grid {grid}");
    // A dense scan along the budget's boundary (ζ ≥ 0.05, k ≥ 5e6 spend it).
    let mut along = f64::INFINITY;
    for i in 0..=4000 {
        let z = 0.05 * (0.25f64 / 0.05).powf(i as f64 / 4000.0);
        let kk = 5e6 * ((2.0 - (z / 0.05).ln()) / 3.0).exp();
        if kk <= 1e7 {
            along = along.min(slideway_worst(z, kk));
        }
    }
    assert!((w - along).abs() <= 1e-4 * along, "{w} vs scan {along}");
    // Without a budget the corner of the box, and removal stays infeasible there.
    s.design.as_mut().unwrap().budget = None;
    let corner = Advisor::from_spec(&s).unwrap().design().unwrap();
    let wc = corner.sticking.as_ref().unwrap().sticking_time;
    assert!((wc - slideway_worst(0.25, 1e7)).abs() < 1e-9 * wc && wc > 0.0, "{wc}");
}

#[test]
fn objective_sticking_time_removes_stick_slip_when_the_bounds_allow() {
    let plain = Advisor::from_spec(&spec("design-slideway.toml"))
        .unwrap()
        .design()
        .unwrap();
    let mut s = spec("design-slideway.toml");
    s.design.as_mut().unwrap().objective = Some("sticking_time".into());
    let answer = Advisor::from_spec(&s).unwrap().design().unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let sticking = answer.sticking.as_ref().unwrap();
    assert_eq!((sticking.sticking_time, sticking.branch), (0.0, Branch::NoStickSlip));
    assert_eq!(answer.cost, plain.cost);
    // A budget below the removal's cost: the least-bad design within it.
    s.design.as_mut().unwrap().budget = Some(0.5 * plain.cost);
    let within = Advisor::from_spec(&s).unwrap().design().unwrap();
    assert!(within.cost <= 0.5 * plain.cost + 1e-9);
    assert!(within.sticking.as_ref().unwrap().sticking_time > 0.0);
}

#[test]
fn an_infeasible_design_reports_the_least_bad_design() {
    let mut s = spec("tolerable-stick.toml");
    s.design.as_mut().unwrap().max_sticking_time = Some(0.02);
    let answer = Advisor::from_spec(&s).unwrap().design().unwrap();
    assert_eq!(answer.status, AdviceStatus::Infeasible);
    let least = answer.least_bad.as_ref().expect("the least-bad design");
    assert_eq!(least.status, AdviceStatus::LeastBad);
    let (zeta, k) = (
        parameter(least, "system.damping_ratio"),
        parameter(least, "system.stiffness"),
    );
    let w = slideway_worst(zeta, k);
    let s = least.sticking.as_ref().unwrap();
    assert!((s.sticking_time - w).abs() < 1e-9 * w);
    assert!((w - slideway_worst(0.25, 1e7)).abs() < 1e-9 * w, "{zeta} {k}");
    assert!(s.below_floor && s.branch == Branch::TooLong);
}

#[test]
fn the_tolerable_stick_problem_runs_from_the_command_line() {
    let file = problem("tolerable-stick.toml");
    let out = stickslip()
        .arg("design")
        .arg(&file)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "optimal");
    assert_eq!(json["sticking"]["branch"], "tolerable");
    assert_eq!(json["sticking"]["max_sticking_time"], 0.05);
    assert!(json["sticking"]["sticking_time"].as_f64().unwrap() <= 0.05);
    assert!(json["sticking"]["floor"].as_f64().unwrap() > 0.0);
    assert!(json["margin"].is_number() && json["alternatives"].is_array());
    stickslip()
        .arg("min-damping")
        .arg(&file)
        .assert()
        .success()
        .stdout(common::contains("least damping with every steady stick at most 0.05 s"))
        .stdout(common::contains("damping alone cannot shorten a stick below it"));
    stickslip()
        .arg("design")
        .arg(&file)
        .args(["--set", "design.max_sticking_time=0.02"])
        .assert()
        .success()
        .stdout(common::contains("least-bad design within the bounds"));
}

#[test]
fn the_guideline_report_states_the_floor_and_the_jump() {
    let g = stickslip::query::guideline::Guideline::compute(&spec("guideline-report.toml")).unwrap();
    let claim = g
        .claims
        .iter()
        .find(|c| c.claim.starts_with("Sticking time decreases linearly"))
        .unwrap();
    let d = &g.design;
    let floor = (d.friction().static_force() - d.friction().kinetic_force()) / (d.stiffness() * d.drive_velocity());
    let floor_text = stickslip::numerics::format::format_significant(floor, 6);
    assert!(
        claim.shows.contains(&format!("floor ΔF/(k u) = {floor_text} s")),
        "{}",
        claim.shows
    );
    assert!(claim.shows.contains("jumps to 0"), "{}", claim.shows);
}

/// A random stiction problem for the sticking-time objective: a design, an
/// envelope over the drive velocity and the friction coefficient, 1–3 varied
/// parameters with their costs, and a budget.
struct RandomObjective {
    base: [f64; 6],
    damper: DamperPlacement,
    /// `(index into base, min, max, cost)`: 0 mass, 1 stiffness, 2 damping ratio.
    vary: Vec<(usize, f64, f64, f64)>,
    budget: f64,
    /// `design.margin`, in every other problem: the objective keeps it only where
    /// the budget allows it, and is free of stick-slip at least where it can be.
    margin: Option<f64>,
}

impl RandomObjective {
    fn draw(rng: &mut rand_chacha::ChaCha8Rng) -> RandomObjective {
        use rand::seq::SliceRandom;
        use rand::Rng;
        let base = [
            rng.gen_range(0.5..5.0),
            rng.gen_range(5.0..500.0),
            rng.gen_range(0.01..0.1),
            rng.gen_range(0.05..0.5),
            rng.gen_range(0.1..0.4),
            rng.gen_range(1.2..1.8),
        ];
        let mut which = [0, 1, 2];
        which.shuffle(rng);
        let count = rng.gen_range(1..=3);
        let vary = which[..count]
            .iter()
            .map(|&i| {
                let (lo, hi) = match i {
                    0 => (0.5 * base[0], base[0]),
                    1 => (0.5 * base[1], 10.0 * base[1]),
                    _ => (0.005, 1.0),
                };
                (i, lo, hi, rng.gen_range(0.5..3.0))
            })
            .collect();
        RandomObjective {
            base,
            damper: if rng.gen_bool(0.5) {
                DamperPlacement::Drive
            } else {
                DamperPlacement::Ground
            },
            vary,
            budget: rng.gen_range(0.3..3.0),
            margin: rng.gen_bool(0.5).then(|| rng.gen_range(0.05..0.3)),
        }
    }

    fn toml(&self) -> String {
        let [m, k, zeta, u, mu, ratio] = self.base;
        let damper = match self.damper {
            DamperPlacement::Drive => "drive",
            DamperPlacement::Ground => "ground",
        };
        let mut text = format!(
            "[system]\nmass = {m:?}\nstiffness = {k:?}\ndamping_ratio = {zeta:?}\ndrive_velocity = {u:?}\n\
             damper = \"{damper}\"\n\n[friction]\nmodel = \"stiction\"\nmu = {mu:?}\nstatic_ratio = {ratio:?}\n\n\
             [envelope]\nsystem.drive_velocity = {{ from = {:?}, to = {u:?} }}\nfriction.mu = {{ from = {:?}, to = {:?} }}\n\n\
             [design]\nobjective = \"sticking_time\"\nbudget = {:?}\n",
            u / 3.0,
            0.9 * mu,
            1.1 * mu,
            self.budget
        );
        if let Some(margin) = self.margin {
            text += &format!("margin = {margin:?}\n");
        }
        for &(i, lo, hi, cost) in &self.vary {
            let param = ["system.mass", "system.stiffness", "system.damping_ratio"][i];
            text += &format!("\n[[design.vary]]\nparam = \"{param}\"\nmin = {lo:?}\nmax = {hi:?}\ncost = {cost:?}\n");
        }
        text
    }

    /// The longest steady stick over the envelope by the exact engine, at its
    /// corners and midpoints (the stick is longest at the slowest drive and the
    /// largest friction, a corner).
    fn worst(&self, design: [f64; 3]) -> f64 {
        let [m, k, zeta] = design;
        let [_, _, _, u, mu, ratio] = self.base;
        let mut worst = 0.0f64;
        for uu in [u / 3.0, 2.0 * u / 3.0, u] {
            for mm in [0.9 * mu, mu, 1.1 * mu] {
                worst = worst.max(stick(m, k, zeta, uu, mm, ratio, self.damper));
            }
        }
        worst
    }

    /// The cost of a design (log cost model), as the problem file defines it.
    fn cost(&self, design: [f64; 3]) -> f64 {
        self.vary
            .iter()
            .map(|&(i, _, _, cost)| cost * (design[i] / self.base[i]).ln().abs())
            .sum()
    }

    /// Over a dense log grid of the varied box: the least worst-case stick within
    /// the budget, and the cost of the cheapest design free of stick-slip (if any).
    fn grid(&self) -> (f64, Option<f64>) {
        let per = [0, 400, 48, 15][self.vary.len()];
        let axes: Vec<Vec<f64>> = self
            .vary
            .iter()
            .map(|&(_, lo, hi, _)| {
                (0..per)
                    .map(|j| lo * (hi / lo).powf(j as f64 / (per - 1) as f64))
                    .collect()
            })
            .collect();
        let (mut best, mut cheapest_free) = (f64::INFINITY, None::<f64>);
        let mut index = vec![0; axes.len()];
        loop {
            let mut design = [self.base[0], self.base[1], self.base[2]];
            for (a, &(i, _, _, _)) in self.vary.iter().enumerate() {
                design[i] = axes[a][index[a]];
            }
            let (cost, worst) = (self.cost(design), self.worst(design));
            if cost <= self.budget {
                best = best.min(worst);
            }
            if worst == 0.0 && cheapest_free.is_none_or(|c| cost < c) {
                cheapest_free = Some(cost);
            }
            let Some(a) = (0..index.len()).find(|&a| index[a] + 1 < per) else {
                break;
            };
            index[a] += 1;
            index[..a].iter_mut().for_each(|i| *i = 0);
        }
        (best, cheapest_free)
    }
}

/// The objective's answer on random problems of 1–3 varied parameters: within the
/// budget, its sticking time the exact engine's over the envelope, and never longer
/// than the best design of a dense grid within the budget — a design free of
/// stick-slip there means an answer free of it.
#[test]
fn the_sticking_time_objective_is_never_worse_than_a_dense_grid_within_the_budget() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
    for case in 0..common::cases(24) {
        let mut problem = RandomObjective::draw(&mut rng);
        // Every other problem gets a budget that just affords the cheapest stick-free design
        // of the grid: a thin stick-free region within the budget, which a search must not miss.
        if case % 2 == 1 {
            if let (_, Some(cheapest)) = problem.grid() {
                problem.budget = cheapest * (1.0 + 1e-12);
            }
        }
        let text = problem.toml();
        let spec = ProblemSpec::parse(&text, "random", &[]).unwrap();
        let answer = Advisor::from_spec(&spec).unwrap().design().unwrap();
        assert_eq!(answer.status, AdviceStatus::Optimal, "case {case}:\n{text}");
        let design = [
            parameter(&answer, "system.mass"),
            parameter(&answer, "system.stiffness"),
            parameter(&answer, "system.damping_ratio"),
        ];
        assert!(
            problem.cost(design) <= problem.budget * (1.0 + 1e-9),
            "case {case}:\n{text}"
        );
        let reported = answer.sticking.as_ref().unwrap().sticking_time;
        let simulated = problem.worst(design);
        assert!(
            (reported - simulated).abs() <= 1e-9 * simulated.max(1e-12),
            "case {case}: reported {reported}, simulated {simulated}\n{text}"
        );
        let (grid, _) = problem.grid();
        assert!(
            simulated <= grid * (1.0 + 1e-6),
            "case {case}: answer {simulated} against the grid's {grid}\n{text}"
        );
    }
}

/// The slideway's sample from the issue: ζ alone to 0.36895 costs 1.9986 and removes
/// sticking everywhere, so a budget of 2 must find a design free of stick-slip,
/// although the file's margin of 0.1 is out of the budget's reach.
#[test]
fn a_stick_free_design_within_the_budget_wins_over_the_files_margin() {
    let mut s = spec("design-slideway.toml");
    let section = s.design.as_mut().unwrap();
    section.objective = Some("sticking_time".into());
    section.budget = Some(2.0);
    let answer = Advisor::from_spec(&s).unwrap().design().unwrap();
    assert_eq!(answer.status, AdviceStatus::Optimal);
    let sticking = answer.sticking.as_ref().unwrap();
    assert_eq!((sticking.sticking_time, sticking.branch), (0.0, Branch::NoStickSlip));
    assert!(
        answer.cost <= 2.0 && answer.margin > 0.0 && answer.margin < 0.1,
        "{answer:?}"
    );
    assert_eq!(answer.required_margin, Some(0.0));
    let table = stickslip()
        .arg("design")
        .arg(problem("design-slideway.toml"))
        .args(["--set", "design.objective=sticking_time", "--set", "design.budget=2"])
        .output()
        .unwrap();
    let table = String::from_utf8(table.stdout).unwrap();
    assert!(
        table.starts_with("status: optimal   cost 1.99865   worst-case sticking time 0 s,"),
        "{table}"
    );
    assert!(
        table.contains("the margin 0.1 asked for is out of reach within the budget"),
        "{table}"
    );
}

/// Every line of an answer names the criterion the search used: a sticking-time
/// limit is not a margin requirement, and a least-bad design is not `optimal`.
#[test]
fn an_answer_names_the_criterion_it_was_searched_for() {
    let file = problem("tolerable-stick.toml");
    let out = |args: &[&str]| {
        let out = stickslip().arg("design").arg(&file).args(args).output().unwrap();
        String::from_utf8(out.stdout).unwrap()
    };
    let table = out(&[]);
    assert!(table.contains("(required ≤ 0.05 s, or no stick-slip)"), "{table}");
    assert!(table.contains("criterion: max_sticking_time"), "{table}");
    assert!(!table.contains("(required 0)"), "{table}");
    let json: serde_json::Value = serde_json::from_str(&out(&["--format", "json"])).unwrap();
    assert_eq!(json["criterion"], "max_sticking_time");
    assert_eq!(json["required_margin"], serde_json::Value::Null);
    let infeasible = out(&["--set", "design.max_sticking_time=0.02"]);
    assert!(infeasible.starts_with("status: infeasible"), "{infeasible}");
    assert!(
        infeasible.contains("least-bad design within the bounds (it misses the requirement): least_bad"),
        "{infeasible}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&out(&["--set", "design.max_sticking_time=0.02", "--format", "json"])).unwrap();
    assert_eq!(json["least_bad"]["status"], "least_bad");
    let min_damping = stickslip().arg("min-damping").arg(&file).output().unwrap();
    let min_damping = String::from_utf8(min_damping.stdout).unwrap();
    assert!(
        min_damping.contains("criterion      max_sticking_time"),
        "{min_damping}"
    );
}

/// A change that does nothing for the objective is left out: on the budget's
/// boundary the compass search leaves traces of every parameter changed.
#[test]
fn the_least_sticking_design_leaves_out_changes_it_does_not_need() {
    let mut s = spec("design-slideway.toml");
    let section = s.design.as_mut().unwrap();
    section.objective = Some("sticking_time".into());
    section.budget = Some(1.0);
    let answer = Advisor::from_spec(&s).unwrap().design().unwrap();
    let changed: Vec<&str> = answer
        .changes
        .iter()
        .filter(|c| c.new != c.old)
        .map(|c| c.param)
        .collect();
    assert_eq!(changed, ["system.stiffness"], "{:?}", answer.changes);
    assert!((answer.cost - 1.0).abs() < 1e-9, "{}", answer.cost);
}

/// A weight whose largest change would cost more than a float holds is refused.
#[test]
fn a_vary_cost_that_overflows_is_refused() {
    let text = std::fs::read_to_string(problem("design-slideway.toml"))
        .unwrap()
        .replace("cost = 3.0", "cost = 1e308");
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("heavy.toml");
    std::fs::write(&file, text).unwrap();
    stickslip()
        .arg("design")
        .arg(&file)
        .assert()
        .code(2)
        .stderr(common::contains(
            "design.vary[2].cost = 1e308: must be a weight of at most",
        ));
}
