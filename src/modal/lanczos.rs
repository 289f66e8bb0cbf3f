//! All eigenpairs of `K x = λ M x` in an interval: block shift-invert Lanczos with full
//! M-orthogonalisation, restarted with locking, over slices of the spectrum whose eigenvalue
//! counts come from the Sylvester inertia of `K - σM`.
//!
//! Why this shape: a single shift converges outward from σ, so eigenvalues far from it come
//! slowly; slicing keeps every slice near its own shift. The inertia tells each slice how
//! many eigenvalues it holds, so none is missed and a multiple one (the y and z planes of a
//! round string) is found in full. Blocks (default 4 vectors) catch multiplicities in one
//! pass; a slice whose basis runs out extends it in place, and locking and restarting catches
//! what is left when the basis can grow no more.
//!
//! Accuracy: one number, [`EigenOptions::tolerance`], the relative residual every pair must
//! reach in the K-space measure. The Lanczos convergence test on the Ritz estimates is
//! derived from it ([`RITZ_PER_RESIDUAL`]) and tightened, a bounded number of times, where a
//! pair passes the Ritz test but not the K-space check; a pair whose residual is at the
//! rounding floor of that measure is accepted at its floor.

use super::shift_invert::{FactorError, ShiftInvert};
use crate::fem::Sparse;
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::Triplet;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, Col, Mat, MatMut, MatRef, Par, Side};

/// Tuning of the solver.
#[derive(Clone, Copy, Debug)]
pub struct EigenOptions {
    /// Vectors per Lanczos block.
    pub block_size: usize,
    /// Accuracy asked of every eigenpair: `‖Kx - λMx‖ / (‖Kx‖ + |λ| ‖Mx‖)` at most this, or
    /// at most the pair's rounding floor where that is higher. The floor matters for the
    /// lowest modes: evaluating `Kx` in floating point mixes stiffnesses 1e11 times the mode's
    /// own (drilling, axial string), so a 40 Hz mode cannot score much under 1e-8 however
    /// exact it is; [`rounding_floor`] estimates that limit for each pair.
    pub tolerance: f64,
    /// Target number of eigenvalues per spectrum slice. Small slices keep the Krylov basis
    /// short: the full reorthogonalisation costs the square of its length, and long bases
    /// (over ~300 vectors on the paper mesh) lose accuracy in a few Ritz vectors that the
    /// Ritz estimate does not see, while one more factorisation costs only ~0.04 s there.
    pub slice_size: usize,
    /// Restarts allowed per slice before giving up.
    pub max_restarts: usize,
    /// Seed of the start vectors (runs are reproducible).
    pub seed: u64,
    /// Slices used when the factorisation gives no inertia (LU on Lagrange systems).
    pub slices_without_inertia: usize,
    /// Last resort: a pair whose Ritz estimate has converged to the tightest Ritz tolerance
    /// the solver tries, but whose residual stays above `tolerance` (more Lanczos vectors
    /// cannot improve it), is accepted below this and reported with its residual.
    pub final_gate: f64,
    pub par: Par,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self {
            block_size: 4,
            tolerance: 1e-7,
            slice_size: 30,
            max_restarts: 8,
            seed: 0x5eed_e7b0,
            slices_without_inertia: 4,
            final_gate: 1e-5,
            par: Par::Seq,
        }
    }
}

/// Ritz tolerance (the shift-inverted residual estimate relative to |θ|) per unit of the
/// requested K-space residual. Purification gains the difference: the K-space residual of a
/// purified pair is well below its Ritz estimate (measured on the paper mesh: a Ritz
/// tolerance of 1e-10 gives K-space residuals at their floor, median 2e-12).
pub const RITZ_PER_RESIDUAL: f64 = 1e-3;

/// Factor of each tightening of the Ritz tolerance when a pair fails the K-space check.
const RITZ_TIGHTEN: f64 = 1e-2;
/// Tightenings allowed per Lanczos run; past them a failing pair is at its Lanczos floor.
const MAX_TIGHTEN: i32 = 2;
/// No Ritz estimate is trusted below this (rounding in the block recurrence).
const MIN_RITZ: f64 = 1e-15;

/// Eigenpairs, ascending, M-orthonormal vectors in columns.
#[derive(Clone, Debug)]
pub struct EigenPairs {
    /// Eigenvalues λ = ω² (rad²/s²).
    pub values: Vec<f64>,
    /// Eigenvectors, `vectors.col(i)` for `values[i]`, with `xᵀ M x = 1`.
    pub vectors: Mat<f64>,
    /// `‖K x - λ M x‖ / (‖K x‖ + |λ| ‖M x‖)` for each pair.
    pub residuals: Vec<f64>,
}

