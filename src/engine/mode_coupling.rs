//! The damping between a body's modes that one damping ratio a mode leaves out, run per
//! sample: blocks of modes joined to each other, each a small dense symmetric matrix, whose
//! forces `f = −C v` come from the modes' velocities.
//!
//! The forces are explicit: each sample takes them from the velocity the modes are predicted
//! to have at its end, `v + h a`, which errs by `h² ȧ / 2`, a relative `(ωh)²/2` of a term
//! (2% at 2 kHz and 48 kHz). The terms are small beside the modes' own damping, which the
//! trapezoidal rule keeps implicit (a semi-definite whole; `c h` is below 1e-2 on the erhu),
//! so the explicit part stays stable.

use super::simd::{Isa, PAD, Simd, WithSimd};
use super::trapezoid;
use crate::modal::air::CrossDamping;
use crate::modal::preset::DampingPreset;

/// The f32 lanes a block's columns are padded to: the widest vector's ([`PAD`] f64), so
/// every instruction set's vectors tile them.
const LANES: usize = 2 * PAD;

/// One block: its first slot (into the joined modes) and size, its padded width, and where
/// its columns and its forces start (in f32).
#[derive(Clone, Copy, Debug)]
struct Block {
    start: usize,
    size: usize,
    width: usize,
    matrix: usize,
    force: usize,
}

/// Blocks of modes damped together.
#[derive(Clone, Debug, Default)]
pub struct ModeCoupling {
    /// The joined modes, block by block.
    modes: Vec<u32>,
    blocks: Vec<Block>,
    /// Minus each block's matrix by columns, each column padded with zeros to the block's
    /// width (symmetric, zero on its diagonal: each mode's own term is its own damping), the
    /// blocks one after another.
    matrix: Vec<f32>,
    /// This sample's predicted velocities, by slot, and forces, by block (padded).
    velocity: Vec<f32>,
    force: Vec<f32>,
    /// Each slot's place in `force`.
    lane: Vec<u32>,
    /// How many terms of the blocks' matrices are not padding.
    terms: usize,
    /// The first joined mode, when the joined modes are consecutive in the blocks' order
    /// (as the coupled model lays the body's modes out): their velocities and forces are
    /// then read and written as slices.
    consecutive: Option<usize>,
}

/// The largest `h |c|` of a term the explicit rule runs. A block of two modes damped
/// together at their own rate `d` each and `c` between them, the modes' own terms implicit and
/// `c` explicit, multiplies their velocities each sample by `(1 − hd/2 ∓ hc)/(1 + hd/2)`,
/// stable while `h|c| ≤ 2`; the prediction `v + h a` and the modes' stiffness take some of
/// that margin, so a quarter of it. On the paper asset at 48 kHz the air's terms reach
/// 0.005 and the default preset's whole 0.008; under the paper's stiffness-proportional
/// damping (`C = 1e-4 K`), whose terms grow as ω², 0.27 at 3 kHz and 0.61-0.69 from 4 kHz.
pub const EXPLICIT_LIMIT: f64 = 0.5;

/// The largest prewarped `ω̃h` of a mode the explicit rule follows: its prediction `v + h a`
/// errs by a relative `(ω̃h)²/2` of its term, a half here. At 48 kHz every mode of the
/// erhu's band (to 5.7 kHz, `ω̃h` 0.78) is followed; at 11,025 Hz, where the modes near
/// the band's top are stepped at `ω̃h` up to 3, their blocks, run, pulled a bowed A4 to
/// 487 Hz; there the modes from 1.6 kHz up keep their own damping alone.
pub const FAST_LIMIT: f64 = 1.0;

/// The asset's damping between modes `cross` under `preset` on the modes the engine steps
/// (`kept`: asset indices in the kernel's order), each term scaled as the modes' own damping
/// is by the prewarp at step `h`, `c √(ω̃_a ω̃_b/(ω_a ω_b))` (`omega`: the asset's
/// frequencies); terms on a mode not stepped are left out.
pub fn stepped_terms(
    cross: &[CrossDamping],
    preset: DampingPreset,
    kept: &[usize],
    omega: &[f64],
    h: f64,
) -> Vec<(usize, usize, f64)> {
    let mut at = vec![None; omega.len()];
    for (i, &k) in kept.iter().enumerate() {
        at[k] = Some(i);
    }
    let warp = |m: usize| trapezoid::prewarp(omega[m], h) / omega[m];
    cross
        .iter()
        .filter_map(|c| {
            let (a, b) = ((*at.get(c.a)?)?, (*at.get(c.b)?)?);
            Some((a, b, c.under(preset) * (warp(c.a) * warp(c.b)).sqrt()))
        })
        .collect()
}

