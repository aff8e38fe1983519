//! The guideline report as a document: one list of blocks, built once from
//! the [`Guideline`], rendered to self-contained HTML (figures inline) and to
//! Markdown (figures as SVG files beside it). Every string from the problem
//! file is escaped in the HTML.
//!
//! Its last section, "How these numbers were obtained", is written from what
//! the guideline actually used ([`Guideline::method`] and
//! [`Guideline::recommendation_costs`]): the exact engine and closed-form
//! margin for stiction, or the numerical engine with its tolerances and the
//! integrated margin; the log or linear cost of each varied parameter.
//!
//! With `[uncertainty]` a section "Probability of stick-slip" follows the
//! least damping: [`Guideline::risk`], the answers of `stickslip risk` and
//! (with `design.max_probability`) `stickslip min-damping`, in the words and
//! digits of their tables ([`crate::report::risk`]).

use crate::engine::method::{Engine, Method};
use crate::model::friction::FrictionModel;
use crate::model::units::Units;
use crate::numerics::format::format_significant;
use crate::problem::fields::Field;
use crate::problem::spec::CostModel;
use crate::query::advisor::AdviceStatus;
use crate::query::guideline::{Guideline, RiskSection, Verdict};
use crate::report::plot;
use crate::report::risk::{distribution_text, interval, p, stop_text};
use crate::report::{metric_text, MetricStyle};

/// A figure: its file name beside the Markdown, caption and SVG text.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name beside the Markdown, e.g. `response.svg`.
    pub file: String,
    /// Caption.
    pub caption: String,
    /// The SVG text.
    pub svg: String,
}

/// A piece of the document.
pub enum Block {
    /// A section heading.
    Heading {
        /// Its anchor in the HTML.
        id: &'static str,
        /// Its text.
        text: String,
    },
    /// A paragraph of text.
    Paragraph(String),
    /// A table with a header row; `class` marks it for styling and tests.
    Table {
        /// The HTML class.
        class: &'static str,
        /// Column headings.
        header: Vec<String>,
        /// Rows of cells.
        rows: Vec<Vec<String>>,
    },
    /// A figure, by its index in [`figures`].
    Figure(usize),
    /// A bulleted list.
    List(Vec<String>),
}

impl Block {
    /// The block with every text named as `units` name it ([`Units::speak_text`]).
    pub fn spoken(self, units: Units) -> Block {
        let speak = |text: String| units.speak_text(&text);
        match self {
            Block::Heading { id, text } => Block::Heading { id, text: speak(text) },
            Block::Paragraph(text) => Block::Paragraph(speak(text)),
            Block::Table { class, header, rows } => Block::Table {
                class,
                header: header.into_iter().map(speak).collect(),
                rows: rows
                    .into_iter()
                    .map(|row| row.into_iter().map(speak).collect())
                    .collect(),
            },
            Block::Figure(i) => Block::Figure(i),
            Block::List(items) => Block::List(items.into_iter().map(speak).collect()),
        }
    }
}

/// A parameter's last name, as the design's units name it, for a figure's file name.
fn short_name(g: &Guideline, field: Field) -> String {
    let path = g.design.units().path(field.path());
    path.rsplit('.').next().unwrap_or("").to_string()
}

fn n(x: f64) -> String {
    format_significant(x, 4)
}

/// All figures of the report, in the order the document shows them.
pub fn figures(g: &Guideline) -> Result<Vec<Figure>, String> {
    let caption = match g.design.units() {
        Units::Linear => "Time response of the design: displacement, velocity and friction force.",
        Units::Rotary => "Time response of the design: angle, speed and friction torque.",
    };
    let mut out = vec![Figure {
        file: "response.svg".into(),
        caption: caption.into(),
        svg: plot::time_response_svg(&g.title, &g.response, &g.design)?,
    }];
    for trend in &g.trends {
        let short = short_name(g, trend.field);
        out.push(Figure {
            file: format!("trend-{short}.svg"),
            caption: format!(
                "Sticking time and stick-slip frequency against {}, other parameters at the design's values.",
                trend.field.path()
            ),
            svg: plot::trend_svg(trend, trend.field.value_in(&g.design, 0.0))?,
        });
    }
    for map in &g.maps {
        let short = short_name(g, map.x.field);
        let title = format!("safe region over {} and {}", map.x.field.path(), map.y.field.path());
        let here = (
            map.x.field.value_in(&g.design, 0.0),
            map.y.field.value_in(&g.design, 0.0),
        );
        out.push(Figure {
            file: format!("map-{short}-damping_ratio.svg"),
            caption: format!("{title}: green is free of stick-slip; the boundary is traced by root finding."),
            svg: plot::safe_region_svg(map, here, &title)?,
        });
    }
    out.push(Figure {
        file: "universal-chart.svg".into(),
        caption: "The universal chart of the stiction model: stick-slip below ζ*(β), with this design on it.".into(),
        svg: plot::universal_chart_svg(
            &g.chart,
            (g.beta, g.design.damping_ratio()),
            "universal stick-slip chart",
        )?,
    });
    Ok(out)
}

