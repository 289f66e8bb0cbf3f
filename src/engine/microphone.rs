//! Microphones: the sound pressure the body's compact sources radiate to points in the room,
//! per sample.
//!
//! The body's step gives two volume accelerations (the skin's front face and the walls'
//! outer faces, `modal::compact`) and the rates of their first moments; the tube's
//! resonances turn what their inner faces push into the soundbox into the open back's. The
//! skin and the back each add their shadow's axial moment, a one-pole low-pass of their
//! volume acceleration. Each source is a monopole and a dipole,
//! `ρ/(4π r) [Q̇ + r̂·(M̈/c + Ṁ/r)](t − r/c)`, read from delay lines at each microphone's
//! distance (a source's, its direction folded in, one for each microphone). Nothing here
//! allocates after construction, so a microphone moves on the audio thread.

use super::simd::{Isa, PAD, Simd, WithSimd};
use super::trapezoid::bilinear_constant;
use crate::modal::asset::AirBody;
use crate::modal::compact::{FaceShadow, Resonance, Resonances};

/// Microphones the engine can hear at once (the plugin's mid-side pair uses three: its
/// centre and two sides; an offline render up to all).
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

/// One resonance's second-order section: `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`,
/// `r/(s − p) + r̄/(s − p̄)` by the bilinear map prewarped to `|p|`, where the resonance's
/// peak and phase are exact.
fn section(r: &Resonance, sample_rate: f64) -> [f64; 5] {
    let (pr, pi) = (r.pole[0], r.pole[1]);
    let (rr, ri) = (r.residue[0], r.residue[1]);
    // (β1 s + β0) / (s² + α1 s + α0).
    let (beta1, beta0) = (2.0 * rr, -2.0 * (rr * pr + ri * pi));
    let (alpha1, alpha0) = (-2.0 * pr, pr * pr + pi * pi);
    let w0 = alpha0.sqrt();
    let k = bilinear_constant(w0, sample_rate);
    let d0 = k * k + alpha1 * k + alpha0;
    [
        (beta1 * k + beta0) / d0,
        2.0 * beta0 / d0,
        (beta0 - beta1 * k) / d0,
        (2.0 * alpha0 - 2.0 * k * k) / d0,
        (k * k - alpha1 * k + alpha0) / d0,
    ]
}

/// Samples between flushes of the tube's states: its slowest resonance loses 60 dB in a
/// few hundred samples, so a state only reaches the subnormals after the sound has stopped.
const FLUSH_EVERY: u32 = 1024;

/// The soundbox's air as the engine runs it: what leaves the open back per unit volume
/// pushed in at the skin, as a bank of resonances (second-order sections in parallel,
/// transposed direct form II, stored by coefficient so the bank is one vector pass) and
/// a constant.
#[derive(Clone, Debug)]
pub struct Tube {
    b0: Vec<f64>,
    b1: Vec<f64>,
    b2: Vec<f64>,
    a1: Vec<f64>,
    a2: Vec<f64>,
    s0: Vec<f64>,
    s1: Vec<f64>,
    constant: f64,
    until_flush: u32,
    isa: Isa,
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
        let mut sections: Vec<[f64; 5]> = kept.iter().map(|r| section(r, sample_rate)).collect();
        // Whole vectors for every instruction set: the padding sections are inert (all-zero
        // coefficients, their output zero).
        sections.resize(sections.len().next_multiple_of(PAD), [0.0; 5]);
        let column = |i: usize| sections.iter().map(|c| c[i]).collect::<Vec<f64>>();
        Self {
            b0: column(0),
            b1: column(1),
            b2: column(2),
            a1: column(3),
            a2: column(4),
            s0: vec![0.0; sections.len()],
            s1: vec![0.0; sections.len()],
            constant: tube.constant + folded.iter().map(|r| r.at(0.0).re).sum::<f64>(),
            until_flush: FLUSH_EVERY,
            isa: Isa::detect(),
        }
    }

    /// Runs the bank on `isa` from now on (the scalar loop is the reference).
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    pub fn process(&mut self, x: f64) -> f64 {
        let pass = TubePass {
            x,
            b: [&self.b0, &self.b1, &self.b2],
            a: [&self.a1, &self.a2],
            s0: &mut self.s0,
            s1: &mut self.s1,
        };
        let sum = self.constant * x + self.isa.dispatch(pass, TubePass::scalar);
        self.until_flush -= 1;
        if self.until_flush == 0 {
            self.until_flush = FLUSH_EVERY;
            for s in self.s0.iter_mut().chain(self.s1.iter_mut()) {
                if s.abs() < FLUSH {
                    *s = 0.0;
                }
            }
        }
        sum
    }

    pub fn reset(&mut self) {
        self.s0.iter_mut().for_each(|s| *s = 0.0);
        self.s1.iter_mut().for_each(|s| *s = 0.0);
    }
}

