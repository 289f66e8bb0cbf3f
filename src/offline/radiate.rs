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

use crate::acoustics::{Air, Grid, GridError, LinearSpace, ModalLoad, Radiation, RadiationError};
use crate::fem::{AssemblyError, Coupling, assemble};
use crate::modal::analysis::modes_below;
use crate::modal::lanczos::{EigenError, EigenOptions};
use crate::modal::preset::DampingPreset;
use crate::modal::reduce::body_mesh;
use crate::model::{ErhuModel, Part, StringId};
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};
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
    #[error("the skin and soundbox are not a usable surface: {0}")]
    Grid(#[from] GridError),
    #[error(transparent)]
    Radiation(#[from] RadiationError),
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    #[error(transparent)]
    Eigen(#[from] EigenError),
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
    let ratio = (hi / lo).ln() / (count - 1) as f64;
    Ok((0..count).map(|i| lo * (ratio * i as f64).exp()).collect())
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

/// The skin and the soundbox walls as one oriented surface, the skin's normal toward the
/// listener (+z), on the mesh's own node numbering.
pub fn air_surface(model: &ErhuModel) -> Result<Grid, GridError> {
    Grid::from_shells(&model.mesh, &[Part::Skin.index(), Part::Soundbox.index()])
}

/// The body's modes as the air sees them: built once, then asked at each frequency.
pub struct BodyInAir {
    /// Undamped angular frequency of each body mode (rad/s).
    pub omega: Vec<f64>,
    /// Damping ratio of each mode (structural, without the air).
    pub zeta: Vec<f64>,
    /// Share of each part (in [`Part::ALL`] order) in each mode's kinetic energy.
    pub kinetic: Vec<Vec<f64>>,
    /// Each mode's velocity at every grid node per unit modal velocity.
    pub shapes: Vec<Vec<Vector3<f64>>>,
    /// Each mode's skin-normal (z) shape at the inner string's bridge point.
    pub drive: Vec<f64>,
    /// Each mode's z shape at the receiving point.
    pub receiver: Vec<f64>,
    pub space: LinearSpace,
    pub air: Air,
}

impl BodyInAir {
    /// The body's modes up to `max_mode_hz` and the skin-and-walls surface.
    pub fn new(
        model: &ErhuModel,
        max_mode_hz: f64,
        damping: DampingPreset,
        air: Air,
    ) -> Result<Self, RadiateError> {
        let body = body_mesh(model);
        let system = assemble(&body, Coupling::Eliminated)?;
        let eig = EigenOptions {
            par: faer::Par::rayon(0),
            ..Default::default()
        };
        let modes = modes_below(&system, max_mode_hz, &eig, &mut |_, _| {})?;
        let damping = damping.damping();
        let omega: Vec<f64> = modes
            .eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt())
            .collect();
        let zeta: Vec<f64> = (0..modes.len())
            .map(|i| damping.ratio(omega[i], &modes.strain[i]))
            .collect();
        let translation = |node: usize, m: usize, axis: usize| {
            system.dofs.node_equations(node)[axis].map_or(0.0, |e| modes.shapes[(e, m)])
        };
        let grid = air_surface(model)?;
        let used = grid.used_nodes();
        let shapes = (0..modes.len())
            .map(|m| {
                (0..grid.node_count())
                    .map(|n| {
                        if used[n] {
                            Vector3::from_fn(|axis, _| translation(n, m, axis))
                        } else {
                            Vector3::zeros()
                        }
                    })
                    .collect()
            })
            .collect();
        let bridge = model.string(StringId::Inner).bridge;
        Ok(Self {
            drive: (0..modes.len())
                .map(|m| translation(bridge, m, 2))
                .collect(),
            receiver: (0..modes.len())
                .map(|m| translation(model.receiving_point, m, 2))
                .collect(),
            omega,
            zeta,
            kinetic: modes.kinetic,
            shapes,
            space: LinearSpace::new(grid),
            air,
        })
    }

    pub fn len(&self) -> usize {
        self.omega.len()
    }

    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// The air's load on the modes and their pressure at `mics`, at `frequency`.
    pub fn load(&self, frequency: f64, mics: &[Vector3<f64>]) -> Result<ModalLoad, RadiateError> {
        let bem = Radiation::new(&self.space, self.air, frequency)?;
        Ok(ModalLoad::new(&bem, &self.shapes, mics, self.air.density)?)
    }

    /// `Ω² − ω² + 2jζΩω` of mode `m`.
    fn dynamic(&self, m: usize, w: f64) -> c64 {
        let o = self.omega[m];
        c64::new(o * o - w * w, 2.0 * self.zeta[m] * o * w)
    }

    /// Modal velocities for a unit force at the bridge: with the air's load when `load` is
    /// given, in vacuo otherwise.
    pub fn velocities(&self, frequency: f64, load: Option<&ModalLoad>) -> Vec<c64> {
        let n = self.len();
        let w = std::f64::consts::TAU * frequency;
        let jw = c64::new(0.0, w);
        match load {
            None => (0..n)
                .map(|m| jw * c64::new(self.drive[m], 0.0) / self.dynamic(m, w))
                .collect(),
            Some(load) => {
                let force = Mat::<c64>::from_fn(n, 1, |m, _| c64::new(self.drive[m], 0.0));
                let matrix = Mat::<c64>::from_fn(n, n, |a, b| {
                    let z = jw * load.impedance[(a, b)];
                    if a == b { self.dynamic(a, w) + z } else { z }
                });
                let q = matrix.partial_piv_lu().solve(&force);
                (0..n).map(|m| jw * q[(m, 0)]).collect()
            }
        }
    }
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
    let body = BodyInAir::new(model, opts.max_mode_hz, opts.damping, opts.air)?;
    let mics: Vec<Vector3<f64>> = opts.microphones.iter().map(|&p| Vector3::from(p)).collect();
    let n = body.len();
    let mut rows = Vec::with_capacity(opts.frequencies.len());
    for (done, &f) in opts.frequencies.iter().enumerate() {
        let load = body.load(f, &mics)?;
        let coupled = body.velocities(f, Some(&load));
        let vacuo = body.velocities(f, None);
        let at_mics = |u: &[c64]| -> Vec<c64> {
            (0..mics.len())
                .map(|r| (0..n).map(|m| load.pressure[(r, m)] * u[m]).sum())
                .collect()
        };
        let at_receiver = |u: &[c64]| -> c64 { (0..n).map(|m| u[m] * body.receiver[m]).sum() };
        rows.push(TransferRow {
            frequency: f,
            coupled: at_mics(&coupled),
            in_vacuo: at_mics(&vacuo),
            receiver_coupled: at_receiver(&coupled),
            receiver_in_vacuo: at_receiver(&vacuo),
        });
        progress(done + 1, opts.frequencies.len());
    }
    Ok(rows)
}
