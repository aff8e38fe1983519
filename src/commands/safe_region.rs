//! `safe-region`: with one parameter its safe intervals, with two the
//! stick-slip boundary over them, with none the universal ζ*(β) chart and the
//! design's place on it; each with its text, CSV and figure.

use crate::error::{Error, InputError, Place};
use crate::model::units::Units;
use crate::problem::spec::ProblemSpec;
use crate::query::advisor::required_margin;
use crate::query::safe_region::{self, AxisRange, Boundary2d, SafeIntervals};
use crate::report::plot;
use crate::report::safe_region::{self as render, ChartPoint};

/// The answer of `safe-region`.
#[derive(Debug, Clone)]
pub enum SafeRegion {
    /// One parameter: where along its range the margin meets the target.
    Intervals {
        /// The parameter and its range.
        axis: AxisRange,
        /// The safe intervals and the scanned margin.
        sampled: SafeIntervals,
        /// The design's value of the parameter.
        current: f64,
        /// The required margin.
        target: f64,
        /// The units the problem names its parameters in.
        units: Units,
    },
    /// Two parameters: the boundary between stick-slip and steady sliding.
    Boundary {
        /// The boundary.
        region: Boundary2d,
        /// The design's values of the two parameters.
        current: (f64, f64),
        /// The required margin.
        target: f64,
        /// The units the problem names its parameters in.
        units: Units,
    },
    /// No parameter: the universal chart ζ*(β) and the design on it.
    Chart {
        /// `(β, ζ*)` along the chart.
        curve: Vec<(f64, f64)>,
        /// The design's point.
        point: ChartPoint,
    },
}

/// The safe region of `spec` over `x` and `y` (the file's `[safe_region]`
/// axes when `None`); `names` are what the caller calls the two axes in errors
/// (`--x`, `--y` on the command line).
pub fn safe_region(
    spec: &ProblemSpec,
    x: Option<&str>,
    y: Option<&str>,
    names: (&str, &str),
) -> Result<SafeRegion, Error> {
    let scenario = spec.scenario();
    let (design, duration) = scenario.validate()?;
    let target = required_margin(spec)?;
    let section = spec.safe_region.clone().unwrap_or_default();
    // An axis from the file is named as the file writes it, not as the flag that was not given.
    let flags = names;
    let place = |given: bool| if given { Place::Option } else { Place::Problem };
    let places = (place(x.is_some()), place(y.is_some()));
    let names = (
        if x.is_some() { names.0 } else { "safe_region.x" },
        if y.is_some() { names.1 } else { "safe_region.y" },
    );
    // An option names its axis in the file's units; the file's own axes are read in linear names already.
    let units = spec.units();
    let linear = |given: Option<&str>, name: &str| {
        given
            .map(|path| {
                units.linear_path(path, name).map_err(|e| InputError {
                    place: Place::Option,
                    ..e
                })
            })
            .transpose()
    };
    let x = linear(x, flags.0)?.or(section.x);
    let y = linear(y, flags.1)?.or(section.y);
    let current = |field: crate::problem::fields::Field| field.value_in(&design, duration.unwrap_or(0.0));
    match (x, y) {
        (Some(x), None) => {
            let axis = safe_region::axis_range_at(spec, &x, names.0, places.0)?;
            let sampled = safe_region::safe_intervals_sampled(&scenario, &axis, target)?;
            Ok(SafeRegion::Intervals {
                axis,
                sampled,
                current: current(axis.field),
                target,
                units,
            })
        }
        (Some(x), Some(y)) => {
            let x_axis = safe_region::axis_range_at(spec, &x, names.0, places.0)?;
            let y_axis = safe_region::axis_range_at(spec, &y, names.1, places.1)?;
            safe_region::distinct_axes((x_axis.field, y_axis.field), (&x, &y), names, places.1)?;
            let region = safe_region::boundary_2d(&scenario, x_axis, y_axis, target);
            Ok(SafeRegion::Boundary {
                region,
                current: (current(x_axis.field), current(y_axis.field)),
                target,
                units,
            })
        }
        (None, Some(_)) => Err(InputError::at(
            places.1,
            names.1,
            format!("given without {}", flags.0),
            format!("{} PATH first", flags.0),
        )
        .into()),
        (None, None) if !design.drive().is_ideal() => Err(InputError::at(
            places.0,
            names.0,
            "missing",
            "a parameter to map: the universal chart ζ*(β) holds for the ideal drive only; map a motor drive over \
             its parameters, e.g. drive.kp and drive.ki",
        )
        .into()),
        (None, None) => {
            let beta = safe_region::chart_friction_drop(&design)?;
            let point = ChartPoint {
                beta,
                damping_ratio: design.damping_ratio(),
                critical_damping_ratio: safe_region::critical_damping_ratio(beta)?,
                velocity_margin: crate::query::margin::margin(&scenario)?,
            };
            let curve = safe_region::universal_chart((1.5 * beta).max(3.0), 301)?;
            Ok(SafeRegion::Chart { curve, point })
        }
    }
}

