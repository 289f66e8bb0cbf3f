//! The free-space Green's function of the Helmholtz equation, with time dependence
//! `e^{jωt}`: `G(R) = e^{-jkR} / (4πR)`, and the pieces the quadratures need.

use faer::c64;
use pulp::{Simd, WithSimd};
use std::f64::consts::PI;

/// `e^{−jkR}` at each distance, a vector of sines and cosines at a time on the widest
/// instruction set the CPU has (runtime dispatch: four lanes with AVX2 and FMA, eight with
/// AVX-512), within an ulp or two of the scalar ones.
pub fn phases(k: f64, distances: &[f64], out: &mut [c64]) {
    pulp::Arch::new().dispatch(Phases { k, distances, out });
}

struct Phases<'a> {
    k: f64,
    distances: &'a [f64],
    out: &'a mut [c64],
}

impl WithSimd for Phases<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let k = simd.splat_f64s(self.k);
        let lanes = S::F64_LANES;
        let (mut sines, mut cosines) = ([0.0; 8], [0.0; 8]);
        for (r, o) in self.distances.chunks(lanes).zip(self.out.chunks_mut(lanes)) {
            let (s, c) = sin_cos(simd, simd.mul_f64s(k, simd.partial_load_f64s(r)));
            simd.partial_store_f64s(&mut sines[..lanes], s);
            simd.partial_store_f64s(&mut cosines[..lanes], c);
            for (i, o) in o.iter_mut().enumerate() {
                *o = c64::new(cosines[i], -sines[i]);
            }
        }
    }
}

/// Sine and cosine of each lane: the argument less the nearest multiple of π/2 (π/2 in three
/// parts whose products with a quadrant count below 2²⁰ are exact, as fdlibm's), then
/// fdlibm's minimax polynomials on [-π/4, π/4] and the quadrant's swap and signs.
// The constants as fdlibm publishes them, digits past a double's included.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn sin_cos<S: Simd>(simd: S, x: S::f64s) -> (S::f64s, S::f64s) {
    // 1.5·2⁵²: adding it rounds to an integer, which the mantissa's low bits then hold.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    const PIO2: [f64; 3] = [
        1.570_796_326_734_125_614_17,
        6.077_100_506_303_965_976_60e-11,
        2.022_266_248_711_166_455_80e-21,
    ];
    const SIN: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-1,
        8.333_333_333_322_489_461_24e-3,
        -1.984_126_982_985_794_931_34e-4,
        2.755_731_370_707_006_767_89e-6,
        -2.505_076_025_340_686_341_95e-8,
        1.589_690_995_211_550_102_21e-10,
    ];
    const COS: [f64; 6] = [
        4.166_666_666_666_660_190_37e-2,
        -1.388_888_888_887_410_957_49e-3,
        2.480_158_728_947_672_941_78e-5,
        -2.755_731_435_139_066_330_35e-7,
        2.087_572_321_298_174_827_90e-9,
        -1.135_964_755_778_819_482_65e-11,
    ];
    // No closures or iterator adaptors around the vector operations: they would be
    // compiled without the target features, their intrinsics becoming calls.
    let rounded = simd.add_f64s(
        simd.mul_f64s(x, simd.splat_f64s(std::f64::consts::FRAC_2_PI)),
        simd.splat_f64s(ROUND),
    );
    let q = simd.sub_f64s(rounded, simd.splat_f64s(ROUND));
    let mut r = x;
    for part in PIO2 {
        r = simd.sub_f64s(r, simd.mul_f64s(q, simd.splat_f64s(part)));
    }
    let z = simd.mul_f64s(r, r);
    let (mut ps, mut pc) = (simd.splat_f64s(SIN[5]), simd.splat_f64s(COS[5]));
    for i in (0..5).rev() {
        ps = simd.mul_add_e_f64s(ps, z, simd.splat_f64s(SIN[i]));
        pc = simd.mul_add_e_f64s(pc, z, simd.splat_f64s(COS[i]));
    }
    // sin r = r + r z (S1 + z (S2 + ...)).
    let sin = simd.mul_add_e_f64s(simd.mul_f64s(r, z), ps, r);
    // cos r = 1 - z/2 + z² (C1 + z (C2 + ...)), the 1 - z/2 split as fdlibm's.
    let one = simd.splat_f64s(1.0);
    let half_z = simd.mul_f64s(simd.splat_f64s(0.5), z);
    let w = simd.sub_f64s(one, half_z);
    let tail = simd.sub_f64s(simd.sub_f64s(one, w), half_z);
    let cos = simd.add_f64s(w, simd.mul_add_e_f64s(simd.mul_f64s(z, z), pc, tail));
    // The quadrant q mod 4: odd swaps sine and cosine; the sine is negative in 2 and 3, the
    // cosine in 1 and 2.
    let n = simd.and_u64s(simd.transmute_u64s_f64s(rounded), simd.splat_u64s(3));
    let (one_u, two_u) = (simd.splat_u64s(1), simd.splat_u64s(2));
    let odd = simd.equal_u64s(simd.and_u64s(n, one_u), one_u);
    let sin_negative = simd.equal_u64s(simd.and_u64s(n, two_u), two_u);
    let cos_negative = simd.equal_u64s(simd.and_u64s(simd.add_u64s(n, one_u), two_u), two_u);
    let (sin, cos) = (
        simd.select_f64s(odd, cos, sin),
        simd.select_f64s(odd, sin, cos),
    );
    let zero = simd.splat_f64s(0.0);
    (
        simd.select_f64s(sin_negative, simd.sub_f64s(zero, sin), sin),
        simd.select_f64s(cos_negative, simd.sub_f64s(zero, cos), cos),
    )
}

