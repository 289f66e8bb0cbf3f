//! The body's modes in air. The air's load on the modes at each frequency comes from the BEM
//! (`acoustics::ModalLoad`); here it becomes what the real-time engine can run: real modes of
//! the body in air, each at a frequency where the air-loaded system
//! `D(ω) = Ω² − ω² (I + M_a(ω))`, `M_a = Im Z / ω`, is singular (its added mass taken at the
//! mode's own frequency), with the radiation resistance `Re Z` as extra damping.
//!
//! Seen from the skin, the tube's air is a mass below its first resonance, then by turns a
//! stiffness and a mass between successive resonances (the poles of `Z`); so the sweep finds
//! the body's modes moved by the air, and a new mode where the tube's air pairs strongly with
//! the skin. Where a tube resonance couples weakly to every mode (the whole instrument, whose
//! strings hold the bridge), no root appears for it: the air's resonances themselves are in
//! `acoustics::resonance`.

use super::analysis::{Modes, modes_below};
use super::dense::symmetric_eigen;
use super::lanczos::{EigenError, EigenOptions};
use super::preset::DampingPreset;
use super::reduce::body_mesh;
use crate::acoustics::{
    Air, BandError, BandOperator, DecayingRadiation, Grid, GridError, LinearSpace, ModalLoad,
    NodeMap, OffSurface, Radiation, RadiationError, velocity_loads,
};
use crate::fem::{AssemblyError, Coupling, Damping, System, assemble};
use crate::model::{ErhuModel, Part, StringId};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side, c64};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::hash::{DefaultHasher, Hash, Hasher};

