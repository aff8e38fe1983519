//! Figure data of a sweep: a metric over two swept parameters with the others
//! held fixed, on the sweep's own grid and on a fine grid (for the heat map,
//! and for the 3-D surface like the reference paper's Figs. 4–6 when it is
//! the finer), with the exact stick-slip boundary traced by root finding on
//! the margin.

use crate::engine::metrics::DRIVE_METRICS;
use crate::error::InputError;
use crate::model::units::Units;
use crate::numerics::format::format_significant;
use crate::numerics::spacing::{spaced, Ends};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::FigureSpec;
use crate::problem::tables::{dotted_leaves, number};
use crate::query::boundary::{costly, trace, Branches};
use crate::query::sweep::{Columns, Scale, Sweep};

/// Resolution of the heat map and of the boundary trace on it (cells per
/// axis), for closed-form and for integrated margins.
const MAP_CELLS: usize = 101;
const COSTLY_MAP_CELLS: usize = 21;

/// One axis of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureAxis {
    /// The parameter on the axis.
    pub field: Field,
    /// The sweep's values of this parameter.
    pub values: Vec<f64>,
    /// How the sweep spaced its values.
    pub scale: Scale,
}

impl FigureAxis {
    /// The least and greatest of the sweep's values.
    pub fn range(&self) -> (f64, f64) {
        let lo = self.values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// `count` values spanning the axis, spaced as the sweep's were.
    pub fn fine(&self, count: usize) -> Vec<f64> {
        let (lo, hi) = self.range();
        spaced(lo, hi, count, self.scale, Ends::Computed).collect()
    }
}

/// Everything a figure shows; `NaN` where the metric is undefined or the
/// point is not a valid design.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureData {
    /// The figure's title.
    pub title: String,
    /// A short name for files, e.g. `sticking_time-static_ratio-damping_ratio`.
    pub name: String,
    /// The metric shown.
    pub metric: &'static str,
    /// Its unit in the file's units (empty if dimensionless).
    pub metric_unit: &'static str,
    /// The units the problem file names its quantities in (the axes' labels).
    pub units: Units,
    /// The horizontal axis.
    pub x: FigureAxis,
    /// The vertical axis.
    pub y: FigureAxis,
    /// The other parameters and the values they are held at.
    pub fixed: Vec<(Field, f64)>,
    /// `surface[i][j]`: the metric at `x.values[i]`, `y.values[j]`.
    pub surface: Vec<Vec<f64>>,
    /// The map's finer values along x.
    pub map_x: Vec<f64>,
    /// The map's finer values along y.
    pub map_y: Vec<f64>,
    /// `map[i][j]`: the metric at `map_x[i]`, `map_y[j]`.
    pub map: Vec<Vec<f64>>,
    /// The stick-slip boundary (`M = 0`) over the map, traced by root finding.
    pub boundary: Branches,
}

/// The figures a sweep draws by default: every pair of axes with at least two values (at most six).
pub fn default_figures(sweep: &Sweep) -> Vec<FigureSpec> {
    let swept: Vec<Field> = sweep
        .grid
        .axes
        .iter()
        .filter(|a| a.values.len() > 1)
        .map(|a| a.field)
        .collect();
    let mut out = Vec::new();
    for (i, &x) in swept.iter().enumerate() {
        for &y in &swept[i + 1..] {
            out.push(FigureSpec {
                x: x.path().to_string(),
                y: y.path().to_string(),
                ..Default::default()
            });
        }
    }
    out.truncate(6);
    out
}

fn figure_axis(sweep: &Sweep, path: &str, field_name: &str) -> Result<FigureAxis, InputError> {
    let field = Field::from_value(path, field_name)?;
    let axis = sweep
        .grid
        .axis(field)
        .filter(|a| a.values.len() > 1)
        .ok_or_else(|| InputError::new(field_name, path, "a parameter swept over at least two values"))?;
    Ok(FigureAxis {
        field,
        values: axis.values.clone(),
        scale: axis.scale,
    })
}

/// The metric a figure maps (`sticking_time` when not given), checked
/// against the metric columns of its sweep (`columns`).
fn figure_metric(spec: &FigureSpec, number_in_file: usize, columns: &Columns) -> Result<&'static str, InputError> {
    let name = spec.metric.as_deref().unwrap_or("sticking_time");
    columns.metric_names().find(|m| *m == name).ok_or_else(|| {
        let names: Vec<&str> = columns.metric_names().collect();
        let why = if DRIVE_METRICS.iter().any(|(n, _)| *n == name) {
            format!(" ({name} is a motor drive's metric, and this sweep's design has the ideal drive)")
        } else {
            String::new()
        };
        InputError::new(
            format!("figure[{number_in_file}].metric"),
            name,
            format!("one of {}{why}", names.join(", ")),
        )
    })
}

