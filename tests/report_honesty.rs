//! What the guideline report's summaries say of their own conditions, checked
//! against the exact engine: the least-damping table is a worst case over the
//! rest of the envelope while the maps are at the design's values, and the
//! default recommendations change only what a designer controls, at a margin
//! with room.

use crate::common;
use common::{design, simulate};
use stickslip::DamperPlacement;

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
