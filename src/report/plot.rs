//! SVG figures (plotters, SVG backend, no system fonts needed).

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::engine::trajectory::State;
use crate::query::figures::FigureData;
use crate::query::guideline::Trend;
use crate::query::safe_region::{AxisRange, Boundary2d, SafeIntervals};

/// The legend of a 2-D chart, in one style for every figure.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(draw_error)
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

/// Displacement, velocity and friction force against time, one panel each,
/// like the reference paper's Fig. 3; the driver's position and velocity are
/// drawn dashed for comparison.
pub fn time_response_svg(title: &str, samples: &[State], drive_velocity: f64) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(draw_error)?;
        let panels = root.split_evenly((3, 1));
        let t_end = samples.last().map_or(1.0, |s| s.t).max(f64::MIN_POSITIVE);
        type Curve<'a> = (&'a str, RGBColor, bool, Box<dyn Fn(&State) -> f64 + 'a>);
        let specs: [(&str, Vec<Curve>); 3] = [
            (
                "displacement [m]",
                vec![
                    ("block x", BLUE, false, Box::new(|s: &State| s.x)),
                    (
                        "driver y = u t",
                        BLACK,
                        true,
                        Box::new(move |s: &State| drive_velocity * s.t),
                    ),
                ],
            ),
            (
                "velocity [m/s]",
                vec![
                    ("block v", RED, false, Box::new(|s: &State| s.v)),
                    ("driver u", BLACK, true, Box::new(move |_: &State| drive_velocity)),
                ],
            ),
            (
                "friction force [N]",
                vec![(
                    "friction",
                    RGBColor(0, 140, 0),
                    false,
                    Box::new(|s: &State| s.friction_force),
                )],
            ),
        ];
        for (panel, (y_label, curves)) in panels.iter().zip(specs) {
            let y_range = range_of(curves.iter().flat_map(|(_, _, _, f)| samples.iter().map(f)));
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..t_end, y_range)
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc("time t [s]")
                .y_desc(y_label)
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(draw_error)?;
            for (name, color, dashed, f) in &curves {
                let points: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, f(s))).collect();
                let style = ShapeStyle::from(color).stroke_width(2);
                let series = if *dashed {
                    chart.draw_series(DashedLineSeries::new(points, 6, 4, style))
                } else {
                    chart.draw_series(LineSeries::new(points, style))
                }
                .map_err(draw_error)?;
                let legend_color = *color;
                series
                    .label(*name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], legend_color));
            }
            if curves.len() < 2 {
                continue;
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// Filled cells centred on the samples `xs × ys`, their edges half-way
/// between neighbouring samples, coloured by `color(i, j)`.
fn cells(xs: &[f64], ys: &[f64], color: impl Fn(usize, usize) -> RGBColor) -> Vec<Rectangle<(f64, f64)>> {
    let edges = |v: &[f64]| -> Vec<f64> {
        let mut e = vec![v[0]];
        e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        e.push(v[v.len() - 1]);
        e
    };
    let (xe, ye) = (edges(xs), edges(ys));
    let mut out = Vec::with_capacity(xs.len() * ys.len());
    for i in 0..xs.len() {
        for j in 0..ys.len() {
            out.push(Rectangle::new(
                [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                color(i, j).filled(),
            ));
        }
    }
    out
}

/// Colour of a metric value scaled to `[lo, hi]`; grey where undefined.
fn value_color(v: f64, lo: f64, hi: f64) -> RGBColor {
    if !v.is_finite() {
        return RGBColor(200, 200, 200);
    }
    let t = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ViridisRGB::get_color(t)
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

/// The metric over the sweep's own grid as a 3-D surface (the reference
/// paper's Figs. 4–6).
pub fn sweep_surface_svg(figure: &FigureData) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = root.titled(&figure.title, ("sans-serif", 18)).map_err(draw_error)?;
        let (x_lo, x_hi) = figure.x.range();
        let (y_lo, y_hi) = figure.y.range();
        let (z_lo, z_hi) = finite_range(figure.surface.iter());
        let z_top = if z_hi > z_lo { z_hi } else { z_lo + 1.0 };
        let mut chart = ChartBuilder::on(&root)
            .margin(30)
            .build_cartesian_3d(x_lo..x_hi, z_lo..z_top, y_lo..y_hi)
            .map_err(draw_error)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.6;
            p.pitch = 0.35;
            p.scale = 0.8;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .light_grid_style(BLACK.mix(0.12))
            .max_light_lines(4)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(draw_error)?;
        let lookup = |values: &[f64], v: f64| values.iter().position(|&w| w == v).unwrap_or(0);
        let height = |xv: f64, yv: f64| {
            let h = figure.surface[lookup(&figure.x.values, xv)][lookup(&figure.y.values, yv)];
            if h.is_finite() {
                h
            } else {
                z_lo
            }
        };
        let style = |h: &f64| value_color(*h, z_lo, z_top).mix(0.85).filled();
        chart
            .draw_series(
                SurfaceSeries::xoz(figure.x.values.iter().copied(), figure.y.values.iter().copied(), height)
                    .style_func(&style),
            )
            .map_err(draw_error)?;
        let label_style = ("sans-serif", 15).into_font().color(&BLACK);
        // Each title at the middle of the edge that carries its axis's ticks.
        let labels = [
            (
                figure.x.field.label(),
                (0.5 * (x_lo + x_hi), z_lo, y_hi + 0.12 * (y_hi - y_lo)),
            ),
            (
                figure.y.field.label(),
                (x_hi + 0.08 * (x_hi - x_lo), z_lo, 0.5 * (y_lo + y_hi)),
            ),
            (metric_label(figure), (x_lo, z_top + 0.06 * (z_top - z_lo), y_lo)),
        ];
        chart
            .draw_series(
                labels
                    .iter()
                    .map(|(text, at)| Text::new(text.clone(), *at, label_style.clone())),
            )
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// The metric over a fine grid as a heat map with a colour scale, the
/// sweep's grid points, and the exact stick-slip boundary (`M = 0`).
pub fn sweep_map_svg(figure: &FigureData) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = root.titled(&figure.title, ("sans-serif", 18)).map_err(draw_error)?;
        let (main, scale_area) = root.split_horizontally(820);
        let (x_lo, x_hi) = figure.x.range();
        let (y_lo, y_hi) = figure.y.range();
        let (v_lo, v_hi) = finite_range(figure.map.iter());
        let mut chart = ChartBuilder::on(&main)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(figure.x.field.label())
            .y_desc(figure.y.field.label())
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(cells(&figure.map_x, &figure.map_y, |i, j| {
                value_color(figure.map[i][j], v_lo, v_hi)
            }))
            .map_err(draw_error)?;
        chart
            .draw_series(figure.x.values.iter().flat_map(|&xv| {
                figure
                    .y
                    .values
                    .iter()
                    .map(move |&yv| Circle::new((xv, yv), 3, WHITE.mix(0.9).filled()))
            }))
            .map_err(draw_error)?
            .label("sweep grid points")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLACK.filled()));
        for (k, branch) in figure.boundary.iter().enumerate() {
            let series = chart
                .draw_series(LineSeries::new(
                    branch.iter().copied(),
                    ShapeStyle::from(&RED).stroke_width(3),
                ))
                .map_err(draw_error)?;
            if k == 0 {
                series
                    .label("stick-slip boundary (velocity margin = 0)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(3)));
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;

        let mut scale = ChartBuilder::on(&scale_area)
            .margin_top(15)
            .margin_bottom(65)
            .margin_right(10)
            .y_label_area_size(60)
            .caption(metric_label(figure), ("sans-serif", 13))
            .build_cartesian_2d(0.0..1.0, v_lo..if v_hi > v_lo { v_hi } else { v_lo + 1.0 })
            .map_err(draw_error)?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(draw_error)?;
        let steps = 100;
        let span = if v_hi > v_lo { v_hi - v_lo } else { 1.0 };
        scale
            .draw_series((0..steps).map(|i| {
                let (a, b) = (
                    v_lo + span * i as f64 / steps as f64,
                    v_lo + span * (i + 1) as f64 / steps as f64,
                );
                Rectangle::new([(0.0, a), (1.0, b)], value_color(0.5 * (a + b), v_lo, v_hi).filled())
            }))
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

const SAFE_FILL: RGBColor = RGBColor(200, 235, 200);
const STICK_FILL: RGBColor = RGBColor(245, 205, 200);

/// The safe region in two parameters: the safe side shaded green, the
/// stick-slip side red, the boundary traced by root finding in black, and
/// the current design marked.
pub fn safe_region_svg(region: &Boundary2d, design: (f64, f64), title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 720)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(draw_error)?;
        let (x, y) = (&region.x, &region.y);
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x.lo..x.hi, y.lo..y.hi)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(x.field.label())
            .y_desc(y.field.label())
            .label_style(("sans-serif", 14))
            .light_line_style(BLACK.mix(0.05))
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(cells(&region.xs, &region.ys, |i, j| match region.safe[i][j] {
                Some(true) => SAFE_FILL,
                Some(false) => STICK_FILL,
                None => RGBColor(220, 220, 220),
            }))
            .map_err(draw_error)?;
        for (k, branch) in region.branches.iter().enumerate() {
            let series = chart
                .draw_series(LineSeries::new(branch.iter().copied(), BLACK.stroke_width(3)))
                .map_err(draw_error)?;
            if k == 0 {
                series
                    .label("boundary (velocity margin = target)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
            }
        }
        chart
            .draw_series(std::iter::once(Cross::new(design, 8, BLUE.stroke_width(3))))
            .map_err(draw_error)?
            .label("current design")
            .legend(|(x, y)| Cross::new((x + 10, y), 5, BLUE.stroke_width(2)));
        chart
            .draw_series([Rectangle::new([(x.lo, y.lo), (x.lo, y.lo)], SAFE_FILL.filled())])
            .map_err(draw_error)?
            .label("no stick-slip")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], SAFE_FILL.filled()));
        chart
            .draw_series([Rectangle::new([(x.lo, y.lo), (x.lo, y.lo)], STICK_FILL.filled())])
            .map_err(draw_error)?
            .label("stick-slip")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], STICK_FILL.filled()));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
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
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(draw_error)?;
        let y = range_of(
            region
                .samples
                .iter()
                .map(|s| s.1)
                .filter(|m| m.is_finite())
                .chain([target]),
        );
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(axis.lo..axis.hi, y.clone())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(axis.field.label())
            .y_desc("velocity margin v_min/u [–]")
            .label_style(("sans-serif", 14))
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
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], SAFE_FILL.filled()));
        chart
            .draw_series(LineSeries::new(region.samples.iter().copied(), BLACK.stroke_width(2)))
            .map_err(draw_error)?
            .label("velocity margin")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(DashedLineSeries::new(
                vec![(axis.lo, target), (axis.hi, target)],
                8,
                5,
                ShapeStyle::from(&RED).stroke_width(2),
            ))
            .map_err(draw_error)?
            .label("target")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        if (axis.lo..=axis.hi).contains(&current) {
            chart
                .draw_series(LineSeries::new(
                    vec![(current, y.start), (current, y.end)],
                    BLUE.stroke_width(2),
                ))
                .map_err(draw_error)?
                .label("current design")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// The universal chart of the stiction model: `ζ*(β)`, stick-slip below it,
/// with the design placed at its `(β, ζ)`.
pub fn universal_chart_svg(curve: &[(f64, f64)], design: (f64, f64), title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 680)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(draw_error)?;
        let beta_max = curve.last().map_or(1.0, |p| p.0);
        let zeta_top = curve.iter().map(|p| p.1).fold(design.1, f64::max).max(0.1) * 1.15;
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..beta_max, 0.0..zeta_top)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc("friction drop β = (F_s − F_c) / (u √(k m)) [–]")
            .y_desc("damping ratio ζ [–]")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(AreaSeries::new(curve.iter().copied(), 0.0, STICK_FILL.filled()))
            .map_err(draw_error)?
            .label("stick-slip (ζ < ζ*(β))")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], STICK_FILL.filled()));
        chart
            .draw_series(LineSeries::new(curve.iter().copied(), BLACK.stroke_width(3)))
            .map_err(draw_error)?
            .label("critical damping ratio ζ*(β)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
        chart
            .draw_series(std::iter::once(Cross::new(design, 8, BLUE.stroke_width(3))))
            .map_err(draw_error)?
            .label(format!("this design: β = {:.4}, ζ = {:.4}", design.0, design.1))
            .legend(|(x, y)| Cross::new((x + 10, y), 5, BLUE.stroke_width(2)));
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// Sticking time (top) and stick-slip frequency (bottom) against one
/// parameter, with the straight line fitted over the stick-slip side and the
/// stick-slip boundary marked.
pub(crate) fn trend_svg(trend: &Trend) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let title = format!("sticking time and frequency against {}", trend.field.path());
        let root = root.titled(&title, ("sans-serif", 18)).map_err(draw_error)?;
        let panels = root.split_evenly((2, 1));
        let (lo, hi) = (trend.values[0], *trend.values.last().unwrap_or(&1.0));
        let frequency: Vec<f64> = trend.frequency.iter().map(|f| f.unwrap_or(f64::NAN)).collect();
        let series: [(&str, &[f64]); 2] = [
            ("sticking time [s]", &trend.sticking_time),
            ("frequency [Hz]", &frequency),
        ];
        for (k, (panel, (label, values))) in panels.iter().zip(series).enumerate() {
            let y = range_of(values.iter().copied().filter(|v| v.is_finite()).chain([0.0]));
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(lo..hi, y.clone())
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc(trend.field.label())
                .y_desc(label)
                .label_style(("sans-serif", 13))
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
                let s = chart
                    .draw_series(LineSeries::new(r, BLUE.stroke_width(2)))
                    .map_err(draw_error)?;
                if i == 0 {
                    s.label(label.split(" [").next().unwrap_or(label))
                        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
                }
            }
            if let (0, Some(fit)) = (k, trend.fit) {
                let line = vec![
                    (fit.from, fit.intercept + fit.slope * fit.from),
                    (fit.to, fit.intercept + fit.slope * fit.to),
                ];
                chart
                    .draw_series(DashedLineSeries::new(
                        line,
                        8,
                        5,
                        ShapeStyle::from(&BLACK).stroke_width(2),
                    ))
                    .map_err(draw_error)?
                    .label(format!("fit: slope {:.4}, R² = {:.4}", fit.slope, fit.r_squared))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
            }
            for (i, &b) in trend.boundary.iter().enumerate() {
                let s = chart
                    .draw_series(LineSeries::new(vec![(b, y.start), (b, y.end)], RED.stroke_width(2)))
                    .map_err(draw_error)?;
                if i == 0 {
                    s.label(format!("stick-slip boundary at {:.4}", b))
                        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
                }
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}
