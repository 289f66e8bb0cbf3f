//! The air as states of its own: the air's load on the body's modes, `Z(ω)`, as a rational
//! function whose poles are the air's own resonances (the structure held still), realised as
//! a linear system the engine can diagonalise.
//!
//! The real modes of the body in air (`modal::air`) hold the air's added mass at each mode's
//! own frequency. Across the tube's resonance the added mass swings from positive to negative,
//! so modes taken one frequency at a time do not sum to the right compliance elsewhere: their
//! static sum at the bridge stands 25% above the structure's. Here the load is a passive
//! second-order system instead,
//!
//! `Z(s) = s E + Σ_k s c_k c_kᵀ (g_k s + w_k²) / (s² + g_k s + w_k²)`,
//!
//! `w_k` and `g_k` (rad/s) each air resonance's frequency and half-power width, `c_k` its
//! coupling to the modes (rank one, as a resonance seen from the structure is: given, from
//! the BEM's own residue, by `modal::air_states`), `E` the added mass above every resonance
//! (`E + Σ c cᵀ` the added mass at rest). It is exactly the load of an air coordinate `η` per
//! resonance, mass-coupled to the modes `q`:
//!
//! `(I + E + C Cᵀ) q̈ + C η̈ + Ω² q = f`, `Cᵀ q̈ + η̈ + G η̇ + W² η = 0`,
//!
//! whose stiffness is the structure's and the air's own: the static compliance is exactly the
//! structure's, whatever the fit. Beside the resonances the surface radiates as a smooth
//! resistance, `R(ω) = R₂ ω² + R₄ ω⁴` (a compact source's monopole and dipole orders), a
//! viscous damping at each mode's frequency. What the coordinates leave of the load is fitted
//! by `E` and `R`: `Z / ω` at the sweep's frequencies, its imaginary and real parts together,
//! by least squares with each matrix positive semi-definite (one small design for every
//! element).

use super::dense::symmetric_eigen;
use faer::linalg::solvers::Solve;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, c64};

/// One air resonance: its frequency and half-power width (rad/s), `Q = w / g`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirPole {
    pub omega: f64,
    pub width: f64,
}

/// One air coordinate: its resonance and its coupling to each mode (kg^½ per unit modal mass).
#[derive(Clone, Debug)]
pub struct AirCoordinate {
    pub pole: AirPole,
    pub coupling: Vec<f64>,
}

/// The fitted load.
#[derive(Clone, Debug)]
pub struct FosterLoad {
    /// `E`: the added mass above every resonance, positive semi-definite.
    pub added_mass: Mat<f64>,
    pub coordinates: Vec<AirCoordinate>,
    /// `R₂` and `R₄` of the smooth resistance `R₂ ω² + R₄ ω⁴`, positive semi-definite.
    pub resistance: [Mat<f64>; 2],
    /// The fit's root-mean-square error in `Z / ω`, relative to the data's.
    pub misfit: f64,
}

/// Why the load could not be fitted.
#[derive(Debug, thiserror::Error)]
pub enum FosterError {
    #[error("bad fit: {0}")]
    Input(String),
    #[error("a dense decomposition failed: {0}")]
    Decomposition(String),
}

/// Singular values of the design matrix under this fraction of the largest are dropped (the
/// two resistance orders are near each other over a narrow band).
const CONDITION: f64 = 1e-8;

/// `h_k(ω) / (jω)`: the added mass a unit coupling to pole `p` gives at `w` (rad/s).
fn mass_response(p: AirPole, w: f64) -> c64 {
    let w2 = p.omega * p.omega;
    c64::new(w2, p.width * w) / c64::new(w2 - w * w, p.width * w)
}

