//! The air as states of its own (`modal::foster`) against the real modes in air
//! (`modal::air`), on the coarse body: the air's resonances by Beyn's contour integral, the
//! load fitted with them, the linear system's modes, and the bridge's point mobility and the
//! transfer to the receiving point from each modal set against the coupled solution (the
//! in-vacuo modes with the BEM's load at each frequency), per third-octave band, with the
//! static compliance each modal set stands for.
//! `cargo run --release --example air_foster`

// Each example reads the parts it needs.
#[path = "common/coarse_states.rs"]
#[allow(dead_code)]
mod coarse_states;

use coarse_states::{BAND_HZ, coarse_states};
use erhu::modal::air::{AirMode, AirSweep, air_modes, log_spaced};
use faer::{Mat, c64};
use rayon::prelude::*;
use std::f64::consts::TAU;

/// One mode: angular frequency, damping ratio, its shape at the bridge and at the receiver.
type Mode = (f64, f64, f64, f64);

fn main() {
    let [lo, hi] = BAND_HZ;
    let coarse_states::CoarseStates {
        body,
        cache,
        poles,
        states,
        ..
    } = coarse_states();
    let n = body.len();
    let s = body.sounding.clone();
    println!("{n} body modes, {} move the surface", s.len());
    let coupled_at = |f: f64| body.load_from(&cache, f, &[]).expect("the load");

    // The air's own resonances, on the sweep's operator, and the states.
    for p in &poles {
        println!(
            "  air resonance {:7.1} Hz, Q {:6.1}",
            p.omega / TAU,
            p.omega / p.width.max(1e-300)
        );
    }
    let load = &states.load;
    println!(
        "fit: {} air coordinates, misfit {:.2e}",
        load.coordinates.len(),
        load.misfit
    );
    // Between the samples: the fit against the BEM's load, directly.
    let s = &states.coupled;
    let block = |z: &Mat<c64>| Mat::<c64>::from_fn(s.len(), s.len(), |a, b| z[(s[a], s[b])]);
    for f in [150.0, 400.0, 530.0, 560.0, 600.0, 1000.0, 1700.0, 3000.0] {
        let exact = block(&coupled_at(f).impedance);
        let fitted = load.impedance(f);
        let err = (&fitted - &exact).norm_l2() / exact.norm_l2();
        let im = Mat::<f64>::from_fn(s.len(), s.len(), |a, b| (fitted[(a, b)] - exact[(a, b)]).im);
        let im_norm = Mat::<f64>::from_fn(s.len(), s.len(), |a, b| exact[(a, b)].im).norm_l2();
        println!(
            "  {f:6.0} Hz: fitted Z off the BEM's by {:.3} (its reactance by {:.3})",
            err,
            im.norm_l2() / im_norm
        );
    }
    let vacuo = |i: usize| (body.omega[i], body.zeta[i], body.drive[i], body.receiver[i]);
    let as_mode = |m: &AirMode| (m.omega, m.zeta(), m.at(&body.drive), m.at(&body.receiver));
    let engine = states.for_the_engine();
    let coupled = &engine.modes;
    let mut foster: Vec<Mode> = coupled.iter().map(as_mode).collect();
    foster.extend((engine.above..n).map(vacuo));
    let in_band = coupled
        .iter()
        .filter(|m| m.omega >= TAU * lo && m.omega <= TAU * hi)
        .count();
    let airy = coupled.iter().filter(|m| m.air_share > 0.2).count();
    println!(
        "{} coupled modes ({in_band} in the band; {airy} with over 20% of their energy in the air)",
        coupled.len()
    );
    for m in coupled
        .iter()
        .filter(|m| m.air_share > 0.05 && m.omega < TAU * hi)
    {
        println!("  {:7.1} Hz: air share {:.2}", m.omega / TAU, m.air_share);
    }

    // The real modes in air as the asset builds them, from a sweep over the band itself.
    let band_sweep = AirSweep::new(&body, lo, hi, 40, &mut |_, _| {}).expect("the sweep");
    let roots = air_modes(&body, &band_sweep).expect("the modes in air");
    let mut in_air: Vec<Mode> = (0..roots.below).map(vacuo).collect();
    in_air.extend(roots.modes.iter().map(as_mode));
    in_air.extend((roots.above..n).map(vacuo));
    let in_vacuo: Vec<Mode> = (0..n).map(vacuo).collect();
    let statics = |modes: &[Mode]| -> (f64, f64) {
        modes.iter().fold((0.0, 0.0), |(b, r), (o, _, d, x)| {
            (b + d * d / (o * o), r + d * x / (o * o))
        })
    };
    let (vb, vr) = statics(&in_vacuo);
    for (name, modes) in [("roots", &in_air), ("foster", &foster)] {
        let (b, r) = statics(modes);
        println!(
            "static compliance against the structure's: {name}: bridge {:.4}, receiver {:.4}",
            b / vb,
            r / vr
        );
    }

    // Third-octave bands from 160 Hz to 5 kHz, 24 points a band.
    let centres: Vec<f64> = (0..16)
        .map(|i| 160.0 * 2f64.powf(i as f64 / 3.0))
        .filter(|f| *f < 5200.0)
        .collect();
    let sum = |modes: &[Mode], w: f64, receiver: bool| -> c64 {
        modes
            .iter()
            .map(|&(o, z, d, x)| {
                let out = if receiver { x } else { d };
                c64::new(0.0, w) * d * out / c64::new(o * o - w * w, 2.0 * z * o * w)
            })
            .sum()
    };
    println!("per third-octave band, dB against the coupled solution (bridge | receiver):");
    println!(
        "{:>6} | {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7}",
        "Hz", "vacuo", "roots", "foster", "vacuo", "roots", "foster"
    );
    let mut worst = [0.0f64; 6];
    for &fc in &centres {
        let fs = log_spaced(fc * 2f64.powf(-1.0 / 6.0), fc * 2f64.powf(1.0 / 6.0), 24);
        let exact: Vec<(c64, c64)> = fs
            .par_iter()
            .map(|&f| {
                let u = body.velocities(f, Some(&coupled_at(f)));
                let bridge: c64 = (0..n).map(|m| u[m] * body.drive[m]).sum();
                (bridge, body.at_receiver(&u))
            })
            .collect();
        let mut energy = [0.0f64; 8];
        for (&f, (bridge, receiver)) in fs.iter().zip(&exact) {
            let w = TAU * f;
            energy[0] += bridge.norm_sqr();
            energy[1] += receiver.norm_sqr();
            for (j, modes) in [&in_vacuo, &in_air, &foster].into_iter().enumerate() {
                energy[2 + j] += sum(modes, w, false).norm_sqr();
                energy[5 + j] += sum(modes, w, true).norm_sqr();
            }
        }
        let db = |a: f64, b: f64| 10.0 * (a / b).log10();
        let row: [f64; 6] = std::array::from_fn(|j| {
            if j < 3 {
                db(energy[2 + j], energy[0])
            } else {
                db(energy[5 + j - 3], energy[1])
            }
        });
        for (w, r) in worst.iter_mut().zip(&row) {
            *w = w.max(r.abs());
        }
        println!(
            "{fc:6.0} | {:+7.2} {:+7.2} {:+7.2} | {:+7.2} {:+7.2} {:+7.2}",
            row[0], row[1], row[2], row[3], row[4], row[5]
        );
    }
    println!(
        " worst | {:7.2} {:7.2} {:7.2} | {:7.2} {:7.2} {:7.2}",
        worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]
    );
}