impl EigenPairs {
    /// Frequencies `√λ / 2π` in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.values
            .iter()
            .map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU)
            .collect()
    }

    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// Why the solve failed.
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    #[error(transparent)]
    Factor(#[from] FactorError),
    #[error(
        "eigen-solver did not converge in ({lo:.6e}, {hi:.6e}] rad²/s²: found {found} of {expected} eigenvalues"
    )]
    NotConverged {
        lo: f64,
        hi: f64,
        found: usize,
        expected: usize,
    },
    #[error(
        "{0} eigenvalues lie below the lower bound: the structure has a mechanism or a negative stiffness"
    )]
    BelowRange(usize),
    #[error("bad interval: [{0}, {1}]")]
    Interval(f64, f64),
}

/// Deterministic start vectors (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    fn fill(&mut self, mut m: MatMut<'_, f64>) {
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                m[(i, j)] = self.next();
            }
        }
    }
}

/// Progress callback: `(eigenpairs found so far, total expected if known)`.
pub type Progress<'p> = &'p mut dyn FnMut(usize, Option<usize>);

/// Eigenpairs of `(K, M)` with `lower < λ ≤ upper`. `op` must factorise `K - σM` for the same
/// `K`, `M`.
pub fn eigenpairs_in(
    k: &Sparse,
    m: &Sparse,
    op: &mut dyn ShiftInvert,
    lower: f64,
    upper: f64,
    opts: &EigenOptions,
    progress: Progress<'_>,
) -> Result<EigenPairs, EigenError> {
    if !(lower.is_finite() && upper.is_finite() && upper > lower) {
        return Err(EigenError::Interval(lower, upper));
    }
    let mut solver = SliceSolver {
        k_c: compact(k, |v| v),
        m_c: compact(m, |v| v),
        k_abs: compact(k, f64::abs),
        m_abs: compact(m, f64::abs),
        op,
        carry: Vec::new(),
        opts: *opts,
        rng: Rng(opts.seed),
    };
    let mut found: Vec<Found> = Vec::new();

    let count_lo = solver.op.factor(lower)?;
    let count_hi = solver.op.factor(upper)?;
    match (count_lo, count_hi) {
        (Some(c_lo), Some(c_hi)) => {
            if c_lo > 0 && lower <= 0.0 {
                return Err(EigenError::BelowRange(c_lo));
            }
            progress(0, Some(c_hi - c_lo));
            let mut a = lower;
            let mut ca = c_lo;
            let mut density = None;
            while ca < c_hi {
                let (b, cb) = solver.next_boundary(a, ca, upper, c_hi, density)?;
                let want = cb - ca;
                if a > 0.0 {
                    density = Some(want as f64 / (b.sqrt() - a.sqrt()));
                }
                if want > 0 {
                    let pairs = solver.solve_slice(a, b, Some(want))?;
                    found.extend(pairs);
                    progress(found.len(), Some(c_hi - c_lo));
                }
                a = b;
                ca = cb;
            }
        }
        _ => {
            // No inertia: a few slices of equal width in ω, each closed by the convergence
            // rule (converged Ritz values on both sides of the slice).
            let w_lo = lower.max(0.0).sqrt();
            let w_hi = upper.sqrt();
            let slices = opts.slices_without_inertia.max(1);
            for s in 0..slices {
                let wa = w_lo + (w_hi - w_lo) * s as f64 / slices as f64;
                let wb = w_lo + (w_hi - w_lo) * (s + 1) as f64 / slices as f64;
                let a = if s == 0 { lower } else { wa * wa };
                let pairs = solver.solve_slice(a, wb * wb, None)?;
                found.extend(pairs);
                progress(found.len(), None);
            }
        }
    }
    found.sort_by(|x, y| x.value.total_cmp(&y.value));
    let n = k.nrows();
    let mut vectors = Mat::zeros(n, found.len());
    for (j, f) in found.iter().enumerate() {
        vectors.col_mut(j).copy_from(&f.vector);
    }
    Ok(EigenPairs {
        values: found.iter().map(|f| f.value).collect(),
        residuals: found.iter().map(|f| f.residual).collect(),
        vectors,
    })
}

struct Found {
    value: f64,
    vector: Col<f64>,
    residual: f64,
    /// Residual within the tolerance or the pair's rounding floor.
    passes: bool,
}

struct SliceSolver<'s> {
    /// K and M without the explicit zeros of their shared pattern, for products.
    k_c: Sparse,
    m_c: Sparse,
    /// |K| and |M| entrywise, for the rounding floor of the residual.
    k_abs: Sparse,
    m_abs: Sparse,
    op: &'s mut dyn ShiftInvert,
    /// Pairs found above the last slice solved, offered to the next.
    carry: Vec<Found>,
    opts: EigenOptions,
    rng: Rng,
}

