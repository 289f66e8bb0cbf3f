//! An open tube of air driven at its closed end: plane waves between a piston and an open,
//! unflanged end. What the open back of a drum-like resonator (the erhu's soundbox) radiates
//! per unit volume velocity its skin pushes in, in closed form and as a sum of resonances a
//! real-time filter can run.
//!
//! With the time dependence `e^{jωt}`, a tube of length `L` and area `A`, and the end's
//! radiation impedance `Z_L = ρc/A [(ka)²/4 + j δ k]` (Levine and Schwinger's low-`ka`
//! unflanged end: resistance `(ka)²/4`, end correction `δ = 0.6133 a`, `a = √(A/π)`), the
//! transfer matrix of the tube gives the volume velocity leaving the open end per unit
//! volume velocity entering at the closed one:
//!
//! `T(ω) = 1 / (cos kL − δk sin kL + j (ka)²/4 sin kL)`.
//!
//! `T(0) = 1` (the air moves as a plug); its poles are the quarter-wave resonances
//! `k(L + δ) ≈ (2n − 1)π/2`, damped by what the end radiates.

use faer::c64;

/// Levine and Schwinger's end correction of an unflanged pipe, per unit radius.
pub const END_CORRECTION: f64 = 0.6133;

/// Steps of the continuation that follows each resonance from the lossless tube.
const STEPS: usize = 128;

/// A tube closed at one end by the driver and open at the other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenTube {
    /// Length from the driven end to the open one (m).
    pub length: f64,
    /// Cross-section (m²).
    pub area: f64,
    /// Speed of sound (m/s).
    pub sound_speed: f64,
}

/// One resonance of [`OpenTube::transfer`] as a pole pair: `r/(s − p) + r̄/(s − p̄)` in the
/// Laplace variable `s = jω`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Resonance {
    /// `p` (rad/s), in the left half-plane.
    pub pole: [f64; 2],
    /// `r` (rad/s).
    pub residue: [f64; 2],
}

impl Resonance {
    /// Its value at `s = jω`.
    pub fn at(&self, omega: f64) -> c64 {
        let s = c64::new(0.0, omega);
        let (p, r) = (
            c64::new(self.pole[0], self.pole[1]),
            c64::new(self.residue[0], self.residue[1]),
        );
        r / (s - p) + r.conj() / (s - p.conj())
    }
}

/// The tube's resonances below a frequency, and the constant that makes their sum exact at
/// rest (the resonances above, each nearly constant so far below them).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Resonances {
    pub resonances: Vec<Resonance>,
    pub constant: f64,
}

impl Resonances {
    pub fn at(&self, omega: f64) -> c64 {
        self.resonances
            .iter()
            .map(|r| r.at(omega))
            .fold(c64::new(self.constant, 0.0), |a, b| a + b)
    }
}

impl OpenTube {
    /// Equivalent radius `√(A/π)` (m).
    pub fn radius(&self) -> f64 {
        (self.area / std::f64::consts::PI).sqrt()
    }

    /// The denominator `D(k)` of the transfer and its derivative, with the end's radiation
    /// resistance scaled by `t` (1 for the tube itself).
    fn denominator_at(&self, k: c64, t: f64) -> (c64, c64) {
        let (l, a) = (self.length, self.radius());
        let delta = END_CORRECTION * a;
        let j = c64::new(0.0, 1.0);
        let (s, c) = ((k * l).sin(), (k * l).cos());
        let a = a * t.sqrt();
        let rad = k * k * (a * a / 4.0);
        let d = c - k * delta * s + j * rad * s;
        let dd = -s * l - (s + k * l * c) * delta + j * (k * (a * a / 2.0) * s + rad * l * c);
        (d, dd)
    }

    fn denominator(&self, k: c64) -> (c64, c64) {
        self.denominator_at(k, 1.0)
    }

    /// Volume velocity out of the open end per unit volume velocity into the closed end, at
    /// `omega` (rad/s).
    pub fn transfer(&self, omega: f64) -> c64 {
        let k = c64::new(omega / self.sound_speed, 0.0);
        c64::new(1.0, 0.0) / self.denominator(k).0
    }

