//! The mirror symmetries of a surface, and the BEM split by them.
//!
//! A surface that the mirrors in some of the planes `x = 0`, `y = 0`, `z = 0` map onto
//! itself (nodes onto nodes, triangles onto triangles, each normal onto its image's) has an
//! operator `W` that commutes with them. Its unknowns then split into the group's
//! characters: a jump even or odd under each mirror. Each character's block couples only its
//! own unknowns, one per orbit of nodes that the character does not force to zero, so a
//! system of `n` unknowns under two mirrors becomes four of about `n/4`: a sixteenth of the
//! LU's work, a quarter of every matrix's entries, and the same solution to rounding.
//!
//! Orbit `a`'s basis function in character `c` is `Σ χ_c(g) e_{g·a}` over its distinct
//! images, `χ_c(g) = ±1` the character's sign for the mirrors `g` applies. Block `c` is
//! `W_c[i, j] = Σ χ_c(g) W[a_i, g·a_j]`, from the representatives' columns alone (`W` is
//! symmetric): the band operator assembles and keeps only those.

use super::space::LinearSpace;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, MatRef, c64};
use nalgebra::Vector3;
use std::collections::HashMap;

/// Nodes closer than this fraction of the mesh size are one point (mirror images agree to
/// rounding, 1e-16 of the coordinates; neighbours are a mesh size apart).
const SAME_POINT: f64 = 1e-9;

/// One orbit of unknowns under the group: its distinct images and the mirrors (a bit mask
/// over [`Symmetry::mirrors`]) that make each, the representative (the image on the
/// positive side of every mirror) first.
#[derive(Clone, Debug)]
struct Orbit {
    images: Vec<(u8, usize)>,
    /// Mirrors that leave the representative where it is (the stabiliser's elements).
    fixed: Vec<u8>,
}

/// The mirror group of a [`LinearSpace`] and its characters' blocks.
#[derive(Clone, Debug)]
pub struct Symmetry {
    /// Axes (0 x, 1 y, 2 z) whose coordinate plane through the origin is a mirror.
    mirrors: Vec<usize>,
    /// Each mirror's map of the unknowns.
    maps: Vec<Vec<usize>>,
    orbits: Vec<Orbit>,
    /// Each unknown's orbit and the mirrors that take the orbit's representative to it.
    orbit_of: Vec<(usize, u8)>,
    /// For each character (a bit mask: the mirrors under which it is odd), the orbits it
    /// carries, in order: its block's unknowns.
    blocks: Vec<Vec<usize>>,
    dofs: usize,
}

/// `χ_c(g)`: −1 when the character is odd under an odd number of the mirrors applied.
fn sign(character: usize, element: u8) -> f64 {
    if (character as u32 & element as u32)
        .count_ones()
        .is_multiple_of(2)
    {
        1.0
    } else {
        -1.0
    }
}

impl Symmetry {
    /// The group of one element: a single block of every unknown.
    pub fn trivial(dofs: usize) -> Self {
        Self::from_mirrors(Vec::new(), Vec::new(), &vec![0.0; dofs])
    }

