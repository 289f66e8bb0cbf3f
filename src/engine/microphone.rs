//! Microphones: the sound pressure the body's compact sources radiate to points in the room,
//! per sample.
//!
//! The body's step gives two volume accelerations (the skin's front face and the walls'
//! outer faces, `modal::compact`); the tube's resonances turn what their inner faces push
//! into the soundbox into the open back's; each of the three is a monopole,
//! `p = ρ/(4π r) · Q̇(t − r/c)`, read from its delay line at each microphone's distance.
//! Nothing here allocates after construction, so a microphone moves on the audio thread.

use crate::modal::asset::AirBody;
use crate::modal::compact::{Resonance, Resonances};

/// Microphones the engine can hear at once (the plugin's stereo pair uses two; an offline
/// render up to all).
pub const MICROPHONES: usize = 8;

/// Farthest a microphone may be from the body (m): a large hall's distance.
pub const MAX_DISTANCE: f64 = 30.0;

/// A tube resonance above this share of the sample rate is left to the constant (the
/// bilinear map squeezes everything above the band's top into it).
const HIGHEST_RESONANCE: f64 = 0.45;

/// Values below this are flushed to zero (f64 subnormals cost a hundred cycles each).
const FLUSH: f64 = 1e-200;

/// Why a microphone cannot stand somewhere.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MicrophoneError {
    #[error("microphone position {0:?} m is not finite")]
    NotFinite([f64; 3]),
    #[error(
        "microphone at {position:?} m is {distance:.3} m from the body's centre, inside the {radius:.2} m sphere around the soundbox where its compact sources do not hold"
    )]
    TooClose {
        position: [f64; 3],
        distance: f64,
        radius: f64,
    },
    #[error("microphone at {position:?} m is {distance:.1} m away, beyond {MAX_DISTANCE} m")]
    TooFar { position: [f64; 3], distance: f64 },
}

/// One resonance as a second-order section, transposed direct form II in f64.
#[derive(Clone, Debug)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
    s: [f64; 2],
}

impl Section {
    /// `r/(s − p) + r̄/(s − p̄)` by the bilinear map prewarped to `|p|`, where the
    /// resonance's peak and phase are exact.
    fn new(r: &Resonance, sample_rate: f64) -> Self {
        let (pr, pi) = (r.pole[0], r.pole[1]);
        let (rr, ri) = (r.residue[0], r.residue[1]);
        // (β1 s + β0) / (s² + α1 s + α0).
        let (beta1, beta0) = (2.0 * rr, -2.0 * (rr * pr + ri * pi));
        let (alpha1, alpha0) = (-2.0 * pr, pr * pr + pi * pi);
        let w0 = alpha0.sqrt();
        let k = w0 / (0.5 * w0 / sample_rate).tan();
        let d0 = k * k + alpha1 * k + alpha0;
        Self {
            b: [
                (beta1 * k + beta0) / d0,
                2.0 * beta0 / d0,
                (beta0 - beta1 * k) / d0,
            ],
            a: [
                (2.0 * alpha0 - 2.0 * k * k) / d0,
                (k * k - alpha1 * k + alpha0) / d0,
            ],
            s: [0.0; 2],
        }
    }

    fn process(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.s[0];
        self.s[0] = self.b[1] * x - self.a[0] * y + self.s[1];
        self.s[1] = self.b[2] * x - self.a[1] * y;
        for s in &mut self.s {
            if s.abs() < FLUSH {
                *s = 0.0;
            }
        }
        y
    }
}

/// The soundbox's air as the engine runs it: what leaves the open back per unit volume
/// pushed in at the skin, as a bank of resonances and a constant.
#[derive(Clone, Debug)]
pub struct Tube {
    sections: Vec<Section>,
    constant: f64,
}

impl Tube {
    /// The resonances `tube` at `sample_rate`; those too near the band's top fold into the
    /// constant (their value at rest). Allocates.
    pub fn new(tube: &Resonances, sample_rate: f64) -> Self {
        let top = std::f64::consts::TAU * HIGHEST_RESONANCE * sample_rate;
        let (kept, folded): (Vec<&Resonance>, Vec<&Resonance>) = tube
            .resonances
            .iter()
            .partition(|r| r.pole[0].hypot(r.pole[1]) < top);
        Self {
            sections: kept.iter().map(|r| Section::new(r, sample_rate)).collect(),
            constant: tube.constant + folded.iter().map(|r| r.at(0.0).re).sum::<f64>(),
        }
    }