    /// The resonances up to `max_omega` (rad/s), each with its residue; the constant makes
    /// `T(0) = 1`. Each is followed by Newton's method from the lossless tube's root as the
    /// end's resistance is turned up in steps: where `(ka)²` grows large the roots drift
    /// toward the half-wave ones, and a single Newton start would land on a neighbour.
    pub fn resonances(&self, max_omega: f64) -> Resonances {
        let c = self.sound_speed;
        let delta = END_CORRECTION * self.radius();
        let mut resonances = Vec::new();
        for n in 1.. {
            // The lossless root, cot kL = δk, lies in ((n−1)π, (n−1)π + π/2) / L: bisected.
            let lossless = |k: f64| (k * self.length).cos() - k * delta * (k * self.length).sin();
            let (mut lo, mut hi) = (
                (n - 1) as f64 * std::f64::consts::PI / self.length,
                ((n - 1) as f64 + 0.5) * std::f64::consts::PI / self.length,
            );
            if lo * c > max_omega {
                break;
            }
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (lossless(mid) > 0.0) == (lossless(lo) > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let k0 = 0.5 * (lo + hi);
            if k0 * c > max_omega {
                break;
            }
            let mut k = c64::new(k0, 0.0);
            let reach = 0.1 * std::f64::consts::PI / self.length;
            for step in 1..=STEPS {
                let t = step as f64 / STEPS as f64;
                for _ in 0..50 {
                    let (d, dd) = self.denominator_at(k, t);
                    // A step of at most a tenth of the roots' spacing keeps to this root.
                    let mut delta = d / dd;
                    if delta.norm() > reach {
                        delta *= reach / delta.norm();
                    }
                    k -= delta;
                    if delta.norm() < 1e-13 * k.norm() {
                        break;
                    }
                }
            }
            // Near the pole T ≈ 1/(D'(k_n)(k − k_n)) and k = s/(jc).
            let j = c64::new(0.0, 1.0);
            let pole = j * k * c;
            let residue = j * c / self.denominator(k).1;
            resonances.push(Resonance {
                pole: [pole.re, pole.im],
                residue: [residue.re, residue.im],
            });
        }
        let at_rest: f64 = resonances.iter().map(|r| r.at(0.0).re).sum();
        Resonances {
            resonances,
            constant: 1.0 - at_rest,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn erhu_like() -> OpenTube {
        OpenTube {
            length: 0.13,
            area: 5.03e-3,
            sound_speed: 343.2,
        }
    }

    #[test]
    fn the_first_resonance_is_the_quarter_wave_of_the_corrected_length() {
        let tube = erhu_like();
        let r = tube.resonances(TAU * 2000.0);
        let p = c64::new(r.resonances[0].pole[0], r.resonances[0].pole[1]);
        let f = p.norm() / TAU;
        let quarter = tube.sound_speed / (4.0 * (tube.length + END_CORRECTION * tube.radius()));
        // The radiation resistance moves the pole by O((ka)²) ≈ 0.1 of its width: 0.5%.
        assert!((f / quarter - 1.0).abs() < 5e-3, "{f} against {quarter}");
        // Its Q is the end's radiation alone, Q ≈ (2n−1)π/... order 10-30 for ka ≈ 0.4.
        let q = p.norm() / (-2.0 * p.re);
        assert!((5.0..100.0).contains(&q), "Q {q}");
        // Near the peak the transfer is its own pole term: |T| ≈ |r| / (−Re p).
        let peak = tube.transfer(p.im).norm();
        let pole_term = r_norm(&r.resonances[0]) / -p.re;
        assert!(
            (peak / pole_term - 1.0).abs() < 0.05,
            "{peak} against {pole_term}"
        );
    }

    fn r_norm(r: &Resonance) -> f64 {
        r.residue[0].hypot(r.residue[1])
    }

    #[test]
    fn the_resonances_sum_to_the_closed_form_below_the_last() {
        let tube = erhu_like();
        let sum = tube.resonances(TAU * 20_000.0);
        let mut worst: f64 = 0.0;
        for i in 0..200 {
            let f = 20.0 * (6000.0f64 / 20.0).powf(i as f64 / 199.0);
            let (exact, modal) = (tube.transfer(TAU * f), sum.at(TAU * f));
            worst = worst.max((modal - exact).norm() / exact.norm());
        }
        // Resonances up to 20 kHz and a constant for the rest: what is left below 6 kHz is
        // the variation of the omitted poles' terms, (f/f_N)² ≈ 10% of their sum, itself a
        // few percent (measured 6e-4).
        assert!(worst < 2e-3, "{worst}");
        assert!((sum.at(0.0).re - 1.0).abs() < 1e-12);
    }
}
