//! The hypersingular operator of eq. 3, `∂²G/∂n_p∂n_q`, in its Galerkin form on the linear
//! space, regularised by Maue's identity into weakly singular integrals of surface curls:
//!
//! `⟨ψ, W μ⟩ = ∫∫ G(x,y) [curl ψ(x) · curl μ(y) − k² (n_x·n_y) ψ(x) μ(y)] dS_y dS_x`,
//!
//! with `∂/∂n_x ∫ μ ∂G/∂n_y dS_y = −W μ`. The matrix is complex symmetric, and assembled so
//! exactly (each pair of triangles once), which keeps the discrete transfer reciprocal.

use super::grid::Triangle;
use super::kernel::{green, green_complex, green_regular_part, green_regular_part_complex};
use super::potential_integrals::inverse_distance;
use super::quadrature::TriangleRule;
use super::space::LinearSpace;
use faer::{Mat, c64};
use std::f64::consts::PI;

/// Pairs of triangles closer than this many mean diameters get the singular treatment: the
/// inner integral of `1/R` in closed form, the rest by Gauss rules.
const NEAR: f64 = 2.0;
/// Pairs closer than this (and not near) get degree-4 rules on both; farther, degree-2.
const MIDDLE: f64 = 6.0;

/// Points of the largest rule the far pairs use (degree 4's six), with room to spare.
const MAX_FAR_POINTS: usize = 8;
const _: () = assert!(
    TriangleRule::DEGREE_4.points.len() <= MAX_FAR_POINTS
        && TriangleRule::DEGREE_2.points.len() <= MAX_FAR_POINTS
);

/// A wavenumber: real (a frequency) or complex (a resonance).
trait Wavenumber: Copy + Send + Sync {
    fn green(self, r: f64) -> c64;
    fn green_regular(self, r: f64) -> c64;
    fn squared(self) -> c64;
}

impl Wavenumber for f64 {
    fn green(self, r: f64) -> c64 {
        green(self, r)
    }
    fn green_regular(self, r: f64) -> c64 {
        green_regular_part(self, r)
    }
    fn squared(self) -> c64 {
        c64::new(self * self, 0.0)
    }
}

impl Wavenumber for c64 {
    fn green(self, r: f64) -> c64 {
        green_complex(self, r)
    }
    fn green_regular(self, r: f64) -> c64 {
        green_regular_part_complex(self, r)
    }
    fn squared(self) -> c64 {
        self * self
    }
}

/// The 3×3 block of one test triangle `a` against one trial triangle `b`.
fn pair_block<K: Wavenumber>(a: &Triangle, b: &Triangle, k: K) -> [[c64; 3]; 3] {
    let normals = a.normal.dot(&b.normal);
    let curls: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| a.curls[i].dot(&b.curls[j])));
    let k2 = k.squared();
    let mut block = [[c64::new(0.0, 0.0); 3]; 3];
    let size = 0.5 * (a.diameter + b.diameter);
    let distance = (a.centroid - b.centroid).norm();
    let mut add = |lam_x: &[f64; 3], weight_x: f64, inner: &[c64; 3]| {
        let total: c64 = inner[0] + inner[1] + inner[2];
        for i in 0..3 {
            for j in 0..3 {
                block[i][j] +=
                    (total * curls[i][j] - inner[j] * (k2 * normals * lam_x[i])) * weight_x;
            }
        }
    };
    if distance < NEAR * size {
        let outer = TriangleRule::DEGREE_5;
        let inner_rule = TriangleRule::DEGREE_5;
        for (lx, wx) in outer.points.iter().zip(outer.weights) {
            let x = a.point(lx);
            let singular = inverse_distance(x, &b.vertices, b.normal);
            let mut inner: [c64; 3] = std::array::from_fn(|j| {
                // λ_j is zero at the next vertex; extend it affinely to the foot.
                let at_foot = b.gradients[j].dot(&(singular.foot - b.vertices[(j + 1) % 3]));
                let value = at_foot * singular.scalar + b.gradients[j].dot(&singular.vector);
                c64::new(value / (4.0 * PI), 0.0)
            });
            for (ly, wy) in inner_rule.points.iter().zip(inner_rule.weights) {
                let g = k.green_regular((x - b.point(ly)).norm()) * (wy * b.area);
                for j in 0..3 {
                    inner[j] += g * ly[j];
                }
            }
            add(lx, wx * a.area, &inner);
        }
    } else {
        let rule = if distance < MIDDLE * size {
            TriangleRule::DEGREE_4
        } else {
            TriangleRule::DEGREE_2
        };
        // The trial points once per pair, on the stack: this loop runs for every pair.
        let mut ys = [nalgebra::Vector3::zeros(); MAX_FAR_POINTS];
        for (y, l) in ys.iter_mut().zip(rule.points) {
            *y = b.point(l);
        }
        for (lx, wx) in rule.points.iter().zip(rule.weights) {
            let x = a.point(lx);
            let mut inner = [c64::new(0.0, 0.0); 3];
            for ((ly, wy), y) in rule.points.iter().zip(rule.weights).zip(&ys) {
                let g = k.green((x - y).norm()) * (wy * b.area);
                for j in 0..3 {
                    inner[j] += g * ly[j];
                }
            }
            add(lx, wx * a.area, &inner);
        }
    }
    block
}

/// The Galerkin matrix `W_ij = ⟨ψ_i, W ψ_j⟩` at wavenumber `k` (rad/m), on every core.
pub fn assemble(space: &LinearSpace, k: f64) -> Mat<c64> {
    assemble_with(space, k)
}

/// [`assemble`] at a complex wavenumber.
pub fn assemble_complex(space: &LinearSpace, k: c64) -> Mat<c64> {
    assemble_with(space, k)
}

fn assemble_with<K: Wavenumber>(space: &LinearSpace, k: K) -> Mat<c64> {
    let n = space.dofs();
    let triangles = space.grid().triangles();
    let dofs: Vec<[Option<usize>; 3]> = (0..triangles.len())
        .map(|t| space.triangle_dofs(t))
        .collect();
    let threads = std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .min(triangles.len());
    let part = |thread: usize| {
        let mut m = Mat::<c64>::zeros(n, n);
        // Interleaved rows balance the triangle of pairs a ≤ b between the threads.
        for a in (thread..triangles.len()).step_by(threads) {
            for b in a..triangles.len() {
                let block = pair_block(&triangles[a], &triangles[b], k);
                for (i, di) in dofs[a].iter().enumerate() {
                    let Some(di) = *di else { continue };
                    for (j, dj) in dofs[b].iter().enumerate() {
                        let Some(dj) = *dj else { continue };
                        if a == b {
                            // The singular rule is not symmetric in x and y; its mean is.
                            let sym = (block[i][j] + block[j][i]) * 0.5;
                            m[(di, dj)] += sym;
                        } else {
                            m[(di, dj)] += block[i][j];
                            m[(dj, di)] += block[i][j];
                        }
                    }
                }
            }
        }
        m
    };
    let mut parts: Vec<Mat<c64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads).map(|t| s.spawn(move || part(t))).collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("assembly thread"))
            .collect()
    });
    let mut total = parts.pop().unwrap_or_else(|| Mat::zeros(n, n));
    for p in parts {
        total += p;
    }
    total
}
