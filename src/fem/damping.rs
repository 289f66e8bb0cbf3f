//! Damping models, applied per mode (the engine runs modal coordinates).
//!
//! - Rayleigh `C = α M + β K`; stiffness-proportional (α = 0) a mode at ω gets `ζ = β ω / 2`,
//!   which grows with frequency.
//! - Loss factors per part by the modal strain energy method: `ζ = ½ Σ_p η_p E_p / E`, where
//!   `E_p / E` is the part's share of the mode's strain energy. The standard way to give an
//!   assembled structure of different materials its damping (Johnson & Kienholz, AIAA J. 20,
//!   1982).

/// How a mode's damping ratio is found.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Damping {
    /// `C = alpha M + beta K`.
    Rayleigh { alpha: f64, beta: f64 },
    /// Loss factor η of each part, indexed like the mesh's parts.
    LossFactors(Vec<f64>),
}

impl Damping {
    /// Damping ratio of a mode with angular frequency `omega` and the given strain-energy
    /// shares per part.
    pub fn ratio(&self, omega: f64, strain_shares: &[f64]) -> f64 {
        match self {
            Damping::Rayleigh { alpha, beta } => {
                if omega > 0.0 {
                    0.5 * (alpha / omega + beta * omega)
                } else {
                    0.0
                }
            }
            Damping::LossFactors(eta) => {
                0.5 * strain_shares
                    .iter()
                    .zip(eta)
                    .map(|(s, e)| s * e)
                    .sum::<f64>()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_proportional_damping_grows_with_frequency() {
        let d = Damping::Rayleigh {
            alpha: 0.0,
            beta: 2e-4,
        };
        assert!((d.ratio(1000.0, &[]) - 0.1).abs() < 1e-15);
        assert!((d.ratio(2000.0, &[]) - 0.2).abs() < 1e-15);
    }

    #[test]
    fn loss_factors_weight_by_strain_energy() {
        let d = Damping::LossFactors(vec![1e-3, 1e-2]);
        assert!((d.ratio(1.0, &[0.5, 0.5]) - 0.5 * 0.5 * 1.1e-2).abs() < 1e-15);
    }
}
