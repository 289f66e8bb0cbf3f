//! On the coarse body: the field of each coupled mode of the air as states against its
//! radiation loss, as the asset builds them. The loss is the air coordinates' widths on the
//! undamped mode, `Σ g y²`, and the resistance the BEM has at the mode's frequency beside the
//! coordinates' own terms; the field is the BEM's for the mode's structure at its real
//! frequency (where each resonance answers held down by its width) with each resonance's
//! pole part replaced by what its coordinate radiates as the undamped mode moves it
//! (`AirStates::undamped_jump`). The steady field alone is printed beside it.
//!
//! Measured: the air-led modes by isolated resonances within 4% (532, 2582, 2594, 4164 Hz),
//! most structure-led ones within 3%; 32 of the 48 radiating modes the engine runs within 5%, every one within
//! 13% (the field short of the loss: 0.874 at 2694 Hz, 0.910 at 1820 Hz). Where the two miss,
//! the mode lies inside a broad resonance (Q 6-9: 1748, 3024 Hz): there the undamped mode's
//! coordinate moves in phase with the structure where a decaying mode's lags, and its field
//! interferes with the structure's as the loss, a sum of parts, does not count.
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
        states,
        ..
    } = coarse_states();
    let (centre, radius) = (Vector3::new(0.0, 0.0, -0.065), 0.25);
    let rho_c = air.density * air.sound_speed;
    let mut scratch = Scratch::default();
    println!(
        "{:>8} {:>6} {:>10} {:>10} {:>10} {:>8} {:>8}",
        "Hz", "air", "lost (W)", "steady", "undamped", "s/lost", "u/lost"
    );
    let (mut within, mut radiating, mut worst) = (0, 0, (1.0f64, 0.0));
    for m in &states.modes.modes {
        let w = m.omega;
        let f = w / TAU;
        if !(lo..=hi).contains(&f) || m.air.is_empty() {
            continue;
        }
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
        let undamped = states.undamped_jump(w, &b, &steady, &m.air);
        // ½ Re Z of the steady drive, less the coordinates' terms, is the smooth part.
        let z =
            c64::new(0.0, w * air.density) * b.iter().zip(&steady).map(|(b, s)| b * s).sum::<c64>();
        let x: Vec<f64> = states.coupled.iter().map(|&a| m.coordinates[a]).collect();
        let widths: f64 = m
            .air
            .iter()
            .zip(&states.load.coordinates)
            .map(|(y, c)| c.pole.width * y * y)
            .sum();
        let lost = 0.5 * (widths + (z.re - states.resonant_resistance(w, &x)).max(0.0));
        let k = w / air.sound_speed;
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
        // The engine's modes (air share under `PURE_AIR`) that radiate, as the asset's test
        // counts them.
        if lost > 1e-6 * w && m.air_share < erhu::modal::air_states::PURE_AIR {
            radiating += 1;
            let ratio = u / lost;
            if (ratio - 1.0).abs() < 0.05 {
                within += 1;
            }
            if (ratio - 1.0).abs() > (worst.0 - 1.0f64).abs() {
                worst = (ratio, f);
            }
        }
        println!(
            "{f:8.1} {:6.3} {lost:10.3e} {s:10.3e} {u:10.3e} {:8.3} {:8.3}",
            m.air_share,
            s / lost,
            u / lost
        );
    }
    println!(
        "{within} of {radiating} radiating engine modes within 5%; the worst {:.3} at {:.0} Hz",
        worst.0, worst.1
    );
}
