//! The fitted parameters of an identification: their paths, starting values and
//! bounds as `[identify]` names them, and the problem or design at any values.

use serde::Deserialize;

use crate::error::InputError;
use crate::model::design::{critical_damping, Design, DesignSpec, FrictionSpec, SystemSpec};
use crate::model::drive::DriveSpec;
use crate::problem::fields::Field;
use crate::problem::overrides::set_path;
use crate::problem::spec::ProblemSpec;
use crate::problem::tables::{dotted_leaves, interval, Ends};

/// What `identify` fits when `identify.fit` is absent.
pub const DEFAULT_FIT: [&str; 3] = ["friction.static_force", "friction.kinetic_force", "system.damping"];

/// Numeric keys of `[friction]` beyond the forces, which only some models read.
const FRICTION_KEYS: [&str; 6] = [
    "stribeck_velocity",
    "stribeck_exponent",
    "viscous",
    "sigma0",
    "sigma1",
    "sigma2",
];

/// The fitted parameters and the problem they belong to.
#[derive(Debug, Clone)]
pub struct Parameters {
    paths: Vec<String>,
    start: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    scale: Vec<f64>,
    /// `[system]`, `[friction]` and `[drive]` as a TOML table, where values are set.
    sections: toml::Table,
    /// The problem without `[measurement]` and `[identify]`.
    problem: ProblemSpec,
}

fn allowed_paths() -> String {
    let mut paths: Vec<String> = crate::problem::fields::FIELDS
        .iter()
        .filter(|(f, _, _)| *f != Field::Duration)
        .map(|(_, p, _)| p.to_string())
        .collect();
    paths.extend(FRICTION_KEYS.iter().map(|k| format!("friction.{k}")));
    format!(
        "a numeric parameter of [system], [friction] or a motor's [drive]: one of {}",
        paths.join(", ")
    )
}

impl Parameters {
    /// The parameters `spec` fits (`identify.fit`, default `default_fit`), their
    /// starting values (the problem's own) and bounds (`identify.bounds`, default
    /// the range each parameter allows).
    pub fn of(spec: &ProblemSpec, default_fit: &[&str]) -> Result<Parameters, InputError> {
        let identify = spec.identify.clone().unwrap_or_default();
        if identify.max_iterations == Some(0) {
            return Err(InputError::new("identify.max_iterations", 0, "a whole number ≥ 1"));
        }
        let paths: Vec<String> = match identify.fit {
            Some(paths) if paths.is_empty() => {
                return Err(InputError::new(
                    "identify.fit",
                    "[]",
                    "a non-empty list of parameter paths",
                ));
            }
            Some(paths) => paths,
            None => default_fit.iter().map(|p| p.to_string()).collect(),
        };
        let mut problem = spec.clone();
        problem.measurement = None;
        problem.identify = None;
        let design = problem.scenario().design.validate()?;
        let sections = sections_of(&problem)?;
        let mut start = Vec::new();
        let mut scale = Vec::new();
        let mut lower = Vec::new();
        for (i, path) in paths.iter().enumerate() {
            let field = format!("identify.fit[{i}]");
            if paths[..i].contains(path) {
                return Err(InputError::new(field, path, "a parameter not listed before"));
            }
            let (value, floor) = match Field::from_path(path, "identify.fit")
                .ok()
                .filter(|f| *f != Field::Duration)
            {
                Some(f) => {
                    if let Some(partner) = f.partner().filter(|p| paths.iter().any(|q| q == p.path())) {
                        return Err(InputError::new(
                            field,
                            path,
                            format!("not fitted together with {partner}: they are one either-or pair"),
                        ));
                    }
                    let value = f.value_in(&design, 0.0);
                    // Only a motor's fields are NaN: the ideal drive, or a limit not given.
                    if value.is_nan() {
                        return Err(InputError::new(
                            path.clone(),
                            "missing",
                            "a starting value in [drive] with drive.model = \"motor\" (identify.fit lists it)",
                        ));
                    }
                    (value, if f == Field::StaticRatio { 1.0 } else { 0.0 })
                }
                None => {
                    let key = path.strip_prefix("friction.").filter(|k| FRICTION_KEYS.contains(k));
                    let Some(key) = key else {
                        return Err(InputError::new(field, path, allowed_paths()));
                    };
                    let value = sections
                        .get("friction")
                        .and_then(|f| f.get(key))
                        .and_then(toml::Value::as_float)
                        .ok_or_else(|| {
                            InputError::new(
                                path.clone(),
                                "missing",
                                "a starting value in [friction] (identify.fit lists it)",
                            )
                        })?;
                    (value, 0.0)
                }
            };
            let typical = match path.as_str() {
                "system.damping" => critical_damping(design.stiffness(), design.mass()) * 0.01,
                "system.damping_ratio" => 0.01,
                _ => 0.0,
            };
            start.push(value);
            scale.push(if value != 0.0 {
                value.abs()
            } else if typical > 0.0 {
                typical
            } else {
                1.0
            });
            lower.push(floor);
        }
        let mut upper = vec![f64::INFINITY; paths.len()];
        if let Some(bounds) = &identify.bounds {
            let mut leaves = Vec::new();
            dotted_leaves(bounds, "", &mut leaves);
            for (path, value) in leaves {
                let name = format!("identify.bounds.{path}");
                let i = paths.iter().position(|p| *p == path).ok_or_else(|| {
                    InputError::new(
                        &name,
                        "given",
                        format!("a bound of a fitted parameter ({})", paths.join(", ")),
                    )
                })?;
                let table = value
                    .as_table()
                    .ok_or_else(|| InputError::new(&name, value, "an interval { from, to }"))?;
                let (lo, hi) = interval(table, &name, "an interval { from, to }", Ends::Distinct)?;
                if hi <= lower[i] {
                    return Err(InputError::new(
                        format!("{name}.to"),
                        hi,
                        format!("a number > {}", lower[i]),
                    ));
                }
                lower[i] = lo.max(lower[i]);
                upper[i] = hi;
                if !(start[i] >= lower[i] && start[i] <= upper[i]) {
                    return Err(InputError::new(
                        path.clone(),
                        start[i],
                        format!("a starting value inside identify.bounds.{path} = [{lo}, {hi}]"),
                    ));
                }
                if start[i] == 0.0 {
                    scale[i] = (hi - lower[i]) / 100.0;
                }
            }
        }
        Ok(Parameters {
            paths,
            start,
            lower,
            upper,
            scale,
            sections,
            problem,
        })
    }

