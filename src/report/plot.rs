//! SVG figures (plotters, SVG backend, no system fonts needed).

use plotters::prelude::*;

use crate::trajectory::State;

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
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(draw_error)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}
