//! A bank of damped modes driven at one point, advanced by the trapezoidal rule with
//! prewarped frequencies, in structure-of-arrays form.
//!
//! Mode `j`: `q̈ + 2ζω q̇ + ω² q = g_j F`. The trapezoidal rule makes the next velocity
//! depend on the next force linearly, `v' = v_free + b_v F'`, which is what lets the friction
//! law be solved in closed form each sample. It maps the analog resonance ω_a to the digital
//! `(2/h) atan(ω_a h/2)`; building the bank with `ω_a = (2/h) tan(ω h/2)` puts every mode
//! exactly at its own frequency (DESIGN.md: the unwarped rule is ~5 cents flat at 1.4 kHz).

use super::simd::{self, Isa, Simd, WithSimd};

/// Per-mode coefficients and state, one entry per mode in each vector, padded with inert
/// modes (all-zero coefficients) to a multiple of [`simd::PAD`] lanes.
///
/// The state kept is the *free* state of the last [`predict`](Self::predict) and the force
/// [`commit`](Self::commit) gave it: the committed state is `q = q_free + bq F`, `v = v_free +
/// bv F`, formed only when read. Folding that into the next update's coefficients (`eq`,
/// `ev`) makes a sample one pass over the modes instead of two.
#[derive(Clone, Debug, Default)]
pub struct ModalBank {
    /// Modes kept (the vectors are longer by the padding).
    len: usize,
    a11: Vec<f64>,
    a12: Vec<f64>,
    a21: Vec<f64>,
    a22: Vec<f64>,
    /// Response of q and v to the sum of this and the next sample's force.
    bq: Vec<f64>,
    bv: Vec<f64>,
    /// Response of the next free q and v to the last committed force:
    /// `eq = a11 bq + a12 bv + bq`, `ev = a21 bq + a22 bv + bv`.
    eq: Vec<f64>,
    ev: Vec<f64>,
    /// Collocated output gain (the mode shape at the driving point).
    c: Vec<f64>,
    /// Free (zero next-force) state of the sample last predicted.
    q_free: Vec<f64>,
    v_free: Vec<f64>,
    /// Force committed for the sample last predicted.
    last_force: f64,
    /// How much the first term of the next trapezoidal force sum differs from
    /// `last_force` ([`hold_force`](ModalBank::hold_force)); usually zero.
    held_excess: f64,
    /// Σ c_j b_v,j: instantaneous velocity per newton at the driving point.
    admittance: f64,
    /// Instruction set the update runs on.
    isa: Isa,
}

/// The vectorised [`ModalBank::predict`]: the same update as
/// [`ModalBank::predict_scalar`], over SIMD lanes with fused multiply-adds.
struct Predict<'a> {
    bank: &'a mut ModalBank,
}

impl WithSimd for Predict<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let b = self.bank;
        let (a11, _) = S::as_simd_f64s(&b.a11);
        let (a12, _) = S::as_simd_f64s(&b.a12);
        let (a21, _) = S::as_simd_f64s(&b.a21);
        let (a22, _) = S::as_simd_f64s(&b.a22);
        let (eq, _) = S::as_simd_f64s(&b.eq);
        let (ev, _) = S::as_simd_f64s(&b.ev);
        let (c, _) = S::as_simd_f64s(&b.c);
        let (qf, _) = S::as_mut_simd_f64s(&mut b.q_free);
        let (vf, _) = S::as_mut_simd_f64s(&mut b.v_free);
        let n = qf.len();
        let (a11, a12, a21, a22) = (&a11[..n], &a12[..n], &a21[..n], &a22[..n]);
        let (eq, ev, c, vf) = (&eq[..n], &ev[..n], &c[..n], &mut vf[..n]);
        let f = simd.splat_f64s(b.last_force);
        let mut acc = simd.splat_f64s(0.0);
        for j in 0..n {
            let (q, v) = (qf[j], vf[j]);
            let nq = simd.mul_add_e_f64s(
                a11[j],
                q,
                simd.mul_add_e_f64s(a12[j], v, simd.mul_f64s(eq[j], f)),
            );
            let nv = simd.mul_add_e_f64s(
                a21[j],
                q,
                simd.mul_add_e_f64s(a22[j], v, simd.mul_f64s(ev[j], f)),
            );
            qf[j] = nq;
            vf[j] = nv;
            acc = simd.mul_add_e_f64s(c[j], nv, acc);
        }
        simd.reduce_sum_f64s(acc)
    }
}

/// Trapezoidal two-pole update of one mode with unit input gain:
/// `q' = a11 q + a12 v + bq (F + F')`, `v' = a21 q + a22 v + bv (F + F')`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPole {
    pub a11: f64,
    pub a12: f64,
    pub a21: f64,
    pub a22: f64,
    pub bq: f64,
    pub bv: f64,
}

