//! The hypersingular matrix `W(k)` over a band of wavenumbers, from assemblies at a few of
//! them: every entry is an entire function of `k`, so a Chebyshev interpolant in `k` gives
//! `W` at any wavenumber of the band to rounding, and a sweep of the band (the air's load at
//! forty frequencies, each mode's field at its own) needs a few assemblies instead of one a
//! frequency.
//!
//! How few is set by the band and the size of the mesh's patches, not by the size of the
//! surface. Entry `(a, b)` gathers the kernel `e^{−jkR}/R` over the triangles about node `a`
//! against those about node `b`, so every `R` in it lies within `s` (the two patches' radii)
//! of the nodes' distance `r_ab`. Taken apart as `W_ab(k) = e^{−jk r_ab} S_ab(k)`, the smooth
//! factor `S_ab` varies as `e^{−jk(R − r_ab)}` does; its Chebyshev coefficients over a band of
//! half-width `h` fall as the Bessel functions `J_n(h s) ≤ (hs/2)ⁿ/n!` (Jacobi-Anger), and the
//! `k²` of Maue's second term costs two more points. The points are Chebyshev's of the second
//! kind, the interpolant barycentric (stable, and exact at the points); the samples' own
//! Chebyshev tail checks the count, and a band they do not resolve takes more.

use super::hypersingular;
use super::kernel::phases;
use super::space::LinearSpace;
use super::symmetry::Symmetry;
use faer::{Mat, c64};
use std::sync::Arc;

/// Size the estimate [`points_needed`] asks of the first Chebyshev coefficient it leaves
/// out. The estimate takes the patches' typical spread for every entry's, and lands at a
/// count whose measured error is about 1e5 times smaller than this (on the erhu's coarse
/// surface, 0-5 kHz: 12 points, 6e-12 against a direct assembly); the samples' tail
/// ([`TAIL`]) is what checks the count.
const TOLERANCE: f64 = 1e-6;

/// How far past its ends (relative to the top) a wavenumber still counts as in the band: a
/// frequency computed another way (a sweep's last point, `lo·(hi/lo)^1`) lands a few
/// rounding errors off the end.
const ENDS_SLACK: f64 = 1e-9;

/// Largest relative size of the last two Chebyshev coefficients of the samples. The
/// interpolant's error is about the first coefficient it leaves out, which at this size
/// falls a hundred times or more from one point to the next: 1e-10 or less of `W`. The
/// solves multiply it by the system's condition (up to 1e3 near the air's resonances), to
/// 1e-7 of a load or a field, where the BEM's own discretisation error on these meshes is
/// 1e-4 or more (second order in the element size: 0.09% on the pulsating shell).
pub const TAIL: f64 = 1e-8;

/// The largest Bernstein ellipse about the band (its parameter: the sum of its semi-axes
/// over the band's half-width) in which the interpolant is asked at complex wavenumbers. At
/// 1.3 the ellipse reaches 0.27 of the half-width above the real axis, and the error is
/// at most `1.3ⁿ` times the band's (n the points, 12-20 here): under 2e-6 of `W` for a
/// tail of 1e-8 (the unit test measures it).
pub const COMPLEX_REACH: f64 = 1.3;

/// Points added when the tail is too large, and the most a band may take.
const MORE_POINTS: usize = 4;
const MAX_POINTS: usize = 64;

/// Fewest points, however small the band.
const MIN_POINTS: usize = 4;

/// Why a band operator cannot be built or asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BandError {
    #[error("wavenumber band {0:?} rad/m is not a finite ascending pair from zero up")]
    Band([f64; 2]),
    #[error("wavenumber {k} rad/m is outside the operator's band {band:?}")]
    Outside { k: f64, band: [f64; 2] },
    #[error("complex wavenumber {k} rad/m is too far from the operator's band {band:?}")]
    OutsideComplex { k: c64, band: [f64; 2] },
    #[error("the surface has no free nodes to carry a jump (it is all rim)")]
    NoUnknowns,
    #[error(
        "the band is not resolved by {points} Chebyshev points (their tail is {tail:.1e} of the matrix): too wide for the surface"
    )]
    Unresolved { points: usize, tail: f64 },
    #[error("cancelled")]
    Cancelled,
}

