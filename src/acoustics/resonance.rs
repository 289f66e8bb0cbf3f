//! The air's own resonances around a thin obstacle: the complex wavenumbers where the
//! hypersingular operator `W(k)` is singular, found by Beyn's contour-integral method
//! (Linear Algebra Appl. 436, 2012). For a closed thin shell they are the air inside it
//! (real: its Neumann modes radiate nothing through the shell); for an open tube, its
//! quarter-wave series, damped by what the open end radiates (`Im k > 0` with `e^{jωt}`).

use super::band::{BandError, BandOperator};
use super::hypersingular;
use super::space::LinearSpace;
use super::symmetry::SymmetricLu;
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

/// One resonance: its wavenumber and the jump of the potential it carries (unit norm).
#[derive(Clone, Debug)]
pub struct Resonance {
    pub wavenumber: c64,
    pub jump: Vec<c64>,
    /// `‖W(k) μ‖ / ‖W(k)‖ ‖μ‖` at the resonance: how singular `W` is there.
    pub residual: f64,
    /// `μᵀ W'(k_p) μ`: with it, near the resonance `W(k)⁻¹ ≈ μ μᵀ / (c (k − k_p))` plus a
    /// part that is smooth in k (`W` is complex symmetric, so its left null vector is `μ`).
    pub normalisation: c64,
}

impl Resonance {
    /// The resonance's part of `W(k)⁻¹ b`: `μ (μᵀ b) / (c (k − k_p))`.
    pub fn pole_part(&self, k: c64, b: &[c64]) -> Vec<c64> {
        let projection: c64 = self.jump.iter().zip(b).map(|(m, b)| m * b).sum();
        let scale = projection / (self.normalisation * (k - self.wavenumber));
        self.jump.iter().map(|m| m * scale).collect()
    }
}

/// `μᵀ W'(k) μ` by a central difference of the operator.
fn normalisation(w: &Operator<'_>, k: c64, jump: &[c64]) -> Result<c64, ResonanceError> {
    let h = 1e-4 * k.norm();
    let mu = Mat::<c64>::from_fn(jump.len(), 1, |r, _| jump[r]);
    let quadratic = |kk: c64| -> Result<c64, ResonanceError> {
        let wm = &w(kk)? * &mu;
        Ok((0..jump.len()).map(|r| jump[r] * wm[(r, 0)]).sum())
    };
    Ok((quadratic(k + h)? - quadratic(k - h)?) / (2.0 * h))
}

/// `W` at a complex wavenumber: assembled, or interpolated from a band's operator.
type Operator<'a> = dyn Fn(c64) -> Result<Mat<c64>, ResonanceError> + 'a;

/// `W(k)⁻¹ V` at a complex wavenumber.
type Solver<'a> = dyn Fn(c64, &Mat<c64>) -> Result<Mat<c64>, ResonanceError> + 'a;

/// Why the search failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResonanceError {
    #[error("bad contour: {0}")]
    Contour(String),
    #[error("the contour's moments did not decompose ({0})")]
    Decomposition(&'static str),
    #[error("the operator: {0}")]
    Operator(#[from] BandError),
}

/// A circle in the complex k-plane and how finely to integrate over it.
#[derive(Clone, Copy, Debug)]
pub struct Contour {
    pub centre: c64,
    /// Radius (rad/m).
    pub radius: f64,
    /// Trapezoidal nodes on the circle: the error falls geometrically with their number.
    pub nodes: usize,
    /// Random probe columns: at least the number of resonances inside, with room to spare.
    pub probes: usize,
}

/// A deterministic pseudo-random probe matrix (a 64-bit LCG), so runs repeat.
fn probes(rows: usize, cols: usize) -> Mat<c64> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    Mat::from_fn(rows, cols, |_, _| c64::new(next(), next()))
}

/// Every resonance inside the contour, `W` assembled at each node.
pub fn resonances(
    space: &LinearSpace,
    contour: &Contour,
) -> Result<Vec<Resonance>, ResonanceError> {
    let assemble = |k: c64| Ok(hypersingular::assemble_complex(space, k));
    let solve = |k: c64, v: &Mat<c64>| {
        Ok(hypersingular::assemble_complex(space, k)
            .partial_piv_lu()
            .solve(v))
    };
    resonances_of(space.dofs(), &assemble, &solve, contour)
}