impl FosterLoad {
    /// Fits `Z` over the sounding modes, sampled at `frequencies` (Hz) as `impedance`, with
    /// the air's coordinates given (their poles and couplings known, e.g. from the BEM's own
    /// resonances): what they leave is fitted by the added mass above them and the smooth
    /// resistance alone. `misfit` is the whole load's.
    pub fn with_coordinates(
        frequencies: &[f64],
        impedance: &[Mat<c64>],
        coordinates: Vec<AirCoordinate>,
    ) -> Result<Self, FosterError> {
        let count = frequencies.len();
        if count != impedance.len() || count < 2 {
            return Err(FosterError::Input(format!(
                "{count} frequencies, {} samples (need two at least, one a frequency)",
                impedance.len()
            )));
        }
        if frequencies.iter().any(|f| !(f.is_finite() && *f > 0.0)) {
            return Err(FosterError::Input(format!("frequencies {frequencies:?}")));
        }
        let n = impedance.first().map_or(0, |z| z.nrows());
        if impedance.iter().any(|z| z.nrows() != n || z.ncols() != n) {
            return Err(FosterError::Input("samples of different sizes".into()));
        }
        if let Some(c) = coordinates
            .iter()
            .find(|c| c.coupling.len() != n || !(c.pole.omega > 0.0 && c.pole.width >= 0.0))
        {
            return Err(FosterError::Input(format!(
                "a coordinate of pole {:?} with {} couplings for {n} modes",
                c.pole,
                c.coupling.len()
            )));
        }
        let coordinates_only = Self {
            added_mass: Mat::zeros(n, n),
            coordinates,
            resistance: [Mat::zeros(n, n), Mat::zeros(n, n)],
            misfit: 0.0,
        };
        let left: Vec<Mat<c64>> = frequencies
            .iter()
            .zip(impedance)
            .map(|(&f, z)| z - coordinates_only.impedance(f))
            .collect();
        let (added_mass, resistance) = smooth_fit(frequencies, &left)?;
        let mut load = Self {
            added_mass,
            coordinates: coordinates_only.coordinates,
            resistance,
            misfit: 0.0,
        };
        let (mut miss, mut whole) = (0.0, 0.0);
        for (&f, z) in frequencies.iter().zip(impedance) {
            let w = std::f64::consts::TAU * f;
            let fitted = load.impedance(f);
            for a in 0..n {
                for b in 0..n {
                    miss += ((fitted[(a, b)] - z[(a, b)]) / w).norm_sqr();
                    whole += (z[(a, b)] / w).norm_sqr();
                }
            }
        }
        load.misfit = if whole > 0.0 {
            (miss / whole).sqrt()
        } else {
            0.0
        };
        Ok(load)
    }

    /// The fitted `Z` at `f` (Hz).
    pub fn impedance(&self, f: f64) -> Mat<c64> {
        let w = std::f64::consts::TAU * f;
        let n = self.added_mass.nrows();
        let jw = c64::new(0.0, w);
        let r = self.resistance_at(w);
        let mut z = Mat::<c64>::from_fn(n, n, |a, b| {
            jw * self.added_mass[(a, b)] + c64::new(r[(a, b)], 0.0)
        });
        for c in &self.coordinates {
            let h = jw * mass_response(c.pole, w);
            for a in 0..n {
                for b in 0..n {
                    z[(a, b)] += h * (c.coupling[a] * c.coupling[b]);
                }
            }
        }
        z
    }

    /// `xᴴ Z_c(ω) x` of the air coordinates' terms alone at `w` (rad/s), for a structural
    /// part `x` over the load's modes.
    pub fn coordinates_impedance(&self, w: f64, x: &[c64]) -> c64 {
        let jw = c64::new(0.0, w);
        self.coordinates
            .iter()
            .map(|c| {
                let cx: c64 = c.coupling.iter().zip(x).map(|(c, x)| x * *c).sum();
                jw * mass_response(c.pole, w) * cx.norm_sqr()
            })
            .sum()
    }

    /// The smooth resistance `R₂ ω² + R₄ ω⁴` at `w` (rad/s).
    pub fn resistance_at(&self, w: f64) -> Mat<f64> {
        let [r2, r4] = &self.resistance;
        faer::Scale(w * w) * r2 + faer::Scale(w.powi(4)) * r4
    }

    /// The linear system's mass and (diagonal) stiffness over the structure's modes of angular
    /// frequencies `omega` (the sounding ones, in the fit's order) and then the air
    /// coordinates: `M = [[I + E + Σ c cᵀ, c], [cᵀ, I]]`, `K = diag(Ω², w²)`. Each air
    /// coordinate's width acts on its own velocity.
    pub fn mass_and_stiffness(&self, omega: &[f64]) -> Result<(Mat<f64>, Vec<f64>), FosterError> {
        let n = omega.len();
        if n != self.added_mass.nrows() {
            return Err(FosterError::Input(format!(
                "{n} modes for a load on {}",
                self.added_mass.nrows()
            )));
        }
        let size = n + self.coordinates.len();
        let mut mass = Mat::<f64>::identity(size, size);
        for a in 0..n {
            for b in 0..n {
                mass[(a, b)] += self.added_mass[(a, b)];
            }
        }
        for (j, c) in self.coordinates.iter().enumerate() {
            for a in 0..n {
                mass[(a, n + j)] = c.coupling[a];
                mass[(n + j, a)] = c.coupling[a];
                for b in 0..n {
                    mass[(a, b)] += c.coupling[a] * c.coupling[b];
                }
            }
        }
        let stiffness: Vec<f64> = omega
            .iter()
            .map(|w| w * w)
            .chain(self.coordinates.iter().map(|c| c.pole.omega.powi(2)))
            .collect();
        Ok((mass, stiffness))
    }

