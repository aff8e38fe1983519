//! The guideline report: parsed with a HTML tree reader (tests/common/html.rs), its sections and
//! figures checked, and the numbers of its claims table recomputed through
//! the library independently (own sampling, own regression). What its
//! summaries say of their own conditions is checked against the exact engine,
//! and "How these numbers were obtained" names the engine, margin and cost
//! that produced them.

use crate::common;

use common::html::Element;
use common::run::problem_file;
use common::{design, simulate, stickslip, Command};
use std::path::{Path, PathBuf};
use stickslip::DamperPlacement;

fn select<'a>(doc: &'a Element, css: &str) -> Vec<&'a Element> {
    doc.select(css)
}

fn text(e: &Element) -> String {
    e.text()
}

fn make_report(problem: &str, extra: &[&str]) -> (common::TempDir, Element, String) {
    let dir = common::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(problem);
    Command::cargo_bin("stickslip")
        .unwrap()
        .arg("report")
        .arg(&file)
        .args(extra)
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    (dir, Element::parse(&html), md)
}

/// Least squares, written here independently of the library's fit.
fn regression(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    (sxy / sxx, sxy * sxy / (sxx * syy))
}

fn four_digits(x: f64) -> String {
    stickslip::numerics::format::format_significant(x, 4)
}

#[test]
fn the_seed_report_has_every_section_and_figure_and_self_contained_html() {
    let (dir, doc, md) = make_report("guideline-report.toml", &[]);
    let ids: Vec<String> = select(&doc, "h2")
        .iter()
        .map(|h| h.attr("id").unwrap_or("").to_string())
        .collect();
    assert_eq!(
        ids,
        [
            "system",
            "response",
            "trends",
            "claims",
            "least-damping",
            "safe-region",
            "recommendations",
            "method"
        ]
    );
    let figures = select(&doc, "figure");
    assert_eq!(figures.len(), 9);
    for figure in &figures {
        assert_eq!(figure.select("svg").len(), 1, "a figure without its SVG");
        assert!(!text(figure.select("figcaption")[0]).is_empty());
    }
    // Self-contained: no scripts, no external stylesheets, images or links.
    assert!(select(&doc, "script").is_empty());
    assert!(select(&doc, "link").is_empty());
    assert!(select(&doc, "img").is_empty());
    assert_eq!(select(&doc, "style").len(), 1);
    // The Markdown refers to the SVG files written beside it.
    for figure in &figures {
        let file = format!("{}.svg", figure.attr("id").unwrap());
        assert!(md.contains(&format!("]({file})")), "{file} not in the Markdown");
        assert!(dir.path().join(&file).exists(), "{file} not written");
    }
    for heading in [
        "## The reference paper's conclusions, checked",
        "## Recommendations",
        "| claim | what this system shows | verdict |",
    ] {
        assert!(md.contains(heading), "{heading}");
    }
}

