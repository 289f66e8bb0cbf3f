//! One axis (transverse y_S or z_S, or axial x_S) of a string's playing segment as a
//! Craig-Bampton subsystem: fixed-interface modes `sin(nπx/L)` plus one static constraint
//! mode per coupled end (`1 - x/L` at the bridge, `x/L` at the nut). Joined to a body by a
//! point constraint, this basis matches a fine FEM reference to 0.001 cent with ten modes,
//! where free-interface modes (`cos((n - ½)πx/L)`) converge as 1/N and are still cents off
//! with hundreds.
//!
//! The same subsystem serves the twist about x_S, with `linear_density` read as ρ·I_p
//! (kg m) and `stiffness` as G·I_p (N m²).
//!
//! Coordinates: `p_1..p_N` (unit modal mass), then `w_0` (bridge end) and `w_L` (the far
//! end: the nut when open, the finger when stopped, where a constraint holds it). The mass matrix is an arrowhead (the constraint modes couple to
//! every sine mode by mass only), so the trapezoidal step solves it in O(N).

// Index loops here run over several arrays of one length at once, mirroring the matrix
// formulas; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

use super::simd::{self, Isa, Simd, WithSimd};
use super::trapezoid::{self, Trapezoid};

/// The axes of a string's playing segment, each its own [`Segment`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Along the string, x_S: its stiffness is E·A.
    Axial,
    /// The two transverse planes y_S and z_S, under the tension; the bow drives both.
    Y,
    Z,
    /// The twist about x_S: ρ·I_p and G·I_p.
    Twist,
}

impl Axis {
    pub const ALL: [Axis; 4] = [Axis::Axial, Axis::Y, Axis::Z, Axis::Twist];
    /// The planes the bow drives, in the order of its (y_S, z_S) components.
    pub const TRANSVERSE: [Axis; 2] = [Axis::Y, Axis::Z];

    /// Position in [`Axis::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the axis is a rotation (it meets the body's rotational DOFs).
    pub fn is_rotation(self) -> bool {
        self == Axis::Twist
    }

    /// The string's local axis (0: x_S, 1: y_S, 2: z_S) it moves along or turns about.
    pub fn direction(self) -> usize {
        match self {
            Axis::Axial | Axis::Twist => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Physical constants of one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisSpec {
    /// Inertia per length: μ (kg/m), or ρ·I_p (kg m) for the twist.
    pub linear_density: f64,
    /// Wave stiffness: the tension T for a transverse axis, E·A for the axial one (N), G·I_p
    /// for the twist (N m²).
    pub stiffness: f64,
    /// Bending stiffness E·I (N m²); zero for the axial axis.
    pub bending: f64,
    /// Length L (m).
    pub length: f64,
}

/// Damping ratio of each sine mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModeDamping {
    /// The same ζ for every mode (a loss factor η = 2ζ).
    Constant(f64),
    /// `ζ = c ω` (stiffness-proportional damping `C = 2c K`).
    Proportional(f64),
    /// `ζ = ζ_0 + a ω²`: a floor plus losses rising with frequency.
    Rising(f64, f64),
}

/// Rise of the strings' damping ratio with frequency, `a` in `ζ = ζ_0 + a ω²` (s²). Real
/// strings lose their upper partials much faster than their fundamental: the internal
/// friction of bending grows with the bending share of a mode's energy, `B n²/(1 + B n²)`,
/// nearly as ω² over the audio range (Valette 1995), and the bow hair's width filters the
/// highest partials. With a constant ζ the stiff string's inharmonic upper partials ring for
/// seconds and break Helmholtz motion into irregular slipping. 1e-11 s² keeps the partials
/// below 1 kHz near table 1's floor (Q 2,100 at 300 Hz, 980 at 880 Hz, so sympathetic
/// strings still ring) and damps the top (Q 50 at 5 kHz, 13 at 10 kHz); in a sweep from
/// 3e-12 to 3e-11 it is the smallest giving one clean slip per period on the coupled D4 at
/// bow positions β = 0.08 and 0.2 (`examples/slip_pattern.rs`).
pub const STRING_DAMPING_RISE: f64 = 1e-11;

impl ModeDamping {
    /// The default preset for strings: table 1's loss factor as the floor, plus the rise.
    pub fn string_default() -> Self {
        ModeDamping::Rising(
            0.5 * crate::model::LossFactors::default().strings,
            STRING_DAMPING_RISE,
        )
    }
}

impl ModeDamping {
    pub fn ratio(self, omega: f64) -> f64 {
        match self {
            ModeDamping::Constant(z) => z.max(0.0),
            ModeDamping::Proportional(c) => (c * omega).max(0.0),
            ModeDamping::Rising(z, a) => (z + a * omega * omega).max(0.0),
        }
    }
}

/// The bow's force in [`Segment::advance`]: its generalised shape `g` (modes, then ends), its
/// size (N) and `Segment::end_projection(g)`, and the excess taken out of the stored
/// accelerations along `inertial` (M⁻¹ g with the held ends).
#[derive(Clone, Copy, Debug)]
pub struct BowCommit<'a> {
    pub shape: &'a [f64],
    pub force: f64,
    pub p: [f64; 2],
    pub inertial: &'a [f64],
    pub excess: f64,
}

/// The forces on one segment in a step ([`Segment::advance`], [`advance_all`]): on its two
/// end coordinates (the constraint rows' λ), the bow's, and a touched point's (its shape and
/// size, N).
#[derive(Clone, Copy, Debug, Default)]
pub struct SegmentStep<'a> {
    pub ends: [f64; 2],
    pub bow: Option<BowCommit<'a>>,
    pub touch: Option<(PointShape<'a>, f64)>,
}

/// Steps every segment of `segments` as [`Segment::advance`] does, segment `i` under
/// `steps[i]` from its prediction `preds[i]` and free accelerations `ts[i]` (both replaced by
/// the next sample's), writing the bow point's displacement and velocity into `out[i]`.
/// One dispatch for all: the segments' short passes run one after the other inside one
/// vectorised function, with no per-segment call, dispatch or remainder loop.
pub fn advance_all<T: AsMut<[f64]>>(
    segments: &mut [Segment],
    preds: &mut [Predicted],
    ts: &mut [T],
    steps: &[SegmentStep],
    out: &mut [[f64; 2]],
    isa: Isa,
) {
    let all = AdvanceAll {
        segments,
        preds,
        ts,
        steps,
        out,
    };
    Segment::strings_isa(isa).dispatch(all, AdvanceAll::scalar);
}

/// [`advance_all`]'s work, as one vectorised function.
struct AdvanceAll<'a, 'b, T> {
    segments: &'a mut [Segment],
    preds: &'a mut [Predicted],
    ts: &'a mut [T],
    steps: &'a [SegmentStep<'b>],
    out: &'a mut [[f64; 2]],
}

impl<T: AsMut<[f64]>> AdvanceAll<'_, '_, T> {
    #[inline(always)]
    fn run(self, simd: Option<impl Simd>) {
        for ((((sg, pred), t), step), out) in self
            .segments
            .iter_mut()
            .zip(self.preds.iter_mut())
            .zip(self.ts.iter_mut())
            .zip(self.steps)
            .zip(self.out.iter_mut())
        {
            let t = t.as_mut();
            let acc = sg.end_accelerations(pred, step);
            let sums = sg.mode_pass(acc, t, step, simd);
            *out = sg.finish_step(acc, sums, step, pred, t);
        }
    }

    fn scalar(self) {
        self.run(None::<pulp::Scalar>);
    }
}

impl<T: AsMut<[f64]>> WithSimd for AdvanceAll<'_, '_, T> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        self.run(Some(simd));
    }
}

/// A point of a segment where a force will act whose size is found in the step (the bow's,
/// a light finger's damping): its generalised shape `g` and `Segment::end_projection(g)`.
#[derive(Clone, Copy, Debug)]
pub struct PointShape<'a> {
    pub shape: &'a [f64],
    pub p: [f64; 2],
}