    /// The mirrors in the coordinate planes that map `space`'s surface onto itself.
    pub fn of(space: &LinearSpace) -> Self {
        let grid = space.grid();
        let scale = grid.mesh_size().max(f64::MIN_POSITIVE);
        let tolerance = SAME_POINT * scale;
        let cell = |p: Vector3<f64>| p.map(|c| (c / (1e3 * tolerance)).floor() as i64);
        let used = grid.used_nodes();
        let mut cells: HashMap<Vector3<i64>, Vec<usize>> = HashMap::new();
        for n in (0..grid.node_count()).filter(|&n| used[n]) {
            cells.entry(cell(grid.position(n))).or_default().push(n);
        }
        // The node at `p`, looked for in its cell and the cells about it.
        let node_at = |p: Vector3<f64>| -> Option<usize> {
            let c = cell(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let key = c + Vector3::new(dx, dy, dz);
                        for &n in cells.get(&key).into_iter().flatten() {
                            if (grid.position(n) - p).norm() <= tolerance {
                                return Some(n);
                            }
                        }
                    }
                }
            }
            None
        };
        // Each triangle by its sorted nodes, with its normal.
        let normal_of: HashMap<[usize; 3], Vector3<f64>> = grid
            .triangles()
            .iter()
            .map(|t| {
                let mut n = t.nodes;
                n.sort_unstable();
                (n, t.normal)
            })
            .collect();
        let mut maps = Vec::new();
        let mut mirrors = Vec::new();
        'axis: for axis in 0..3 {
            let reflect = |mut p: Vector3<f64>| {
                p[axis] = -p[axis];
                p
            };
            let mut map = vec![usize::MAX; grid.node_count()];
            for n in (0..grid.node_count()).filter(|&n| used[n]) {
                match node_at(reflect(grid.position(n))) {
                    Some(m) => map[n] = m,
                    None => continue 'axis,
                }
            }
            // Each triangle's image must be a triangle whose normal is the reflected one, or
            // the jump would change sign.
            for t in grid.triangles() {
                let mut image = t.nodes.map(|n| map[n]);
                image.sort_unstable();
                match normal_of.get(&image) {
                    Some(n) if (n - reflect(t.normal)).norm() <= 1e-6 => {}
                    _ => continue 'axis,
                }
            }
            let dof_map: Vec<usize> = (0..space.dofs())
                .map(|d| space.dof(map[space.node(d)]))
                .collect::<Option<Vec<usize>>>()
                .expect("a mirror maps the rim onto the rim");
            maps.push(dof_map);
            mirrors.push(axis);
        }
        // The representative: the image farthest on the positive side of the mirrors, so
        // that the representatives fill one corner of the surface.
        let side: Vec<f64> = (0..space.dofs())
            .map(|d| {
                let p = grid.position(space.node(d));
                mirrors.iter().map(|&axis| p[axis]).sum()
            })
            .collect();
        Self::from_mirrors(mirrors, maps, &side)
    }

    /// The group generated by commuting mirrors, each given by its map of the unknowns; each
    /// orbit represented by its image of the largest `side`.
    fn from_mirrors(mirrors: Vec<usize>, maps: Vec<Vec<usize>>, side: &[f64]) -> Self {
        let dofs = side.len();
        let elements = 1u8 << mirrors.len();
        let apply = |g: u8, mut d: usize| {
            for (bit, map) in maps.iter().enumerate() {
                if g & (1 << bit) != 0 {
                    d = map[d];
                }
            }
            d
        };
        let mut seen = vec![false; dofs];
        let mut orbits = Vec::new();
        for rep in 0..dofs {
            if seen[rep] {
                continue;
            }
            let first = (0..elements)
                .map(|g| apply(g, rep))
                .max_by(|&a, &b| side[a].total_cmp(&side[b]).then(b.cmp(&a)))
                .expect("the group has its identity");
            let mut images: Vec<(u8, usize)> = Vec::new();
            let mut fixed = Vec::new();
            for g in 0..elements {
                let d = apply(g, first);
                if d == first {
                    fixed.push(g);
                }
                if !images.iter().any(|&(_, e)| e == d) {
                    images.push((g, d));
                    seen[d] = true;
                }
            }
            orbits.push(Orbit { images, fixed });
        }
        let mut orbit_of = vec![(0, 0); dofs];
        for (o, orbit) in orbits.iter().enumerate() {
            for &(g, d) in &orbit.images {
                orbit_of[d] = (o, g);
            }
        }
        let blocks = (0..elements as usize)
            .map(|c| {
                (0..orbits.len())
                    .filter(|&o| orbits[o].fixed.iter().all(|&g| sign(c, g) > 0.0))
                    .collect()
            })
            .collect();
        Self {
            mirrors,
            maps,
            orbits,
            orbit_of,
            blocks,
            dofs,
        }
    }

    /// The axes whose coordinate planes are mirrors.
    pub fn mirrors(&self) -> &[usize] {
        &self.mirrors
    }

    /// Where mirror `m` (of [`Symmetry::mirrors`]) takes each unknown.
    pub fn mirror_map(&self, m: usize) -> &[usize] {
        &self.maps[m]
    }

    /// The unknowns of the whole surface.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Whether `other` splits the same unknowns into the same blocks (a factorisation or an
    /// operator made with one serves the other).
    pub fn matches(&self, other: &Symmetry) -> bool {
        self.dofs == other.dofs
            && self.mirrors == other.mirrors
            && self
                .blocks
                .iter()
                .map(Vec::len)
                .eq(other.blocks.iter().map(Vec::len))
    }

    /// Each character's unknowns.
    pub fn block_sizes(&self) -> Vec<usize> {
        self.blocks.iter().map(Vec::len).collect()
    }

    /// One unknown of each orbit: the rows of `W` the blocks are made from, in the order
    /// [`Symmetry::fold`] takes them.
    pub fn representatives(&self) -> Vec<usize> {
        self.orbits.iter().map(|o| o.images[0].1).collect()
    }

    /// Where the mirrors `g` (a bit mask over [`Symmetry::mirrors`]) take unknown `d`.
    pub fn apply(&self, g: u8, mut d: usize) -> usize {
        for (bit, map) in self.maps.iter().enumerate() {
            if g & (1 << bit) != 0 {
                d = map[d];
            }
        }
        d
    }

    /// Unknown `d`'s orbit (its index in [`Symmetry::representatives`]) and the mirrors
    /// that take the representative to it.
    pub fn orbit_of(&self, d: usize) -> (usize, u8) {
        self.orbit_of[d]
    }

    /// The blocks of a symmetric `W` from its representatives' columns
    /// (`columns[(a, o)] = W[a, rep(o)]`): `W_c[i, j] = Σ χ_c(g) W[g·a_j, a_i]`.
    pub fn fold(&self, columns: MatRef<'_, c64>) -> Vec<Mat<c64>> {
        assert_eq!(columns.ncols(), self.orbits.len(), "one column an orbit");
        assert_eq!(columns.nrows(), self.dofs, "one row an unknown");
        self.blocks
            .iter()
            .enumerate()
            .map(|(c, block)| {
                let mut w = Mat::<c64>::zeros(block.len(), block.len());
                for (i, &o) in block.iter().enumerate() {
                    let column = columns.col(o);
                    for (j, &p) in block.iter().enumerate() {
                        w[(i, j)] = self.orbits[p]
                            .images
                            .iter()
                            .map(|&(g, d)| column[d] * sign(c, g))
                            .sum();
                    }
                }
                w
            })
            .collect()
    }

    /// The blocks of the whole symmetric matrix `w`.
    pub fn fold_full(&self, w: MatRef<'_, c64>) -> Vec<Mat<c64>> {
        let reps = self.representatives();
        let columns = Mat::from_fn(self.dofs, reps.len(), |a, o| w[(a, reps[o])]);
        self.fold(columns.as_ref())
    }

    /// Each character's part of the columns `v`, on its block's unknowns.
    pub fn project(&self, v: MatRef<'_, c64>) -> Vec<Mat<c64>> {
        assert_eq!(v.nrows(), self.dofs, "one row an unknown");
        self.blocks
            .iter()
            .enumerate()
            .map(|(c, block)| {
                Mat::from_fn(block.len(), v.ncols(), |i, col| {
                    let images = &self.orbits[block[i]].images;
                    let sum: c64 = images.iter().map(|&(g, d)| v[(d, col)] * sign(c, g)).sum();
                    sum / images.len() as f64
                })
            })
            .collect()
    }

    /// The whole surface's columns from each character's part.
    pub fn expand(&self, parts: &[Mat<c64>]) -> Mat<c64> {
        let cols = parts.first().map_or(0, |p| p.ncols());
        let mut out = Mat::<c64>::zeros(self.dofs, cols);
        for (c, (block, part)) in self.blocks.iter().zip(parts).enumerate() {
            for (i, &o) in block.iter().enumerate() {
                for &(g, d) in &self.orbits[o].images {
                    let s = sign(c, g);
                    for col in 0..cols {
                        out[(d, col)] += part[(i, col)] * s;
                    }
                }
            }
        }
        out
    }
}