/// Why the body in air could not be built or solved.
#[derive(Debug, thiserror::Error)]
pub enum AirError {
    #[error("the skin and soundbox are not a usable surface: {0}")]
    Grid(#[from] GridError),
    #[error(transparent)]
    Radiation(#[from] RadiationError),
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    #[error(transparent)]
    Eigen(#[from] EigenError),
    #[error("the air's mesh does not lie on the structure: {0}")]
    OffSurface(#[from] OffSurface),
    #[error("bad air sweep: {0}")]
    Sweep(String),
    #[error("the modes' radiated fields: {0}")]
    Field(String),
    #[error("the air-loaded eigenproblem at {0:.1} Hz did not decompose")]
    Decomposition(f64),
    #[error("cancelled")]
    Cancelled,
}

/// Which mesh the air is solved on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AirGrid {
    /// The structure's own skin and wall shells (each quad split in two).
    Structural,
    /// A mesh of the same surfaces with elements of about `size` (m), the structure's motion
    /// interpolated onto it: the BEM's cost goes as the square of its triangles.
    Own { size: f64 },
}

/// The skin and the soundbox walls as one oriented surface, the skin's normal toward the
/// listener (+z), on the mesh's own node numbering.
pub fn air_surface(model: &ErhuModel) -> Result<Grid, GridError> {
    Grid::from_shells(&model.mesh, &[Part::Skin.index(), Part::Soundbox.index()])
}

/// The surface the air is solved on: the structure's shells, or a mesh of its own.
pub fn air_grid(model: &ErhuModel, surface: AirGrid) -> Result<Grid, AirError> {
    Ok(match surface {
        AirGrid::Structural => air_surface(model)?,
        AirGrid::Own { size } => crate::model::air_surface::air_surface(&model.dimensions, size)?,
    })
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
    /// The modes that move the surface (their `∫ v_n²` above [`SILENT_SURFACE`] of the
    /// loudest's), ascending: the sweep solves the BEM for these alone.
    pub sounding: Vec<usize>,
    pub space: LinearSpace,
    pub air: Air,
}

/// A mode whose `∫ v_n²` is below this fraction of the loudest one's does not move the
/// surface: its load and its field are taken as zero (its radiation would be 90 dB below
/// the loudest mode's, its coupling to another mode through the air under 3e-5 of that
/// mode's own load).
pub const SILENT_SURFACE: f64 = 1e-9;

/// `∫ v_n² dS` over one face of `grid` for the nodal velocities `velocity(node)`, exactly for
/// linear interpolation (`∫ λ_i λ_j = A (1 + δ_ij)/12`).
pub fn normal_velocity_square(grid: &Grid, velocity: &dyn Fn(usize) -> Vector3<f64>) -> f64 {
    grid.triangles()
        .iter()
        .map(|t| {
            let vn = t.nodes.map(|n| velocity(n).dot(&t.normal));
            let sum = vn[0] + vn[1] + vn[2];
            t.area / 12.0 * (vn.iter().map(|v| v * v).sum::<f64>() + sum * sum)
        })
        .sum()
}

impl BodyInAir {
    /// The body's modes up to `max_mode_hz` and the skin-and-walls surface the air sees.
    pub fn new(
        model: &ErhuModel,
        max_mode_hz: f64,
        damping: DampingPreset,
        air: Air,
        surface: AirGrid,
    ) -> Result<Self, AirError> {
        let body = body_mesh(model);
        let system = assemble(&body, Coupling::Eliminated)?;
        let eig = EigenOptions {
            par: faer::Par::rayon(0),
            ..Default::default()
        };
        let modes = modes_below(&system, max_mode_hz, &eig, &mut |_, _| {})?;
        Self::from_modes(
            model,
            &system,
            &modes,
            &damping.damping_of(&model.materials),
            air,
            surface,
        )
    }

    /// Given modes of any system of the model's mesh (the body, or the whole instrument with
    /// its strings): their damping, their motion on the air's surface, at the inner string's
    /// bridge point and at the receiving point.
    pub fn from_modes(
        model: &ErhuModel,
        system: &System,
        modes: &Modes,
        damping: &Damping,
        air: Air,
        surface: AirGrid,
    ) -> Result<Self, AirError> {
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
        let structural = air_surface(model)?;
        let grid = air_grid(model, surface)?;
        let used = structural.used_nodes();
        let on_structure = |m: usize| -> Vec<Vector3<f64>> {
            (0..structural.node_count())
                .map(|n| {
                    if used[n] {
                        Vector3::from_fn(|axis, _| translation(n, m, axis))
                    } else {
                        Vector3::zeros()
                    }
                })
                .collect()
        };
        let shapes: Vec<Vec<Vector3<f64>>> = match surface {
            AirGrid::Structural => (0..modes.len()).map(on_structure).collect(),
            AirGrid::Own { .. } => {
                // Both meshes lie on the same flat faces: a node off them is a bug of shape.
                let map = NodeMap::new(&structural, &grid, 1e-6)?;
                (0..modes.len())
                    .map(|m| map.apply(&on_structure(m)))
                    .collect()
            }
        };
        let square: Vec<f64> = shapes
            .iter()
            .map(|v| normal_velocity_square(&grid, &|n| v[n]))
            .collect();
        let loudest = square.iter().copied().fold(0.0, f64::max);
        let sounding = (0..square.len())
            .filter(|&m| square[m] > SILENT_SURFACE * loudest)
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
            kinetic: modes.kinetic.clone(),
            shapes,
            sounding,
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
    pub fn load(&self, frequency: f64, mics: &[Vector3<f64>]) -> Result<ModalLoad, AirError> {
        let bem = Radiation::new(&self.space, self.air, frequency)?;
        Ok(ModalLoad::new(&bem, &self.shapes, mics, self.air.density)?)
    }

    /// [`BodyInAir::load`] with the BEM's matrix interpolated from the operator `cache`
    /// holds (prepared for this surface up to `frequency` or beyond).
    pub fn load_from(
        &self,
        cache: &SweepCache,
        frequency: f64,
        mics: &[Vector3<f64>],
    ) -> Result<ModalLoad, AirError> {
        let bem = cache.once(&self.space, self.air, frequency)?;
        Ok(ModalLoad::new(&bem, &self.shapes, mics, self.air.density)?)
    }

    /// [`BodyInAir::load`] without microphones, for the sounding modes alone (their loads
    /// `b`, in [`BodyInAir::sounding`]'s order; the rest of the load is zero), the BEM's
    /// factorisation taken from `cache` when it holds this surface's at `frequency`, and
    /// returned when it was made here (for the cache to keep).
    fn load_cached(
        &self,
        frequency: f64,
        b: &Mat<c64>,
        cache: &SweepCache,
    ) -> Result<(ModalLoad, Option<Factor>), AirError> {
        let (bem, kept) = cache.factorised(&self.space, self.air, frequency)?;
        let (part, _) = ModalLoad::of_loads(&bem, b, &[], self.air.density)?;
        let n = self.len();
        let mut impedance = Mat::<c64>::zeros(n, n);
        for (j, &b) in self.sounding.iter().enumerate() {
            for (i, &a) in self.sounding.iter().enumerate() {
                impedance[(a, b)] = part.impedance[(i, j)];
            }
        }
        let load = ModalLoad {
            frequency: part.frequency,
            impedance,
            pressure: Mat::zeros(0, n),
        };
        Ok((load, if kept { None } else { bem.factor() }))
    }

    /// The skin-normal velocity at the receiving point for modal velocities `u`.
    pub fn at_receiver(&self, u: &[c64]) -> c64 {
        u.iter().zip(&self.receiver).map(|(u, r)| u * r).sum()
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

/// A factorised BEM matrix, shared.
use crate::acoustics::Factor;

/// The BEM of one surface over one band, kept from one design to the next: `W(k)` depends on
/// the surface's shape, the air and the frequency, not on the structure's modes, so a design
/// that changes the skin's tension, a string or the suppressor (anything but the box's
/// shape) sweeps the air with no assembly. It holds the band's operator (`W` at every
/// frequency from a few assemblies, `acoustics::BandOperator`) and the factorisations of the
/// sweep's frequencies (about 1.6 MB each on the coarse mesh).
#[derive(Default)]
pub struct SweepCache {
    key: Option<u64>,
    operator: Option<BandOperator>,
    factors: Vec<(f64, Factor)>,
    /// Factorisations served from the cache so far.
    hits: usize,
}

impl SweepCache {
    /// The surface, the air and the band's top, hashed exactly: every triangle's nodes by
    /// number (the unknowns' order) and the position of every node a triangle uses (the
    /// rest of the mesh, the strings', does not enter `W`).
    fn key(space: &LinearSpace, air: Air, top_hz: f64) -> u64 {
        let mut h = DefaultHasher::new();
        let grid = space.grid();
        let used = grid.used_nodes();
        for n in (0..grid.node_count()).filter(|&n| used[n]) {
            let p = grid.position(n);
            n.hash(&mut h);
            [p.x, p.y, p.z].map(f64::to_bits).hash(&mut h);
        }
        for t in grid.triangles() {
            t.nodes.hash(&mut h);
        }
        [air.density, air.sound_speed, top_hz]
            .map(f64::to_bits)
            .hash(&mut h);
        h.finish()
    }

    /// Makes the operator of `space` in `air` from zero to `top_hz` unless it is held (the
    /// factorisations of another surface or band are dropped with it); `progress(done,
    /// total)` over the steps of its assembly. Whether it assembled.
    pub fn prepare(
        &mut self,
        space: &LinearSpace,
        air: Air,
        top_hz: f64,
        cancelled: &dyn Fn() -> bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<bool, AirError> {
        let key = Self::key(space, air, top_hz);
        if self.key == Some(key) && self.operator.is_some() {
            return Ok(false);
        }
        self.key = None;
        self.operator = None;
        self.factors.clear();
        let band = [0.0, air.wavenumber(top_hz)];
        let operator =
            BandOperator::new(space, band, cancelled, progress).map_err(|e| match e {
                BandError::Cancelled => AirError::Cancelled,
                e => AirError::Radiation(e.into()),
            })?;
        self.operator = Some(operator);
        self.key = Some(key);
        Ok(true)
    }

    /// The operator [`SweepCache::prepare`] made, if any.
    pub fn band_operator(&self) -> Option<&BandOperator> {
        self.operator.as_ref()
    }

    /// The operator [`SweepCache::prepare`] made, for a band holding `frequency`.
    fn operator(&self, air: Air, frequency: f64) -> Result<&BandOperator, AirError> {
        let k = air.wavenumber(frequency);
        match &self.operator {
            Some(op) if op.holds(k) => Ok(op),
            _ => Err(AirError::Sweep(format!(
                "no BEM operator holds {frequency:.1} Hz (prepare the band first)"
            ))),
        }
    }

    /// The BEM at `frequency` from its kept factorisation (a sweep's frequency, asked again
    /// by the next design on this surface), or interpolated and factorised; whether it was
    /// kept.
    fn factorised<'s>(
        &self,
        space: &'s LinearSpace,
        air: Air,
        frequency: f64,
    ) -> Result<(Radiation<'s>, bool), AirError> {
        if let Some((_, lu)) = self.factors.iter().find(|(f, _)| *f == frequency) {
            let bem = Radiation::with_factor(space, air, frequency, lu.clone())?;
            return Ok((bem, true));
        }
        Ok((self.once(space, air, frequency)?, false))
    }

    /// The BEM at `frequency`, factorised for this once (a mode's own frequency, which the
    /// next design moves).
    pub fn once<'s>(
        &self,
        space: &'s LinearSpace,
        air: Air,
        frequency: f64,
    ) -> Result<Radiation<'s>, AirError> {
        Ok(Radiation::interpolated(
            space,
            air,
            frequency,
            self.operator(air, frequency)?,
        )?)
    }

    /// The BEM at `frequency` (a mode's own), solved iteratively with the held
    /// factorisation nearest in frequency as its preconditioner, or factorised for this once
    /// when none is held.
    pub fn nearby<'s>(
        &self,
        space: &'s LinearSpace,
        air: Air,
        frequency: f64,
    ) -> Result<Radiation<'s>, AirError> {
        match self.nearest_factor(frequency) {
            Some(lu) => Ok(Radiation::nearby(
                space,
                air,
                frequency,
                self.operator(air, frequency)?,
                lu,
            )?),
            None => self.once(space, air, frequency),
        }
    }

    /// The kept factorisation nearest `frequency` in log frequency, if any.
    fn nearest_factor(&self, frequency: f64) -> Option<Factor> {
        let distance = |f: f64| (f / frequency).ln().abs();
        self.factors
            .iter()
            .min_by(|a, b| distance(a.0).total_cmp(&distance(b.0)))
            .map(|(_, lu)| lu.clone())
    }

    /// The BEM at the complex wavenumber `k` of a decaying mode, `W(k)` interpolated from the
    /// prepared band's operator and solved iteratively, preconditioned by the kept
    /// factorisation nearest `Re k` (factorised itself if none is kept).
    pub fn decaying<'s>(
        &self,
        space: &'s LinearSpace,
        air: Air,
        k: c64,
    ) -> Result<DecayingRadiation<'s>, AirError> {
        let frequency = k.re * air.sound_speed / std::f64::consts::TAU;
        let operator = self.operator(air, frequency)?;
        let nearest = self.nearest_factor(frequency);
        Ok(DecayingRadiation::new(space, air, k, operator, nearest)?)
    }