/// A segment's free response at the next sample (no new force on it): the end coordinates'
/// reduced right-hand side and their free accelerations, and the free velocities of the bow
/// point and of the touched point. [`Segment::predict`] makes it from the state, and
/// [`Segment::advance`] leaves the next one for the sample after it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Predicted {
    rc: [f64; 2],
    pub ac: [f64; 2],
    pub bow_velocity: f64,
    pub touch_velocity: f64,
}

/// A sine mode's free response at the next sample from its state `(x, v, a)`: the free
/// acceleration `t = S_nn⁻¹ r`, `r = -2ζω̃ (v + h/2 a) - ω̃² (x + h v + h²/4 a)`, and the
/// velocity it gives, `v + h/2 (a + t)` (the bow's and a touched point's shares are that
/// times their shapes). Shared by the prediction and the step's pass, which must agree.
#[inline(always)]
fn free_mode(h: f64, x: f64, v: f64, a: f64, damp: f64, omega2: f64, s_inv: f64) -> (f64, f64) {
    let h2 = 0.5 * h;
    let r = -damp * (v + h2 * a) - omega2 * (x + h * v + 0.25 * h * h * a);
    let t = r * s_inv;
    (t, v + h2 * (a + t))
}

/// [`free_mode`] on a vector of modes, with the step's constants splat once.
#[derive(Clone, Copy)]
struct FreeStep<S: Simd> {
    h: S::f64s,
    h2: S::f64s,
    hh: S::f64s,
}

impl<S: Simd> FreeStep<S> {
    #[inline(always)]
    fn new(simd: S, h: f64) -> Self {
        Self {
            h: simd.splat_f64s(h),
            h2: simd.splat_f64s(0.5 * h),
            hh: simd.splat_f64s(0.25 * h * h),
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn mode(
        self,
        simd: S,
        x: S::f64s,
        v: S::f64s,
        a: S::f64s,
        damp: S::f64s,
        omega2: S::f64s,
        s_inv: S::f64s,
    ) -> (S::f64s, S::f64s) {
        let vp = simd.mul_add_e_f64s(self.h2, a, v);
        let xp = simd.mul_add_e_f64s(self.hh, a, simd.mul_add_e_f64s(self.h, v, x));
        let r = simd.neg_f64s(simd.mul_add_e_f64s(damp, vp, simd.mul_f64s(omega2, xp)));
        let t = simd.mul_f64s(r, s_inv);
        (t, simd.mul_add_e_f64s(self.h2, simd.add_f64s(a, t), v))
    }
}

/// The sine-mode loop of [`Segment::predict`]: writes the free `t = S_nn⁻¹ r` and returns
/// `[Σ m_end₀ t, Σ m_end₁ t, Σ g (v + h/2 (a + t)), Σ g_t (v + h/2 (a + t))]` (the third
/// only with a bow of shape `g`, the last only with a touched point of shape `g_t`).
struct PredictPass<'a> {
    h: f64,
    x: &'a [f64],
    v: &'a [f64],
    a: &'a [f64],
    damp: &'a [f64],
    omega2: &'a [f64],
    s_inv: &'a [f64],
    m0: &'a [f64],
    m1: &'a [f64],
    g: Option<&'a [f64]>,
    touch: Option<&'a [f64]>,
    t: &'a mut [f64],
}

impl PredictPass<'_> {
    /// Mode `j`'s share, in plain scalar arithmetic (the reference, and the vector
    /// kernels' remainder).
    #[inline(always)]
    fn scalar_mode(&mut self, j: usize, sums: &mut [f64; 4]) {
        let (t, w) = free_mode(
            self.h,
            self.x[j],
            self.v[j],
            self.a[j],
            self.damp[j],
            self.omega2[j],
            self.s_inv[j],
        );
        self.t[j] = t;
        sums[0] += self.m0[j] * t;
        sums[1] += self.m1[j] * t;
        if let Some(g) = self.g {
            sums[2] += g[j] * w;
        }
        if let Some(g) = self.touch {
            sums[3] += g[j] * w;
        }
    }

    /// The plain scalar loop: the reference and the baseline-x86-64 path.
    fn scalar(mut self) -> [f64; 4] {
        // Two partial sums each: one chain of additions is latency-bound. Two named arrays,
        // not one indexed by `j & 1`, which would live in memory and chain every mode
        // through a store and a load.
        let (mut even, mut odd) = ([0.0f64; 4], [0.0f64; 4]);
        let n = self.x.len();
        for j in (0..n - n % 2).step_by(2) {
            self.scalar_mode(j, &mut even);
            self.scalar_mode(j + 1, &mut odd);
        }
        if n % 2 == 1 {
            self.scalar_mode(n - 1, &mut even);
        }
        [
            even[0] + odd[0],
            even[1] + odd[1],
            even[2] + odd[2],
            even[3] + odd[3],
        ]
    }
}

impl WithSimd for PredictPass<'_> {
    type Output = [f64; 4];

    #[inline(always)]
    fn with_simd<S: Simd>(mut self, simd: S) -> [f64; 4] {
        let free = FreeStep::new(simd, self.h);
        let (x, _) = S::as_simd_f64s(self.x);
        let (v, _) = S::as_simd_f64s(self.v);
        let (a, _) = S::as_simd_f64s(self.a);
        let (damp, _) = S::as_simd_f64s(self.damp);
        let (w2, _) = S::as_simd_f64s(self.omega2);
        let (s_inv, _) = S::as_simd_f64s(self.s_inv);
        let (m0, _) = S::as_simd_f64s(self.m0);
        let (m1, _) = S::as_simd_f64s(self.m1);
        let nv = x.len();
        let (v, a, damp, w2, s_inv, m0, m1) = (
            &v[..nv],
            &a[..nv],
            &damp[..nv],
            &w2[..nv],
            &s_inv[..nv],
            &m0[..nv],
            &m1[..nv],
        );
        let zero = simd.splat_f64s(0.0);
        let (mut r0, mut r1, mut vel, mut touch_vel) = (zero, zero, zero, zero);
        {
            let (t, _) = S::as_mut_simd_f64s(self.t);
            let t = &mut t[..nv];
            let g = self.g.map(|g| &S::as_simd_f64s(g).0[..nv]);
            let touch = self.touch.map(|g| &S::as_simd_f64s(g).0[..nv]);
            for j in 0..nv {
                let (tj, w) = free.mode(simd, x[j], v[j], a[j], damp[j], w2[j], s_inv[j]);
                t[j] = tj;
                r0 = simd.mul_add_e_f64s(m0[j], tj, r0);
                r1 = simd.mul_add_e_f64s(m1[j], tj, r1);
                if let Some(g) = g {
                    vel = simd.mul_add_e_f64s(g[j], w, vel);
                }
                if let Some(g) = touch {
                    touch_vel = simd.mul_add_e_f64s(g[j], w, touch_vel);
                }
            }
        }
        let mut sums = [
            simd.reduce_sum_f64s(r0),
            simd.reduce_sum_f64s(r1),
            simd.reduce_sum_f64s(vel),
            simd.reduce_sum_f64s(touch_vel),
        ];
        let done = nv * (std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>());
        for j in done..self.x.len() {
            self.scalar_mode(j, &mut sums);
        }
        sums
    }
}

/// The sine-mode loop of [`Segment::advance`]: finishes the accelerations with the end
/// accelerations `acc`, the bow's force and a touched point's force, advances the state,
/// takes the excess out, then predicts the next sample as [`PredictPass`] does (its `t`
/// written over the one read). Returns `[Σ g x, Σ g v]` at the new sample (with a bow),
/// then the prediction's four sums.
struct AdvancePass<'a> {
    h: f64,
    acc: [f64; 2],
    damp: &'a [f64],
    omega2: &'a [f64],
    s_inv: &'a [f64],
    m0: &'a [f64],
    m1: &'a [f64],
    t: &'a mut [f64],
    /// Bow shape, its inertial response, its force and the excess.
    bow: Option<(&'a [f64], &'a [f64], f64, f64)>,
    /// A touched point's shape and force.
    touch: Option<(&'a [f64], f64)>,
    x: &'a mut [f64],
    v: &'a mut [f64],
    a: &'a mut [f64],
}