/// Every resonance inside the contour, `W` interpolated from `operator` (the contour within
/// its reach, [`BandOperator::holds_complex`]): a factorisation a node, no assembly.
pub fn resonances_in_band(
    operator: &BandOperator,
    contour: &Contour,
) -> Result<Vec<Resonance>, ResonanceError> {
    let symmetry = operator.symmetry();
    let interpolate = |k: c64| Ok(operator.at_complex(k)?);
    // The contour's solves block by block of the surface's mirrors: a quarter of the
    // unknowns a block under two mirrors, a sixteenth of the whole LU's work.
    let solve = |k: c64, v: &Mat<c64>| {
        let lu = SymmetricLu::new(symmetry.clone(), &operator.folded_complex(k)?);
        Ok(lu.solve(v.as_ref()))
    };
    resonances_of(symmetry.dofs(), &interpolate, &solve, contour)
}

/// Every resonance inside the contour, of the operator `w` on `n` unknowns.
fn resonances_of(
    n: usize,
    w: &Operator<'_>,
    solve: &Solver<'_>,
    contour: &Contour,
) -> Result<Vec<Resonance>, ResonanceError> {
    let Contour {
        centre,
        radius,
        nodes,
        probes: l,
    } = *contour;
    if !(radius > 0.0 && radius.is_finite()) || nodes < 4 || l == 0 || l > n {
        return Err(ResonanceError::Contour(format!(
            "radius {radius}, {nodes} nodes, {l} probes for {n} unknowns"
        )));
    }
    let v = probes(n, l);
    let mut a0 = Mat::<c64>::zeros(n, l);
    let mut a1 = Mat::<c64>::zeros(n, l);
    for j in 0..nodes {
        let theta = std::f64::consts::TAU * (j as f64 + 0.5) / nodes as f64;
        let step = c64::new(theta.cos(), theta.sin()) * radius;
        let k = centre + step;
        let x = solve(k, &v)?;
        // (1/2πi) ∮ f dk by the trapezoidal rule: Σ f(k_j) (k_j − c) / N.
        let w = step / nodes as f64;
        for c in 0..l {
            for r in 0..n {
                let xv = x[(r, c)] * w;
                a0[(r, c)] += xv;
                a1[(r, c)] += xv * k;
            }
        }
    }
    if !a0
        .col_iter()
        .all(|c| c.iter().all(|v| v.re.is_finite() && v.im.is_finite()))
    {
        return Err(ResonanceError::Decomposition("the moments are not finite"));
    }
    let svd = a0
        .thin_svd()
        .map_err(|_| ResonanceError::Decomposition("SVD"))?;
    let s: Vec<f64> = (0..l).map(|i| svd.S()[i].re).collect();
    let largest = s.iter().copied().fold(0.0, f64::max);
    // Singular values of the resonances inside stand far above the quadrature's noise.
    let rank = s.iter().filter(|&&x| x > 1e-8 * largest).count();
    if rank == 0 {
        return Ok(Vec::new());
    }
    let u0 = svd.U().subcols(0, rank).to_owned();
    let w0 = svd.V().subcols(0, rank).to_owned();
    let inv_s = Mat::<c64>::from_fn(rank, rank, |r, c| {
        if r == c {
            c64::new(1.0 / s[r], 0.0)
        } else {
            c64::new(0.0, 0.0)
        }
    });
    let b = u0.adjoint() * &a1 * &w0 * &inv_s;
    let evd = b
        .eigen()
        .map_err(|_| ResonanceError::Decomposition("eigen"))?;
    let mut out = Vec::new();
    for p in 0..rank {
        let k = evd.S()[p];
        if (k - centre).norm() > radius {
            continue;
        }
        let y = u0.as_ref() * evd.U().col(p);
        let norm = y.norm_l2();
        let jump: Vec<c64> = (0..n).map(|r| y[r] / norm).collect();
        let at = w(k)?;
        let mu = Mat::<c64>::from_fn(n, 1, |r, _| jump[r]);
        let residual = (&at * &mu).norm_l2() / at.norm_l2();
        let normalisation = normalisation(w, k, &jump)?;
        out.push(Resonance {
            wavenumber: k,
            jump,
            residual,
            normalisation,
        });
    }
    out.sort_by(|a, b| a.wavenumber.re.total_cmp(&b.wavenumber.re));
    Ok(out)
}
