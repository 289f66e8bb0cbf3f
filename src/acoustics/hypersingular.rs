//! The hypersingular operator of eq. 3, `∂²G/∂n_p∂n_q`, in its Galerkin form on the linear
//! space, regularised by Maue's identity into weakly singular integrals of surface curls:
//!
//! `⟨ψ, W μ⟩ = ∫∫ G(x,y) [curl ψ(x) · curl μ(y) − k² (n_x·n_y) ψ(x) μ(y)] dS_y dS_x`,
//!
//! with `∂/∂n_x ∫ μ ∂G/∂n_y dS_y = −W μ`. The matrix is complex symmetric, and assembled so
//! exactly (each pair of triangles once), which keeps the discrete transfer reciprocal.

use super::grid::Triangle;
use super::kernel::{Wavenumber, green_regular_part, phases};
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

/// Relative nudge of a pair's distance off the thresholds above.
const THRESHOLD_SLACK: f64 = 1e-9;

/// Points of the largest rule a pair uses on each side (degree 5's seven, near).
const MAX_POINTS: usize = 7;
const _: () = assert!(
    TriangleRule::DEGREE_5.points.len() <= MAX_POINTS
        && TriangleRule::DEGREE_4.points.len() <= MAX_POINTS
        && TriangleRule::DEGREE_2.points.len() <= MAX_POINTS
);
/// Quadrature pairs (outer point, inner point) of one pair of triangles, at most.
const MAX_PAIRS: usize = MAX_POINTS * MAX_POINTS;

/// What one test triangle `a` and one trial triangle `b` contribute that does not depend on
/// the wavenumber: the rules' points and weights, the distances between them, the curls'
/// and normals' products and, for a near pair, the inner integral of `1/R` in closed form.
struct PairGeometry {
    near: bool,
    /// Points of the rule on each side.
    points: usize,
    normals: f64,
    curls: [[f64; 3]; 3],
    /// Each outer point's weight times `a`'s area, and that times its hat functions.
    outer: [f64; MAX_POINTS],
    outer_hats: [[f64; 3]; MAX_POINTS],
    /// Near pairs: each outer point's inner integral of `λ_j/(4πR)` over `b`, in closed form.
    singular: [[f64; 3]; MAX_POINTS],
    /// `|x − y|` for outer point `x` and inner point `y`, at `x · points + y`.
    distance: [f64; MAX_PAIRS],
    /// The inner weight times `b`'s area and the hat functions `λ_j(y)`; for a far pair also
    /// over `4πR`, so that the kernel it takes is the phase `e^{−jkR}` alone.
    inner: [[f64; 3]; MAX_PAIRS],
}

impl PairGeometry {
    fn new(a: &Triangle, b: &Triangle) -> Self {
        let size = 0.5 * (a.diameter + b.diameter);
        // A regular mesh puts many pairs exactly on a threshold; taken off it by more than
        // rounding, they fall the same side as their mirror images.
        let ratio = (a.centroid - b.centroid).norm() / size * (1.0 + THRESHOLD_SLACK);
        let near = ratio < NEAR;
        let rule = if near {
            TriangleRule::DEGREE_5
        } else if ratio < MIDDLE {
            TriangleRule::DEGREE_4
        } else {
            TriangleRule::DEGREE_2
        };
        let points = rule.points.len();
        let mut g = Self {
            near,
            points,
            normals: a.normal.dot(&b.normal),
            curls: std::array::from_fn(|i| std::array::from_fn(|j| a.curls[i].dot(&b.curls[j]))),
            outer: [0.0; MAX_POINTS],
            outer_hats: [[0.0; 3]; MAX_POINTS],
            singular: [[0.0; 3]; MAX_POINTS],
            distance: [0.0; MAX_PAIRS],
            inner: [[0.0; 3]; MAX_PAIRS],
        };
        let mut ys = [nalgebra::Vector3::zeros(); MAX_POINTS];
        for (y, l) in ys.iter_mut().zip(rule.points) {
            *y = b.point(l);
        }
        for (x_at, (lx, wx)) in rule.points.iter().zip(rule.weights).enumerate() {
            let x = a.point(lx);
            g.outer[x_at] = wx * a.area;
            g.outer_hats[x_at] = lx.map(|l| l * wx * a.area);
            if near {
                let singular = inverse_distance(x, &b.vertices, b.normal);
                g.singular[x_at] = std::array::from_fn(|j| {
                    // λ_j is zero at the next vertex; extend it affinely to the foot.
                    let at_foot = b.gradients[j].dot(&(singular.foot - b.vertices[(j + 1) % 3]));
                    (at_foot * singular.scalar + b.gradients[j].dot(&singular.vector)) / (4.0 * PI)
                });
            }
            for (y_at, ((ly, wy), y)) in rule.points.iter().zip(rule.weights).zip(&ys).enumerate() {
                let q = x_at * points + y_at;
                let r = (x - y).norm();
                g.distance[q] = r;
                let scale = if near {
                    wy * b.area
                } else {
                    wy * b.area / (4.0 * PI * r)
                };
                g.inner[q] = ly.map(|l| l * scale);
            }
        }
        g
    }