impl AdvancePass<'_> {
    #[inline(always)]
    fn scalar_mode(&mut self, j: usize, sums: &mut [f64; 6]) {
        let (h, h2, hh) = (self.h, 0.5 * self.h, 0.25 * self.h * self.h);
        let mut coupling = self.m0[j] * self.acc[0] + self.m1[j] * self.acc[1];
        if let Some((g, f)) = self.touch {
            coupling -= f * g[j];
        }
        let a_new = match self.bow {
            Some((g, _, f, _)) => self.t[j] + self.s_inv[j] * (f * g[j] - coupling),
            None => self.t[j] - self.s_inv[j] * coupling,
        };
        let s = self.a[j] + a_new;
        let (x, v) = (self.x[j] + h * self.v[j] + hh * s, self.v[j] + h2 * s);
        let a = match self.bow {
            Some((g, bi, _, ex)) => {
                sums[0] += g[j] * x;
                sums[1] += g[j] * v;
                a_new - ex * bi[j]
            }
            None => a_new,
        };
        (self.x[j], self.v[j], self.a[j]) = (x, v, a);
        let (t, w) = free_mode(h, x, v, a, self.damp[j], self.omega2[j], self.s_inv[j]);
        self.t[j] = t;
        sums[2] += self.m0[j] * t;
        sums[3] += self.m1[j] * t;
        if let Some((g, ..)) = self.bow {
            sums[4] += g[j] * w;
        }
        if let Some((g, _)) = self.touch {
            sums[5] += g[j] * w;
        }
    }

    /// The plain scalar loop: the reference and the baseline-x86-64 path.
    fn scalar(mut self) -> [f64; 6] {
        // As `PredictPass::scalar`: two named partial sums. Written out in both passes: a
        // shared helper taking the mode update as a closure is 0.1 µs a sample slower.
        let (mut even, mut odd) = ([0.0f64; 6], [0.0f64; 6]);
        let n = self.x.len();
        for j in (0..n - n % 2).step_by(2) {
            self.scalar_mode(j, &mut even);
            self.scalar_mode(j + 1, &mut odd);
        }
        if n % 2 == 1 {
            self.scalar_mode(n - 1, &mut even);
        }
        std::array::from_fn(|k| even[k] + odd[k])
    }
}

impl AdvancePass<'_> {
    /// The vector loop for one combination of a bow and a touched point, so that neither
    /// is a branch in it.
    #[inline(always)]
    fn vector<S: Simd, const BOW: bool, const TOUCH: bool>(mut self, simd: S) -> [f64; 6] {
        let free = FreeStep::new(simd, self.h);
        let (sh, sh2, shh) = (free.h, free.h2, free.hh);
        let (acc0, acc1) = (simd.splat_f64s(self.acc[0]), simd.splat_f64s(self.acc[1]));
        let zero = simd.splat_f64s(0.0);
        let (mut dx, mut dv) = (zero, zero);
        let (mut r0, mut r1, mut vel, mut touch_vel) = (zero, zero, zero, zero);
        let len = self.x.len();
        let nv;
        {
            let (damp, _) = S::as_simd_f64s(self.damp);
            let (w2, _) = S::as_simd_f64s(self.omega2);
            let (s_inv, _) = S::as_simd_f64s(self.s_inv);
            let (m0, _) = S::as_simd_f64s(self.m0);
            let (m1, _) = S::as_simd_f64s(self.m1);
            let (t, _) = S::as_mut_simd_f64s(self.t);
            let (x, _) = S::as_mut_simd_f64s(self.x);
            let (v, _) = S::as_mut_simd_f64s(self.v);
            let (a, _) = S::as_mut_simd_f64s(self.a);
            nv = x.len();
            let (damp, w2, s_inv, m0, m1, t, v, a) = (
                &damp[..nv],
                &w2[..nv],
                &s_inv[..nv],
                &m0[..nv],
                &m1[..nv],
                &mut t[..nv],
                &mut v[..nv],
                &mut a[..nv],
            );
            // Without a bow or a touched point their slices are `s_inv` (of the right length),
            // which the loop never reads: `BOW` and `TOUCH` compile those lines out.
            let (g_t, f_t) = self.touch.unwrap_or((self.s_inv, 0.0));
            let (g_t, f_t) = (&S::as_simd_f64s(g_t).0[..nv], simd.splat_f64s(f_t));
            let (g, bi, f, ex) = self.bow.unwrap_or((self.s_inv, self.s_inv, 0.0, 0.0));
            let (g, bi, f, ex) = (
                &S::as_simd_f64s(g).0[..nv],
                &S::as_simd_f64s(bi).0[..nv],
                simd.splat_f64s(f),
                simd.splat_f64s(ex),
            );
            for j in 0..nv {
                let mut coupling = simd.mul_add_e_f64s(m0[j], acc0, simd.mul_f64s(m1[j], acc1));
                if TOUCH {
                    coupling = simd.sub_f64s(coupling, simd.mul_f64s(f_t, g_t[j]));
                }
                let a_new = if BOW {
                    simd.mul_add_e_f64s(
                        s_inv[j],
                        simd.sub_f64s(simd.mul_f64s(f, g[j]), coupling),
                        t[j],
                    )
                } else {
                    simd.sub_f64s(t[j], simd.mul_f64s(s_inv[j], coupling))
                };
                let s = simd.add_f64s(a[j], a_new);
                let xj = simd.mul_add_e_f64s(shh, s, simd.mul_add_e_f64s(sh, v[j], x[j]));
                let vj = simd.mul_add_e_f64s(sh2, s, v[j]);
                let aj = if BOW {
                    dx = simd.mul_add_e_f64s(g[j], xj, dx);
                    dv = simd.mul_add_e_f64s(g[j], vj, dv);
                    simd.sub_f64s(a_new, simd.mul_f64s(ex, bi[j]))
                } else {
                    a_new
                };
                (x[j], v[j], a[j]) = (xj, vj, aj);
                // The next sample's free response.
                let (tj, w) = free.mode(simd, xj, vj, aj, damp[j], w2[j], s_inv[j]);
                t[j] = tj;
                r0 = simd.mul_add_e_f64s(m0[j], tj, r0);
                r1 = simd.mul_add_e_f64s(m1[j], tj, r1);
                if BOW {
                    vel = simd.mul_add_e_f64s(g[j], w, vel);
                }
                if TOUCH {
                    touch_vel = simd.mul_add_e_f64s(g_t[j], w, touch_vel);
                }
            }
        }
        let mut sums = [
            simd.reduce_sum_f64s(dx),
            simd.reduce_sum_f64s(dv),
            simd.reduce_sum_f64s(r0),
            simd.reduce_sum_f64s(r1),
            simd.reduce_sum_f64s(vel),
            simd.reduce_sum_f64s(touch_vel),
        ];
        let done = nv * (std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>());
        for j in done..len {
            self.scalar_mode(j, &mut sums);
        }
        sums
    }
}

impl WithSimd for AdvancePass<'_> {
    type Output = [f64; 6];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> [f64; 6] {
        match (self.bow.is_some(), self.touch.is_some()) {
            (false, false) => self.vector::<S, false, false>(simd),
            (true, false) => self.vector::<S, true, false>(simd),
            (false, true) => self.vector::<S, false, true>(simd),
            (true, true) => self.vector::<S, true, true>(simd),
        }
    }
}

/// The subsystem, its trapezoidal (average-acceleration) step and its state.
///
/// Storage is sized once for the longest length (most modes below the limit); a shorter
/// length leaves the modes it cannot represent inert (no coupling, no state), so the
/// length can follow a finger without allocating. Both ends are always coordinates; a
/// stopped string's far end is held by its constraint, not removed.
#[derive(Clone, Debug)]
pub struct Segment {
    pub spec: AxisSpec,
    damping: ModeDamping,
    sample_rate: f64,
    /// Angular frequencies of the fixed-interface modes (unwarped).
    pub omega: Vec<f64>,
    /// Prewarped ω² used by the step (zero for inert modes).
    omega2: Vec<f64>,
    /// Mass coupling of sine mode n to each end coordinate.
    m_end: Vec<[f64; 2]>,
    /// `m_end` by end (structure of arrays), for the vectorised passes.
    m_end_by: [Vec<f64>; 2],
    /// Constraint-mode mass and stiffness.
    m_cc: [[f64; 2]; 2],
    k_cc: [[f64; 2]; 2],
    /// Constraint-mode damping: `2c k_cc` under stiffness-proportional damping, so that
    /// `C = 2c K` holds on the end coordinates as on the sine modes (the Craig-Bampton
    /// transform is a change of basis: a damping matrix proportional to K stays so). Zero
    /// for the modal presets, which give each sine mode a ratio and define no matrix.
    c_cc: [[f64; 2]; 2],
    /// Reciprocal of the diagonal of S = M + h/2 C + h²/4 K over the sine modes.
    s_inv: Vec<f64>,
    /// 2ζω̃ per sine mode.
    damp: Vec<f64>,
    /// Schur complement of S on the end coordinates, inverted.
    head_inv: [[f64; 2]; 2],
    /// Sine modes representable at the current length.
    active: usize,
    /// Sine modes the per-sample passes cover ([`Segment::stepped_for`]), set with `active`.
    stepped: usize,
    h: f64,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
}

