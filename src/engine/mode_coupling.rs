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

/// One block, or consecutive blocks packed into one lane group: its first slot (into the
/// joined modes) and size, its padded width, and where its columns start (in f32).
#[derive(Clone, Copy, Debug)]
struct Block {
    start: usize,
    size: usize,
    width: usize,
    matrix: usize,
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
    /// The slots' velocities, accelerations and forces gathered, when the joined modes are
    /// not consecutive (or the arrays end within the padding), to `reach`.
    gathered: [Vec<f32>; 3],
    /// One past the last lane a block's forces are added to, from the first slot: each
    /// block adds its padded width, zeros past its own modes.
    reach: usize,
    /// How many terms of the blocks' matrices are not padding.
    terms: usize,
    /// The first joined mode, when the joined modes are consecutive in the blocks' order
    /// (as the coupled model lays the body's modes out): their forces are then added in
    /// place, with no gathering.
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
        // The blocks' sizes in order, then packed: consecutive blocks that fit one lane
        // group together run as one, zeros between them, since a block's fixed cost is
        // several of its columns'.
        let mut sizes: Vec<usize> = Vec::new();
        let mut s = 0;
        while s < by_block.len() {
            let size = by_block[s..]
                .iter()
                .take_while(|w| w.0 == by_block[s].0)
                .count();
            sizes.push(size);
            s += size;
        }
        let terms_run = sizes.iter().map(|n| n * n).sum();
        let mut blocks: Vec<Block> = Vec::new();
        let (mut matrix_at, mut start) = (0, 0);
        for &size in &sizes {
            match blocks.last_mut() {
                Some(last) if last.size + size <= LANES => last.size += size,
                _ => blocks.push(Block {
                    start,
                    size,
                    width: 0,
                    matrix: 0,
                }),
            }
            start += size;
        }
        for b in &mut blocks {
            b.width = b.size.div_ceil(LANES) * LANES;
            b.matrix = matrix_at;
            matrix_at += b.size * b.width;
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
        let reach = blocks.iter().map(|b| b.start + b.width).max().unwrap_or(0);
        let consecutive = modes.first().map(|&m| m as usize).filter(|&first| {
            modes
                .iter()
                .enumerate()
                .all(|(s, &k)| k as usize == first + s)
        });
        Self {
            gathered: std::array::from_fn(|_| vec![0.0; reach]),
            consecutive,
            modes,
            terms: terms_run,
            blocks,
            matrix,
            reach,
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
        if self.modes.is_empty() {
            return;
        }
        let n = self.modes.len();
        let in_place = self.consecutive.filter(|&first| {
            first + n <= v.len().min(a.len()) && first + self.reach <= force.len()
        });
        if let Some(first) = in_place {
            let pass = ForcesPass {
                blocks: &self.blocks,
                matrix: &self.matrix,
                v: &v[first..first + n],
                a: &a[first..first + n],
                h,
                force: &mut force[first..first + self.reach],
            };
            isa.dispatch(pass, ForcesPass::scalar);
            return;
        }
        // Modes not consecutive, or arrays too short for the blocks' padding: gathered.
        let [gv, ga, gf] = &mut self.gathered;
        for (s, &k) in self.modes.iter().enumerate() {
            (gv[s], ga[s]) = (v[k as usize], a[k as usize]);
        }
        gf.iter_mut().for_each(|f| *f = 0.0);
        let pass = ForcesPass {
            blocks: &self.blocks,
            matrix: &self.matrix,
            v: &gv[..n],
            a: &ga[..n],
            h,
            force: gf,
        };
        isa.dispatch(pass, ForcesPass::scalar);
        for (&k, &f) in self.modes.iter().zip(gf.iter()) {
            force[k as usize] += f;
        }
    }
}

/// Each block's forces added to its modes' from their predicted velocities `v + h a`,
/// column by column (the matrix is symmetric): each column an axpy over the block. Slot
/// `s` is `v[s]`, `a[s]`, `force[s]`; each block adds its padded width (zeros past its own
/// modes, onto the next block's or the padding).
struct ForcesPass<'a> {
    blocks: &'a [Block],
    matrix: &'a [f32],
    v: &'a [f32],
    a: &'a [f32],
    h: f32,
    force: &'a mut [f32],
}

impl ForcesPass<'_> {
    fn scalar(self) {
        for b in self.blocks {
            let columns = &self.matrix[b.matrix..b.matrix + b.size * b.width];
            let out = &mut self.force[b.start..b.start + b.size];
            for (j, column) in columns.chunks_exact(b.width).enumerate() {
                let u = self.v[b.start + j] + self.h * self.a[b.start + j];
                for (f, &m) in out.iter_mut().zip(column) {
                    *f += m * u;
                }
            }
        }
    }
}

/// `S`'s vector at the start of `x`, which need not be aligned.
#[inline(always)]
fn load<S: Simd>(x: &[f32]) -> S::f32s {
    pulp::bytemuck::pod_read_unaligned(pulp::bytemuck::cast_slice(&x[..S::F32_LANES]))
}

