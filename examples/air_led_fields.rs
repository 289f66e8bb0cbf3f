//! On the coarse body: the field of each coupled mode of the air as states against its
//! radiation loss, as the asset builds them, from the decaying mode of the damped system each
//! undamped mode stands for (`AirMode::decaying`, its structure in phase and in quadrature).
//! The loss is its air coordinates' widths, `Σ g |y|²`, and the resistance the BEM has at the
//! mode's frequency beside the coordinates' own terms; the field is the BEM's for the mode's
//! structure at its real frequency with each coordinate's steady answer replaced by what it
//! radiates as the mode moves it (`AirStates::mode_jump`). The steady field alone is printed
//! beside it.
//!
//! Measured: 45 of the 48 radiating modes the engine runs within 5%, every one within 8.5%.
//! The nearly pure air modes carry `1 − 1/Q` of their loss (the resonance at 3024 Hz, Q 6.1:
//! 0.840 where `1 − 1/Q` is 0.836; 4001 Hz, Q 17.6: 0.945 and 0.943; 3100 Hz, Q 40: 0.974
//! and 0.975; 4507 Hz, Q 107-111: 0.989-0.996), as if a leaky resonance's unit coordinate
//! held `1/Q` more energy than its real-frequency field accounts for; the three outside 5%
//! are the 4 kHz cross modes' two air modes (0.947, 0.945) and the skin mode between them,
//! 5 Hz from one within its 112 Hz half-width (1.085).
//! `cargo run --release --example air_led_fields`

// Each example reads the parts it needs.
#[path = "common/coarse_states.rs"]
#[allow(dead_code)]
mod coarse_states;

use coarse_states::{BAND_HZ, coarse_states};
use erhu::acoustics::velocity_loads;
use erhu::modal::multipole::{Multipole, Scratch};
use faer::{Mat, c64};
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
        "Hz", "air", "lost (W)", "steady", "mode's", "s/lost", "m/lost"
    );
    let (mut within, mut radiating, mut worst) = (0, 0, (1.0f64, 0.0));
    let loads = velocity_loads(&body.space, &body.shapes).expect("the loads");
    for m in &states.modes.modes {
        let w = m.omega;
        let f = w / TAU;
        let Some(decaying) = m.decaying.as_ref() else {
            continue;
        };
        if !(lo..=hi).contains(&f) {
            continue;
        }
        // The decaying mode's structural drive, in phase and in quadrature.
        let b: Vec<c64> = (0..loads.nrows())
            .map(|d| {
                decaying
                    .coordinates
                    .iter()
                    .enumerate()
                    .map(|(a, x)| loads[(d, a)] * x)
                    .sum()
            })
            .collect();
        let bem = cache.nearby(&body.space, air, f).expect("the BEM");
        let steady = bem.solve_columns(&Mat::from_fn(b.len(), 1, |d, _| b[d]));
        let steady: Vec<c64> = steady.col(0).iter().copied().collect();
        let jump = states.mode_jump(w, decaying, &steady);
        // The loss with `Re uᴴ Z u` of the steady drive, as the asset takes it.
        let z = c64::new(0.0, w * air.density)
            * b.iter()
                .zip(&steady)
                .map(|(b, s)| b.conj() * s)
                .sum::<c64>();
        let lost = w * states.radiation_damping(w, decaying, z.re);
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
        let (s, u) = (power(&steady, &mut scratch), power(&jump, &mut scratch));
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
