//! On the coarse body: the field of each coupled mode of the air as states against its
//! radiation loss, as the asset builds them, from the decaying mode of the damped system each
//! undamped mode stands for (`AirMode::decaying`, its structure in phase and in quadrature).
//! The loss is its air coordinates' widths, `Σ g |y|²`, and the resistance the BEM has at the
//! mode's frequency beside the coordinates' own terms. The field is the BEM's for the mode's
//! structure at the mode's complex frequency `s` (`OutgoingSeries::heard_at`: the sound of the
//! decaying mode over its decay); the steady field of the same structure at the real
//! frequency is printed beside it, what the air coordinates' widths alone take, and the
//! structure's work on the air at `s`, `½ Re uᴴZ(s)u`, the BEM's and the fitted load's.
//!
//! Measured: 46 of the 48 radiating modes the engine runs within 5%, the worst two 0.941: the
//! 1820 Hz air mode of the broad 1748 Hz resonance (air 0.56), whose coordinates' widths
//! alone take 433 W where its field carries 420 W, and the 4134 Hz skin mode beside the sharp
//! 4142 Hz pair (air 0.20). The nearly pure air modes at 3986 and 4001 Hz, at `1 − 1/Q` of
//! their loss with the steady field and each coordinate's own put in, carry 0.995 and 0.977.
//! Last, each resonance alone as its own decaying mode, coupled by its exact (complex)
//! residue: its field over its decay carries `1 − (0.1-0.7)/Q` of what its width takes (Q 6.1:
//! 0.894, Q 8.5: 0.946, Q 11: 0.935, Q 18: 0.972, Q 40: 0.994, the sharp ones 1.000-1.010): a
//! coordinate of unit mass matched to a leaky resonance's pole and residue holds its energy
//! only to that order: the 1820 Hz air mode carries 0.941 of its loss, its resonance (1745
//! Hz, Q 8.5) alone 0.946.
//! `cargo run --release --example air_led_fields`

// Each example reads the parts it needs.
#[path = "common/coarse_states.rs"]
#[allow(dead_code)]
mod coarse_states;

