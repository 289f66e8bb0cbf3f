//! A mode's radiated field outside a sphere, as outgoing spherical waves: with the time
//! dependence `e^{jωt}`, `p(x) = Σ_lm c_lm h_l⁽²⁾(k r) Y_lm(x̂)` about a centre, `Y_lm` the real
//! orthonormal spherical harmonics. The series converges outside the smallest sphere about
//! the centre that holds the radiator, so a field fitted on a sphere of radius `r_f` around the
//! body gives the pressure at every point farther out, near field included, from a few
//! hundred numbers. The coefficients are kept as `d_lm = c_lm h_l⁽²⁾(k r_f)`, the field's
//! harmonic content on the fit sphere itself (Pa per unit modal velocity), well scaled at
//! every degree.
//!
//! Nothing here allocates after construction: [`Scratch`] holds the buffers an evaluation
//! needs, so a microphone can be moved on the audio thread.

use faer::c64;

/// Highest degree a field may have (the buffers of [`Scratch`] are sized for it).
pub const MAX_DEGREE: usize = 16;
const TERMS: usize = (MAX_DEGREE + 1) * (MAX_DEGREE + 1);

/// One mode's field at one wavenumber.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Multipole {
    /// `k = ω/c` (1/m) of the mode.
    pub wavenumber: f64,
    /// Highest degree `L`; `(L+1)²` coefficients.
    pub degree: usize,
    /// `d_lm` as `[re, im]` (Pa·s/m), in the order `l² + l + m`, `m = −l..=l`.
    pub coefficients: Vec<[f64; 2]>,
}

/// Buffers for evaluating a field without allocating.
pub struct Scratch {
    harmonics: [f64; TERMS],
    radial: [c64; MAX_DEGREE + 1],
    at_fit: [c64; MAX_DEGREE + 1],
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            harmonics: [0.0; TERMS],
            radial: [c64::new(0.0, 0.0); MAX_DEGREE + 1],
            at_fit: [c64::new(0.0, 0.0); MAX_DEGREE + 1],
        }
    }
}

/// The real orthonormal spherical harmonics up to `degree` at the unit vector `u`, into
/// `out[l² + l + m]`, by the stable recurrences of the normalised associated Legendre
/// functions (no factorials, so no overflow at any degree).
pub fn harmonics(degree: usize, u: [f64; 3], out: &mut [f64]) {
    let (x, y, z) = (u[0], u[1], u[2]);
    let s = (x * x + y * y).sqrt();
    // cos mφ and sin mφ as (x + jy)^m / s^m, by recurrence.
    let (c1, s1) = if s > 0.0 { (x / s, y / s) } else { (1.0, 0.0) };
    let mut p_mm = (0.25 / std::f64::consts::PI).sqrt();
    let (mut cm, mut sm) = (1.0, 0.0);
    for m in 0..=degree {
        if m > 0 {
            p_mm *= -((2 * m + 1) as f64 / (2 * m) as f64).sqrt() * s;
            (cm, sm) = (cm * c1 - sm * s1, sm * c1 + cm * s1);
        }
        let put = |out: &mut [f64], l: usize, p: f64| {
            let base = l * l + l;
            if m == 0 {
                out[base] = p;
            } else {
                let r2 = std::f64::consts::SQRT_2 * p;
                out[base + m] = r2 * cm;
                out[base - m] = r2 * sm;
            }
        };
        put(out, m, p_mm);
        if m == degree {
            break;
        }
        let mut p_prev = p_mm;
        let mut p = (2.0 * m as f64 + 3.0).sqrt() * z * p_mm;
        put(out, m + 1, p);
        for l in m + 2..=degree {
            let (a, b) = if l <= MAX_DEGREE {
                recurrence()[l][m]
            } else {
                recurrence_at(l, m)
            };
            let next = a * (z * p - b * p_prev);
            p_prev = p;
            p = next;
            put(out, l, p);
        }
    }
}

/// The upward recurrence's coefficients in `l` of the normalised Legendre functions:
/// `P_l^m = a (z P_{l−1}^m − b P_{l−2}^m)`.
fn recurrence_at(l: usize, m: usize) -> (f64, f64) {
    let (lf, mf) = (l as f64, m as f64);
    let a = ((4.0 * lf * lf - 1.0) / (lf * lf - mf * mf)).sqrt();
    let b = (((lf - 1.0).powi(2) - mf * mf) / (4.0 * (lf - 1.0).powi(2) - 1.0)).sqrt();
    (a, b)
}