/// Each of `len` modes' block under `terms`: the least mode it is joined to through any
/// chain of them, or `None` for a mode damped alone.
pub fn blocks(terms: &[(usize, usize, f64)], len: usize) -> Vec<Option<usize>> {
    let mut parent = roots(terms, len);
    let mut joined = vec![false; len];
    for &(a, b, _) in terms.iter().filter(|t| t.0 < len && t.1 < len) {
        (joined[a], joined[b]) = (true, true);
    }
    (0..len)
        .map(|k| joined[k].then(|| root(&mut parent, k)))
        .collect()
}

/// Union-find parents of `len` modes joined by `terms` (each root the least of its set).
fn roots(terms: &[(usize, usize, f64)], len: usize) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..len).collect();
    for &(a, b, _) in terms.iter().filter(|t| t.0 < len && t.1 < len) {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra.max(rb)] = ra.min(rb);
    }
    parent
}

/// `k`'s root, halving the path on the way.
fn root(parent: &mut [usize], mut k: usize) -> usize {
    while parent[k] != k {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    k
}

impl ModeCoupling {
    /// The blocks that the terms `(a, b, c)` join (modes `a ≠ b` below `len`; `c` the force
    /// on each per unit velocity of the other, 1/s), for samples of `h` seconds; terms naming
    /// no pair of modes, or not finite, are left out. Modes joined through any chain of terms
    /// share a block. A block with a term of `h |c|` above [`EXPLICIT_LIMIT`], or a mode of
    /// prewarped `ω̃h` (`omega_h`, one a mode) above [`FAST_LIMIT`], is left out whole (its
    /// modes each keep their own damping, so a semi-definite whole stays so).
    /// Allocates: build it off the audio thread.
    pub fn new(terms: &[(usize, usize, f64)], len: usize, h: f64, omega_h: &[f64]) -> Self {
        let terms: Vec<(usize, usize, f64)> = terms
            .iter()
            .copied()
            .filter(|&(a, b, c)| a != b && a < len && b < len && c.is_finite())
            .collect();
        let mut parent = roots(&terms, len);
        let mut strongest = vec![0.0f64; len];
        let fast = |k: usize| omega_h.get(k).is_none_or(|&w| w.is_nan() || w > FAST_LIMIT);
        for &(a, b, c) in &terms {
            let r = root(&mut parent, a);
            let gain = if fast(a) || fast(b) {
                f64::INFINITY
            } else {
                h * c.abs()
            };
            strongest[r] = strongest[r].max(gain);
        }
        let terms: Vec<(usize, usize, f64)> = terms
            .into_iter()
            .filter(|&(a, _, _)| strongest[root(&mut parent, a)] <= EXPLICIT_LIMIT)
            .collect();
        let mut parent = roots(&terms, len);
        let mut joined: Vec<usize> = terms.iter().flat_map(|&(a, b, _)| [a, b]).collect();
        joined.sort_unstable();
        joined.dedup();
        let mut by_block: Vec<(usize, usize)> =
            joined.iter().map(|&k| (root(&mut parent, k), k)).collect();
        by_block.sort_unstable();
        let modes: Vec<u32> = by_block.iter().map(|&(_, k)| k as u32).collect();
        let mut blocks: Vec<Block> = Vec::new();
        let (mut matrix_at, mut force_at) = (0, 0);
        let mut s = 0;
        while s < by_block.len() {
            let size = by_block[s..]
                .iter()
                .take_while(|w| w.0 == by_block[s].0)
                .count();
            let width = size.div_ceil(LANES) * LANES;
            blocks.push(Block {
                start: s,
                size,
                width,
                matrix: matrix_at,
                force: force_at,
            });
            matrix_at += size * width;
            force_at += width;
            s += size;
        }
        let mut slot = vec![usize::MAX; len];
        for (s, &k) in modes.iter().enumerate() {
            slot[k as usize] = s;
        }
        let block_of = |s: usize| blocks.partition_point(|b| b.start <= s) - 1;
        let mut matrix = vec![0.0f32; matrix_at];
        for &(a, b, c) in &terms {
            let (sa, sb) = (slot[a], slot[b]);
            let block = blocks[block_of(sa)];
            let (ra, rb) = (sa - block.start, sb - block.start);
            for (row, column) in [(ra, rb), (rb, ra)] {
                matrix[block.matrix + column * block.width + row] -= c as f32;
            }
        }
        let lane = (0..modes.len())
            .map(|s| {
                let block = blocks[block_of(s)];
                (block.force + s - block.start) as u32
            })
            .collect();
        let n = modes.len();
        let consecutive = modes.first().map(|&m| m as usize).filter(|&first| {
            modes
                .iter()
                .enumerate()
                .all(|(s, &k)| k as usize == first + s)
        });
        Self {
            consecutive,
            modes,
            terms: blocks.iter().map(|b| b.size * b.size).sum(),
            blocks,
            matrix,
            velocity: vec![0.0; n],
            force: vec![0.0; force_at],
            lane,
        }
    }

    /// Whether any modes are joined.
    pub fn is_empty(&self) -> bool {
        self.modes.is_empty()
    }

    /// The modes joined, and how many terms of the blocks' matrices run each sample.
    pub fn size(&self) -> (usize, usize) {
        (self.modes.len(), self.terms)
    }

    /// Adds this sample's forces to `force`, from the modes' velocities `v` and accelerations
    /// `a` at its start, for a sample of `h` seconds, on `isa`'s vectors.
    #[inline]
    pub fn add_forces(&mut self, isa: Isa, v: &[f32], a: &[f32], h: f32, force: &mut [f32]) {
        let n = self.modes.len();
        match self.consecutive {
            Some(first) => {
                let (v, a) = (&v[first..first + n], &a[first..first + n]);
                for ((u, &v), &a) in self.velocity.iter_mut().zip(v).zip(a) {
                    *u = v + h * a;
                }
            }
            None => {
                for (u, &k) in self.velocity.iter_mut().zip(&self.modes) {
                    let k = k as usize;
                    *u = v[k] + h * a[k];
                }
            }
        }
        isa.dispatch(ForcesPass { coupling: self }, ForcesPass::scalar);
        match self.consecutive {
            Some(first) => {
                for b in &self.blocks {
                    let at = first + b.start;
                    for (f, &g) in force[at..at + b.size]
                        .iter_mut()
                        .zip(&self.force[b.force..b.force + b.size])
                    {
                        *f += g;
                    }
                }
            }
            None => {
                for (&k, &lane) in self.modes.iter().zip(&self.lane) {
                    force[k as usize] += self.force[lane as usize];
                }
            }
        }
    }
}

/// Each block's forces from its modes' predicted velocities, column by column (the matrix
/// is symmetric): each column an axpy over the block.
struct ForcesPass<'a> {
    coupling: &'a mut ModeCoupling,
}