#[test]
fn the_claims_table_states_numbers_computed_directly_through_the_library() {
    let (_dir, doc, _) = make_report("guideline-report.toml", &[]);
    let rows: Vec<Vec<String>> = select(&doc, "table.claims tbody tr")
        .iter()
        .map(|tr| tr.select("td").into_iter().map(text).collect())
        .collect();
    assert_eq!(rows.len(), 7);
    // Sticking time against each parameter on the report's 101 points, with
    // the others at the seed's values; the fit over the points with stick-slip.
    let seed = |zeta: f64, ratio: f64, u: f64, mu: f64| {
        simulate(&common::design(1.0, 2.0, zeta, u, mu, ratio, DamperPlacement::Drive))
    };
    let check = |row: &[String], lo: f64, hi: f64, at: &dyn Fn(f64) -> stickslip::Metrics, verdict: &str| {
        let xs: Vec<f64> = (0..101)
            .map(|i| {
                if i == 100 {
                    hi
                } else {
                    lo + (hi - lo) * i as f64 / 100.0
                }
            })
            .collect();
        let side: Vec<(f64, f64)> = xs
            .iter()
            .map(|&x| (x, at(x)))
            .filter(|(_, m)| m.stick_slip)
            .map(|(x, m)| (x, m.sticking_time.unwrap()))
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = side.into_iter().unzip();
        let (slope, r2) = regression(&x, &y);
        assert!(
            row[1].contains(&format!("slope {} s per unit", four_digits(slope))),
            "{}: slope {slope}",
            row[1]
        );
        assert!(
            row[1].contains(&format!("R² = {}", four_digits(r2))),
            "{}: R² {r2}",
            row[1]
        );
        assert_eq!(row[2], verdict, "{}", row[0]);
    };
    check(&rows[0], 0.0, 1.1, &|z| seed(z, 1.5, 0.1, 0.1), "holds only in a range");
    check(&rows[1], 0.0, 1.1, &|z| seed(z, 1.5, 0.1, 0.1), "holds only in a range");
    check(
        &rows[3],
        1.1,
        1.8,
        &|r| seed(0.141, r, 0.1, 0.1),
        "holds only in a range",
    );
    check(
        &rows[4],
        0.1,
        0.3,
        &|u| seed(0.141, 1.5, u, 0.1),
        "holds only in a range",
    );
    check(&rows[5], 0.1, 0.5, &|mu| seed(0.141, 1.5, 0.1, mu), "holds");
    // Where the trends stop: the exact boundaries, by bisection on the engine here.
    let edge = |stick: &dyn Fn(f64) -> bool, mut lo: f64, mut hi: f64| {
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if stick(mid) == stick(lo) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let zeta_star = edge(&|z| seed(z, 1.5, 0.1, 0.1).stick_slip, 0.0, 1.1);
    assert!(rows[0][1].contains(&format!("ends at system.damping_ratio = {}", four_digits(zeta_star))));
    assert!(rows[2][1].contains(&format!("up to system.damping_ratio = {}", four_digits(zeta_star))));
    assert!(rows[6][1].contains(&format!("a damping ratio above {}", four_digits(zeta_star))));
    let u_star = edge(&|u| seed(0.141, 1.5, u, 0.1).stick_slip, 0.1, 0.3);
    assert!(rows[4][1].contains(&format!("ends at system.drive_velocity = {}", four_digits(u_star))));
    let r_star = edge(&|r| seed(0.141, r, 0.1, 0.1).stick_slip, 1.1, 1.8);
    assert!(rows[3][1].contains(&format!("starts at friction.static_ratio = {}", four_digits(r_star))));
    // The least-damping table equals min-damping at each cell.
    let cells: Vec<Vec<String>> = select(&doc, "table.damping-table tbody tr")
        .iter()
        .map(|tr| tr.select("td").into_iter().map(text).collect())
        .collect();
    assert_eq!(cells.len(), 5);
    for (i, ratio) in [1.10, 1.25, 1.40, 1.55, 1.80].into_iter().enumerate() {
        for (j, u) in [0.1, 0.2, 0.3].into_iter().enumerate() {
            let z = edge(&|z| seed(z, ratio, u, 0.1).stick_slip, 0.0, 1.0);
            assert_eq!(
                cells[i][j + 1],
                stickslip::numerics::format::format_significant(z, 5),
                "F_s/F_c {ratio}, u {u}"
            );
        }
    }
}

#[test]
fn strings_from_the_problem_file_are_escaped() {
    let (_dir, doc, md) = make_report(
        "guideline-report.toml",
        &["--set", "title=\"<script>alert(1)</script> & Co\""],
    );
    assert!(select(&doc, "script").is_empty());
    assert_eq!(text(select(&doc, "h1")[0]), "<script>alert(1)</script> & Co");
    assert_eq!(text(select(&doc, "title")[0]), "<script>alert(1)</script> & Co");
    assert!(md.starts_with("# &lt;script&gt;alert(1)&lt;/script&gt; &amp; Co\n"));
}

#[test]
fn the_slideway_report_uses_its_own_envelope_and_variables() {
    let (_dir, doc, _) = make_report("design-slideway.toml", &[]);
    let body = text(select(&doc, "body")[0]);
    assert!(body.contains("Operating envelope"));
    assert!(body.contains("The parameters, bounds and costs are the problem's [[design.vary]]."));
    let first = select(&doc, "table.recommendations tbody tr")[0]
        .select("td")
        .into_iter()
        .map(text)
        .collect::<Vec<_>>();
    assert_eq!(first[0], "best combined change");
    assert!(first[1].contains("system.damping_ratio: 0.05 → 0.3886"), "{}", first[1]);
}

#[test]
fn a_report_for_a_numerical_model_given_by_forces_keeps_its_trends_and_metrics() {
    // LuGre, with F_c and F_s given as forces: the μ trend must hold F_s/F_c,
    // and events of long BDF steps in steady sliding must not break the trends.
    let (_dir, doc, _) = make_report("lugre-1995.toml", &[]);
    assert_eq!(select(&doc, "figure").len(), 9);
    let rows = select(&doc, "table.claims tbody tr");
    assert_eq!(rows.len(), 7);
    let first: Vec<String> = rows[0].select("td").into_iter().map(text).collect();
    assert!(
        first[1].contains("stick-slip ends at system.damping_ratio = 0.1172"),
        "{}",
        first[1]
    );
    // The metrics table is the LuGre engine's, not the stiction model's (it was, once).
    let period = select(&doc, "table.metrics tbody tr")
        .iter()
        .map(|tr| tr.select("td").into_iter().map(text).collect::<Vec<_>>())
        .find(|cells| cells[0] == "period")
        .unwrap();
    let spec = stickslip::ProblemSpec::parse(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/lugre-1995.toml")).unwrap(),
        "lugre",
        &[],
    )
    .unwrap();
    let lugre = spec.scenario().metrics().unwrap();
    assert_eq!(
        period[1],
        format!(
            "{} s",
            stickslip::numerics::format::format_significant(lugre.period.unwrap(), 7)
        )
    );
}

/// `report.md` of a shipped problem.
fn report_md(problem: &str) -> String {
    let dir = common::tempdir().unwrap();
    common::run_into("report", problem, dir.path());
    std::fs::read_to_string(dir.path().join("report.md")).unwrap()
}

/// The rows of the markdown table that follows the paragraph starting with `lead`.
fn table_after(md: &str, lead: &str) -> Vec<Vec<String>> {
    let start = md
        .find(lead)
        .unwrap_or_else(|| panic!("no paragraph {lead:?} in\n{md}"));
    md[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

/// The slideway's velocity margin (exact engine) at a damping ratio, drive velocity, μ and F_s/F_c.
fn slideway_margin(zeta: f64, u: f64, mu: f64, ratio: f64) -> f64 {
    simulate(&design(250.0, 5.0e6, zeta, u, mu, ratio, DamperPlacement::Drive)).velocity_margin
}

#[test]
fn the_damping_table_says_it_is_the_worst_case_over_the_rest_of_the_envelope_and_is() {
    let md = report_md("guideline-slideway.toml");
    assert!(
        md.contains(
            "with a velocity margin of at least 0.1; each cell the worst case over the rest of the envelope \
             (friction.mu from 0.07 to 0.09), every other parameter at the design's value:"
        ),
        "{md}"
    );
    let rows = table_after(&md, "Least damping ratio against friction.static_ratio");
    let row = rows.iter().find(|r| r[0] == "1.4").expect("the row F_s/F_c = 1.4");
    let zeta: f64 = row[1].parse().unwrap(); // u = 0.0005, the first column
                                             // The worst μ of the interval is its top (the larger friction drop): the cell's ζ meets
                                             // the margin there and no less damping does (to the table's 5 digits).
    assert!(slideway_margin(zeta * (1.0 + 1e-4), 0.0005, 0.09, 1.4) >= 0.1);
    assert!(slideway_margin(zeta * (1.0 - 1e-4), 0.0005, 0.09, 1.4) < 0.1);
    // At the design's own μ = 0.08, which is what the maps show, less damping suffices:
    // the two disagree by their conditions, and the report says which is which.
    assert!(slideway_margin(zeta * 0.95, 0.0005, 0.08, 1.4) > 0.1);
    assert!(md.contains(
        "every other parameter at the design's value — not the envelope's worst case, which the least-damping \
         figures above take"
    ));
}

#[test]
fn default_recommendations_change_only_what_a_designer_controls_at_a_margin_with_room() {
    let md = report_md("guideline-report.toml");
    assert!(
        md.contains("with a velocity margin of at least 0.1, ranked by cost"),
        "{md}"
    );
    assert!(md.contains("That margin is the report's default, so that a fix has room (design.margin sets it)."));
    let rows = table_after(&md, "The cheapest changes that remove stick-slip");
    assert!(rows.len() >= 2, "{rows:?}");
    let designer = stickslip::query::guideline::DESIGNER_FIELDS.map(|f| f.path());
    for row in &rows[1..] {
        let param = row[0].strip_suffix(" alone").unwrap();
        assert!(designer.contains(&param), "{param} is not a designer's parameter");
    }
    // The best change, re-simulated: it clears the stated margin (not merely the boundary).
    let best = &rows[0];
    assert_eq!(best[0], "best combined change");
    let (param, change) = best[1].split_once(": ").unwrap();
    assert_eq!(param, "system.damping_ratio", "{best:?}");
    let new: f64 = change.split(" → ").nth(1).unwrap().parse().unwrap();
    let margin = simulate(&design(
        1.0,
        2.0,
        new * (1.0 + 1e-4),
        0.1,
        0.1,
        1.5,
        DamperPlacement::Drive,
    ))
    .velocity_margin;
    assert!(margin >= 0.1, "margin {margin} at ζ = {new}");
    let below = simulate(&design(
        1.0,
        2.0,
        new * (1.0 - 1e-3),
        0.1,
        0.1,
        1.5,
        DamperPlacement::Drive,
    ))
    .velocity_margin;
    assert!(
        (0.0..0.1).contains(&below),
        "the answer is the least: margin {below} just below it"
    );
}

#[test]
fn the_claims_count_agrees_in_number() {
    let md = report_md("guideline-slideway.toml");
    let rows = table_after(&md, "| claim |");
    let holds = rows.iter().filter(|r| r[2] == "holds").count();
    assert_eq!(holds, 1, "{rows:?}");
    assert!(md.contains(&format!("Of {} claims, 1 holds, ", rows.len())), "{md}");
}

fn problem(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name)
}

/// The Markdown report of `file`, and its section "How these numbers were obtained".
fn report(file: &Path) -> (String, String) {
    let dir = common::tempdir().unwrap();
    Command::cargo_bin("stickslip")
        .unwrap()
        .arg("report")
        .arg(file)
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    let method = md
        .split("## How these numbers were obtained")
        .nth(1)
        .expect("the report has its method section")
        .to_string();
    (md, method)
}

const EXACT_ENGINE: &str = "Engine: the exact solution of the stiction model";
const CLOSED_FORM_MARGIN: &str = "after a break-away at F_s, in closed form";
const LOG_COST: &str = "cost is the weighted relative change Σ w |ln(new/old)|";

#[test]
fn the_report_says_how_its_numbers_were_obtained() {
    // LuGre: the numerical engine with its tolerances, the margin integrated on the steady-state curve.
    let (_, lugre) = report(&problem("lugre-1995.toml"));
    assert!(!lugre.contains(EXACT_ENGINE), "{lugre}");
    assert!(!lugre.contains(CLOSED_FORM_MARGIN), "{lugre}");
    assert!(lugre.contains("Engine: numerical, for the lugre model"), "{lugre}");
    assert!(
        lugre.contains("relative tolerance 1e-8, absolute tolerance 1e-8"),
        "{lugre}"
    );
    assert!(lugre.contains("LuGre's steady-state curve g(v) + σ2 v"), "{lugre}");

    // A linear cost on one varied parameter is named, and the log one only where it applies.
    let dir = common::tempdir().unwrap();
    let linear = dir.path().join("linear-cost.toml");
    let text = std::fs::read_to_string(problem("guideline-report.toml")).unwrap()
        + "\n[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.01\nmax = 1.0\ncost_model = \"linear\"\n";
    std::fs::write(&linear, text).unwrap();
    let (md, _) = report(&linear);
    assert!(
        md.contains("cost is the weighted absolute change Σ w |new − old|, in each parameter's unit"),
        "{md}"
    );
    assert!(!md.contains("|ln(new/old)|"), "{md}");

    // Stiction with log costs keeps its engine's wording; its searches are the
    // same as every model's (bisection on the requirement for least damping).
    let (md, stiction) = report(&problem("guideline-report.toml"));
    assert!(stiction.contains(
        "Engine: the exact solution of the stiction model — each slip a free damped oscillator in closed form, \
         each stick a linear force ramp; stick instants found by bracketed Newton iteration to machine precision."
    ));
    assert!(stiction.contains(
        "Velocity margin M = v_min/u of the free oscillation after a break-away at F_s, in closed form; \
         boundaries by Brent's method (argmin) to 1e-13 relative, least damping and one-parameter changes by \
         bisection on the requirement to 1e-13 relative."
    ));
    assert!(md.contains(LOG_COST), "{md}");
}

#[test]
fn a_stribeck_report_names_its_criterion_and_keeps_the_stiction_chart_to_stiction() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("stribeck-report.toml");
    std::fs::write(
        &file,
        format!(
            "{}\n[report]\nrange.system.damping_ratio = {{ from = 0.0, to = 1.5 }}\nsamples = 11\n",
            problem_file("stribeck-unstable.toml")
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

/// The slideway of guideline-slideway.toml with μ and the drive's stiffness drawn from
/// distributions (μ leaves the envelope: a parameter is drawn or in the envelope, not both),
/// at ζ = 0.38, where the probability is about 0.08, and a target of 1e-3.
fn uncertain_slideway(dir: &Path) -> PathBuf {
    let mut text = problem_file("guideline-slideway.toml");
    for (from, to) in [
        ("friction.mu = { from = 0.07, to = 0.09 }\n", ""),
        ("\ndamping_ratio = 0.05\n", "\ndamping_ratio = 0.38\n"),
        (
            "\n[design]\n",
            "\n[uncertainty]\nfriction.mu = { normal = { mean = 0.08, sd = 0.004 } }\n\
             system.stiffness = { normal = { mean = 5.0e6, sd = 2.5e5 } }\n\n[design]\nmax_probability = 1e-3\n",
        ),
    ] {
        assert!(text.contains(from), "{from:?} not in guideline-slideway.toml");
        text = text.replacen(from, to, 1);
    }
    let file = dir.join("uncertain-slideway.toml");
    std::fs::write(&file, text).unwrap();
    file
}

/// `stickslip COMMAND FILE --format json`, parsed.
fn json_of(command: &str, file: &Path) -> serde_json::Value {
    let out = stickslip()
        .arg(command)
        .arg(file)
        .args(["--format", "json"])
        .assert()
        .success();
    serde_json::from_slice(&out.get_output().stdout).unwrap()
}

#[test]
fn with_uncertainty_the_report_states_the_probability_that_risk_finds() {
    let dir = common::tempdir().unwrap();
    let file = uncertain_slideway(dir.path());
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
    let doc = Element::parse(&std::fs::read_to_string(out.join("report.html")).unwrap());

    let risk = json_of("risk", &file);
    let probability = risk["probability"].as_f64().unwrap();
    assert!(
        (1e-4..0.5).contains(&probability),
        "{probability}: not an interesting design"
    );
    let [lo, hi] = [0, 1].map(|i| risk["interval"][i].as_f64().unwrap());
    let expected = [
        vec!["probability".to_string(), four_digits(probability)],
        vec![
            "95 % interval".to_string(),
            format!("{} … {}", four_digits(lo), four_digits(hi)),
        ],
    ];

    // The section follows the least damping, in both documents.
    let ids: Vec<&str> = select(&doc, "h2").iter().map(|h| h.attr("id").unwrap_or("")).collect();
    let at = ids
        .iter()
        .position(|&id| id == "risk")
        .expect("a section with the id risk");
    assert_eq!(ids[at - 1], "least-damping", "{ids:?}");
    assert_eq!(text(select(&doc, "h2")[at]), "Probability of stick-slip");
    let section = md
        .split("## Probability of stick-slip\n")
        .nth(1)
        .expect("the Markdown has the section")
        .split("\n## ")
        .next()
        .unwrap();

    // The distributions, one line each, as risk words them.
    assert!(
        section.contains("- friction.mu: normal, mean 0.08, sd 0.004\n"),
        "{section}"
    );
    assert!(
        section.contains("- system.stiffness: normal, mean 5000000, sd 250000\n"),
        "{section}"
    );

    // The probability and its interval, as risk's JSON has them to four digits.
    let md_rows = table_after(section, "As stickslip risk finds it:");
    let html_rows = doc.cells("table.risk tbody tr");
    for rows in [&md_rows, &html_rows] {
        assert_eq!(rows[..2], expected, "{rows:?}");
        let method = &rows.iter().find(|r| r[0] == "method").expect("a method row")[1];
        assert!(
            method.starts_with(&format!(
                "{}: the tail beyond the stick-slip boundary along {}, {} lines",
                risk["method"].as_str().unwrap(),
                risk["line_parameter"].as_str().unwrap(),
                risk["samples"].as_u64().unwrap()
            )),
            "{method}"
        );
        let checked = &rows.iter().find(|r| r[0] == "checked").expect("a check row")[1];
        assert_eq!(risk["agrees"], true);
        assert!(
            checked.starts_with(&format!(
                "by {} direct draws: {} fail, {} (",
                risk["check"]["samples"],
                risk["check"]["failures"],
                four_digits(risk["check"]["probability"].as_f64().unwrap())
            )) && checked.ends_with("the intervals meet"),
            "{checked}"
        );
    }

    // Sobol indices and the derivatives per sd, a row per parameter, both documents alike.
    let sobol = table_after(section, "Which spread matters: Sobol indices");
    assert_eq!(sobol, doc.cells("table.sobol tbody tr"));
    let derivatives = table_after(section, "Derivatives of the probability");
    assert_eq!(derivatives, doc.cells("table.derivatives tbody tr"));
    for (i, name) in ["friction.mu", "system.stiffness"].into_iter().enumerate() {
        let s = &risk["sensitivity"]["sobol"][i];
        assert_eq!(s["parameter"], name);
        let total = stickslip::numerics::format::format_significant(s["total"].as_f64().unwrap(), 3);
        assert_eq!(sobol[i][0], name);
        assert!(sobol[i][2].starts_with(&format!("{total} (")), "{sobol:?}");
        let d = &risk["sensitivity"]["derivatives"][i];
        let per_sd = four_digits(d["mean"].as_f64().unwrap() * d["spread"].as_f64().unwrap());
        assert_eq!(derivatives[i][0], name);
        assert!(derivatives[i][1].starts_with(&format!("{per_sd} (")), "{derivatives:?}");
    }

    // design.max_probability: the least damping for it, as min-damping finds it, with its checked probability.
    let target = json_of("min-damping", &file);
    assert_eq!(target["status"], "optimal");
    let new = target["changes"][0]["new"].as_f64().unwrap();
    let checked = target["checked"]["probability"].as_f64().unwrap();
    assert!(checked <= 1e-3);
    let sentence = format!(
        "The least damping for a probability of at most 0.001 (design.max_probability), as stickslip min-damping \
         finds it: system.damping_ratio = {} (from 0.38, ",
        stickslip::numerics::format::format_significant(new, 7)
    );
    assert!(section.contains(&sentence), "{sentence}\nnot in\n{section}");
    assert!(
        section.contains(&format!("its probability is {} (95 % ", four_digits(checked))),
        "{section}"
    );
    let paragraphs: Vec<String> = select(&doc, "p").iter().map(|p| p.text()).collect();
    assert!(paragraphs.iter().any(|p| p.starts_with(&sentence)), "{paragraphs:?}");
}

#[test]
fn without_uncertainty_the_report_has_no_probability_section() {
    let (_dir, doc, md) = make_report("guideline-slideway.toml", &[]);
    assert!(!md.contains("Probability of stick-slip"), "{md}");
    assert!(!md.contains("stickslip risk"), "{md}");
    assert!(select(&doc, "h2").iter().all(|h| h.attr("id") != Some("risk")));
    assert!(select(&doc, "table.risk").is_empty() && select(&doc, "table.sobol").is_empty());
}