/// The document's blocks; figures are referred to by their index in [`figures`].
pub fn blocks(g: &Guideline, command: &str) -> Vec<Block> {
    let mut b = system_blocks(g);
    b.extend(response_blocks(g));
    b.extend(trend_blocks(g));
    b.extend(claim_blocks(g));
    b.extend(least_damping_blocks(g));
    if let Some(risk) = &g.risk {
        b.extend(risk_blocks(g, risk));
    }
    b.extend(safe_region_blocks(g));
    b.extend(recommendation_blocks(g));
    b.extend(method_blocks(g, command));
    b
}

/// "The system": the model in words, its parameters and the operating envelope.
fn system_blocks(g: &Guideline) -> Vec<Block> {
    let d = &g.design;
    let f = d.friction();
    let units = d.units();
    let rotary = units == Units::Rotary;
    let [mass, speed, kinetic, static_, motor_inertia] = match units {
        Units::Linear => ["m", "u", "F_c", "F_s", "J"],
        Units::Rotary => ["J", "Ω", "T_c", "T_s", "J_m"],
    };
    let [mass_name, stiffness_name, speed_name, friction_name] = match units {
        Units::Linear => ["mass", "stiffness", "drive velocity", "friction"],
        Units::Rotary => ["inertia", "torsional stiffness", "drive speed", "friction torque"],
    };
    let driver = match d.drive().motor() {
        None if rotary => "a drive turning at Ω".to_string(),
        None => "a driver moving at u".to_string(),
        Some(motor) => format!(
            "a motor of inertia {motor_inertia} under PI speed control (gains k_p, k_i{}) whose speed set-point is {speed}",
            if motor.torque_limit.is_some() {
                ", torque limit τ_max with the integrator held at the limit"
            } else {
                ""
            }
        ),
    };
    // (name, value, linear unit): the unit as the file's units name it.
    let mut named = vec![
        (format!("{mass_name} {mass}"), d.mass(), "kg"),
        (format!("{stiffness_name} k"), d.stiffness(), "N/m"),
        ("damping c".to_string(), d.damping(), "N·s/m"),
        ("damping ratio ζ".to_string(), d.damping_ratio(), "–"),
        (format!("{speed_name} {speed}"), d.drive_velocity(), "m/s"),
        (format!("kinetic {friction_name} {kinetic}"), f.kinetic_force(), "N"),
        (format!("static {friction_name} {static_}"), f.static_force(), "N"),
        (
            format!("{static_}/{kinetic}"),
            f.static_force() / f.kinetic_force(),
            "–",
        ),
        (
            format!("friction drop β = ({static_} − {kinetic})/({speed}√(k{mass}))"),
            g.beta,
            "–",
        ),
    ];
    if let Some(motor) = d.drive().motor() {
        named.push((format!("motor inertia {motor_inertia}"), motor.inertia, "kg"));
        named.push(("speed loop gain k_p".to_string(), motor.kp, "N·s/m"));
        named.push(("speed loop gain k_i".to_string(), motor.ki, "N/m"));
        if let Some(limit) = motor.torque_limit {
            named.push(("torque limit τ_max".to_string(), limit, "N"));
        }
    }
    let rows = named
        .into_iter()
        .map(|(name, value, unit)| vec![name, n(value), units.unit(unit).to_string()])
        .collect();
    let model = match units {
        Units::Linear => format!(
            "A block of mass m is dragged through a spring k and a viscous damper c (damper {}) by {driver}, \
             over a surface with {} friction: static friction F_s while stuck, kinetic friction F_c while sliding.",
            d.damper().name(),
            f.model().name()
        ),
        Units::Rotary => format!(
            "An inertia J is turned through a torsional spring k and a damper c (damper {}) by {driver}, \
             against {} friction: a static friction torque T_s while stuck, a kinetic friction torque T_c while \
             turning.",
            d.damper().name(),
            f.model().name()
        ),
    };
    let mut b = vec![
        Block::Heading {
            id: "system",
            text: "The system".into(),
        },
        Block::Paragraph(model),
        Block::Table {
            class: "parameters",
            header: vec!["parameter".into(), "value".into(), "unit".into()],
            rows,
        },
    ];
    if !g.envelope_text.is_empty() {
        b.push(Block::Paragraph(
            "Operating envelope (the design must be free of stick-slip everywhere in it):".into(),
        ));
        b.push(Block::List(g.envelope_text.clone()));
    }
    b
}