    /// The linear system's damping at `w` (rad/s), over the structure's modes of angular
    /// frequencies `omega` and damping ratios `zeta` and then the air coordinates: the
    /// structure's `2ζΩ`, the smooth resistance at `w` and each coordinate's width.
    pub fn damping(&self, omega: &[f64], zeta: &[f64], w: f64) -> Mat<f64> {
        let n = omega.len();
        let size = n + self.coordinates.len();
        let r = self.resistance_at(w);
        Mat::<f64>::from_fn(size, size, |a, b| match (a < n, b < n) {
            (true, true) => {
                r[(a, b)]
                    + if a == b {
                        2.0 * zeta[a] * omega[a]
                    } else {
                        0.0
                    }
            }
            (false, false) if a == b => self.coordinates[a - n].pole.width,
            _ => 0.0,
        })
    }

    /// The damped system's mode nearest the undamped `mode`: the structure's modes of angular
    /// frequencies `omega` and damping ratios `zeta`, each air coordinate damped by its width,
    /// the smooth resistance taken at the mode's frequency; `(s² M + s C + K) q = 0` by inverse
    /// iteration from the undamped mode, each step's shift the root of the quadratic
    /// `qᵀ(s² M + s C + K) q = 0` nearest the last (M, C and K are symmetric).
    pub fn decaying_mode(
        &self,
        omega: &[f64],
        zeta: &[f64],
        mode: &CoupledMode,
    ) -> Result<DecayingMode, FosterError> {
        let n = omega.len();
        if zeta.len() != n {
            return Err(FosterError::Input(format!(
                "{} ratios for {n} modes",
                zeta.len()
            )));
        }
        let (mass, stiffness) = self.mass_and_stiffness(omega)?;
        let size = stiffness.len();
        let damping = self.damping(omega, zeta, mode.omega);
        let undamped: Vec<f64> = mode.structure.iter().chain(&mode.air).copied().collect();
        let m_phi: Vec<f64> = (0..size)
            .map(|a| (0..size).map(|b| mass[(a, b)] * undamped[b]).sum())
            .collect();
        let form = |m: &Mat<f64>, q: &[c64]| -> c64 {
            (0..size)
                .map(|a| q[a] * (0..size).map(|b| q[b] * m[(a, b)]).sum::<c64>())
                .sum()
        };
        let stiff = |q: &[c64]| -> c64 { (0..size).map(|a| q[a] * q[a] * stiffness[a]).sum() };
        // The root of `a s² + b s + c` nearest `s`.
        let nearest = |q: &[c64], s: c64| -> c64 {
            let (a, b, c) = (form(&mass, q), form(&damping, q), stiff(q));
            let root = (b * b - a * c * 4.0).sqrt();
            let (one, two) = ((-b + root) / (a * 2.0), (-b - root) / (a * 2.0));
            if (one - s).norm() <= (two - s).norm() {
                one
            } else {
                two
            }
        };
        let mut q: Vec<c64> = undamped.iter().map(|&v| c64::new(v, 0.0)).collect();
        let mut s = nearest(&q, c64::new(0.0, mode.omega));
        for _ in 0..DECAY_ITERATIONS {
            let operator = Mat::<c64>::from_fn(size, size, |a, b| {
                s * s * mass[(a, b)]
                    + s * damping[(a, b)]
                    + if a == b {
                        c64::new(stiffness[a], 0.0)
                    } else {
                        c64::new(0.0, 0.0)
                    }
            });
            let slope = Mat::<c64>::from_fn(size, 1, |a, _| {
                (0..size)
                    .map(|b| q[b] * (s * 2.0 * mass[(a, b)] + damping[(a, b)]))
                    .sum::<c64>()
            });
            let z = operator.partial_piv_lu().solve(&slope);
            let projection: c64 = (0..size).map(|a| z[(a, 0)] * m_phi[a]).sum();
            if !(projection.norm() > 0.0 && projection.norm().is_finite()) {
                return Err(FosterError::Decomposition(format!(
                    "the decaying mode near {:.1} rad/s left the undamped one",
                    mode.omega
                )));
            }
            q = (0..size).map(|a| z[(a, 0)] / projection).collect();
            let next = nearest(&q, s);
            let change = (next - s).norm() / s.norm();
            s = next;
            if change < DECAY_TOLERANCE {
                break;
            }
        }
        // Unit norm, its projection on the undamped mode real and positive.
        let norm: f64 = (0..size)
            .map(|a| {
                (0..size)
                    .map(|b| (q[a].conj() * q[b]).re * mass[(a, b)])
                    .sum::<f64>()
            })
            .sum();
        let projection: c64 = (0..size).map(|a| q[a] * m_phi[a]).sum();
        let turn = projection.conj() / (projection.norm() * norm.sqrt());
        let q: Vec<c64> = q.iter().map(|v| v * turn).collect();
        Ok(DecayingMode {
            eigenvalue: s,
            structure: q[..n].to_vec(),
            air: q[n..].to_vec(),
        })
    }

