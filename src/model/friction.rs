//! Friction models. A closed set, so an enum.
//!
//! **stiction** (Karnopp-type switching, the reference paper's Eq. 2): while
//! the block is stuck (`v = 0`) friction balances the applied force `F_e` as
//! long as `|F_e| < F_s` and the block breaks away when `|F_e| ≥ F_s`; while it
//! slides, `F_f = F_c sgn(v)`.
//!
//! **stribeck**: the same sticking, sliding friction
//! `F_c + (F_s − F_c) exp(−(|v|/v_s)^δ) + σ_v |v|` against the motion.
//!
//! **lugre** (Canudas de Wit, Olsson, Åström, Lischinsky 1995): bristle
//! deflection `ż = v − σ0 |v| z / g(v)`, `g(v) = F_c + (F_s − F_c) exp(−(v/v_s)²)` ([`lugre_g`]),
//! friction `σ0 z + σ1 ż + σ2 v`; the block counts as stuck while `|v|` is
//! below a stated threshold.

use serde::{Deserialize, Serialize};

/// Which friction law acts between block and surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// Static friction `F_s` while stuck, Coulomb friction `F_c` while sliding.
    #[default]
    Stiction,
    /// True sticking, the Stribeck curve while sliding.
    Stribeck,
    /// The LuGre bristle model (stiff).
    Lugre,
}

impl FrictionModel {
    /// Every model, in the order of their names' lists.
    pub const ALL: [FrictionModel; 3] = [FrictionModel::Stiction, FrictionModel::Stribeck, FrictionModel::Lugre];

    /// Its name in problem files and output (`stiction`, `stribeck`, `lugre`).
    pub fn name(self) -> &'static str {
        match self {
            FrictionModel::Stiction => "stiction",
            FrictionModel::Stribeck => "stribeck",
            FrictionModel::Lugre => "lugre",
        }
    }
}

impl std::fmt::Display for FrictionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A model from its name; the error lists every name.
impl std::str::FromStr for FrictionModel {
    type Err = String;

    fn from_str(name: &str) -> Result<FrictionModel, String> {
        FrictionModel::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = FrictionModel::ALL.map(FrictionModel::name).to_vec();
                format!("{name:?} is not a friction model ({})", names.join(", "))
            })
    }
}

/// The parameters of a friction law beyond `F_c` and `F_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrictionLaw {
    /// Stiction: no parameters beyond the forces.
    Stiction,
    /// The Stribeck curve `F_c + (F_s − F_c) exp(−(|v|/v_s)^δ) + σ_v |v|`.
    Stribeck {
        /// Stribeck velocity `v_s` (m/s), > 0.
        velocity: f64,
        /// Stribeck exponent `δ` (–), > 0.
        exponent: f64,
        /// Viscous friction `σ_v` (N·s/m), ≥ 0.
        viscous: f64,
    },
    /// The LuGre bristle model.
    Lugre {
        /// Bristle stiffness `σ0` (N/m), > 0.
        sigma0: f64,
        /// Bristle damping `σ1` (N·s/m), ≥ 0.
        sigma1: f64,
        /// Viscous friction `σ2` (N·s/m), ≥ 0.
        sigma2: f64,
        /// Stribeck velocity `v_s` (m/s), > 0.
        stribeck_velocity: f64,
        /// Below this `|v|` (m/s) the block counts as stuck, > 0.
        stuck_velocity: f64,
    },
}

/// LuGre's steady-state friction curve `g(v) = F_c + (F_s − F_c) exp(−(v/v_s)²)`
/// (N) at velocity `v` (m/s), from the kinetic force `F_c` (N), the static
/// force `F_s` (N) and the Stribeck velocity `v_s` (m/s). It sets the bristle
/// deflection of steady sliding, `z = g(v)/σ0`; even in `v`.
pub fn lugre_g(kinetic_force: f64, static_force: f64, stribeck_velocity: f64, v: f64) -> f64 {
    kinetic_force + (static_force - kinetic_force) * (-(v / stribeck_velocity).powi(2)).exp()
}

/// The friction of a validated design: built only by
/// [`DesignSpec::validate`](crate::model::design::DesignSpec::validate), so
/// `0 < F_c ≤ F_s` and the law's parameters are in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    model: FrictionModel,
    law: FrictionLaw,
    kinetic_force: f64,
    static_force: f64,
}

impl Friction {
    /// Friction of a validated design; the caller has checked every value.
    pub(crate) fn new(model: FrictionModel, law: FrictionLaw, kinetic_force: f64, static_force: f64) -> Friction {
        Friction {
            model,
            law,
            kinetic_force,
            static_force,
        }
    }
    /// Which friction model acts.
    pub fn model(&self) -> FrictionModel {
        self.model
    }
    /// The model's parameters beyond `F_c` and `F_s`.
    pub fn law(&self) -> FrictionLaw {
        self.law
    }
    /// Kinetic (Coulomb) friction force `F_c` (N), > 0.
    pub fn kinetic_force(&self) -> f64 {
        self.kinetic_force
    }
    /// Static friction force `F_s` (N), `F_s ≥ F_c`.
    pub fn static_force(&self) -> f64 {
        self.static_force
    }

    /// Magnitude of the sliding friction (N) at speed `|v|` (m/s), for the
    /// models with true sticking; for LuGre the steady-state friction
    /// `g(|v|) + σ2 |v|` (bristles at rest, `z = g/σ0`).
    pub fn sliding_magnitude(&self, speed: f64) -> f64 {
        let (fc, fs) = (self.kinetic_force, self.static_force);
        match self.law {
            FrictionLaw::Stiction => fc,
            FrictionLaw::Stribeck {
                velocity,
                exponent,
                viscous,
            } => fc + (fs - fc) * (-(speed / velocity).powf(exponent)).exp() + viscous * speed,
            FrictionLaw::Lugre {
                stribeck_velocity,
                sigma2,
                ..
            } => lugre_g(fc, fs, stribeck_velocity, speed) + sigma2 * speed,
        }
    }

