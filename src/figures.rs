//! Figure data of a sweep: a metric over two swept parameters with the others
//! held fixed, on the sweep's own grid (for the 3-D surface, like the
//! reference paper's Figs. 4–6) and on a fine grid (for the heat map), with
//! the exact stick-slip boundary traced by root finding on the margin.

use crate::boundary::{costly, linspace, trace, Branches};
use crate::error::InputError;
use crate::fields::Field;
use crate::metrics::{metric_unit, METRIC_NAMES};
use crate::numbers::format_significant;
use crate::problem::{FigureSpec, Scenario};
use crate::sweep::{dotted_leaves, number, Scale, Sweep};

/// Resolution of the heat map and of the boundary trace on it (cells per
/// axis), for closed-form and for integrated margins.
const MAP_CELLS: usize = 101;
const COSTLY_MAP_CELLS: usize = 21;

/// One axis of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureAxis {
    pub field: Field,
    /// The sweep's values of this parameter.
    pub values: Vec<f64>,
    pub scale: Scale,
}

impl FigureAxis {
    pub fn range(&self) -> (f64, f64) {
        let lo = self.values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// `count` values spanning the axis, spaced as the sweep's were.
    pub fn fine(&self, count: usize) -> Vec<f64> {
        let (lo, hi) = self.range();
        match self.scale {
            Scale::Linear => linspace(lo, hi, count).collect(),
            Scale::Log => linspace(lo.ln(), hi.ln(), count).map(f64::exp).collect(),
        }
    }
}

/// Everything a figure shows; `NaN` where the metric is undefined or the
/// point is not a valid design.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureData {
    pub title: String,
    /// A short name for files, e.g. `sticking_time-static_ratio-damping_ratio`.
    pub name: String,
    pub metric: &'static str,
    pub metric_unit: &'static str,
    pub x: FigureAxis,
    pub y: FigureAxis,
    /// The other parameters and the values they are held at.
    pub fixed: Vec<(Field, f64)>,
    /// `surface[i][j]`: the metric at `x.values[i]`, `y.values[j]`.
    pub surface: Vec<Vec<f64>>,
    pub map_x: Vec<f64>,
    pub map_y: Vec<f64>,
    /// `map[i][j]`: the metric at `map_x[i]`, `map_y[j]`.
    pub map: Vec<Vec<f64>>,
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

impl FigureData {
    /// Compute figure `number` (from 1, for messages) of `sweep`.
    pub fn compute(sweep: &Sweep, spec: &FigureSpec, number_in_file: usize) -> Result<FigureData, InputError> {
        // A numerical engine costs milliseconds per design: a coarser map.
        let cells = if costly(&sweep.base) {
            COSTLY_MAP_CELLS
        } else {
            MAP_CELLS
        };
        Self::compute_on(sweep, spec, number_in_file, cells)
    }

    /// [`FigureData::compute`] with a heat map (and boundary grid) of `cells × cells` points.
    pub fn compute_on(
        sweep: &Sweep,
        spec: &FigureSpec,
        number_in_file: usize,
        cells: usize,
    ) -> Result<FigureData, InputError> {
        let cells = cells.max(2);
        let at = |key: &str| format!("figure[{number_in_file}].{key}");
        let x = figure_axis(sweep, &spec.x, &at("x"))?;
        let y = figure_axis(sweep, &spec.y, &at("y"))?;
        if x.field == y.field {
            return Err(InputError::new(at("y"), &spec.y, "a parameter other than figure.x"));
        }
        let metric_name = spec.metric.as_deref().unwrap_or("sticking_time");
        let metric = METRIC_NAMES
            .into_iter()
            .find(|m| *m == metric_name)
            .ok_or_else(|| InputError::new(at("metric"), metric_name, format!("one of {}", METRIC_NAMES.join(", "))))?;
        let mut base: Scenario = sweep.base;
        let mut fixed: Vec<(Field, f64)> = Vec::new();
        // Other swept parameters: their first value unless the figure fixes them.
        for axis in &sweep.grid.axes {
            if axis.field != x.field && axis.field != y.field {
                fixed.push((axis.field, axis.values[0]));
            }
        }
        if let Some(table) = &spec.fixed {
            let mut leaves = Vec::new();
            dotted_leaves(table, "", &mut leaves);
            for (path, value) in leaves {
                let field = Field::from_path(&path, &at("fixed"))?;
                let name = at(&format!("fixed.{path}"));
                if field == x.field || field == y.field {
                    return Err(InputError::new(name, value, "a parameter other than the figure's axes"));
                }
                let v = number(value, &name, "a finite number")?;
                match fixed.iter_mut().find(|(f, _)| *f == field) {
                    Some(slot) => slot.1 = v,
                    None => fixed.push((field, v)),
                }
            }
        }
        for &(field, v) in &fixed {
            field.set(&mut base, v);
        }
        let value_at = |xv: f64, yv: f64| {
            let mut point = base;
            x.field.set(&mut point, xv);
            y.field.set(&mut point, yv);
            point.metrics().ok().and_then(|m| m.value(metric)).unwrap_or(f64::NAN)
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
                "–" => format!("{} = {}", f.path(), format_significant(*v, 6)),
                unit => format!("{} = {} {unit}", f.path(), format_significant(*v, 6)),
            })
            .collect();
        let short = |f: Field| f.path().rsplit('.').next().unwrap_or("").to_string();
        Ok(FigureData {
            title: format!(
                "{metric} over {} and {}{}{}",
                x.field.path(),
                y.field.path(),
                if fixed_text.is_empty() { "" } else { " — " },
                fixed_text.join(", ")
            ),
            name: format!("{metric}-{}-{}", short(x.field), short(y.field)),
            metric,
            metric_unit: metric_unit(metric).unwrap_or(""),
            x,
            y,
            fixed,
            surface,
            map_x,
            map_y,
            map,
            boundary,
        })
    }
}
