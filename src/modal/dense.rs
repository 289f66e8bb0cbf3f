//! Every mode of a system by a dense eigen-decomposition: slow (seconds for a few thousand
//! DOFs) but it cannot miss a mode, which a slicing solver can. It checks the sparse
//! solver on coarse meshes and gives the validation's reference solver its basis.

use super::analysis::Modes;
use super::shift_invert::{LdltShiftInvert, ShiftInvert};
use crate::fem::System;
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{
    ComputeEigenvectors, SelfAdjointEvdParams, self_adjoint_evd, self_adjoint_evd_scratch,
};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, Mat, MatRef, Par, Side, Spec};

/// Why the dense decomposition failed.
#[derive(Debug, thiserror::Error)]
#[error("dense eigen-decomposition failed: {0}")]
pub struct DenseEigenError(String);

/// The eigenvalues (ascending) and eigenvectors of the symmetric `m` (its lower triangle
/// read), by the implicit QR algorithm at every size. faer's default divides and conquers
/// from 128 rows, where its eigenvectors of a graded matrix (as `Ω² − ω² M` is, its diagonal
/// over ten decades) leave residuals of 1e-8 to 1e-4 of the matrix's norm; QR's stay at
/// rounding (`tests` below).
pub fn symmetric_eigen(m: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>), DenseEigenError> {
    let n = m.nrows();
    let mut params: Spec<SelfAdjointEvdParams, f64> = Default::default();
    params.recursion_threshold = usize::MAX;
    let mut s = Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let par = Par::Seq;
    let scratch = self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, par, params);
    self_adjoint_evd(
        m,
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        params,
    )
    .map_err(|e| DenseEigenError(format!("{e:?}")))?;
    Ok(((0..n).map(|i| s[i]).collect(), u))
}

/// Steps of inverse iteration refining the dense eigenvectors.
const INVERSE_ITERATION_STEPS: usize = 6;

/// Every mode of the full system below `max_freq_hz`, by a dense eigen-decomposition of
/// the inverse (shift-invert at 0) problem: with `M = L Lᵀ`, `S = Lᵀ K⁻¹ L` (K⁻¹ applied by
/// the sparse LDLᵀ of K) has eigenvalues `1/ω²` and `Φ = L⁻ᵀ Z` from its eigenvectors `Z`.
/// Working with `K⁻¹` makes the audio-range modes the well-resolved top of the spectrum; the
/// direct `L⁻¹ K L⁻ᵀ` loses them under the drilling and axial stiffnesses (its rounding is
/// relative to ω_max², and the outer string's fundamental comes out 1.2 cents off). On the
/// coarse mesh (about 3,000 DOFs) this takes seconds and cannot miss a mode, which a slicing
/// solver can. Residuals and energy shares as [`crate::modal::analysis::modes_below`] gives
/// them.
pub fn dense_modes_below(system: &System, max_freq_hz: f64) -> Result<Modes, DenseEigenError> {
    let par = Par::rayon(0);
    let md = system.mass.to_dense();
    let llt = md
        .llt(Side::Lower)
        .map_err(|e| DenseEigenError(format!("mass not positive definite: {e:?}")))?;
    let l = llt.L();
    let mut op = LdltShiftInvert::new(&system.stiffness, &system.mass, par)
        .map_err(|e| DenseEigenError(e.to_string()))?;
    op.factor(0.0).map_err(|e| DenseEigenError(e.to_string()))?;
    let mut x = l.to_owned();
    op.solve_in_place(x.as_mut());
    let mut sm = l.transpose() * &x;
    let n = sm.nrows();
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (sm[(i, j)] + sm[(j, i)]);
            sm[(i, j)] = v;
            sm[(j, i)] = v;
        }
    }
    let eig = sm
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| DenseEigenError(format!("{e:?}")))?;
    let theta = eig.S().column_vector();
    let lower_theta = (std::f64::consts::TAU * max_freq_hz).powi(-2);
    // θ ascending: the modes below the cut are the top of the spectrum, lowest ω first.
    let kept: Vec<usize> = (0..n)
        .rev()
        .take_while(|&i| theta[i] >= lower_theta)
        .collect();
    let m = kept.len();
    let mut shapes = Mat::<f64>::from_fn(n, m, |r, c| eig.U()[(r, kept[c])]);
    solve_upper_triangular_in_place(l.transpose(), shapes.as_mut(), par);
    // One step of inverse iteration, Φ ← K⁻¹ M Φ, and Rayleigh-Ritz on that subspace: the
    // dense solve leaves errors along the stiff (axial, drilling) directions that are small
    // in energy but show in `Kφ`; the step shrinks them by the ratio of the eigenvalues,
    // and Rayleigh-Ritz (in the inverse form) re-orthonormalises the basis.
    // Six steps: the dense solve's rounding (and so what each step leaves) depends on the
    // CPU and the kernels faer dispatches to, and the worst residual below 2 kHz does not
    // fall evenly with the steps: on an AVX2 machine 1.2e-6 after two and 1.3e-7 after three;
    // on an AVX-512 one 4.3e-6, 2.7e-8, 2.7e-6 and 1.5e-8 after three to six (a mode of a
    // close pair taking turns with its partner), so an even count past four.
    let mut eigenvalues = Vec::new();
    for _ in 0..INVERSE_ITERATION_STEPS {
        let mut y = Mat::<f64>::zeros(n, m);
        sparse_dense_matmul(
            y.as_mut(),
            Accum::Replace,
            system.mass.as_ref(),
            shapes.as_ref(),
            1.0,
            par,
        );
        op.solve_in_place(y.as_mut());
        (shapes, eigenvalues) = rayleigh_ritz_inverse(system, &mut op, y, par)?;
    }
    let m = eigenvalues.len();
    let n = shapes.nrows();
    let mut km = Mat::<f64>::zeros(n, m);
    let mut mm = Mat::<f64>::zeros(n, m);
    sparse_dense_matmul(
        km.as_mut(),
        Accum::Replace,
        system.stiffness.as_ref(),
        shapes.as_ref(),
        1.0,
        par,
    );
    sparse_dense_matmul(
        mm.as_mut(),
        Accum::Replace,
        system.mass.as_ref(),
        shapes.as_ref(),
        1.0,
        par,
    );
    let residuals = (0..m)
        .map(|i| {
            let (k, mv, lam) = (km.col(i), mm.col(i), eigenvalues[i]);
            let r: f64 = (0..n)
                .map(|j| (k[j] - lam * mv[j]).powi(2))
                .sum::<f64>()
                .sqrt();
            r / (k.norm_l2() + lam.abs() * mv.norm_l2())
        })
        .collect();
    let shares = |parts: &[crate::fem::Sparse]| -> Vec<Vec<f64>> {
        let mut forms = vec![vec![0.0; parts.len()]; m];
        let mut y = Mat::<f64>::zeros(n, m);
        for (p, part) in parts.iter().enumerate() {
            sparse_dense_matmul(
                y.as_mut(),
                Accum::Replace,
                part.as_ref(),
                shapes.as_ref(),
                1.0,
                par,
            );
            for (i, f) in forms.iter_mut().enumerate() {
                f[p] = (shapes.col(i).transpose() * y.col(i)).max(0.0);
            }
        }
        forms
            .into_iter()
            .map(|f| {
                let total: f64 = f.iter().sum();
                f.into_iter()
                    .map(|e| if total > 0.0 { e / total } else { 0.0 })
                    .collect()
            })
            .collect()
    };
    let kinetic = shares(&system.part_mass);
    let strain = shares(&system.part_stiffness);
    Ok(Modes {
        eigenvalues,
        shapes,
        residuals,
        kinetic,
        strain,
    })
}

