//! SVG figures (plotters, SVG backend, no system fonts needed).
//!
//! Sizes are chosen for print: every figure is [`WIDTH`] pixels wide and its
//! smallest text is `SMALL` (plotters' size; the SVG's `font-size` is that
//! over 1.24), so that at the 17 cm text width of an A4 page no text is
//! smaller than 9 pt. Two things plotters' SVG backend cannot do are done on
//! its text afterwards, by `finish`: dashed strokes (a dashed line and its
//! legend sample are drawn in a stand-in colour, then given their colour and
//! one `stroke-dasharray`), and heat-map cells (a stand-in rectangle drawn in
//! their place in the drawing order is replaced by one `<path>` per colour,
//! each cell a run of equal colour along a row, so a map of 101 × 101 cells
//! is tens of kilobytes while its boundary stays an exact polyline).

use std::fmt::Write as _;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

use crate::engine::trajectory::{MotorState, State};
use crate::model::design::Design;
use crate::model::units::Units;
use crate::query::figures::FigureData;
use crate::query::guideline::Trend;
use crate::query::risk::figures::{ProbabilityCurve, RiskBoundary};
use crate::query::safe_region::{AxisRange, Boundary2d, SafeIntervals};
use crate::report::format_significant;

/// Width of every figure in pixels: with `SMALL` text, 9 pt at 17 cm.
pub const WIDTH: u32 = 800;
/// The smallest text: tick labels, legends, the colour scale.
const SMALL: u32 = 19;
/// Axis titles.
const MEDIUM: u32 = 20;
/// Figure titles.
const LARGE: u32 = 22;
/// Room right of a chart for half of its last tick label.
const RIGHT_MARGIN: u32 = 34;
/// Length of a legend's line sample, long enough to show a dash pattern.
const SAMPLE: i32 = 30;

/// Stand-in colours of dashed strokes and the colour [`finish`] gives them.
const DASHED_BLACK: RGBColor = RGBColor(1, 1, 1);
const DASHED_RED: RGBColor = RGBColor(254, 1, 1);
const DASHES: [(RGBColor, RGBColor); 2] = [(DASHED_BLACK, BLACK), (DASHED_RED, RED)];
/// The dash pattern of every dashed line and its legend sample.
pub const DASH_PATTERN: &str = "8 5";
/// Stand-in colour of the rectangle that [`finish`] replaces by the heat map's cells.
const CELLS_SLOT: RGBColor = RGBColor(1, 2, 3);
/// Colour levels of a heat map's scale.
const LEVELS: usize = 64;
/// The measured signals of `fit.svg`, light enough to show the fitted line on them.
const MEASURED: RGBColor = RGBColor(150, 190, 235);
/// Marker of the current design on the maps and the universal chart.
const DESIGN: RGBColor = BLUE;

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// The SVG text as plotters left it, with dashed strokes given their colour
/// and pattern, and the heat map's `cells` (if any) in place of their stand-in.
fn finish(mut svg: String, cells: Option<&str>) -> String {
    for (stand_in, colour) in DASHES {
        svg = svg.replace(
            &format!("stroke=\"{}\"", hex(stand_in)),
            &format!("stroke=\"{}\" stroke-dasharray=\"{DASH_PATTERN}\"", hex(colour)),
        );
    }
    if let Some(cells) = cells {
        let slot = format!("fill=\"{}\"", hex(CELLS_SLOT));
        if let Some(at) = svg.find(&slot) {
            let start = svg[..at].rfind('<').unwrap_or(at);
            let end = svg[at..].find("/>\n").map_or(svg.len(), |e| at + e + 3);
            svg.replace_range(start..end, cells);
        }
    }
    svg
}

/// The legend of a 2-D chart, in one style for every figure.
fn draw_legend<'a, DB: DrawingBackend + 'a, Y: plotters::coord::ranged1d::Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", SMALL))
        .legend_area_size(SAMPLE + 8)
        .draw()
        .map_err(draw_error)
}

/// A legend's line sample in `style`.
fn sample(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + SAMPLE, y)], style)
}

/// A legend's filled-box sample.
fn swatch(colour: RGBColor) -> impl Fn((i32, i32)) -> Rectangle<(i32, i32)> {
    move |(x, y)| Rectangle::new([(x, y - 6), (x + SAMPLE, y + 6)], colour.filled())
}

/// The legend corner farthest from `at` in the chart `x × y`, so that the
/// legend never covers the point.
fn far_corner(x: (f64, f64), y: (f64, f64), at: (f64, f64)) -> SeriesLabelPosition {
    let left = at.0 < 0.5 * (x.0 + x.1);
    let low = at.1 < 0.5 * (y.0 + y.1);
    match (left, low) {
        (true, true) => SeriesLabelPosition::UpperRight,
        (true, false) => SeriesLabelPosition::LowerRight,
        (false, true) => SeriesLabelPosition::UpperLeft,
        (false, false) => SeriesLabelPosition::LowerLeft,
    }
}

/// `lo..hi` widened by 4 % of its span at each end that `mark` lies within
/// 2 % of, so that a mark at the end of a range is drawn inside the plot
/// rather than on its axis.
fn padded(lo: f64, hi: f64, mark: f64) -> (f64, f64) {
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 || !mark.is_finite() {
        return (lo, hi);
    }
    let near = |end: f64| (mark - end).abs() <= 0.02 * span;
    (
        if near(lo) { lo - 0.04 * span } else { lo },
        if near(hi) { hi + 0.04 * span } else { hi },
    )
}

/// Estimated width in pixels of `text` in sans-serif at plotters' `size`:
/// 0.62 em a character, generous for digits and lower case.
fn text_width(text: &str, size: u32) -> i32 {
    (0.62 * f64::from(size) / 1.24 * text.chars().count() as f64).ceil() as i32
}

