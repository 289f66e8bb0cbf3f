//! Helpers shared by the physics tests.
#![allow(dead_code)]

use erhu::fem::{Coupling, Mesh, System, assemble};
use erhu::modal::analysis::{Modes, modes_below};
use erhu::modal::lanczos::EigenOptions;

/// Assembles `mesh` and returns its modes below `max_hz`.
pub fn modes(mesh: &Mesh, coupling: Coupling, max_hz: f64) -> (System, Modes) {
    let system = assemble(mesh, coupling).expect("assembly");
    let modes =
        modes_below(&system, max_hz, &EigenOptions::default(), &mut |_, _| {}).expect("eigen");
    (system, modes)
}

/// Relative error of `got` against `want`.
pub fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// Fundamental of `x` (sampled at `fs`) near `near_hz` ([`erhu::figures::measure::pitch`]).
pub fn pitch(x: &[f64], fs: f64, near_hz: f64) -> f64 {
    erhu::figures::measure::pitch(x, fs, near_hz).0
}

/// The two levels of a bowed string's velocity at the bow, split by the sign of the
/// deviation from its mean, which knows nothing of the bow speed or of the contact state.
/// In Helmholtz motion the velocity is `v_B` for `(1 - β)` of the period and
/// `-v_B (1 - β)/β` for the rest, and its mean is zero: the upper class is the sticking,
/// the lower the slipping.
#[derive(Clone, Copy, Debug)]
pub struct Levels {
    /// Share of the samples above the mean.
    pub upper_fraction: f64,
    /// Medians of the samples above and below the mean.
    pub upper: f64,
    pub lower: f64,
}

pub fn levels(v: &[f64]) -> Levels {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let median = |mut x: Vec<f64>| {
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    };
    let upper: Vec<f64> = v.iter().copied().filter(|&x| x > mean).collect();
    let lower: Vec<f64> = v.iter().copied().filter(|&x| x <= mean).collect();
    Levels {
        upper_fraction: upper.len() as f64 / v.len() as f64,
        upper: median(upper),
        lower: median(lower),
    }
}

/// Eigenpairs of the dense pencil `(k, m)` (m positive definite): frequencies (Hz, ascending)
/// and their M-orthonormal eigenvectors as columns of the returned rows-of-columns matrix
/// (`vectors[c][i]` is coordinate `i` of mode `c`).
pub fn dense_eigen(m: &[Vec<f64>], k: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    use faer::{Mat, Side};
    let n = m.len();
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m[i][j]);
    let km = Mat::<f64>::from_fn(n, n, |i, j| k[i][j]);
    let l = mm.llt(Side::Lower).expect("mass positive definite");
    let mut li = Mat::<f64>::zeros(n, n);
    faer::linalg::triangular_inverse::invert_lower_triangular(li.as_mut(), l.L(), faer::Par::Seq);
    let c = &li * &km * li.transpose();
    let eig = c.self_adjoint_eigen(Side::Lower).expect("eigen");
    // x = L⁻ᵀ z.
    let x = li.transpose() * eig.U();
    let s = eig.S().column_vector();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| s[a].total_cmp(&s[b]));
    let hz = order
        .iter()
        .map(|&c| s[c].max(0.0).sqrt() / std::f64::consts::TAU)
        .collect();
    let vectors = order
        .iter()
        .map(|&c| (0..n).map(|i| x[(i, c)]).collect())
        .collect();
    (hz, vectors)
}

/// The argument of the largest `g` in `lo..hi`, by golden-section search until the bracket is
/// narrower than `width` (for a function with one maximum there).
pub fn golden_max(g: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64, width: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut g1, mut g2) = (g(x1), g(x2));
    while hi - lo > width {
        if g1 > g2 {
            hi = x2;
            (x2, g2) = (x1, g1);
            x1 = hi - r * (hi - lo);
            g1 = g(x1);
        } else {
            lo = x1;
            (x1, g1) = (x2, g2);
            x2 = lo + r * (hi - lo);
            g2 = g(x2);
        }
    }
    0.5 * (lo + hi)
}

/// `model`'s linear modes within 3% of `near_hz` (its run-time eigenproblem, the residual
/// flexibility aside): (Hz, share of each mode's modal mass in `string`'s y_S and z_S sine
/// modes).
pub fn string_modes(
    model: &erhu::engine::coupled::Coupled,
    string: erhu::model::StringId,
    near_hz: f64,
) -> Vec<(f64, [f64; 2])> {
    string_modes_near(model, string, &[near_hz]).remove(0)
}

/// [`string_modes`] near each of `near_hz`, from one eigen-decomposition of the model.
pub fn string_modes_near(
    model: &erhu::engine::coupled::Coupled,
    string: erhu::model::StringId,
    near_hz: &[f64],
) -> Vec<Vec<(f64, [f64; 2])>> {
    use erhu::engine::segment::Axis;
    let (m, k) = model.dense_system();
    let (freqs, vectors) = dense_eigen(&m, &k);
    let planes = [Axis::Y, Axis::Z].map(|a| model.dense_range(string, a));
    near_hz
        .iter()
        .map(|near| {
            freqs
                .iter()
                .zip(&vectors)
                .filter(|(f, _)| (**f / near - 1.0).abs() < 0.03)
                .map(|(&f, x)| {
                    // Mass-weighted share: xᵀ M x is 1; the sine modes have unit modal mass.
                    let mx: Vec<f64> = m
                        .iter()
                        .map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
                        .collect();
                    let share = planes.clone().map(|r| r.map(|i| x[i] * mx[i]).sum::<f64>());
                    (f, share)
                })
                .collect()
        })
        .collect()
}

/// Plays MIDI `key` through `player` for 1.5 s (velocity 0.7) and lets it go: the pitch of
/// the output's first channel over the last 0.5 s (Hz) and its error from the key's equal-
/// tempered note (cents).
pub fn sounded(
    player: &mut erhu::engine::performer::Player,
    c: &erhu::engine::performer::Controls,
    key: u8,
    fs: f64,
) -> (f64, f64) {
    use erhu::engine::performer::{Event, equal_tempered_hz};
    let hz = equal_tempered_hz(key);
    player.event(
        Event::NoteOn {
            key,
            hz,
            velocity: 0.7,
        },
        c,
    );
    let x: Vec<f64> = (0..(1.5 * fs) as usize)
        .map(|_| f64::from(player.sample(c, 1.0)[0]))
        .collect();
    player.event(Event::NoteOff { key }, c);
    let (f, _) = erhu::figures::measure::pitch(&x[(1.0 * fs) as usize..], fs, hz);
    (f, 1200.0 * (f / hz).log2())
}