    /// The linear system's modes, the structure's modes of angular frequencies `omega` (the
    /// sounding ones, in the fit's order) joined by the air coordinates; undamped.
    pub fn modes(&self, omega: &[f64]) -> Result<Vec<CoupledMode>, FosterError> {
        let n = omega.len();
        let (mass, stiffness) = self.mass_and_stiffness(omega)?;
        let size = stiffness.len();
        // K x = λ M x with M = L Lᵀ: L⁻¹ K L⁻ᵀ y = λ y, x = L⁻ᵀ y. M is near the identity
        // (the added mass is a small part of a mode's), so the reduction keeps the spectrum.
        let llt = mass
            .llt(faer::Side::Lower)
            .map_err(|e| FosterError::Decomposition(format!("the mass is not definite: {e:?}")))?;
        let (l, par) = (llt.L(), faer::Par::Seq);
        // L⁻¹ K L⁻ᵀ by two triangular solves on the diagonal K, symmetrised.
        let mut reduced =
            Mat::<f64>::from_fn(size, size, |r, c| if r == c { stiffness[r] } else { 0.0 });
        solve_lower_triangular_in_place(l, reduced.as_mut(), par);
        let mut reduced = reduced.transpose().to_owned();
        solve_lower_triangular_in_place(l, reduced.as_mut(), par);
        let reduced =
            Mat::<f64>::from_fn(size, size, |r, c| 0.5 * (reduced[(r, c)] + reduced[(c, r)]));
        let (values, mut vectors) = symmetric_eigen(reduced.as_ref())
            .map_err(|e| FosterError::Decomposition(e.to_string()))?;
        // x = L⁻ᵀ y.
        solve_upper_triangular_in_place(l.transpose(), vectors.as_mut(), par);
        Ok((0..size)
            .map(|m| {
                let x: Vec<f64> = vectors.col(m).iter().copied().collect();
                CoupledMode {
                    omega: values[m].max(0.0).sqrt(),
                    structure: x[..n].to_vec(),
                    air: x[n..].to_vec(),
                }
            })
            .collect())
    }
}

/// A decaying mode of the damped linear system: its eigenvalue `s` (rad/s, `Re s < 0`) and
/// its shape, of unit norm `qᴴ M q = 1` (the undamped modes' unit modal mass), turned so that
/// its projection on the undamped mode it was found from is real and positive.
#[derive(Clone, Debug)]
pub struct DecayingMode {
    pub eigenvalue: c64,
    /// Its part in each structural mode (the fit's order).
    pub structure: Vec<c64>,
    /// Its part in each air coordinate.
    pub air: Vec<c64>,
}

/// Inverse iterations for a decaying mode, at most, and the relative change of its
/// eigenvalue they stop at.
const DECAY_ITERATIONS: usize = 12;
const DECAY_TOLERANCE: f64 = 1e-12;

