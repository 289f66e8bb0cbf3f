//! Mode tables of the erhu, as `erhu modes` prints them.

use super::analysis::{Modes, modes_below};
use super::lanczos::{EigenError, EigenOptions, Progress};
use super::preset::DampingPreset;
use crate::fem::{AssemblyError, Coupling, Damping, System, assemble};
use crate::model::{ErhuModel, Part};
use std::collections::BTreeMap;

/// One row of the mode table.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ModeReport {
    pub index: usize,
    pub freq_hz: f64,
    pub damping_ratio: f64,
    /// Part holding most of the kinetic energy.
    pub dominant: String,
    /// Kinetic-energy share of every part.
    pub fractions: BTreeMap<String, f64>,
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
    Ok(tabulate(&modes, &damping.damping()))
}