    /// Factorisations served from the cache so far (each an interpolation and a
    /// factorisation saved).
    pub fn hits(&self) -> usize {
        self.hits
    }

    /// Frequencies whose factorisations are held.
    pub fn len(&self) -> usize {
        self.factors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.factors.is_empty()
    }

    /// Assemblies the held operator was made from (none before [`SweepCache::prepare`]).
    pub fn assemblies(&self) -> usize {
        self.operator.as_ref().map_or(0, BandOperator::points)
    }
}

/// `count` (≥ 2) frequencies from `lo` to `hi`, evenly spaced in their logarithm.
pub fn log_spaced(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let ratio = (hi / lo).ln() / (count - 1) as f64;
    (0..count).map(|i| lo * (ratio * i as f64).exp()).collect()
}

/// The air's load sampled over a band, and interpolated between the samples.
pub struct AirSweep {
    /// Sample frequencies (Hz), ascending.
    pub frequencies: Vec<f64>,
    /// `Z` at each (N·s/m per unit modal velocity), symmetrised.
    pub impedance: Vec<Mat<c64>>,
    /// Its imaginary part over the sounding modes alone, apart: the root search reads
    /// nothing else (the silent modes' rows and columns are zero).
    reactance: Vec<Mat<f64>>,
    /// The body's sounding modes (`BodyInAir::sounding`) and their frequencies (rad/s).
    sounding: Vec<usize>,
    sounding_omega: Vec<f64>,
}