/// One mode of the structure and its air coordinates, of unit modal mass.
#[derive(Clone, Debug)]
pub struct CoupledMode {
    /// Angular frequency (rad/s).
    pub omega: f64,
    /// Its part in each structural mode (the fit's order): the receptance over the structure
    /// is `Σ x xᵀ / (ω_m² − ω²)` over the modes.
    pub structure: Vec<f64>,
    /// Its part in each air coordinate.
    pub air: Vec<f64>,
}

impl CoupledMode {
    /// The air's share of the mode's kinetic energy: what the unit modal mass holds beyond the
    /// structure's own `Σ x²`.
    pub fn air_share(&self) -> f64 {
        let structural: f64 = self.structure.iter().map(|x| x * x).sum();
        (1.0 - structural).clamp(0.0, 1.0)
    }
}

/// `E` and `[R₂, R₄]` fitted to `impedance` (n × n) at `frequencies` (Hz): the design a row
/// for `Im Z/ω` and one for `Re Z/ω` at each frequency, the constant (E) and the smooth
/// resistance's two orders, solved unconstrained for every element at once and then with each
/// matrix positive semi-definite.
fn smooth_fit(
    frequencies: &[f64],
    impedance: &[Mat<c64>],
) -> Result<(Mat<f64>, [Mat<f64>; 2]), FosterError> {
    let n = impedance.first().map_or(0, |z| z.nrows());
    let omega: Vec<f64> = frequencies
        .iter()
        .map(|f| std::f64::consts::TAU * f)
        .collect();
    let design = Mat::<f64>::from_fn(2 * omega.len(), 3, |row, c| {
        let (w, real) = (omega[row / 2], row % 2 == 1);
        match (c, real) {
            (0, false) => 1.0,
            (1, true) => w,
            (2, true) => w * w * w,
            _ => 0.0,
        }
    });
    let solve = pseudo_inverse(&design)?;
    // The data, `Z / ω` at each frequency (imaginary then real), and every element's
    // unconstrained coefficients at once: the start of the passive fit.
    let data: Vec<Mat<f64>> = impedance
        .iter()
        .zip(&omega)
        .flat_map(|(z, w)| {
            let part = |real: bool| {
                Mat::from_fn(n, n, |a, b| {
                    let (x, y) = (z[(a, b)], z[(b, a)]);
                    0.5 * if real { x.re + y.re } else { x.im + y.im } / w
                })
            };
            [part(false), part(true)]
        })
        .collect();
    let unconstrained: Vec<Mat<f64>> = (0..3)
        .map(|c| {
            let mut m = Mat::<f64>::zeros(n, n);
            for (i, d) in data.iter().enumerate() {
                m += faer::Scale(solve[(c, i)]) * d;
            }
            m
        })
        .collect();
    let mut coefficients = passive_fit(&design, &data, unconstrained)?.into_iter();
    let mut next = || coefficients.next().expect("three columns");
    Ok((next(), [next(), next()]))
}

/// Iterations of the passive fit, at most, and the relative change of its objective it
/// stops at.
const PASSIVE_ITERATIONS: usize = 400;
const PASSIVE_TOLERANCE: f64 = 1e-10;

