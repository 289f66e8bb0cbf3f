//! A bank of damped modes driven at one point, advanced by the trapezoidal rule with
//! prewarped frequencies, in structure-of-arrays form.
//!
//! Mode `j`: `q̈ + 2ζω q̇ + ω² q = g_j F`. The trapezoidal rule makes the next velocity
//! depend on the next force linearly, `v' = v_free + b_v F'`, which is what lets the friction
//! law be solved in closed form each sample. It maps the analog resonance ω_a to the digital
//! `(2/h) atan(ω_a h/2)`; building the bank with `ω_a = (2/h) tan(ω h/2)` puts every mode
//! exactly at its own frequency (DESIGN.md: the unwarped rule is ~5 cents flat at 1.4 kHz).

/// Per-mode coefficients and state, one entry per mode in each vector.
#[derive(Clone, Debug, Default)]
pub struct ModalBank {
    a11: Vec<f64>,
    a12: Vec<f64>,
    a21: Vec<f64>,
    a22: Vec<f64>,
    /// Response of q and v to the sum of this and the next sample's force.
    bq: Vec<f64>,
    bv: Vec<f64>,
    /// Collocated output gain (the mode shape at the driving point).
    c: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    /// Free (zero next-force) state of the sample being computed.
    q_free: Vec<f64>,
    v_free: Vec<f64>,
    /// Force applied in the previous sample.
    last_force: f64,
    /// Σ c_j b_v,j: instantaneous velocity per newton at the driving point.
    admittance: f64,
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
        let mut b = ModalBank::default();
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
            b.c.push(g);
        }
        let n = b.c.len();
        b.q = vec![0.0; n];
        b.v = vec![0.0; n];
        b.q_free = vec![0.0; n];
        b.v_free = vec![0.0; n];
        b.admittance = b.c.iter().zip(&b.bv).map(|(c, bv)| c * bv).sum();
        b
    }

    /// Number of modes kept.
    pub fn len(&self) -> usize {
        self.c.len()
    }

    pub fn is_empty(&self) -> bool {
        self.c.is_empty()
    }

    /// Velocity at the driving point per newton of the next sample's force.
    pub fn admittance(&self) -> f64 {
        self.admittance
    }

    /// Advances to the free state (next force zero) and returns the driving-point velocity.
    pub fn predict(&mut self) -> f64 {
        let f = self.last_force;
        let mut vel = 0.0;
        for j in 0..self.c.len() {
            let (q, v) = (self.q[j], self.v[j]);
            let qf = self.a11[j] * q + self.a12[j] * v + self.bq[j] * f;
            let vf = self.a21[j] * q + self.a22[j] * v + self.bv[j] * f;
            self.q_free[j] = qf;
            self.v_free[j] = vf;
            vel += self.c[j] * vf;
        }
        vel
    }

    /// Commits the sample with force `f` (after [`predict`](Self::predict)).
    pub fn commit(&mut self, f: f64) {
        for j in 0..self.c.len() {
            self.q[j] = self.q_free[j] + self.bq[j] * f;
            self.v[j] = self.v_free[j] + self.bv[j] * f;
        }
        self.last_force = f;
    }

    /// Replaces the force the bank holds from the last sample, the first term of the next
    /// trapezoidal sum. For a force integrated by another rule (`bow::BowContact`): the
    /// sum moves the state, the split between the two samples does not.
    pub fn hold_force(&mut self, f: f64) {
        self.last_force = f;
    }

    /// `Σ r_j q_j`: a linear read-out of the displacements.
    pub fn read(&self, r: &[f64]) -> f64 {
        self.q.iter().zip(r).map(|(q, r)| q * r).sum()
    }

    /// Displacement at the driving point, `Σ c_j q_j`.
    pub fn displacement(&self) -> f64 {
        self.read(&self.c)
    }

    /// Velocity at the driving point, `Σ c_j v_j`.
    pub fn velocity(&self) -> f64 {
        self.v.iter().zip(&self.c).map(|(v, c)| v * c).sum()
    }

    /// Modal energy `½ Σ (v² + ω_a² q²)` (unit modal masses), for silence detection.
    pub fn energy(&self) -> f64 {
        // ω_a² = -a21 · D / h; use the update's own coefficients via a12 = h / D.
        self.q
            .iter()
            .zip(&self.v)
            .zip(self.a21.iter().zip(&self.a12))
            .map(|((q, v), (a21, a12))| 0.5 * (v * v - a21 / a12 * q * q))
            .sum()
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.q.iter_mut().for_each(|x| *x = 0.0);
        self.v.iter_mut().for_each(|x| *x = 0.0);
        self.last_force = 0.0;
    }

    /// Zeroes states too small to matter, so silent voices do not crawl into denormals.
    pub fn flush_denormals(&mut self) {
        for x in self.q.iter_mut().chain(self.v.iter_mut()) {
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