/// `W`'s LU block by block: the whole system's solution from the characters' solves.
#[derive(Debug)]
pub struct SymmetricLu {
    symmetry: std::sync::Arc<Symmetry>,
    blocks: Vec<PartialPivLu<c64>>,
}

impl SymmetricLu {
    /// Factorises each of `blocks` (from [`Symmetry::fold`]).
    pub fn new(symmetry: std::sync::Arc<Symmetry>, blocks: &[Mat<c64>]) -> Self {
        let blocks = blocks.iter().map(|w| w.partial_piv_lu()).collect();
        Self { symmetry, blocks }
    }

    /// The unknowns of the whole system.
    pub fn dofs(&self) -> usize {
        self.symmetry.dofs()
    }

    pub fn symmetry(&self) -> &Symmetry {
        &self.symmetry
    }

    /// Each character's factorisation.
    pub fn blocks(&self) -> &[PartialPivLu<c64>] {
        &self.blocks
    }

    /// `W⁻¹ rhs`.
    pub fn solve(&self, rhs: MatRef<'_, c64>) -> Mat<c64> {
        let parts: Vec<Mat<c64>> = self
            .symmetry
            .project(rhs)
            .iter()
            .zip(&self.blocks)
            .map(|(part, lu)| lu.solve(part))
            .collect();
        self.symmetry.expand(&parts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::{Air, Grid, hypersingular};
    use std::sync::Arc;

    fn norm(m: &Mat<c64>) -> f64 {
        m.norm_l2()
    }

    /// A square plate in z = 0 of `n` × `n` quads, each split along the diagonal through
    /// its corner nearest the centre: mirror-symmetric in x and y.
    fn plate(half: f64, n: usize) -> Grid {
        let at = |i: usize| -half + 2.0 * half * i as f64 / n as f64;
        let id = |i: usize, j: usize| i * (n + 1) + j;
        let nodes = (0..=n)
            .flat_map(|i| (0..=n).map(move |j| [at(i), at(j), 0.0]))
            .collect();
        let mut faces = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                let near = |c: usize| {
                    let (a, b) = (c / (n + 1), c % (n + 1));
                    at(a).abs() + at(b).abs()
                };
                let first = (0..4)
                    .min_by(|&a, &b| near(q[a]).total_cmp(&near(q[b])))
                    .unwrap();
                let [a, b, c, d] = [0, 1, 2, 3].map(|k| q[(first + k) % 4]);
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            }
        }
        Grid::new(nodes, faces).unwrap()
    }