    pub fn process(&mut self, x: f64) -> f64 {
        self.sections
            .iter_mut()
            .map(|s| s.process(x))
            .fold(self.constant * x, |a, b| a + b)
    }

    pub fn reset(&mut self) {
        self.sections.iter_mut().for_each(|s| s.s = [0.0; 2]);
    }
}

/// A delay line with one writer and any number of readers, read between samples by cubic
/// Lagrange interpolation (flat within 0.1 dB to a quarter of the sample rate).
#[derive(Clone, Debug)]
pub struct DelayLine {
    buffer: Vec<f64>,
    /// Where the newest sample is.
    newest: usize,
}

impl DelayLine {
    /// Room for `MAX_DISTANCE` at `sample_rate` with sound speed `c`. Allocates.
    pub fn new(sample_rate: f64, c: f64) -> Self {
        let len = (MAX_DISTANCE / c * sample_rate).ceil() as usize + 8;
        Self {
            buffer: vec![0.0; len],
            newest: 0,
        }
    }

    /// Longest delay it holds (samples).
    pub fn longest(&self) -> f64 {
        (self.buffer.len() - 4) as f64
    }

    pub fn push(&mut self, x: f64) {
        self.newest = (self.newest + 1) % self.buffer.len();
        self.buffer[self.newest] = x;
    }

    /// The signal `delay` samples (at least 1, at most [`longest`](Self::longest)) before
    /// the newest.
    pub fn read(&self, delay: f64) -> f64 {
        let n = self.buffer.len();
        let delay = delay.clamp(1.0, self.longest());
        let whole = delay.floor();
        let d = delay - whole + 1.0;
        // Taps at delays whole − 1 .. whole + 2: fractional position d in 0..3 from the
        // newest of them.
        let at = |back: usize| self.buffer[(self.newest + n - back) % n];
        let base = whole as usize - 1;
        let (y0, y1, y2, y3) = (at(base), at(base + 1), at(base + 2), at(base + 3));
        let c0 = -(d - 1.0) * (d - 2.0) * (d - 3.0) / 6.0;
        let c1 = d * (d - 2.0) * (d - 3.0) / 2.0;
        let c2 = -d * (d - 1.0) * (d - 3.0) / 2.0;
        let c3 = d * (d - 1.0) * (d - 2.0) / 6.0;
        c0 * y0 + c1 * y1 + c2 * y2 + c3 * y3
    }

    pub fn reset(&mut self) {
        self.buffer.iter_mut().for_each(|x| *x = 0.0);
    }
}

/// Where a microphone hears each source from: a delay (samples) and a gain `ρ/(4π r)`.
#[derive(Clone, Copy, Debug, Default)]
struct Tap {
    delay: f64,
    gain: f64,
}

/// The sources: the skin's front face, the walls' outer faces, the open back.
const SOURCES: usize = 3;

/// The microphones of one body in air.
#[derive(Clone, Debug)]
pub struct Microphones {
    centre: [f64; 3],
    radius: f64,
    density: f64,
    sound_speed: f64,
    sample_rate: f64,
    positions: [[f64; 3]; SOURCES],
    tube: Tube,
    lines: [DelayLine; SOURCES],
    taps: [[Tap; SOURCES]; MICROPHONES],
    /// Microphones `0..placed` are heard (one past the highest placed).
    placed: usize,
}

impl Microphones {
    /// The microphones of `air`'s compact sources at `sample_rate`, none placed yet.
    /// Allocates.
    pub fn new(air: &AirBody, sample_rate: f64) -> Self {
        let s = &air.sources;
        Self {
            centre: air.centre,
            radius: air.radius,
            density: air.density,
            sound_speed: air.sound_speed,
            sample_rate,
            positions: [s.skin_centre, s.walls_centre, s.back_centre],
            tube: Tube::new(&s.tube, sample_rate),
            lines: std::array::from_fn(|_| DelayLine::new(sample_rate, air.sound_speed)),
            taps: [[Tap::default(); SOURCES]; MICROPHONES],
            placed: 0,
        }
    }