/// [`recurrence_at`] for every `m + 2 ≤ l ≤ MAX_DEGREE`, found once: the expansions ask
/// for the harmonics at thousands of points a mode, and the square roots were most of it.
fn recurrence() -> &'static [[(f64, f64); MAX_DEGREE + 1]; MAX_DEGREE + 1] {
    static TABLE: std::sync::OnceLock<[[(f64, f64); MAX_DEGREE + 1]; MAX_DEGREE + 1]> =
        std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|l| {
            std::array::from_fn(|m| {
                if m + 2 <= l {
                    recurrence_at(l, m)
                } else {
                    (0.0, 0.0)
                }
            })
        })
    })
}

/// `h_l⁽²⁾(x) e^{jx}` for `l = 0..=degree` into `out`: the outgoing radial functions without
/// their phase `e^{−jx}`, by the upward recurrence (stable for the Hankel functions) from
/// `h_{−1} e^{jx} = 1/x` and `h_0 e^{jx} = j/x`.
pub fn outgoing(degree: usize, x: f64, out: &mut [c64]) {
    let mut prev = c64::new(1.0 / x, 0.0);
    let mut cur = c64::new(0.0, 1.0 / x);
    out[0] = cur;
    for l in 0..degree {
        let next = cur * ((2 * l + 1) as f64 / x) - prev;
        prev = cur;
        cur = next;
        out[l + 1] = cur;
    }
}

/// [`outgoing`] at a complex argument (a decaying mode's `k r`, `Im k > 0`).
pub fn outgoing_complex(degree: usize, z: c64, out: &mut [c64]) {
    let inverse = z.inv();
    let mut prev = inverse;
    let mut cur = c64::new(0.0, 1.0) * inverse;
    out[0] = cur;
    for l in 0..degree {
        let next = cur * inverse * (2 * l + 1) as f64 - prev;
        prev = cur;
        cur = next;
        out[l + 1] = cur;
    }
}

/// `j_l(z)` for `l = 0..=degree` into `out`: the regular spherical Bessel functions at a
/// real or complex argument near the real axis (a decaying mode's `k r`), by the ratios
/// `j_l/j_{l−1}` from a continued fraction run down from far above the degree (stable where
/// the upward recurrence is not, `l > |z|`), started from the closed form of `j_0` or, near
/// its zeros, of `j_1`.
pub fn regular(degree: usize, z: c64, out: &mut [c64]) {
    let one = c64::new(1.0, 0.0);
    if z.norm() < 1e-8 {
        out[0] = one;
        out[1..=degree].fill(c64::new(0.0, 0.0));
        return;
    }
    let top = degree + 20 + z.norm().ceil() as usize;
    let (mut stack, mut heap) = ([c64::new(0.0, 0.0); 128], Vec::new());
    let ratio: &mut [c64] = if top + 2 <= stack.len() {
        &mut stack[..top + 2]
    } else {
        heap.resize(top + 2, c64::new(0.0, 0.0));
        &mut heap
    };
    for l in (1..=top).rev() {
        ratio[l] = z / (c64::new((2 * l + 1) as f64, 0.0) - z * ratio[l + 1]);
    }
    let (j0, j1) = if z.norm() < 1e-3 {
        (one - z * z / 6.0, z / 3.0 * (one - z * z / 10.0))
    } else {
        let (sin, cos) = (z.sin(), z.cos());
        (sin / z, (sin / z - cos) / z)
    };
    out[0] = j0;
    if degree == 0 {
        return;
    }
    out[1] = if j0.norm() >= j1.norm() {
        j0 * ratio[1]
    } else {
        j1
    };
    for l in 2..=degree {
        out[l] = out[l - 1] * ratio[l];
    }
}

/// Why a field could not be fitted.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MultipoleError {
    #[error("multipole degree {0} is above the supported {MAX_DEGREE}")]
    Degree(usize),
    #[error("{points} samples cannot fit {terms} terms (need at least as many samples)")]
    TooFewSamples { points: usize, terms: usize },
    #[error("the samples are not on one sphere about the centre")]
    NotOnSphere,
    #[error(
        "the surface reaches {extent:.3} m from the centre, past the field's sphere of {radius:.3} m"
    )]
    Inside { extent: f64, radius: f64 },
    #[error("a jump of {got} values for a surface of {want} unknowns")]
    JumpLength { got: usize, want: usize },
}

