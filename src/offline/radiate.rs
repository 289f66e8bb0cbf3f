//! The radiated sound in the frequency domain, by the paper's method (section 2.2): the
//! body's modes (the instrument without the strings' playing lengths, whose ends rest on the
//! bridge and the nut) driven by a force at the bridge, and the air around the skin and the
//! soundbox walls by the thin-obstacle BEM. Two solutions side by side:
//!
//! - **coupled**: the air's load `Z(ω)` on the modes (added mass and radiation damping) enters
//!   the modal equations, `[Ω² − ω² + 2jζΩω + jωZ(ω)] q = φ_bᵀ f`: the structure-acoustics
//!   interaction the paper leaves for future work;
//! - **in vacuo**: without `Z`, the structure drives the air one way, as the paper does.
//!
//! The pressure at each microphone and the skin-normal velocity at the paper's receiving
//! point, per newton of force along the skin normal (+z) at the inner string's bridge point.

use crate::acoustics::{Air, BandOperator, RadiationError};
pub use crate::modal::air::air_surface;
use crate::modal::air::{AirError, AirGrid, BodyInAir, SweepCache, log_spaced};
use crate::modal::asset::{AssetError, ValidAsset};
use crate::modal::preset::DampingPreset;
use crate::model::ErhuModel;
use faer::c64;
use nalgebra::Vector3;

/// What to compute.
#[derive(Clone, Debug)]
pub struct RadiateOptions {
    /// Frequencies (Hz), ascending.
    pub frequencies: Vec<f64>,
    /// Microphone positions (m), in the instrument's axes (z out of the skin).
    pub microphones: Vec<[f64; 3]>,
    /// Body modes kept, up to this frequency (Hz); twice the highest frequency asked for
    /// keeps the truncation's error small (the modes above act as a residual stiffness).
    pub max_mode_hz: f64,
    pub damping: DampingPreset,
    pub air: Air,
    /// The mesh the air is solved on.
    pub grid: AirGrid,
}

/// One frequency's transfers, per newton at the bridge.
#[derive(Clone, Debug)]
pub struct TransferRow {
    pub frequency: f64,
    /// Pressure at each microphone (Pa/N), with the air loading the body.
    pub coupled: Vec<c64>,
    /// The same without the air's load (the paper's one-way method).
    pub in_vacuo: Vec<c64>,
    /// Skin-normal velocity at the receiving point (m/s/N), coupled and in vacuo.
    pub receiver_coupled: c64,
    pub receiver_in_vacuo: c64,
    /// The pressure at each microphone as the real-time model has it (the asset's body in
    /// air heard through its compact sources, [`realtime_transfer`]); empty until asked.
    pub realtime: Vec<c64>,
}

/// Why a radiation run failed.
#[derive(Debug, thiserror::Error)]
pub enum RadiateError {
    #[error("microphone {index} at {position:?} m: {why}")]
    Microphone {
        index: usize,
        position: [f64; 3],
        why: String,
    },
    #[error("{0}")]
    Frequencies(String),
    #[error(transparent)]
    Air(#[from] AirError),
    #[error(transparent)]
    Radiation(#[from] RadiationError),
}

/// The log-spaced frequencies `lo..=hi` (Hz), `count` of them.
pub fn log_frequencies(lo: f64, hi: f64, count: usize) -> Result<Vec<f64>, RadiateError> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(RadiateError::Frequencies(format!(
            "the frequency range {lo}:{hi} Hz must be positive and ascending"
        )));
    }
    if count < 2 {
        return Err(RadiateError::Frequencies(format!(
            "{count} frequencies: at least two are needed to span {lo}:{hi} Hz"
        )));
    }
    Ok(log_spaced(lo, hi, count))
}