/// "Time response and metrics of the design": figure 0 and the metrics table.
fn response_blocks(g: &Guideline) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "response",
        text: "Time response and metrics of the design".into(),
    });
    b.push(Block::Figure(0));
    b.push(Block::Table {
        class: "metrics",
        header: vec!["metric".into(), "value".into()],
        rows: g
            .metrics
            .entries()
            .into_iter()
            .chain(g.metrics.drive.iter().flat_map(|drive| drive.entries()))
            .map(|(name, unit, value)| {
                let style = MetricStyle {
                    digits: 7,
                    missing: "— (no stick-slip)",
                    flag: ["yes", "no"],
                };
                // A dimensionless metric's "–" is a table cell of its own elsewhere, not a unit to append.
                let unit = if unit == "–" { "" } else { g.design.units().unit(unit) };
                vec![name.to_string(), metric_text(value, unit, style)]
            })
            .collect(),
    });
    b
}

/// "Trends": one figure per varied parameter (figures 1…) and their slopes and boundaries.
fn trend_blocks(g: &Guideline) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "trends",
        text: "Trends".into(),
    });
    b.push(Block::Paragraph(
        "Each parameter is varied alone, the others held at the design's values. Slopes are least-squares fits of \
         sticking time over the points with stick-slip; R² measures how straight the trend is."
            .into(),
    ));
    for i in 0..g.trends.len() {
        b.push(Block::Figure(1 + i));
    }
    b.push(Block::Table {
        class: "trends",
        header: vec![
            "parameter".into(),
            "range".into(),
            "slope of sticking time".into(),
            "R²".into(),
            "stick-slip boundary".into(),
        ],
        rows: g
            .trends
            .iter()
            .map(|t| {
                vec![
                    t.field.path().to_string(),
                    format!("{} to {}", n(t.values[0]), n(*t.values.last().unwrap_or(&0.0))),
                    t.fit.map_or("—".into(), |f| format!("{} s per unit", n(f.slope))),
                    t.fit.map_or("—".into(), |f| format_significant(f.r_squared, 4)),
                    if t.boundary.is_empty() {
                        "none in range".into()
                    } else {
                        t.boundary.iter().map(|v| n(*v)).collect::<Vec<_>>().join(", ")
                    },
                ]
            })
            .collect(),
    });
    b
}

/// The reference paper's claims, each with what this system shows, and their count.
fn claim_blocks(g: &Guideline) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "claims",
        text: "The reference paper's conclusions, checked".into(),
    });
    b.push(Block::Table {
        class: "claims",
        header: vec!["claim".into(), "what this system shows".into(), "verdict".into()],
        rows: g
            .claims
            .iter()
            .map(|c| vec![c.claim.to_string(), c.shows.clone(), c.verdict.text().to_string()])
            .collect(),
    });
    let holds = g.claims.iter().filter(|c| c.verdict == Verdict::Holds).count();
    let range = g
        .claims
        .iter()
        .filter(|c| c.verdict == Verdict::HoldsOnlyInRange)
        .count();
    let verb = |count: usize, one: &'static str, many: &'static str| if count == 1 { one } else { many };
    let fails = g.claims.len() - holds - range;
    b.push(Block::Paragraph(format!(
        "Of {} claims, {holds} {}, {range} {} only in a range and {fails} {} not hold for this system.",
        g.claims.len(),
        verb(holds, "holds", "hold"),
        verb(range, "holds", "hold"),
        verb(fails, "does", "do"),
    )));
    b
}

