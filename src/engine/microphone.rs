//! Microphones: the sound pressure the body's modes radiate to a point, per sample.
//!
//! Each mode's field (from the asset's air) gives, at the microphone, a complex pressure
//! per unit modal velocity at the mode's own frequency, `H_k = h̃_k e^{−jω_k r/c}`. The
//! propagation delay `r/c` (from the fields' centre) is one delay line on the summed
//! pressure; what is left, `h̃_k`, becomes a velocity gain and an acceleration gain,
//! `p = Σ_k Re h̃_k · v_k + (Im h̃_k / ω_k) · a_k`, exact at each mode's resonance, where
//! its contribution peaks. Away from it the gains hold a compact source's law (pressure
//! proportional to volume acceleration, the `Im` part) and a constant phase lead for the
//! rest; the error this leaves is what the tests against the BEM measure.

use crate::modal::asset::AirBody;
use crate::modal::multipole::{Multipole, Scratch};

/// Farthest a microphone may be from the body (m): a large hall's distance.
pub const MAX_DISTANCE: f64 = 30.0;

/// Why a microphone cannot stand somewhere.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MicrophoneError {
    #[error("microphone position {0:?} m is not finite")]
    NotFinite([f64; 3]),
    #[error(
        "microphone at {position:?} m is {distance:.3} m from the body's centre, inside the {radius:.2} m sphere its radiation is known outside"
    )]
    TooClose {
        position: [f64; 3],
        distance: f64,
        radius: f64,
    },
    #[error("microphone at {position:?} m is {distance:.1} m away, beyond {MAX_DISTANCE} m")]
    TooFar { position: [f64; 3], distance: f64 },
}

/// The radiated fields of the modes an engine steps, and what a position makes of them.
pub struct Fields {
    centre: [f64; 3],
    radius: f64,
    sound_speed: f64,
    fields: Vec<Multipole>,
    omega: Vec<f64>,
    scratch: Scratch,
    /// Gains of the last [`gains`](Self::gains).
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl Fields {
    /// The fields of `air`'s modes `kept`, in that order. Allocates.
    pub fn new(air: &AirBody, kept: &[usize]) -> Self {
        Self {
            centre: air.centre,
            radius: air.radius,
            sound_speed: air.sound_speed,
            fields: kept.iter().map(|&k| air.fields[k].clone()).collect(),
            omega: kept.iter().map(|&k| air.body.omega[k]).collect(),
            scratch: Scratch::default(),
            velocity: vec![0.0; kept.len()],
            acceleration: vec![0.0; kept.len()],
        }
    }

    /// Distance from the fields' centre, or why `position` is no place for a microphone.
    pub fn check(&self, position: [f64; 3]) -> Result<f64, MicrophoneError> {
        if !position.iter().all(|c| c.is_finite()) {
            return Err(MicrophoneError::NotFinite(position));
        }
        let distance = self
            .relative(position)
            .iter()
            .map(|c| c * c)
            .sum::<f64>()
            .sqrt();
        if distance < self.radius {
            return Err(MicrophoneError::TooClose {
                position,
                distance,
                radius: self.radius,
            });
        }
        if distance > MAX_DISTANCE {
            return Err(MicrophoneError::TooFar { position, distance });
        }
        Ok(distance)
    }

    fn relative(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| p[i] - self.centre[i])
    }

    /// The gains at `position` into [`velocity`](Self::velocity) and
    /// [`acceleration`](Self::acceleration), and the propagation delay (s). Allocates
    /// nothing.
    pub fn gains(&mut self, position: [f64; 3]) -> Result<f64, MicrophoneError> {
        let distance = self.check(position)?;
        let x = self.relative(position);
        for k in 0..self.fields.len() {
            let h = self.fields[k].delayed(self.radius, x, &mut self.scratch);
            self.velocity[k] = h.re;
            self.acceleration[k] = h.im / self.omega[k];
        }
        Ok(distance / self.sound_speed)
    }
}

/// A delay line read between samples by cubic Lagrange interpolation (flat within 0.1 dB
/// to a quarter of the sample rate).
pub struct DelayLine {
    buffer: Vec<f64>,
    write: usize,
    /// Delay in samples, at least 1.
    delay: f64,
}

impl DelayLine {
    /// Room for `MAX_DISTANCE` at `sample_rate` with sound speed `c`. Allocates.
    pub fn new(sample_rate: f64, c: f64) -> Self {
        let len = (MAX_DISTANCE / c * sample_rate).ceil() as usize + 8;
        Self {
            buffer: vec![0.0; len],
            write: 0,
            delay: 1.0,
        }
    }

    /// Sets the delay (s), clamped to what the line holds.
    pub fn set_delay(&mut self, seconds: f64, sample_rate: f64) {
        let most = (self.buffer.len() - 4) as f64;
        self.delay = (seconds * sample_rate).clamp(1.0, most);
    }

    /// Pushes `x` and returns the sample `delay` ago.
    pub fn process(&mut self, x: f64) -> f64 {
        let n = self.buffer.len();
        self.buffer[self.write] = x;
        let whole = self.delay.floor();
        let d = self.delay - whole + 1.0;
        // Taps at delays whole − 1 .. whole + 2, i.e. fractional position d in 0..3 from the
        // newest of them.
        let at = |back: usize| self.buffer[(self.write + n - back) % n];
        let base = whole as usize - 1;
        let (y0, y1, y2, y3) = (at(base), at(base + 1), at(base + 2), at(base + 3));
        let c0 = -(d - 1.0) * (d - 2.0) * (d - 3.0) / 6.0;
        let c1 = d * (d - 2.0) * (d - 3.0) / 2.0;
        let c2 = -d * (d - 1.0) * (d - 3.0) / 2.0;
        let c3 = d * (d - 1.0) * (d - 2.0) / 6.0;
        self.write = (self.write + 1) % n;
        c0 * y0 + c1 * y1 + c2 * y2 + c3 * y3
    }

    pub fn reset(&mut self) {
        self.buffer.iter_mut().for_each(|x| *x = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_delay_line_delays_a_sine_by_a_fraction_of_a_sample() {
        let fs = 48_000.0;
        let mut line = DelayLine::new(fs, 343.0);
        let delay = 37.3;
        line.set_delay(delay / fs, fs);
        let w = std::f64::consts::TAU * 1000.0 / fs;
        let mut worst: f64 = 0.0;
        for n in 0..2000 {
            let y = line.process((w * n as f64).sin());
            if n > 100 {
                worst = worst.max((y - (w * (n as f64 - delay)).sin()).abs());
            }
        }
        // Cubic Lagrange at ωT = 0.13: error ~ (ωT)⁴/24 ≈ 1e-5 of the amplitude.
        assert!(worst < 1e-4, "{worst}");
    }
}