/// `area` below its title, which is drawn centred at [`LARGE`] size, or in
/// two lines at [`MEDIUM`] size when it is too long for one: before and after
/// its " — " (the fixed values of a sweep's figure) or else at a space near its middle.
fn titled<'a>(
    area: &DrawingArea<SVGBackend<'a>, plotters::coord::Shift>,
    title: &str,
) -> Result<DrawingArea<SVGBackend<'a>, plotters::coord::Shift>, String> {
    let width = area.dim_in_pixel().0 as i32;
    let lines: Vec<String> = if text_width(title, LARGE) <= width - 20 {
        vec![title.to_string()]
    } else if let Some((a, b)) = title.split_once(" — ") {
        vec![a.to_string(), b.to_string()]
    } else {
        let middle = title.len() / 2;
        let cut = title
            .match_indices(' ')
            .map(|(i, _)| i)
            .min_by_key(|&i| i.abs_diff(middle))
            .unwrap_or(title.len());
        vec![title[..cut].to_string(), title[cut..].trim().to_string()]
    };
    let size = if lines.len() == 1 { LARGE } else { MEDIUM };
    let style = ("sans-serif", size)
        .into_font()
        .color(&BLACK)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ));
    let line_height = (f64::from(size) * 1.15).ceil() as i32;
    for (k, line) in lines.iter().enumerate() {
        area.draw_text(line, &style, (width / 2, 6 + k as i32 * line_height))
            .map_err(draw_error)?;
    }
    Ok(area.margin(10 + lines.len() as i32 * line_height, 0, 0, 0))
}

/// Drawing errors carry no data worth keeping; the renderer reports them as text.
fn draw_error(e: impl std::fmt::Display) -> String {
    format!("cannot draw the figure: {e}")
}

fn range_of(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() || !hi.is_finite() {
        return 0.0..1.0;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad)..(hi + pad)
}

/// The axis and curve labels of a time response, in a design's units.
struct ResponseLabels {
    displacement: &'static str,
    velocity: &'static str,
    friction: &'static str,
    torque: &'static str,
    load_position: &'static str,
    load_velocity: &'static str,
    /// The dashed lines' names with a motor: its set-point's position and speed.
    set_point: (&'static str, &'static str),
    /// The dashed lines' names for the ideal drive.
    driver: (&'static str, &'static str),
}

/// Height of one panel of the time response (px).
const RESPONSE_PANEL: u32 = 320;