impl Multipole {
    /// The field of degree `degree` best fitting (least squares) the pressures `values`
    /// sampled at points `points` (relative to the centre) on a sphere of radius `radius`.
    pub fn fit(
        wavenumber: f64,
        degree: usize,
        radius: f64,
        points: &[[f64; 3]],
        values: &[c64],
    ) -> Result<Self, MultipoleError> {
        use faer::linalg::solvers::SolveLstsq;
        if degree > MAX_DEGREE {
            return Err(MultipoleError::Degree(degree));
        }
        let terms = (degree + 1) * (degree + 1);
        if points.len() < terms || values.len() != points.len() {
            return Err(MultipoleError::TooFewSamples {
                points: points.len().min(values.len()),
                terms,
            });
        }
        let mut basis = faer::Mat::<c64>::zeros(points.len(), terms);
        let mut y = [0.0; TERMS];
        for (i, p) in points.iter().enumerate() {
            let r = norm(*p);
            if ((r - radius) / radius).abs() > 1e-9 {
                return Err(MultipoleError::NotOnSphere);
            }
            harmonics(degree, p.map(|c| c / r), &mut y);
            for j in 0..terms {
                basis[(i, j)] = c64::new(y[j], 0.0);
            }
        }
        let rhs = faer::Mat::<c64>::from_fn(values.len(), 1, |i, _| values[i]);
        let d = basis.qr().solve_lstsq(&rhs);
        Ok(Self {
            wavenumber,
            degree,
            coefficients: (0..terms).map(|j| [d[(j, 0)].re, d[(j, 0)].im]).collect(),
        })
    }

    /// A point source of radiated power `power` (W per unit modal velocity amplitude
    /// squared) and the phase of a compact breathing source, `p ∝ j·q̇`, signed by `sign`.
    pub fn monopole(wavenumber: f64, radius: f64, power: f64, impedance: f64, sign: f64) -> Self {
        // Power Σ|c|²/(2ρc k²) with c = d / h_0(k r_f); h_0(x) = j e^{−jx}/x.
        let c = wavenumber * (2.0 * impedance * power).max(0.0).sqrt() * sign.signum();
        let x = wavenumber * radius;
        // c real: p = c h_0(kr) Y_00 = j c e^{−jkr}/(kr √4π), along +j after the delay.
        let d = c64::new(0.0, c / x) * c64::new(x.cos(), -x.sin());
        Self {
            wavenumber,
            degree: 0,
            coefficients: vec![[d.re, d.im]],
        }
    }

    /// No field at all: a mode that does not move the surface.
    pub fn silent(wavenumber: f64) -> Self {
        Self {
            wavenumber,
            degree: 0,
            coefficients: vec![[0.0, 0.0]],
        }
    }

    /// `(L+1)²`.
    pub fn terms(&self) -> usize {
        self.coefficients.len()
    }

    /// The pressure at `x` (relative to the centre, farther out than `radius`) times
    /// `e^{jkr}`: the field with the propagation delay `r/c` taken out.
    pub fn delayed(&self, radius: f64, x: [f64; 3], scratch: &mut Scratch) -> c64 {
        let r = norm(x);
        let k = self.wavenumber;
        let l_max = self.degree;
        harmonics(l_max, x.map(|c| c / r), &mut scratch.harmonics);
        outgoing(l_max, k * r, &mut scratch.radial);
        outgoing(l_max, k * radius, &mut scratch.at_fit);
        let mut sum = c64::new(0.0, 0.0);
        for l in 0..=l_max {
            let ratio = scratch.radial[l] / scratch.at_fit[l];
            let mut part = c64::new(0.0, 0.0);
            for j in l * l..(l + 1) * (l + 1) {
                let [re, im] = self.coefficients[j];
                part += c64::new(re, im) * scratch.harmonics[j];
            }
            sum += part * ratio;
        }
        let x = k * radius;
        sum * c64::new(x.cos(), x.sin())
    }

    /// The far field in the direction `u` (a unit vector): the limit of `r p e^{jkr}` as `r`
    /// grows, each outgoing wave's `h_l(kr) e^{jkr}` becoming `j^{l+1}/(kr)`; its intensity
    /// integrated over directions is [`power`](Self::power).
    pub fn far_field(&self, radius: f64, u: [f64; 3], scratch: &mut Scratch) -> c64 {
        let k = self.wavenumber;
        harmonics(self.degree, u, &mut scratch.harmonics);
        outgoing(self.degree, k * radius, &mut scratch.at_fit);
        let mut sum = c64::new(0.0, 0.0);
        let mut phase = c64::new(0.0, 1.0);
        for l in 0..=self.degree {
            let mut part = c64::new(0.0, 0.0);
            for j in l * l..(l + 1) * (l + 1) {
                let [re, im] = self.coefficients[j];
                part += c64::new(re, im) * scratch.harmonics[j];
            }
            sum += part * phase / scratch.at_fit[l];
            phase *= c64::new(0.0, 1.0);
        }
        let x = k * radius;
        sum * c64::new(x.cos(), x.sin()) / k
    }