/// "Least damping": the answer in words and, if asked for, the table of least damping ratios.
fn least_damping_blocks(g: &Guideline) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "least-damping",
        text: "Least damping".into(),
    });
    let md = &g.min_damping;
    b.push(Block::Paragraph(match md.status {
        AdviceStatus::Optimal => format!(
            "Stick-slip vanishes{} for a damping ratio above ζ = {} (c = {} N·s/m){}, with a velocity margin of at least {}.",
            if md.criterion == crate::problem::spec::Criterion::SteadySliding {
                " and steady sliding is stable"
            } else {
                ""
            },
            format_significant(md.damping_ratio, 7),
            format_significant(md.damping, 7),
            if g.envelope_text.is_empty() {
                String::new()
            } else {
                format!(" over the whole envelope (re-evaluated at {} points of it)", md.checked.points)
            },
            n(g.margin_target)
        ),
        AdviceStatus::Unverified => format!(
            "The least damping found, ζ = {}, failed its check over the envelope: at {} the velocity margin is {}.",
            format_significant(md.damping_ratio, 7),
            md.worst_point
                .values
                .iter()
                .map(|(f, v)| format!("{} = {}", f.path(), n(*v)))
                .collect::<Vec<_>>()
                .join(", "),
            n(md.margin)
        ),
        _ if md.criterion == crate::problem::spec::Criterion::SteadySliding => format!(
            "No damping ratio up to {} both removes stick-slip and makes steady sliding stable (the criterion \
             steady_sliding, the default for a falling friction curve: without sticking, a friction-induced \
             oscillation would last); at that bound the sliding mode's damping ratio is {}.",
            n(md.damping_ratio),
            md.worst_point.mode_damping.map_or("unknown".to_string(), n),
        ),
        _ => format!("No damping ratio up to {} removes stick-slip.", n(md.damping_ratio)),
    }));
    if let Some(t) = &g.damping_table {
        let mut header = vec![format!("{} \\ {}", t.rows.0.path(), t.columns.0.path())];
        header.extend(t.columns.1.iter().map(|v| n(*v)));
        b.push(Block::Paragraph(format!(
            "Least damping ratio against {} (rows) and {} (columns), with a velocity margin of at least {}; {}:",
            t.rows.0.path(),
            t.columns.0.path(),
            n(g.margin_target),
            if t.worst_case_over.is_empty() {
                "every other parameter at the design's value".to_string()
            } else {
                format!(
                    "each cell the worst case over the rest of the envelope ({}), every other parameter at the \
                     design's value",
                    t.worst_case_over.join("; ")
                )
            }
        )));
        b.push(Block::Table {
            class: "damping-table",
            header,
            rows: t
                .rows
                .1
                .iter()
                .zip(&t.cells)
                .map(|(r, cells)| {
                    let mut row = vec![n(*r)];
                    row.extend(cells.iter().map(|c| match c.status {
                        AdviceStatus::Optimal => format_significant(c.damping_ratio, 5),
                        _ => format!("> {}", n(c.damping_ratio)),
                    }));
                    row
                })
                .collect(),
        });
    }
    b
}

