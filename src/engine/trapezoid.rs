//! The trapezoidal (average-acceleration) rule for one damped mode, `q̈ + 2ζω q̇ + ω² q = F`,
//! the integrator every modal bank of the engine steps by: the strings' segments, the coupled
//! body and the one-way driven body each keep their own storage layout for speed, but take
//! their coefficients from here.
//!
//! The rule maps an analog resonance ω_a to the digital `(2/h) atan(ω_a h/2)`, about
//! `(ωh)²/12` flat (5 cents at 1.4 kHz at 48 kHz). Building each mode with the prewarped
//! `ω̃ = (2/h) tan(ωh/2)` puts it exactly at its own frequency at every sample rate.

/// Highest mode frequency kept, as a fraction of the sample rate: above it the prewarp
/// tangent grows without bound and the mode is not representable.
pub const MAX_FREQ_FRACTION: f64 = 0.45;

/// Whether a mode at `omega` (rad/s) is representable at `sample_rate`.
pub fn representable(omega: f64, sample_rate: f64) -> bool {
    omega > 0.0 && omega < std::f64::consts::TAU * MAX_FREQ_FRACTION * sample_rate
}

/// The prewarped frequency ω̃ the rule needs to ring at `omega` with step `h`.
pub fn prewarp(omega: f64, h: f64) -> f64 {
    2.0 / h * (0.5 * omega * h).tan()
}

/// The constant `K` of the bilinear map `s = K (z − 1)/(z + 1)` prewarped to `omega`
/// (rad/s), `ω / tan(ωT/2)`: a filter mapped with it has its analogue response exactly at
/// `omega`. (With `K = 2/h` the map is this rule; [`prewarp`] moves the mode instead.)
pub fn bilinear_constant(omega: f64, sample_rate: f64) -> f64 {
    omega / (0.5 * omega / sample_rate).tan()
}

/// The frequency a prewarped `omega_warped` rings at: the inverse of [`prewarp`].
pub fn unwarp(omega_warped: f64, h: f64) -> f64 {
    2.0 / h * (0.5 * omega_warped * h).atan()
}

/// One mode's terms in the rule, at step `h`: the acceleration at the end of a sample is
/// `a' = (F' - c (v + h/2 a) - k (x + h v + h²/4 a)) / D`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trapezoid {
    /// Prewarped stiffness ω̃² (per unit modal mass).
    pub stiffness: f64,
    /// Damping 2ζω̃.
    pub damping: f64,
    /// `D = 1 + h ζω̃ + h² ω̃²/4`: the mass, damping and stiffness the new acceleration sees.
    pub d: f64,
}

impl Trapezoid {
    /// A mode at `omega` (rad/s, prewarped here) with damping ratio `zeta` (negative values
    /// count as zero) at step `h`.
    pub fn new(omega: f64, zeta: f64, h: f64) -> Self {
        let w = prewarp(omega, h);
        let z = zeta.max(0.0);
        Self {
            stiffness: w * w,
            damping: 2.0 * z * w,
            d: 1.0 + h * z * w + 0.25 * h * h * w * w,
        }
    }

    /// The same rule as a two-pole update of displacement and velocity under a force held
    /// over the sample: `q' = a11 q + a12 v + bq (F + F')`, `v' = a21 q + a22 v + bv (F + F')`.
    pub fn two_pole(&self, h: f64) -> TwoPole {
        let (k, c, d) = (self.stiffness, self.damping, self.d);
        let (zwh, wwhh) = (0.5 * c * h, 0.25 * k * h * h);
        TwoPole {
            a11: (1.0 + zwh - wwhh) / d,
            a12: h / d,
            a21: -k * h / d,
            a22: (1.0 - zwh - wwhh) / d,
            bq: 0.25 * h * h / d,
            bv: 0.5 * h / d,
        }
    }
}

/// [`Trapezoid`] in displacement-velocity form, for a bank that holds no accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPole {
    pub a11: f64,
    pub a12: f64,
    pub a21: f64,
    pub a22: f64,
    pub bq: f64,
    pub bv: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free decay of one mode in two-pole form: the digital oscillation lands on ω
    /// (prewarping) at every sample rate, within 0.05 cents over half a second of zero
    /// crossings (the crossing interpolation's error, not the rule's).
    #[test]
    fn a_mode_rings_at_its_frequency_at_every_sample_rate() {
        for fs in [44_100.0, 48_000.0, 96_000.0] {
            let h = 1.0 / fs;
            for f in [440.0, 1400.0, 8000.0] {
                let p = Trapezoid::new(std::f64::consts::TAU * f, 1e-4, h).two_pole(h);
                // Kicked by a unit force over one sample, then free.
                let (mut q, mut v) = (p.bq, p.bv);
                let mut crossings = Vec::new();
                let mut last = v;
                for i in 0..(fs * 0.5) as usize {
                    (q, v) = (p.a11 * q + p.a12 * v, p.a21 * q + p.a22 * v);
                    if last < 0.0 && v >= 0.0 {
                        crossings.push(i as f64 + last / (last - v));
                    }
                    last = v;
                }
                let periods = (crossings.len() - 1) as f64;
                let measured = fs * periods / (crossings.last().unwrap() - crossings[0]);
                let cents = 1200.0 * (measured / f).log2();
                assert!(cents.abs() < 0.05, "{f} Hz at {fs}: {cents} cents");
            }
        }
    }

    #[test]
    fn unwarp_inverts_prewarp() {
        let h = 1.0 / 48_000.0;
        for f in [10.0, 1000.0, 20_000.0] {
            let w = std::f64::consts::TAU * f;
            assert!((unwarp(prewarp(w, h), h) / w - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn modes_above_the_limit_are_not_representable() {
        let fs = 48_000.0;
        assert!(representable(std::f64::consts::TAU * 1000.0, fs));
        assert!(!representable(std::f64::consts::TAU * 0.46 * fs, fs));
        assert!(!representable(0.0, fs));
    }
}