    /// The pressure at `x` (relative to the centre).
    pub fn pressure(&self, radius: f64, x: [f64; 3], scratch: &mut Scratch) -> c64 {
        let kr = self.wavenumber * norm(x);
        self.delayed(radius, x, scratch) * c64::new(kr.cos(), -kr.sin())
    }

    /// Radiated power per unit modal velocity amplitude, `Σ|c_lm|²/(2ρc k²)` (W·s²/m²): the
    /// far field of each outgoing wave is `c_lm j^{l+1} e^{−jkr}/(kr) Y_lm`.
    pub fn power(&self, radius: f64, impedance: f64, scratch: &mut Scratch) -> f64 {
        let k = self.wavenumber;
        outgoing(self.degree, k * radius, &mut scratch.at_fit);
        let mut sum = 0.0;
        for l in 0..=self.degree {
            // |h_l(x)| = |h_l(x) e^{jx}|.
            let h = scratch.at_fit[l].norm();
            for j in l * l..(l + 1) * (l + 1) {
                let [re, im] = self.coefficients[j];
                sum += (re * re + im * im) / (h * h);
            }
        }
        sum / (2.0 * impedance * k * k)
    }
}

/// A field as its outgoing waves' coefficients `c_lm` at a wavenumber that may be complex:
/// a decaying mode's field, `p = Σ c_lm h_l(k r) Y_lm` with `ω = ck` complex. Such a field
/// grows outward as `e^{Im k r}`: what is heard at `r` left the body `r/c` earlier, when the
/// mode was that much louder.
#[derive(Clone, Debug)]
pub struct OutgoingSeries {
    pub wavenumber: c64,
    pub degree: usize,
    /// `c_lm`, in the order `l² + l + m`.
    pub outgoing: Vec<c64>,
}

impl OutgoingSeries {
    /// The field of the double layer `jump` at `wavenumber`, its pressure `scale` times its
    /// potential, about `centre`, to degree `degree`; the surface must lie inside the sphere
    /// of `radius`. Outside every point of the surface `G(x, y) = −jk Σ_l j_l(k|y|) h_l(k|x|)
    /// Σ_m Y_lm(x̂) Y_lm(ŷ)` (complex `k` too: both sides are entire in it), so
    /// `c_lm = −jk·scale ∫ μ(y) ∂/∂n_y [j_l(k|y|) Y_lm(ŷ)] dS_y`, the normal derivative by a
    /// central difference (its error `(ε/|y|)²`, under 1e-9 for the step used).
    pub fn of_jump(
        wavenumber: c64,
        degree: usize,
        radius: f64,
        centre: [f64; 3],
        space: &crate::acoustics::LinearSpace,
        jump: &[c64],
        scale: c64,
    ) -> Result<Self, MultipoleError> {
        use crate::acoustics::quadrature::TriangleRule;
        if degree > MAX_DEGREE {
            return Err(MultipoleError::Degree(degree));
        }
        let grid = space.grid();
        let c = nalgebra::Vector3::from(centre);
        let extent = grid
            .triangles()
            .iter()
            .flat_map(|t| t.vertices)
            .map(|v| (v - c).norm())
            .fold(0.0, f64::max);
        if extent >= radius {
            return Err(MultipoleError::Inside { extent, radius });
        }
        if jump.len() != space.dofs() {
            return Err(MultipoleError::JumpLength {
                got: jump.len(),
                want: space.dofs(),
            });
        }
        let k = wavenumber;
        let terms = (degree + 1) * (degree + 1);
        let step = 1e-5 * extent;
        let (mut y, mut j) = ([0.0; TERMS], [c64::new(0.0, 0.0); MAX_DEGREE + 1]);
        // j_l(k|y|) Y_lm(ŷ) at y (relative to the centre), for every term.
        let mut wave = |p: nalgebra::Vector3<f64>, out: &mut [c64; TERMS]| {
            let r = p.norm();
            harmonics(degree, [p.x / r, p.y / r, p.z / r], &mut y);
            regular(degree, k * r, &mut j);
            for (l, jl) in j.iter().enumerate().take(degree + 1) {
                let terms = l * l..(l + 1) * (l + 1);
                for (o, yi) in out[terms.clone()].iter_mut().zip(&y[terms]) {
                    *o = jl * yi;
                }
            }
        };
        let zero = c64::new(0.0, 0.0);
        let (mut plus, mut minus) = ([zero; TERMS], [zero; TERMS]);
        let mut sum = vec![zero; terms];
        let rule = TriangleRule::DEGREE_5;
        for (t, tri) in grid.triangles().iter().enumerate() {
            let dofs = space.triangle_dofs(t);
            for (l, w) in rule.points.iter().zip(rule.weights) {
                let mu: c64 = dofs
                    .iter()
                    .zip(l)
                    .filter_map(|(d, li)| d.map(|d| jump[d] * *li))
                    .sum();
                let p = tri.point(l) - c;
                wave(p + tri.normal * step, &mut plus);
                wave(p - tri.normal * step, &mut minus);
                let weight = mu * (w * tri.area / (2.0 * step));
                for (s, (a, b)) in sum.iter_mut().zip(plus.iter().zip(&minus)) {
                    *s += weight * (a - b);
                }
            }
        }
        let factor = c64::new(0.0, -1.0) * k * scale;
        Ok(Self {
            wavenumber,
            degree,
            outgoing: sum.into_iter().map(|s| s * factor).collect(),
        })
    }