/// "Probability of stick-slip": the distributions, the probability with its
/// interval, how it was found and checked, the Sobol indices, the
/// derivatives, and the least damping for `design.max_probability`.
fn risk_blocks(g: &Guideline, r: &RiskSection) -> Vec<Block> {
    let a = &r.answer;
    let e = &a.estimate;
    let mut b = vec![
        Block::Heading {
            id: "risk",
            text: "Probability of stick-slip".into(),
        },
        Block::Paragraph(format!(
            "The parameters of [uncertainty] are drawn from their distributions, every other parameter at the \
             design's value{}; a draw fails with {}. As stickslip risk finds it:",
            if g.envelope_text.is_empty() {
                ""
            } else {
                " and the envelope's worst case taken for every draw"
            },
            a.criterion
        )),
        Block::List(
            r.parameters
                .iter()
                .map(|u| format!("{}: {}", u.field.path(), distribution_text(u)))
                .collect(),
        ),
    ];
    let draws = format!("{:?}, seed {}", a.sampling, a.seed).to_lowercase();
    let mut rows = vec![
        vec!["probability".into(), p(e.probability)],
        vec!["95 % interval".into(), interval(e.interval)],
    ];
    match (a.line_parameter, e.failures) {
        (Some(line), _) => rows.push(vec![
            "method".into(),
            format!(
                "boundary: the tail beyond the stick-slip boundary along {}, {} lines ({draws})",
                line.path(),
                e.samples
            ),
        ]),
        (None, Some(failures)) => rows.push(vec![
            "method".into(),
            format!("draws: {failures} of {} fail ({draws})", e.samples),
        ]),
        (None, None) => {}
    }
    rows.push(vec!["stopped".into(), stop_text(e, a.tolerance)]);
    if let (Some(check), Some(agrees)) = (&a.check, a.agrees) {
        rows.push(vec![
            "checked".into(),
            format!(
                "by {} direct draws: {} fail, {} ({}): {}",
                check.samples,
                check.failures.unwrap_or(0),
                p(check.probability),
                interval(check.interval),
                if agrees {
                    "the intervals meet"
                } else {
                    "DISAGREES: the intervals do not meet"
                }
            ),
        ]);
    }
    b.push(Block::Table {
        class: "risk",
        header: vec!["quantity".into(), "value".into()],
        rows,
    });
    let s = &a.sensitivity;
    if !s.sobol.is_empty() {
        let cell = |v: f64, range: (f64, f64)| {
            format!(
                "{} ({} … {})",
                format_significant(v, 3),
                format_significant(range.0, 3),
                format_significant(range.1, 3)
            )
        };
        b.push(Block::Paragraph(format!(
            "Which spread matters: Sobol indices of the failure indicator ({} rows, 95 % intervals) — the first \
             order is the share of the variance a parameter explains alone, the total with its interactions:",
            s.rows
        )));
        b.push(Block::Table {
            class: "sobol",
            header: vec!["parameter".into(), "first order".into(), "total".into()],
            rows: s
                .sobol
                .iter()
                .map(|i| {
                    vec![
                        i.parameter.path().to_string(),
                        cell(i.first_order, i.first_order_interval),
                        cell(i.total, i.total_interval),
                    ]
                })
                .collect(),
        });
    } else if let Some(note) = &s.sobol_note {
        b.push(Block::Paragraph(format!("Sobol indices {note}.")));
    }
    if !s.derivatives.is_empty() {
        b.push(Block::Paragraph(format!(
            "Derivatives of the probability ({} lines, 95 % intervals), per sd: the change of the probability for a \
             shift of the distribution's mean or sd by one sd:",
            s.derivative_lines
        )));
        b.push(Block::Table {
            class: "derivatives",
            header: vec!["parameter".into(), "∂P/∂mean per sd".into(), "∂P/∂sd per sd".into()],
            rows: s
                .derivatives
                .iter()
                .map(|d| {
                    let cell = |v: f64, range: (f64, f64)| {
                        format!(
                            "{} ({} … {})",
                            p(v * d.spread),
                            p(range.0 * d.spread),
                            p(range.1 * d.spread)
                        )
                    };
                    vec![
                        d.parameter.path().to_string(),
                        cell(d.mean, d.mean_interval),
                        cell(d.sd, d.sd_interval),
                    ]
                })
                .collect(),
        });
    }
    if let Some(t) = &r.target {
        let c = &t.checked.estimate;
        let checked = format!(
            "{} (95 % {}), checked on an independent set of {} {}",
            p(c.probability),
            interval(c.interval),
            c.samples,
            if t.checked.line_parameter.is_some() {
                "lines"
            } else {
                "draws"
            }
        );
        let change = t.changes.first().map_or(String::new(), |c| {
            format!(
                "{} = {}{}",
                c.param,
                format_significant(c.new, 7),
                if c.old > 0.0 {
                    format!(
                        " (from {}, {:+.1} %)",
                        format_significant(c.old, 7),
                        100.0 * c.relative_change
                    )
                } else {
                    String::new()
                }
            )
        });
        let target = p(t.max_probability);
        b.push(Block::Paragraph(match t.status {
            AdviceStatus::Optimal => format!(
                "The least damping for a probability of at most {target} (design.max_probability), as stickslip \
                 min-damping finds it: {change}; its probability is {checked}."
            ),
            AdviceStatus::Infeasible => format!(
                "No damping within design.max_damping_ratio brings the probability to at most {target} \
                 (design.max_probability): at {change} it is {checked}."
            ),
            _ => format!(
                "The least damping found for a probability of at most {target} (design.max_probability), {change}, \
                 failed its check: its probability is {checked}, not below the target."
            ),
        }));
    }
    b
}