/// One step of the tube's bank, every section side by side: the sections' outputs summed.
struct TubePass<'a> {
    x: f64,
    /// The numerators' coefficients `b0, b1, b2` and the denominators' `a1, a2`, by section.
    b: [&'a [f64]; 3],
    a: [&'a [f64]; 2],
    s0: &'a mut [f64],
    s1: &'a mut [f64],
}

impl WithSimd for TubePass<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let x = simd.splat_f64s(self.x);
        let [b0, b1, b2] = self.b.map(|c| S::as_simd_f64s(c).0);
        let [a1, a2] = self.a.map(|c| S::as_simd_f64s(c).0);
        let (s0, _) = S::as_mut_simd_f64s(self.s0);
        let (s1, _) = S::as_mut_simd_f64s(self.s1);
        // Every column cut to the states' length, so no access in the loop is checked.
        let n = s0.len();
        let (b0, b1, b2, a1, a2, s1) = (
            &b0[..n],
            &b1[..n],
            &b2[..n],
            &a1[..n],
            &a2[..n],
            &mut s1[..n],
        );
        let mut sum = simd.splat_f64s(0.0);
        for i in 0..n {
            let y = simd.mul_add_e_f64s(b0[i], x, s0[i]);
            let fed = simd.mul_add_e_f64s(b1[i], x, s1[i]);
            s0[i] = simd.sub_f64s(fed, simd.mul_f64s(a1[i], y));
            s1[i] = simd.sub_f64s(simd.mul_f64s(b2[i], x), simd.mul_f64s(a2[i], y));
            sum = simd.add_f64s(sum, y);
        }
        simd.reduce_sum_f64s(sum)
    }
}

impl TubePass<'_> {
    fn scalar(self) -> f64 {
        let ([b0, b1, b2], [a1, a2]) = (self.b, self.a);
        let mut sum = 0.0;
        for i in 0..self.s0.len() {
            let y = b0[i] * self.x + self.s0[i];
            self.s0[i] = b1[i] * self.x - a1[i] * y + self.s1[i];
            self.s1[i] = b2[i] * self.x - a2[i] * y;
            sum += y;
        }
        sum
    }
}

/// Where a reader takes a delayed signal from: the four taps of cubic Lagrange
/// interpolation (flat within 0.1 dB to a quarter of the sample rate), found once when the
/// delay is set so a read is four multiply-adds.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tap {
    /// How far back the newest of the four taps is (samples).
    back: usize,
    /// The four taps' weights, newest first, times the reader's gain.
    weights: [f64; 4],
}

impl Tap {
    /// A read `delay` samples (at least 1) back, scaled by `gain`.
    pub fn new(delay: f64, gain: f64) -> Self {
        let delay = delay.max(1.0);
        let whole = delay.floor();
        // Taps at delays whole − 1 .. whole + 2: fractional position d in 1..2 from the
        // newest of them.
        let d = delay - whole + 1.0;
        let c0 = -(d - 1.0) * (d - 2.0) * (d - 3.0) / 6.0;
        let c1 = d * (d - 2.0) * (d - 3.0) / 2.0;
        let c2 = -d * (d - 1.0) * (d - 3.0) / 2.0;
        let c3 = d * (d - 1.0) * (d - 2.0) / 6.0;
        Self {
            back: whole as usize - 1,
            weights: [c0, c1, c2, c3].map(|c| c * gain),
        }
    }
}

