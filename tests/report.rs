//! The guideline report: parsed with a HTML tree reader (tests/common/html.rs), its sections and
//! figures checked, and the numbers of its claims table recomputed through
//! the library independently (own sampling, own regression).

use crate::common;

use std::path::Path;

use common::html::Element;
use common::simulate;
use common::Command;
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
fn regression_a_report_for_a_numerical_model_given_by_forces() {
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