impl TwoPole {
    /// Coefficients for a mode at `omega` (rad/s, prewarped here) with damping ratio `zeta`
    /// at time step `h`.
    pub fn new(omega: f64, zeta: f64, h: f64) -> Self {
        let w = 2.0 / h * (0.5 * omega * h).tan();
        let z = zeta.max(0.0);
        let d = 1.0 + z * w * h + 0.25 * w * w * h * h;
        Self {
            a11: (1.0 + z * w * h - 0.25 * w * w * h * h) / d,
            a12: h / d,
            a21: -w * w * h / d,
            a22: (1.0 - z * w * h - 0.25 * w * w * h * h) / d,
            bq: 0.25 * h * h / d,
            bv: 0.5 * h / d,
        }
    }

    /// Whether a mode at `omega` is representable at `sample_rate`.
    pub fn representable(omega: f64, sample_rate: f64) -> bool {
        omega > 0.0 && omega < std::f64::consts::TAU * MAX_FREQ_FRACTION * sample_rate
    }
}

/// Highest mode frequency kept, as a fraction of the sample rate: above it the prewarp
/// tangent blows up and the mode is not representable.
pub const MAX_FREQ_FRACTION: f64 = 0.45;

impl ModalBank {
    /// A bank of the modes `(omega, zeta, gain)` with `omega < 2π · 0.45 fs`; others are
    /// dropped. `gain` is the mode shape at the driving point (input and output).
    pub fn new(modes: impl IntoIterator<Item = (f64, f64, f64)>, sample_rate: f64) -> Self {
        let h = 1.0 / sample_rate;
        let mut b = ModalBank {
            isa: Isa::detect(),
            ..ModalBank::default()
        };
        for (omega, zeta, g) in modes {
            if !TwoPole::representable(omega, sample_rate) {
                continue;
            }
            let t = TwoPole::new(omega, zeta, h);
            b.a11.push(t.a11);
            b.a12.push(t.a12);
            b.a21.push(t.a21);
            b.a22.push(t.a22);
            b.bq.push(t.bq * g);
            b.bv.push(t.bv * g);
            b.eq.push(t.a11 * t.bq * g + t.a12 * t.bv * g + t.bq * g);
            b.ev.push(t.a21 * t.bq * g + t.a22 * t.bv * g + t.bv * g);
            b.c.push(g);
        }
        b.len = b.c.len();
        b.admittance = b.c.iter().zip(&b.bv).map(|(c, bv)| c * bv).sum();
        let n = simd::padded(b.len);
        for v in [
            &mut b.a11, &mut b.a12, &mut b.a21, &mut b.a22, &mut b.bq, &mut b.bv, &mut b.eq,
            &mut b.ev, &mut b.c,
        ] {
            v.resize(n, 0.0);
        }
        b.q_free = vec![0.0; n];
        b.v_free = vec![0.0; n];
        b
    }

    /// Runs the update on `isa` from now on (the default is the widest the CPU has):
    /// [`Isa::Scalar`] gives the reference loop, for benchmarks and tests.
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// The instruction set the update runs on.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Number of modes kept.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Velocity at the driving point per newton of the next sample's force.
    pub fn admittance(&self) -> f64 {
        self.admittance
    }

    /// Advances to the free state (next force zero) and returns the driving-point velocity.
    /// Call once per sample, then [`commit`](Self::commit).
    pub fn predict(&mut self) -> f64 {
        let vel = self
            .isa
            .dispatch(Predict { bank: self }, |p| p.bank.predict_scalar());
        vel + self.apply_held_excess()
    }

    /// The part of the next free state due to a held force other than the committed one
    /// (`bq`, `bv` times the difference), added after the fused update; returns its
    /// driving-point velocity.
    fn apply_held_excess(&mut self) -> f64 {
        let d = std::mem::take(&mut self.held_excess);
        if d == 0.0 {
            return 0.0;
        }
        for j in 0..self.len {
            self.q_free[j] += self.bq[j] * d;
            self.v_free[j] += self.bv[j] * d;
        }
        self.admittance * d
    }

    /// [`predict`](Self::predict) as a plain scalar loop: the reference the SIMD kernel is
    /// tested against, and the scalar path on CPUs without AVX2.
    pub fn predict_scalar(&mut self) -> f64 {
        let f = self.last_force;
        let mut vel = 0.0;
        for j in 0..self.len {
            let (q, v) = (self.q_free[j], self.v_free[j]);
            let vf = self.a21[j] * q + self.a22[j] * v + self.ev[j] * f;
            self.q_free[j] = self.a11[j] * q + self.a12[j] * v + self.eq[j] * f;
            self.v_free[j] = vf;
            vel += self.c[j] * vf;
        }
        vel
    }

    /// Commits the sample with force `f` (after [`predict`](Self::predict)): O(1), the next
    /// `predict` applies it.
    pub fn commit(&mut self, f: f64) {
        self.last_force = f;
        self.held_excess = 0.0;
    }

    /// Replaces the force the bank holds from the last sample as the first term of the next
    /// trapezoidal sum, keeping the committed state. For a force integrated by another rule
    /// (`bow::BowContact`): the sum moves the state, the split between the two samples does
    /// not.
    pub fn hold_force(&mut self, f: f64) {
        self.held_excess = f - self.last_force;
    }

