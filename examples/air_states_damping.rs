//! How well the air as states' undamped modes carry their damping, on the coarse body: each
//! coupled mode's damping ratio as `modal::air_states` gives it (first-order perturbation on
//! the undamped modes: `2ζω = Σ 2ζ_a ω_a x_a² + Σ g_j y_j² + xᵀ R(ω) x`), against the damped
//! linear system's own eigenvalue nearest it (the structure's damping, each air coordinate's
//! width `g_j` on its velocity and the smooth resistance at the mode's frequency, as a
//! first-order system), and against what a steady drive of the mode's structure at its real
//! frequency loses (each air coordinate answering with `|w_j² − ω²| / |w_j² − ω² + i g_j ω|`
//! of the free mode's `y_j`), which is what the BEM's field of the mode carries.
//! `cargo run --release --example air_states_damping`

// Each example reads the parts it needs.
#[path = "common/coarse_states.rs"]
#[allow(dead_code)]
mod coarse_states;

use coarse_states::{BAND_HZ, coarse_states};
use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, c64};
use std::f64::consts::TAU;

fn main() {
    let [lo, hi] = BAND_HZ;
    let coarse_states::CoarseStates { body, states, .. } = coarse_states();
    let load = &states.load;
    let coupled = &states.coupled;
    let (n, p) = (coupled.len(), load.coordinates.len());
    let size = n + p;
    let omega: Vec<f64> = coupled.iter().map(|&m| body.omega[m]).collect();
    let zeta: Vec<f64> = coupled.iter().map(|&m| body.zeta[m]).collect();
    println!("{n} structural modes, {p} air coordinates");

    let (mass, stiffness) = load.mass_and_stiffness(&omega).expect("the linear system");
    let inverse_mass = mass.partial_piv_lu().inverse();
    // M⁻¹K, the same for every mode; M⁻¹C takes the smooth resistance at each one's frequency.
    let mk = &inverse_mass
        * Mat::<f64>::from_fn(size, size, |a, b| if a == b { stiffness[a] } else { 0.0 });

    let modes = load.modes(&omega).expect("the undamped modes");
    println!(
        "{:>9} {:>6} {:>9} {:>9} {:>9} {:>7}",
        "Hz", "air", "ζ perturb", "ζ damped", "ζ steady", "damped/perturb"
    );
    let (mut worst_over, mut worst_under) = ((0.0, 1.0), (0.0, 1.0));
    for m in &modes {
        let w = m.omega;
        if !(TAU * lo..=TAU * hi).contains(&w) {
            continue;
        }
        let x = &m.structure;
        let structure: f64 = (0..n).map(|a| 2.0 * zeta[a] * omega[a] * x[a] * x[a]).sum();
        let r = load.resistance_at(w);
        let smooth: f64 = (0..n)
            .map(|a| x[a] * (0..n).map(|b| r[(a, b)] * x[b]).sum::<f64>())
            .sum();
        let (mut widths, mut held) = (0.0, 0.0);
        for (y, c) in m.air.iter().zip(&load.coordinates) {
            let detuned = c.pole.omega.powi(2) - w * w;
            let rho2 = detuned * detuned / (detuned * detuned + (c.pole.width * w).powi(2));
            widths += c.pole.width * y * y;
            held += c.pole.width * y * y * rho2;
        }
        let perturbed = (structure + widths + smooth) / (2.0 * w);
        let steady = (structure + held + smooth) / (2.0 * w);
        // The damped system at this mode's frequency: M q̈ + C q̇ + K q = 0 as a first-order
        // system, its eigenvalue nearest iω.
        let damping = load.damping(&omega, &zeta, w);
        let mc = &inverse_mass * &damping;
        let first = Mat::<f64>::from_fn(2 * size, 2 * size, |a, b| match (a < size, b < size) {
            (true, true) => 0.0,
            (true, false) => f64::from(b - size == a),
            (false, true) => -mk[(a - size, b)],
            (false, false) => -mc[(a - size, b - size)],
        });
        // The damped mode that is most this one: the largest share of its displacement in
        // this undamped mode's coordinate (`ηₘ = φₘᵀ M q`, the undamped modes mass-normal).
        let eigen = first.eigen().expect("the damped system's modes");
        let (values, vectors) = (eigen.S(), eigen.U());
        let phi: Vec<f64> = x.iter().chain(&m.air).copied().collect();
        let m_phi: Vec<f64> = (0..size)
            .map(|a| (0..size).map(|b| mass[(a, b)] * phi[b]).sum())
            .collect();
        let mut nearest = values[0];
        let mut best = -1.0;
        for k in 0..2 * size {
            let l = values[k];
            if l.im <= 0.0 {
                continue;
            }
            let q = |a: usize| vectors[(a, k)];
            let eta = (0..size).fold(c64::new(0.0, 0.0), |acc, a| acc + q(a) * m_phi[a]);
            let norm: f64 = (0..size).map(|a| q(a).norm_sqr()).sum();
            let share = eta.norm_sqr() / norm.max(1e-300);
            if share > best {
                best = share;
                nearest = l;
            }
        }
        let damped = -nearest.re / (nearest.re * nearest.re + nearest.im * nearest.im).sqrt();
        let ratio = damped / perturbed;
        if ratio > worst_over.1 {
            worst_over = (w / TAU, ratio);
        }
        if ratio < worst_under.1 {
            worst_under = (w / TAU, ratio);
        }
        println!(
            "{:9.1} {:6.3} {:9.5} {:9.5} {:9.5} {:7.3}   (damped at {:.1} Hz)",
            w / TAU,
            m.air_share(),
            perturbed,
            damped,
            steady,
            ratio,
            nearest.im / TAU
        );
    }
    println!(
        "damped over perturbed: from {:.3} ({:.0} Hz) to {:.3} ({:.0} Hz)",
        worst_under.1, worst_under.0, worst_over.1, worst_over.0
    );
}
