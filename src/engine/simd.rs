//! Runtime instruction-set dispatch for the per-sample mode loops, through `pulp`, the crate faer itself uses: one binary runs on any x86-64, taking AVX-512
//! (x86-64-v4) or AVX2 + FMA (v3) where the CPU has them and a plain scalar loop otherwise.
//!
//! The kernels are written once, generic over [`pulp::Simd`]; their state vectors are padded
//! to a multiple of [`PAD`] lanes with inert (all-zero) modes, so every instruction set's
//! vectors tile them exactly and no kernel has a remainder loop.

pub use pulp::{Simd, WithSimd};

/// Padding of every SIMD state vector, in f64 lanes: the widest vector (AVX-512, 8 × f64).
pub const PAD: usize = 8;

/// `n` rounded up to a multiple of [`PAD`].
pub fn padded(n: usize) -> usize {
    n.div_ceil(PAD) * PAD
}

/// The instruction set a kernel runs on, detected once at construction (the token is a
/// zero-sized proof that the CPU has the features).
#[derive(Clone, Copy, Debug)]
pub enum Isa {
    /// Plain scalar code: baseline x86-64 or another architecture, and the reference.
    Scalar,
    #[cfg(target_arch = "x86_64")]
    /// AVX2 + FMA, 4 × f64.
    V3(pulp::x86::V3),
    #[cfg(target_arch = "x86_64")]
    /// AVX-512, 8 × f64.
    V4(pulp::x86::V4),
}

impl Default for Isa {
    fn default() -> Self {
        Self::detect()
    }
}

impl Isa {
    /// The widest instruction set this CPU has.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(s) = pulp::x86::V4::try_new() {
                return Isa::V4(s);
            }
            if let Some(s) = pulp::x86::V3::try_new() {
                return Isa::V3(s);
            }
        }
        Isa::Scalar
    }

    /// Every instruction set this CPU has, the scalar reference first: what a test runs a
    /// kernel on to hold each path to the others.
    pub fn all() -> Vec<Isa> {
        #[allow(unused_mut)]
        let mut all = vec![Isa::Scalar];
        #[cfg(target_arch = "x86_64")]
        {
            all.extend(pulp::x86::V3::try_new().map(Isa::V3));
            all.extend(pulp::x86::V4::try_new().map(Isa::V4));
        }
        all
    }

    /// f32 lanes of this instruction set's vectors.
    pub fn f32_lanes(self) -> usize {
        match self {
            Isa::Scalar => 1,
            #[cfg(target_arch = "x86_64")]
            Isa::V3(_) => 8,
            #[cfg(target_arch = "x86_64")]
            Isa::V4(_) => 16,
        }
    }

    /// Short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            #[cfg(target_arch = "x86_64")]
            Isa::V3(_) => "avx2",
            #[cfg(target_arch = "x86_64")]
            Isa::V4(_) => "avx512",
        }
    }

    /// Runs `op` vectorised, or `scalar(op)` without SIMD.
    #[inline(always)]
    pub fn dispatch<Op: WithSimd>(
        self,
        op: Op,
        scalar: impl FnOnce(Op) -> Op::Output,
    ) -> Op::Output {
        match self {
            Isa::Scalar => scalar(op),
            #[cfg(target_arch = "x86_64")]
            Isa::V3(s) => Simd::vectorize(s, op),
            #[cfg(target_arch = "x86_64")]
            Isa::V4(s) => Simd::vectorize(s, op),
        }
    }
}