/// Writes `value` at the start of `x`, which need not be aligned.
#[inline(always)]
fn store<S: Simd>(x: &mut [f32], value: S::f32s) {
    pulp::bytemuck::cast_slice_mut::<f32, u8>(&mut x[..S::F32_LANES])
        .copy_from_slice(pulp::bytemuck::bytes_of(&value));
}

/// The sums of a block's first `USED` vectors of rows over its columns (`vectors` to a
/// column), each column times its mode's predicted velocity `v + h a`.
#[inline(always)]
fn column_sums<S: Simd, const USED: usize>(
    simd: S,
    columns: &[S::f32s],
    vectors: usize,
    v: &[f32],
    a: &[f32],
    h: f32,
) -> [S::f32s; USED] {
    let mut sum = [simd.splat_f32s(0.0); USED];
    for ((column, &v), &a) in columns.chunks_exact(vectors).zip(v).zip(a) {
        let u = simd.splat_f32s(h.mul_add(a, v));
        for g in 0..USED {
            sum[g] = simd.mul_add_e_f32s(column[g], u, sum[g]);
        }
    }
    sum
}

impl WithSimd for ForcesPass<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let lanes = S::F32_LANES;
        let (matrix, _) = S::as_simd_f32s(self.matrix);
        for b in self.blocks {
            let vectors = b.width / lanes;
            let columns = &matrix[b.matrix / lanes..b.matrix / lanes + b.size * vectors];
            let v = &self.v[b.start..b.start + b.size];
            let a = &self.a[b.start..b.start + b.size];
            let out = &mut self.force[b.start..b.start + b.width];
            // A block within one lane group (every block of the erhu's): its sums held in
            // registers, only the vectors its modes reach (one under AVX-512, one or two
            // under AVX2).
            if b.width == LANES && LANES / lanes <= 2 {
                // The constant, so that each column's vectors are known to be there.
                let vectors = LANES / lanes;
                if b.size <= lanes {
                    let [sum] = column_sums::<S, 1>(simd, columns, vectors, v, a, self.h);
                    store::<S>(out, simd.add_f32s(load::<S>(out), sum));
                } else {
                    let sums = column_sums::<S, 2>(simd, columns, vectors, v, a, self.h);
                    for (g, sum) in sums.into_iter().enumerate() {
                        let at = &mut out[g * lanes..];
                        store::<S>(at, simd.add_f32s(load::<S>(at), sum));
                    }
                }
            } else {
                for ((column, &v), &a) in columns.chunks_exact(vectors).zip(v).zip(a) {
                    let u = simd.splat_f32s(self.h.mul_add(a, v));
                    for (g, &m) in column.iter().enumerate() {
                        let at = &mut out[g * lanes..];
                        store::<S>(at, simd.mul_add_e_f32s(m, u, load::<S>(at)));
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
    /// to `start`, on every instruction set this CPU has, on arrays padded as the body's
    /// (added in place when the modes are consecutive) and on arrays ending at the last
    /// mode (gathered).
    fn forces(terms: &[(usize, usize, f64)], v: &[f32], start: f32) -> Vec<Vec<f32>> {
        let mut all = Vec::new();
        for isa in Isa::all() {
            for padding in [0, LANES] {
                let len = v.len();
                let mut c = ModeCoupling::new(terms, len, 1e-3, &vec![0.1; len]);
                let mut velocity = v.to_vec();
                velocity.resize(len + padding, 0.0);
                let mut force = vec![start; len + padding];
                let a = vec![0.0; len + padding];
                c.add_forces(isa, &velocity, &a, 1e-3, &mut force);
                force.truncate(len);
                all.push(force);
            }
        }
        all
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
    fn blocks_packed_into_lane_groups_keep_their_own_forces() {
        // Chains of 3, 6 and 5 modes (one lane group together), then 9 and 2 (a second,
        // past one AVX2 vector), consecutive from mode 1; modes 0 and 26 free.
        let mut terms = Vec::new();
        let mut first = 1;
        for size in [3usize, 6, 5, 9, 2] {
            for k in first..first + size - 1 {
                terms.push((k, k + 1, 0.5 + (k as f64 * 0.7).sin()));
            }
            terms.push((first, first + size - 1, 0.25));
            first += size;
        }
        let len = first + 1;
        let c = ModeCoupling::new(&terms, len, 1e-3, &vec![0.1; len]);
        assert_eq!((c.blocks.len(), c.consecutive), (2, Some(1)));
        let v: Vec<f32> = (0..len).map(|k| (k as f32 * 1.3).cos()).collect();
        let mut want = vec![0.0f32; len];
        for &(a, b, c) in &terms {
            want[a] -= c as f32 * v[b];
            want[b] -= c as f32 * v[a];
        }
        for got in forces(&terms, &v, 0.0) {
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