impl AirSweep {
    /// `Z` at `count` log-spaced frequencies over `lo..=hi` Hz; `progress(done, total)`.
    pub fn new(
        body: &BodyInAir,
        lo: f64,
        hi: f64,
        count: usize,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self, AirError> {
        Self::new_unless(
            body,
            lo,
            hi,
            count,
            progress,
            &|| false,
            &mut SweepCache::default(),
        )
    }

    /// [`AirSweep::new`], given up ([`AirError::Cancelled`]) before any sample once
    /// `cancelled()` says so, the BEM's factorisations taken from and kept in `cache`.
    pub fn new_unless(
        body: &BodyInAir,
        lo: f64,
        hi: f64,
        count: usize,
        progress: &mut dyn FnMut(usize, usize),
        cancelled: &dyn Fn() -> bool,
        cache: &mut SweepCache,
    ) -> Result<Self, AirError> {
        if !(lo > 0.0 && hi > lo && hi.is_finite()) || count < 4 {
            return Err(AirError::Sweep(format!(
                "{count} samples over {lo}:{hi} Hz (need a positive ascending band and 4 or more)"
            )));
        }
        // The operator's steps (unless held) and the samples, in one count.
        let mut done = 0;
        cache.prepare(&body.space, body.air, hi, cancelled, &mut |d, t| {
            done = t;
            progress(d, t + count)
        })?;
        let frequencies = log_spaced(lo, hi, count);
        let mut impedance = Vec::with_capacity(count);
        // A few frequencies at a time on every core, the new factorisations kept after each
        // batch, the progress told and the cancellation asked between them.
        let batch = 2 * rayon::current_num_threads().max(1);
        // The sounding modes' loads, the same at every frequency.
        let all = velocity_loads(&body.space, &body.shapes)?;
        let b = Mat::from_fn(all.nrows(), body.sounding.len(), |r, c| {
            all[(r, body.sounding[c])]
        });
        for chunk in frequencies.chunks(batch) {
            if cancelled() {
                return Err(AirError::Cancelled);
            }
            let shared: &SweepCache = cache;
            let loads = chunk
                .par_iter()
                .map(|&f| body.load_cached(f, &b, shared))
                .collect::<Result<Vec<_>, _>>()?;
            for (&f, (load, made)) in chunk.iter().zip(loads) {
                match made {
                    Some(lu) => cache.factors.push((f, lu)),
                    None => cache.hits += 1,
                }
                let z = load.impedance;
                let n = z.nrows();
                impedance.push(Mat::from_fn(n, n, |a, b| (z[(a, b)] + z[(b, a)]) * 0.5));
                progress(done + impedance.len(), done + count);
            }
        }
        let s = &body.sounding;
        let reactance = impedance
            .iter()
            .map(|z| Mat::from_fn(s.len(), s.len(), |r, c| z[(s[r], s[c])].im))
            .collect();
        Ok(Self {
            frequencies,
            impedance,
            reactance,
            sounding: s.clone(),
            sounding_omega: s.iter().map(|&m| body.omega[m]).collect(),
        })
    }

    /// `Z(f)` by cubic Hermite interpolation in log frequency (slopes by finite differences),
    /// clamped to the band's ends.
    pub fn at(&self, f: f64) -> Mat<c64> {
        Self::interpolated(&self.frequencies, &self.impedance, f)
    }

    /// `Im Z(f)` over the sounding modes, interpolated as [`AirSweep::at`] does: all the
    /// added mass needs.
    pub fn reactance_at(&self, f: f64) -> Mat<f64> {
        Self::interpolated(&self.frequencies, &self.reactance, f)
    }

    /// `samples` at `f`, element by element, in one pass over the four samples about `f`.
    fn interpolated<T>(fs: &[f64], samples: &[Mat<T>], f: f64) -> Mat<T>
    where
        T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
        T: std::ops::Sub<Output = T>,
    {
        let last = fs.len() - 1;
        if f <= fs[0] {
            return samples[0].clone();
        }
        if f >= fs[last] {
            return samples[last].clone();
        }
        let k = fs.partition_point(|&x| x <= f) - 1;
        let x = |i: usize| fs[i].ln();
        let h = x(k + 1) - x(k);
        let t = (f.ln() - x(k)) / h;
        // The slope at sample i by the central (one-sided at the ends) difference.
        let ends = |i: usize| (i.saturating_sub(1), (i + 1).min(last));
        let ((a0, b0), (a1, b1)) = (ends(k), ends(k + 1));
        let (s0, s1) = (1.0 / (x(b0) - x(a0)), 1.0 / (x(b1) - x(a1)));
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            (t3 - 2.0 * t2 + t) * h,
            -2.0 * t3 + 3.0 * t2,
            (t3 - t2) * h,
        );
        // The Hermite interpolant is a weighted sum of at most four samples.
        let mut terms: Vec<(usize, f64)> = Vec::with_capacity(6);
        for (i, w) in [
            (k, h00),
            (k + 1, h01),
            (b0, h10 * s0),
            (a0, -h10 * s0),
            (b1, h11 * s1),
            (a1, -h11 * s1),
        ] {
            match terms.iter_mut().find(|(j, _)| *j == i) {
                Some(term) => term.1 += w,
                None => terms.push((i, w)),
            }
        }
        let mut out = samples[k].clone();
        for c in 0..out.ncols() {
            let sources: Vec<(&[T], f64)> = terms
                .iter()
                .map(|&(i, w)| (column(&samples[i], c), w))
                .collect();
            let to = out
                .col_mut(c)
                .try_as_col_major_mut()
                .expect("an owned matrix is column-major")
                .as_slice_mut();
            for (r, value) in to.iter_mut().enumerate() {
                let (first, w) = sources[0];
                *value = sources[1..]
                    .iter()
                    .fold(first[r] * w, |sum, &(s, w)| sum + s[r] * w);
            }
        }
        out
    }
}

/// Column `c` of an owned matrix, as a slice.
fn column<T>(m: &Mat<T>, c: usize) -> &[T] {
    m.col(c)
        .try_as_col_major()
        .expect("an owned matrix is column-major")
        .as_slice()
}

/// One mode of the body in air.
#[derive(Clone, Debug)]
pub struct AirMode {
    /// Angular frequency (rad/s).
    pub omega: f64,
    /// Damping ratio from the structure's own losses and from radiation.
    pub zeta_structure: f64,
    pub zeta_radiation: f64,
    /// The air's share of the mode's energy: the energy its reactance stores, against that
    /// plus the structure's kinetic energy.
    pub air_share: f64,
    /// The mode in the body's in-vacuo modal coordinates, scaled so that its contribution to
    /// the receptance is `x xᵀ / (ω² − ω_in² + 2jζω ω_in)` (unit modal mass in air).
    pub coordinates: Vec<f64>,
    /// With the air as states (`modal::air_states`), the decaying mode of the damped system
    /// it stands for; none for the real modes in air.
    pub decaying: Option<Decaying>,
}

/// A decaying mode of the body with the air as states (`modal::foster::DecayingMode`), of
/// unit norm, its projection on the undamped mode real and positive.
#[derive(Clone, Debug, PartialEq)]
pub struct Decaying {
    /// Its eigenvalue `s` (rad/s, `Re s < 0`).
    pub eigenvalue: c64,
    /// Its part in each in-vacuo body mode (the whole basis, as `AirMode::coordinates`).
    pub coordinates: Vec<c64>,
    /// Its part in each air coordinate.
    pub air: Vec<c64>,
}

impl AirMode {
    /// Mode `m` of `body` as its own mode in air: a silent mode, whose row of the loaded
    /// equations is `Ω² − ω²` alone.
    pub fn in_vacuo(body: &BodyInAir, m: usize) -> Self {
        let mut coordinates = vec![0.0; body.len()];
        coordinates[m] = 1.0;
        Self {
            omega: body.omega[m],
            zeta_structure: body.zeta[m],
            zeta_radiation: 0.0,
            air_share: 0.0,
            coordinates,
            decaying: None,
        }
    }

    /// The mode's value at a point, from the in-vacuo modes' values there (`Σ x_m φ_m`).
    pub fn at(&self, in_vacuo: &[f64]) -> f64 {
        self.coordinates
            .iter()
            .zip(in_vacuo)
            .map(|(x, v)| x * v)
            .sum()
    }

    /// The damping ratio, the structure's and the radiation's together.
    pub fn zeta(&self) -> f64 {
        self.zeta_structure + self.zeta_radiation
    }
}

/// The body in air over a sweep's band.
#[derive(Clone, Debug)]
pub struct AirModes {
    /// The in-vacuo modes `0..below` lie below the band; the air barely moves them.
    pub below: usize,
    /// The modes in the band, in air.
    pub modes: Vec<AirMode>,
    /// The in-vacuo modes from `above` on lie above the band.
    pub above: usize,
    /// The air's damping between modes of the band that one damping ratio a mode leaves
    /// out (with the air as states; none for the real modes).
    pub cross: Vec<CrossDamping>,
    /// For each mode of the band that `cross` joins, the air's own damping on it in the
    /// same basis (`2ζ_rad ω`, the diagonal the cross terms sit beside); none for the rest.
    pub joined: Vec<Option<f64>>,
}