/// Displacement, velocity and friction force against time, one panel each,
/// like the reference paper's Fig. 3; the driver's position and velocity are
/// drawn dashed for comparison. Where the samples carry a motor, its speed is
/// drawn beside the block's, the dashed lines are the motor's set-point (the
/// motor itself does not follow `u t` exactly), and a fourth panel shows the
/// motor's torque.
/// The labels are the design's units' ([`Units`]): a rotary load's angle,
/// speed and friction torque.
pub fn time_response_svg(title: &str, samples: &[State], design: &Design) -> Result<String, String> {
    let drive_velocity = design.drive_velocity();
    let motor = samples.first().is_some_and(|s| s.motor.is_some());
    type Curve<'a> = (&'a str, RGBColor, Box<dyn Fn(&State) -> f64 + 'a>);
    let motor_value = |value: fn(&MotorState) -> f64| move |s: &State| s.motor.as_ref().map_or(f64::NAN, value);
    let labels = match design.units() {
        Units::Linear => ResponseLabels {
            displacement: "displacement [m]",
            velocity: "velocity [m/s]",
            friction: "friction force [N]",
            torque: "motor torque [N]",
            load_position: "block x",
            load_velocity: "block v",
            set_point: ("set-point u t", "set-point u"),
            driver: ("driver y = u t", "driver u"),
        },
        Units::Rotary => ResponseLabels {
            displacement: "angle [rad]",
            velocity: "speed [rad/s]",
            friction: "friction torque [N·m]",
            torque: "motor torque [N·m]",
            load_position: "load θ",
            load_velocity: "load ω",
            set_point: ("set-point Ω t", "set-point Ω"),
            driver: ("driver angle Ω t", "driver Ω"),
        },
    };
    let (position, speed) = match motor {
        true => labels.set_point,
        false => labels.driver,
    };
    let mut velocities: Vec<Curve> = vec![(labels.load_velocity, RED, Box::new(|s: &State| s.v))];
    if motor {
        velocities.push(("motor speed", BLUE, Box::new(motor_value(|m| m.speed))));
    }
    velocities.push((speed, DASHED_BLACK, Box::new(move |_: &State| drive_velocity)));
    let mut specs: Vec<(&str, Vec<Curve>)> = vec![
        (
            labels.displacement,
            vec![
                (labels.load_position, BLUE, Box::new(|s: &State| s.x)),
                (position, DASHED_BLACK, Box::new(move |s: &State| drive_velocity * s.t)),
            ],
        ),
        (labels.velocity, velocities),
        (
            labels.friction,
            vec![("friction", RGBColor(0, 140, 0), Box::new(|s: &State| s.friction_force))],
        ),
    ];
    if motor {
        specs.push((
            labels.torque,
            vec![(
                "motor torque",
                RGBColor(150, 60, 0),
                Box::new(motor_value(|m| m.torque)),
            )],
        ));
    }
    let mut svg = String::new();
    {
        let height = RESPONSE_PANEL * specs.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        let panels = root.split_evenly((specs.len(), 1));
        let t_end = samples.last().map_or(1.0, |s| s.t).max(f64::MIN_POSITIVE);
        for (panel, (y_label, curves)) in panels.iter().zip(specs) {
            let y_range = range_of(curves.iter().flat_map(|(_, _, f)| samples.iter().map(f)));
            // Head room for the legend above the curves.
            let y_range = if curves.len() > 1 {
                y_range.start..y_range.end + 0.35 * (y_range.end - y_range.start)
            } else {
                y_range
            };
            let curves: Vec<TimeCurve> = curves
                .iter()
                .map(|(name, color, f)| {
                    let points = samples.iter().map(|s| (s.t, f(s))).collect();
                    (*name, ShapeStyle::from(color).stroke_width(2), points)
                })
                .collect();
            time_panel(panel, &RESPONSE_AXES, 0.0..t_end, y_range, y_label, curves)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// A curve of a panel against time: its legend name, line style and `(t, value)` points.
type TimeCurve<'a> = (&'a str, ShapeStyle, Vec<(f64, f64)>);

/// The axes of a stack of panels against time: the time axis's name, the label
/// areas' sizes (px) and the count of value ticks.
struct TimeAxes {
    x_desc: &'static str,
    x_area: u32,
    y_area: u32,
    y_labels: usize,
}

/// The simulated time response's panels.
const RESPONSE_AXES: TimeAxes = TimeAxes {
    x_desc: "time t [s]",
    x_area: 48,
    y_area: 78,
    y_labels: 6,
};

/// A measured record's panels (its own clock).
const RECORD_AXES: TimeAxes = TimeAxes {
    x_desc: "record time t [s]",
    x_area: 40,
    y_area: 90,
    y_labels: 5,
};

/// A friction record's force against its velocity (the hysteresis loop).
const VELOCITY_AXES: TimeAxes = TimeAxes {
    x_desc: "velocity v [m/s]",
    x_area: 40,
    y_area: 90,
    y_labels: 5,
};

/// [`VELOCITY_AXES`] in rotary units.
const SPEED_AXES: TimeAxes = TimeAxes {
    x_desc: "speed ω [rad/s]",
    ..VELOCITY_AXES
};

/// One panel against time: its axes and mesh over `t` and `y`, the curves, and
/// a legend in the upper left when there are several.
fn time_panel(
    panel: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    axes: &TimeAxes,
    t: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    y_desc: &str,
    curves: Vec<TimeCurve>,
) -> Result<(), String> {
    let mut chart = ChartBuilder::on(panel)
        .margin(8)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(axes.x_area)
        .y_label_area_size(axes.y_area)
        .build_cartesian_2d(t, y)
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_desc)
        .y_desc(y_desc)
        .x_labels(8)
        .y_labels(axes.y_labels)
        .label_style(("sans-serif", SMALL))
        .axis_desc_style(("sans-serif", MEDIUM))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(draw_error)?;
    let several = curves.len() > 1;
    for (name, style, points) in curves {
        chart
            .draw_series(LineSeries::new(points, style))
            .map_err(draw_error)?
            .label(name)
            .legend(sample(style));
    }
    if several {
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

/// Edges of the cells centred on the samples `v`: half-way between
/// neighbours, the outer ones at the first and last sample.
fn edges(v: &[f64]) -> Vec<f64> {
    let mut e = Vec::with_capacity(v.len() + 1);
    if let (Some(&first), Some(&last)) = (v.first(), v.last()) {
        e.push(first);
        e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        e.push(last);
    }
    e
}

/// Filled cells centred on the samples `xs × ys`, coloured by `colour(i, j)`,
/// as SVG text: one `<path>` per colour, each horizontal run of equal colour
/// one rectangle of it, in the pixel positions `to_px` gives.
fn cell_paths(
    xs: &[f64],
    ys: &[f64],
    to_px: impl Fn(f64, f64) -> (i32, i32),
    colour: impl Fn(usize, usize) -> RGBColor,
) -> String {
    let (xe, ye) = (edges(xs), edges(ys));
    if xe.is_empty() || ye.is_empty() {
        return String::new();
    }
    let px: Vec<i32> = xe.iter().map(|&x| to_px(x, ye[0]).0).collect();
    let py: Vec<i32> = ye.iter().map(|&y| to_px(xe[0], y).1).collect();
    let mut paths: Vec<(RGBColor, String)> = Vec::new();
    for j in 0..ys.len() {
        let (top, bottom) = (py[j].min(py[j + 1]), py[j].max(py[j + 1]));
        if top == bottom {
            continue;
        }
        let mut i = 0;
        while i < xs.len() {
            let c = colour(i, j);
            let mut k = i + 1;
            while k < xs.len() && colour(k, j) == c {
                k += 1;
            }
            let (left, right) = (px[i].min(px[k]), px[i].max(px[k]));
            if right > left {
                let slot = match paths.iter().position(|p| p.0 == c) {
                    Some(s) => s,
                    None => {
                        paths.push((c, String::new()));
                        paths.len() - 1
                    }
                };
                let _ = write!(paths[slot].1, "M{left} {top}H{right}V{bottom}H{left}Z");
            }
            i = k;
        }
    }
    let mut out = String::from("<g class=\"cells\" shape-rendering=\"crispEdges\" stroke=\"none\">\n");
    for (c, d) in paths {
        let _ = writeln!(out, "<path fill=\"{}\" d=\"{d}\"/>", hex(c));
    }
    out.push_str("</g>\n");
    out
}

/// The stand-in that [`finish`] replaces by the cells: drawn where the cells
/// belong in the drawing order (after the axes, before the curves).
fn cells_slot<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    at: (f64, f64),
) -> Result<(), String> {
    chart
        .draw_series([Rectangle::new([at, at], CELLS_SLOT.filled())])
        .map_err(draw_error)?;
    Ok(())
}

/// Colour level (`0..LEVELS`) of a metric value scaled to `[lo, hi]`; `None` where undefined.
fn level(v: f64, lo: f64, hi: f64) -> Option<usize> {
    if !v.is_finite() {
        return None;
    }
    let t = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Some((t * (LEVELS - 1) as f64).round() as usize)
}

/// Colour of a level; grey where undefined.
fn level_color(level: Option<usize>) -> RGBColor {
    match level {
        Some(l) => ViridisRGB::get_color(l as f64 / (LEVELS - 1) as f64),
        None => RGBColor(200, 200, 200),
    }
}

/// Colour of a metric value scaled to `[lo, hi]`, one of [`LEVELS`]; grey where undefined.
fn value_color(v: f64, lo: f64, hi: f64) -> RGBColor {
    level_color(level(v, lo, hi))
}

fn finite_range<'a>(rows: impl Iterator<Item = &'a Vec<f64>>) -> (f64, f64) {
    let r = range_of(rows.flatten().copied().filter(|v| v.is_finite()));
    // range_of pads by 5%; the colour scale wants the data's own range.
    let pad = (r.end - r.start) / 1.1 * 0.05;
    (r.start + pad, r.end - pad)
}

fn metric_label(figure: &FigureData) -> String {
    if figure.metric_unit.is_empty() {
        figure.metric.to_string()
    } else {
        format!("{} [{}]", figure.metric, figure.metric_unit)
    }
}

/// Indices `0..n` thinned to at most `most`, the first and last kept.
fn thinned(n: usize, most: usize) -> Vec<usize> {
    if n <= most || most < 2 {
        return (0..n).collect();
    }
    let stride = (n - 1).div_ceil(most - 1);
    let mut out: Vec<usize> = (0..n).step_by(stride).collect();
    if out.last() != Some(&(n - 1)) {
        out.push(n - 1);
    }
    out
}

/// Most mesh lines of a surface per axis.
const SURFACE_MESH: usize = 31;

/// The metric over the two parameters as a 3-D surface (the reference
/// paper's Figs. 4–6), on the finer of the sweep's grid and the map's,
/// thinned to at most 31 lines per axis.
pub fn sweep_surface_svg(figure: &FigureData) -> Result<String, String> {
    let (xs_all, ys_all, values) =
        if figure.map_x.len() * figure.map_y.len() > figure.x.values.len() * figure.y.values.len() {
            (&figure.map_x, &figure.map_y, &figure.map)
        } else {
            (&figure.x.values, &figure.y.values, &figure.surface)
        };
    let (ix, iy) = (thinned(xs_all.len(), SURFACE_MESH), thinned(ys_all.len(), SURFACE_MESH));
    let xs: Vec<f64> = ix.iter().map(|&i| xs_all[i]).collect();
    let ys: Vec<f64> = iy.iter().map(|&j| ys_all[j]).collect();
    let grid: Vec<Vec<f64>> = ix.iter().map(|&i| iy.iter().map(|&j| values[i][j]).collect()).collect();
    let mut svg = String::new();
    {
        let canvas = SVGBackend::with_string(&mut svg, (WIDTH, 720)).into_drawing_area();
        canvas.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&canvas, &figure.title)?;
        let (x_lo, x_hi) = figure.x.range();
        let (y_lo, y_hi) = figure.y.range();
        let (z_lo, z_hi) = finite_range(grid.iter());
        let z_top = if z_hi > z_lo { z_hi } else { z_lo + 1.0 };
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .margin_bottom(40)
            .margin_right(90)
            .build_cartesian_3d(x_lo..x_hi, z_lo..z_top, y_lo..y_hi)
            .map_err(draw_error)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.6;
            p.pitch = 0.35;
            p.scale = 0.72;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .light_grid_style(BLACK.mix(0.08))
            .max_light_lines(1)
            .x_labels(5)
            .y_labels(5)
            .z_labels(5)
            .label_style(("sans-serif", SMALL))
            .draw()
            .map_err(draw_error)?;
        let lookup = |values: &[f64], v: f64| values.iter().position(|&w| w == v).unwrap_or(0);
        let height = |xv: f64, yv: f64| {
            let h = grid[lookup(&xs, xv)][lookup(&ys, yv)];
            if h.is_finite() {
                h
            } else {
                z_lo
            }
        };
        let style = |h: &f64| value_color(*h, z_lo, z_top).mix(0.9).filled();
        chart
            .draw_series(SurfaceSeries::xoz(xs.iter().copied(), ys.iter().copied(), height).style_func(&style))
            .map_err(draw_error)?;
        // Each title beyond the tick labels of the edge that carries its
        // axis's ticks (the y title left-aligned right of them), moved inwards
        // where it would run off the canvas.
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let labels = [
            (
                figure.axis_label(&figure.x),
                (0.5 * (x_lo + x_hi), z_lo, y_hi + 0.42 * (y_hi - y_lo)),
                HPos::Center,
                (0, 0),
            ),
            (
                figure.axis_label(&figure.y),
                (x_hi, z_lo, 0.5 * (y_lo + y_hi)),
                HPos::Left,
                (60, 16),
            ),
            (
                metric_label(figure),
                (x_lo, z_top + 0.1 * (z_top - z_lo), y_lo),
                HPos::Center,
                (0, 0),
            ),
        ];
        for (text, at, h_pos, (dx, dy)) in labels {
            let (px, py) = chart.as_coord_spec().translate(&at);
            let width = text_width(&text, MEDIUM);
            let (lo, hi) = match h_pos {
                HPos::Left => (6, WIDTH as i32 - width - 6),
                _ => (width / 2 + 6, WIDTH as i32 - width / 2 - 6),
            };
            let style = ("sans-serif", MEDIUM)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(h_pos, VPos::Center));
            canvas
                .draw_text(&text, &style, ((px + dx).clamp(lo, hi.max(lo)), py + dy))
                .map_err(draw_error)?;
        }
        canvas.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// Radius of a sweep grid point's dot.
const DOT: i32 = 4;

/// A map's chart on the drawing area of an SVG figure.
type MapChart<'c, 'b> = ChartContext<'c, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What a map over two parameters shows: cells coloured over the plane, a
/// boundary traced across them, and what the figure draws below the boundary
/// (`under`) and above it (`over`) before its legend.
struct Map<'a> {
    /// The axes' ranges and labels.
    x: (f64, f64),
    y: (f64, f64),
    labels: (String, String),
    /// Tick labels on each axis; light grid lines or none.
    ticks: usize,
    grid_lines: bool,
    /// The cells' centres and the colour of cell `(i, j)`.
    xs: &'a [f64],
    ys: &'a [f64],
    colour: &'a dyn Fn(usize, usize) -> RGBColor,
    /// The boundary's branches, their style and the legend's name of them.
    boundary: &'a [Vec<(f64, f64)>],
    boundary_style: ShapeStyle,
    boundary_label: &'a str,
    legend: SeriesLabelPosition,
}