/// `G(R) = e^{-jkR} / (4πR)`.
pub fn green(k: f64, r: f64) -> c64 {
    let (s, c) = (k * r).sin_cos();
    c64::new(c, -s) / (4.0 * PI * r)
}

/// `G(R) - 1/(4πR)`: bounded, `-jk/(4π)` at `R = 0`, so plain Gauss rules integrate it over
/// the triangle that contains the singularity.
pub fn green_regular_part(k: f64, r: f64) -> c64 {
    if r * k < 1e-8 {
        return c64::new(-0.5 * k * k * r, -k) / (4.0 * PI);
    }
    let half = (0.5 * k * r).sin();
    // cos(kR) - 1 = -2 sin²(kR/2), without the cancellation.
    c64::new(-2.0 * half * half, -(k * r).sin()) / (4.0 * PI * r)
}

/// `dG/dR = -(1 + jkR) e^{-jkR} / (4πR²)`.
pub fn green_radial_derivative(k: f64, r: f64) -> c64 {
    let (s, c) = (k * r).sin_cos();
    green_radial_derivative_with(k, r, c64::new(c, -s))
}

/// [`green_radial_derivative`] given its phase `e^{-jkR}` (found a vector at a time by
/// [`phases`]).
pub fn green_radial_derivative_with(k: f64, r: f64, phase: c64) -> c64 {
    -(c64::new(1.0, k * r) * phase) / (4.0 * PI * r * r)
}

/// `G` at a complex wavenumber (a resonance: `Im k > 0` grows outward).
pub fn green_complex(k: c64, r: f64) -> c64 {
    (c64::new(0.0, -1.0) * k * r).exp() / (4.0 * PI * r)
}

/// `G − 1/(4πR)` at a complex wavenumber, by its series where `|kR|` is small.
pub fn green_regular_part_complex(k: c64, r: f64) -> c64 {
    let z = c64::new(0.0, -1.0) * k * r;
    if z.norm() < 1e-3 {
        // (e^z − 1)/R = −jk (1 + z/2 + z²/6 + z³/24 + …), finite at R = 0.
        let series = c64::new(1.0, 0.0) + z * (0.5 + z * (1.0 / 6.0 + z / 24.0));
        return c64::new(0.0, -1.0) * k * series / (4.0 * PI);
    }
    (z.exp() - c64::new(1.0, 0.0)) / (4.0 * PI * r)
}

/// A wavenumber: real (a frequency) or complex (a resonance, a decaying mode).
pub trait Wavenumber: Copy + Send + Sync {
    /// `e^{−jkR}` at each distance.
    fn phases(self, distances: &[f64], out: &mut [c64]);
    fn green_regular(self, r: f64) -> c64;
    fn squared(self) -> c64;
    /// `dG/dR` given its phase `e^{−jkR}`.
    fn green_radial_derivative_with(self, r: f64, phase: c64) -> c64;
}