    /// A near pair's kernel from the phases `e^{−jkR}`: `(e^{−jkR} − 1)/(4πR)`, whose
    /// difference loses nothing that matters (its rounding, `10⁻¹⁶/(4πR)`, is that of the
    /// `1/(4πR)` integrated beside it; quadrature points of two triangles are a fraction of
    /// their size apart or the same point, where the limit `−jk/(4π)` is taken). A far
    /// pair's kernel is the phase itself.
    fn regularise(&self, k: f64, kernel: &mut [c64]) {
        if !self.near {
            return;
        }
        for (g, &r) in kernel.iter_mut().zip(self.distances()) {
            *g = if r > 0.0 {
                (*g - 1.0) / (4.0 * PI * r)
            } else {
                green_regular_part(k, r)
            };
        }
    }

    /// Quadrature pairs.
    fn pairs(&self) -> usize {
        self.points * self.points
    }

    /// Distances of the quadrature pairs.
    fn distances(&self) -> &[f64] {
        &self.distance[..self.pairs()]
    }

    /// The 3×3 block at a wavenumber whose square is `k2`, given the kernel at each
    /// quadrature pair: `G − 1/(4πR)` for a near pair, `e^{−jkR}` for a far one.
    fn block(&self, kernel: &[c64], k2: c64) -> [[c64; 3]; 3] {
        let n = self.points;
        // Σ_x w_x Σ_j inner_j and Σ_x w_x λ_i(x) inner_j: the curls' term and the normals'.
        let mut total = c64::new(0.0, 0.0);
        let mut moments = [[c64::new(0.0, 0.0); 3]; 3];
        for x in 0..n {
            let mut inner = self.singular[x].map(|v| c64::new(v, 0.0));
            let row = x * n..(x + 1) * n;
            for (g, w) in kernel[row.clone()].iter().zip(&self.inner[row]) {
                for j in 0..3 {
                    inner[j] += g * w[j];
                }
            }
            total += (inner[0] + inner[1] + inner[2]) * self.outer[x];
            for (i, row) in moments.iter_mut().enumerate() {
                for j in 0..3 {
                    row[j] += inner[j] * self.outer_hats[x][i];
                }
            }
        }
        let normal_term = k2 * self.normals;
        std::array::from_fn(|i| {
            std::array::from_fn(|j| total * self.curls[i][j] - normal_term * moments[i][j])
        })
    }
}

/// A near pair's rules are not symmetric in its two triangles (the outer points on the test
/// triangle, the closed form over the trial one), so which tests is chosen alike for a pair
/// and its images in the coordinate planes' mirrors: the one whose centroid comes first by
/// `(|x|, |y|, |z|)`; two triangles that are each other's images take the mean of both ways.
/// A surface with mirrors then has an operator with them to rounding ([`super::symmetry`]).
/// Far pairs have the same points both ways: their block is the other's transpose.
struct OrientedPair {
    /// The geometry with its test triangle, and whether that is the pair's second.
    first: (PairGeometry, bool),
    /// For two mirror images, the pair the other way round too (each taken at half weight).
    second: Option<PairGeometry>,
}