    /// The pressure at `x` (relative to the centre, outside the surface's sphere).
    pub fn pressure(&self, x: [f64; 3]) -> c64 {
        let r = norm(x);
        let mut y = [0.0; TERMS];
        let mut h = [c64::new(0.0, 0.0); MAX_DEGREE + 1];
        harmonics(self.degree, x.map(|c| c / r), &mut y);
        let z = self.wavenumber * r;
        outgoing_complex(self.degree, z, &mut h);
        let phase = (c64::new(0.0, -1.0) * z).exp();
        (0..=self.degree)
            .flat_map(|l| (l * l..(l + 1) * (l + 1)).map(move |i| (l, i)))
            .map(|(l, i)| self.outgoing[i] * y[i] * h[l])
            .sum::<c64>()
            * phase
    }

    /// The field as heard at the real wavenumber `k`, kept on the sphere of `radius`: the
    /// same far field with the propagation delay taken out, `Σ c_lm j^{l+1} Y_lm / k`, so
    /// `c_lm k / wavenumber`. At a real wavenumber `k` itself, the field unchanged; for a
    /// decaying mode, its sound as the engine plays it (the delay put back by the
    /// microphone), whose energy over the decay is the mode's: `Σ |c_lm|² / (2ρc |k|²)`
    /// per unit velocity amplitude is what the mode's radiation damping takes.
    pub fn heard_at(&self, k: f64, radius: f64) -> Multipole {
        let mut h = [c64::new(0.0, 0.0); MAX_DEGREE + 1];
        outgoing(self.degree, k * radius, &mut h);
        let phase = c64::new((k * radius).cos(), -(k * radius).sin());
        let to_real = c64::new(k, 0.0) / self.wavenumber;
        let coefficients = (0..=self.degree)
            .flat_map(|l| (l * l..(l + 1) * (l + 1)).map(move |i| (l, i)))
            .map(|(l, i)| {
                let d = self.outgoing[i] * to_real * h[l] * phase;
                [d.re, d.im]
            })
            .collect();
        Multipole {
            wavenumber: k,
            degree: self.degree,
            coefficients,
        }
    }
}