impl ForcesPass<'_> {
    fn scalar(self) {
        let c = self.coupling;
        for b in &c.blocks {
            let out = &mut c.force[b.force..b.force + b.width];
            out.iter_mut().for_each(|f| *f = 0.0);
            let columns = &c.matrix[b.matrix..b.matrix + b.size * b.width];
            let velocity = &c.velocity[b.start..b.start + b.size];
            for (column, &u) in columns.chunks_exact(b.width).zip(velocity) {
                for (f, &m) in out.iter_mut().zip(column) {
                    *f += m * u;
                }
            }
        }
    }
}

impl WithSimd for ForcesPass<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let c = self.coupling;
        let lanes = S::F32_LANES;
        let (matrix, _) = S::as_simd_f32s(&c.matrix);
        let (force, _) = S::as_mut_simd_f32s(&mut c.force);
        let zero = simd.splat_f32s(0.0);
        for b in &c.blocks {
            let vectors = b.width / lanes;
            let columns = &matrix[b.matrix / lanes..b.matrix / lanes + b.size * vectors];
            let velocity = &c.velocity[b.start..b.start + b.size];
            let out = &mut force[b.force / lanes..b.force / lanes + vectors];
            // One lane group (every block of the erhu's): its sums held in registers, their
            // count a constant of the instruction set (two vectors under AVX2, one under
            // AVX-512).
            const MOST: usize = 2;
            if b.width == LANES && LANES / S::F32_LANES <= MOST {
                let vectors = LANES / S::F32_LANES;
                let mut sum = [zero; MOST];
                for (column, &u) in columns.chunks_exact(vectors).zip(velocity) {
                    let u = simd.splat_f32s(u);
                    for g in 0..vectors {
                        sum[g] = simd.mul_add_e_f32s(column[g], u, sum[g]);
                    }
                }
                out.copy_from_slice(&sum[..vectors]);
            } else {
                for f in out.iter_mut() {
                    *f = zero;
                }
                for (column, &u) in columns.chunks_exact(vectors).zip(velocity) {
                    let u = simd.splat_f32s(u);
                    for (f, &m) in out.iter_mut().zip(column) {
                        *f = simd.mul_add_e_f32s(m, u, *f);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The forces on `len` modes of velocities `v` (accelerations zero) under `terms`, added
    /// to `start`, on the widest instruction set and on the scalar loop.
    fn forces(terms: &[(usize, usize, f64)], v: &[f32], start: f32) -> [Vec<f32>; 2] {
        [Isa::detect(), Isa::Scalar].map(|isa| {
            let mut c = ModeCoupling::new(terms, v.len(), 1e-3, &vec![0.1; v.len()]);
            let mut force = vec![start; v.len()];
            c.add_forces(isa, v, &vec![0.0; v.len()], 1e-3, &mut force);
            force
        })
    }

    fn close(got: &[f32], want: &[f32]) -> bool {
        got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-5)
    }

    #[test]
    fn the_forces_are_the_terms_on_the_other_modes_velocities() {
        // Two blocks: {1, 4, 2} through a chain, {0, 3} alone; mode 5 free.
        let terms = [(1, 4, 2.0), (4, 2, -3.0), (0, 3, 5.0), (1, 2, 0.5)];
        assert_eq!(
            ModeCoupling::new(&terms, 6, 1e-3, &[0.1; 6]).size(),
            (5, 9 + 4)
        );
        let want = [
            -5.0 * 4.0,
            -(2.0 * 5.0 + 0.5 * 3.0),
            -(-3.0 * 5.0 + 0.5 * 2.0),
            -5.0 * 1.0,
            -(2.0 * 2.0 - 3.0 * 3.0),
            0.0,
        ];
        for got in forces(&terms, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 0.0) {
            assert!(close(&got, &want), "{got:?}");
        }
    }

    #[test]
    fn consecutive_modes_give_the_same_forces() {
        // Blocks {2, 3, 4} and {5, 6}: consecutive from mode 2.
        let terms = [(2, 3, 1.5), (3, 4, -0.5), (2, 4, 0.25), (5, 6, 2.0)];
        assert_eq!(
            ModeCoupling::new(&terms, 8, 1e-3, &[0.1; 8]).consecutive,
            Some(2)
        );
        let want = [
            1.0,
            1.0,
            1.0 - (1.5 * -2.0 + 0.25 * 3.0),
            1.0 - (1.5 * 1.0 - 0.5 * 3.0),
            1.0 - (0.25 * 1.0 - 0.5 * -2.0),
            1.0 - 2.0 * 4.0,
            1.0 - 2.0 * 0.5,
            1.0,
        ];
        for got in forces(&terms, &[9.0, 9.0, 1.0, -2.0, 3.0, 0.5, 4.0, 9.0], 1.0) {
            assert!(close(&got, &want), "{got:?}");
        }
    }

    #[test]
    fn a_block_wider_than_a_lane_group_is_summed_whole() {
        // A chain joining 20 modes: one block of 20, two lane groups.
        let terms: Vec<(usize, usize, f64)> = (0..19).map(|k| (k, k + 1, 1.0 + k as f64)).collect();
        let v: Vec<f32> = (0..20).map(|k| (k as f32 * 0.37).sin()).collect();
        let want: Vec<f32> = (0..20)
            .map(|k| {
                let below = if k > 0 { k as f32 * v[k - 1] } else { 0.0 };
                let above = if k < 19 {
                    (k + 1) as f32 * v[k + 1]
                } else {
                    0.0
                };
                -(below + above)
            })
            .collect();
        for got in forces(&terms, &v, 0.0) {
            assert!(close(&got, &want), "{got:?}");
        }
    }

    #[test]
    fn the_velocity_is_predicted_to_the_samples_end() {
        let mut c = ModeCoupling::new(&[(0, 1, 1.0)], 2, 1e-3, &[0.1; 2]);
        let mut force = [0.0f32; 2];
        c.add_forces(Isa::detect(), &[0.0, 1.0], &[0.0, 100.0], 0.01, &mut force);
        assert!((force[0] + 2.0).abs() < 1e-6, "{force:?}");
    }

    #[test]
    fn a_block_too_strong_for_the_explicit_rule_is_left_out_whole() {
        // {0, 1, 2} has a term of h|c| = 0.6; {3, 4} one of 0.3.
        let terms = [(0, 1, 100.0), (1, 2, 600.0), (3, 4, 300.0)];
        let c = ModeCoupling::new(&terms, 5, 1e-3, &[0.1; 5]);
        assert_eq!(c.size(), (2, 4));
        // ... and {3, 4} too once mode 4 is stepped too coarsely to be followed.
        let c = ModeCoupling::new(&terms, 5, 1e-3, &[0.1, 0.1, 0.1, 0.1, 1.5]);
        assert!(c.is_empty());
    }

    #[test]
    fn blocks_are_named_by_their_least_mode() {
        let block = blocks(&[(3, 1, 1.0), (5, 3, 1.0), (2, 4, 1.0), (6, 9, 1.0)], 7);
        assert_eq!(
            block,
            [None, Some(1), Some(2), Some(1), Some(2), Some(1), None]
        );
    }

    #[test]
    fn terms_naming_no_pair_are_left_out() {
        let c = ModeCoupling::new(
            &[(0, 0, 1.0), (0, 7, 1.0), (1, 2, f64::NAN)],
            3,
            1e-3,
            &[0.1; 3],
        );
        assert!(c.is_empty());
    }
}