/// "Safe regions": the maps (after the trend figures) and the universal chart (the last figure).
fn safe_region_blocks(g: &Guideline) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "safe-region",
        text: "Safe regions".into(),
    });
    let maps_start = 1 + g.trends.len();
    b.push(Block::Paragraph(format!(
        "Each map varies the damping ratio and one parameter over its report range, with a velocity margin of at \
         least {}, every other parameter at the design's value{}.",
        n(g.margin_target),
        if g.envelope_text.is_empty() {
            ""
        } else {
            " — not the envelope's worst case, which the least-damping figures above take: a point the maps show as \
             safe can still stick elsewhere in the envelope"
        }
    )));
    for i in 0..g.maps.len() {
        b.push(Block::Figure(maps_start + i));
    }
    let model = g.design.friction().model();
    b.push(Block::Paragraph(if !g.design.drive().is_ideal() {
        format!(
            "The universal chart holds for the stiction model on the ideal drive only: this design, driven by a motor, \
             is drawn at β = {}, ζ = {} for orientation, but its own boundary is the one in the maps above, not ζ*(β).",
            n(g.beta),
            n(g.design.damping_ratio()),
        )
    } else if model == crate::model::friction::FrictionModel::Stiction {
        format!(
            "On the universal chart this design sits at β = {}, ζ = {}; the critical damping ratio there is ζ*(β) = {}, \
             so the design {}.",
            n(g.beta),
            n(g.design.damping_ratio()),
            format_significant(g.critical_damping_ratio, 7),
            if g.design.damping_ratio() > g.critical_damping_ratio {
                "is free of stick-slip"
            } else {
                "sticks"
            }
        )
    } else {
        format!(
            "The universal chart holds for the stiction model only: this {} design is drawn at β = {}, ζ = {} for \
             orientation, but its own boundary is the one in the maps above, not ζ*(β).",
            model.name(),
            n(g.beta),
            n(g.design.damping_ratio()),
        )
    }));
    b.push(Block::Figure(maps_start + g.maps.len()));
    b
}