fn norm(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// `n` points spread evenly over the sphere of radius `radius` (a Fibonacci lattice).
pub fn sphere_points(n: usize, radius: f64) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let s = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            [radius * s * phi.cos(), radius * s * phi.sin(), radius * z]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point source's pressure `e^{−jkR}/(4πR)` with `R` from `source`.
    fn point_source(k: f64, source: [f64; 3], x: [f64; 3]) -> c64 {
        let d = [x[0] - source[0], x[1] - source[1], x[2] - source[2]];
        let r = norm(d);
        c64::new((k * r).cos(), -(k * r).sin()) / (4.0 * std::f64::consts::PI * r)
    }

    #[test]
    fn harmonics_are_orthonormal() {
        // The lattice's mean is a quadrature with error O(1/n) for smooth integrands.
        let n = 40_000;
        let pts = sphere_points(n, 1.0);
        let l = 6;
        let terms = (l + 1) * (l + 1);
        let mut gram = vec![0.0; terms * terms];
        let mut y = [0.0; TERMS];
        for p in &pts {
            harmonics(l, *p, &mut y);
            for a in 0..terms {
                for b in 0..terms {
                    gram[a * terms + b] += y[a] * y[b] * 4.0 * std::f64::consts::PI / n as f64;
                }
            }
        }
        for a in 0..terms {
            for b in 0..terms {
                let want = f64::from(a == b);
                assert!((gram[a * terms + b] - want).abs() < 2e-3, "{a} {b}");
            }
        }
    }

    #[test]
    fn outgoing_matches_the_closed_forms() {
        let x = 1.7;
        let mut h = [c64::new(0.0, 0.0); 3];
        outgoing(2, x, &mut h);
        // h_l⁽²⁾ = j_l − j y_l from the closed forms of j_1, y_1, j_2, y_2.
        let (s, c) = (x.sin(), x.cos());
        let j1 = s / (x * x) - c / x;
        let y1 = -c / (x * x) - s / x;
        let h1 = c64::new(j1, -y1) * c64::new(c, s);
        assert!((h[1] - h1).norm() < 1e-12);
        let j2 = (3.0 / (x * x) - 1.0) * s / x - 3.0 * c / (x * x);
        let y2 = -(3.0 / (x * x) - 1.0) * c / x - 3.0 * s / (x * x);
        let h2 = c64::new(j2, -y2) * c64::new(c, s);
        assert!((h[2] - h2).norm() < 1e-12);
    }

    #[test]
    fn the_regular_bessel_functions_match_their_closed_forms_and_recurrence() {
        let mut j = [c64::new(0.0, 0.0); MAX_DEGREE + 1];
        for x in [1e-4, 0.3, std::f64::consts::PI, 4.2, 11.0] {
            regular(MAX_DEGREE, c64::new(x, 0.0), &mut j);
            // The closed form cancels to nothing at small x: there its series.
            let j2 = if x < 0.01 {
                x * x / 15.0 * (1.0 - x * x / 14.0)
            } else {
                (3.0 / (x * x) - 1.0) * x.sin() / x - 3.0 * x.cos() / (x * x)
            };
            assert!(
                (j[2].re - j2).abs() < 1e-12 * j2.abs().max(1e-6),
                "x = {x}: {}",
                j[2]
            );
            // The three-term recurrence holds at every degree, far below x too.
            for l in 1..MAX_DEGREE {
                let lhs = j[l - 1] + j[l + 1];
                let rhs = j[l] * ((2 * l + 1) as f64 / x);
                assert!(
                    (lhs - rhs).norm() <= 1e-12 * rhs.norm() + 1e-300,
                    "x = {x}, l = {l}"
                );
            }
        }
    }

    #[test]
    fn a_double_layer_expands_into_the_bem_pressure_outside_its_sphere() {
        use crate::acoustics::{Air, LinearSpace, Radiation, shapes};
        let space = LinearSpace::new(shapes::disk(0.05, 4).unwrap());
        let air = Air::default();
        let f = 2000.0;
        let bem = Radiation::new(&space, air, f).unwrap();
        // A breathing and a rocking part: a monopole and a dipole of like size.
        let jump = bem
            .jump_for_normal_velocity(|p, _| c64::new(1.0 + 30.0 * p.x, 0.0))
            .unwrap();
        let k = air.wavenumber(f);
        let scale = c64::new(0.0, -std::f64::consts::TAU * f * air.density);
        let radius = 0.06;
        let expand = |radius: f64, jump: &[c64]| {
            OutgoingSeries::of_jump(c64::new(k, 0.0), 12, radius, [0.0; 3], &space, jump, scale)
        };
        let field = expand(radius, &jump.0).unwrap().heard_at(k, radius);
        let mut scratch = Scratch::default();
        // Two quadratures of one smooth integral (the receiver's row by degree-4 rules, the
        // expansion by degree 5: (h/R)⁵ under 1e-7 from 15 cm) and the series cut at degree
        // 12: its tail (a/r)¹³ is 1e-8 from 20 cm of a 5 cm disk, and 8e-3 at 7.3 cm.
        let cases = [
            ([0.0, 0.0, 0.2], 1e-6),
            ([0.15, 0.05, -0.1], 1e-6),
            ([0.0, 0.3, 0.01], 1e-6),
            ([0.07, 0.0, 0.02], 8e-3),
        ];
        for (x, tolerance) in cases {
            let want = bem.pressure(&jump, nalgebra::Vector3::from(x)).unwrap();
            let got = field.pressure(radius, x, &mut scratch);
            let error = (got - want).norm() / want.norm();
            assert!(
                error < tolerance,
                "at {x:?}: {got} against {want} ({error:e})"
            );
        }
        let wrong = expand(0.04, &jump.0);
        assert!(matches!(wrong, Err(MultipoleError::Inside { .. })));
        let short = expand(radius, &jump.0[1..]);
        assert!(matches!(short, Err(MultipoleError::JumpLength { .. })));
    }

    #[test]
    fn the_radial_functions_continue_to_complex_arguments() {
        let (mut h, mut j) = (
            [c64::new(0.0, 0.0); MAX_DEGREE + 1],
            [c64::new(0.0, 0.0); MAX_DEGREE + 1],
        );
        let one = c64::new(1.0, 0.0);
        let jj = c64::new(0.0, 1.0);
        for z in [
            c64::new(0.3, 0.01),
            c64::new(4.2, 0.2),
            c64::new(11.0, 0.6),
            c64::new(2.5, 0.0),
        ] {
            outgoing_complex(MAX_DEGREE, z, &mut h);
            regular(MAX_DEGREE, z, &mut j);
            // Closed forms at degree 2: j₂ = (3/z² − 1) sin z/z − 3 cos z/z², and
            // h₂⁽²⁾ = j₂ − j y₂ with y₂ = −(3/z² − 1) cos z/z − 3 sin z/z².
            let (s, c) = (z.sin(), z.cos());
            let j2 = (one * 3.0 / (z * z) - one) * s / z - c * 3.0 / (z * z);
            let y2 = -(one * 3.0 / (z * z) - one) * c / z - s * 3.0 / (z * z);
            let h2 = (j2 - jj * y2) * (jj * z).exp();
            assert!((j[2] - j2).norm() < 1e-12 * j2.norm(), "z = {z}: {}", j[2]);
            assert!((h[2] - h2).norm() < 1e-12 * h2.norm(), "z = {z}: {}", h[2]);
            // The three-term recurrence at every degree, far below |z| too.
            for l in 1..MAX_DEGREE {
                let lhs = j[l - 1] + j[l + 1];
                let rhs = j[l] * (2 * l + 1) as f64 / z;
                assert!(
                    (lhs - rhs).norm() <= 1e-12 * rhs.norm() + 1e-300,
                    "z = {z}, l = {l}"
                );
            }
            // On the real axis, the real outgoing functions, and real regular ones.
            if z.im == 0.0 {
                let mut hr = [c64::new(0.0, 0.0); MAX_DEGREE + 1];
                outgoing(MAX_DEGREE, z.re, &mut hr);
                for l in 0..=MAX_DEGREE {
                    assert!((h[l] - hr[l]).norm() <= 1e-14 * hr[l].norm());
                    assert!(j[l].im == 0.0, "z = {z}, l = {l}: {}", j[l]);
                }
            }
        }
    }

    #[test]
    fn a_decaying_double_layer_expands_into_its_own_pressure_and_is_heard_as_it_decays() {
        use crate::acoustics::{Air, BandOperator, DecayingRadiation, LinearSpace, shapes};
        let space = LinearSpace::new(shapes::disk(0.05, 4).unwrap());
        let air = Air::default();
        let k = c64::new(36.6, 1.8);
        let operator = BandOperator::new(&space, [0.0, 45.0], &|| false, &mut |_, _| {}).unwrap();
        let bem = DecayingRadiation::new(&space, air, k, &operator, None).unwrap();
        let jump = bem
            .jump_for_normal_velocity(|p, _| c64::new(1.0 + 30.0 * p.x, 0.0))
            .unwrap();
        let scale = c64::new(0.0, -air.density) * k * air.sound_speed;
        let radius = 0.06;
        let series =
            OutgoingSeries::of_jump(k, 12, radius, [0.0; 3], &space, &jump.0, scale).unwrap();
        // The tolerances of the real frequency's expansion (the quadratures' and the series'
        // tail), the field growing outward as e^{Im k r} on both sides alike.
        for (x, tolerance) in [
            ([0.0, 0.0, 0.2], 1e-6),
            ([0.15, 0.05, -0.1], 1e-6),
            ([0.0, 0.3, 0.01], 1e-6),
        ] {
            let want = bem.pressure(&jump, nalgebra::Vector3::from(x)).unwrap();
            let got = series.pressure(x);
            let error = (got - want).norm() / want.norm();
            assert!(
                error < tolerance,
                "at {x:?}: {got} against {want} ({error:e})"
            );
        }
        // Heard at the real wavenumber: the far field with its delay taken out is the decaying
        // one's (2.4 m out the two differ by their near fields, l(l+1)/(2kr) of the disk's
        // dipole and quadrupole, under 2%), so its power is `Σ |c|² / (2ρc |k|²)`.
        let heard = series.heard_at(k.re, radius);
        let mut scratch = Scratch::default();
        let far = [0.4, -1.2, 2.0];
        let r = norm(far);
        let decayed = series.pressure(far) * (c64::new(0.0, 1.0) * k * r).exp() * r;
        let real = heard.delayed(radius, far, &mut scratch) * r;
        assert!(
            (decayed - real).norm() < 2e-2 * real.norm(),
            "{decayed} against {real}"
        );
        let rho_c = air.density * air.sound_speed;
        let want: f64 = series.outgoing.iter().map(|c| c.norm_sqr()).sum::<f64>()
            / (2.0 * rho_c * k.norm_sqr());
        let got = heard.power(radius, rho_c, &mut scratch);
        assert!((got / want - 1.0).abs() < 1e-12, "{got} against {want}");
    }

    #[test]
    fn an_offset_point_source_is_reproduced_outside_the_fit_sphere() {
        // Source 8 cm off centre, ka = 4: degree 12 reaches the series' truncation error
        // (ka)^L/L!-like decay well below 1e-4.
        let (k, a, radius) = (50.0, [0.05, 0.03, -0.05], 0.3);
        let degree = 12;
        let pts = sphere_points(2 * (degree + 1) * (degree + 1), radius);
        let values: Vec<c64> = pts.iter().map(|&p| point_source(k, a, p)).collect();
        let field = Multipole::fit(k, degree, radius, &pts, &values).unwrap();
        let mut s = Scratch::default();
        for x in [
            [0.0, 0.0, 1.0],
            [0.7, -0.4, 0.2],
            [0.0, 0.31, 0.0],
            [-2.0, 1.0, 3.0],
        ] {
            let want = point_source(k, a, x);
            let got = field.pressure(radius, x, &mut s);
            assert!(
                (got - want).norm() < 1e-4 * want.norm(),
                "{x:?}: {got} vs {want}"
            );
        }
        // |p| = 1/(4πr) far out: power ∫|p|² r² dΩ / (2ρc) = 1/(8πρc).
        let imp = 413.0;
        let power = field.power(radius, imp, &mut s);
        let want = 1.0 / (8.0 * std::f64::consts::PI * imp);
        assert!((power / want - 1.0).abs() < 1e-4, "{power} vs {want}");
    }

    #[test]
    fn the_far_field_is_the_delayed_pressure_far_out_and_carries_the_power() {
        // A field of every degree to 4 with arbitrary coefficients: `r p e^{jkr}` at r = 1e5
        // radii against the limit (the next term of each wave is O(l²/kr), under 1e-4 here),
        // and `∮|A|²/(2ρc) dΩ` against `Σ|c|²/(2ρc k²)` by 4,000 equal-area directions
        // (the lattice's O(1/n) on a smooth integrand).
        let (k, radius, imp) = (12.0, 0.25, 413.0);
        let degree = 4;
        let coefficients = (0..(degree + 1) * (degree + 1))
            .map(|i| {
                let i = i as f64;
                [(1.3 * i).sin(), (0.7 * i + 0.4).cos()]
            })
            .collect();
        let m = Multipole {
            wavenumber: k,
            degree,
            coefficients,
        };
        let mut s = Scratch::default();
        let far_out = 1e5 * radius;
        for u in sphere_points(7, 1.0) {
            let limit = m.far_field(radius, u, &mut s);
            let delayed = far_out * m.delayed(radius, u.map(|c| far_out * c), &mut s);
            assert!(
                (limit - delayed).norm() < 1e-4 * limit.norm(),
                "{limit} {delayed}"
            );
        }
        let n = 4000;
        let intensity: f64 = sphere_points(n, 1.0)
            .iter()
            .map(|&u| m.far_field(radius, u, &mut s).norm_sqr())
            .sum::<f64>()
            * 4.0
            * std::f64::consts::PI
            / n as f64
            / (2.0 * imp);
        let power = m.power(radius, imp, &mut s);
        assert!(
            (intensity / power - 1.0).abs() < 2e-3,
            "{intensity} {power}"
        );
    }

    #[test]
    fn a_monopole_radiates_its_power_with_a_breathing_phase() {
        let (k, radius, imp, power) = (20.0, 0.25, 413.0, 3e-4);
        let m = Multipole::monopole(k, radius, power, imp, 1.0);
        let mut s = Scratch::default();
        assert!((m.power(radius, imp, &mut s) / power - 1.0).abs() < 1e-12);
        // In the far field p e^{jkr} is along +j: the pressure of an accelerating source.
        let p = m.delayed(radius, [0.0, 0.0, 50.0], &mut s);
        assert!(p.re.abs() < 1e-3 * p.im.abs() && p.im > 0.0, "{p}");
    }
}