/// A centroid's place in the order that picks a near pair's test triangle: to a
/// ten-thousandth of a micrometre (mirror images agree to rounding).
fn mirror_key(t: &Triangle) -> [i64; 3] {
    [t.centroid.x, t.centroid.y, t.centroid.z].map(|c| (c.abs() * 1e10).round() as i64)
}

impl OrientedPair {
    fn new(a: &Triangle, b: &Triangle, same: bool) -> Self {
        let forward = PairGeometry::new(a, b);
        if !forward.near || same {
            return Self {
                first: (forward, false),
                second: None,
            };
        }
        let (ka, kb) = (mirror_key(a), mirror_key(b));
        match ka.cmp(&kb) {
            std::cmp::Ordering::Less => Self {
                first: (forward, false),
                second: None,
            },
            std::cmp::Ordering::Equal => Self {
                first: (forward, false),
                second: Some(PairGeometry::new(b, a)),
            },
            std::cmp::Ordering::Greater => Self {
                first: (PairGeometry::new(b, a), true),
                second: None,
            },
        }
    }

    /// The geometries to integrate, each with whether its block is transposed into the
    /// pair's and the weight it takes.
    fn ways(&self) -> impl Iterator<Item = (&PairGeometry, bool, f64)> {
        let weight = if self.second.is_some() { 0.5 } else { 1.0 };
        let (g, swapped) = &self.first;
        std::iter::once((g, *swapped, weight))
            .chain(self.second.iter().map(move |g| (g, true, weight)))
    }
}

/// `block` (of the pair taken the other way round when `swapped`) as the pair's, times
/// `weight`.
fn as_pair_block(block: [[c64; 3]; 3], swapped: bool, weight: f64) -> [[c64; 3]; 3] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            if swapped {
                block[j][i] * weight
            } else {
                block[i][j] * weight
            }
        })
    })
}

/// The 3×3 block of one test triangle against one trial triangle at wavenumber `k`.
fn pair_block<K: Wavenumber>(geometry: &PairGeometry, k: K) -> [[c64; 3]; 3] {
    let mut kernel = [c64::new(0.0, 0.0); MAX_PAIRS];
    let kernel = &mut kernel[..geometry.pairs()];
    if geometry.near {
        for (g, &r) in kernel.iter_mut().zip(geometry.distances()) {
            *g = k.green_regular(r);
        }
    } else {
        k.phases(geometry.distances(), kernel);
    }
    geometry.block(kernel, k.squared())
}

/// Adds a pair's block to `half` at its unknowns (rim nodes have none), such that the
/// matrix is `half + halfᵀ` ([`symmetrise`]): so each pair writes only the columns of test
/// triangle `a`'s unknowns, which stay in cache while `b` runs over the surface. Two
/// triangles give the block both ways round; a triangle against itself its symmetric part
/// (the singular rule is not symmetric in x and y; its mean is).
fn scatter(
    half: &mut Mat<c64>,
    block: &[[c64; 3]; 3],
    rows: &[Option<usize>; 3],
    cols: &[Option<usize>; 3],
    same: bool,
) {
    for (i, di) in rows.iter().enumerate() {
        let Some(di) = *di else { continue };
        for (j, dj) in cols.iter().enumerate() {
            let Some(dj) = *dj else { continue };
            half[(dj, di)] += if same {
                (block[i][j] + block[j][i]) * 0.25
            } else {
                block[i][j]
            };
        }
    }
}

/// `half + halfᵀ`, in place.
fn symmetrise(half: &mut Mat<c64>) {
    let n = half.nrows();
    for b in 0..n {
        for a in b..n {
            let sum = half[(a, b)] + half[(b, a)];
            half[(a, b)] = sum;
            half[(b, a)] = sum;
        }
    }
}

/// The Galerkin matrix `W_ij = ⟨ψ_i, W ψ_j⟩` at wavenumber `k` (rad/m), on every core.
pub fn assemble(space: &LinearSpace, k: f64) -> Mat<c64> {
    assemble_with(space, k)
}

/// [`assemble`] at a complex wavenumber.
pub fn assemble_complex(space: &LinearSpace, k: c64) -> Mat<c64> {
    assemble_with(space, k)
}