/// The error of a figure's metric that no sweep is needed to see: a name no
/// sweep has, listed against the ideal drive's metrics (a drive train's are
/// left to the check with the sweep, which knows whether it has a motor).
fn metric_error_without_sweep(spec: &FigureSpec, number_in_file: usize) -> Option<InputError> {
    let name = spec.metric.as_deref()?;
    if DRIVE_METRICS.iter().any(|(n, _)| *n == name) {
        return None;
    }
    let ideal = Columns {
        parameters: Vec::new(),
        drive: false,
    };
    figure_metric(spec, number_in_file, &ideal).err()
}

/// Most points of a figure's surface (the sweep's values of its two axes).
pub const MAX_SURFACE_POINTS: usize = 1_000_000;

/// A `[[figure]]` whose every input is checked: what `check` and
/// `sweep --plot` both validate before anything is computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    x: FigureAxis,
    y: FigureAxis,
    metric: &'static str,
    fixed: Vec<(Field, f64)>,
    /// The sweep's base with the fixed values set.
    base: Scenario,
    name: String,
    /// The sweep's columns, whose metrics the figure may show.
    columns: Columns,
    units: Units,
}

impl Figure {
    /// The problems of figure `number_in_file` that no sweep is needed to see:
    /// its axes' parameter paths and its metric (what `check` lists for a file
    /// whose sweep is bad or absent).
    pub fn field_errors(spec: &FigureSpec, number_in_file: usize) -> Vec<InputError> {
        let at = |key: &str| format!("figure[{number_in_file}].{key}");
        [("x", &spec.x), ("y", &spec.y)]
            .into_iter()
            .filter_map(|(key, path)| Field::from_value(path, &at(key)).err())
            .chain(metric_error_without_sweep(spec, number_in_file))
            .collect()
    }

    /// Check figure `number_in_file` (from 1, for messages) of `sweep`.
    pub fn validate(sweep: &Sweep, spec: &FigureSpec, number_in_file: usize) -> Result<Figure, InputError> {
        let at = |key: &str| format!("figure[{number_in_file}].{key}");
        let x = figure_axis(sweep, &spec.x, &at("x"))?;
        let y = figure_axis(sweep, &spec.y, &at("y"))?;
        // Both axes are swept, and a sweep holds one field of each either-or pair.
        if x.field == y.field {
            return Err(InputError::new(at("y"), &spec.y, "a parameter other than figure.x"));
        }
        let surface_points = x.values.len().saturating_mul(y.values.len());
        if surface_points > MAX_SURFACE_POINTS {
            return Err(InputError::new(
                at("y"),
                format!(
                    "{} (a surface of {} × {} swept values)",
                    spec.y,
                    x.values.len(),
                    y.values.len()
                ),
                format!("axes whose swept values make at most {MAX_SURFACE_POINTS} surface points"),
            ));
        }
        let columns = sweep.columns();
        let metric = figure_metric(spec, number_in_file, &columns)?;
        let mut base: Scenario = sweep.base;
        let mut fixed: Vec<(Field, f64)> = Vec::new();
        // Other swept parameters: their first value unless the figure fixes them.
        for axis in &sweep.grid.axes {
            if axis.field != x.field && axis.field != y.field {
                fixed.push((axis.field, axis.values[0]));
            }
        }
        let mut given: Vec<(Field, String, f64)> = Vec::new();
        if let Some(table) = &spec.fixed {
            let mut leaves = Vec::new();
            dotted_leaves(table, "", &mut leaves);
            for (path, value) in leaves {
                let field = Field::from_path(&path, &at("fixed"))?;
                let name = at(&format!("fixed.{path}"));
                // Setting an axis's partner would be undone at every point.
                let axes = [x.field, y.field];
                if axes.contains(&field) {
                    return Err(InputError::new(name, value, "a parameter other than the figure's axes"));
                }
                if let Some(partner) = field.partner().filter(|p| axes.contains(p)) {
                    return Err(InputError::new(
                        name,
                        value,
                        format!("a parameter other than the figure's axes and their either-or partners ({partner} is an axis)"),
                    ));
                }
                let v = number(value, &name, "a finite number")?;
                given.push((field, name, v));
            }
        }
        let fields: Vec<Field> = given.iter().map(|g| g.0).collect();
        crate::problem::fields::refuse_both_of_a_pair(&fields, &at("fixed"))?;
        for &(field, _, v) in &given {
            // A fixed value takes the place of its own or its partner's swept value.
            match fixed.iter_mut().find(|(f, _)| field.same_quantity(*f)) {
                Some(slot) => *slot = (field, v),
                None => fixed.push((field, v)),
            }
        }
        for &(field, v) in &fixed {
            field.set(&mut base, v);
        }
        // Fixed values are design values: every point of the surface must be a design.
        for &xv in &x.values {
            for &yv in &y.values {
                let mut point = base;
                x.field.set(&mut point, xv);
                y.field.set(&mut point, yv);
                if let Err(e) = point.validate() {
                    let culprit = given.iter().find(|(f, _, _)| f.path() == e.field);
                    return Err(match culprit {
                        Some((_, name, _)) => InputError {
                            field: name.clone(),
                            ..e
                        },
                        None => InputError {
                            field: format!(
                                "{} (at {} = {}, {} = {})",
                                e.field,
                                x.field,
                                format_significant(xv, 6),
                                y.field,
                                format_significant(yv, 6)
                            ),
                            ..e
                        },
                    });
                }
            }
        }
        let units = sweep.units();
        let short = |f: Field| units.path(f.path()).rsplit('.').next().unwrap_or("").to_string();
        let name = format!("{metric}-{}-{}", short(x.field), short(y.field));
        Ok(Figure {
            x,
            y,
            metric,
            fixed,
            base,
            name,
            columns,
            units,
        })
    }

