//! Numbers measured from probe signals: pitch, stick-slip episodes, the onset of periodic
//! motion, beats (the periodic modulation of one harmonic's envelope), the trajectory's
//! principal axes, and the Schelleng classification.

use crate::offline::render::ProbeRow;

/// Fundamental of `x` (sampled at `fs`) within ±25% of `near_hz`, by normalised
/// autocorrelation. Returns (Hz, correlation at one period), the correlation 1 for a
/// perfectly periodic signal.
///
/// The period's lag is found within ±25% of the guess, then refined at the peaks 2, 4, 8, ...
/// periods on, as far as half the signal, each by a parabola through its three highest
/// lags. A parabola through the first peak alone misjudges a harmonically rich signal's
/// period by a tenth of a sample or more (±3 cents at 700 Hz, and differently for the bridge
/// force and the bow-point velocity of one note); at `m` periods that error is divided by
/// `m`. Doubling keeps each search within a quarter period of the true peak (the estimate's
/// error grows with the periods at most as fast as the step halves it), so a harmonic's
/// sub-peak half a period away is never taken.
pub fn pitch(x: &[f64], fs: f64, near_hz: f64) -> (f64, f64) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    let x: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let guess = fs / near_hz;
    let (lo, hi) = (
        ((guess * 0.8) as usize).max(2),
        ((guess * 1.25) as usize).min(n / 2),
    );
    if lo + 2 > hi {
        return (f64::NAN, 0.0);
    }
    let r = |lag: usize| -> f64 {
        let (a, b) = (&x[..n - lag], &x[lag..]);
        let ab: f64 = a.iter().zip(b).map(|(p, q)| p * q).sum();
        let aa: f64 = a.iter().map(|p| p * p).sum();
        let bb: f64 = b.iter().map(|q| q * q).sum();
        ab / (aa * bb).sqrt().max(1e-300)
    };
    let peak = |lo: usize, hi: usize| {
        (lo..=hi)
            .max_by(|&a, &b| r(a).total_cmp(&r(b)))
            .unwrap_or(lo)
    };
    let refined = |best: usize| {
        let (a, b, c) = (r(best - 1), r(best), r(best + 1));
        let den = a - 2.0 * b + c;
        let shift = if den.abs() > 1e-300 {
            (0.5 * (a - c) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        best as f64 + shift
    };
    let first = peak(lo, hi);
    let correlation = r(first);
    let mut period = refined(first);
    let (mut periods, last) = (1.0, n / 2 - 1);
    while 2.0 * periods * period < last as f64 {
        periods *= 2.0;
        let around = (periods * period).round() as usize;
        let spread = ((period / 4.0) as usize).max(2);
        period = refined(peak(around - spread, (around + spread).min(last))) / periods;
    }
    (fs / period, correlation)
}

/// Stick-slip statistics of a window of probe rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StickSlip {
    /// Share of samples slipping (see [`slipping`]).
    pub slip_fraction: f64,
    /// Slip episodes per period of `f0`.
    pub slips_per_period: f64,
    /// Mean bow-direction velocity while sticking, over the bow speed.
    pub stick_velocity_ratio: f64,
    /// Median bow-direction velocity while slipping (m/s).
    pub slip_velocity: f64,
}

/// Slipping samples: the string's velocity along the bow more than a tenth of the bow speed
/// (at least twice the stick band `v0`) away from the bow's, so the stick branch's ripple
/// (`|Δv| < v0`) never counts; stick gaps shorter than 3 samples (a single sample's grip
/// during a slip) are merged into the slip.
pub fn slipping(rows: &[ProbeRow], bow_speed: f64, v0: f64) -> Vec<bool> {
    let threshold = (0.1 * bow_speed.abs()).max(2.0 * v0);
    let mut s: Vec<bool> = rows
        .iter()
        .map(|r| (r.vel_bow - bow_speed).abs() >= threshold)
        .collect();
    let mut i = 0;
    while i < s.len() {
        if !s[i] {
            let start = i;
            while i < s.len() && !s[i] {
                i += 1;
            }
            if start > 0 && i < s.len() && i - start < 3 {
                s[start..i].iter_mut().for_each(|x| *x = true);
            }
        } else {
            i += 1;
        }
    }
    s
}