    /// Committed displacements and velocities, `(q_j, v_j)`.
    fn state(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let f = self.last_force;
        (0..self.len).map(move |j| {
            (
                self.q_free[j] + self.bq[j] * f,
                self.v_free[j] + self.bv[j] * f,
            )
        })
    }

    /// `Σ r_j q_j`: a linear read-out of the displacements.
    pub fn read(&self, r: &[f64]) -> f64 {
        self.state().zip(r).map(|((q, _), r)| q * r).sum()
    }

    /// Displacement at the driving point, `Σ c_j q_j`.
    pub fn displacement(&self) -> f64 {
        self.read(&self.c)
    }

    /// Velocity at the driving point, `Σ c_j v_j`.
    pub fn velocity(&self) -> f64 {
        self.state().zip(&self.c).map(|((_, v), c)| v * c).sum()
    }

    /// Modal energy `½ Σ (v² + ω_a² q²)` (unit modal masses), for silence detection.
    pub fn energy(&self) -> f64 {
        // ω_a² = -a21 · D / h; use the update's own coefficients via a12 = h / D.
        self.state()
            .zip(self.a21.iter().zip(&self.a12))
            .map(|((q, v), (a21, a12))| 0.5 * (v * v - a21 / a12 * q * q))
            .sum()
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.q_free.iter_mut().for_each(|x| *x = 0.0);
        self.v_free.iter_mut().for_each(|x| *x = 0.0);
        self.last_force = 0.0;
        self.held_excess = 0.0;
    }

    /// Zeroes states too small to matter, so silent voices do not crawl into denormals.
    pub fn flush_denormals(&mut self) {
        for x in self.q_free.iter_mut().chain(self.v_free.iter_mut()) {
            if x.abs() < 1e-30 {
                *x = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free decay of one mode: the digital oscillation lands exactly on ω (prewarping) at any
    /// sample rate, and decays at about ζω.
    #[test]
    fn a_mode_rings_at_its_frequency_at_every_sample_rate() {
        for fs in [44_100.0, 48_000.0, 96_000.0] {
            for f in [440.0, 1400.0, 8000.0] {
                let omega = std::f64::consts::TAU * f;
                let mut bank = ModalBank::new([(omega, 1e-4, 1.0)], fs);
                // Kick it, then count zero crossings over many periods.
                bank.predict();
                bank.commit(1.0);
                let n = (fs * 0.5) as usize;
                let mut last = bank.velocity();
                let mut crossings = Vec::new();
                for i in 0..n {
                    bank.predict();
                    bank.commit(0.0);
                    let v = bank.velocity();
                    if last < 0.0 && v >= 0.0 {
                        crossings.push(i as f64 + last / (last - v));
                    }
                    last = v;
                }
                let periods = (crossings.len() - 1) as f64;
                let measured = fs * periods / (crossings.last().unwrap() - crossings[0]);
                let cents = 1200.0 * (measured / f).log2();
                assert!(
                    cents.abs() < 0.05,
                    "{f} Hz at {fs}: {measured} ({cents} cents)"
                );
            }
        }
    }

    /// The vectorised update is the scalar reference's to rounding: over 10,000 samples of a
    /// 203-mode bank (not a lane multiple) under a force fed back from its own velocity, every
    /// predicted velocity agrees to 1e-12 of the sum of the terms' magnitudes.
    #[test]
    fn the_simd_kernel_equals_the_scalar_reference() {
        let modes = (1..=203).map(|n| {
            let n = n as f64;
            (
                std::f64::consts::TAU * 97.0 * n,
                1e-3 / n,
                (0.7 * n).sin() / n,
            )
        });
        let mut simd_bank = ModalBank::new(modes, 48_000.0);
        let mut scalar = simd_bank.clone();
        scalar.set_isa(Isa::Scalar);
        eprintln!("kernel: {}", simd_bank.isa().name());
        let scale: f64 = simd_bank.c.iter().map(|c| c.abs()).sum();
        for i in 0..10_000 {
            let kick = if i % 480 == 0 { 1.0 } else { 0.0 };
            let (a, b) = (simd_bank.predict(), scalar.predict());
            let vmax = simd_bank.v_free.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                (a - b).abs() <= 1e-12 * scale * vmax.max(1e-300),
                "sample {i}: {a} vs {b}"
            );
            simd_bank.commit(kick - 0.3 * a);
            scalar.commit(kick - 0.3 * a);
        }
        for (x, y) in simd_bank.q_free.iter().zip(&scalar.q_free) {
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-12), "{x} vs {y}");
        }
    }

    #[test]
    fn modes_above_the_limit_are_dropped() {
        let fs = 48_000.0;
        let bank = ModalBank::new(
            [
                (std::f64::consts::TAU * 1000.0, 0.0, 1.0),
                (std::f64::consts::TAU * 30_000.0, 0.0, 1.0),
            ],
            fs,
        );
        assert_eq!(bank.len(), 1);
    }
}
