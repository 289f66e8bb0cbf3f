//! Closed-form integrals of `1/R` over a flat triangle (Wilton, Rao, Glisson, Schaubert et al.,
//! IEEE Trans. Antennas Propag. 32, 1984), for an observation point anywhere, in the plane or
//! off it: the singular part of every near-field integral of the BEM.

use nalgebra::Vector3;

/// `∫_T 1/|x-y| dS_y` and `∫_T (y - ρ)/|x-y| dS_y`, where `ρ` is `x` projected on the
/// triangle's plane. With them, `∫_T λ(y)/R dS = λ(ρ) I0 + ∇λ · I1` for any affine `λ`.
#[derive(Clone, Copy, Debug)]
pub struct InverseDistance {
    pub scalar: f64,
    pub vector: Vector3<f64>,
    /// The projection `ρ`.
    pub foot: Vector3<f64>,
}

/// The integrals over the triangle `v` (counter-clockwise about `normal`) seen from `x`.
pub fn inverse_distance(
    x: Vector3<f64>,
    v: &[Vector3<f64>; 3],
    normal: Vector3<f64>,
) -> InverseDistance {
    let d = normal.dot(&(x - v[0]));
    let foot = x - normal * d;
    let ad = d.abs();
    let mut scalar = 0.0;
    let mut vector = Vector3::zeros();
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let edge = b - a;
        let length = edge.norm();
        let along = edge / length;
        // Outward in-plane normal of this edge.
        let out = along.cross(&normal);
        let l_plus = (b - foot).dot(&along);
        let l_minus = (a - foot).dot(&along);
        let p0 = (a - foot).dot(&out);
        let r0_sq = p0 * p0 + d * d;
        let r_plus = (x - b).norm();
        let r_minus = (x - a).norm();
        // ln((R+ + l+)/(R- + l-)). A sum R + l with l < 0 cancels; it equals R0²/(R - l).
        // The log is only ever multiplied by P0 or R0², so it is dropped on the edge's line.
        let sum = |r: f64, l: f64| if l >= 0.0 { r + l } else { r0_sq / (r - l) };
        let log = if r0_sq <= 1e-28 * length * length {
            0.0
        } else {
            (sum(r_plus, l_plus) / sum(r_minus, l_minus)).ln()
        };
        let angle = if ad > 0.0 {
            (p0 * l_plus / (r0_sq + ad * r_plus)).atan()
                - (p0 * l_minus / (r0_sq + ad * r_minus)).atan()
        } else {
            0.0
        };
        scalar += p0 * log - ad * angle;
        vector += out * (0.5 * (r0_sq * log + l_plus * r_plus - l_minus * r_minus));
    }
    InverseDistance {
        scalar,
        vector,
        foot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the triangle split into `n²` small ones, midpoint rule on each, with the
    /// observation point kept away from the small centroids.
    fn brute(x: Vector3<f64>, v: &[Vector3<f64>; 3], n: usize) -> (f64, Vector3<f64>) {
        let normal = (v[1] - v[0]).cross(&(v[2] - v[0])).normalize();
        let foot = x - normal * normal.dot(&(x - v[0]));
        let area = 0.5 * (v[1] - v[0]).cross(&(v[2] - v[0])).norm() / (n * n) as f64;
        let (e1, e2) = ((v[1] - v[0]) / n as f64, (v[2] - v[0]) / n as f64);
        let (mut s, mut w) = (0.0, Vector3::zeros());
        for i in 0..n {
            for j in 0..n - i {
                let base = v[0] + e1 * i as f64 + e2 * j as f64;
                let mut add = |c: Vector3<f64>| {
                    let r = (x - c).norm();
                    s += area / r;
                    w += (c - foot) * (area / r);
                };
                add(base + (e1 + e2) / 3.0);
                if i + j + 1 < n {
                    add(base + (e1 + e2) * (2.0 / 3.0));
                }
            }
        }
        (s, w)
    }

    #[test]
    fn closed_forms_match_brute_force_off_in_and_beside_the_plane() {
        let v = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.1, 0.0),
            Vector3::new(0.3, 0.8, 0.0),
        ];
        let normal = Vector3::z();
        for x in [
            Vector3::new(0.4, 0.3, 0.5),
            Vector3::new(0.4, 0.3, -0.05),
            Vector3::new(1.5, -0.7, 0.2),
            Vector3::new(2.0, 0.2, 0.0),
            // On the line of an edge, outside the triangle.
            Vector3::new(-1.0, -0.1, 0.0),
            Vector3::new(-1.0, -0.1, 0.3),
        ] {
            let exact = inverse_distance(x, &v, normal);
            let (s, w) = brute(x, &v, 400);
            // The midpoint rule on 160,000 pieces: second order, ~1e-5 here.
            assert!(
                (exact.scalar - s).abs() < 2e-5 * s,
                "{x:?}: {} vs {s}",
                exact.scalar
            );
            assert!(
                (exact.vector - w).norm() < 2e-5 * s,
                "{x:?}: {:?} vs {w:?}",
                exact.vector
            );
        }
    }

    #[test]
    fn the_integral_from_a_vertex_of_a_right_triangle_is_known() {
        // ∫ over the unit right isosceles triangle of 1/r from its right-angle corner:
        // ∫₀^{π/2} dθ / (cos θ + sin θ) = √2 ln(1 + √2) (polar coordinates).
        let v = [Vector3::zeros(), Vector3::x(), Vector3::y()];
        let x = Vector3::new(1e-14, 1e-14, 0.0);
        let exact = inverse_distance(x, &v, Vector3::z());
        assert!((exact.scalar - 2f64.sqrt() * (1.0 + 2f64.sqrt()).ln()).abs() < 1e-10);
    }
}