/// A delay line with one writer and any number of readers; its length a power of two, so
/// wrapping is a mask. The first three samples are written again past its end, so a
/// reader's four taps are always four consecutive values: one index and one bounds check
/// a read.
#[derive(Clone, Debug)]
pub struct DelayLine {
    buffer: Vec<f64>,
    mask: usize,
    /// Where the newest sample is (below the length).
    newest: usize,
}

impl DelayLine {
    /// Room for `MAX_DISTANCE` at `sample_rate` with sound speed `c`. Allocates.
    pub fn new(sample_rate: f64, c: f64) -> Self {
        let len = ((MAX_DISTANCE / c * sample_rate).ceil() as usize + 8).next_power_of_two();
        Self {
            buffer: vec![0.0; len + 3],
            mask: len - 1,
            newest: 0,
        }
    }

    /// Longest delay it holds (samples).
    pub fn longest(&self) -> f64 {
        (self.mask + 1 - 4) as f64
    }

    pub fn push(&mut self, x: f64) {
        self.newest = (self.newest + 1) & self.mask;
        let len = self.mask + 1;
        self.buffer[self.newest] = x;
        if self.newest < 3 {
            self.buffer[self.newest + len] = x;
        }
    }

    /// The signal at `tap` (made for a delay within [`longest`](Self::longest)).
    pub fn read(&self, tap: &Tap) -> f64 {
        // The oldest of the four taps, and the three newer after it (past the end, the
        // copies of the first three).
        let oldest = self.newest.wrapping_sub(tap.back + 3) & self.mask;
        let x = &self.buffer[oldest..oldest + 4];
        let w = &tap.weights;
        w[0] * x[3] + w[1] * x[2] + w[2] * x[1] + w[3] * x[0]
    }

    pub fn reset(&mut self) {
        self.buffer.iter_mut().for_each(|x| *x = 0.0);
    }
}

/// The sources: the skin's front face, the walls' outer faces, the open back, each heard
/// as a monopole and a dipole.
const SOURCES: usize = 3;

/// A face's shadow as the engine runs it: the axial moment's rate `ℓ Q̇ / (1 + sτ)` from
/// the face's volume acceleration `Q̇`, a one-pole low-pass by the bilinear map prewarped
/// to its corner.
#[derive(Clone, Copy, Debug)]
struct ShadowFilter {
    /// The input's gain, `ℓ` folded in, and the pole.
    b: f64,
    a: f64,
    last_in: f64,
    last_out: f64,
}

impl ShadowFilter {
    fn new(shadow: FaceShadow, sample_rate: f64) -> Self {
        if shadow.tau <= 0.0 || shadow.length == 0.0 {
            return Self {
                b: 0.0,
                a: 0.0,
                last_in: 0.0,
                last_out: 0.0,
            };
        }
        let corner = 1.0 / shadow.tau;
        let half = 0.5 * corner / sample_rate;
        // A corner near or past the band's top is mapped without the prewarp, where tan
        // would run away; the filter stays stable either way.
        let k = if half < 1.4 {
            bilinear_constant(corner, sample_rate)
        } else {
            2.0 * sample_rate
        };
        let kt = k * shadow.tau;
        Self {
            b: shadow.length / (1.0 + kt),
            a: (1.0 - kt) / (1.0 + kt),
            last_in: 0.0,
            last_out: 0.0,
        }
    }

    /// The moment's rate for the volume acceleration `x`.
    fn process(&mut self, x: f64) -> f64 {
        let mut y = self.b * (x + self.last_in) - self.a * self.last_out;
        if y.abs() < FLUSH {
            y = 0.0;
        }
        self.last_in = x;
        self.last_out = y;
        y
    }

    fn reset(&mut self) {
        self.last_in = 0.0;
        self.last_out = 0.0;
    }
}

