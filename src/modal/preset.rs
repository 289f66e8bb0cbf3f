//! The damping presets users choose between, and what each means for the FEM: the asset
//! keeps the body's damping ratios under each, so the engine switches without the FEM.

use crate::fem::Damping;
use crate::model::{LossFactors, Materials};

/// The paper's damping `C = β K`: β (s). It gives a 440 Hz mode ζ ≈ 0.14 (Q ≈ 3.6), far more
/// than a real string's, which is why it is a preset for study and not the default.
pub const PAPER_STIFFNESS_DAMPING: f64 = 1e-4;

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

    /// The FEM damping this preset stands for on an instrument of `materials`: the default
    /// preset takes its noise suppressor's own loss factor.
    pub fn damping_of(self, materials: &Materials) -> Damping {
        match self {
            DampingPreset::Default => Damping::LossFactors(
                LossFactors {
                    suppressor: materials.suppressor.loss_factor,
                    ..LossFactors::default()
                }
                .per_part(),
            ),
            DampingPreset::Paper => self.damping(),
        }
    }

    /// The FEM damping this preset stands for (the paper's materials).
    pub fn damping(self) -> Damping {
        match self {
            DampingPreset::Default => Damping::LossFactors(LossFactors::default().per_part()),
            DampingPreset::Paper => Damping::Rayleigh {
                alpha: 0.0,
                beta: PAPER_STIFFNESS_DAMPING,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_damping_at_440_hz_is_about_q_3_6() {
        let zeta = DampingPreset::Paper
            .damping()
            .ratio(std::f64::consts::TAU * 440.0, &[]);
        assert!((zeta - 0.1382).abs() < 1e-3, "{zeta}");
        assert!((1.0 / (2.0 * zeta) - 3.6).abs() < 0.05);
    }
}