/// Draw `map` on `area`: axes, the cells' slot, `under`, the boundary,
/// `over`, the legend. Its cells, for [`finish`].
fn draw_map<'c, 'b: 'c>(
    area: &'c DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    map: Map<'_>,
    under: impl FnOnce(&mut MapChart<'c, 'b>) -> Result<(), String>,
    over: impl FnOnce(&mut MapChart<'c, 'b>) -> Result<(), String>,
) -> Result<String, String> {
    let ((x_lo, x_hi), (y_lo, y_hi)) = (map.x, map.y);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(56)
        .y_label_area_size(78)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(draw_error)?;
    let mut mesh = chart.configure_mesh();
    if map.grid_lines {
        mesh.light_line_style(BLACK.mix(0.05));
    } else {
        mesh.disable_mesh();
    }
    mesh.x_desc(&map.labels.0)
        .y_desc(&map.labels.1)
        .x_labels(map.ticks)
        .y_labels(map.ticks)
        .label_style(("sans-serif", SMALL))
        .axis_desc_style(("sans-serif", MEDIUM))
        .draw()
        .map_err(draw_error)?;
    let cells = cell_paths(map.xs, map.ys, |x, y| chart.backend_coord(&(x, y)), map.colour);
    cells_slot(&mut chart, (x_lo, y_lo))?;
    under(&mut chart)?;
    for (k, branch) in map.boundary.iter().enumerate() {
        let series = chart
            .draw_series(LineSeries::new(branch.iter().copied(), map.boundary_style))
            .map_err(draw_error)?;
        if k == 0 {
            series.label(map.boundary_label).legend(sample(map.boundary_style));
        }
    }
    over(&mut chart)?;
    draw_legend(&mut chart, map.legend)?;
    Ok(cells)
}