/// Samples a source's signals are read behind the newest: the monopole and the dipole's
/// near-field term halfway between the last four (cubic, `(9(x₁ + x₂) − x₀ − x₃)/16`), the
/// dipole's far-field term `M̈` the centred difference of the two middle ones, so every term
/// is heard at the same instant without a filter's phase.
const FACE_LAG: f64 = 1.5;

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
    /// The skin's shadow and the open back's.
    shadows: [ShadowFilter; 2],
    /// Each microphone's hearing of each source before its delay,
    /// `Q̇ + r̂·(M̈/c + Ṁ/r)` with the microphone's own direction `r̂` and distance `r`,
    /// [`FACE_LAG`] samples behind the body.
    faces: Vec<[DelayLine; SOURCES]>,
    /// Each microphone's weights on each source's `M̈` and `Ṁ`: `r̂/c` and `r̂/r`.
    dipoles: [[[f64; 6]; SOURCES]; MICROPHONES],
    taps: [[Tap; SOURCES]; MICROPHONES],
    /// Each source's last four `[Q̇, Ṁ]` (`Ṁ` = the moment of the normal velocity's rate,
    /// what the body's rows give, and the shadows'), newest first.
    history: [[[f64; 4]; 4]; SOURCES],
    /// The sample rate, for the centred difference.
    rate: f64,
    /// Microphones `0..placed` are heard (one past the highest placed).
    placed: usize,
    /// Path taken off every microphone's distance (m): the propagation delay compensated.
    advance: f64,
}