impl SafeRegion {
    /// The units the answer names its parameters in (the chart's are dimensionless).
    pub fn units(&self) -> Units {
        match self {
            SafeRegion::Intervals { units, .. } | SafeRegion::Boundary { units, .. } => *units,
            SafeRegion::Chart { .. } => Units::Linear,
        }
    }

    /// The answer as `--format json` prints it.
    pub fn json(&self) -> String {
        self.units().speak_text(&match self {
            SafeRegion::Intervals {
                axis,
                sampled,
                current,
                target,
                ..
            } => render::intervals_json(axis, &sampled.intervals, *current, *target),
            SafeRegion::Boundary { region, target, .. } => render::boundary_json(region, *target),
            SafeRegion::Chart { point, .. } => render::chart_point_json(point),
        })
    }

    /// The answer as `--format csv` prints it.
    pub fn csv(&self) -> String {
        match self {
            SafeRegion::Chart { point, .. } => render::chart_point_csv(point),
            _ => self.file_csv(),
        }
    }

    /// The answer as `--format table` prints it; `out` is the directory its files went to.
    pub fn table(&self) -> String {
        self.units().speak_text(&match self {
            SafeRegion::Intervals {
                axis, sampled, current, ..
            } => render::intervals_table(axis, &sampled.intervals, *current),
            SafeRegion::Boundary { region, .. } => render::boundary_table(region),
            SafeRegion::Chart { point, .. } => render::chart_point_table(point),
        })
    }

    /// The stem of its files: `safe-intervals`, `safe-region` or `universal-chart`.
    pub fn stem(&self) -> &'static str {
        match self {
            SafeRegion::Intervals { .. } => "safe-intervals",
            SafeRegion::Boundary { .. } => "safe-region",
            SafeRegion::Chart { .. } => "universal-chart",
        }
    }

    /// The CSV file of the answer: the intervals, the boundary, or the chart's curve.
    pub fn file_csv(&self) -> String {
        self.units().speak_text(&match self {
            SafeRegion::Intervals { axis, sampled, .. } => render::intervals_csv(axis, &sampled.intervals),
            SafeRegion::Boundary { region, .. } => render::boundary_csv(region),
            SafeRegion::Chart { curve, .. } => render::chart_csv(curve),
        })
    }

    /// The figure of the answer as SVG, with the design marked on it.
    pub fn svg(&self) -> Result<String, Error> {
        let svg = match self {
            SafeRegion::Intervals {
                axis,
                sampled,
                current,
                target,
                ..
            } => plot::safe_intervals_svg(
                sampled,
                axis,
                *target,
                *current,
                &render::intervals_title(axis, *target),
            ),
            SafeRegion::Boundary {
                region,
                current,
                target,
                ..
            } => plot::safe_region_svg(region, *current, &render::boundary_title(region, *target)),
            SafeRegion::Chart { curve, point } => {
                plot::universal_chart_svg(curve, (point.beta, point.damping_ratio), render::CHART_TITLE)
            }
        }
        .map_err(Error::Figure)?;
        Ok(self.units().speak_text(&svg))
    }
}
