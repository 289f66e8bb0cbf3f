//! The free-space Green's function of the Helmholtz equation, with time dependence
//! `e^{jωt}`: `G(R) = e^{-jkR} / (4πR)`, and the pieces the quadratures need.

use faer::c64;
use std::f64::consts::PI;

/// `e^{−jkR}` at each distance, four sines and cosines at a time (within an ulp or two of
/// the scalar ones).
pub fn phases(k: f64, distances: &[f64], out: &mut [c64]) {
    for (r, o) in distances.chunks(4).zip(out.chunks_mut(4)) {
        let mut lanes = [0.0; 4];
        lanes[..r.len()].copy_from_slice(r);
        let (s, c) = (wide::f64x4::from(lanes) * k).sin_cos();
        let (s, c) = (s.to_array(), c.to_array());
        for (i, o) in o.iter_mut().enumerate() {
            *o = c64::new(c[i], -s[i]);
        }
    }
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

/// [`green_radial_derivative`] given its phase `e^{-jkR}` (found four at a time by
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_phases_at_a_time_are_the_scalar_ones() {
        let distances: Vec<f64> = (0..11).map(|i| 0.037 * i as f64 + 1e-4).collect();
        let mut out = vec![c64::new(0.0, 0.0); distances.len()];
        let k = 91.7;
        phases(k, &distances, &mut out);
        for (o, &r) in out.iter().zip(&distances) {
            let (s, c) = (k * r).sin_cos();
            // Arguments up to 31 rad: a few ulps of the argument's size.
            assert!((o - c64::new(c, -s)).norm() < 1e-15, "R = {r}: {o}");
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