/// Sparse products run sequentially whatever `par` says: they are memory-bound, and on a
/// 2-core machine the threads only cost synchronisation.
fn spmm(a: &Sparse, x: MatRef<'_, f64>, out: MatMut<'_, f64>) {
    sparse_dense_matmul(out, Accum::Replace, a.as_ref(), x, 1.0, Par::Seq);
}

impl SliceSolver<'_> {
    /// Chooses the next slice end `b > a` holding about `slice_size` eigenvalues. `density`
    /// (eigenvalues per rad/s in the last slice) gives a first guess, usually right: every
    /// count is a factorisation.
    fn next_boundary(
        &mut self,
        a: f64,
        ca: usize,
        upper: f64,
        c_hi: usize,
        density: Option<f64>,
    ) -> Result<(f64, usize), EigenError> {
        let first = a <= 0.0;
        // The first slice is solved about σ ≈ 0 and kept small: its top modes are interior
        // to the shift-inverted spectrum there and converge slowly.
        let want = if first {
            (self.opts.slice_size / 4).max(1)
        } else {
            self.opts.slice_size.max(1)
        };
        let wa = a.max(0.0).sqrt();
        let wu = upper.sqrt();
        // Later slices span at most half an octave (λ doubles), so the shift-inverted
        // spectrum of their edge modes is not crowded: a wide slice resolves them poorly and
        // needs long Krylov bases; narrow ones cost only a cheap extra factorisation.
        let w_cap = if first {
            wu
        } else {
            (std::f64::consts::SQRT_2 * wa).min(wu)
        };
        if let Some(d) = density.filter(|d| !first && *d > 0.0) {
            let wg = wa + want as f64 / d;
            if wg < w_cap {
                let cg = self.count(wg * wg)?;
                let got = cg - ca;
                if got * 2 <= want * 3 && got * 2 >= want {
                    return Ok((wg * wg, cg));
                }
            }
        }
        let c_cap = if w_cap >= wu {
            c_hi
        } else {
            self.count(w_cap * w_cap)?
        };
        if (c_cap - ca) * 2 <= want * 3 {
            return Ok((w_cap * w_cap, c_cap));
        }
        // Too many below the cap: interpolate in ω (strings spread evenly in ω), then
        // correct with the inertia.
        let mut frac = want as f64 / (c_cap - ca) as f64;
        let mut best = (w_cap * w_cap, c_cap);
        for _ in 0..6 {
            let wb = wa + (w_cap - wa) * frac;
            let b = wb * wb;
            let cb = self.count(b)?;
            let got = cb - ca;
            if got > 0 {
                best = (b, cb);
            }
            if got * 2 > want * 3 {
                frac *= 0.6 * want as f64 / got as f64;
            } else if got * 2 < want {
                frac = (frac * 1.6 * want as f64 / got.max(1) as f64).min(1.0);
            } else {
                break;
            }
        }
        Ok(best)
    }

    /// Number of eigenvalues below `x` (Sylvester inertia of `K - xM`).
    fn count(&mut self, x: f64) -> Result<usize, EigenError> {
        Ok(self
            .op
            .factor(x)?
            .expect("inertia is available on this path"))
    }

    /// Finds the eigenpairs in `(a, b]`: exactly `expected` of them when the count is known,
    /// else those the convergence rule vouches for.
    fn solve_slice(
        &mut self,
        a: f64,
        b: f64,
        expected: Option<usize>,
    ) -> Result<Vec<Found>, EigenError> {
        let n = self.op.dim();
        let bs = self.opts.block_size.clamp(1, n);
        // First slice about σ = a (≈ 0): relative gaps in θ = 1/(λ - σ) are then the modes'
        // own relative gaps. Later slices (half an octave at most) about their middle in λ.
        let mut sigma = if a <= 0.0 { a } else { 0.5 * (a + b) };
        // A shift on top of an eigenvalue makes the factor singular: nudge it.
        let mut tries = 0;
        while self.op.factor(sigma).is_err() {
            tries += 1;
            if tries > 4 {
                self.op.factor(sigma)?;
            }
            sigma *= 1.0 + 1e-4 * tries as f64;
        }

        let target = expected.unwrap_or(self.opts.slice_size);
        // Three times the count plus a margin; a slice whose modes need more (three modes may
        // need a hundred vectors to separate from their neighbours) extends its basis.
        let basis_cap = n.saturating_sub(bs).max(bs);
        // Pairs the last slice found above its end start this one locked: modes just past a
        // slice's end converge about as early as those inside it, and would otherwise be
        // paid for twice. Without the inertia's count nothing is carried.
        let carried = std::mem::take(&mut self.carry);
        let mut locked: Vec<Found> = match expected {
            Some(e) => {
                let mut c: Vec<Found> = carried
                    .into_iter()
                    .filter(|f| f.value > a && f.value <= b)
                    .collect();
                c.truncate(e);
                c
            }
            None => Vec::new(),
        };
        if expected.is_some_and(|e| locked.len() >= e) {
            return Ok(locked);
        }
        let max_basis =
            (3 * target.saturating_sub(locked.len()) + 10 * bs).clamp(4 * bs, basis_cap);
        let spill = if expected.is_some() {
            b + (b - a.max(0.0))
        } else {
            b
        };
        let (mut locked_x, mut locked_mx) = self.locked_basis(&locked);

        for _restart in 0..=self.opts.max_restarts {
            let outcome = self.lanczos_run(
                Window { sigma, a, b, spill },
                expected,
                &locked,
                &locked_x,
                &locked_mx,
                max_basis,
                bs,
            )?;
            locked.extend(outcome.converged);
            self.carry.extend(outcome.spill);
            if outcome.done {
                return Ok(locked);
            }
            // Pairs at their Lanczos floor: more vectors would not improve them. Accept them
            // below the final gate (their residuals are reported with them).
            let mut stuck = outcome.stuck;
            stuck.sort_by(|x, y| x.residual.total_cmp(&y.residual));
            let room = expected.map_or(usize::MAX, |e| e.saturating_sub(locked.len()));
            locked.extend(
                stuck
                    .into_iter()
                    .filter(|f| f.residual <= self.opts.final_gate)
                    .take(room),
            );
            if expected.is_some_and(|e| locked.len() >= e) {
                return Ok(locked);
            }
            // The basis could grow no further: restart the missing ones off the locked.
            (locked_x, locked_mx) = self.locked_basis(&locked);
            self.carry.clear();
        }
        Err(EigenError::NotConverged {
            lo: a,
            hi: b,
            found: locked.len(),
            expected: expected.unwrap_or(locked.len()),
        })
    }

    /// The locked vectors as columns, and M times them.
    fn locked_basis(&self, locked: &[Found]) -> (Mat<f64>, Mat<f64>) {
        let n = self.op.dim();
        let mut x = Mat::zeros(n, locked.len());
        for (j, f) in locked.iter().enumerate() {
            x.col_mut(j).copy_from(&f.vector);
        }
        let mut mx = Mat::zeros(n, locked.len());
        spmm(&self.m_c, x.as_ref(), mx.as_mut());
        (x, mx)
    }

    /// Recomputes `mw = M w` for one column and returns the M-norm of `w`.
    fn refresh_m_norm(&self, w: faer::ColRef<'_, f64>, mut mw: faer::ColMut<'_, f64>) -> f64 {
        spmm(&self.m_c, w.as_mat(), mw.rb_mut().as_mat_mut());
        (w.transpose() * mw.rb()).max(0.0).sqrt()
    }

    /// Subtracts the components of `w` along `basis` in the M inner product (`mbasis = M·basis`).
    fn project_out(&self, mut w: MatMut<'_, f64>, basis: MatRef<'_, f64>, mbasis: MatRef<'_, f64>) {
        if basis.ncols() == 0 {
            return;
        }
        let c = mbasis.transpose() * w.rb();
        matmul(
            w.rb_mut(),
            Accum::Add,
            basis,
            c.as_ref(),
            -1.0,
            self.opts.par,
        );
    }

    /// M-orthonormalises the block `w` in place (already projected off the basis), writes
    /// `M w` into `mw`, and returns `R` with `w_in = w_out R` on the part that was kept.
    /// One sparse product for the block; Gram-Schmidt twice within it, carrying `M w` along.
    fn orthonormalize_block(
        &mut self,
        mut w: MatMut<'_, f64>,
        mut mw: MatMut<'_, f64>,
        basis: MatRef<'_, f64>,
        mbasis: MatRef<'_, f64>,
        locked_x: &Mat<f64>,
        locked_mx: &Mat<f64>,
    ) -> Mat<f64> {
        let bs = w.ncols();
        let mut r = Mat::<f64>::zeros(bs, bs);
        spmm(&self.m_c, w.rb(), mw.rb_mut());
        for c in 0..bs {
            let norm_in = (w.rb().col(c).transpose() * mw.rb().col(c)).max(0.0).sqrt();
            for _pass in 0..2 {
                for p in 0..c {
                    let coef = mw.rb().col(p).transpose() * w.rb().col(c);
                    r[(p, c)] += coef;
                    let (wp, mp) = (w.rb().col(p).to_owned(), mw.rb().col(p).to_owned());
                    let mut wc = w.rb_mut().col_mut(c);
                    wc -= coef * &wp;
                    let mut mc = mw.rb_mut().col_mut(c);
                    mc -= coef * &mp;
                }
            }
            // Refresh M w where cancellation may have eaten its accuracy.
            let mut nrm = (w.rb().col(c).transpose() * mw.rb().col(c)).max(0.0).sqrt();
            if nrm < 1e-3 * norm_in {
                nrm = self.refresh_m_norm(w.rb().col(c), mw.rb_mut().col_mut(c));
            }
            if nrm.is_nan() || nrm <= 1e-10 * norm_in || nrm == 0.0 {
                // Deflation: the Krylov space is exhausted in this direction; carry on with
                // a fresh random direction orthogonal to everything so far.
                r[(c, c)] = 0.0;
                self.rng.fill(w.rb_mut().col_mut(c).as_mat_mut());
                for _pass in 0..2 {
                    self.project_out(w.rb_mut().col_mut(c).as_mat_mut(), basis, mbasis);
                    self.project_out(
                        w.rb_mut().col_mut(c).as_mat_mut(),
                        locked_x.as_ref(),
                        locked_mx.as_ref(),
                    );
                    let (done_w, mut rest) = w.rb_mut().split_at_col_mut(c);
                    self.project_out(
                        rest.rb_mut().col_mut(0).as_mat_mut(),
                        done_w.rb(),
                        mw.rb().subcols(0, c),
                    );
                }
                nrm = self.refresh_m_norm(w.rb().col(c), mw.rb_mut().col_mut(c));
            } else {
                r[(c, c)] = nrm;
            }
            let inv = 1.0 / nrm;
            let mut wc = w.rb_mut().col_mut(c);
            wc *= inv;
            let mut mc = mw.rb_mut().col_mut(c);
            mc *= inv;
        }
        r
    }

    /// One Lanczos run about `window.sigma`, extending its basis in place when it fills
    /// before the slice has converged, until the basis can grow no further.
    #[allow(clippy::too_many_arguments)]
    fn lanczos_run(
        &mut self,
        window: Window,
        expected: Option<usize>,
        locked: &[Found],
        locked_x: &Mat<f64>,
        locked_mx: &Mat<f64>,
        max_basis: usize,
        bs: usize,
    ) -> Result<RunOutcome, EigenError> {
        let Window { a, b, .. } = window;
        let n = self.op.dim();
        let par = self.opts.par;
        let basis_cap = n.saturating_sub(bs).max(bs);
        let mut max_basis = max_basis.min(basis_cap);
        let mut cap = max_basis + bs;
        let mut q = Mat::<f64>::zeros(n, cap);
        let mut p = Mat::<f64>::zeros(n, cap);
        let mut h = Mat::<f64>::zeros(cap, cap);

        // Start block: random, filtered once through the operator so it lies in the range
        // of (K - σM)⁻¹ M (this also removes Lagrange-multiplier and massless components).
        let mut w = Mat::<f64>::zeros(n, bs);
        self.rng.fill(w.as_mut());
        let mut mw = Mat::<f64>::zeros(n, bs);
        spmm(&self.m_c, w.as_ref(), mw.as_mut());
        w.copy_from(&mw);
        self.op.solve_in_place(w.as_mut());
        for _ in 0..2 {
            self.project_out(w.as_mut(), locked_x.as_ref(), locked_mx.as_ref());
        }
        let empty = Mat::<f64>::zeros(n, 0);
        self.orthonormalize_block(
            w.as_mut(),
            mw.as_mut(),
            empty.as_ref(),
            empty.as_ref(),
            locked_x,
            locked_mx,
        );
        q.subcols_mut(0, bs).copy_from(&w);
        p.subcols_mut(0, bs).copy_from(&mw);

        let need = expected
            .map(|e| e.saturating_sub(locked.len()))
            .unwrap_or(1);
        // Rayleigh-Ritz costs O(m³): check for convergence on a geometric schedule.
        let mut next_check = need + bs;
        let ritz_start = self.ritz_tolerance();
        let ritz_floor = (ritz_start * RITZ_TIGHTEN.powi(MAX_TIGHTEN)).max(MIN_RITZ);
        let mut tolerance = ritz_start;
        let mut j = 0;
        loop {
            let m_now = (j + 1) * bs;
            let cols = j * bs;
            w.copy_from(p.subcols(cols, bs));
            self.op.solve_in_place(w.as_mut());
            let mut hc = p.subcols(0, m_now).transpose() * &w;
            matmul(
                w.as_mut(),
                Accum::Add,
                q.subcols(0, m_now),
                hc.as_ref(),
                -1.0,
                par,
            );
            // Full reorthogonalisation (classical Gram-Schmidt twice): rounding makes Lanczos
            // vectors lose orthogonality exactly where Ritz values converge. The second
            // pass's coefficients belong to the projected operator too; leaving them out
            // would make the residual estimates below lie at the 1e-8 level.
            self.project_out(w.as_mut(), locked_x.as_ref(), locked_mx.as_ref());
            let c2 = p.subcols(0, m_now).transpose() * &w;
            matmul(
                w.as_mut(),
                Accum::Add,
                q.subcols(0, m_now),
                c2.as_ref(),
                -1.0,
                par,
            );
            hc += &c2;
            h.submatrix_mut(0, cols, m_now, bs).copy_from(&hc);
            h.submatrix_mut(cols, 0, bs, m_now)
                .copy_from(hc.transpose());
            let r = self.orthonormalize_block(
                w.as_mut(),
                mw.as_mut(),
                q.subcols(0, m_now),
                p.subcols(0, m_now),
                locked_x,
                locked_mx,
            );

            let full = m_now + bs > max_basis;
            if m_now >= next_check || full {
                next_check = m_now + (2 * bs).max(m_now / 12);
                let rr =
                    self.rayleigh_ritz(h.submatrix(0, 0, m_now, m_now), &r, window, bs, tolerance);
                let in_slice_conv = rr.iter().filter(|x| x.in_slice && x.converged).count();
                let in_slice = rr.iter().filter(|x| x.in_slice).count();
                let done = match expected {
                    Some(e) => locked.len() + in_slice_conv >= e,
                    None => {
                        let below = a <= 0.0 || rr.iter().any(|x| x.converged && x.lambda <= a);
                        let above = rr.iter().any(|x| x.converged && x.lambda > b);
                        in_slice_conv == in_slice && below && above
                    }
                };
                let can_grow = max_basis < basis_cap;
                if done || (full && !can_grow) {
                    let (converged, spill) = self.purify_converged(
                        &rr,
                        q.subcols(0, m_now),
                        window,
                        locked_x,
                        locked_mx,
                    );
                    let all_pass = converged.iter().all(|f| f.passes);
                    // The Ritz estimate bounds the shift-inverted residual; the eigenpair must
                    // also pass in K-space. Where it does not, iterate to a tighter Ritz
                    // tolerance, a bounded number of times: past that the failing pairs are
                    // at their Lanczos floor and go back to the caller as stuck.
                    let tighten = done && !all_pass && tolerance > ritz_floor;
                    if !tighten {
                        let (passed, stuck): (Vec<Found>, Vec<Found>) =
                            converged.into_iter().partition(|f| f.passes);
                        let mut converged = passed;
                        if let Some(e) = expected
                            && locked.len() + converged.len() > e
                        {
                            // More converged than the inertia allows: keep the best `e`.
                            converged.sort_by(|x, y| x.residual.total_cmp(&y.residual));
                            converged.truncate(e - locked.len());
                        }
                        return Ok(RunOutcome {
                            converged,
                            spill,
                            // Past the last tightening these are at their floor; with the
                            // basis exhausted first they may still improve on a restart.
                            stuck: if tolerance <= ritz_floor {
                                stuck
                            } else {
                                Vec::new()
                            },
                            done: done && all_pass,
                        });
                    }
                    tolerance = (tolerance * RITZ_TIGHTEN).max(ritz_floor);
                    next_check = m_now + bs;
                }
                if full && can_grow {
                    // Extend in place: the last few modes of a slice usually need only a few
                    // more blocks, far cheaper than a restart that rebuilds the whole basis.
                    max_basis = (max_basis + (max_basis / 4).max(2 * bs)).min(basis_cap);
                    cap = max_basis + bs;
                    q.resize_with(n, cap, |_, _| 0.0);
                    p.resize_with(n, cap, |_, _| 0.0);
                    h.resize_with(cap, cap, |_, _| 0.0);
                }
            }
            q.subcols_mut(m_now, bs).copy_from(&w);
            p.subcols_mut(m_now, bs).copy_from(&mw);
            j += 1;
        }
    }

    fn rayleigh_ritz(
        &self,
        h: MatRef<'_, f64>,
        r: &Mat<f64>,
        window: Window,
        bs: usize,
        tolerance: f64,
    ) -> Vec<Ritz> {
        let Window { sigma, a, b, .. } = window;
        let m = h.nrows();
        let mut sym = h.to_owned();
        symmetrize(&mut sym);
        let Ok(evd) = sym.self_adjoint_eigen(Side::Lower) else {
            return Vec::new();
        };
        let s = evd.S();
        let u = evd.U();
        let mut out = Vec::with_capacity(m);
        for i in 0..m {
            let theta = s[i];
            if theta == 0.0 {
                continue;
            }
            let lambda = sigma + 1.0 / theta;
            let last = u.col(i).subrows(m - bs, bs);
            let est = (r * last).norm_l2();
            out.push(Ritz {
                lambda,
                in_slice: lambda > a && lambda <= b,
                converged: est <= tolerance * theta.abs(),
                coords: u.col(i).to_owned(),
            });
        }
        out
    }

    /// The Ritz tolerance the requested residual asks for.
    fn ritz_tolerance(&self) -> f64 {
        (self.opts.tolerance * RITZ_PER_RESIDUAL).max(MIN_RITZ)
    }

    /// Purified eigenpairs from the Ritz pairs the estimate calls converged: those in the
    /// slice, and apart those in `(b, spill]` that pass (for the next slice).
    fn purify_converged(
        &mut self,
        rr: &[Ritz],
        q: MatRef<'_, f64>,
        window: Window,
        locked_x: &Mat<f64>,
        locked_mx: &Mat<f64>,
    ) -> (Vec<Found>, Vec<Found>) {
        let Window { b, spill, .. } = window;
        let picked: Vec<&Ritz> = rr
            .iter()
            .filter(|x| x.converged && (x.in_slice || (x.lambda > b && x.lambda <= spill)))
            .collect();
        let mut coords = Mat::<f64>::zeros(q.ncols(), picked.len());
        for (c, x) in picked.iter().enumerate() {
            coords.col_mut(c).copy_from(&x.coords);
        }
        let ritz = q * &coords;
        let (inside, above): (Vec<Found>, Vec<Found>) = self
            .purify(ritz, locked_x, locked_mx)
            .into_iter()
            .partition(|f| f.value <= b);
        (inside, above.into_iter().filter(|f| f.passes).collect())
    }

    /// Purifies converged Ritz vectors (Ericsson & Ruhe 1980): one more application of
    /// `(K - σM)⁻¹ M` strips the components along stiff, high-frequency directions that the
    /// shift-inverted residual does not see, then a Rayleigh-Ritz on the purified block gives
    /// M-orthonormal vectors and Rayleigh-quotient eigenvalues, each checked in K-space.
    fn purify(&mut self, x: Mat<f64>, locked_x: &Mat<f64>, locked_mx: &Mat<f64>) -> Vec<Found> {
        let (n, k) = (x.nrows(), x.ncols());
        if k == 0 {
            return Vec::new();
        }
        let mut y = Mat::<f64>::zeros(n, k);
        spmm(&self.m_c, x.as_ref(), y.as_mut());
        self.op.solve_in_place(y.as_mut());
        // Purifying grows any error along eigenvectors nearer σ, which include those already
        // locked in this slice: keep clear of them.
        for _ in 0..2 {
            self.project_out(y.as_mut(), locked_x.as_ref(), locked_mx.as_ref());
        }
        let mut my = Mat::<f64>::zeros(n, k);
        spmm(&self.m_c, y.as_ref(), my.as_mut());
        // Unit M-norm columns first: y = θ x spans the orders of magnitude of θ = 1/(λ - σ),
        // which would make the Gram matrix below needlessly ill-conditioned.
        for c in 0..k {
            let norm = (y.col(c).transpose() * my.col(c))
                .max(f64::MIN_POSITIVE)
                .sqrt();
            let inv = 1.0 / norm;
            let mut yc = y.col_mut(c);
            yc *= inv;
            let mut mc = my.col_mut(c);
            mc *= inv;
        }
        let mut ky = Mat::<f64>::zeros(n, k);
        spmm(&self.k_c, y.as_ref(), ky.as_mut());
        let g = y.transpose() * &my;
        let h = y.transpose() * &ky;
        // G^{-1/2} from G's eigen-decomposition (G is near the identity after scaling).
        let Ok(ge) = g.self_adjoint_eigen(Side::Lower) else {
            return Vec::new();
        };
        let mut g_isqrt = ge.U().to_owned();
        for c in 0..k {
            let d = ge.S()[c];
            let scale = if d > 0.0 { 1.0 / d.sqrt() } else { 0.0 };
            let mut col = g_isqrt.col_mut(c);
            col *= scale;
        }
        let g_isqrt = &g_isqrt * ge.U().transpose();
        let mut c = &g_isqrt * &h * &g_isqrt;
        symmetrize(&mut c);
        let Ok(ce) = c.self_adjoint_eigen(Side::Lower) else {
            return Vec::new();
        };
        let vectors = &y * (&g_isqrt * ce.U());
        let values: Vec<f64> = (0..k).map(|i| ce.S()[i]).collect();
        let residuals = self.residuals(vectors.as_ref(), &values);
        // The rounding floor only for those the tolerance alone would reject.
        let failing: Vec<usize> = (0..k)
            .filter(|&i| residuals[i] > self.opts.tolerance)
            .collect();
        let mut floors = vec![0.0; k];
        if !failing.is_empty() {
            let mut xf = Mat::<f64>::zeros(n, failing.len());
            for (c, &i) in failing.iter().enumerate() {
                xf.col_mut(c).copy_from(vectors.col(i));
            }
            let lf: Vec<f64> = failing.iter().map(|&i| values[i]).collect();
            for (c, f) in self
                .rounding_floors(xf.as_ref(), &lf)
                .into_iter()
                .enumerate()
            {
                floors[failing[c]] = f;
            }
        }
        (0..k)
            .map(|i| Found {
                value: values[i],
                vector: vectors.col(i).to_owned(),
                residual: residuals[i],
                passes: residuals[i] <= self.opts.tolerance.max(floors[i]),
            })
            .collect()
    }

    /// `‖Kx - λMx‖ / (‖Kx‖ + |λ| ‖Mx‖)` for each column.
    fn residuals(&self, x: MatRef<'_, f64>, lambda: &[f64]) -> Vec<f64> {
        let (n, k) = (x.nrows(), x.ncols());
        let mut kx = Mat::<f64>::zeros(n, k);
        let mut mx = Mat::<f64>::zeros(n, k);
        spmm(&self.k_c, x, kx.as_mut());
        spmm(&self.m_c, x, mx.as_mut());
        (0..k)
            .map(|c| {
                let l = lambda[c];
                let num = (kx.col(c) - l * mx.col(c)).norm_l2();
                num / (kx.col(c).norm_l2() + l.abs() * mx.col(c).norm_l2()).max(f64::MIN_POSITIVE)
            })
            .collect()
    }

    /// See [`rounding_floor`].
    fn rounding_floors(&self, x: MatRef<'_, f64>, lambda: &[f64]) -> Vec<f64> {
        let (n, k) = (x.nrows(), x.ncols());
        let xa = Mat::<f64>::from_fn(n, k, |i, j| x[(i, j)].abs());
        let mut kx = Mat::<f64>::zeros(n, k);
        let mut mx = Mat::<f64>::zeros(n, k);
        let mut kax = Mat::<f64>::zeros(n, k);
        let mut max = Mat::<f64>::zeros(n, k);
        spmm(&self.k_c, x, kx.as_mut());
        spmm(&self.m_c, x, mx.as_mut());
        spmm(&self.k_abs, xa.as_ref(), kax.as_mut());
        spmm(&self.m_abs, xa.as_ref(), max.as_mut());
        (0..k)
            .map(|c| {
                let l = lambda[c].abs();
                rounding_floor(
                    (kax.col(c) + l * max.col(c)).norm_l2(),
                    kx.col(c).norm_l2() + l * mx.col(c).norm_l2(),
                )
            })
            .collect()
    }
}