impl Segment {
    /// A segment with room for the modes of `max_length`, set to `spec.length`.
    pub fn new(spec: AxisSpec, max_length: f64, sample_rate: f64, damping: ModeDamping) -> Self {
        let longest = AxisSpec {
            length: max_length.max(spec.length),
            ..spec
        };
        // Padded to whole vectors with modes the rate cannot represent (inert, all-zero), so
        // the per-sample pass has no remainder loop.
        let capacity = simd::padded(
            (1..)
                .take_while(|&n| Self::representable(&longest, n, sample_rate))
                .count(),
        );
        let dim = capacity + 2;
        let mut s = Self {
            spec,
            damping,
            sample_rate,
            omega: vec![0.0; capacity],
            omega2: vec![0.0; capacity],
            m_end: vec![[0.0; 2]; capacity],
            m_end_by: [vec![0.0; capacity], vec![0.0; capacity]],
            m_cc: [[0.0; 2]; 2],
            k_cc: [[0.0; 2]; 2],
            c_cc: [[0.0; 2]; 2],
            s_inv: vec![1.0; capacity],
            damp: vec![0.0; capacity],
            head_inv: [[0.0; 2]; 2],
            active: 0,
            stepped: 0,
            h: 1.0 / sample_rate,
            x: vec![0.0; dim],
            v: vec![0.0; dim],
            a: vec![0.0; dim],
        };
        s.retune(spec.length);
        s
    }

    fn mode_omega(spec: &AxisSpec, n: usize) -> f64 {
        let k = n as f64 * std::f64::consts::PI / spec.length;
        ((spec.stiffness * k * k + spec.bending * k.powi(4)) / spec.linear_density).sqrt()
    }

    fn representable(spec: &AxisSpec, n: usize, sample_rate: f64) -> bool {
        trapezoid::representable(Self::mode_omega(spec, n), sample_rate)
    }