/// A microphone must be in the air: outside the soundbox (its inside is air, but a
/// microphone there is not a listener's) and clear of every surface.
pub fn check_microphones(model: &ErhuModel, mics: &[[f64; 3]]) -> Result<(), RadiateError> {
    for (index, &position) in mics.iter().enumerate() {
        let why = if !position.iter().all(|c| c.is_finite()) {
            Some("not a finite position".to_string())
        } else if model.dimensions.in_soundbox(position, 5e-3) {
            Some("inside the soundbox or within 5 mm of its skin or walls".to_string())
        } else {
            None
        };
        if let Some(why) = why {
            return Err(RadiateError::Microphone {
                index,
                position,
                why,
            });
        }
    }
    Ok(())
}

/// Runs the sweep; `progress(done, total)` after each frequency.
pub fn radiate(
    model: &ErhuModel,
    opts: &RadiateOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<TransferRow>, RadiateError> {
    check_microphones(model, &opts.microphones)?;
    if opts.frequencies.is_empty()
        || !opts.frequencies.iter().all(|f| f.is_finite() && *f > 0.0)
        || opts.frequencies.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(RadiateError::Frequencies(
            "frequencies must be positive and ascending".into(),
        ));
    }
    let body = BodyInAir::new(model, opts.max_mode_hz, opts.damping, opts.air, opts.grid)?;
    let mics: Vec<Vector3<f64>> = opts.microphones.iter().map(|&p| Vector3::from(p)).collect();
    let n = body.len();
    let count = opts.frequencies.len();
    // More frequencies than the band's operator takes assemblies: interpolate them all.
    let top = opts.frequencies[count - 1];
    let mut cache = SweepCache::default();
    let band = [0.0, opts.air.wavenumber(top)];
    let assemblies = BandOperator::points_for(&body.space, band);
    let interpolate = count > assemblies;
    // The operator's steps, then the frequencies.
    let mut done_before = 0;
    if interpolate {
        cache.prepare(&body.space, opts.air, top, &|| false, &mut |d, t| {
            done_before = t;
            progress(d, t + count)
        })?;
    }
    let mut rows = Vec::with_capacity(count);
    for (done, &f) in opts.frequencies.iter().enumerate() {
        let load = if interpolate {
            body.load_from(&cache, f, &mics)?
        } else {
            body.load(f, &mics)?
        };
        let coupled = body.velocities(f, Some(&load));
        let vacuo = body.velocities(f, None);
        let at_mics = |u: &[c64]| -> Vec<c64> {
            (0..mics.len())
                .map(|r| (0..n).map(|m| load.pressure[(r, m)] * u[m]).sum())
                .collect()
        };
        rows.push(TransferRow {
            frequency: f,
            coupled: at_mics(&coupled),
            in_vacuo: at_mics(&vacuo),
            receiver_coupled: body.at_receiver(&coupled),
            receiver_in_vacuo: body.at_receiver(&vacuo),
            realtime: Vec::new(),
        });
        progress(done_before + done + 1, done_before + count);
    }
    Ok(rows)
}

/// The pressure at `mics` per newton along +z at the inner string's bridge, at `frequency`
/// (Hz), as the real-time model has it: the asset's modes of the body in air (default
/// damping), each heard through the compact sources (`modal::compact`). The law the engine
/// runs per sample, in the frequency domain.
pub fn realtime_transfer(
    asset: &ValidAsset,
    frequency: f64,
    mics: &[[f64; 3]],
) -> Result<Vec<c64>, AssetError> {
    let air = asset.air()?;
    let medium = Air {
        density: air.density,
        sound_speed: air.sound_speed,
    };
    let body = &air.body;
    let bridge = asset
        .point("inner_bridge")
        .ok_or_else(|| AssetError::Inconsistent("no inner bridge point".into()))?;
    let w = std::f64::consts::TAU * frequency;
    let force: Vec<f64> = (0..body.omega.len())
        .map(|k| body.points[bridge].shapes[k][2])
        .collect();
    let velocity = air.velocities(w, &force);
    Ok(mics
        .iter()
        .map(|&mic| {
            velocity
                .iter()
                .enumerate()
                .map(|(k, v)| air.sources.transfer(k, w, mic, medium) * v)
                .sum()
        })
        .collect())
}