    /// Distance from the body's centre, or why `position` is no place for a microphone.
    pub fn check(&self, position: [f64; 3]) -> Result<f64, MicrophoneError> {
        if !position.iter().all(|c| c.is_finite()) {
            return Err(MicrophoneError::NotFinite(position));
        }
        let distance = distance(position, self.centre);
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

    /// Places microphone `index` (`0..MICROPHONES`) at `position` (m, the instrument's
    /// axes). Allocates nothing; a jump in position is a jump in the sound.
    pub fn place(&mut self, index: usize, position: [f64; 3]) -> Result<(), MicrophoneError> {
        self.check(position)?;
        let index = index.min(MICROPHONES - 1);
        self.placed = self.placed.max(index + 1);
        for (tap, &source) in self.taps[index].iter_mut().zip(&self.positions) {
            let r = distance(position, source);
            *tap = Tap {
                delay: r / self.sound_speed * self.sample_rate,
                gain: self.density / (4.0 * std::f64::consts::PI * r),
            };
        }
        Ok(())
    }

    /// One sample: the volume accelerations (m³/s²) of the skin's and the walls' outward
    /// faces in, each microphone's pressure (Pa) out; zero at a microphone not placed.
    pub fn process(&mut self, skin: f64, walls: f64) -> [f64; MICROPHONES] {
        let back = -self.tube.process(skin + walls);
        for (line, q) in self.lines.iter_mut().zip([skin, walls, back]) {
            line.push(q);
        }
        let mut out = [0.0; MICROPHONES];
        for (p, taps) in out.iter_mut().zip(&self.taps).take(self.placed) {
            *p = taps
                .iter()
                .zip(&self.lines)
                .map(|(tap, line)| tap.gain * line.read(tap.delay))
                .sum();
        }
        out
    }

    pub fn reset(&mut self) {
        self.tube.reset();
        self.lines.iter_mut().for_each(DelayLine::reset);
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::compact::CompactSources;
    use faer::c64;

    #[test]
    fn the_delay_line_delays_a_sine_by_a_fraction_of_a_sample() {
        let fs = 48_000.0;
        let mut line = DelayLine::new(fs, 343.0);
        let delay = 37.3;
        let w = std::f64::consts::TAU * 1000.0 / fs;
        let mut worst: f64 = 0.0;
        for n in 0..2000 {
            line.push((w * n as f64).sin());
            let y = line.read(delay);
            if n > 100 {
                worst = worst.max((y - (w * (n as f64 - delay)).sin()).abs());
            }
        }
        // Cubic Lagrange at ωT = 0.13: error ~ (ωT)⁴/24 ≈ 1e-5 of the amplitude.
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn the_tube_filters_follow_its_resonances() {
        let sources = CompactSources::new(vec![], vec![], [0.0; 3], 0.13, 5.03e-3, 343.2);
        let resonances = sources.tube;
        let fs = 48_000.0;
        let mut filter = Tube::new(&resonances, fs);
        let len = 1 << 15;
        let response: Vec<f64> = (0..len)
            .map(|n| filter.process(if n == 0 { 1.0 } else { 0.0 }))
            .collect();
        let (mut design, mut below_1k, mut below_5k): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for i in 0..60 {
            let f = 100.0 * 50f64.powf(i as f64 / 59.0);
            let w = std::f64::consts::TAU * f / fs;
            let got: c64 = response
                .iter()
                .enumerate()
                .map(|(n, &x)| c64::new((w * n as f64).cos(), -(w * n as f64).sin()) * x)
                .sum();
            // What the bilinear map makes of each resonance: its analogue response at the
            // frequency K tan(ωT/2), K prewarped to the resonance; those near the band's top
            // are their value at rest.
            let warped = resonances
                .resonances
                .iter()
                .map(|r| {
                    let w0 = r.pole[0].hypot(r.pole[1]);
                    if w0 >= std::f64::consts::TAU * HIGHEST_RESONANCE * fs {
                        return r.at(0.0);
                    }
                    let k = w0 / (0.5 * w0 / fs).tan();
                    r.at(k * (0.5 * w).tan())
                })
                .fold(c64::new(resonances.constant, 0.0), |a, b| a + b);
            design = design.max((got - warped).norm() / warped.norm());
            let want = resonances.at(std::f64::consts::TAU * f);
            let off = (got - want).norm() / want.norm();
            if f <= 1000.0 {
                below_1k = below_1k.max(off);
            }
            below_5k = below_5k.max(off);
        }
        // The filters are the bilinear map of the resonances, to the rounding of the sections
        // nearest the band's top, whose coefficients cancel to a part in 10⁷ (measured 5e-6).
        assert!(design < 2e-5, "{design}");
        // Against the continuous transfer, the map's warp, (ωT)²/12 in frequency: 0.14% at
        // 1 kHz, and 3.6% at 5 kHz, where it moves the dips between the resonances, at which
        // |T| is a third of its value at rest (measured 0.3% and 6.7%).
        assert!(below_1k < 5e-3, "{below_1k}");
        assert!(below_5k < 0.08, "{below_5k}");
    }
}