pub fn stick_slip(rows: &[ProbeRow], bow_speed: f64, v0: f64, f0: f64, fs: f64) -> StickSlip {
    let s = slipping(rows, bow_speed, v0);
    let n = s.len().max(1);
    let slips = s.iter().filter(|&&x| x).count();
    let episodes = s.windows(2).filter(|w| !w[0] && w[1]).count();
    let periods = n as f64 / fs * f0;
    let stick_v: Vec<f64> = rows
        .iter()
        .zip(&s)
        .filter(|(_, sl)| !**sl)
        .map(|(r, _)| r.vel_bow)
        .collect();
    let mut slip_v: Vec<f64> = rows
        .iter()
        .zip(&s)
        .filter(|(_, sl)| **sl)
        .map(|(r, _)| r.vel_bow)
        .collect();
    slip_v.sort_by(f64::total_cmp);
    StickSlip {
        slip_fraction: slips as f64 / n as f64,
        slips_per_period: episodes as f64 / periods.max(1e-12),
        stick_velocity_ratio: if stick_v.is_empty() {
            f64::NAN
        } else {
            stick_v.iter().sum::<f64>() / stick_v.len() as f64 / bow_speed
        },
        slip_velocity: slip_v.get(slip_v.len() / 2).copied().unwrap_or(f64::NAN),
    }
}

/// Root mean square.
pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// When the motion becomes periodic: the start (s) of the first period `P = fs/f` after which
/// every period repeats the previous one to within `tol` (RMS of the difference over the RMS
/// of the steady signal, the last quarter). NaN if it never does.
pub fn periodic_from(x: &[f64], fs: f64, f: f64, tol: f64) -> f64 {
    let p = fs / f;
    let lag = p.round() as usize;
    if lag == 0 || x.len() < 4 * lag {
        return f64::NAN;
    }
    // Linear interpolation for the fractional period.
    let at = |t: f64| {
        let i = t.floor() as usize;
        let u = t - i as f64;
        x[i] * (1.0 - u) + x[(i + 1).min(x.len() - 1)] * u
    };
    let steady = rms(&x[3 * x.len() / 4..]).max(1e-300);
    let periods = ((x.len() as f64 - 1.0) / p).floor() as usize - 1;
    let err: Vec<f64> = (0..periods)
        .map(|k| {
            let start = k as f64 * p;
            let d: Vec<f64> = (0..lag)
                .map(|j| at(start + p + j as f64) - at(start + j as f64))
                .collect();
            rms(&d) / steady
        })
        .collect();
    match err.iter().rposition(|&e| e >= tol) {
        None => 0.0,
        Some(k) if k + 1 < err.len() => (k + 1) as f64 * p / fs,
        Some(_) => f64::NAN,
    }
}

/// Envelope of the component of `x` near `f` Hz: the magnitude of its complex demodulation
/// over a Hann window of `window` samples, every `hop` samples (the amplitude of a sinusoid
/// at `f`). A window of several periods of the note's pitch passes slow modulations (beats)
/// and rejects the neighbouring harmonics.
pub fn band_envelope(x: &[f64], fs: f64, f: f64, window: usize, hop: usize) -> Vec<f64> {
    let w = window.max(2);
    let hop = hop.max(1);
    let win: Vec<f64> = (0..w)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / w as f64).cos())
        .collect();
    let half_sum = win.iter().sum::<f64>() / 2.0;
    let step = std::f64::consts::TAU * f / fs;
    let mut out = Vec::new();
    let mut s = 0;
    while s + w <= x.len() {
        let (mut re, mut im) = (0.0, 0.0);
        for (j, (v, wj)) in x[s..s + w].iter().zip(&win).enumerate() {
            let (sn, cs) = (step * (s + j) as f64).sin_cos();
            re += wj * v * cs;
            im -= wj * v * sn;
        }
        out.push(re.hypot(im) / half_sum);
        s += hop;
    }
    out
}

/// A periodic amplitude modulation (beats) of an envelope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modulation {
    /// Modulation index m of `A(t) = A_0 (1 + m cos 2π f t)`: for two tones of amplitudes a
    /// and b < a, m = b/a.
    pub index: f64,
    /// Modulation (beat) frequency, Hz.
    pub freq_hz: f64,
}