/// `W(k)` over `[k_lo, k_hi]`, kept as its demodulated samples at Chebyshev points: the
/// columns of the surface's mirror orbits' representatives, from which its symmetry makes
/// the rest (a quarter of the matrix under two mirrors).
pub struct BandOperator {
    band: [f64; 2],
    /// The Chebyshev points (rad/m), from the band's top down.
    points: Vec<f64>,
    /// Their barycentric weights.
    weights: Vec<f64>,
    /// `S(k_i) = W(k_i) e^{+jk_i r}` entry by entry, the representatives' columns.
    samples: Vec<Mat<c64>>,
    /// `r_ab`, the distance between the unknowns' nodes (m), the same columns.
    distance: Mat<f64>,
    symmetry: Arc<Symmetry>,
}

/// Chebyshev points for a band of half-width `half` (rad/m) on a surface of spread `s` (m):
/// the smallest `n` whose first omitted coefficient, `4 (hs/2)ⁿ/n!` (the tail's sum, past
/// its peak), is under the tolerance, and two for `k²`.
/// Past [`MAX_POINTS`] (and for a band that is not finite) it answers that.
pub fn points_needed(half: f64, s: f64) -> usize {
    let x = 0.5 * half * s;
    if !x.is_finite() {
        return MAX_POINTS;
    }
    let mut term = 4.0; // 4 (x)^n / n! at n = 0
    let mut n = 0;
    while n + 2 < MAX_POINTS && (n < MIN_POINTS || n as f64 <= x || term > TOLERANCE) {
        n += 1;
        term *= x / n as f64;
    }
    n + 2
}

impl BandOperator {
    /// The typical `|R − r_ab|` an entry meets (m): twice the mean over the nodes of the
    /// distance to the farthest vertex of a triangle they belong to. (The largest patch's
    /// would bound every entry, and overestimates the points by a third: the entries that
    /// carry the matrix are the near ones, whose distances are all small. The samples' own
    /// Chebyshev tail checks it.)
    pub fn spread(space: &LinearSpace) -> f64 {
        let grid = space.grid();
        let mut radius = vec![0.0f64; grid.node_count()];
        for t in grid.triangles() {
            for (i, &n) in t.nodes.iter().enumerate() {
                for v in &t.vertices {
                    radius[n] = radius[n].max((v - t.vertices[i]).norm());
                }
            }
        }
        let used: Vec<f64> = radius.into_iter().filter(|&r| r > 0.0).collect();
        2.0 * used.iter().sum::<f64>() / used.len().max(1) as f64
    }

    /// The assemblies an operator of `band` (rad/m) on `space` takes.
    pub fn points_for(space: &LinearSpace, band: [f64; 2]) -> usize {
        points_needed(0.5 * (band[1] - band[0]).abs(), Self::spread(space))
    }