    #[test]
    fn a_symmetric_surface_solves_by_blocks_as_a_whole() {
        // A plate in z = 0 (mirror in x and y; its normal, +z, is its mirror images' too;
        // the mirror in z would turn it over).
        let space = LinearSpace::new(plate(0.06, 8));
        let symmetry = Arc::new(Symmetry::of(&space));
        assert_eq!(symmetry.mirrors(), &[0, 1], "the plate's mirrors");
        let sizes = symmetry.block_sizes();
        assert_eq!(sizes.len(), 4);
        assert_eq!(sizes.iter().sum::<usize>(), space.dofs());
        let k = Air::default().wavenumber(2500.0);
        let w = hypersingular::assemble(&space, k);
        // W commutes with the mirrors: each block's solve is the whole solve's part.
        let rhs = Mat::from_fn(space.dofs(), 3, |r, c| {
            c64::new((r as f64 * 0.37 + c as f64).sin(), (r as f64 * 0.11).cos())
        });
        for m in 0..symmetry.mirrors().len() {
            let map = symmetry.mirror_map(m);
            let mut worst = 0.0f64;
            for a in 0..space.dofs() {
                for b in 0..space.dofs() {
                    worst = worst.max((w[(map[a], map[b])] - w[(a, b)]).norm());
                }
            }
            // The near pairs' rules are made alike for a pair and its images: rounding.
            assert!(worst < 1e-13 * w.norm_max(), "{:e}", worst / w.norm_max());
        }
        let whole = w.partial_piv_lu().solve(&rhs);
        let blocks = SymmetricLu::new(symmetry.clone(), &symmetry.fold_full(w.as_ref()));
        let split = blocks.solve(rhs.as_ref());
        // The commutation's rounding times the system's condition.
        let error = norm(&(&whole - &split)) / norm(&whole);
        assert!(error < 1e-11, "{error:e}");
        // Projection and expansion are inverse.
        let back = symmetry.expand(&symmetry.project(rhs.as_ref()));
        assert!(norm(&(&back - &rhs)) < 1e-14 * norm(&rhs));
    }

    #[test]
    fn the_band_operator_keeps_the_representatives_columns_and_gives_the_whole() {
        let space = LinearSpace::new(plate(0.06, 8));
        let symmetry = space.symmetry().clone();
        // A quarter of the unknowns, and the mirror planes' own.
        let orbits = symmetry.representatives().len();
        assert!(
            4 * orbits < space.dofs() + 4 * 15,
            "{orbits} of {}",
            space.dofs()
        );
        let air = Air::default();
        let band = [0.0, air.wavenumber(3000.0)];
        let op =
            crate::acoustics::BandOperator::new(&space, band, &|| false, &mut |_, _| {}).unwrap();
        for f in [700.0, 2300.0] {
            let k = air.wavenumber(f);
            let direct = hypersingular::assemble(&space, k);
            // The interpolant's error (under three times its tail) or rounding.
            let bound = 3.0 * op.tail().max(1e-14);
            let whole = op.at(k).unwrap();
            let error = norm(&(&direct - &whole)) / norm(&direct);
            assert!(error < bound, "{f} Hz: {error:e}");
            for (folded, exact) in op
                .folded(k)
                .unwrap()
                .iter()
                .zip(symmetry.fold_full(direct.as_ref()))
            {
                let error = norm(&(folded - &exact)) / norm(&exact);
                assert!(error < bound, "{f} Hz: a block off by {error:e}");
            }
        }
    }

    #[test]
    fn a_surface_without_mirrors_is_one_block() {
        // A triangle fan off the origin has no coordinate-plane mirror.
        let grid = Grid::new(
            vec![
                [0.10, 0.20, 0.0],
                [0.13, 0.21, 0.0],
                [0.12, 0.25, 0.01],
                [0.09, 0.24, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .unwrap();
        let symmetry = Symmetry::of(&LinearSpace::new(grid));
        assert!(symmetry.mirrors().is_empty());
        assert_eq!(symmetry.block_sizes().len(), 1);
        let trivial = Symmetry::trivial(5);
        assert_eq!(trivial.block_sizes(), vec![5]);
        assert_eq!(trivial.representatives(), vec![0, 1, 2, 3, 4]);
    }
}