/// The strongest periodic modulation of `env` (sampled at `rate` Hz) between `lo_hz` and
/// `hi_hz`: the envelope's linear trend (growth or decay) is removed, the rest Hann-windowed
/// and its spectrum searched on a 0.05 Hz grid. `lo_hz` is raised to two cycles per window,
/// so a modulation counts only if it repeats. Index 0 if the envelope is empty or zero.
pub fn modulation(env: &[f64], rate: f64, lo_hz: f64, hi_hz: f64) -> Modulation {
    let n = env.len();
    let none = Modulation {
        index: 0.0,
        freq_hz: f64::NAN,
    };
    if n < 8 {
        return none;
    }
    let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    let (mt, ma) = (
        t.iter().sum::<f64>() / n as f64,
        env.iter().sum::<f64>() / n as f64,
    );
    if ma <= 0.0 {
        return none;
    }
    let stt: f64 = t.iter().map(|v| (v - mt).powi(2)).sum();
    let sta: f64 = t.iter().zip(env).map(|(a, b)| (a - mt) * (b - ma)).sum();
    let slope = sta / stt;
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        .collect();
    let sw: f64 = w.iter().sum();
    let r: Vec<f64> = (0..n)
        .map(|i| w[i] * (env[i] - ma - slope * (t[i] - mt)))
        .collect();
    let lo = lo_hz.max(2.0 * rate / n as f64);
    let mut best = none;
    let mut f = lo;
    while f <= hi_hz.min(rate / 2.0) {
        let (mut re, mut im) = (0.0, 0.0);
        for (ti, ri) in t.iter().zip(&r) {
            let (sn, cs) = (std::f64::consts::TAU * f * ti).sin_cos();
            re += ri * cs;
            im -= ri * sn;
        }
        let index = 2.0 * re.hypot(im) / (sw * ma);
        if index > best.index {
            best = Modulation { index, freq_hz: f };
        }
        f += 0.05;
    }
    best
}

/// Envelope window and hop for beats: 40 ms (about twelve periods of D4) passes
/// modulations up to 20 Hz within 3 dB and rejects the harmonics either side; 5 ms steps.
pub const BEAT_ENVELOPE_S: f64 = 0.04;
pub const BEAT_HOP_S: f64 = 0.005;
/// Beat frequencies searched: up to 20 Hz, where amplitude fluctuation is heard as beats
/// (faster ones turn into roughness).
pub const BEAT_MAX_HZ: f64 = 20.0;

/// The beats of the component of `x` at `f` Hz: its envelope ([`band_envelope`]) and the
/// strongest periodic modulation of that envelope ([`modulation`]) up to [`BEAT_MAX_HZ`].
pub fn beat_at(x: &[f64], fs: f64, f: f64) -> Modulation {
    let hop = (BEAT_HOP_S * fs).round().max(1.0) as usize;
    let env = band_envelope(x, fs, f, (BEAT_ENVELOPE_S * fs).round() as usize, hop);
    modulation(&env, fs / hop as f64, 0.0, BEAT_MAX_HZ)
}

/// Power of the Hann-windowed `x` at each frequency of `freqs` (Hz), by a direct DFT: for
/// comparing lines with each other (the units are the window's, not a density).
pub fn hann_power(x: &[f64], fs: f64, freqs: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let w: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| v * (0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n).cos()))
        .collect();
    freqs
        .iter()
        .map(|f| {
            let d = std::f64::consts::TAU * f / fs;
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in w.iter().enumerate() {
                let (sn, cs) = (d * i as f64).sin_cos();
                re += v * cs;
                im -= v * sn;
            }
            re * re + im * im
        })
        .collect()
}

/// Frequency (Hz) of the strongest spectral line of `x` between `lo` and `hi`, by
/// [`hann_power`] on a `step` Hz grid.
pub fn strongest_line(x: &[f64], fs: f64, lo: f64, hi: f64, step: f64) -> f64 {
    let steps = ((hi - lo) / step).floor().max(0.0) as usize;
    let freqs: Vec<f64> = (0..=steps).map(|k| lo + k as f64 * step).collect();
    let power = hann_power(x, fs, &freqs);
    let mut best = (f64::NAN, -1.0);
    for (&f, &p) in freqs.iter().zip(&power) {
        if p > best.1 {
            best = (f, p);
        }
    }
    best.0
}

/// The Helmholtz corner of a string's velocity profile `v` sampled at increasing positions
/// `xs`: in Helmholtz motion the velocity along the string is piecewise linear with one jump,
/// at the corner, so the corner is the midpoint of the largest step `|v[i+1] - v[i]|`,
/// looking only at steps whose points lie more than `margin` (a share of the length) from
/// either end. NaN if there are no such steps.
pub fn helmholtz_corner(xs: &[f64], v: &[f64], margin: f64) -> f64 {
    let n = xs.len().min(v.len());
    if n < 2 {
        return f64::NAN;
    }
    let (x0, x1) = (xs[0], xs[n - 1]);
    let (lo, hi) = (x0 + margin * (x1 - x0), x1 - margin * (x1 - x0));
    (0..n - 1)
        .filter(|&i| xs[i] >= lo && xs[i + 1] <= hi)
        .max_by(|&a, &b| (v[a + 1] - v[a]).abs().total_cmp(&(v[b + 1] - v[b]).abs()))
        .map_or(f64::NAN, |i| 0.5 * (xs[i] + xs[i + 1]))
}