    /// Assembles `W` at the Chebyshev points of `band` (rad/m), as many as the bound
    /// asks, and more while the samples' Chebyshev tail is above [`TAIL`], all of them in
    /// one pass over the pairs of triangles; `cancelled()` is asked and `progress(done,
    /// total)` told between the pass's steps.
    pub fn new(
        space: &LinearSpace,
        band: [f64; 2],
        cancelled: &dyn Fn() -> bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self, BandError> {
        // `with_points` refuses a band that is no band before it assembles anything.
        let mut count = Self::points_for(space, band);
        loop {
            let op = Self::with_points(space, band, count, cancelled, progress)?;
            let tail = op.tail();
            if tail <= TAIL {
                return Ok(op);
            }
            if count >= MAX_POINTS {
                return Err(BandError::Unresolved {
                    points: count,
                    tail,
                });
            }
            count = (count + MORE_POINTS).min(MAX_POINTS);
        }
    }

    /// The last two Chebyshev coefficients of the samples against the largest sample
    /// (Frobenius norms): how far the interpolant is from resolving the band.
    pub fn tail(&self) -> f64 {
        let count = self.points.len();
        let (n, m) = (self.distance.nrows(), self.distance.ncols());
        let intervals = (count - 1) as f64;
        let coefficient = |degree: usize| -> f64 {
            let mut c = Mat::<c64>::zeros(n, m);
            for (j, sample) in self.samples.iter().enumerate() {
                let end = if j == 0 || j == count - 1 { 0.5 } else { 1.0 };
                let weight = end * (std::f64::consts::PI * (degree * j) as f64 / intervals).cos();
                for b in 0..m {
                    for a in 0..n {
                        c[(a, b)] += sample[(a, b)] * weight;
                    }
                }
            }
            c.norm_l2() * 2.0 / intervals
        };
        let scale = self.samples.iter().map(|s| s.norm_l2()).fold(0.0, f64::max);
        if scale == 0.0 {
            return 0.0;
        }
        let last = (1..=2.min(count - 1))
            .map(|d| coefficient(count - d))
            .sum::<f64>();
        last / scale
    }

    /// [`BandOperator::new`] at `count` (at least 2) points however many it needs: for
    /// measuring how the interpolant converges.
    pub fn with_points(
        space: &LinearSpace,
        band: [f64; 2],
        count: usize,
        cancelled: &dyn Fn() -> bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self, BandError> {
        let count = count.max(2);
        let [lo, hi] = band;
        if !(lo >= 0.0 && hi > lo && hi.is_finite()) {
            return Err(BandError::Band(band));
        }
        let n = space.dofs();
        if n == 0 {
            return Err(BandError::NoUnknowns);
        }
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        let points: Vec<f64> = (0..count)
            .map(|i| mid + half * (std::f64::consts::PI * i as f64 / (count - 1) as f64).cos())
            .collect();
        let weights: Vec<f64> = (0..count)
            .map(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                if i == 0 || i == count - 1 {
                    0.5 * sign
                } else {
                    sign
                }
            })
            .collect();
        let grid = space.grid();
        let symmetry = space.symmetry().clone();
        let columns = symmetry.representatives();
        let distance = Mat::from_fn(n, columns.len(), |a, o| {
            (grid.position(space.node(a)) - grid.position(space.node(columns[o]))).norm()
        });
        let mut samples =
            hypersingular::assemble_columns_many(space, &points, &columns, cancelled, progress)
                .ok_or(BandError::Cancelled)?;
        for (w, &k) in samples.iter_mut().zip(&points) {
            modulate(w, &distance, k, true);
        }
        Ok(Self {
            band,
            points,
            weights,
            samples,
            distance,
            symmetry,
        })
    }

    /// The surface's symmetry the operator was made with.
    pub fn symmetry(&self) -> &Arc<Symmetry> {
        &self.symmetry
    }

    /// The band (rad/m).
    pub fn band(&self) -> [f64; 2] {
        self.band
    }

    /// The assemblies it holds.
    pub fn points(&self) -> usize {
        self.points.len()
    }

    /// Whether `k` lies in the band (its ends widened by rounding's share, where the
    /// interpolant is as good as at the ends).
    pub fn holds(&self, k: f64) -> bool {
        let [lo, hi] = self.band;
        let slack = ENDS_SLACK * hi;
        k >= lo - slack && k <= hi + slack
    }

    /// `W(k)`, interpolated; an error outside the band.
    pub fn at(&self, k: f64) -> Result<Mat<c64>, BandError> {
        Ok(self.unfold(&self.columns_at(k)?))
    }

    /// The whole `W` from its representatives' columns: `W[a, b] = W[g·a, rep]` for
    /// `b = g·rep` (W commutes with the mirrors, `g = g⁻¹`).
    fn unfold(&self, columns: &Mat<c64>) -> Mat<c64> {
        let n = self.distance.nrows();
        Mat::from_fn(n, n, |a, b| {
            let (o, g) = self.symmetry.orbit_of(b);
            columns[(self.symmetry.apply(g, a), o)]
        })
    }

    /// `W(k)`'s blocks by the surface's symmetry ([`Symmetry::fold`]), interpolated.
    pub fn folded(&self, k: f64) -> Result<Vec<Mat<c64>>, BandError> {
        Ok(self.symmetry.fold(self.columns_at(k)?.as_ref()))
    }

    /// Whether the complex `k` lies within the Bernstein ellipse of [`COMPLEX_REACH`] about
    /// the band, where the interpolant of an entire function is still near its samples'
    /// accuracy (the error grows there as the ellipse's parameter to the point count).
    pub fn holds_complex(&self, k: c64) -> bool {
        let [lo, hi] = self.band;
        let z = (k * 2.0 - c64::new(lo + hi, 0.0)) / (hi - lo);
        let root = (z * z - c64::new(1.0, 0.0)).sqrt();
        let rho = (z + root).norm().max((z - root).norm());
        rho.is_finite() && rho <= COMPLEX_REACH
    }

    /// `W(k)` at a complex wavenumber, interpolated (the entries are entire in `k`): for the
    /// air's resonances, which lie just above the real axis. An error outside
    /// [`BandOperator::holds_complex`].
    pub fn at_complex(&self, k: c64) -> Result<Mat<c64>, BandError> {
        Ok(self.unfold(&self.columns_at_complex(k)?))
    }

    /// `W(k)`'s blocks by the surface's symmetry at a complex wavenumber, interpolated.
    pub fn folded_complex(&self, k: c64) -> Result<Vec<Mat<c64>>, BandError> {
        Ok(self.symmetry.fold(self.columns_at_complex(k)?.as_ref()))
    }

    /// The representatives' columns of `W(k)` at a complex wavenumber, interpolated.
    fn columns_at_complex(&self, k: c64) -> Result<Mat<c64>, BandError> {
        if !self.holds_complex(k) {
            return Err(BandError::OutsideComplex { k, band: self.band });
        }
        let (n, m) = (self.distance.nrows(), self.distance.ncols());
        let terms: Vec<c64> = self
            .points
            .iter()
            .zip(&self.weights)
            .map(|(&p, &w)| c64::new(w, 0.0) / (k - c64::new(p, 0.0)))
            .collect();
        let total: c64 = terms.iter().sum();
        let mut columns = Mat::<c64>::zeros(n, m);
        for (sample, t) in self.samples.iter().zip(&terms) {
            let l = t / total;
            for b in 0..m {
                for a in 0..n {
                    columns[(a, b)] += sample[(a, b)] * l;
                }
            }
        }
        // e^{−jkr} = e^{−j Re k r} e^{Im k r}.
        let mut phase = vec![c64::new(0.0, 0.0); n];
        for b in 0..m {
            let r = self
                .distance
                .col(b)
                .try_as_col_major()
                .expect("an owned matrix is column-major");
            phases(k.re, r.as_slice(), &mut phase);
            for (a, (p, d)) in phase.iter().zip(r.as_slice()).enumerate() {
                columns[(a, b)] *= *p * (k.im * d).exp();
            }
        }
        Ok(columns)
    }

    /// The representatives' columns of `W(k)`, interpolated.
    fn columns_at(&self, k: f64) -> Result<Mat<c64>, BandError> {
        if !self.holds(k) {
            return Err(BandError::Outside { k, band: self.band });
        }
        let (n, m) = (self.distance.nrows(), self.distance.ncols());
        let mut out = match self.points.iter().position(|&p| p == k) {
            Some(i) => self.samples[i].clone(),
            None => {
                let terms: Vec<f64> = self
                    .points
                    .iter()
                    .zip(&self.weights)
                    .map(|(p, w)| w / (k - p))
                    .collect();
                let total: f64 = terms.iter().sum();
                let mut out = Mat::<c64>::zeros(n, m);
                for (sample, t) in self.samples.iter().zip(&terms) {
                    let l = t / total;
                    for b in 0..m {
                        let (to, from) = (out.col_mut(b).try_as_col_major_mut(), sample.col(b));
                        let to = to.expect("a fresh matrix is column-major").as_slice_mut();
                        for (o, s) in to.iter_mut().zip(from.iter()) {
                            *o += *s * l;
                        }
                    }
                }
                out
            }
        };
        modulate(&mut out, &self.distance, k, false);
        Ok(out)
    }
}

/// Multiplies `w` entry by entry by `e^{−jkr}` (or, to take it out, `e^{+jkr}`).
fn modulate(w: &mut Mat<c64>, distance: &Mat<f64>, k: f64, out: bool) {
    let n = distance.nrows();
    let mut phase = vec![c64::new(0.0, 0.0); n];
    for b in 0..distance.ncols() {
        let r = distance
            .col(b)
            .try_as_col_major()
            .expect("an owned matrix is column-major");
        phases(k, r.as_slice(), &mut phase);
        for (a, p) in phase.iter().enumerate() {
            w[(a, b)] *= if out { p.conj() } else { *p };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::shapes;

    #[test]
    fn the_point_count_grows_with_the_band_and_the_patches_not_the_mesh() {
        // A band of no width still takes the floor; a wide one on big patches takes more.
        assert_eq!(points_needed(0.0, 0.1), MIN_POINTS + 2);
        let narrow = points_needed(10.0, 0.02);
        let wide = points_needed(50.0, 0.08);
        assert!(narrow < wide, "{narrow} against {wide}");
        assert_eq!(points_needed(f64::INFINITY, 0.1), MAX_POINTS);
        assert_eq!(points_needed(1e6, 0.1), MAX_POINTS);
        // hs/2 = 2: 4·2ⁿ/n! falls below 1e-6 from the 14th coefficient on.
        assert_eq!(points_needed(50.0, 0.08), 16);
    }

    #[test]
    fn the_interpolant_is_the_assembly_between_the_points() {
        let space = LinearSpace::new(shapes::disk(0.05, 2).unwrap());
        let band = [0.0, 90.0];
        let op = BandOperator::new(&space, band, &|| false, &mut |_, _| {}).unwrap();
        for k in [3.7, 41.3, 88.9] {
            let direct = hypersingular::assemble(&space, k);
            let interpolated = op.at(k).unwrap();
            // Under the samples' tail, which bounds the first coefficient left out, times
            // the Lebesgue constant of Chebyshev points (under 3 at these counts), or the
            // sums' rounding.
            let relative = (&direct - &interpolated).norm_l2() / direct.norm_l2();
            assert!(
                relative < 3.0 * op.tail().max(1e-14),
                "k = {k}: {relative:e}"
            );
        }
        assert!(matches!(op.at(91.0), Err(BandError::Outside { .. })));
        assert!(matches!(op.at(f64::NAN), Err(BandError::Outside { .. })));
    }

    #[test]
    fn the_interpolant_reaches_complex_wavenumbers_near_the_band() {
        let space = LinearSpace::new(shapes::disk(0.05, 2).unwrap());
        let op = BandOperator::new(&space, [0.0, 90.0], &|| false, &mut |_, _| {}).unwrap();
        // On the real axis it is the real interpolant.
        let real = (&op.at_complex(c64::new(41.3, 0.0)).unwrap() - &op.at(41.3).unwrap()).norm_l2()
            / op.at(41.3).unwrap().norm_l2();
        assert!(real < 1e-13, "{real:e}");
        // Where the air's resonances lie (Im k a few percent of Re k) and out to the
        // ellipse's edge: within the bound of COMPLEX_REACH, 1.3ⁿ times the samples' tail.
        let bound = COMPLEX_REACH.powi(op.points() as i32) * op.tail().max(1e-14);
        for k in [
            c64::new(40.0, 1.0),
            c64::new(88.0, 3.0),
            c64::new(3.0, 2.0),
            c64::new(45.0, 11.0),
        ] {
            assert!(op.holds_complex(k), "{k}");
            let direct = hypersingular::assemble_complex(&space, k);
            let relative = (&direct - &op.at_complex(k).unwrap()).norm_l2() / direct.norm_l2();
            assert!(relative < bound, "k = {k}: {relative:e} against {bound:e}");
        }
        for k in [
            c64::new(45.0, 14.0),
            c64::new(-10.0, 0.0),
            c64::new(f64::NAN, 0.0),
        ] {
            assert!(matches!(
                op.at_complex(k),
                Err(BandError::OutsideComplex { .. })
            ));
        }
    }

    #[test]
    fn a_band_that_is_no_band_is_refused() {
        let space = LinearSpace::new(shapes::disk(0.05, 1).unwrap());
        for band in [
            [5.0, 5.0],
            [-1.0, 4.0],
            [0.0, f64::INFINITY],
            [f64::NAN, 3.0],
        ] {
            let e = BandOperator::new(&space, band, &|| false, &mut |_, _| {});
            assert!(matches!(e, Err(BandError::Band(_))), "{band:?}");
        }
        let e = BandOperator::new(&space, [0.0, 10.0], &|| true, &mut |_, _| {});
        assert!(matches!(e, Err(BandError::Cancelled)));
    }
}