impl Microphones {
    /// The microphones of `air`'s compact sources at `sample_rate`, none placed yet.
    /// Allocates.
    pub fn new(air: &AirBody, sample_rate: f64) -> Self {
        let s = &air.sources;
        let line = || DelayLine::new(sample_rate, air.sound_speed);
        let shadows = s.shadows();
        Self {
            centre: air.centre,
            radius: air.radius,
            density: air.density,
            sound_speed: air.sound_speed,
            sample_rate,
            positions: [s.skin_centre, s.walls_centre, s.back_centre],
            tube: Tube::new(&s.tube, sample_rate),
            shadows: [shadows.skin, shadows.back].map(|f| ShadowFilter::new(f, sample_rate)),
            faces: (0..MICROPHONES).map(|_| [line(), line(), line()]).collect(),
            dipoles: [[[0.0; 6]; SOURCES]; MICROPHONES],
            taps: [[Tap::default(); SOURCES]; MICROPHONES],
            history: [[[0.0; 4]; 4]; SOURCES],
            rate: sample_rate,
            placed: 0,
            advance: 0.0,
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

    /// Takes `metres` off the path to every microphone placed from now on, so the sound
    /// arrives that much earlier: a host's compensation of the propagation delay. Each
    /// source's delay stays at least one sample, and the differences between sources and
    /// between microphones stay as they are while the advance is below every path.
    pub fn set_advance(&mut self, metres: f64) {
        self.advance = if metres.is_finite() {
            metres.clamp(0.0, MAX_DISTANCE)
        } else {
            0.0
        };
    }

    /// Places microphone `index` (`0..MICROPHONES`) at `position` (m, the instrument's
    /// axes). Allocates nothing; a jump in position is a jump in the sound.
    pub fn place(&mut self, index: usize, position: [f64; 3]) -> Result<(), MicrophoneError> {
        self.check(position)?;
        let index = index.min(MICROPHONES - 1);
        self.placed = self.placed.max(index + 1);
        let longest = self.faces[0][0].longest();
        for (s, (tap, &source)) in self.taps[index].iter_mut().zip(&self.positions).enumerate() {
            let r = distance(position, source);
            // ρ/(4π r) · Q̇(t − r/c); the clamp only guards a source off the body's centre. A
            // source's signal is already FACE_LAG samples old.
            let delay =
                ((r - self.advance) / self.sound_speed * self.sample_rate - FACE_LAG).min(longest);
            *tap = Tap::new(delay, self.density / (4.0 * std::f64::consts::PI * r));
            let w = &mut self.dipoles[index][s];
            for i in 0..3 {
                let along = (position[i] - source[i]) / r;
                w[i] = along / self.sound_speed;
                w[3 + i] = along / r;
            }
        }
        Ok(())
    }

    /// Runs the tube's bank on `isa` from now on.
    pub fn set_isa(&mut self, isa: Isa) {
        self.tube.set_isa(isa);
    }

    /// One sample: the body's source rows in (`sources`: the skin's and the walls' volume
    /// accelerations `Q̇`, m³/s², then the rates `Ṁ` of their moments, m⁴/s², the skin's
    /// x and y and the walls' x, y and z, as `InterfaceBody::sources` gives them), each
    /// microphone's pressure (Pa) out; zero at a microphone not placed.
    pub fn process(&mut self, sources: &[f64; 7]) -> [f64; MICROPHONES] {
        // Each source's [Q̇, Ṁx, Ṁy, Ṁz]: the flat skin's moment along z is its shadow's,
        // the back's its shadow's along its outward normal, −z.
        let back = -self.tube.process(sources[0] + sources[1]);
        let newest = [
            [
                sources[0],
                sources[2],
                sources[3],
                self.shadows[0].process(sources[0]),
            ],
            [sources[1], sources[4], sources[5], sources[6]],
            [back, 0.0, 0.0, -self.shadows[1].process(back)],
        ];
        for (f, newest) in newest.into_iter().enumerate() {
            for (h, x) in self.history[f].iter_mut().zip(newest) {
                *h = [x, h[0], h[1], h[2]];
            }
        }
        // Each source's Q̇ and Ṁ halfway between the middle two samples, and M̈ there.
        let mid = |h: &[f64; 4]| (9.0 * (h[1] + h[2]) - h[0] - h[3]) / 16.0;
        let rate = self.rate;
        let face: [[f64; 7]; SOURCES] = std::array::from_fn(|f| {
            let h = &self.history[f];
            [
                mid(&h[0]),
                (h[1][1] - h[1][2]) * rate,
                (h[2][1] - h[2][2]) * rate,
                (h[3][1] - h[3][2]) * rate,
                mid(&h[1]),
                mid(&h[2]),
                mid(&h[3]),
            ]
        });
        let mut out = [0.0; MICROPHONES];
        for (m, pressure) in out.iter_mut().enumerate().take(self.placed) {
            let mut p = 0.0;
            for (f, v) in face.iter().enumerate() {
                let w = &self.dipoles[m][f];
                let heard = v[0]
                    + w[0] * v[1]
                    + w[1] * v[2]
                    + w[2] * v[3]
                    + w[3] * v[4]
                    + w[4] * v[5]
                    + w[5] * v[6];
                let line = &mut self.faces[m][f];
                line.push(heard);
                p += line.read(&self.taps[m][f]);
            }
            *pressure = p;
        }
        out
    }

    pub fn reset(&mut self) {
        self.tube.reset();
        self.shadows.iter_mut().for_each(ShadowFilter::reset);
        self.faces.iter_mut().flatten().for_each(DelayLine::reset);
        self.history = [[[0.0; 4]; 4]; SOURCES];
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

    /// Across the buffer's wrap, where a read's four taps run into the copies past its end,
    /// every whole and fractional delay reads what was written (a ramp: cubic Lagrange is
    /// exact on it).
    #[test]
    fn the_delay_line_reads_across_its_wrap() {
        let mut line = DelayLine::new(48_000.0, 343.0);
        let len = line.mask + 1;
        let delays = [1.0, 1.5, 2.0, 2.25, 3.0, 100.7, line.longest()];
        for n in 0..3 * len {
            line.push(n as f64);
            if n + 1 >= len {
                for &d in &delays {
                    let y = line.read(&Tap::new(d, 1.0));
                    let want = n as f64 - d;
                    assert!(
                        (y - want).abs() <= 1e-12 * n as f64,
                        "sample {n}, delay {d}: {y}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_delay_line_delays_a_sine_by_a_fraction_of_a_sample() {
        let fs = 48_000.0;
        let mut line = DelayLine::new(fs, 343.0);
        let delay = 37.3;
        let w = std::f64::consts::TAU * 1000.0 / fs;
        let mut worst: f64 = 0.0;
        for n in 0..2000 {
            line.push((w * n as f64).sin());
            let y = line.read(&Tap::new(delay, 1.0));
            if n > 100 {
                worst = worst.max((y - (w * (n as f64 - delay)).sin()).abs());
            }
        }
        // Cubic Lagrange at ωT = 0.13: error ~ (ωT)⁴/24 ≈ 1e-5 of the amplitude.
        assert!(worst < 1e-4, "{worst}");
    }

    /// The transform of an impulse response at `w` (radians a sample).
    fn spectrum(response: &[f64], w: f64) -> c64 {
        response
            .iter()
            .enumerate()
            .map(|(n, &x)| c64::new((w * n as f64).cos(), -(w * n as f64).sin()) * x)
            .sum()
    }

    #[test]
    fn the_shadow_filter_is_the_face_s_low_pass() {
        let fs = 48_000.0;
        let shadow = FaceShadow {
            length: 0.025,
            tau: 1.0 / (std::f64::consts::TAU * 2200.0),
        };
        let mut filter = ShadowFilter::new(shadow, fs);
        let response: Vec<f64> = (0..4096)
            .map(|n| filter.process(if n == 0 { 1.0 } else { 0.0 }))
            .collect();
        let mut worst: f64 = 0.0;
        for f in [100.0, 1000.0, 2200.0, 5000.0, 10_000.0] {
            let w = std::f64::consts::TAU * f / fs;
            let got = spectrum(&response, w);
            let want = shadow.moment(std::f64::consts::TAU * f);
            let off = (got - want).norm() / want.norm();
            // Exact at the corner (prewarped); elsewhere the bilinear map moves the
            // frequency by (ω² − ω_c²)T²/12 relative (to leading order), and the low-pass's
            // log-slope is under 1, so its response moves by less (a tenth more for the next
            // order). Measured: 3e-4 at 100 Hz, 2.3e-3 at 1 kHz, 2.7% at 5 kHz, 14% at
            // 10 kHz, where the low-pass is already 13 dB down.
            let wc = std::f64::consts::TAU * 2200.0 / fs;
            let bound = 1.1 * (w * w - wc * wc).abs() / 12.0 + 1e-9;
            assert!(off < bound, "{f} Hz: {off:e}");
            worst = worst.max(off);
        }
        assert!(worst > 0.0);
        // No shadow: silence, whatever comes in.
        let mut none = ShadowFilter::new(FaceShadow::NONE, fs);
        assert!((0..100).all(|n| none.process(n as f64) == 0.0));
    }

    /// The bank side by side on each of this CPU's vectors steps what the scalar loop
    /// steps, to the fused multiply-adds' rounding (one part in 1e12 of the output's
    /// largest).
    #[test]
    fn the_tube_bank_runs_alike_on_every_instruction_set() {
        let sources = CompactSources::new(vec![], vec![], [0.0; 3], 0.13, 5.03e-3, 343.2);
        for isa in Isa::all() {
            let mut scalar = Tube::new(&sources.tube, 48_000.0);
            scalar.set_isa(Isa::Scalar);
            let mut vector = Tube::new(&sources.tube, 48_000.0);
            vector.set_isa(isa);
            let (mut worst, mut largest) = (0.0f64, 0.0f64);
            for n in 0..4096u32 {
                // A deterministic wide-band input.
                let x = (f64::from(n.wrapping_mul(2_654_435_761) % 1000) / 500.0) - 1.0;
                let (a, b) = (scalar.process(x), vector.process(x));
                worst = worst.max((a - b).abs());
                largest = largest.max(a.abs());
            }
            assert!(
                largest > 0.0 && worst <= 1e-12 * largest,
                "{}: {worst:e} of {largest:e}",
                isa.name()
            );
        }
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
            let got = spectrum(&response, w);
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
                    let k = bilinear_constant(w0, fs);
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