/// Principal axes of a 2-D point cloud: (minor/major axis ratio, major axis angle from the
/// first coordinate, degrees in (-90, 90]).
pub fn principal_axes(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len().max(1) as f64;
    let (my, mz) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (mut syy, mut szz, mut syz) = (0.0, 0.0, 0.0);
    for &(y, z) in pts {
        syy += (y - my).powi(2) / n;
        szz += (z - mz).powi(2) / n;
        syz += (y - my) * (z - mz) / n;
    }
    let tr = syy + szz;
    let disc = ((syy - szz).powi(2) / 4.0 + syz * syz).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(0.0));
    let angle = 0.5 * (2.0 * syz).atan2(syy - szz);
    ((l2 / l1.max(1e-300)).sqrt(), angle.to_degrees())
}

/// The regimes of a Schelleng diagram.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// One slip per period, at the string's pitch.
    Helmholtz,
    /// Periodic at the pitch with more than one slip per period (or the bow sliding: too
    /// little force to grip).
    MultipleSlip,
    /// Not periodic at the pitch (too much force: the string is dragged, noisy).
    Raucous,
}

impl Regime {
    pub fn name(self) -> &'static str {
        match self {
            Regime::Helmholtz => "Helmholtz",
            Regime::MultipleSlip => "multiple slip",
            Regime::Raucous => "raucous",
        }
    }
}

/// A steady window's classification, with the measurements behind it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classified {
    pub regime: Regime,
    pub slips_per_period: f64,
    pub slip_fraction: f64,
    pub pitch_hz: f64,
    pub correlation: f64,
}

