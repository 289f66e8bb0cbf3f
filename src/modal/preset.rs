//! The damping presets users choose between, and what each means for the FEM: the asset
//! keeps the body's damping ratios under each, so the engine switches without the FEM.

use crate::fem::Damping;
use crate::model::LossFactors;

/// The damping presets users choose between.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingPreset {
    /// Per-part loss factors ([`LossFactors`]): a sensible instrument.
    Default,
    /// The paper's `C = 1e-4 K`.
    Paper,
}

impl DampingPreset {
    pub const ALL: [DampingPreset; 2] = [DampingPreset::Default, DampingPreset::Paper];

    /// The FEM damping this preset stands for.
    pub fn damping(self) -> Damping {
        match self {
            DampingPreset::Default => Damping::LossFactors(LossFactors::default().per_part()),
            DampingPreset::Paper => Damping::paper(),
        }
    }
}