/// The metric over a fine grid as a heat map with a colour scale, the
/// sweep's grid points, and the exact stick-slip boundary (`M = 0`).
pub fn sweep_map_svg(figure: &FigureData) -> Result<String, String> {
    let mut svg = String::new();
    let cells;
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, &figure.title)?;
        let (main, scale_area) = root.split_horizontally(WIDTH - 150);
        let (v_lo, v_hi) = finite_range(figure.map.iter());
        let map = Map {
            x: figure.x.range(),
            y: figure.y.range(),
            labels: (figure.axis_label(&figure.x), figure.axis_label(&figure.y)),
            ticks: 6,
            grid_lines: false,
            xs: &figure.map_x,
            ys: &figure.map_y,
            colour: &|i, j| value_color(figure.map[i][j], v_lo, v_hi),
            boundary: &figure.boundary,
            boundary_style: ShapeStyle::from(&RED).stroke_width(3),
            boundary_label: "stick-slip boundary (margin = 0)",
            legend: SeriesLabelPosition::UpperRight,
        };
        cells = draw_map(
            &main,
            map,
            |chart| {
                chart
                    .draw_series(figure.x.values.iter().flat_map(|&xv| {
                        figure.y.values.iter().map(move |&yv| {
                            EmptyElement::at((xv, yv))
                                + Circle::new((0, 0), DOT, WHITE.filled())
                                + Circle::new((0, 0), DOT, BLACK.stroke_width(1))
                        })
                    }))
                    .map_err(draw_error)?
                    .label("sweep grid points")
                    .legend(|(x, y)| {
                        EmptyElement::at((x + SAMPLE / 2, y))
                            + Circle::new((0, 0), DOT, WHITE.filled())
                            + Circle::new((0, 0), DOT, BLACK.stroke_width(1))
                    });
                Ok(())
            },
            |_| Ok(()),
        )?;

        let v_top = if v_hi > v_lo { v_hi } else { v_lo + 1.0 };
        let mut scale = ChartBuilder::on(&scale_area)
            .margin_top(10)
            .margin_bottom(66)
            .margin_left(6)
            .margin_right(6)
            .right_y_label_area_size(96)
            .build_cartesian_2d(0.0..1.0, v_lo..v_top)
            .map_err(draw_error)?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(8)
            .y_desc(metric_label(figure))
            .label_style(("sans-serif", SMALL))
            .axis_desc_style(("sans-serif", MEDIUM))
            .draw()
            .map_err(draw_error)?;
        let span = v_top - v_lo;
        scale
            .draw_series((0..LEVELS).map(|l| {
                let (a, b) = (
                    v_lo + span * l as f64 / LEVELS as f64,
                    v_lo + span * (l + 1) as f64 / LEVELS as f64,
                );
                Rectangle::new([(0.0, a), (1.0, b)], level_color(Some(l)).filled())
            }))
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, Some(&cells)))
}

const SAFE_FILL: RGBColor = RGBColor(200, 235, 200);
const STICK_FILL: RGBColor = RGBColor(245, 205, 200);

/// The safe region in two parameters: the safe side shaded green, the
/// stick-slip side red, the boundary traced by root finding in black, and
/// the current design marked (the ranges padded where it lies on their end).
pub fn safe_region_svg(region: &Boundary2d, design: (f64, f64), title: &str) -> Result<String, String> {
    let mut svg = String::new();
    let cells;
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 660)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        let (x, y) = (&region.x, &region.y);
        let (x_range, y_range) = (padded(x.lo, x.hi, design.0), padded(y.lo, y.hi, design.1));
        let map = Map {
            x: x_range,
            y: y_range,
            labels: (x.field.label(), y.field.label()),
            ticks: 8,
            grid_lines: true,
            xs: &region.xs,
            ys: &region.ys,
            colour: &|i, j| match region.safe[i][j] {
                Some(true) => SAFE_FILL,
                Some(false) => STICK_FILL,
                None => RGBColor(220, 220, 220),
            },
            boundary: &region.branches,
            boundary_style: BLACK.stroke_width(3),
            boundary_label: "boundary (margin = target)",
            legend: far_corner(x_range, y_range, design),
        };
        cells = draw_map(
            &root,
            map,
            |_| Ok(()),
            |chart| {
                chart
                    .draw_series(std::iter::once(Cross::new(design, 9, DESIGN.stroke_width(3))))
                    .map_err(draw_error)?
                    .label("current design")
                    .legend(|(x, y)| Cross::new((x + SAMPLE / 2, y), 6, DESIGN.stroke_width(3)));
                for (fill, name) in [(SAFE_FILL, "no stick-slip"), (STICK_FILL, "stick-slip")] {
                    chart
                        .draw_series([Rectangle::new([(x.lo, y.lo), (x.lo, y.lo)], fill.filled())])
                        .map_err(draw_error)?
                        .label(name)
                        .legend(swatch(fill));
                }
                Ok(())
            },
        )?;
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, Some(&cells)))
}