    /// The friction force (N) along a prescribed motion: LuGre's bristles integrated
    /// over the samples `time` with velocities `velocity`, the law's forces `F_c`, `F_s`
    /// scaled by `load` at each sample (the normal force over the load they are given
    /// at; 1 without it). `None` for the laws with true sticking, whose force while
    /// stuck is not a function of the motion.
    ///
    /// With the velocity (and the load) held at the interval's mean `v̄` between two
    /// samples, `ż = v̄ − a z`, `a = σ0 |v̄| / g(v̄)`, is linear with constant
    /// coefficients, so each step is exact, `z ← z̄ + (z − z̄) e^{−a h}`, `z̄ = v̄ / a`,
    /// however stiff the bristles; the mean velocity makes it second order in the
    /// step for a velocity that changes within it.
    /// The bristles start carrying `first_force` (the record's force at its start),
    /// `z₀ = first_force / σ0` clipped to their steady range `|z| ≤ g(v₀)/σ0`.
    pub fn force_along(
        &self,
        time: &[f64],
        velocity: &[f64],
        load: &dyn Fn(usize) -> f64,
        first_force: f64,
    ) -> Option<Vec<f64>> {
        let FrictionLaw::Lugre {
            sigma0,
            sigma1,
            sigma2,
            stribeck_velocity,
            ..
        } = self.law
        else {
            return None;
        };
        let g = |v: f64, n: f64| n * lugre_g(self.kinetic_force, self.static_force, stribeck_velocity, v);
        let n = time.len().min(velocity.len());
        let mut out = Vec::with_capacity(n);
        let mut z = f64::NAN;
        for i in 0..n {
            let (v, gi) = (velocity[i], g(velocity[i], load(i)));
            if i == 0 {
                z = (first_force / sigma0).clamp(-gi / sigma0, gi / sigma0);
            }
            out.push(sigma0 * z + sigma1 * (v - sigma0 * v.abs() * z / gi) + sigma2 * v);
            if i + 1 < n {
                // Held at the interval's mean velocity and load: ż = v̄ − a z, exactly.
                let v_mean = 0.5 * (v + velocity[i + 1]);
                let g_mean = g(v_mean, 0.5 * (load(i) + load(i + 1)));
                let a = sigma0 * v_mean.abs() / g_mean;
                if a > 0.0 {
                    let steady = v_mean / a;
                    z = steady + (z - steady) * (-a * (time[i + 1] - time[i])).exp();
                }
            }
        }
        Some(out)
    }

    /// The law's viscous friction coefficient (N·s/m): Stribeck's `σ_v`,
    /// LuGre's `σ2`, 0 for stiction. It is the part of the sliding friction
    /// linear in `v`, acting on a sliding block as a damper to ground does.
    pub fn viscous(&self) -> f64 {
        match self.law {
            FrictionLaw::Stiction => 0.0,
            FrictionLaw::Stribeck { viscous, .. } => viscous,
            FrictionLaw::Lugre { sigma2, .. } => sigma2,
        }
    }

    /// The friction force (N) on a block sliding at `v` in the mode of direction
    /// `sign` (±1), for the models with true sticking: `sign (F(|v|) − σ_v |v|) + σ_v v`.
    /// The mode, not sgn(v), fixes the direction for a whole slip (a right-hand side
    /// that jumps at v = 0 would hide the root that ends it), and the viscous term
    /// stays a damper past v = 0.
    pub fn sliding_against(&self, sign: f64, v: f64) -> f64 {
        let viscous = self.viscous();
        let speed = v.abs();
        sign * (self.sliding_magnitude(speed) - viscous * speed) + viscous * v
    }

    /// LuGre's bristle rate `ż = v − σ0 |v| z / g(v)` and friction force
    /// `σ0 z + σ1 ż + σ2 v` (N) at velocity `v` and bristle deflection `z`;
    /// `None` for the other laws.
    pub fn lugre_rate_and_force(&self, v: f64, z: f64) -> Option<(f64, f64)> {
        let FrictionLaw::Lugre {
            sigma0,
            sigma1,
            sigma2,
            stribeck_velocity,
            ..
        } = self.law
        else {
            return None;
        };
        let z_rate = v - sigma0 * v.abs() * z / lugre_g(self.kinetic_force, self.static_force, stribeck_velocity, v);
        Some((z_rate, sigma0 * z + sigma1 * z_rate + sigma2 * v))
    }

    /// `d(sliding_magnitude)/d|v|` at speed `|v|` (N·s/m).
    pub fn sliding_slope(&self, speed: f64) -> f64 {
        let (fc, fs) = (self.kinetic_force, self.static_force);
        match self.law {
            FrictionLaw::Stiction => 0.0,
            FrictionLaw::Stribeck {
                velocity,
                exponent,
                viscous,
            } => {
                let r = speed / velocity;
                -(fs - fc) * exponent * r.powf(exponent - 1.0) / velocity * (-r.powf(exponent)).exp() + viscous
            }
            FrictionLaw::Lugre {
                stribeck_velocity,
                sigma2,
                ..
            } => {
                let r = speed / stribeck_velocity;
                -(fs - fc) * 2.0 * r / stribeck_velocity * (-r * r).exp() + sigma2
            }
        }
    }
}
