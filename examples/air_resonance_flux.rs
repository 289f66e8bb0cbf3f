//! On the coarse body: what each of the air's resonances radiates per unit velocity of its
//! air coordinate (`AirStates::mode_jump`'s field of a coordinate, `μ c (ω + ω_p*)/(jω c_p
//! √σ)` per unit displacement), against what its width takes from it, `g/2`, at the
//! resonance's real frequency and half a width either side.
//!
//! Measured: the sharp resonances (Q 100-970) within 1% at `Re ω_p`; the broad ones short of
//! their width (Q 6.1: 0.83, Q 8.5: 0.92, Q 11: 0.89, Q 18: 0.94, Q 40: 0.98; the tube's
//! first, Q 20: 0.99), the flux rising steeply across the line (Q 6.1: 0.60 half a width
//! below, 1.17 above). A steady drive's flux and a decaying mode's width agree only to first
//! order in the radiation load's dispersion (the width is `Re Z(ω_p)`, which takes the
//! reactance's slope across the line), so the nearly pure air modes of the air as states
//! carry `1 − O(1/Q)` of their loss (`examples/air_led_fields.rs`).
//! `cargo run --release --example air_resonance_flux`

// Each example reads the parts it needs.
#[path = "common/coarse_states.rs"]
#[allow(dead_code)]
mod coarse_states;

use coarse_states::coarse_states;
use erhu::modal::multipole::{Multipole, Scratch};
use faer::c64;
use std::f64::consts::TAU;

fn main() {
    let s = coarse_states();
    let c = s.air.sound_speed;
    let (centre, radius) = ([0.0, 0.0, -0.065], 0.25);
    let mut scratch = Scratch::default();
    println!(
        "{:>9} {:>6} {:>9} {:>9} {:>9}",
        "Hz", "Q", "-g/2", "Re ω_p", "+g/2"
    );
    for (r, root) in s.resonances.iter().zip(&s.states.roots) {
        let omega_p = r.wavenumber * c;
        let g = 2.0 * omega_p.im;
        let flux = |w: f64, scratch: &mut Scratch| {
            let jw = c64::new(0.0, w);
            // A unit velocity: the displacement 1/jω.
            let scale = (omega_p.conj() + w) * c / (jw * jw * r.normalisation * root);
            let jump: Vec<c64> = r.jump.iter().map(|m| m * scale).collect();
            let k = w / c;
            let degree = ((k * 0.2).ceil() as usize + 4).clamp(2, 16);
            let pressure = c64::new(0.0, -w * s.air.density);
            Multipole::of_jump(k, degree, radius, centre, &s.body.space, &jump, pressure)
                .expect("the field")
                .power(radius, s.air.density * c, scratch)
                / (0.5 * g)
        };
        let at = [omega_p.re - 0.5 * g, omega_p.re, omega_p.re + 0.5 * g];
        let [below, on, above] = at.map(|w| flux(w, &mut scratch));
        println!(
            "{:9.1} {:6.1} {below:9.3} {on:9.3} {above:9.3}",
            omega_p.re / TAU,
            omega_p.re / g
        );
    }
}