/// The rounding floor of the residual measure `‖Kx - λMx‖ / (‖Kx‖ + |λ| ‖Mx‖)`: evaluating
/// `Kx - λMx` in floating point errs by up to about `ε ‖|K||x| + |λ||M||x|‖` (and storing `x`
/// itself to `ε` relative costs as much), so no pair can be shown to score below
/// `ε ‖|K||x| + |λ||M||x|‖ / (‖Kx‖ + |λ| ‖Mx‖)`. `abs_norm` is the numerator's norm, `norm`
/// the denominator.
pub fn rounding_floor(abs_norm: f64, norm: f64) -> f64 {
    f64::EPSILON * abs_norm / norm.max(f64::MIN_POSITIVE)
}

/// `a` without its explicit zeros, for products (the shared pattern of K and M stores many).
fn compact(a: &Sparse, f: impl Fn(f64) -> f64) -> Sparse {
    let mut t = Vec::with_capacity(a.val().len());
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            if v[p] != 0.0 {
                t.push(Triplet::new(ri[p], j, f(v[p])));
            }
        }
    }
    Sparse::try_new_from_triplets(a.nrows(), a.ncols(), &t).expect("entries of a valid matrix")
}

/// Replaces a nearly symmetric matrix by its symmetric part: rounding in products of
/// M-orthonormal bases leaves a tiny skew part that a symmetric eigen-solver must not see.
fn symmetrize(a: &mut Mat<f64>) {
    for i in 0..a.nrows() {
        for j in 0..i {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}

/// The shift and the slice `(a, b]` a Lanczos run works on.
#[derive(Clone, Copy)]
struct Window {
    sigma: f64,
    a: f64,
    b: f64,
    /// Converged pairs in `(b, spill]` are kept for the next slice.
    spill: f64,
}

struct Ritz {
    lambda: f64,
    in_slice: bool,
    converged: bool,
    coords: Col<f64>,
}

struct RunOutcome {
    converged: Vec<Found>,
    /// Passed pairs above the slice, for the next one.
    spill: Vec<Found>,
    /// Converged to the tightest Ritz tolerance but above the K-space gate: at their floor.
    stuck: Vec<Found>,
    done: bool,
}