/// Rayleigh-Ritz on the span of `basis` in the inverse form: the pencil `(M K⁻¹ M, M)`,
/// whose eigenvalues are `1/ω²`. Forming `ΦᵀKΦ` instead would bring back the rounding of the
/// stiff directions (`‖K‖` times machine precision) this whole route avoids. Returns the
/// M-orthonormal Ritz vectors and `ω²`, ascending.
fn rayleigh_ritz_inverse(
    system: &System,
    op: &mut LdltShiftInvert<'_>,
    basis: Mat<f64>,
    par: Par,
) -> Result<(Mat<f64>, Vec<f64>), DenseEigenError> {
    let (n, m) = (basis.nrows(), basis.ncols());
    let mut mb = Mat::<f64>::zeros(n, m);
    sparse_dense_matmul(
        mb.as_mut(),
        Accum::Replace,
        system.mass.as_ref(),
        basis.as_ref(),
        1.0,
        par,
    );
    let mut z = mb.clone();
    op.solve_in_place(z.as_mut());
    let sym = |a: Mat<f64>| Mat::<f64>::from_fn(m, m, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let sr = sym(mb.transpose() * &z);
    let mr = sym(basis.transpose() * &mb);
    let llt = mr
        .llt(Side::Lower)
        .map_err(|e| DenseEigenError(format!("reduced mass not definite: {e:?}")))?;
    let lr = llt.L();
    let mut a = sr;
    solve_lower_triangular_in_place(lr, a.as_mut(), par);
    let mut a = a.transpose().to_owned();
    solve_lower_triangular_in_place(lr, a.as_mut(), par);
    let eig = sym(a)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| DenseEigenError(format!("{e:?}")))?;
    // θ ascending: lowest ω² last.
    let mut q = Mat::<f64>::from_fn(m, m, |r, c| eig.U()[(r, m - 1 - c)]);
    solve_upper_triangular_in_place(lr.transpose(), q.as_mut(), par);
    let theta = eig.S().column_vector();
    Ok((
        &basis * &q,
        (0..m).map(|i| 1.0 / theta[m - 1 - i]).collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_eigenpairs_of_a_graded_matrix_are_exact_to_rounding() {
        // A random symmetric part over a diagonal from 0 to 3.4e9: the root search's
        // `Ω² − ω² M` in size and spread, past the 128 rows where faer divides and conquers.
        let n = 185;
        let mut seed = 12345u64;
        let mut random = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a = Mat::<f64>::from_fn(n, n, |_, _| random());
        let m = Mat::<f64>::from_fn(n, n, |i, j| {
            a[(i, j)] + a[(j, i)] + if i == j { 1e5 * (i * i) as f64 } else { 0.0 }
        });
        let (values, vectors) = symmetric_eigen(m.as_ref()).unwrap();
        assert!(values.windows(2).all(|w| w[0] <= w[1]));
        let norm = m.norm_l2();
        let scaled = Mat::<f64>::from_fn(n, n, |i, j| vectors[(i, j)] * values[j]);
        let residual = &m * &vectors - scaled;
        let worst = (0..n)
            .map(|j| residual.col(j).norm_l2())
            .fold(0.0, f64::max);
        // Backward stable: a residual of a few hundred roundings of the norm (measured 1e-15
        // of it; the default's were 7e-8).
        assert!(worst < 1e-12 * norm, "{worst:e} of {norm:e}");
        let gram = vectors.transpose() * &vectors - Mat::<f64>::identity(n, n);
        assert!(gram.norm_l2() < 1e-12, "{:e}", gram.norm_l2());
    }
}
