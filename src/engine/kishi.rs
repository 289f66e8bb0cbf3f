//! Kishi's model (paper section 2.1): an ideal flexible string with fixed ends, by modal
//! expansion, bowed through eq. 1; its output is the force on the bridge.

use super::bow::{BowContact, BowInput};
use super::friction::FrictionLaw;
use super::modal_bank::ModalBank;

/// The string's physical constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealStringSpec {
    /// Vibrating length L (m).
    pub length: f64,
    /// Tension T (N).
    pub tension: f64,
    /// Mass per length μ (kg/m).
    pub linear_density: f64,
    /// Bowing point, distance from the bridge (m).
    pub bow_position: f64,
}

impl IdealStringSpec {
    /// Fundamental `c / 2L`.
    pub fn fundamental_hz(&self) -> f64 {
        (self.tension / self.linear_density).sqrt() / (2.0 * self.length)
    }
}

/// An ideal string bowed at one point, in both transverse planes.
pub struct IdealString {
    spec: IdealStringSpec,
    y: ModalBank,
    z: ModalBank,
    /// Bridge-force read-out `T φ_n'(0)` per mode.
    bridge_gain: Vec<f64>,
    contact: BowContact,
    law: FrictionLaw,
}

/// What one sample produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IdealStringSample {
    /// String velocity at the bow (y_S, z_S), m/s.
    pub velocity: [f64; 2],
    /// String displacement at the bow (y_S, z_S), m.
    pub displacement: [f64; 2],
    /// Relative velocity along the bow and friction force f_N.
    pub relative_velocity: f64,
    pub friction: f64,
    /// Force of the string on the bridge (y_S, z_S), N.
    pub bridge_force: [f64; 2],
}

impl IdealString {
    /// Modes up to 0.45 fs; `zeta(omega)` gives each mode's damping ratio.
    pub fn new(
        spec: IdealStringSpec,
        sample_rate: f64,
        zeta: impl Fn(f64) -> f64,
        law: FrictionLaw,
    ) -> Self {
        let (l, t, mu) = (spec.length, spec.tension, spec.linear_density);
        let c = (t / mu).sqrt();
        let norm = (2.0 / (mu * l)).sqrt(); // φ_n = norm · sin(nπx/L) has ∫ μ φ² = 1
        let xb = spec.bow_position.clamp(1e-6 * l, l * (1.0 - 1e-6));
        let n_max = (super::modal_bank::MAX_FREQ_FRACTION * sample_rate / spec.fundamental_hz())
            .floor() as usize;
        let modes: Vec<(f64, f64, f64)> = (1..=n_max.max(1))
            .map(|n| {
                let k = n as f64 * std::f64::consts::PI / l;
                let omega = c * k;
                (omega, zeta(omega), norm * (k * xb).sin())
            })
            .collect();
        let bridge_gain: Vec<f64> = (1..=n_max.max(1))
            .map(|n| t * norm * n as f64 * std::f64::consts::PI / l)
            .collect();
        let y = ModalBank::new(modes.iter().copied(), sample_rate);
        let z = ModalBank::new(modes.iter().copied(), sample_rate);
        let bridge_gain = bridge_gain[..y.len()].to_vec();
        Self {
            spec,
            y,
            z,
            bridge_gain,
            contact: BowContact::new(sample_rate),
            law: law.sanitized(),
        }
    }

    pub fn spec(&self) -> &IdealStringSpec {
        &self.spec
    }

    /// Modes per plane.
    pub fn mode_count(&self) -> usize {
        self.y.len()
    }

    /// One sample under the bow.
    pub fn step(&mut self, bow: BowInput) -> IdealStringSample {
        self.contact.step(&self.law, bow, &mut self.y, &mut self.z);
        IdealStringSample {
            velocity: [self.y.velocity(), self.z.velocity()],
            displacement: [self.y.displacement(), self.z.displacement()],
            relative_velocity: self.contact.relative_velocity,
            friction: self.contact.friction,
            bridge_force: [
                self.y.read(&self.bridge_gain),
                self.z.read(&self.bridge_gain),
            ],
        }
    }

    pub fn reset(&mut self) {
        self.y.reset();
        self.z.reset();
        self.contact.reset();
    }
}
