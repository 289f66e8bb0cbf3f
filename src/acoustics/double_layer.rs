//! The double-layer potential of eq. 2: `φ(x) = ∫ μ(y) ∂G(x,y)/∂n_y dS_y` for `x` off the
//! surface, as a row over the space's coefficients. Triangles near `x` are split until the
//! kernel is smooth on each piece, so a receiver may come close to the surface.

use super::grid::Triangle;
use super::kernel::{Wavenumber, green_radial_derivative};
use super::quadrature::TriangleRule;
use super::space::LinearSpace;
use faer::c64;
use nalgebra::Vector3;

/// A piece is split while `x` is closer than this many of its diameters.
const SPLIT_BELOW: f64 = 3.0;
/// At most this many halvings of a triangle's size (4^8 pieces).
const MAX_DEPTH: u32 = 8;

/// Points of the rule each piece is integrated by ([`TriangleRule::DEGREE_4`]).
const RULE_POINTS: usize = 6;
const _: () = assert!(TriangleRule::DEGREE_4.points.len() == RULE_POINTS);

/// `∂G(x,y)/∂n_y = dG/dR · n·(y−x)/R`.
pub fn normal_derivative(k: f64, x: Vector3<f64>, y: Vector3<f64>, normal: Vector3<f64>) -> c64 {
    let d = y - x;
    let r = d.norm();
    green_radial_derivative(k, r) * (normal.dot(&d) / r)
}

/// Adds `∫ λ_j ∂G/∂n_y` over the piece of `t` with barycentric corners `corners` into
/// `out[0..3]`.
fn integrate_piece<K: Wavenumber>(
    t: &Triangle,
    corners: [[f64; 3]; 3],
    depth: u32,
    k: K,
    x: Vector3<f64>,
    out: &mut [c64; 3],
) {
    let at = |b: [f64; 3]| t.point(&b);
    let size = t.diameter * 0.5f64.powi(depth as i32);
    let centre: [f64; 3] =
        std::array::from_fn(|i| (corners[0][i] + corners[1][i] + corners[2][i]) / 3.0);
    if depth < MAX_DEPTH && (at(centre) - x).norm() < SPLIT_BELOW * size {
        let mid = |a: usize, b: usize| -> [f64; 3] {
            std::array::from_fn(|i| 0.5 * (corners[a][i] + corners[b][i]))
        };
        let (m01, m12, m20) = (mid(0, 1), mid(1, 2), mid(2, 0));
        for piece in [
            [corners[0], m01, m20],
            [m01, corners[1], m12],
            [m20, m12, corners[2]],
            [m01, m12, m20],
        ] {
            integrate_piece(t, piece, depth + 1, k, x, out);
        }
        return;
    }
    let area = t.area * 0.25f64.powi(depth as i32);
    let rule = TriangleRule::DEGREE_4;
    let (mut at_b, mut r, mut along) = (
        [[0.0; 3]; RULE_POINTS],
        [0.0; RULE_POINTS],
        [0.0; RULE_POINTS],
    );
    for (q, l) in rule.points.iter().enumerate() {
        // The rule's point in the parent's barycentric coordinates.
        at_b[q] = std::array::from_fn(|i| {
            l[0] * corners[0][i] + l[1] * corners[1][i] + l[2] * corners[2][i]
        });
        let d = at(at_b[q]) - x;
        r[q] = d.norm();
        along[q] = t.normal.dot(&d) / r[q];
    }
    // The phases a vector at a time: the one transcendental the kernel needs.
    let mut phase = [c64::new(0.0, 0.0); RULE_POINTS];
    k.phases(&r, &mut phase);
    for q in 0..RULE_POINTS {
        let g =
            k.green_radial_derivative_with(r[q], phase[q]) * (along[q] * rule.weights[q] * area);
        for j in 0..3 {
            out[j] += g * at_b[q][j];
        }
    }
}

/// The row `e_j(x) = ∫ ψ_j(y) ∂G(x,y)/∂n_y dS_y`, so that `φ(x) = Σ_j e_j μ_j`; at a real
/// wavenumber or a decaying mode's complex one.
pub fn row<K: Wavenumber>(space: &LinearSpace, k: K, x: Vector3<f64>) -> Vec<c64> {
    let mut e = vec![c64::new(0.0, 0.0); space.dofs()];
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for (t, tri) in space.grid().triangles().iter().enumerate() {
        let dofs = space.triangle_dofs(t);
        if dofs.iter().all(Option::is_none) {
            continue;
        }
        let mut local = [c64::new(0.0, 0.0); 3];
        integrate_piece(tri, identity, 0, k, x, &mut local);
        for (d, v) in dofs.iter().zip(local) {
            if let Some(d) = d {
                e[*d] += v;
            }
        }
    }
    e
}
