//! Friction models (DESIGN §1). A closed set, so an enum.
//!
//! **stiction** (Karnopp-type switching, the reference paper's Eq. 2): while
//! the block is stuck (`v = 0`) friction balances the applied force `F_e` as
//! long as `|F_e| < F_s` and the block breaks away when `|F_e| ≥ F_s`; while it
//! slides, `F_f = F_c sgn(v)`.

use serde::{Deserialize, Serialize};

/// Which friction law acts between block and surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// Static friction `F_s` while stuck, Coulomb friction `F_c` while sliding.
    #[default]
    Stiction,
}

impl FrictionModel {
    pub fn name(self) -> &'static str {
        match self {
            FrictionModel::Stiction => "stiction",
        }
    }
}

/// The friction of a validated design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    pub model: FrictionModel,
    /// Kinetic (Coulomb) friction force `F_c` (N), > 0.
    pub kinetic_force: f64,
    /// Static friction force `F_s` (N), `F_s ≥ F_c`.
    pub static_force: f64,
}

impl Friction {
    /// Sliding friction force (N) at block velocity `v` (m/s), opposing the motion.
    pub fn sliding_force(&self, v: f64) -> f64 {
        match self.model {
            FrictionModel::Stiction => self.kinetic_force * v.signum(),
        }
    }
}