/// The least-squares fit of `data` by `Σ_c G_ic X_c` with every `X_c` positive
/// semi-definite (a passive load: the added mass above the resonances and the smooth
/// resistance take energy, never give it): accelerated projected gradient (FISTA, restarted
/// where the objective rises) from the unconstrained solution's positive parts. Setting the
/// negative parts of the unconstrained fit to zero instead leaves what they cancelled (on
/// the erhu's coarse body, when the couplings were fitted beside them, the low-frequency
/// added mass 18% off).
fn passive_fit(
    design: &Mat<f64>,
    data: &[Mat<f64>],
    start: Vec<Mat<f64>>,
) -> Result<Vec<Mat<f64>>, FosterError> {
    let columns = design.ncols();
    let n = data.first().map_or(0, |d| d.nrows());
    // Each column scaled to unit norm: the variables `X̃_c = ‖G_c‖ X_c`.
    let norms: Vec<f64> = (0..columns)
        .map(|c| design.col(c).norm_l2().max(1e-300))
        .collect();
    let g = Mat::<f64>::from_fn(design.nrows(), columns, |i, c| design[(i, c)] / norms[c]);
    let h = g.transpose() * &g;
    let y: Vec<Mat<f64>> = (0..columns)
        .map(|c| {
            let mut m = Mat::<f64>::zeros(n, n);
            for (i, d) in data.iter().enumerate() {
                m += faer::Scale(g[(i, c)]) * d;
            }
            m
        })
        .collect();
    // The gradient's Lipschitz constant, H's largest eigenvalue.
    let (values, _) =
        symmetric_eigen(h.as_ref()).map_err(|e| FosterError::Decomposition(e.to_string()))?;
    let lipschitz = values.iter().copied().fold(0.0, f64::max).max(1e-300);
    let objective = |x: &[Mat<f64>]| -> f64 {
        let mut v = 0.0;
        for c in 0..columns {
            for d in 0..columns {
                v += h[(c, d)] * inner(&x[c], &x[d]);
            }
            v -= 2.0 * inner(&x[c], &y[c]);
        }
        v
    };
    let project = |x: Vec<Mat<f64>>| -> Result<Vec<Mat<f64>>, FosterError> {
        x.iter().map(|m| positive_part(m, n)).collect()
    };
    let mut x = project(
        start
            .into_iter()
            .zip(&norms)
            .map(|(m, s)| faer::Scale(*s) * &m)
            .collect(),
    )?;
    let mut z = x.clone();
    let (mut t, mut last) = (1.0f64, objective(&x));
    for _ in 0..PASSIVE_ITERATIONS {
        let stepped: Vec<Mat<f64>> = (0..columns)
            .map(|c| {
                let mut gradient = -y[c].clone();
                for d in 0..columns {
                    gradient += faer::Scale(h[(c, d)]) * &z[d];
                }
                &z[c] - faer::Scale(1.0 / lipschitz) * &gradient
            })
            .collect();
        let next = project(stepped)?;
        let value = objective(&next);
        if value > last {
            // Momentum overshot: restart from the last point.
            z = x.clone();
            t = 1.0;
            continue;
        }
        let t_next = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
        let beta = (t - 1.0) / t_next;
        z = (0..columns)
            .map(|c| &next[c] + faer::Scale(beta) * (&next[c] - &x[c]))
            .collect();
        let change = (last - value).abs() / last.abs().max(1e-300);
        x = next;
        last = value;
        t = t_next;
        if change < PASSIVE_TOLERANCE {
            break;
        }
    }
    Ok(x.into_iter()
        .zip(&norms)
        .map(|(m, s)| faer::Scale(1.0 / s) * &m)
        .collect())
}

/// `Σ_ab A_ab B_ab`.
fn inner(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut sum = 0.0;
    for c in 0..a.ncols() {
        for r in 0..a.nrows() {
            sum += a[(r, c)] * b[(r, c)];
        }
    }
    sum
}

/// `m`'s positive semi-definite part (its negative eigenvalues set to zero).
fn positive_part(m: &Mat<f64>, n: usize) -> Result<Mat<f64>, FosterError> {
    let (values, vectors) =
        symmetric_eigen(m.as_ref()).map_err(|e| FosterError::Decomposition(e.to_string()))?;
    Ok(Mat::from_fn(n, n, |a, b| {
        (0..n)
            .filter(|&j| values[j] > 0.0)
            .map(|j| values[j] * vectors[(a, j)] * vectors[(b, j)])
            .sum()
    }))
}