/// A term of the damping between two modes of the band, `a < b` (indices into
/// [`AirModes::modes`]) that one damping ratio a mode leaves out: the force on each per unit
/// velocity of the other, in the units of a mode's own `2ζω` (1/s). The air's part, and the
/// structure's, which the air's mixing of the structure's modes brings (`Σ_i 2ζ_i ω_i x_ai
/// x_bi`), under each damping preset.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrossDamping {
    pub a: usize,
    pub b: usize,
    pub air: f64,
    /// The structure's part under each preset, in [`DampingPreset::ALL`]'s order.
    pub structure: [f64; 2],
}

impl CrossDamping {
    /// The whole term under `preset`: the air's part and the structure's.
    pub fn under(&self, preset: DampingPreset) -> f64 {
        let at = DampingPreset::ALL
            .iter()
            .position(|&p| p == preset)
            .expect("every preset is in ALL");
        self.air + self.structure[at]
    }
}

/// Drops the weakest of `cross` until the modes' damping, each mode's own `diagonal`
/// (`2ζω`) with the cross terms' `value` beside it, is passive ([`is_passive`]): a damping
/// that is not would feed some motion energy.
pub fn keep_passive(
    diagonal: &[f64],
    cross: &mut Vec<CrossDamping>,
    value: impl Fn(&CrossDamping) -> f64,
) {
    cross.sort_by(|x, y| {
        let size = |c: &CrossDamping| value(c).abs() / (diagonal[c.a] * diagonal[c.b]).sqrt();
        size(y).total_cmp(&size(x))
    });
    while !is_passive(diagonal, cross, &value) {
        cross.pop();
    }
    cross.sort_by_key(|c| (c.a, c.b));
}

/// A semi-definite damping's least eigenvalue may round below zero by this share of its
/// largest diagonal term and still count as passive: the Gram sums round to about 1e-15 of
/// it, and a motion fed at 1e-9 of the strongest damping would take longer than a day to
/// grow by a factor e.
const PASSIVE_ROUNDING: f64 = 1e-9;

/// Whether the modes' damping, each mode's own `diagonal` (`2ζω`) with the `cross` terms'
/// `value` beside it (indices into `diagonal`), is positive semi-definite (to
/// [`PASSIVE_ROUNDING`]): it takes energy from every motion, or none.
pub fn is_passive(
    diagonal: &[f64],
    cross: &[CrossDamping],
    value: impl Fn(&CrossDamping) -> f64,
) -> bool {
    // Only the modes the terms join matter: the rest are their own diagonals.
    let mut modes: Vec<usize> = cross.iter().flat_map(|c| [c.a, c.b]).collect();
    modes.sort_unstable();
    modes.dedup();
    if modes.iter().any(|&m| m >= diagonal.len()) {
        return false;
    }
    if modes
        .iter()
        .any(|&m| diagonal[m].is_nan() || diagonal[m] < 0.0)
    {
        return false;
    }
    let largest = modes.iter().map(|&m| diagonal[m]).fold(0.0, f64::max);
    let at = |m: usize| modes.binary_search(&m).expect("a joined mode");
    let mut d = Mat::<f64>::from_fn(modes.len(), modes.len(), |r, c| {
        if r == c {
            diagonal[modes[r]] + PASSIVE_ROUNDING * largest
        } else {
            0.0
        }
    });
    for c in cross {
        let (i, j) = (at(c.a), at(c.b));
        d[(i, j)] += value(c);
        d[(j, i)] += value(c);
    }
    modes.is_empty() || d.llt(faer::Side::Lower).is_ok()
}

/// `D(ω)` and `I + Im Z/ω` over the sounding modes at `f`, the load interpolated from the
/// sweep.
fn loaded(sweep: &AirSweep, f: f64) -> (Mat<f64>, Mat<f64>) {
    let x = sweep.reactance_at(f);
    let w = std::f64::consts::TAU * f;
    let n = x.nrows();
    let mass = Mat::from_fn(n, n, |a, b| f64::from(a == b) + x[(a, b)] / w);
    (dynamic_of(&sweep.sounding_omega, &x, f), mass)
}

/// `D(ω) = Ω² − ω² (I + Im Z/ω)` over the sounding modes at `f`, the load interpolated from
/// the sweep.
fn dynamic_matrix(sweep: &AirSweep, f: f64) -> Mat<f64> {
    dynamic_of(&sweep.sounding_omega, &sweep.reactance_at(f), f)
}

/// `D(ω) = Ω² − ω² − ω x` for the modes of frequencies `omega` and the reactance `x = Im Z`
/// at `f`.
fn dynamic_of(omega: &[f64], x: &Mat<f64>, f: f64) -> Mat<f64> {
    let w = std::f64::consts::TAU * f;
    let mut d = x.clone();
    for c in 0..d.ncols() {
        let to = d
            .col_mut(c)
            .try_as_col_major_mut()
            .expect("an owned matrix is column-major")
            .as_slice_mut();
        to.iter_mut().for_each(|v| *v *= -w);
        to[c] += omega[c] * omega[c] - w * w;
    }
    d
}

/// A symmetric matrix's count of negative eigenvalues, and its determinant's sign and
/// `ln |det|`.
#[derive(Clone, Copy, Debug)]
struct Inertia {
    negatives: usize,
    sign: f64,
    log_abs: f64,
}

impl Inertia {
    /// From the `LBLᵀ` factorisation: `B`'s 1×1 and 2×2 blocks have the matrix's inertia
    /// (Sylvester's law) and its determinant. A fifth of the cost of the eigenvalues.
    fn of(m: &Mat<f64>, f: f64) -> Result<Self, AirError> {
        let lblt = m.lblt(Side::Lower);
        let (d, s) = (
            lblt.B_diag().column_vector(),
            lblt.B_subdiag().column_vector(),
        );
        let n = m.nrows();
        let (mut negatives, mut sign, mut log_abs) = (0, 1.0, 0.0);
        let mut i = 0;
        while i < n {
            let (det, negative) = if i + 1 < n && s[i] != 0.0 {
                let (a, b, c) = (d[i], s[i], d[i + 1]);
                let det = a * c - b * b;
                i += 2;
                // Eigenvalues of opposite signs, or both of the trace's sign.
                let negative = if det < 0.0 {
                    1
                } else if a + c < 0.0 {
                    2
                } else {
                    0
                };
                (det, negative)
            } else {
                i += 1;
                (d[i - 1], usize::from(d[i - 1] < 0.0))
            };
            negatives += negative;
            sign *= det.signum();
            log_abs += det.abs().ln();
        }
        if log_abs.is_nan() || log_abs == f64::INFINITY {
            return Err(AirError::Decomposition(f));
        }
        Ok(Self {
            negatives,
            sign,
            log_abs,
        })
    }

