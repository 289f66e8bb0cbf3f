//! Mode tables of the erhu, as `erhu modes` prints them.

use super::air::AirModes;
use super::analysis::{Modes, kinetic_shares, modes_below};
use super::lanczos::{EigenError, EigenOptions, Progress};
use super::preset::DampingPreset;
use crate::fem::{AssemblyError, Coupling, Damping, System, assemble};
use crate::model::{ErhuModel, Part};
use faer::Mat;
use std::collections::BTreeMap;

/// One row of the mode table.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ModeReport {
    pub index: usize,
    pub freq_hz: f64,
    pub damping_ratio: f64,
    /// Part holding most of the kinetic energy.
    pub dominant: String,
    /// Kinetic-energy share of every part; in air, also `air`: the energy its reactance
    /// stores, the parts sharing the rest.
    pub fractions: BTreeMap<String, f64>,
    /// In air: the loss factor `2ζ` of the mode's radiation alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radiation_loss_factor: Option<f64>,
}

/// Why a mode analysis failed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    #[error(transparent)]
    Eigen(#[from] EigenError),
}

/// Assembles the whole instrument and solves for its modes up to `max_freq_hz`.
pub fn solve_full(
    model: &ErhuModel,
    coupling: Coupling,
    max_freq_hz: f64,
    progress: Progress<'_>,
) -> Result<(System, Modes), AnalysisError> {
    let opts = EigenOptions {
        par: faer::Par::rayon(0),
        ..Default::default()
    };
    solve_full_with(model, coupling, max_freq_hz, &opts, progress)
}

/// [`solve_full`] with the eigen-solver's options given.
pub fn solve_full_with(
    model: &ErhuModel,
    coupling: Coupling,
    max_freq_hz: f64,
    opts: &EigenOptions,
    progress: Progress<'_>,
) -> Result<(System, Modes), AnalysisError> {
    let system = assemble(&model.mesh, coupling)?;
    let modes = modes_below(&system, max_freq_hz, opts, progress)?;
    Ok((system, modes))
}

/// Rows of the mode table.
pub fn tabulate(modes: &Modes, damping: &Damping) -> Vec<ModeReport> {
    (0..modes.len())
        .map(|i| {
            let fractions: BTreeMap<String, f64> = Part::ALL
                .iter()
                .map(|p| (p.name().to_string(), modes.kinetic[i][p.index()]))
                .collect();
            ModeReport {
                index: i,
                freq_hz: modes.frequency_hz(i),
                damping_ratio: damping
                    .ratio(modes.eigenvalues[i].max(0.0).sqrt(), &modes.strain[i]),
                dominant: Part::ALL[modes.dominant_part(i)].name().to_string(),
                fractions,
                radiation_loss_factor: None,
            }
        })
        .collect()
}

/// The full coupled system's modes as table rows.
pub fn full_modes(
    model: &ErhuModel,
    coupling: Coupling,
    damping: DampingPreset,
    max_freq_hz: f64,
    progress: Progress<'_>,
) -> Result<Vec<ModeReport>, AnalysisError> {
    let (_, modes) = solve_full(model, coupling, max_freq_hz, progress)?;
    Ok(tabulate(&modes, &damping.damping_of(&model.materials)))
}

/// Rows of the mode table for the modes in air up to `max_freq_hz`: the modes below the
/// sweep's band as in vacuo, then those the air moved, with the air's share and the
/// radiation's loss factor.
pub fn tabulate_in_air(
    system: &System,
    modes: &Modes,
    damping: &Damping,
    in_air: &AirModes,
    max_freq_hz: f64,
) -> Vec<ModeReport> {
    let mut rows: Vec<ModeReport> = tabulate(modes, damping)
        .into_iter()
        .take(in_air.below)
        .collect();
    for m in &in_air.modes {
        let freq_hz = m.omega / std::f64::consts::TAU;
        if freq_hz > max_freq_hz {
            break;
        }
        let shape = Mat::from_fn(modes.shapes.nrows(), 1, |r, _| {
            (0..modes.len())
                .map(|k| modes.shapes[(r, k)] * m.coordinates[k])
                .sum::<f64>()
        });
        let parts = &kinetic_shares(system, shape.as_ref())[0];
        let mut fractions: BTreeMap<String, f64> = Part::ALL
            .iter()
            .map(|p| (p.name().to_string(), parts[p.index()] * (1.0 - m.air_share)))
            .collect();
        fractions.insert("air".into(), m.air_share);
        let dominant = fractions
            .iter()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, _)| k.clone())
            .unwrap_or_default();
        rows.push(ModeReport {
            index: 0,
            freq_hz,
            damping_ratio: m.zeta_structure + m.zeta_radiation,
            dominant,
            fractions,
            radiation_loss_factor: Some(2.0 * m.zeta_radiation),
        });
    }
    for (i, r) in rows.iter_mut().enumerate() {
        r.index = i;
    }
    rows
}