impl Wavenumber for f64 {
    fn phases(self, distances: &[f64], out: &mut [c64]) {
        phases(self, distances, out);
    }
    fn green_regular(self, r: f64) -> c64 {
        green_regular_part(self, r)
    }
    fn squared(self) -> c64 {
        c64::new(self * self, 0.0)
    }
    fn green_radial_derivative_with(self, r: f64, phase: c64) -> c64 {
        green_radial_derivative_with(self, r, phase)
    }
}

impl Wavenumber for c64 {
    fn phases(self, distances: &[f64], out: &mut [c64]) {
        for (o, &r) in out.iter_mut().zip(distances) {
            *o = (c64::new(0.0, -1.0) * self * r).exp();
        }
    }
    fn green_regular(self, r: f64) -> c64 {
        green_regular_part_complex(self, r)
    }
    fn squared(self) -> c64 {
        self * self
    }
    fn green_radial_derivative_with(self, r: f64, phase: c64) -> c64 {
        -((c64::new(1.0, 0.0) + c64::new(0.0, r) * self) * phase) / (4.0 * PI * r * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vector_phases_are_the_scalar_ones() {
        // Every lane and a remainder, every quadrant, arguments from 1e-6 to 3,000 rad (a
        // microphone 30 m away at 5 kHz): a few ulps of the argument's size.
        let distances: Vec<f64> = (0..2_003)
            .map(|i| 1e-8 + 0.0149 * i as f64 + 1e-3 * ((i * 7919) % 13) as f64)
            .collect();
        let mut out = vec![c64::new(0.0, 0.0); distances.len()];
        for k in [1e-2, 1.0, 18.3, 91.7] {
            phases(k, &distances, &mut out);
            for (o, &r) in out.iter().zip(&distances) {
                let (s, c) = (k * r).sin_cos();
                let bound = 4.0 * f64::EPSILON * (k * r).max(1.0);
                assert!((o - c64::new(c, -s)).norm() < bound, "k R = {}: {o}", k * r);
            }
        }
        // The scalar build of the same polynomial.
        let mut scalar = vec![c64::new(0.0, 0.0); distances.len()];
        Phases {
            k: 91.7,
            distances: &distances,
            out: &mut scalar,
        }
        .with_simd(pulp::Scalar::new());
        for (o, &r) in scalar.iter().zip(&distances) {
            let (s, c) = (91.7 * r).sin_cos();
            assert!((o - c64::new(c, -s)).norm() < 4.0 * f64::EPSILON * (91.7 * r).max(1.0));
        }
    }

    #[test]
    fn the_regular_part_is_continuous_through_its_small_argument_branch() {
        let k = 30.0;
        for r in [1e-12, 1e-10, 3.3e-10, 1e-9, 1e-6, 1e-3, 0.1] {
            let direct = green(k, r) - c64::new(1.0 / (4.0 * PI * r), 0.0);
            let reg = green_regular_part(k, r);
            // The direct difference loses digits to cancellation at small R: compare absolutely.
            let tol = 1e-15 / r + 1e-12;
            assert!((direct - reg).norm() < tol, "R = {r}: {direct} vs {reg}");
        }
    }

    #[test]
    fn complex_wavenumbers_agree_with_real_ones_on_the_real_axis() {
        for r in [0.0, 1e-9, 1e-5, 0.01, 0.3] {
            let k = 37.0;
            let kc = c64::new(k, 0.0);
            if r > 0.0 {
                assert!((green_complex(kc, r) - green(k, r)).norm() < 1e-13 * green(k, r).norm());
            }
            let (a, b) = (green_regular_part_complex(kc, r), green_regular_part(k, r));
            assert!(
                (a - b).norm() < 1e-12 * b.norm().max(1.0),
                "R = {r}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn the_radial_derivative_matches_a_finite_difference() {
        let (k, r, h) = (20.0, 0.07, 1e-6);
        let fd = (green(k, r + h) - green(k, r - h)) / (2.0 * h);
        let exact = green_radial_derivative(k, r);
        assert!((fd - exact).norm() < 1e-7 * exact.norm());
    }
}