    /// Sets a new length in place, keeping each mode's action E/ω (the modes stretch with
    /// the string). Modes that fall above the limit go inert and lose their state.
    pub fn retune(&mut self, length: f64) {
        self.spec.length = length;
        let (mu, l, h) = (self.spec.linear_density, length, self.h);
        let norm = (2.0 * mu * l).sqrt();
        let cap = self.omega.len();
        self.active = 0;
        for i in 0..cap {
            let n = i + 1;
            let w = Self::mode_omega(&self.spec, n);
            let w_old = std::mem::replace(&mut self.omega[i], w);
            if trapezoid::representable(w, self.sample_rate) {
                self.active = n;
                // The adiabatic invariant: a mode whose frequency changes slowly against its
                // period keeps its action E/ω, so its amplitude scales as (ω_old/ω)^½ and
                // its velocity as (ω/ω_old)^½. Keeping the amplitude instead would raise
                // the energy as ω², 36 times for a finger jumping 31 semitones up a ringing
                // string.
                if w_old > 0.0 && (self.x[i] != 0.0 || self.v[i] != 0.0) {
                    let r = (w / w_old.max(f64::MIN_POSITIVE)).sqrt();
                    if r.is_finite() && r > 0.0 {
                        self.x[i] /= r;
                        self.v[i] *= r;
                        self.a[i] *= r * r * r;
                    }
                }
                let nf = n as f64 * std::f64::consts::PI;
                self.m_end[i] = [norm / nf, norm * if n % 2 == 1 { 1.0 } else { -1.0 } / nf];
                self.m_end_by[0][i] = self.m_end[i][0];
                self.m_end_by[1][i] = self.m_end[i][1];
                let step = Trapezoid::new(w, self.damping.ratio(w), h);
                self.omega2[i] = step.stiffness;
                self.damp[i] = step.damping;
                self.s_inv[i] = 1.0 / step.d;
            } else {
                self.m_end[i] = [0.0; 2];
                self.m_end_by[0][i] = 0.0;
                self.m_end_by[1][i] = 0.0;
                self.omega2[i] = 0.0;
                self.damp[i] = 0.0;
                self.s_inv[i] = 1.0;
                self.x[i] = 0.0;
                self.v[i] = 0.0;
                self.a[i] = 0.0;
            }
        }
        self.stepped = Self::stepped_for(self.active, cap);
        let kl = self.spec.stiffness / l;
        self.m_cc = [[mu * l / 3.0, mu * l / 6.0], [mu * l / 6.0, mu * l / 3.0]];
        self.k_cc = [[kl, -kl], [-kl, kl]];
        let beta = match self.damping {
            ModeDamping::Proportional(c) => 2.0 * c.max(0.0),
            ModeDamping::Constant(_) | ModeDamping::Rising(..) => 0.0,
        };
        self.c_cc = self.k_cc.map(|row| row.map(|k| beta * k));
        let mut head = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                head[i][j] =
                    self.m_cc[i][j] + 0.5 * h * self.c_cc[i][j] + 0.25 * h * h * self.k_cc[i][j];
                for n in 0..cap {
                    head[i][j] -= self.m_end[n][i] * self.m_end[n][j] * self.s_inv[n];
                }
            }
        }
        let det = head[0][0] * head[1][1] - head[0][1] * head[1][0];
        self.head_inv = [
            [head[1][1] / det, -head[0][1] / det],
            [-head[1][0] / det, head[0][0] / det],
        ];
    }

    /// Amplitude decay rate `ζ ω` (1/s) of sine mode `index` (0 the fundamental) on its own,
    /// at the current length.
    pub fn decay_rate(&self, index: usize) -> f64 {
        let w = self.omega.get(index).copied().unwrap_or(0.0);
        self.damping.ratio(w) * w
    }

    /// Sine modes active at the current length.
    pub fn active_modes(&self) -> usize {
        self.active
    }

    /// Number of sine-mode slots (the end coordinates follow them).
    pub fn modes(&self) -> usize {
        self.omega.len()
    }

    /// End coordinates: the bridge end and the far (nut or finger) end.
    pub fn ends(&self) -> usize {
        2
    }

    /// Generalised force vector of a point force at `x_b` from the bridge, into `g`.
    pub fn point_shape_into(&self, x_b: f64, g: &mut [f64]) {
        let (mu, l) = (self.spec.linear_density, self.spec.length);
        let norm = (2.0 / (mu * l)).sqrt();
        let n = self.modes();
        for i in 0..n {
            g[i] = if i < self.active {
                norm * ((i + 1) as f64 * std::f64::consts::PI * x_b / l).sin()
            } else {
                0.0
            };
        }
        g[n] = 1.0 - x_b / l;
        g[n + 1] = x_b / l;
    }

    /// As [`point_shape_into`](Self::point_shape_into), allocating.
    pub fn point_shape(&self, x_b: f64) -> Vec<f64> {
        let mut g = vec![0.0; self.modes() + 2];
        self.point_shape_into(x_b, &mut g);
        g
    }

    /// Solves `S y = r` in place (arrowhead: sine modes diagonal, two end coordinates).
    pub fn solve(&self, r: &mut [f64]) {
        let n = self.modes();
        let (s_inv, m_end) = (&self.s_inv[..n], &self.m_end[..n]);
        // Four partial sums per end: the reduction is latency-bound as one chain.
        let mut part = [[0.0f64; 2]; 4];
        let (body, tail) = r[..n].split_at(n - n % 4);
        for (rs, (ss, ms)) in body
            .chunks_exact(4)
            .zip(s_inv.chunks_exact(4).zip(m_end.chunks_exact(4)))
        {
            for l in 0..4 {
                let t = rs[l] * ss[l];
                part[l][0] += ms[l][0] * t;
                part[l][1] += ms[l][1] * t;
            }
        }
        let mut rc = [r[n], r[n + 1]];
        for (i, ri) in tail.iter().enumerate() {
            let k = n - n % 4 + i;
            let t = ri * s_inv[k];
            part[0][0] += m_end[k][0] * t;
            part[0][1] += m_end[k][1] * t;
        }
        for e in 0..2 {
            rc[e] -= (part[0][e] + part[1][e]) + (part[2][e] + part[3][e]);
        }
        let ac = [
            self.head_inv[0][0] * rc[0] + self.head_inv[0][1] * rc[1],
            self.head_inv[1][0] * rc[0] + self.head_inv[1][1] * rc[1],
        ];
        for ((ri, m), si) in r[..n].iter_mut().zip(m_end).zip(s_inv) {
            *ri = (*ri - m[0] * ac[0] - m[1] * ac[1]) * si;
        }
        r[n] = ac[0];
        r[n + 1] = ac[1];
    }

    /// Solves `M y = r` in place, the mass matrix alone (the arrowhead of [`solve`](Self::solve)
    /// at h = 0), with the ends marked in `held` kept at zero acceleration. Returns the
    /// reactions on the held ends (zero on free ones): `M y = r + reaction`. This is the
    /// instantaneous (acceleration-level) response to a force, the state held.
    pub fn mass_solve(&self, r: &mut [f64], held: [bool; 2]) -> [f64; 2] {
        let n = self.modes();
        // Schur complement of the identity block: H = m_cc - Σ m_end m_endᵀ.
        let mut head = self.m_cc;
        let mut rc = [r[n], r[n + 1]];
        for i in 0..n {
            for a in 0..2 {
                rc[a] -= self.m_end[i][a] * r[i];
                for b in 0..2 {
                    head[a][b] -= self.m_end[i][a] * self.m_end[i][b];
                }
            }
        }
        let ends = match held {
            [false, false] => {
                let det = head[0][0] * head[1][1] - head[0][1] * head[1][0];
                [
                    (head[1][1] * rc[0] - head[0][1] * rc[1]) / det,
                    (head[0][0] * rc[1] - head[1][0] * rc[0]) / det,
                ]
            }
            [false, true] => [rc[0] / head[0][0], 0.0],
            [true, false] => [0.0, rc[1] / head[1][1]],
            [true, true] => [0.0, 0.0],
        };
        let mut reaction = [0.0; 2];
        for a in 0..2 {
            if held[a] {
                reaction[a] = head[a][0] * ends[0] + head[a][1] * ends[1] - rc[a];
            }
        }
        for i in 0..n {
            r[i] -= self.m_end[i][0] * ends[0] + self.m_end[i][1] * ends[1];
        }
        r[n] = ends[0];
        r[n + 1] = ends[1];
        reaction
    }

    /// `r = -C(v + h/2 a) - K(x + h v + h²/4 a)`: the right-hand side without new forces.
    pub fn free_rhs(&self, r: &mut [f64]) {
        let (n, h) = (self.modes(), self.h);
        let (x, v, a) = (&self.x[..n], &self.v[..n], &self.a[..n]);
        let (damp, omega2, out) = (&self.damp[..n], &self.omega2[..n], &mut r[..n]);
        for i in 0..n {
            let vp = v[i] + 0.5 * h * a[i];
            let xp = x[i] + h * v[i] + 0.25 * h * h * a[i];
            out[i] = -damp[i] * vp - omega2[i] * xp;
        }
        let xp = |j: usize| self.x[n + j] + h * self.v[n + j] + 0.25 * h * h * self.a[n + j];
        let vp = |j: usize| self.v[n + j] + 0.5 * h * self.a[n + j];
        let (x0, x1, v0, v1) = (xp(0), xp(1), vp(0), vp(1));
        let (k, c) = (&self.k_cc, &self.c_cc);
        r[n] = -(k[0][0] * x0 + k[0][1] * x1) - (c[0][0] * v0 + c[0][1] * v1);
        r[n + 1] = -(k[1][0] * x0 + k[1][1] * x1) - (c[1][0] * v0 + c[1][1] * v1);
    }

    /// Advances the state with the new accelerations `a_new`.
    pub fn commit(&mut self, a_new: &[f64]) {
        let (h, n) = (self.h, self.x.len());
        let (x, v, a, a_new) = (
            &mut self.x[..n],
            &mut self.v[..n],
            &mut self.a[..n],
            &a_new[..n],
        );
        for i in 0..n {
            x[i] += h * v[i] + 0.25 * h * h * (a[i] + a_new[i]);
            v[i] += 0.5 * h * (a[i] + a_new[i]);
        }
        a.copy_from_slice(a_new);
    }

    /// `Σ_n m_end[n] s_inv[n] g[n]` per end: the part of the end coordinates' reduced
    /// right-hand side that a unit force of shape `g` removes through the sine modes. With
    /// it, [`advance`](Self::advance) adds a force of shape `g` without a pass of its own.
    pub fn end_projection(&self, g: &[f64]) -> [f64; 2] {
        let n = self.modes();
        let mut p = [0.0; 2];
        for i in 0..n {
            let t = g[i] * self.s_inv[i];
            p[0] += self.m_end[i][0] * t;
            p[1] += self.m_end[i][1] * t;
        }
        p
    }

    /// The free response at the next sample of the state as it is: the free (force-free)
    /// accelerations written into `t` as `S_nn⁻¹ r` on the sine modes ([`advance`] finishes
    /// them) and the end coordinates' free accelerations after them, and the free velocities
    /// of the bow point (shape `bow`) and of the touched point. One pass over the modes;
    /// [`free_rhs`](Self::free_rhs) then [`solve`](Self::solve) give the same accelerations
    /// in three. [`advance`] leaves the same prediction for the sample after its own, so this
    /// is needed only after the state or the coefficients changed between samples.
    ///
    /// [`advance`]: Self::advance
    pub fn predict(
        &self,
        bow: Option<PointShape>,
        touch: Option<PointShape>,
        t: &mut [f64],
        isa: Isa,
    ) -> Predicted {
        let m = self.stepped;
        let pass = PredictPass {
            h: self.h,
            x: &self.x[..m],
            v: &self.v[..m],
            a: &self.a[..m],
            damp: &self.damp[..m],
            omega2: &self.omega2[..m],
            s_inv: &self.s_inv[..m],
            m0: &self.m_end_by[0][..m],
            m1: &self.m_end_by[1][..m],
            g: bow.map(|b| &b.shape[..m]),
            touch: touch.map(|p| &p.shape[..m]),
            t: &mut t[..m],
        };
        let sums = Self::strings_isa(isa).dispatch(pass, PredictPass::scalar);
        self.finish_prediction(sums, bow, touch, t)
    }

    /// The end coordinates' share of a prediction, from the sine-mode loop's sums `[Σ m_end₀
    /// t, Σ m_end₁ t, Σ g w, Σ g_t w]`: their reduced right-hand side and free
    /// accelerations (written after the modes in `t`), and the two points' free velocities.
    #[inline(always)]
    fn finish_prediction(
        &self,
        [sum0, sum1, vel_sum, touch_sum]: [f64; 4],
        bow: Option<PointShape>,
        touch: Option<PointShape>,
        t: &mut [f64],
    ) -> Predicted {
        let (n, h) = (self.modes(), self.h);
        let (h2, hh) = (0.5 * h, 0.25 * h * h);
        let xp = |j: usize| self.x[n + j] + h * self.v[n + j] + hh * self.a[n + j];
        let vp = |j: usize| self.v[n + j] + h2 * self.a[n + j];
        let (x0, x1, v0, v1) = (xp(0), xp(1), vp(0), vp(1));
        let (k, c) = (&self.k_cc, &self.c_cc);
        let rc = [
            -(k[0][0] * x0 + k[0][1] * x1) - (c[0][0] * v0 + c[0][1] * v1) - sum0,
            -(k[1][0] * x0 + k[1][1] * x1) - (c[1][0] * v0 + c[1][1] * v1) - sum1,
        ];
        let ac = self.head_solve(rc);
        t[n] = ac[0];
        t[n + 1] = ac[1];
        // The sine modes' share less what the end accelerations take back through them,
        // plus the ends' own motion.
        let point_velocity = |point: PointShape, sum: f64| {
            let (g, p) = (&point.shape[..n + 2], point.p);
            let mut vel = sum - h2 * (p[0] * ac[0] + p[1] * ac[1]);
            for e in 0..2 {
                vel += g[n + e] * (self.v[n + e] + h2 * (self.a[n + e] + ac[e]));
            }
            vel
        };
        Predicted {
            rc,
            ac,
            bow_velocity: bow.map_or(0.0, |b| point_velocity(b, vel_sum)),
            touch_velocity: touch.map_or(0.0, |p| point_velocity(p, touch_sum)),
        }
    }

    /// Sine modes the per-sample passes cover, of `slots` with `active` active: the active
    /// ones rounded up to whole chunks of [`simd::PAD`] lanes within the vector part of the
    /// slots. A stopped string steps only the modes its length can represent (half of them
    /// an octave up); the modes beyond are inert, all-zero coefficients and state, so leaving
    /// them out changes no sum, and the rounding keeps every active mode in the lane it had,
    /// so the sums are the same to the last bit.
    fn stepped_for(active: usize, slots: usize) -> usize {
        let m = active.div_ceil(simd::PAD) * simd::PAD;
        if m <= slots - slots % simd::PAD {
            m
        } else {
            slots
        }
    }

    /// The instruction set for the segments' passes: a transverse axis's ~50 modes run
    /// faster on AVX2's 4 lanes than on AVX-512's 8 (shorter reductions: ~0.1 µs a sample
    /// less over the four).
    fn strings_isa(isa: Isa) -> Isa {
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::V4(s) => Isa::V3(*s),
            _ => isa,
        }
    }

    fn head_solve(&self, rc: [f64; 2]) -> [f64; 2] {
        [
            self.head_inv[0][0] * rc[0] + self.head_inv[0][1] * rc[1],
            self.head_inv[1][0] * rc[0] + self.head_inv[1][1] * rc[1],
        ]
    }

    /// The step: finishes the accelerations of the prediction `pred` (with `t`) under the
    /// end forces `ends` (the constraint rows' λ), the bow's force and the force on the
    /// touched point (its shape and size, N), advances the state as
    /// [`commit`](Self::commit) does, takes `bow.excess` times `bow.inertial` out of the
    /// stored accelerations, and leaves in `pred` and `t` the next sample's prediction with
    /// the same bow and touched point, as [`predict`](Self::predict) would make it: one pass
    /// over the modes a sample. Returns the bow point's displacement and velocity at the new
    /// sample (zero without a bow). [`advance_all`] steps several segments in one pass.
    pub fn advance(
        &mut self,
        pred: &mut Predicted,
        t: &mut [f64],
        step: SegmentStep,
        isa: Isa,
    ) -> [f64; 2] {
        let mut out = [[0.0; 2]];
        advance_all(
            std::slice::from_mut(self),
            std::slice::from_mut(pred),
            &mut [t],
            &[step],
            &mut out,
            isa,
        );
        out[0]
    }

    /// The end coordinates' accelerations at the new sample under `step`'s forces: the
    /// first half of [`advance`](Self::advance), before its pass over the modes.
    #[inline(always)]
    fn end_accelerations(&self, pred: &Predicted, step: &SegmentStep) -> [f64; 2] {
        let n = self.modes();
        let mut rc = [pred.rc[0] + step.ends[0], pred.rc[1] + step.ends[1]];
        if let Some(b) = &step.bow {
            let g = &b.shape[..n + 2];
            rc[0] += b.force * (g[n] - b.p[0]);
            rc[1] += b.force * (g[n + 1] - b.p[1]);
        }
        if let Some((p, f)) = &step.touch {
            let g = &p.shape[..n + 2];
            rc[0] += f * (g[n] - p.p[0]);
            rc[1] += f * (g[n + 1] - p.p[1]);
        }
        self.head_solve(rc)
    }

    /// The pass over the modes of [`advance`](Self::advance), on `simd` or as scalar code.
    #[inline(always)]
    fn mode_pass(
        &mut self,
        acc: [f64; 2],
        t: &mut [f64],
        step: &SegmentStep,
        simd: Option<impl Simd>,
    ) -> [f64; 6] {
        let (n, m) = (self.modes(), self.stepped);
        let (x, _) = self.x.split_at_mut(n);
        let (v, _) = self.v.split_at_mut(n);
        let (a, _) = self.a.split_at_mut(n);
        let pass = AdvancePass {
            h: self.h,
            acc,
            damp: &self.damp[..m],
            omega2: &self.omega2[..m],
            s_inv: &self.s_inv[..m],
            m0: &self.m_end_by[0][..m],
            m1: &self.m_end_by[1][..m],
            t: &mut t[..m],
            bow: step
                .bow
                .map(|b| (&b.shape[..m], &b.inertial[..m], b.force, b.excess)),
            touch: step.touch.map(|(p, f)| (&p.shape[..m], f)),
            x: &mut x[..m],
            v: &mut v[..m],
            a: &mut a[..m],
        };
        match simd {
            Some(simd) => pass.with_simd(simd),
            None => pass.scalar(),
        }
    }

    /// The second half of [`advance`](Self::advance): the end coordinates' state, the bow
    /// point's displacement and velocity, and the next prediction from the pass's sums.
    #[inline(always)]
    fn finish_step(
        &mut self,
        acc: [f64; 2],
        sums: [f64; 6],
        step: &SegmentStep,
        pred: &mut Predicted,
        t: &mut [f64],
    ) -> [f64; 2] {
        let (n, h) = (self.modes(), self.h);
        let (h2, hh) = (0.5 * h, 0.25 * h * h);
        let mut out = [sums[0], sums[1]];
        let (g_ends, bi_ends, ex) = match &step.bow {
            Some(b) => (
                [b.shape[n], b.shape[n + 1]],
                [b.inertial[n], b.inertial[n + 1]],
                b.excess,
            ),
            None => ([0.0; 2], [0.0; 2], 0.0),
        };
        for e in 0..2 {
            let s = self.a[n + e] + acc[e];
            self.x[n + e] += h * self.v[n + e] + hh * s;
            self.v[n + e] += h2 * s;
            self.a[n + e] = acc[e] - ex * bi_ends[e];
            out[0] += g_ends[e] * self.x[n + e];
            out[1] += g_ends[e] * self.v[n + e];
        }
        let bow_point = step.bow.map(|b| PointShape {
            shape: b.shape,
            p: b.p,
        });
        *pred = self.finish_prediction(
            [sums[2], sums[3], sums[4], sums[5]],
            bow_point,
            step.touch.map(|(p, _)| p),
            t,
        );
        out
    }

    /// `Σ g_i y_i`.
    pub fn dot(g: &[f64], y: &[f64]) -> f64 {
        // Four partial sums: one chain of additions is latency-bound.
        let n = g.len().min(y.len());
        let (g, y) = (&g[..n], &y[..n]);
        let mut part = [0.0f64; 4];
        for (gc, yc) in g.chunks_exact(4).zip(y.chunks_exact(4)) {
            for l in 0..4 {
                part[l] += gc[l] * yc[l];
            }
        }
        let tail: f64 = g[n - n % 4..]
            .iter()
            .zip(&y[n - n % 4..])
            .map(|(a, b)| a * b)
            .sum();
        (part[0] + part[1]) + (part[2] + part[3]) + tail
    }

    /// Dense mass and stiffness (continuous time, unwarped), for eigen-checks.
    pub fn dense(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let n = self.modes();
        let d = n + self.ends();
        let mut m = vec![vec![0.0; d]; d];
        let mut k = vec![vec![0.0; d]; d];
        for i in 0..n {
            m[i][i] = 1.0;
            k[i][i] = self.omega[i] * self.omega[i];
            for e in 0..self.ends() {
                m[i][n + e] = self.m_end[i][e];
                m[n + e][i] = self.m_end[i][e];
            }
        }
        for a in 0..self.ends() {
            for b in 0..self.ends() {
                m[n + a][n + b] = self.m_cc[a][b];
                k[n + a][n + b] = self.k_cc[a][b];
            }
        }
        (m, k)
    }

    pub fn reset(&mut self) {
        for s in [&mut self.x, &mut self.v, &mut self.a] {
            s.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A retune keeps each mode's action E/ω (the adiabatic invariant), so halving the
    /// length doubles a ringing mode's energy instead of quadrupling it.
    #[test]
    fn a_retune_keeps_each_modes_action() {
        let spec = AxisSpec {
            linear_density: 4.4e-4,
            stiffness: 51.5,
            bending: 4.5e-5,
            length: 0.387,
        };
        let mut s = Segment::new(spec, 0.387, 48_000.0, ModeDamping::Constant(2e-4));
        for n in 0..3 {
            s.x[n] = 1e-4 / (n + 1) as f64;
            s.v[n] = 0.3 / (n + 1) as f64;
        }
        let action = |s: &Segment, n: usize| {
            let w = s.omega[n];
            (0.5 * s.v[n] * s.v[n] + 0.5 * w * w * s.x[n] * s.x[n]) / w
        };
        let before: Vec<f64> = (0..3).map(|n| action(&s, n)).collect();
        s.retune(0.5 * 0.387);
        for (n, b) in before.iter().enumerate() {
            let a = action(&s, n);
            assert!(
                (a / b - 1.0).abs() < 1e-12,
                "mode {n}: action {a} after, {b} before"
            );
        }
    }

    /// The arrowhead solve inverts S = M + h/2 C + h²/4 K exactly.
    #[test]
    fn arrowhead_solve_inverts_the_step_matrix() {
        let spec = AxisSpec {
            linear_density: 4.4e-4,
            stiffness: 51.5,
            bending: 4.5e-5,
            length: 0.387,
        };
        let s = Segment::new(spec, 0.387, 48_000.0, ModeDamping::Constant(2e-4));
        let (m, _) = s.dense();
        let d = m.len();
        let h = 1.0 / 48_000.0;
        // Build S densely.
        let mut sm = m.clone();
        for i in 0..s.modes() {
            sm[i][i] = 1.0 / s.s_inv[i];
        }
        for a in 0..2 {
            for b in 0..2 {
                sm[s.modes() + a][s.modes() + b] = s.m_cc[a][b] + 0.25 * h * h * s.k_cc[a][b];
            }
        }
        let r: Vec<f64> = (0..d).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let mut y = r.clone();
        s.solve(&mut y);
        for i in 0..d {
            let back: f64 = (0..d).map(|j| sm[i][j] * y[j]).sum();
            assert!(
                (back - r[i]).abs() < 1e-9 * r.iter().map(|x| x.abs()).fold(0.0, f64::max),
                "row {i}: {back} vs {}",
                r[i]
            );
        }
    }

    fn paper_like_spec() -> AxisSpec {
        AxisSpec {
            linear_density: 4.4e-4,
            stiffness: 51.5,
            bending: 4.5e-5,
            length: 0.387,
        }
    }

    /// Under the paper's `C = βK` the end coordinates' stiffness is damped too: one step
    /// satisfies the trapezoidal rule for `M a + C v + K x = 0` with `C = βK` on the end
    /// block as well as on the sine modes. Moving ends only (the sine modes at rest), so
    /// the end block's damping is what the residual sees.
    #[test]
    fn proportional_damping_reaches_the_end_coordinates() {
        let c = 0.5e-4;
        let mut s = Segment::new(
            paper_like_spec(),
            0.387,
            48_000.0,
            ModeDamping::Proportional(c),
        );
        let (n, h) = (s.modes(), s.h);
        s.v[n] = 0.3;
        s.v[n + 1] = -0.1;
        s.x[n] = 1e-5;
        let mut a_new = vec![0.0; n + 2];
        s.free_rhs(&mut a_new);
        s.solve(&mut a_new);
        let (m, _) = s.dense();
        let d = n + 2;
        let mut k = vec![vec![0.0; d]; d];
        let mut cm = vec![vec![0.0; d]; d];
        for i in 0..n {
            k[i][i] = s.omega2[i];
            cm[i][i] = s.damp[i];
        }
        for a in 0..2 {
            for b in 0..2 {
                k[n + a][n + b] = s.k_cc[a][b];
                cm[n + a][n + b] = 2.0 * c * s.k_cc[a][b];
            }
        }
        let v1: Vec<f64> = (0..d)
            .map(|i| s.v[i] + 0.5 * h * (s.a[i] + a_new[i]))
            .collect();
        let x1: Vec<f64> = (0..d)
            .map(|i| s.x[i] + h * s.v[i] + 0.25 * h * h * (s.a[i] + a_new[i]))
            .collect();
        let mut scale: f64 = 0.0;
        for i in 0..d {
            let terms = [
                (0..d).map(|j| m[i][j] * a_new[j]).sum::<f64>(),
                (0..d).map(|j| cm[i][j] * v1[j]).sum::<f64>(),
                (0..d).map(|j| k[i][j] * x1[j]).sum::<f64>(),
            ];
            scale = terms.iter().fold(scale, |s, t| s.max(t.abs()));
        }
        let damping_share = (0..2)
            .map(|a| {
                (0..2)
                    .map(|b| cm[n + a][n + b] * v1[n + b])
                    .sum::<f64>()
                    .abs()
            })
            .fold(0.0, f64::max);
        assert!(damping_share > 1e-4 * scale, "{damping_share} vs {scale}");
        for i in 0..d {
            let res: f64 = (0..d)
                .map(|j| m[i][j] * a_new[j] + cm[i][j] * v1[j] + k[i][j] * x1[j])
                .sum();
            assert!(
                res.abs() < 1e-9 * scale,
                "row {i}: residual {res} of {scale}"
            );
        }
    }

    /// The fused step (a [`Segment::predict`], then [`Segment::advance`]) is the multi-pass
    /// one (free right-hand side, arrowhead solve, responses to the end and bow forces added,
    /// commit, excess taken out) to rounding, with and without a bow and a touched point, and
    /// the prediction the step leaves is the one the new state gives.
    #[test]
    fn the_fused_step_equals_the_multi_pass_step() {
        for (bowed, touched) in [(false, false), (true, false), (false, true), (true, true)] {
            let mut s = Segment::new(
                paper_like_spec(),
                0.387,
                48_000.0,
                ModeDamping::string_default(),
            );
            s.retune(0.3);
            let d = s.modes() + 2;
            // The active modes and the ends move; the modes the shorter length cannot
            // represent are inert, their state zero, as `retune` leaves them.
            let (active, slots) = (s.active_modes(), s.modes());
            let moving = |i: usize| i < active || i >= slots;
            for i in (0..d).filter(|&i| moving(i)) {
                s.x[i] = 1e-5 * ((i * 7 % 5) as f64 - 2.0);
                s.v[i] = 1e-2 * ((i * 3 % 7) as f64 - 3.0);
                s.a[i] = 3.0 * ((i * 5 % 11) as f64 - 5.0);
            }
            assert!(s.active_modes() < s.modes(), "the test needs inert modes");
            let mut reference = s.clone();
            let g = s.point_shape(0.04);
            let mut g_resp = g.clone();
            s.solve(&mut g_resp);
            let g_touch = s.point_shape(0.2);
            let mut touch_resp = g_touch.clone();
            s.solve(&mut touch_resp);
            let f_touch = -0.6;
            // M⁻¹ g: zero on the inert modes, as the bow's shape is.
            let inertial: Vec<f64> = (0..d)
                .map(|i| {
                    if moving(i) {
                        0.1 * (i as f64).sin()
                    } else {
                        0.0
                    }
                })
                .collect();
            let (f_pre, f_more, excess, ends) = (0.7, -0.3, 0.05, [0.2, -0.4]);
            // Reference: the multi-pass step, one pass per operation.
            let mut free = vec![0.0; d];
            reference.free_rhs(&mut free);
            reference.solve(&mut free);
            // The prediction is force-free: the bow's force comes in the step.
            let v_ref: f64 = if bowed {
                (0..d)
                    .map(|j| {
                        g[j] * (reference.v[j] + 0.5 * reference.h * (reference.a[j] + free[j]))
                    })
                    .sum()
            } else {
                0.0
            };
            let touch_ref: f64 = (0..d)
                .map(|j| {
                    g_touch[j] * (reference.v[j] + 0.5 * reference.h * (reference.a[j] + free[j]))
                })
                .sum();
            let mut acc = free.clone();
            if touched {
                for j in 0..d {
                    acc[j] += f_touch * touch_resp[j];
                }
            }
            for e in 0..2 {
                let mut r = vec![0.0; d];
                r[d - 2 + e] = 1.0;
                reference.solve(&mut r);
                for j in 0..d {
                    acc[j] += ends[e] * r[j];
                }
            }
            if bowed {
                for j in 0..d {
                    acc[j] += (f_pre + f_more) * g_resp[j];
                }
            }
            reference.commit(&acc);
            if bowed {
                for j in 0..d {
                    reference.a[j] -= excess * inertial[j];
                }
            }
            // Fused.
            let p = s.end_projection(&g);
            let mut t = vec![0.0; d];
            let bow_point = bowed.then_some(PointShape { shape: &g, p });
            let p_touch = s.end_projection(&g_touch);
            let touch = touched.then_some(PointShape {
                shape: &g_touch,
                p: p_touch,
            });
            let pred = s.predict(bow_point, touch, &mut t, Isa::Scalar);
            let commit = bowed.then(|| BowCommit {
                shape: &g,
                force: f_pre + f_more,
                p,
                inertial: &inertial,
                excess,
            });
            let mut next = pred;
            let step = SegmentStep {
                ends,
                bow: commit,
                touch: touch.map(|p| (p, f_touch)),
            };
            let out = s.advance(&mut next, &mut t, step, Isa::Scalar);
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
            let scale = |v: &[f64]| v.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
            assert!(close(pred.bow_velocity, v_ref, v_ref.abs().max(1e-300)));
            if touched {
                let v = pred.touch_velocity;
                assert!(close(v, touch_ref, touch_ref.abs()), "{v} vs {touch_ref}");
            }
            for (name, got, want) in [
                ("x", &s.x, &reference.x),
                ("v", &s.v, &reference.v),
                ("a", &s.a, &reference.a),
            ] {
                let sc = scale(want);
                for j in 0..d {
                    assert!(
                        close(got[j], want[j], sc),
                        "{name}[{j}]: {} vs {}",
                        got[j],
                        want[j]
                    );
                }
            }
            // The prediction the step left is the one the new state gives.
            let mut t_fresh = vec![0.0; d];
            let fresh = s.predict(bow_point, touch, &mut t_fresh, Isa::Scalar);
            let sc = scale(&t_fresh);
            for j in 0..d {
                assert!(
                    close(t[j], t_fresh[j], sc),
                    "t[{j}]: {} vs {}",
                    t[j],
                    t_fresh[j]
                );
            }
            for (got, want) in [
                (next.rc[0], fresh.rc[0]),
                (next.rc[1], fresh.rc[1]),
                (next.ac[0], fresh.ac[0]),
                (next.ac[1], fresh.ac[1]),
                (next.bow_velocity, fresh.bow_velocity),
                (next.touch_velocity, fresh.touch_velocity),
            ] {
                assert!(close(got, want, want.abs().max(1e-300)), "{got} vs {want}");
            }
            if bowed {
                let disp = Segment::dot(&g, &reference.x);
                let vel = Segment::dot(&g, &reference.v);
                assert!(close(out[0], disp, disp.abs()) && close(out[1], vel, vel.abs()));
            }
        }
    }

    /// The vectorised passes are the scalar ones to rounding, over many samples of a
    /// bowed segment whose active mode count is not a lane multiple (its slots are padded
    /// with inert modes), fed back from its own state.
    #[test]
    fn the_simd_segment_passes_equal_the_scalar_reference() {
        let mut fast = Segment::new(
            paper_like_spec(),
            0.387,
            48_000.0,
            ModeDamping::string_default(),
        );
        fast.retune(0.33);
        let d = fast.modes() + 2;
        assert!(fast.modes().is_multiple_of(simd::PAD));
        assert!(!fast.active_modes().is_multiple_of(8));
        let mut reference = fast.clone();
        let g = fast.point_shape(0.05);
        let p = fast.end_projection(&g);
        let g_touch = fast.point_shape(0.165);
        let touch = PointShape {
            p: fast.end_projection(&g_touch),
            shape: &g_touch,
        };
        let inertial: Vec<f64> = (0..d).map(|i| 0.1 * (i as f64).cos()).collect();
        let (mut t_fast, mut t_ref) = (vec![0.0; d], vec![0.0; d]);
        let bow_point = PointShape { shape: &g, p };
        let mut pred_fast = fast.predict(Some(bow_point), Some(touch), &mut t_fast, Isa::detect());
        let mut pred_ref = reference.predict(Some(bow_point), Some(touch), &mut t_ref, Isa::Scalar);
        let mut peak = [1e-300f64; 3];
        for step in 0..3_000 {
            let mut outs = Vec::new();
            for (seg, pred, t, isa) in [
                (&mut fast, &mut pred_fast, &mut t_fast, Isa::detect()),
                (&mut reference, &mut pred_ref, &mut t_ref, Isa::Scalar),
            ] {
                let kick = if step % 500 == 0 { 1.0 } else { 0.0 };
                let free_velocity = pred.bow_velocity;
                // Ends held softly by springs on their own displacement.
                let n = seg.modes();
                let ends = [-1e3 * seg.x[n], -2e3 * seg.x[n + 1]];
                let commit = BowCommit {
                    shape: &g,
                    force: kick - 0.5 * free_velocity,
                    p,
                    inertial: &inertial,
                    excess: 1e-3 * free_velocity,
                };
                // A light damper on the touched point, explicit: weak enough to stay stable.
                let touched = Some((touch, -0.01 * pred.touch_velocity));
                let step = SegmentStep {
                    ends,
                    bow: Some(commit),
                    touch: touched,
                };
                let out = seg.advance(pred, t, step, isa);
                outs.push((free_velocity, out));
            }
            let ((vf, of), (vr, or)) = (outs[0], outs[1]);
            // Relative to each output's peak so far: they cross zero.
            for (k, r) in [vr, or[0], or[1]].into_iter().enumerate() {
                peak[k] = peak[k].max(r.abs());
            }
            let close = |a: f64, b: f64, k: usize| (a - b).abs() <= 1e-10 * peak[k];
            assert!(close(vf, vr, 0), "step {step}: {vf} vs {vr}");
            assert!(
                close(of[0], or[0], 1) && close(of[1], or[1], 2),
                "step {step}: {of:?} vs {or:?}"
            );
        }
        let scale = reference.v.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
        for j in 0..d {
            assert!(
                (fast.v[j] - reference.v[j]).abs() <= 1e-10 * scale,
                "v[{j}]"
            );
        }
    }

    /// `mass_solve` inverts the mass matrix with held ends at rest, returning their
    /// reactions.
    #[test]
    fn mass_solve_holds_the_held_ends() {
        let s = Segment::new(
            paper_like_spec(),
            0.387,
            48_000.0,
            ModeDamping::Constant(2e-4),
        );
        let (m, _) = s.dense();
        let d = m.len();
        let r = s.point_shape(0.05);
        for held in [[false, false], [true, false], [false, true], [true, true]] {
            let mut y = r.clone();
            let reaction = s.mass_solve(&mut y, held);
            for e in 0..2 {
                if held[e] {
                    assert_eq!(y[d - 2 + e], 0.0);
                } else {
                    assert_eq!(reaction[e], 0.0);
                }
            }
            for i in 0..d {
                let back: f64 = (0..d).map(|j| m[i][j] * y[j]).sum();
                let want = r[i] + if i >= d - 2 { reaction[i + 2 - d] } else { 0.0 };
                assert!(
                    (back - want).abs() < 1e-9 * (1.0 + want.abs()),
                    "{held:?} row {i}: {back} vs {want}"
                );
            }
        }
    }
}