    /// The file-name stem of the figure's SVGs.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The figure's data, the heat map as fine as the engine's cost allows.
    pub fn data(&self) -> FigureData {
        // A numerical engine costs milliseconds per design: a coarser map.
        let cells = if costly(&self.base) {
            COSTLY_MAP_CELLS
        } else {
            MAP_CELLS
        };
        self.data_on(cells)
    }

    /// The figure's data with a heat map (and boundary grid) of `cells × cells` points.
    pub(crate) fn data_on(&self, cells: usize) -> FigureData {
        let cells = cells.max(2);
        let Figure {
            x,
            y,
            metric,
            fixed,
            base,
            name,
            columns,
            units,
        } = self.clone();
        let value_at = |xv: f64, yv: f64| {
            let mut point = base;
            x.field.set(&mut point, xv);
            y.field.set(&mut point, yv);
            point
                .metrics()
                .ok()
                .and_then(|m| columns.metric_value(&m, metric))
                .unwrap_or(f64::NAN)
        };
        let grid = |xs: &[f64], ys: &[f64]| -> Vec<Vec<f64>> {
            xs.iter()
                .map(|&xv| ys.iter().map(|&yv| value_at(xv, yv)).collect())
                .collect()
        };
        let surface = grid(&x.values, &y.values);
        let (map_x, map_y) = (x.fine(cells), y.fine(cells));
        let map = grid(&map_x, &map_y);
        // The boundary on the map's own grid, so that it crosses exactly the
        // cells whose corners lie on different sides of M = 0.
        let boundary = trace(&base, (x.field, &map_x), (y.field, &map_y), 0.0).branches;
        let fixed_text: Vec<String> = fixed
            .iter()
            .map(|(f, v)| match f.unit() {
                "–" => format!("{} = {}", units.path(f.path()), format_significant(*v, 6)),
                unit => format!(
                    "{} = {} {}",
                    units.path(f.path()),
                    format_significant(*v, 6),
                    units.unit(unit)
                ),
            })
            .collect();
        FigureData {
            title: format!(
                "{metric} over {} and {}{}{}",
                units.path(x.field.path()),
                units.path(y.field.path()),
                if fixed_text.is_empty() { "" } else { " — " },
                fixed_text.join(", ")
            ),
            name,
            metric,
            metric_unit: columns.metric(metric).map_or("", |(_, unit)| units.unit(unit)),
            units,
            x,
            y,
            fixed,
            surface,
            map_x,
            map_y,
            map,
            boundary,
        }
    }
}

/// Check every figure of `sweep`; figures that would write the same files
/// (the same metric and axes, different fixed values) are told apart by
/// their number in the file, e.g. `sticking_time-mu-damping_ratio-figure2`.
pub fn validate_figures(sweep: &Sweep, specs: &[FigureSpec]) -> Result<Vec<Figure>, InputError> {
    let mut figures: Vec<Figure> = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        let mut figure = Figure::validate(sweep, spec, i + 1)?;
        if figures.iter().any(|f| f.name == figure.name) {
            figure.name = format!("{}-figure{}", figure.name, i + 1);
        }
        figures.push(figure);
    }
    Ok(figures)
}

impl FigureData {
    /// The label of `axis`, one of this figure's, as the problem file names
    /// its parameter and unit (`system.inertia [kg·m²]` in a rotary file).
    pub fn axis_label(&self, axis: &FigureAxis) -> String {
        format!(
            "{} [{}]",
            self.units.path(axis.field.path()),
            self.units.unit(axis.field.unit())
        )
    }

    /// Compute figure `number_in_file` (from 1, for messages) of `sweep`.
    pub fn compute(sweep: &Sweep, spec: &FigureSpec, number_in_file: usize) -> Result<FigureData, InputError> {
        Ok(Figure::validate(sweep, spec, number_in_file)?.data())
    }

    /// [`FigureData::compute`] with a heat map (and boundary grid) of `cells × cells` points.
    pub fn compute_on(
        sweep: &Sweep,
        spec: &FigureSpec,
        number_in_file: usize,
        cells: usize,
    ) -> Result<FigureData, InputError> {
        Ok(Figure::validate(sweep, spec, number_in_file)?.data_on(cells))
    }
}