/// The least-squares solution operator of `a` (its pseudo-inverse, the singular values under
/// [`CONDITION`] of the largest dropped), each column scaled to unit norm first.
fn pseudo_inverse(a: &Mat<f64>) -> Result<Mat<f64>, FosterError> {
    let (rows, cols) = (a.nrows(), a.ncols());
    let norms: Vec<f64> = (0..cols)
        .map(|c| {
            (0..rows)
                .map(|r| a[(r, c)].powi(2))
                .sum::<f64>()
                .sqrt()
                .max(1e-300)
        })
        .collect();
    let scaled = Mat::<f64>::from_fn(rows, cols, |r, c| a[(r, c)] / norms[c]);
    let svd = scaled
        .thin_svd()
        .map_err(|e| FosterError::Decomposition(format!("SVD: {e:?}")))?;
    let (u, s, v) = (svd.U(), svd.S(), svd.V());
    let largest = (0..cols).map(|i| s[i]).fold(0.0, f64::max);
    Ok(Mat::from_fn(cols, rows, |c, r| {
        (0..cols)
            .filter(|&i| s[i] > CONDITION * largest)
            .map(|i| v[(c, i)] * u[(r, i)] / s[i])
            .sum::<f64>()
            / norms[c]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::DenseSolveCore;

    /// A known load: two resonances (one coupled at rank two), a high-frequency mass.
    fn known() -> FosterLoad {
        let n = 4;
        let v = |a: usize| [0.02, 0.01, 0.0, 0.005][a];
        let added_mass = Mat::from_fn(n, n, |a, b| v(a) * v(b) + if a == b { 0.001 } else { 0.0 });
        // A radiating surface: the smooth resistance of a monopole and a dipole.
        let u = |a: usize| [0.0, 0.01, 0.02, 0.0][a];
        let pole = |f: f64, q: f64| AirPole {
            omega: std::f64::consts::TAU * f,
            width: std::f64::consts::TAU * f / q,
        };
        FosterLoad {
            added_mass,
            coordinates: vec![
                AirCoordinate {
                    pole: pole(560.0, 20.0),
                    coupling: vec![0.3, -0.1, 0.05, 0.0],
                },
                AirCoordinate {
                    pole: pole(1700.0, 12.0),
                    coupling: vec![0.0, 0.2, 0.1, -0.05],
                },
                AirCoordinate {
                    pole: pole(1700.0, 12.0),
                    coupling: vec![0.1, 0.0, -0.02, 0.04],
                },
            ],
            resistance: [
                Mat::from_fn(n, n, |a, b| 1e-4 * v(a) * v(b)),
                Mat::from_fn(n, n, |a, b| 1e-12 * u(a) * u(b)),
            ],
            misfit: 0.0,
        }
    }

    #[test]
    fn with_its_coordinates_given_the_rest_of_a_load_is_fitted_back_to_rounding() {
        let truth = known();
        let fs = super::super::air::log_spaced(80.0, 5000.0, 40);
        let samples: Vec<Mat<c64>> = fs.iter().map(|&f| truth.impedance(f)).collect();
        let fit = FosterLoad::with_coordinates(&fs, &samples, truth.coordinates.clone()).unwrap();
        assert!(fit.misfit < 1e-10, "misfit {}", fit.misfit);
        let err = (&fit.added_mass - &truth.added_mass).norm_l2() / truth.added_mass.norm_l2();
        assert!(err < 1e-9, "added mass {err}");
        for f in [100.0, 560.0, 1700.0, 4321.0] {
            let (a, b) = (fit.impedance(f), truth.impedance(f));
            let err = (&a - &b).norm_l2() / b.norm_l2();
            assert!(err < 1e-9, "{f} Hz: {err}");
        }
        // Coordinates a load does not have leave their misfit.
        let mut wrong = truth.coordinates.clone();
        wrong[0].coupling[0] *= 1.5;
        let off = FosterLoad::with_coordinates(&fs, &samples, wrong).unwrap();
        assert!(off.misfit > 1e-3, "misfit {}", off.misfit);
        // And a coupling of the wrong length is refused.
        let mut short = truth.coordinates.clone();
        short[1].coupling.pop();
        assert!(FosterLoad::with_coordinates(&fs, &samples, short).is_err());
    }

    #[test]
    fn a_decaying_mode_is_an_eigenvector_of_the_damped_system() {
        let load = known();
        let omega: Vec<f64> = [300.0, 700.0, 1500.0, 3000.0]
            .iter()
            .map(|f| std::f64::consts::TAU * f)
            .collect();
        let zeta = [0.01, 0.005, 0.02, 0.01];
        let (mass, stiffness) = load.mass_and_stiffness(&omega).unwrap();
        let size = stiffness.len();
        for mode in load.modes(&omega).unwrap() {
            let d = load.decaying_mode(&omega, &zeta, &mode).unwrap();
            let s = d.eigenvalue;
            let q: Vec<c64> = d.structure.iter().chain(&d.air).copied().collect();
            // The residual of (s²M + sC + K) q against its parts' sizes.
            let damping = load.damping(&omega, &zeta, mode.omega);
            let (mut residual, mut scale) = (0.0, 0.0);
            for a in 0..size {
                let mut row = q[a] * stiffness[a];
                for b in 0..size {
                    row += q[b] * (s * s * mass[(a, b)] + s * damping[(a, b)]);
                }
                residual += row.norm_sqr();
                scale += (q[a] * stiffness[a]).norm_sqr();
            }
            assert!(
                (residual / scale).sqrt() < 1e-9,
                "{s}: {}",
                (residual / scale).sqrt()
            );
            // Decaying, near the undamped mode, of unit norm and turned onto it.
            assert!(s.re < 0.0 && (s.im / mode.omega - 1.0).abs() < 0.05, "{s}");
            let norm: f64 = (0..size)
                .map(|a| {
                    (0..size)
                        .map(|b| (q[a].conj() * q[b]).re * mass[(a, b)])
                        .sum::<f64>()
                })
                .sum();
            assert!((norm - 1.0).abs() < 1e-12, "{norm}");
            let phi: Vec<f64> = mode.structure.iter().chain(&mode.air).copied().collect();
            let projection: c64 = (0..size)
                .map(|a| (0..size).map(|b| q[a] * mass[(a, b)] * phi[b]).sum::<c64>())
                .sum();
            assert!(
                projection.im.abs() < 1e-12 && projection.re > 0.9,
                "{projection}"
            );
        }
    }

    #[test]
    fn the_coupled_system_holds_the_structure_s_static_compliance_and_the_load() {
        let load = known();
        let omega: Vec<f64> = [300.0, 700.0, 1500.0, 3000.0]
            .iter()
            .map(|f| std::f64::consts::TAU * f)
            .collect();
        let modes = load.modes(&omega).unwrap();
        assert_eq!(modes.len(), 4 + 3);
        let n = omega.len();
        // At rest the air carries no load: Σ x xᵀ / ω² is Ω⁻².
        for a in 0..n {
            for b in 0..n {
                let sum: f64 = modes
                    .iter()
                    .map(|m| m.structure[a] * m.structure[b] / m.omega.powi(2))
                    .sum();
                let exact = if a == b { omega[a].powi(-2) } else { 0.0 };
                assert!(
                    (sum - exact).abs() < 1e-9 * omega[0].powi(-2),
                    "({a}, {b}): {sum} vs {exact}"
                );
            }
        }
        // With the air lossless, the modal sum is the structure under the load at every
        // frequency: (Ω² − ω² I + jω Z)⁻¹.
        let lossless = FosterLoad {
            coordinates: load
                .coordinates
                .iter()
                .map(|c| AirCoordinate {
                    pole: AirPole {
                        width: 0.0,
                        ..c.pole
                    },
                    coupling: c.coupling.clone(),
                })
                .collect(),
            resistance: [Mat::zeros(4, 4), Mat::zeros(4, 4)],
            ..load.clone()
        };
        let modes = lossless.modes(&omega).unwrap();
        for f in [150.0, 480.0, 1111.0, 2500.0] {
            let w = std::f64::consts::TAU * f;
            let z = lossless.impedance(f);
            let d = Mat::<c64>::from_fn(n, n, |a, b| {
                let diag = if a == b {
                    c64::new(omega[a].powi(2) - w * w, 0.0)
                } else {
                    c64::new(0.0, 0.0)
                };
                diag + c64::new(0.0, w) * z[(a, b)]
            });
            let exact = d.partial_piv_lu().inverse();
            for a in 0..n {
                for b in 0..n {
                    let sum: f64 = modes
                        .iter()
                        .map(|m| m.structure[a] * m.structure[b] / (m.omega.powi(2) - w * w))
                        .sum();
                    let e = exact[(a, b)];
                    assert!(
                        (sum - e.re).abs() < 1e-8 * exact.norm_l2() && e.im.abs() < 1e-12,
                        "{f} Hz ({a}, {b}): {sum} vs {e:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let z = vec![Mat::<c64>::zeros(2, 2); 3];
        let coordinate = |omega: f64| AirCoordinate {
            pole: AirPole { omega, width: 10.0 },
            coupling: vec![0.1, 0.0],
        };
        let fit = |f: &[f64], c: Vec<AirCoordinate>| FosterLoad::with_coordinates(f, &z, c);
        assert!(fit(&[1.0, 2.0], vec![]).is_err());
        assert!(fit(&[1.0, f64::NAN, 3.0], vec![]).is_err());
        assert!(fit(&[1.0, 2.0, 3.0], vec![coordinate(f64::NAN)]).is_err());
        let load = fit(&[1.0, 2.0, 3.0], vec![coordinate(1000.0)]).unwrap();
        assert!(load.modes(&[1.0]).is_err());
        assert!(
            load.decaying_mode(&[1.0, 2.0], &[0.01], &load.modes(&[1.0, 2.0]).unwrap()[0])
                .is_err()
        );
    }
}