/// The margin along one parameter with its safe intervals shaded green,
/// the target as a dashed line and the current design marked.
pub fn safe_intervals_svg(
    region: &SafeIntervals,
    axis: &AxisRange,
    target: f64,
    current: f64,
    title: &str,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 540)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        let y = range_of(
            region
                .samples
                .iter()
                .map(|s| s.1)
                .filter(|m| m.is_finite())
                .chain([target]),
        );
        let (x_lo, x_hi) = padded(axis.lo, axis.hi, current);
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .margin_right(RIGHT_MARGIN)
            .x_label_area_size(56)
            .y_label_area_size(78)
            .build_cartesian_2d(x_lo..x_hi, y.clone())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(axis.field.label())
            .y_desc("velocity margin v_min/u [–]")
            .x_labels(8)
            .y_labels(8)
            .label_style(("sans-serif", SMALL))
            .axis_desc_style(("sans-serif", MEDIUM))
            .light_line_style(BLACK.mix(0.05))
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(
                region
                    .intervals
                    .iter()
                    .map(|&(a, b)| Rectangle::new([(a, y.start), (b, y.end)], SAFE_FILL.filled())),
            )
            .map_err(draw_error)?
            .label("no stick-slip")
            .legend(swatch(SAFE_FILL));
        let margin_style = BLACK.stroke_width(2);
        chart
            .draw_series(LineSeries::new(region.samples.iter().copied(), margin_style))
            .map_err(draw_error)?
            .label("velocity margin")
            .legend(sample(margin_style));
        let target_style = ShapeStyle::from(&DASHED_RED).stroke_width(2);
        chart
            .draw_series(LineSeries::new(
                vec![(axis.lo, target), (axis.hi, target)],
                target_style,
            ))
            .map_err(draw_error)?
            .label("target")
            .legend(sample(target_style));
        if (axis.lo..=axis.hi).contains(&current) {
            let style = DESIGN.stroke_width(2);
            chart
                .draw_series(LineSeries::new(vec![(current, y.start), (current, y.end)], style))
                .map_err(draw_error)?
                .label("current design")
                .legend(sample(style));
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// The universal chart of the stiction model: `ζ*(β)`, stick-slip below it,
/// with the design placed at its `(β, ζ)` and the legend where neither is.
pub fn universal_chart_svg(curve: &[(f64, f64)], design: (f64, f64), title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 620)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        let beta_max = curve.last().map_or(1.0, |p| p.0);
        let zeta_top = curve.iter().map(|p| p.1).fold(design.1, f64::max).max(0.1) * 1.15;
        let (x_lo, x_hi) = padded(0.0, beta_max, design.0);
        let (y_lo, y_hi) = padded(0.0, zeta_top, design.1);
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .margin_right(RIGHT_MARGIN)
            .x_label_area_size(56)
            .y_label_area_size(78)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc("friction drop β = (F_s − F_c) / (u √(k m)) [–]")
            .y_desc("damping ratio ζ [–]")
            .x_labels(8)
            .y_labels(8)
            .label_style(("sans-serif", SMALL))
            .axis_desc_style(("sans-serif", MEDIUM))
            .light_line_style(BLACK.mix(0.05))
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(AreaSeries::new(curve.iter().copied(), 0.0, STICK_FILL.filled()))
            .map_err(draw_error)?
            .label("stick-slip (ζ < ζ*(β))")
            .legend(swatch(STICK_FILL));
        let curve_style = BLACK.stroke_width(3);
        chart
            .draw_series(LineSeries::new(curve.iter().copied(), curve_style))
            .map_err(draw_error)?
            .label("critical damping ratio ζ*(β)")
            .legend(sample(curve_style));
        chart
            .draw_series(std::iter::once(Cross::new(design, 9, DESIGN.stroke_width(3))))
            .map_err(draw_error)?
            .label(format!("this design: β = {:.4}, ζ = {:.4}", design.0, design.1))
            .legend(|(x, y)| Cross::new((x + SAMPLE / 2, y), 6, DESIGN.stroke_width(3)));
        // Above the curve at small β is free of it: the legend goes there
        // unless the design does.
        let design_upper_left = design.0 < 0.5 * (x_lo + x_hi) && design.1 > 0.5 * (y_lo + y_hi);
        let corner = if design_upper_left {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperLeft
        };
        draw_legend(&mut chart, corner)?;
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// Sticking time (top) and stick-slip frequency (bottom) against one
/// parameter, with the straight line fitted over the stick-slip side, the
/// stick-slip boundary and the `current` design's value marked.
pub(crate) fn trend_svg(trend: &Trend, current: f64) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 720)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let title = format!("sticking time and frequency against {}", trend.field.path());
        let root = titled(&root, &title)?;
        let panels = root.split_evenly((2, 1));
        let (lo, hi) = (trend.values[0], *trend.values.last().unwrap_or(&1.0));
        let (x_lo, x_hi) = padded(lo, hi, current);
        let frequency: Vec<f64> = trend.frequency.iter().map(|f| f.unwrap_or(f64::NAN)).collect();
        let series: [(&str, &[f64]); 2] = [
            ("sticking time [s]", &trend.sticking_time),
            ("frequency [Hz]", &frequency),
        ];
        let curve_style = RGBColor(0, 130, 0).stroke_width(2);
        for (k, (panel, (label, values))) in panels.iter().zip(series).enumerate() {
            let y = range_of(values.iter().copied().filter(|v| v.is_finite()).chain([0.0]));
            // Head room for the legend above the curves.
            let y = y.start..y.end + 0.45 * (y.end - y.start);
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .margin_right(RIGHT_MARGIN)
                .x_label_area_size(48)
                .y_label_area_size(78)
                .build_cartesian_2d(x_lo..x_hi, y.clone())
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc(trend.field.label())
                .y_desc(label)
                .x_labels(8)
                .y_labels(5)
                .label_style(("sans-serif", SMALL))
                .axis_desc_style(("sans-serif", MEDIUM))
                .light_line_style(BLACK.mix(0.04))
                .draw()
                .map_err(draw_error)?;
            // Lines broken where stick-slip starts or stops (sticking time jumps
            // there) and where the value is undefined (no frequency without stick-slip).
            let mut run: Vec<(f64, f64)> = Vec::new();
            let mut runs = Vec::new();
            for (i, (&x, &v)) in trend.values.iter().zip(values.iter()).enumerate() {
                if i > 0 && trend.stick_slip[i] != trend.stick_slip[i - 1] && !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
                if v.is_finite() {
                    run.push((x, v));
                } else if !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
            }
            runs.push(run);
            for (i, r) in runs.into_iter().filter(|r| !r.is_empty()).enumerate() {
                let s = chart.draw_series(LineSeries::new(r, curve_style)).map_err(draw_error)?;
                if i == 0 {
                    s.label(label.split(" [").next().unwrap_or(label))
                        .legend(sample(curve_style));
                }
            }
            if let (0, Some(fit)) = (k, trend.fit) {
                let line = vec![
                    (fit.from, fit.intercept + fit.slope * fit.from),
                    (fit.to, fit.intercept + fit.slope * fit.to),
                ];
                let style = ShapeStyle::from(&DASHED_BLACK).stroke_width(2);
                chart
                    .draw_series(LineSeries::new(line, style))
                    .map_err(draw_error)?
                    .label(format!("fit: slope {:.4}, R² = {:.4}", fit.slope, fit.r_squared))
                    .legend(sample(style));
            }
            for (i, &b) in trend.boundary.iter().enumerate() {
                let style = RED.stroke_width(2);
                let s = chart
                    .draw_series(LineSeries::new(vec![(b, y.start), (b, y.end)], style))
                    .map_err(draw_error)?;
                if i == 0 {
                    s.label(format!("stick-slip boundary at {:.4}", b))
                        .legend(sample(style));
                }
            }
            if (lo..=hi).contains(&current) {
                let style = DESIGN.stroke_width(2);
                chart
                    .draw_series(LineSeries::new(vec![(current, y.start), (current, y.end)], style))
                    .map_err(draw_error)?
                    .label(format!("current design at {:.4}", current))
                    .legend(sample(style));
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// Measured and fitted signals of an identified record against time, each in
/// its panel with its residual (measured − fitted) in a narrower panel below.
pub fn identification_svg(
    title: &str,
    record: &crate::identify::record::FittedRecord,
    units: Units,
) -> Result<String, String> {
    const MOST_POINTS: usize = 4000;
    let loop_panel = usize::from(record.velocity.is_some());
    let n = record.signals.len().max(1) + loop_panel;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 440 * n as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        let (t0, t1) = match (record.time.first(), record.time.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            _ => (0.0, 1.0),
        };
        let keep = thinned(record.time.len(), MOST_POINTS);
        let height = root.dim_in_pixel().1 as i32 / n as i32;
        for (k, signal) in record.signals.iter().enumerate() {
            let area = root.margin(
                k as i32 * height,
                root.dim_in_pixel().1 as i32 - (k as i32 + 1) * height,
                0,
                0,
            );
            let (upper, lower) = area.split_vertically((height as f64 * 0.68) as i32);
            let residual: Vec<f64> = signal.measured.iter().zip(&signal.fitted).map(|(m, f)| m - f).collect();
            let y_range = range_of(signal.measured.iter().chain(&signal.fitted).copied());
            let y_range = y_range.start..y_range.end + 0.3 * (y_range.end - y_range.start);
            for (panel, y_label, range, curves) in [
                (
                    &upper,
                    format!(
                        "{} [{}]",
                        crate::report::identify::signal_name(units, signal.key).replace('_', " "),
                        units.unit(signal.unit)
                    ),
                    y_range,
                    vec![
                        ("measured", MEASURED, &signal.measured),
                        ("fitted", RED, &signal.fitted),
                    ],
                ),
                (
                    &lower,
                    format!("residual [{}]", units.unit(signal.unit)),
                    range_of(residual.iter().copied()),
                    vec![("measured − fitted", BLUE, &residual)],
                ),
            ] {
                let curves: Vec<TimeCurve> = curves
                    .into_iter()
                    .map(|(name, color, values)| {
                        let points = keep.iter().map(|&i| (record.time[i], values[i])).collect();
                        // The measured record as a wide light band under the thin fitted line,
                        // so that a close fit shows both (a line over a line of its width hid it).
                        let width = if name == "measured" { 6 } else { 1 };
                        (name, ShapeStyle::from(color).stroke_width(width), points)
                    })
                    .collect();
                time_panel(panel, &RECORD_AXES, t0..t1, range, &y_label, curves)?;
            }
        }
        if let (Some(velocity), Some(signal)) = (&record.velocity, record.signals.first()) {
            let k = record.signals.len() as i32;
            let area = root.margin(k * height, 0, 0, 0);
            let v_range = range_of(velocity.iter().copied());
            let y_range = range_of(signal.measured.iter().chain(&signal.fitted).copied());
            let y_range = y_range.start..y_range.end + 0.3 * (y_range.end - y_range.start);
            let curves: Vec<TimeCurve> = [
                ("measured", MEASURED, &signal.measured),
                ("fitted", RED, &signal.fitted),
            ]
            .into_iter()
            .map(|(name, color, values)| {
                let points = keep.iter().map(|&i| (velocity[i], values[i])).collect();
                let width = if name == "measured" { 4 } else { 1 };
                (name, ShapeStyle::from(color).stroke_width(width), points)
            })
            .collect();
            let axes = if units == Units::Rotary {
                &SPEED_AXES
            } else {
                &VELOCITY_AXES
            };
            let y_label = format!(
                "{} [{}]",
                crate::report::identify::signal_name(units, signal.key).replace('_', " "),
                units.unit(signal.unit)
            );
            time_panel(&area, axes, v_range, y_range, &y_label, curves)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// The probability against the damping (log scale, its 95 % band), with the
/// target as a dashed line and the design's damping and the least damping for
/// the target marked.
pub fn probability_curve_svg(curve: &ProbabilityCurve, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 620)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        // Zero has no place on a log scale: the floor is a decade below the least positive value.
        let positive = curve
            .points
            .iter()
            .flat_map(|(_, e)| [e.probability, e.interval.0, e.interval.1])
            .chain(curve.target.map(|t| t.0))
            .filter(|&p| p > 0.0);
        let least = positive.clone().fold(1.0, f64::min);
        let floor = (least / 10.0).max(1e-14);
        let clip = |p: f64| p.max(floor);
        let x_hi = curve.points.last().map_or(1.0, |p| p.0).max(f64::MIN_POSITIVE);
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .margin_right(RIGHT_MARGIN)
            .x_label_area_size(56)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..x_hi, (floor..1.5).log_scale())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(curve.field.label())
            .y_desc("probability [–]")
            .x_labels(8)
            .y_labels(8)
            .y_label_formatter(&|p: &f64| format!("{p:.0e}"))
            .label_style(("sans-serif", SMALL))
            .axis_desc_style(("sans-serif", MEDIUM))
            .light_line_style(BLACK.mix(0.05))
            .draw()
            .map_err(draw_error)?;
        let band: Vec<(f64, f64)> = curve
            .points
            .iter()
            .map(|(x, e)| (*x, clip(e.interval.1)))
            .chain(curve.points.iter().rev().map(|(x, e)| (*x, clip(e.interval.0))))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, MEASURED.mix(0.5).filled())))
            .map_err(draw_error)?
            .label("95 % interval")
            .legend(swatch(MEASURED));
        let line = RGBColor(0, 90, 160).stroke_width(3);
        chart
            .draw_series(LineSeries::new(
                curve.points.iter().map(|(x, e)| (*x, clip(e.probability))),
                line,
            ))
            .map_err(draw_error)?
            .label("probability (the search's fixed draws)")
            .legend(sample(line));
        let vertical = |x: f64| vec![(x, floor), (x, 1.5)];
        let design_style = DESIGN.stroke_width(2);
        chart
            .draw_series(LineSeries::new(vertical(curve.current), design_style))
            .map_err(draw_error)?
            .label(format!("this design: {}", format_significant(curve.current, 4)))
            .legend(sample(design_style));
        if let Some((target, least)) = curve.target {
            let dashed = DASHED_RED.stroke_width(2);
            chart
                .draw_series(LineSeries::new([(0.0, target), (x_hi, target)], dashed))
                .map_err(draw_error)?
                .label(format!("target {}", format_significant(target, 3)))
                .legend(sample(dashed));
            if let Some(least) = least {
                let answer = RGBColor(0, 130, 0).stroke_width(3);
                chart
                    .draw_series(LineSeries::new(vertical(least), answer))
                    .map_err(draw_error)?
                    .label(format!("least damping for it: {}", format_significant(least, 4)))
                    .legend(sample(answer));
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, None))
}

