//! Eigen-analysis of an assembled system: frequencies, M-normalised mode shapes over the
//! displacement DOFs, residuals, and the share of each part in each mode's energy.

use super::lanczos::{EigenError, EigenOptions, Progress, eigenpairs_in};
use super::shift_invert::{LdltShiftInvert, LuShiftInvert, ShiftInvert};
use crate::fem::{Coupling, Sparse, System};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, Mat, MatRef, Par};

/// The modes of a system below a frequency.
#[derive(Clone, Debug)]
pub struct Modes {
    /// Eigenvalues ω² (rad²/s²), ascending.
    pub eigenvalues: Vec<f64>,
    /// Mode shapes over the displacement equations (multipliers dropped), `φᵀ M φ = 1`.
    pub shapes: Mat<f64>,
    /// Relative residual of each eigenpair on the full system.
    pub residuals: Vec<f64>,
    /// `kinetic[i][p]`: share of part `p` in the kinetic energy `φᵀ M φ` of mode `i`.
    pub kinetic: Vec<Vec<f64>>,
    /// `strain[i][p]`: share of part `p` in the strain energy `φᵀ K φ` of mode `i`.
    pub strain: Vec<Vec<f64>>,
}

impl Modes {
    pub fn len(&self) -> usize {
        self.eigenvalues.len()
    }

    pub fn is_empty(&self) -> bool {
        self.eigenvalues.is_empty()
    }

    /// Frequency of mode `i` in Hz.
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.eigenvalues[i].max(0.0).sqrt() / std::f64::consts::TAU
    }

    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.frequency_hz(i)).collect()
    }

    /// Part holding most of the kinetic energy of mode `i`.
    pub fn dominant_part(&self, i: usize) -> usize {
        let k = &self.kinetic[i];
        (0..k.len())
            .max_by(|&a, &b| k[a].total_cmp(&k[b]))
            .unwrap_or(0)
    }

    /// Largest relative residual.
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().copied().fold(0.0, f64::max)
    }
}

/// `forms[i][p] = xᵢᵀ A_p xᵢ` for every column of `x` and every part matrix, in column
/// blocks so each sparse product streams the matrix once for many modes.
fn quadratic_forms(parts: &[Sparse], x: MatRef<'_, f64>, par: Par) -> Vec<Vec<f64>> {
    const BLOCK: usize = 64;
    let (n, k) = (x.nrows(), x.ncols());
    let mut forms = vec![vec![0.0; parts.len()]; k];
    let mut y = Mat::<f64>::zeros(n, BLOCK.min(k.max(1)));
    for start in (0..k).step_by(BLOCK) {
        let w = BLOCK.min(k - start);
        let xb = x.subcols(start, w);
        for (p, a) in parts.iter().enumerate() {
            let mut yb = y.subcols_mut(0, w);
            sparse_dense_matmul(yb.rb_mut(), Accum::Replace, a.as_ref(), xb, 1.0, par);
            for c in 0..w {
                forms[start + c][p] = xb.col(c).transpose() * yb.rb().col(c);
            }
        }
    }
    forms
}

/// Share of each part in the kinetic energy `xᵀ M_p x` of each column of `x` (shapes over the
/// displacement equations, as [`Modes::shapes`]).
pub fn kinetic_shares(system: &System, x: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    quadratic_forms(&system.part_mass, x, Par::Seq)
        .into_iter()
        .map(shares)
        .collect()
}

fn shares(v: Vec<f64>) -> Vec<f64> {
    let total: f64 = v.iter().map(|e| e.max(0.0)).sum();
    v.into_iter()
        .map(|e| if total > 0.0 { e.max(0.0) / total } else { 0.0 })
        .collect()
}

/// All modes with frequency up to `max_freq_hz`.
pub fn modes_below(
    system: &System,
    max_freq_hz: f64,
    opts: &EigenOptions,
    progress: Progress<'_>,
) -> Result<Modes, EigenError> {
    let upper = (std::f64::consts::TAU * max_freq_hz).powi(2);
    // Just below zero so that a (mistaken) zero-energy mode is reported, not skipped.
    let lower = -1e-6 * upper;
    let (k, m) = (&system.stiffness, &system.mass);
    let mut op: Box<dyn ShiftInvert + '_> = match system.dofs.coupling {
        // The factorisation and the triangular solves run sequentially: at this size (15k
        // equations, 0.04 s per factorisation) faer's threads cost more than they save.
        Coupling::Eliminated => Box::new(LdltShiftInvert::new(k, m, Par::Seq)?),
        Coupling::Lagrange => Box::new(LuShiftInvert::new(k, m)?),
    };
    let pairs = eigenpairs_in(k, m, op.as_mut(), lower, upper, opts, progress)?;
    let nd = system.dofs.n_displacement;
    let shapes = pairs.vectors.subrows(0, nd).to_owned();
    let kinetic = quadratic_forms(&system.part_mass, shapes.as_ref(), opts.par)
        .into_iter()
        .map(shares)
        .collect();
    let strain = quadratic_forms(&system.part_stiffness, shapes.as_ref(), opts.par)
        .into_iter()
        .map(shares)
        .collect();
    Ok(Modes {
        eigenvalues: pairs.values,
        shapes,
        residuals: pairs.residuals,
        kinetic,
        strain,
    })
}