    /// The determinant over `reference`'s: a continuous function of frequency that keeps
    /// the sizes of moderate, whose sign changes at each of `D`'s roots.
    fn relative_to(&self, reference: &Self) -> f64 {
        self.sign * (self.log_abs - reference.log_abs).exp()
    }
}

/// Modes this far above the band's top (in frequency) are condensed out of the root search.
const CONDENSED_ABOVE: f64 = 1.25;

/// `D(ω)` with the modes well above the band condensed out: the Schur complement
/// `D_AA − D_AB D_BB⁻¹ D_BA` on the first `kept` modes. Where `D_BB` is positive definite
/// (its modes' stiffness outweighs their loaded mass), the complement has `D`'s negative
/// eigenvalues (Haynsworth's inertia additivity) and is singular where `D` is (its
/// determinant is `D`'s over `D_BB`'s), so the roots and the count of modes below a
/// frequency are `D`'s, from a matrix of the modes about the band alone.
struct Condensation {
    kept: usize,
}

impl Condensation {
    /// Keeps the modes up to [`CONDENSED_ABOVE`] times the top, and more where the rest's
    /// block would not be positive definite at the top (where its loaded mass is largest).
    fn new(sweep: &AirSweep) -> Self {
        let omega = &sweep.sounding_omega;
        let n = omega.len();
        let top = sweep.frequencies[sweep.frequencies.len() - 1];
        let sorted = omega.windows(2).all(|w| w[0] <= w[1]);
        let limit = std::f64::consts::TAU * top * CONDENSED_ABOVE;
        let mut kept = if sorted {
            omega.iter().filter(|&&o| o <= limit).count()
        } else {
            n
        };
        let d = dynamic_matrix(sweep, top);
        while kept < n {
            let rest = d.submatrix(kept, kept, n - kept, n - kept);
            if rest.llt(Side::Lower).is_ok() {
                break;
            }
            kept = (kept + (n - kept).div_ceil(4)).min(n);
        }
        Self { kept }
    }

    /// The complement at `f`, and the map from its vectors to the whole basis' coordinates
    /// (`−D_BB⁻¹ D_BA`), or `D` itself when nothing is condensed.
    fn at(&self, sweep: &AirSweep, f: f64) -> Result<(Mat<f64>, Option<Mat<f64>>), AirError> {
        self.of(dynamic_matrix(sweep, f), f)
    }

    /// [`Condensation::at`] from `D` at `f`.
    fn of(&self, d: Mat<f64>, f: f64) -> Result<(Mat<f64>, Option<Mat<f64>>), AirError> {
        let (n, k) = (d.nrows(), self.kept);
        if k == n {
            return Ok((d, None));
        }
        let llt = d
            .submatrix(k, k, n - k, n - k)
            .llt(Side::Lower)
            .map_err(|_| AirError::Decomposition(f))?;
        let lift = -llt.solve(d.submatrix(k, 0, n - k, k));
        let complement = d.submatrix(0, 0, k, k) + d.submatrix(0, k, k, n - k) * &lift;
        Ok((complement, Some(lift)))
    }

    /// The complement's inertia at `f`: `D`'s count of negative eigenvalues, and a
    /// determinant with `D`'s roots (`det D / det D_BB`, the latter positive).
    fn inertia(&self, sweep: &AirSweep, f: f64) -> Result<Inertia, AirError> {
        Inertia::of(&self.at(sweep, f)?.0, f)
    }
}