/// "Recommendations": the cheapest changes that remove stick-slip and each parameter alone.
fn recommendation_blocks(g: &Guideline) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "recommendations",
        text: "Recommendations".into(),
    });
    let r = &g.recommendations;
    b.push(Block::Paragraph(format!(
        "The cheapest changes that remove stick-slip{} with a velocity margin of at least {}, ranked by cost (cost is \
         {}). {} {}",
        if g.envelope_text.is_empty() {
            ""
        } else {
            " over the envelope"
        },
        n(g.recommendation_margin),
        cost_text(&g.recommendation_costs),
        if g.margin_is_default {
            "That margin is the report's default, so that a fix has room (design.margin sets it)."
        } else {
            "That margin is the problem's design.margin."
        },
        if g.own_vary {
            "The parameters, bounds and costs are the problem's [[design.vary]].".to_string()
        } else {
            format!(
                "They change only what a designer controls — {} — each within its report range or a factor of 3 of \
                 its value, all at cost 1; the friction changes only if the problem's [[design.vary]] lists it.",
                g.recommendation_costs
                    .iter()
                    .map(|(f, _)| f.path())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
    )));
    let mut rows = Vec::new();
    if r.status == AdviceStatus::Optimal {
        let changed: Vec<String> = r
            .changes
            .iter()
            .filter(|c| c.cost > 1e-9)
            .map(|c| format!("{}: {} → {}", c.param, n(c.old), n(c.new)))
            .collect();
        rows.push(vec![
            "best combined change".into(),
            changed.join("; "),
            n(r.cost),
            n(r.margin),
        ]);
    }
    for a in &r.alternatives {
        rows.push(vec![
            format!("{} alone", a.param),
            match a.status {
                AdviceStatus::Optimal => format!("to {}", n(a.new)),
                _ => format!("not enough within bounds (best {})", n(a.new)),
            },
            if a.status == AdviceStatus::Optimal {
                n(a.cost)
            } else {
                "—".into()
            },
            n(a.margin),
        ]);
    }
    b.push(Block::Table {
        class: "recommendations",
        header: vec![
            "option".into(),
            "change".into(),
            "cost".into(),
            "worst-case margin".into(),
        ],
        rows,
    });
    b
}

/// "How these numbers were obtained": the model, engine, margin and optimiser actually used.
fn method_blocks(g: &Guideline, command: &str) -> Vec<Block> {
    let d = &g.design;
    let f = d.friction();
    let mut b = Vec::new();
    b.push(Block::Heading {
        id: "method",
        text: "How these numbers were obtained".into(),
    });
    b.push(Block::List(vec![
        format!("Friction model: {}; damper: {}.", f.model().name(), d.damper().name()),
        engine_text(&g.method, d),
        margin_text(&g.method, d),
        "Cheapest changes by sequential quadratic programming, each step solved by clarabel, with the cost split exactly."
            .into(),
        format!("Produced by stickslip {} with: {command}", env!("CARGO_PKG_VERSION")),
    ]));
    b
}

/// How the report's metrics, trends and maps were simulated: the engine of
/// `method`, with its tolerances when it integrates.
fn engine_text(method: &Method, design: &crate::model::design::Design) -> String {
    let model = design.friction().model();
    let tolerances = format!(
        "relative tolerance {}, absolute tolerance {} times each state's scale",
        format_significant(method.tolerances().rtol, 4),
        format_significant(method.tolerances().atol, 4),
    );
    if !design.drive().is_ideal() {
        return format!(
            "Engine: numerical, for the {} model driven by a motor — the drive train (motor angle and speed, the \
             speed loop's integrator, block position and velocity{}) integrated phase by phase with error control \
             ({}, diffsol); break-away, stick and the torque limit are events located on the dense output; {tolerances}.",
            model.name(),
            if model == FrictionModel::Lugre { ", LuGre's bristle" } else { "" },
            if model == FrictionModel::Lugre { "BDF" } else { "explicit Runge–Kutta, tsit45" },
        );
    }
    match method.engine() {
        Engine::Exact => {
            "Engine: the exact solution of the stiction model — each slip a free damped oscillator in closed \
                          form, each stick a linear force ramp; stick instants found by bracketed Newton iteration to \
                          machine precision."
                .into()
        }
        Engine::Numerical => {
            let integration = if model == FrictionModel::Lugre {
                "the LuGre bristle model as one stiff system in (x, v, z), integrated by BDF (diffsol); the block \
                 counts as stuck while its velocity is below the stuck velocity"
            } else {
                "each slip integrated by explicit Runge–Kutta (tsit45, diffsol), each stick a linear force ramp \
                 with an exact break-away instant"
            };
            format!(
                "Engine: numerical, for the {} model — {integration}; events located on the dense output; {tolerances}.",
                model.name(),
            )
        }
    }
}

/// How the velocity margin (and what is searched on it) was computed.
fn margin_text(method: &Method, design: &crate::model::design::Design) -> String {
    let model = design.friction().model();
    // The same searches for every engine: roots of the margin for boundaries,
    // bisection on the requirement itself (robust where the margin jumps) for answers.
    let searches = "boundaries by Brent's method (argmin) to 1e-13 relative, least damping and one-parameter \
                    changes by bisection on the requirement to 1e-13 relative";
    if !design.drive().is_ideal() {
        return format!(
            "Velocity margin M = v_min/u of the drive train's motion from rest, carried on after its first break-away \
             with forward friction{} as if the block could not stick again, until its oscillation has decayed or for \
             the default duration, v_min the least block velocity after its first peak; {searches}.",
            if model == FrictionModel::Lugre {
                " on LuGre's steady-state curve g(v) + σ2 v"
            } else {
                ""
            }
        );
    }
    match method.engine() {
        Engine::Exact => {
            format!("Velocity margin M = v_min/u of the free oscillation after a break-away at F_s, in closed form; {searches}.")
        }
        Engine::Numerical => format!(
            "Velocity margin M = v_min/u of a slip from a break-away at F_s, carried on past v = 0 with forward \
             friction{} and integrated numerically to the same tolerances until the velocity minimum after its \
             first peak (no closed form for this model); {searches}.",
            if model == FrictionModel::Lugre {
                " on LuGre's steady-state curve g(v) + σ2 v (bristles in equilibrium)"
            } else {
                ""
            }
        ),
    }
}

/// The cost of the recommendations, from the cost model of each varied parameter.
fn cost_text(costs: &[(Field, CostModel)]) -> String {
    let log = "the weighted relative change Σ w |ln(new/old)|";
    let linear = "the weighted absolute change Σ w |new − old|, in each parameter's unit";
    if costs.iter().all(|(_, m)| *m == CostModel::Log) {
        return log.into();
    }
    if costs.iter().all(|(_, m)| *m == CostModel::Linear) {
        return linear.into();
    }
    let names = |model: CostModel| {
        costs
            .iter()
            .filter(|(_, m)| *m == model)
            .map(|(f, _)| f.path())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "a sum over the changed parameters: w |ln(new/old)| for {}, w |new − old| in the parameter's unit for {}",
        names(CostModel::Log),
        names(CostModel::Linear)
    )
}

/// Escape text for HTML.
pub(crate) fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{font-size:1.7em;border-bottom:2px solid #444}h2{margin-top:2em;border-bottom:1px solid #bbb}\
table{border-collapse:collapse;margin:1em 0;width:100%}th,td{border:1px solid #bbb;padding:.35em .6em;text-align:left;vertical-align:top}\
th{background:#eee}td.holds{background:#dff0d8}td.holds-only-in-a-range{background:#fcf8e3}td.does-not-hold{background:#f2dede}\
figure{margin:1.5em 0;page-break-inside:avoid;break-inside:avoid}figure svg{max-width:100%;height:auto;display:block}\
figcaption{font-size:.9em;color:#555}table.claims,tr{page-break-inside:avoid;break-inside:avoid}\
@media print{body{margin:0;max-width:none}h2{page-break-after:avoid;break-after:avoid}figure svg{width:100%;max-width:100%;height:auto;margin:0}\
figure,table.claims{page-break-inside:avoid;break-inside:avoid}}";

/// The whole report as one self-contained HTML page.
pub fn html(g: &Guideline, figures: &[Figure], blocks: &[Block]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape_html(&g.title),
        escape_html(&g.title)
    );
    for block in blocks {
        match block {
            Block::Heading { id, text } => out.push_str(&format!("<h2 id=\"{id}\">{}</h2>\n", escape_html(text))),
            Block::Paragraph(text) => out.push_str(&format!("<p>{}</p>\n", escape_html(text))),
            Block::List(items) => {
                out.push_str("<ul>\n");
                for item in items {
                    out.push_str(&format!("<li>{}</li>\n", escape_html(item)));
                }
                out.push_str("</ul>\n");
            }
            Block::Figure(i) => {
                let fig = &figures[*i];
                out.push_str(&format!(
                    "<figure id=\"{}\">\n{}\n<figcaption>{}</figcaption>\n</figure>\n",
                    escape_html(fig.file.trim_end_matches(".svg")),
                    fig.svg.trim(),
                    escape_html(&fig.caption)
                ));
            }
            Block::Table { class, header, rows } => {
                out.push_str(&format!("<table class=\"{class}\">\n<thead><tr>"));
                for h in header {
                    out.push_str(&format!("<th>{}</th>", escape_html(h)));
                }
                out.push_str("</tr></thead>\n<tbody>\n");
                for row in rows {
                    out.push_str("<tr>");
                    for cell in row {
                        let verdict_class = cell.replace(' ', "-");
                        let is_verdict = *class == "claims"
                            && [Verdict::Holds, Verdict::HoldsOnlyInRange, Verdict::DoesNotHold]
                                .iter()
                                .any(|v| v.text() == cell);
                        if is_verdict {
                            out.push_str(&format!("<td class=\"{verdict_class}\">{}</td>", escape_html(cell)));
                        } else {
                            out.push_str(&format!("<td>{}</td>", escape_html(cell)));
                        }
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</tbody>\n</table>\n");
            }
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}

/// Markdown text: `<` and `>` escaped too, since Markdown viewers render inline HTML.
fn markdown_text(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn markdown_cell(text: &str) -> String {
    markdown_text(text).replace('|', "\\|").replace('\n', " ")
}

/// The whole report as Markdown, figures as SVG files beside it.
pub fn markdown(g: &Guideline, figures: &[Figure], blocks: &[Block]) -> String {
    let mut out = format!("# {}\n\n", markdown_text(&g.title));
    for block in blocks {
        match block {
            Block::Heading { text, .. } => out.push_str(&format!("## {}\n\n", markdown_text(text))),
            Block::Paragraph(text) => out.push_str(&format!("{}\n\n", markdown_text(text))),
            Block::List(items) => {
                for item in items {
                    out.push_str(&format!("- {}\n", markdown_text(item)));
                }
                out.push('\n');
            }
            Block::Figure(i) => {
                let fig = &figures[*i];
                out.push_str(&format!(
                    "![{}]({})\n\n*{}*\n\n",
                    markdown_cell(&fig.caption),
                    fig.file,
                    markdown_text(&fig.caption)
                ));
            }
            Block::Table { header, rows, .. } => {
                out.push_str(&format!(
                    "| {} |\n",
                    header.iter().map(|h| markdown_cell(h)).collect::<Vec<_>>().join(" | ")
                ));
                out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
                for row in rows {
                    out.push_str(&format!(
                        "| {} |\n",
                        row.iter().map(|c| markdown_cell(c)).collect::<Vec<_>>().join(" | ")
                    ));
                }
                out.push('\n');
            }
        }
    }
    out
}