use coarse_states::{BAND_HZ, coarse_states};
use erhu::acoustics::velocity_loads;
use erhu::modal::air_states::PURE_AIR;
use erhu::modal::multipole::{OutgoingSeries, Scratch};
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
        "{:>8} {:>6} {:>10} {:>10} {:>8} {:>8} {:>10} {:>10} {:>8}",
        "Hz",
        "air",
        "lost (W)",
        "widths",
        "steady",
        "decaying",
        "BEM ReZ(s)",
        "fit ReZ(s)",
        "fit/BEM"
    );
    let (mut within, mut radiating, mut worst) = (0, 0, (1.0f64, 0.0));
    let loads = velocity_loads(&body.space, &body.shapes).expect("the loads");
    let load = &states.load;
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
        let b = Mat::<c64>::from_fn(loads.nrows(), 1, |d, _| {
            decaying
                .coordinates
                .iter()
                .enumerate()
                .map(|(a, x)| loads[(d, a)] * x)
                .sum()
        });
        let k = w / air.sound_speed;
        let degree = ((k * 0.2).ceil() as usize + 4).clamp(2, 16);
        let centre = [centre.x, centre.y, centre.z];
        let power = |k: c64, jump: &Mat<c64>, scratch: &mut Scratch| {
            let jump: Vec<c64> = jump.col(0).iter().copied().collect();
            let scale = c64::new(0.0, -air.density) * k * air.sound_speed;
            OutgoingSeries::of_jump(k, degree, radius, centre, &body.space, &jump, scale)
                .expect("the field")
                .heard_at(w / air.sound_speed, radius)
                .power(radius, rho_c, scratch)
        };
        // The steady drive at the real frequency: the loss with its `Re uᴴ Z u`, as the
        // asset takes it, and its field.
        let bem = cache.nearby(&body.space, air, f).expect("the BEM");
        let steady = bem.solve_columns(&b);
        let z = c64::new(0.0, w * air.density)
            * (0..b.nrows())
                .map(|d| b[(d, 0)].conj() * steady[(d, 0)])
                .sum::<c64>();
        let lost = w * states.radiation_damping(w, decaying, z.re);
        let steady_power = power(c64::new(k, 0.0), &steady, &mut scratch);
        // The decaying mode at its own complex wavenumber.
        let s = decaying.eigenvalue;
        let ks = s / c64::new(0.0, air.sound_speed);
        let at_s = cache
            .decaying(&body.space, air, ks)
            .expect("the BEM at the mode's complex frequency");
        let jump = at_s.solve_columns(&b).expect("the decaying mode's jump");
        let decaying_power = power(ks, &jump, &mut scratch);
        // ½ Re uᴴ Z(s) u: the BEM's, and the fitted load's continued to s (its smooth
        // resistance taken at the mode's frequency, as the decaying mode has it).
        let bem_work = 0.5
            * (s * air.density
                * (0..b.nrows())
                    .map(|d| b[(d, 0)].conj() * jump[(d, 0)])
                    .sum::<c64>())
            .re;
        let x: Vec<c64> = states
            .coupled
            .iter()
            .map(|&a| decaying.coordinates[a])
            .collect();
        let r = load.resistance_at(w);
        let n = x.len();
        let mut fit = c64::new(0.0, 0.0);
        for a in 0..n {
            for c in 0..n {
                fit += x[a].conj() * x[c] * (s * load.added_mass[(a, c)] + r[(a, c)]);
            }
        }
        for c in &load.coordinates {
            let cx: c64 = c.coupling.iter().zip(&x).map(|(c, x)| x * *c).sum();
            let w2 = c.pole.omega * c.pole.omega;
            fit += s * cx.norm_sqr() * (s * c.pole.width + w2) / (s * s + s * c.pole.width + w2);
        }
        let fit_work = 0.5 * fit.re;
        // What the air coordinates' widths alone take, `½ Σ g |y|²`.
        let widths = 0.5
            * decaying
                .air
                .iter()
                .zip(&load.coordinates)
                .map(|(y, c)| c.pole.width * y.norm_sqr())
                .sum::<f64>();
        // The engine's modes (air share under `PURE_AIR`) that radiate, as the asset's test
        // counts them.
        let ratio = decaying_power / lost;
        if lost > 1e-6 * w && m.air_share < PURE_AIR {
            radiating += 1;
            if (ratio - 1.0).abs() < 0.05 {
                within += 1;
            }
            if (ratio - 1.0).abs() > (worst.0 - 1.0f64).abs() {
                worst = (ratio, f);
            }
        }
        println!(
            "{f:8.1} {:6.3} {lost:10.3e} {widths:10.3e} {:8.3} {ratio:8.3} {bem_work:10.3e} {fit_work:10.3e} {:8.3}",
            m.air_share,
            steady_power / lost,
            fit_work / bem_work
        );
    }
    println!(
        "{within} of {radiating} radiating engine modes within 5%; the worst {:.3} at {:.0} Hz",
        worst.0, worst.1
    );
    // Each resonance alone, as its own decaying mode: a coordinate coupled by the BEM's
    // residue (complex, as it is) moving at unit velocity radiates, over its decay, against
    // what its width takes, `g/2`. Its field per unit coordinate velocity is the pole part's,
    // `μ (s − s_p)(s − s_p*) / (c_p (k − k_p)(−s²) √σ)`, at `s = s_p`: `−2cω_r μ/(c_p ω_p² √σ)`.
    println!("{:>8} {:>7} {:>12}", "Hz", "Q", "field/width");
    for r in &states.resonances {
        let c = air.sound_speed;
        let wp = r.wavenumber * c;
        let (w2, g) = (wp.norm_sqr(), 2.0 * wp.im);
        let jg = c64::new(0.0, g);
        let sigma =
            (jg - wp * 2.0) * (air.density * c) / (r.normalisation * (jg * wp + c64::new(w2, 0.0)));
        let per_unit = -(wp.re * 2.0 * c) / (r.normalisation * wp * wp * sigma.sqrt());
        let jump: Vec<c64> = r.jump.iter().map(|m| m * per_unit).collect();
        let scale = c64::new(0.0, -air.density) * wp;
        let k = r.wavenumber;
        let degree = ((k.re * 0.2).ceil() as usize + 4).clamp(2, 16);
        let centre = [centre.x, centre.y, centre.z];
        let power = OutgoingSeries::of_jump(k, degree, radius, centre, &body.space, &jump, scale)
            .expect("the resonance's field")
            .heard_at(k.re, radius)
            .power(radius, rho_c, &mut scratch);
        println!(
            "{:8.1} {:7.1} {:12.3}",
            wp.re / TAU,
            wp.re / g,
            power / (0.5 * g)
        );
    }
}