/// The modes of the body in air between the sweep's ends: every frequency where `D(ω)` is
/// singular. `D`'s count of negative eigenvalues is taken over a grid four times finer than
/// the samples, and an interval where it changes by more than one is halved (in log
/// frequency) until each piece holds one change, or is narrower than [`SEPARATED`] (a
/// multiple root). Each simple root is where `D`'s determinant changes sign, found by false
/// position on the interpolated load. Where the air's reactance falls with frequency (across a
/// lossy resonance of the tube, where a lossless one never does) a branch may cross back;
/// such a root has a negative modal mass, is no oscillator, and is dropped, so that the
/// modes kept rise by one at each resonance.
pub fn air_modes(body: &BodyInAir, sweep: &AirSweep) -> Result<AirModes, AirError> {
    let fs = &sweep.frequencies;
    let mut grid = Vec::new();
    for w in fs.windows(2) {
        for s in 0..4 {
            grid.push(w[0] * (w[1] / w[0]).powf(s as f64 / 4.0));
        }
    }
    grid.push(fs[fs.len() - 1]);
    let condensed = Condensation::new(sweep);
    // With no sounding mode the matrices are empty: no negatives, no roots.
    let inertia = |f: f64| condensed.inertia(sweep, f).map(|i| (f, i));
    let samples = grid
        .par_iter()
        .map(|&f| inertia(f))
        .collect::<Result<Vec<_>, _>>()?;
    let found = samples
        .par_windows(2)
        .filter(|w| w[0].1.negatives != w[1].1.negatives)
        .map(|w| -> Result<Vec<Option<AirMode>>, AirError> {
            let mut modes = Vec::new();
            for (lo, hi) in isolated(w[0], w[1], &inertia)? {
                let (a, b) = (lo.1.negatives, hi.1.negatives);
                let root = if a.abs_diff(b) == 1 {
                    let determinant = |f: f64| Ok(inertia(f)?.1.relative_to(&lo.1));
                    bracketed_root(
                        determinant,
                        (lo.0, lo.1.sign),
                        (hi.0, hi.1.relative_to(&lo.1)),
                    )?
                } else {
                    (lo.0 * hi.0).sqrt()
                };
                // The j-th sorted eigenvalue changes sign for every j between the counts.
                for j in a.min(b)..a.max(b) {
                    modes.push(mode_at(
                        body,
                        sweep,
                        &condensed,
                        root,
                        j,
                        a.abs_diff(b) == 1,
                    )?);
                }
            }
            Ok(modes)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut modes: Vec<AirMode> = found.into_iter().flatten().flatten().collect();
    // A silent mode is its own mode in air, at its own frequency: its row of `D` is
    // `Ω² − ω²` alone.
    let (lo, hi) = (
        std::f64::consts::TAU * fs[0],
        std::f64::consts::TAU * fs[fs.len() - 1],
    );
    let silent: Vec<usize> = (0..body.len())
        .filter(|m| sweep.sounding.binary_search(m).is_err())
        .collect();
    let count_below = |w: f64| silent.iter().filter(|&&m| body.omega[m] < w).count();
    for &m in &silent {
        let w = body.omega[m];
        if w >= lo && w < hi {
            modes.push(AirMode::in_vacuo(body, m));
        }
    }
    modes.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    Ok(AirModes {
        below: samples[0].1.negatives + count_below(lo),
        modes,
        above: samples[samples.len() - 1].1.negatives + count_below(hi),
        cross: Vec::new(),
        joined: Vec::new(),
    })
}

/// A frequency (Hz) and `D`'s inertia there.
type Sample = (f64, Inertia);

/// Relative width of log frequency under which roots still not told apart by the count of
/// negative eigenvalues are one multiple root: ten times the root search's tolerance.
const SEPARATED: f64 = 10.0 * ROOT_TOLERANCE;

/// Pieces of the interval from `lo` to `hi` (frequency and inertia) across which the count
/// of negative eigenvalues changes by exactly one, or by more across less than
/// [`SEPARATED`]: it is halved in log frequency where it changes by more.
fn isolated(
    lo: Sample,
    hi: Sample,
    inertia: &(dyn Fn(f64) -> Result<Sample, AirError> + Sync),
) -> Result<Vec<(Sample, Sample)>, AirError> {
    let change = lo.1.negatives.abs_diff(hi.1.negatives);
    if change == 0 {
        return Ok(Vec::new());
    }
    if change == 1 || (hi.0 / lo.0).ln() <= SEPARATED {
        return Ok(vec![(lo, hi)]);
    }
    let middle = inertia((lo.0 * hi.0).sqrt())?;
    let mut pieces = isolated(lo, middle, inertia)?;
    pieces.extend(isolated(middle, hi, inertia)?);
    Ok(pieces)
}

/// Relative width of log frequency the root search stops at: far below any tuning that
/// matters (1e-10 of a frequency is 2e-7 cents), far above the determinant's rounding.
const ROOT_TOLERANCE: f64 = 1e-10;

/// The zero of `g` between `(a, fa)` and `(b, fb)`, whose values differ in sign, in log
/// frequency, by false position with the Anderson-Björck correction: where the new point
/// falls on the same side as the last, the far end's value is scaled down, so that neither
/// end sticks (superlinear, about 1.7, where plain false position is linear). A step that
/// would land outside the bracket or shrink it by less than a quarter over two steps
/// bisects instead. It stops when the bracket or a step is narrower than the tolerance.
/// (Brent's method, tried first, took twice the evaluations here: its inverse quadratic
/// steps kept falling back to bisection on these nearly linear determinants.)
fn bracketed_root(
    g: impl Fn(f64) -> Result<f64, AirError>,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
) -> Result<f64, AirError> {
    let (mut x0, mut f0, mut x1, mut f1) = (a.ln(), fa, b.ln(), fb);
    let mut width = (x1 - x0).abs();
    for step in 0..200 {
        if f1 == 0.0 {
            break;
        }
        if f0 == 0.0 {
            return Ok(x0.exp());
        }
        let (lo, hi) = (x0.min(x1), x0.max(x1));
        let mut x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        // A step landing this close to either end is converged there: superlinear steps
        // land far closer than they move.
        if (x2 - x1).abs() <= ROOT_TOLERANCE || (x2 - x0).abs() <= ROOT_TOLERANCE {
            return Ok(x2.exp());
        }
        if !(x2 > lo && x2 < hi) || (step % 2 == 1 && (hi - lo) > 0.75 * width) {
            x2 = 0.5 * (lo + hi);
        }
        if step % 2 == 1 {
            width = hi - lo;
        }
        let f2 = g(x2.exp())?;
        if (f2 < 0.0) != (f1 < 0.0) {
            (x0, f0) = (x1, f1);
        } else {
            let m = 1.0 - f2 / f1;
            f0 *= if m > 0.0 { m } else { 0.5 };
        }
        (x1, f1) = (x2, f2);
        if (x1 - x0).abs() <= ROOT_TOLERANCE {
            break;
        }
    }
    Ok(x1.exp())
}

/// Largest residual `‖C x‖ / ‖C‖` (Frobenius) a null vector from inverse iteration is kept
/// at. At a root found to [`ROOT_TOLERANCE`] the complement's eigenvalue there is of order
/// 1e-12 of its norm, and the vector's error is the residual over the gap to the next
/// eigenvalue; QR's vectors (the fallback) are at rounding.
const NULL_RESIDUAL: f64 = 1e-11;

/// The null vector of `c`, singular to the root search's tolerance at a simple root:
/// inverse iteration on its LBLᵀ, each step shrinking every other eigenvector's share by
/// the null eigenvalue over its own. `None` where the residual stays above
/// [`NULL_RESIDUAL`]. (At a multiple root it would return some vector of the null space:
/// QR's vectors tell them apart.)
fn null_vector(c: &Mat<f64>) -> Option<Vec<f64>> {
    let n = c.nrows();
    let lblt = c.lblt(Side::Lower);
    // A start with some of every eigenvector in it.
    let mut x = Mat::from_fn(n, 1, |r, _| 1.0 + (0.618_034 * r as f64).fract());
    let scale = c.norm_l2();
    for _ in 0..3 {
        x = lblt.solve(&x);
        let length = x.norm_l2();
        if !(length.is_finite() && length > 0.0) {
            return None;
        }
        x /= length;
        let residual = (c * &x).norm_l2();
        if residual <= NULL_RESIDUAL * scale {
            return Some(x.col(0).iter().copied().collect());
        }
    }
    None
}

/// The mode whose eigenvalue of `D` is the `j`-th smallest (and zero) at `f`.
fn mode_at(
    body: &BodyInAir,
    sweep: &AirSweep,
    condensed: &Condensation,
    f: f64,
    j: usize,
    simple: bool,
) -> Result<Option<AirMode>, AirError> {
    let z = sweep.at(f);
    let (d, mass) = loaded(sweep, f);
    let (complement, lift) = condensed.of(d, f)?;
    let n = sweep.sounding.len();
    let kept = complement.nrows();
    // The complement's null vector, and the condensed modes' share of it.
    let mut x = match simple.then(|| null_vector(&complement)).flatten() {
        Some(x) => x,
        None => {
            let (_, vectors) =
                symmetric_eigen(complement.as_ref()).map_err(|_| AirError::Decomposition(f))?;
            (0..kept).map(|r| vectors[(r, j)]).collect()
        }
    };
    if let Some(lift) = lift {
        let rest: Vec<f64> = (0..n - kept)
            .map(|r| (0..kept).map(|c| lift[(r, c)] * x[c]).sum())
            .collect();
        x.extend(rest);
    }
    let length = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    x.iter_mut().for_each(|v| *v /= length);
    let w = std::f64::consts::TAU * f;
    // The residue of a nonlinear eigenproblem T(λ) = K − λ M(λ) at its root is x xᵀ over
    // xᵀ (M + λ dM/dλ) x: the load's change with frequency enters the modal mass.
    let df = 1e-3 * f;
    let (_, m_plus) = loaded(sweep, f + df);
    let (_, m_minus) = loaded(sweep, f - df);
    let quad = |m: &Mat<f64>| -> f64 {
        (0..n)
            .map(|a| x[a] * (0..n).map(|b| m[(a, b)] * x[b]).sum::<f64>())
            .sum()
    };
    let dm_dlambda =
        (quad(&m_plus) - quad(&m_minus)) / (2.0 * df) / (2.0 * w * std::f64::consts::TAU);
    let modal_mass = quad(&mass);
    let norm = modal_mass + w * w * dm_dlambda;
    if norm.is_nan() || norm <= 0.0 {
        return Ok(None);
    }
    let scale = 1.0 / norm.sqrt();
    // Over the whole basis: the silent modes take no part.
    let mut coordinates = vec![0.0; body.len()];
    for (&m, v) in sweep.sounding.iter().zip(&x) {
        coordinates[m] = v * scale;
    }
    let n = body.len();
    let structure: f64 = (0..n)
        .map(|a| 2.0 * body.zeta[a] * body.omega[a] * coordinates[a] * coordinates[a])
        .sum();
    let radiation: f64 = (0..n)
        .map(|a| coordinates[a] * (0..n).map(|b| z[(a, b)].re * coordinates[b]).sum::<f64>())
        .sum();
    let structural_kinetic: f64 = x.iter().map(|v| v * v).sum();
    let air = (modal_mass - structural_kinetic).abs();
    Ok(Some(AirMode {
        omega: w,
        zeta_structure: structure / (2.0 * w),
        zeta_radiation: radiation / (2.0 * w),
        air_share: air / (air + structural_kinetic),
        coordinates,
        decaying: None,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric matrix with eigenvalues `values`, turned by a dense orthogonal basis.
    fn with_eigenvalues(values: &[f64]) -> Mat<f64> {
        let n = values.len();
        let seed = Mat::from_fn(n, n, |i, j| ((i * 31 + j * 17) % 23) as f64 / 23.0 - 0.4);
        let q = seed.qr().compute_Q();
        let lambda = Mat::from_fn(n, n, |i, j| if i == j { values[i] } else { 0.0 });
        let m = &q * &lambda * q.transpose();
        Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
    }

    #[test]
    fn the_inertia_counts_the_negative_eigenvalues_and_gives_the_determinant() {
        for values in [
            vec![3.0, -2.0, 0.5, -0.25, 7.0, -1e3, 1e-3],
            vec![-1.0, -2.0, -3.0, -4.0],
            // A spread of 1e6: the smallest is then known to 1e-10 of itself.
            vec![1.0, 2.0, 1e3, 1e-3, 5.0],
            (0..40).map(|i| (i as f64 - 13.5) * 1.7).collect(),
        ] {
            let m = with_eigenvalues(&values);
            let inertia = Inertia::of(&m, 1.0).unwrap();
            let negatives = values.iter().filter(|&&v| v < 0.0).count();
            let log_abs: f64 = values.iter().map(|v| v.abs().ln()).sum();
            assert_eq!(inertia.negatives, negatives, "{values:?}");
            assert_eq!(inertia.sign, if negatives % 2 == 0 { 1.0 } else { -1.0 });
            assert!((inertia.log_abs - log_abs).abs() < 1e-9, "{values:?}");
        }
    }

    #[test]
    fn false_position_finds_a_root_in_few_steps_and_stops_at_the_tolerance() {
        use std::cell::Cell;
        // A nearly linear branch (measured: 5 evaluations), one bent hard across the
        // bracket and one flat near an end (13 and 14): bisection alone would take 30.
        let cases: [(&dyn Fn(f64) -> f64, usize); 3] = [
            (&|f: f64| (f / 440.0).ln() * (1.0 + 0.1 * f / 440.0), 6),
            (
                &|f: f64| (f / 440.0).ln().powi(3) + 1e-3 * (f / 440.0).ln(),
                20,
            ),
            (&|f: f64| (f / 440.0).ln() * (f - 418.0).powi(4), 20),
        ];
        for (g, most) in cases {
            let calls = Cell::new(0);
            let counted = |f: f64| {
                calls.set(calls.get() + 1);
                Ok(g(f))
            };
            let (a, b) = (420.0, 470.0);
            let root = bracketed_root(counted, (a, g(a)), (b, g(b))).unwrap();
            assert!((root / 440.0).ln().abs() < 10.0 * ROOT_TOLERANCE, "{root}");
            assert!(calls.get() <= most, "{} evaluations", calls.get());
        }
    }

    #[test]
    fn the_null_vector_of_a_singular_matrix_is_its_eigenvector() {
        let values = [3.0, -2.0, 1e-14, -0.25, 7.0, -1e3, 0.5];
        let m = with_eigenvalues(&values);
        let x = null_vector(&m).expect("a null vector");
        let (_, vectors) = symmetric_eigen(m.as_ref()).unwrap();
        // The eigenvalue 1e-14 is the fourth in ascending order.
        let dot: f64 = (0..7).map(|r| vectors[(r, 3)] * x[r]).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-12, "{dot}");
        // A matrix that is not singular has none.
        let regular = with_eigenvalues(&[3.0, 0.1, 1.0, -0.2, -2.0]);
        assert!(null_vector(&regular).is_none());
    }
}