/// The stick-slip boundary over two parameters (the map of its sides, the
/// other uncertain parameters at their medians) with draws on it, failing
/// ones in red.
pub fn risk_boundary_svg(boundary: &RiskBoundary, title: &str) -> Result<String, String> {
    let region = &boundary.map;
    let mut svg = String::new();
    let cells;
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 660)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = titled(&root, title)?;
        let (x, y) = (&region.x, &region.y);
        let (x_range, y_range) = ((x.lo, x.hi), (y.lo, y.hi));
        let map = Map {
            x: x_range,
            y: y_range,
            labels: (x.field.label(), y.field.label()),
            ticks: 8,
            grid_lines: true,
            xs: &region.xs,
            ys: &region.ys,
            colour: &|i, j| match region.safe[i][j] {
                Some(true) => SAFE_FILL,
                Some(false) => STICK_FILL,
                None => RGBColor(220, 220, 220),
            },
            boundary: &region.branches,
            boundary_style: BLACK.stroke_width(3),
            boundary_label: "boundary (margin = target)",
            legend: SeriesLabelPosition::UpperRight,
        };
        let inside = |&(a, b, _): &&(f64, f64, bool)| (x.lo..=x.hi).contains(a) && (y.lo..=y.hi).contains(b);
        cells = draw_map(
            &root,
            map,
            |_| Ok(()),
            |chart| {
                for (fails, colour, name) in [(false, BLACK, "draw that passes"), (true, RED, "draw that fails")] {
                    chart
                        .draw_series(
                            boundary
                                .draws
                                .iter()
                                .filter(inside)
                                .filter(|d| d.2 == fails)
                                .map(|&(a, b, _)| Circle::new((a, b), 2, colour.filled())),
                        )
                        .map_err(draw_error)?
                        .label(name)
                        .legend(move |(px, py)| Circle::new((px + SAMPLE / 2, py), 3, colour.filled()));
                }
                Ok(())
            },
        )?;
        root.present().map_err(draw_error)?;
    }
    Ok(finish(svg, Some(&cells)))
}