/// Threads for `work` independent pieces: every core, at most one a piece.
fn cores(work: usize) -> usize {
    std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .min(work)
        .max(1)
}

fn assemble_with<K: Wavenumber>(space: &LinearSpace, k: K) -> Mat<c64> {
    let n = space.dofs();
    let triangles = space.grid().triangles();
    let dofs: Vec<[Option<usize>; 3]> = (0..triangles.len())
        .map(|t| space.triangle_dofs(t))
        .collect();
    let threads = cores(triangles.len());
    let part = |thread: usize| {
        let mut m = Mat::<c64>::zeros(n, n);
        // Interleaved rows balance the triangle of pairs a ≤ b between the threads.
        for a in (thread..triangles.len()).step_by(threads) {
            for b in a..triangles.len() {
                let pair = OrientedPair::new(&triangles[a], &triangles[b], a == b);
                for (geometry, swapped, weight) in pair.ways() {
                    let block = as_pair_block(pair_block(geometry, k), swapped, weight);
                    scatter(&mut m, &block, &dofs[a], &dofs[b], a == b);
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
    symmetrise(&mut total);
    total
}

/// Wavenumbers `centre ± offset` assembled together: `e^{−j(c ± δ)R} = e^{−jcR} e^{∓jδR}`,
/// so the pair costs one phase a distance beyond the centre's.
#[derive(Clone, Copy, Debug)]
struct Twins {
    offset: f64,
    /// Indices into the asked wavenumbers of `centre + offset` and `centre − offset`.
    plus: usize,
    minus: Option<usize>,
}

/// Pairs up wavenumbers placed symmetrically about `centre` (Chebyshev points are).
fn twins(ks: &[f64], centre: f64) -> Vec<Twins> {
    let scale = ks.iter().fold(0.0f64, |m, k| m.max(k.abs()));
    let mut taken = vec![false; ks.len()];
    let mut out = Vec::new();
    for i in 0..ks.len() {
        if taken[i] {
            continue;
        }
        taken[i] = true;
        let offset = ks[i] - centre;
        let minus = (i + 1..ks.len()).find(|&j| {
            !taken[j] && offset != 0.0 && (ks[j] - centre + offset).abs() <= 1e-13 * scale
        });
        if let Some(j) = minus {
            taken[j] = true;
        }
        out.push(Twins {
            offset,
            plus: i,
            minus,
        });
    }
    out
}

/// Steps of the pass over the pairs (about equal in pairs), with a cancellation check and a
/// progress report between each.
const STEPS: usize = 16;

/// [`assemble`] at each of `ks` (rad/m) in one pass over the pairs of triangles: each pair's
/// geometry (its points, distances and singular integrals) is found once for all of them,
/// and wavenumbers symmetric about the middle of `ks` share their phases. The wavenumbers
/// are shared out between the cores (or, when there are fewer than cores, the rows).
/// `cancelled()` is asked and `progress(done, total)` told between steps of the pass; `None`
/// if cancelled.
pub fn assemble_many(
    space: &LinearSpace,
    ks: &[f64],
    cancelled: &dyn Fn() -> bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Option<Vec<Mat<c64>>> {
    let all: Vec<usize> = (0..space.dofs()).collect();
    assemble_columns_many(space, ks, &all, cancelled, progress)
}

/// [`assemble_many`]'s columns `columns` alone (`out[(a, o)] = W[a, columns[o]]`): the pairs
/// of triangles that touch one of their unknowns, each pair of two such taken once (`W` is
/// symmetric). For the representatives of a surface's mirrors, a quarter of the matrix from
/// a little under half the pairs.
pub fn assemble_columns_many(
    space: &LinearSpace,
    ks: &[f64],
    columns: &[usize],
    cancelled: &dyn Fn() -> bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Option<Vec<Mat<c64>>> {
    let (n, m) = (space.dofs(), columns.len());
    if ks.is_empty() {
        return Some(Vec::new());
    }
    let mut column_of = vec![None; n];
    for (o, &d) in columns.iter().enumerate() {
        column_of[d] = Some(o);
    }
    let triangles = space.grid().triangles();
    let count = triangles.len();
    let dofs: Vec<[Option<usize>; 3]> = (0..count).map(|t| space.triangle_dofs(t)).collect();
    // Each triangle's corners' columns, and the triangles with any (in order).
    let own: Vec<[Option<usize>; 3]> = dofs
        .iter()
        .map(|t| t.map(|d| d.and_then(|d| column_of[d])))
        .collect();
    let touching: Vec<usize> = (0..count)
        .filter(|&t| own[t].iter().any(Option::is_some))
        .collect();
    let mut rank = vec![None; count];
    for (r, &t) in touching.iter().enumerate() {
        rank[t] = Some(r);
    }
    let lo = ks.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ks.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let centre = 0.5 * (lo + hi);
    let groups = twins(ks, centre);
    let threads = cores(touching.len().max(groups.len()));
    // Worker w takes groups w, w + threads, … over every row, or, with fewer groups than
    // cores, every group over rows w, w + threads, ….
    let by_groups = groups.len() >= threads;
    let mine = |w: usize| -> Vec<Twins> {
        if by_groups {
            groups.iter().copied().skip(w).step_by(threads).collect()
        } else {
            groups.clone()
        }
    };
    // Two matrices a pair of twins (the second empty for a wavenumber without one).
    let mut parts: Vec<(Vec<Twins>, Vec<Mat<c64>>)> = (0..threads)
        .map(|w| {
            let g = mine(w);
            let mats = g
                .iter()
                .flat_map(|pair| {
                    let (rows, cols) = if pair.minus.is_some() { (n, m) } else { (0, 0) };
                    [Mat::zeros(n, m), Mat::zeros(rows, cols)]
                })
                .collect();
            (g, mats)
        })
        .collect();
    // Steps of about equal numbers of pairs: the r-th touching triangle pairs with every
    // triangle but the touching ones before it.
    let total_pairs: usize = (0..touching.len()).map(|r| count - r).sum();
    let mut bounds = vec![0];
    let mut done = 0;
    for r in 0..touching.len() {
        done += count - r;
        if done * STEPS >= total_pairs * bounds.len() && r + 1 < touching.len() {
            bounds.push(r + 1);
        }
    }
    bounds.push(touching.len());
    bounds.dedup();
    let steps = bounds.len() - 1;
    let work = |w: usize, rows: std::ops::Range<usize>, part: &mut (Vec<Twins>, Vec<Mat<c64>>)| {
        let (mine, mats) = part;
        let stride = if by_groups { 1 } else { threads };
        let first = if by_groups {
            rows.start
        } else {
            rows.start + (w + threads - rows.start % threads) % threads
        };
        let mut centred = [c64::new(0.0, 0.0); MAX_PAIRS];
        let mut offset = [c64::new(0.0, 0.0); MAX_PAIRS];
        let mut kernel = [c64::new(0.0, 0.0); MAX_PAIRS];
        for r in (first..rows.end).step_by(stride) {
            let a = touching[r];
            for b in 0..count {
                // A pair of two touching triangles is taken once, by the first.
                if rank[b].is_some_and(|rb| rb < r) {
                    continue;
                }
                let both = rank[b].is_some() && b != a;
                let pair = OrientedPair::new(&triangles[a], &triangles[b], a == b);
                for (geometry, swapped, weight) in pair.ways() {
                    let q = geometry.pairs();
                    let put = |m: &mut Mat<c64>, block: [[c64; 3]; 3]| {
                        let block = as_pair_block(block, swapped, weight);
                        put_columns(
                            m,
                            &block,
                            (&dofs[a], &own[a]),
                            (&dofs[b], &own[b]),
                            a == b,
                            both,
                        );
                    };
                    phases(centre, geometry.distances(), &mut centred[..q]);
                    for (t, pair) in mine.iter().enumerate() {
                        phases(pair.offset, geometry.distances(), &mut offset[..q]);
                        let twins = [(Some(pair.plus), false), (pair.minus, true)];
                        for (slot, (index, conjugate)) in twins.into_iter().enumerate() {
                            let Some(index) = index else { continue };
                            for i in 0..q {
                                let o = if conjugate {
                                    offset[i].conj()
                                } else {
                                    offset[i]
                                };
                                kernel[i] = centred[i] * o;
                            }
                            let k = ks[index];
                            geometry.regularise(k, &mut kernel[..q]);
                            let block = geometry.block(&kernel[..q], c64::new(k * k, 0.0));
                            put(&mut mats[2 * t + slot], block);
                        }
                    }
                }
            }
        }
    };
    for step in 0..steps {
        if cancelled() {
            return None;
        }
        let rows = bounds[step]..bounds[step + 1];
        std::thread::scope(|s| {
            for (w, part) in parts.iter_mut().enumerate() {
                let rows = rows.clone();
                let work = &work;
                s.spawn(move || work(w, rows, part));
            }
        });
        progress(step + 1, steps);
    }
    let mut out: Vec<Option<Mat<c64>>> = (0..ks.len()).map(|_| None).collect();
    for (mine, mats) in parts {
        let mut mats = mats.into_iter();
        for pair in mine {
            let (plus, minus) = (mats.next(), mats.next());
            for (index, m) in [(Some(pair.plus), plus), (pair.minus, minus)] {
                let (Some(index), Some(m)) = (index, m) else {
                    continue;
                };
                match &mut out[index] {
                    Some(sum) => *sum += m,
                    slot => *slot = Some(m),
                }
            }
        }
    }
    Some(
        out.into_iter()
            .map(|w| w.unwrap_or_else(|| Mat::zeros(n, m)))
            .collect(),
    )
}

/// Adds a pair's block (`block[i][j]` for test corner `i` of `a`, trial corner `j` of `b`)
/// to the kept columns: `W[b_j, a_i]` into `a_i`'s column when it is kept, and, when `b`
/// has kept columns too (`both`), `W[a_i, b_j]` into `b_j`'s. A triangle against itself
/// gives its block's symmetric part (the singular rule is not symmetric in x and y; its
/// mean is).
fn put_columns(
    out: &mut Mat<c64>,
    block: &[[c64; 3]; 3],
    (a_dofs, a_columns): (&[Option<usize>; 3], &[Option<usize>; 3]),
    (b_dofs, b_columns): (&[Option<usize>; 3], &[Option<usize>; 3]),
    same: bool,
    both: bool,
) {
    for i in 0..3 {
        let Some(column) = a_columns[i] else { continue };
        let mut to = out.col_mut(column);
        for (j, dj) in b_dofs.iter().enumerate() {
            let Some(dj) = *dj else { continue };
            to[dj] += if same {
                (block[i][j] + block[j][i]) * 0.5
            } else {
                block[i][j]
            };
        }
    }
    if both {
        for j in 0..3 {
            let Some(column) = b_columns[j] else { continue };
            let mut to = out.col_mut(column);
            for (i, di) in a_dofs.iter().enumerate() {
                let Some(di) = *di else { continue };
                to[di] += block[i][j];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::shapes;

    #[test]
    fn many_wavenumbers_at_once_are_each_assembled_alone() {
        let space = LinearSpace::new(shapes::disk(0.05, 2).unwrap());
        // Twins about the middle (3 and 37, 12 and 28), the middle itself, and one alone.
        for ks in [vec![3.0, 12.0, 20.0, 28.0, 37.0, 25.5], vec![15.0]] {
            let many = assemble_many(&space, &ks, &|| false, &mut |_, _| {}).unwrap();
            assert_eq!(many.len(), ks.len());
            for (m, &k) in many.iter().zip(&ks) {
                let alone = assemble(&space, k);
                // The same quadrature; only the phases' product and the sums' order differ.
                let relative = (m - &alone).norm_l2() / alone.norm_l2();
                assert!(relative < 1e-14, "k = {k}: {relative:e}");
            }
        }
        assert!(assemble_many(&space, &[1.0, 2.0], &|| true, &mut |_, _| {}).is_none());
        let none = assemble_many(&space, &[], &|| false, &mut |_, _| {});
        assert_eq!(none.map(|v| v.len()), Some(0));
    }
}
