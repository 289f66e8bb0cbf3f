//! Shift-invert operators `(K - σM)⁻¹` on faer's sparse factorisations.
//!
//! The symbolic analysis (fill-reducing ordering, elimination tree) is done once per
//! pattern; each new shift is only a numeric refactorisation. The LDLᵀ route also returns
//! the Sylvester inertia, the number of eigenvalues below σ, which the spectrum slicing
//! uses to know it has found every mode.

use crate::fem::Sparse;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::solvers::SolveCore;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, supernodal,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::{Conj, MatMut, Par, Side};

/// Why a factorisation failed.
#[derive(Debug, thiserror::Error)]
pub enum FactorError {
    #[error("K and M must be square, of the same size, on one sparsity pattern")]
    Pattern,
    #[error("symbolic analysis failed: {0}")]
    Symbolic(String),
    #[error("numeric factorisation of K - σM failed at σ = {sigma:e}: {detail}")]
    Numeric { sigma: f64, detail: String },
}

/// `x ← (K - σM)⁻¹ x` for the current shift.
pub trait ShiftInvert {
    /// Size of the system.
    fn dim(&self) -> usize;
    /// Factorises `K - σM`. Returns the number of its negative eigenvalues (the eigenvalues of
    /// the pencil below σ) where the factorisation reveals it.
    fn factor(&mut self, sigma: f64) -> Result<Option<usize>, FactorError>;
    /// Solves in place with the last factorisation, one column per right-hand side.
    fn solve_in_place(&mut self, rhs: MatMut<'_, f64>);
}

fn same_pattern(k: &Sparse, m: &Sparse) -> bool {
    k.nrows() == k.ncols()
        && m.nrows() == k.nrows()
        && m.ncols() == k.ncols()
        && k.symbolic().col_ptr() == m.symbolic().col_ptr()
        && k.symbolic().row_idx() == m.symbolic().row_idx()
}

/// Sparse LDLᵀ (no pivoting) of `K - σM` for symmetric `K`, `M`: the standard structural
/// eigen-solver factorisation. Gives the inertia.
pub struct LdltShiftInvert<'a> {
    k: &'a Sparse,
    m: &'a Sparse,
    shifted: Vec<f64>,
    symbolic: SymbolicCholesky<usize>,
    factor_values: Vec<f64>,
    work: MemBuffer,
    par: Par,
}

impl<'a> LdltShiftInvert<'a> {
    pub fn new(k: &'a Sparse, m: &'a Sparse, par: Par) -> Result<Self, FactorError> {
        if !same_pattern(k, m) {
            return Err(FactorError::Pattern);
        }
        let symbolic = factorize_symbolic_cholesky(
            k.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| FactorError::Symbolic(format!("{e:?}")))?;
        let req = symbolic
            .factorize_numeric_ldlt_scratch::<f64>(par, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(8, par));
        Ok(Self {
            k,
            m,
            shifted: k.val().to_vec(),
            factor_values: vec![0.0; symbolic.len_val()],
            work: MemBuffer::new(req),
            symbolic,
            par,
        })
    }

    /// Negative pivots of D: the Sylvester inertia count.
    fn negative_pivots(&self) -> usize {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let l = s.factor();
                let (cp, ri) = (l.col_ptr(), l.row_idx());
                (0..s.nrows())
                    .filter(|&j| {
                        (cp[j]..cp[j + 1])
                            .find(|&p| ri[p] == j)
                            .is_some_and(|p| self.factor_values[p] < 0.0)
                    })
                    .count()
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let f = supernodal::SupernodalLdltRef::new(s, &self.factor_values);
                (0..s.n_supernodes())
                    .map(|i| {
                        let v = f.supernode(i).val();
                        (0..v.ncols()).filter(|&j| v[(j, j)] < 0.0).count()
                    })
                    .sum()
            }
        }
    }
}

impl ShiftInvert for LdltShiftInvert<'_> {
    fn dim(&self) -> usize {
        self.k.nrows()
    }

    fn factor(&mut self, sigma: f64) -> Result<Option<usize>, FactorError> {
        for ((s, &k), &m) in self.shifted.iter_mut().zip(self.k.val()).zip(self.m.val()) {
            *s = k - sigma * m;
        }
        let a = SparseColMatRef::new(self.k.symbolic(), &self.shifted);
        let stack = MemStack::new(&mut self.work);
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.factor_values,
                a,
                Side::Lower,
                LdltRegularization::default(),
                self.par,
                stack,
                Default::default(),
            )
            .map_err(|e| FactorError::Numeric {
                sigma,
                detail: format!("{e:?}"),
            })?;
        if self.factor_values.iter().any(|v| !v.is_finite()) {
            return Err(FactorError::Numeric {
                sigma,
                detail: "non-finite pivot".into(),
            });
        }
        Ok(Some(self.negative_pivots()))
    }

    fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        let cols = rhs.ncols();
        let req = self.symbolic.solve_in_place_scratch::<f64>(cols, self.par);
        if self.work.len() < req.unaligned_bytes_required() + 4096 {
            self.work = MemBuffer::new(req);
        }
        let f = LdltRef::new(&self.symbolic, &self.factor_values);
        f.solve_in_place_with_conj(Conj::No, rhs, self.par, MemStack::new(&mut self.work));
    }
}

/// Sparse LU of `K - σM`: for the indefinite saddle-point systems of the Lagrange coupling,
/// whose zero multiplier block defeats an unpivoted LDLᵀ. No inertia.
pub struct LuShiftInvert<'a> {
    k: &'a Sparse,
    m: &'a Sparse,
    shifted: Vec<f64>,
    symbolic: SymbolicLu<usize>,
    lu: Option<Lu<usize, f64>>,
}

impl<'a> LuShiftInvert<'a> {
    pub fn new(k: &'a Sparse, m: &'a Sparse) -> Result<Self, FactorError> {
        if !same_pattern(k, m) {
            return Err(FactorError::Pattern);
        }
        let symbolic = SymbolicLu::try_new(k.symbolic())
            .map_err(|e| FactorError::Symbolic(format!("{e:?}")))?;
        Ok(Self {
            k,
            m,
            shifted: k.val().to_vec(),
            symbolic,
            lu: None,
        })
    }
}

impl ShiftInvert for LuShiftInvert<'_> {
    fn dim(&self) -> usize {
        self.k.nrows()
    }

    fn factor(&mut self, sigma: f64) -> Result<Option<usize>, FactorError> {
        for ((s, &k), &m) in self.shifted.iter_mut().zip(self.k.val()).zip(self.m.val()) {
            *s = k - sigma * m;
        }
        let a = SparseColMatRef::new(self.k.symbolic(), &self.shifted);
        let lu = Lu::try_new_with_symbolic(self.symbolic.clone(), a).map_err(|e| {
            FactorError::Numeric {
                sigma,
                detail: format!("{e:?}"),
            }
        })?;
        self.lu = Some(lu);
        Ok(None)
    }

    fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        self.lu
            .as_ref()
            .expect("factor() before solve_in_place()")
            .solve_in_place_with_conj(Conj::No, rhs);
    }
}