    /// The fitted paths, in order.
    pub fn paths(&self) -> &[String] {
        &self.paths
    }
    /// The starting values (the problem's own).
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    /// Lower bounds.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }
    /// Upper bounds (infinite where none is given).
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }
    /// A typical size of each parameter (> 0), for difference steps.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// The index of `path` among the fitted parameters.
    pub fn index(&self, path: &str) -> Option<usize> {
        self.paths.iter().position(|p| p == path)
    }

    fn sections_with(&self, values: &[f64]) -> Result<toml::Table, InputError> {
        let mut sections = self.sections.clone();
        for (path, &value) in self.paths.iter().zip(values) {
            set_path(&mut sections, path, toml::Value::Float(value))
                .map_err(|why| InputError::new(path.clone(), value, why))?;
        }
        Ok(sections)
    }

    /// The design at `values` of the fitted parameters, or the rule it breaks.
    pub fn design_with(&self, values: &[f64]) -> Result<Design, InputError> {
        let sections = self.sections_with(values)?;
        design_spec_of(&sections)?.validate()
    }

    /// The problem (without `[measurement]` and `[identify]`) at `values`.
    pub fn problem_with(&self, values: &[f64]) -> Result<ProblemSpec, InputError> {
        let design = design_spec_of(&self.sections_with(values)?)?;
        let mut problem = self.problem.clone();
        problem.system = design.system;
        problem.friction = design.friction;
        problem.drive = design.drive;
        Ok(problem)
    }
}

/// `[system]`, `[friction]` and `[drive]` of a problem as one TOML table.
fn sections_of(problem: &ProblemSpec) -> Result<toml::Table, InputError> {
    let mut table = toml::Table::new();
    for (name, value) in [
        ("system", toml::Value::try_from(problem.system)),
        ("friction", toml::Value::try_from(problem.friction)),
        ("drive", toml::Value::try_from(problem.drive)),
    ] {
        let value = value.map_err(|e| InputError::new(name, "not representable", e.to_string()))?;
        table.insert(name.to_string(), value);
    }
    Ok(table)
}

fn design_spec_of(sections: &toml::Table) -> Result<DesignSpec, InputError> {
    let part = |name: &str| {
        sections
            .get(name)
            .cloned()
            .unwrap_or(toml::Value::Table(toml::Table::new()))
    };
    let system =
        SystemSpec::deserialize(part("system")).map_err(|e| InputError::new("system", "set", e.to_string()))?;
    let friction =
        FrictionSpec::deserialize(part("friction")).map_err(|e| InputError::new("friction", "set", e.to_string()))?;
    let drive = DriveSpec::deserialize(part("drive")).map_err(|e| InputError::new("drive", "set", e.to_string()))?;
    Ok(DesignSpec {
        system,
        friction,
        drive,
    })
}
