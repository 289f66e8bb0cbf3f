//! A prototype, on the coarse body: the field of each coupled mode of the air as states,
//! as the asset builds it (the BEM driven by the mode's structure at its real frequency,
//! whose resonances answer held down by their widths) and as the undamped mode it is (each
//! resonance's pole part `μ (μᵀ b) / (c (k − k_p))` taken with `Re k_p` in place of `k_p`),
//! each field's flux against the mode's radiation loss `ω ζ_rad`.
//!
//! Measured: the undamped pole parts bring the air-led modes beside an isolated resonance
//! to their loss (the tube-skin partner at 532 Hz 0.83 -> 0.97, 544 Hz 0.71 -> 0.99,
//! 1679 Hz 0.34 -> 0.96, 4511 Hz 0.05 -> 0.99), not those on a merged pair of the tube's
//! cross modes (3.1 and 4.0 kHz, whose coordinate sits at the pair's mean, not at either
//! resonance) nor the nearly pure air modes the engine leaves out; the structure-led modes
//! stay where the fit's resistance puts them (0.2-3.2), which the BEM's own resistance at
//! their frequency would correct.
//! `cargo run --release --example air_led_fields`

// Each example reads the parts it needs.
#[path = "common/coarse_states.rs"]
#[allow(dead_code)]
mod coarse_states;

use coarse_states::{BAND_HZ, coarse_states};
use erhu::acoustics::velocity_loads;
use erhu::modal::multipole::{Multipole, Scratch};
use faer::c64;
use nalgebra::Vector3;
use std::f64::consts::TAU;

fn main() {
    let [lo, hi] = BAND_HZ;
    let coarse_states::CoarseStates {
        air,
        body,
        cache,
        resonances,
        states,
        ..
    } = coarse_states();
    let (centre, radius) = (Vector3::new(0.0, 0.0, -0.065), 0.25);
    let rho_c = air.density * air.sound_speed;
    let mut scratch = Scratch::default();
    println!(
        "{:>8} {:>6} {:>10} {:>10} {:>10} {:>7} {:>7}",
        "Hz", "air", "lost (W)", "steady", "undamped", "s/lost", "u/lost"
    );
    for m in &states.modes.modes {
        let w = m.omega;
        let f = w / TAU;
        if !(lo..=hi).contains(&f) {
            continue;
        }
        let lost = w * m.zeta_radiation;
        let nodes = body.shapes[0].len();
        let velocity: Vec<Vector3<f64>> = (0..nodes)
            .map(|node| {
                m.coordinates
                    .iter()
                    .zip(&body.shapes)
                    .fold(Vector3::zeros(), |acc, (x, shape)| acc + shape[node] * *x)
            })
            .collect();
        let bem = cache.nearby(&body.space, air, f).expect("the BEM");
        let b = velocity_loads(bem.space(), std::slice::from_ref(&velocity)).expect("the load");
        let steady = bem.solve_columns(&b);
        let b: Vec<c64> = b.col(0).iter().copied().collect();
        let steady: Vec<c64> = steady.col(0).iter().copied().collect();
        let k = w / air.sound_speed;
        let mut undamped = steady.clone();
        for r in &resonances {
            let projection: c64 = r.jump.iter().zip(&b).map(|(m, b)| m * b).sum();
            let held = projection / (r.normalisation * (c64::new(k, 0.0) - r.wavenumber));
            let free = projection / (r.normalisation * c64::new(k - r.wavenumber.re, 0.0));
            for (u, mu) in undamped.iter_mut().zip(&r.jump) {
                *u += mu * (free - held);
            }
        }
        let degree = ((k * 0.2).ceil() as usize + 4).clamp(2, 16);
        let scale = c64::new(0.0, -w * air.density);
        let power = |jump: &[c64], scratch: &mut Scratch| {
            Multipole::of_jump(
                k,
                degree,
                radius,
                [centre.x, centre.y, centre.z],
                &body.space,
                jump,
                scale,
            )
            .expect("the field")
            .power(radius, rho_c, scratch)
        };
        let (s, u) = (power(&steady, &mut scratch), power(&undamped, &mut scratch));
        if lost > 1e-6 * w {
            println!(
                "{f:8.1} {:6.3} {lost:10.3e} {s:10.3e} {u:10.3e} {:7.3} {:7.3}",
                m.air_share,
                s / lost,
                u / lost
            );
        }
    }
}