/// Tolerances of the classification: periodic means an autocorrelation peak of at least
/// 0.9 within 3% of `f0`; Helmholtz means 0.8-1.2 slip episodes per period.
pub fn classify(rows: &[ProbeRow], bow_speed: f64, v0: f64, f0: f64, fs: f64) -> Classified {
    let v: Vec<f64> = rows.iter().map(|r| r.vel_bow).collect();
    let (pitch_hz, correlation) = pitch(&v, fs, f0);
    let ss = stick_slip(rows, bow_speed, v0, f0, fs);
    let periodic = correlation >= 0.9 && (pitch_hz / f0 - 1.0).abs() <= 0.03;
    let regime = if ss.slip_fraction > 0.95 {
        // The bow never grips: below the minimum force.
        Regime::MultipleSlip
    } else if !periodic {
        Regime::Raucous
    } else if (0.8..=1.2).contains(&ss.slips_per_period) {
        Regime::Helmholtz
    } else if ss.slips_per_period > 1.2 {
        Regime::MultipleSlip
    } else {
        Regime::Raucous
    };
    Classified {
        regime,
        slips_per_period: ss.slips_per_period,
        slip_fraction: ss.slip_fraction,
        pitch_hz,
        correlation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pitch_of_a_sawtooth() {
        let fs = 48_000.0;
        let x: Vec<f64> = (0..9600)
            .map(|i| ((i as f64 * 440.0 / fs) % 1.0) - 0.5)
            .collect();
        let (f, c) = pitch(&x, fs, 430.0);
        assert!((f - 440.0).abs() < 0.5, "{f}");
        assert!(c > 0.99);
    }

    #[test]
    fn principal_axes_of_a_tilted_ellipse() {
        let pts: Vec<(f64, f64)> = (0..1000)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 1000.0;
                let (a, b) = (2.0 * t.cos(), 0.5 * t.sin());
                let (s, c) = 30f64.to_radians().sin_cos();
                (a * c - b * s, a * s + b * c)
            })
            .collect();
        let (ratio, angle) = principal_axes(&pts);
        assert!((ratio - 0.25).abs() < 1e-3, "{ratio}");
        assert!((angle - 30.0).abs() < 0.1, "{angle}");
    }

    /// Ideal Helmholtz motion on a string of length 1 bowed at β = 0.12, as a modal sum of
    /// 60 modes rounded by a damping that rises with the mode number (as the strings'), plus
    /// the kink the friction force makes at the bow, varying over the period: eight snapshots
    /// over one period. The paper's A4 (T = 51.5 N, c = 341 m/s, v_B/β = 5.8 m/s) has a corner
    /// slope jump of 0.017 and a bow kink of up to μ_s f_B / T = 0.023; the kink here is 0.6
    /// of the corner's. The corner must be found where the velocity jumps analytically, and
    /// span the string; a naive detector, the deflection's largest curvature, sits at the bow
    /// instead, which this test also checks: the shape is one that detector fails on.
    #[test]
    fn helmholtz_corner_tracks_the_travelling_corner() {
        use std::f64::consts::PI;
        let (beta, points, modes) = (0.12, 241, 60);
        let xs: Vec<f64> = (0..points)
            .map(|k| k as f64 / (points - 1) as f64)
            .collect();
        let round = |n: f64| (-(n / 40.0).powi(2)).exp();
        let tri = |x: f64| {
            if x < beta {
                x / beta
            } else {
                (1.0 - x) / (1.0 - beta)
            }
        };
        // y = Σ sin(nπx) sin(nπt)/n², v = Σ sin(nπx) cos(nπt)/n: period T = 2, the corner's
        // slope jump π²/2; the kink's slope jump 0.6 π²/2 (1 + sin πt / 2).
        let kink = 0.6 * PI * PI / 2.0 * beta * (1.0 - beta);
        let shape = |t: f64| -> (Vec<f64>, Vec<f64>) {
            let mut y = vec![0.0; points];
            let mut v = vec![0.0; points];
            for n in 1..=modes {
                let nf = n as f64;
                for (k, &x) in xs.iter().enumerate() {
                    let s = (nf * PI * x).sin() * round(nf);
                    y[k] += s * (nf * PI * t).sin() / (nf * nf);
                    v[k] += s * (nf * PI * t).cos() / nf;
                }
            }
            for (k, &x) in xs.iter().enumerate() {
                y[k] += kink * (1.0 + 0.5 * (PI * t).sin()) * tri(x);
                v[k] += kink * 0.5 * PI * (PI * t).cos() * tri(x);
            }
            (y, v)
        };
        let mut found = Vec::new();
        for j in 0..8 {
            let t = 0.03 + 2.0 * j as f64 / 8.0;
            let (y, v) = shape(t);
            let corner = helmholtz_corner(&xs, &v, 0.02);
            // v's jumps are where π(x ± t) ≡ 0 (mod 2π): x = t, then x = 2 - t.
            let want = if t <= 1.0 { t } else { 2.0 - t };
            assert!(
                (corner - want).abs() < 0.01,
                "t {t}: corner at {corner}, analytic {want}"
            );
            found.push(corner);
            // The naive detector: the largest |second difference| of the deflection.
            let curv = (2..points - 2)
                .max_by(|&a, &b| {
                    let c = |i: usize| (y[i + 1] - 2.0 * y[i] + y[i - 1]).abs();
                    c(a).total_cmp(&c(b))
                })
                .unwrap();
            assert!(
                (xs[curv] - beta).abs() < 0.01,
                "t {t}: the deflection's curvature peaks at {}, not at the bow",
                xs[curv]
            );
        }
        let span = found.iter().copied().fold(f64::MIN, f64::max)
            - found.iter().copied().fold(f64::MAX, f64::min);
        assert!(span > 0.9, "corner span {span}: {found:?}");
    }

    #[test]
    fn modulation_of_two_tones_on_a_decay() {
        let fs = 48_000.0;
        // 300 Hz and 303 Hz at a fifth of its amplitude: 3 Hz beats of index 0.2, both
        // fading together (the trend must not count); a lone fading tone has none.
        for (b, want) in [(0.2, 0.2), (0.0, 0.0)] {
            let x: Vec<f64> = (0..96_000)
                .map(|i| {
                    let t = i as f64 / fs;
                    let fade = 1.0 - 0.3 * t;
                    fade * ((std::f64::consts::TAU * 300.0 * t).sin()
                        + b * (std::f64::consts::TAU * 303.0 * t).sin())
                })
                .collect();
            let env = band_envelope(&x, fs, 300.0, 1920, 240);
            let m = modulation(&env, fs / 240.0, 0.5, 20.0);
            assert!((m.index - want).abs() < 0.02, "{b}: {m:?}");
            if b > 0.0 {
                assert!((m.freq_hz - 3.0).abs() < 0.1, "{m:?}");
            }
        }
    }

    #[test]
    fn periodicity_starts_where_the_signal_settles() {
        let fs = 48_000.0;
        let x: Vec<f64> = (0..24_000)
            .map(|i| {
                let t = i as f64 / fs;
                let s = (std::f64::consts::TAU * 400.0 * t).sin();
                // The amplitude falls 12.5% per period until 0.1 s, then holds.
                if t < 0.1 {
                    s * (1.0 + 50.0 * (0.1 - t))
                } else {
                    s
                }
            })
            .collect();
        let t = periodic_from(&x, fs, 400.0, 0.05);
        assert!((0.095..=0.105).contains(&t), "{t}");
    }
}
