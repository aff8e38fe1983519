//! `stickslip safe-region`: the safe intervals of one parameter, the
//! boundary over two, or the universal chart; with `--out`, their CSV and SVG.

use std::path::PathBuf;

use clap::Args;

use stickslip::error::{Error, InputError};
use stickslip::io::files;
use stickslip::query::advisor::required_margin;
use stickslip::query::safe_region;
use stickslip::report;
use stickslip::report::safe_region::{self as render, ChartPoint};

use super::shared::{Format, ProblemArgs};

#[derive(Debug, Args)]
pub struct SafeRegionArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// First parameter (overrides [safe_region] x).
    #[arg(long, value_name = "PATH")]
    pub x: Option<String>,
    /// Second parameter (overrides [safe_region] y).
    #[arg(long, value_name = "PATH")]
    pub y: Option<String>,
    /// Directory for the safe intervals' CSV and SVG (one parameter), the boundary's (two) or the universal chart's (none).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The answer as text in the chosen format; writes its CSV and SVG into `--out` when given.
pub fn safe_region(args: &SafeRegionArgs) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let scenario = spec.scenario();
    let (design, duration) = scenario.validate().map_err(Error::from)?;
    let target = required_margin(&spec).map_err(Error::from)?;
    let section = spec.safe_region.clone().unwrap_or_default();
    let x = args.x.clone().or(section.x);
    let y = args.y.clone().or(section.y);
    let format = args.problem.format.unwrap_or(Format::Table);
    let current = |field: stickslip::problem::fields::Field| field.value_in(&design, duration.unwrap_or(0.0));
    let out = args.out.as_deref();
    match (x, y) {
        (Some(x), None) => {
            let axis = safe_region::axis_range(&spec, &x, "--x").map_err(Error::from)?;
            let sampled = safe_region::safe_intervals_sampled(&scenario, &axis, target)?;
            let intervals = &sampled.intervals;
            let csv = render::intervals_csv(&axis, intervals);
            if let Some(dir) = out {
                let title = render::intervals_title(&axis, target);
                let svg = report::plot::safe_intervals_svg(&sampled, &axis, target, current(axis.field), &title)
                    .map_err(anyhow::Error::msg)?;
                write_csv_and_svg(dir, "safe-intervals", csv.clone(), svg)?;
            }
            Ok(match format {
                Format::Table => render::intervals_table(&axis, intervals, current(axis.field), out),
                Format::Json => render::intervals_json(&axis, intervals, current(axis.field), target),
                Format::Csv => csv,
            })
        }
        (Some(x), Some(y)) => {
            let x_axis = safe_region::axis_range(&spec, &x, "--x").map_err(Error::from)?;
            let y_axis = safe_region::axis_range(&spec, &y, "--y").map_err(Error::from)?;
            if x_axis.field == y_axis.field {
                return Err(Error::from(InputError::new("--y", y, "a parameter other than --x")).into());
            }
            let region = safe_region::boundary_2d(&scenario, x_axis, y_axis, target);
            let csv = render::boundary_csv(&region);
            if let Some(dir) = out {
                let title = render::boundary_title(&region, target);
                let svg =
                    report::plot::safe_region_svg(&region, (current(x_axis.field), current(y_axis.field)), &title)
                        .map_err(anyhow::Error::msg)?;
                write_csv_and_svg(dir, "safe-region", csv.clone(), svg)?;
            }
            Ok(match format {
                Format::Csv => csv,
                Format::Json => render::boundary_json(&region, target),
                Format::Table => render::boundary_table(&region, out),
            })
        }
        (None, Some(_)) => Err(Error::from(InputError::new("--y", "given without --x", "--x PATH first")).into()),
        (None, None) => {
            let beta = safe_region::chart_friction_drop(&design).map_err(Error::from)?;
            let zeta = design.damping_ratio();
            let critical = safe_region::critical_damping_ratio(beta)?;
            let curve = safe_region::universal_chart((1.5 * beta).max(3.0), 301)?;
            if let Some(dir) = out {
                let csv = render::chart_csv(&curve);
                let svg = report::plot::universal_chart_svg(&curve, (beta, zeta), render::CHART_TITLE)
                    .map_err(anyhow::Error::msg)?;
                write_csv_and_svg(dir, "universal-chart", csv, svg)?;
            }
            let point = ChartPoint {
                beta,
                damping_ratio: zeta,
                critical_damping_ratio: critical,
                velocity_margin: stickslip::query::margin::margin(&scenario)?,
            };
            Ok(match format {
                Format::Json => render::chart_point_json(&point),
                Format::Csv => render::chart_point_csv(&point),
                Format::Table => render::chart_point_table(&point),
            })
        }
    }
}

/// `STEM.csv` and `STEM.svg` in `dir` (made if missing), both or neither.
fn write_csv_and_svg(dir: &std::path::Path, stem: &str, csv: String, svg: String) -> Result<(), Error> {
    files::create_dir("--out", dir)?;
    files::write_all(&[
        (&dir.join(format!("{stem}.csv")), csv.into_bytes()),
        (&dir.join(format!("{stem}.svg")), svg.into_bytes()),
    ])
}
