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

/// Fundamental of `x` (sampled at `fs`) near `near_hz`, by autocorrelation with parabolic
/// peak refinement; searches ±25% around the guess.
pub fn pitch(x: &[f64], fs: f64, near_hz: f64) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let x: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let r = |lag: usize| -> f64 {
        x[..x.len() - lag]
            .iter()
            .zip(&x[lag..])
            .map(|(a, b)| a * b)
            .sum()
    };
    let guess = fs / near_hz;
    let (lo, hi) = ((guess * 0.8) as usize, (guess * 1.25) as usize);
    let best = (lo..=hi).max_by(|&a, &b| r(a).total_cmp(&r(b))).unwrap();
    let (a, b, c) = (r(best - 1), r(best), r(best + 1));
    let shift = 0.5 * (a - c) / (a - 2.0 * b + c);
    fs / (best as f64 + shift)
}
