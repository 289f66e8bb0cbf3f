//! The body in air's modes at low frequency, on the coarse body: the bridge's point mobility
//! and the transfer to the receiving point from the real modes in air (each with its
//! residue, the load's change with frequency in its modal mass), from the in-vacuo modes,
//! and from the coupled solution (the in-vacuo modes with the BEM's load at each frequency),
//! and the static compliance each modal sum stands for. At low frequency the open tube lets
//! the air move freely, so the coupled solution is the in-vacuo one; the modes in air are
//! more compliant, and so too loud, by what their residues sum to beyond it.
//! `cargo run --release --example air_static_excess`

use erhu::acoustics::Air;
use erhu::modal::air::{AirGrid, AirSweep, BodyInAir, air_modes};
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize};
use faer::c64;
use std::f64::consts::TAU;

/// One mode: angular frequency, damping ratio, its shape at the bridge and at the receiver.
type Mode = (f64, f64, f64, f64);

fn main() {
    let model = ErhuModel::paper(MeshSize::Coarse);
    let body = BodyInAir::new(
        &model,
        10_000.0,
        DampingPreset::Default,
        Air::default(),
        AirGrid::Structural,
    )
    .expect("the body in air");
    let sweep = AirSweep::new(&body, 80.0, 5000.0, 40, &mut |_, _| {}).expect("the sweep");
    let roots = air_modes(&body, &sweep).expect("the modes in air");
    let n = body.len();
    let vacuo = |i: usize| (body.omega[i], body.zeta[i], body.drive[i], body.receiver[i]);
    let mut in_air: Vec<Mode> = (0..roots.below).map(vacuo).collect();
    in_air.extend(
        roots
            .modes
            .iter()
            .map(|m| (m.omega, m.zeta(), m.at(&body.drive), m.at(&body.receiver))),
    );
    in_air.extend((roots.above..n).map(vacuo));
    let in_vacuo: Vec<Mode> = (0..n).map(vacuo).collect();
    let statics = |modes: &[Mode]| -> (f64, f64) {
        modes.iter().fold((0.0, 0.0), |(b, r), (o, _, d, x)| {
            (b + d * d / (o * o), r + d * x / (o * o))
        })
    };
    let (air_bridge, air_receiver) = statics(&in_air);
    let (vac_bridge, vac_receiver) = statics(&in_vacuo);
    println!(
        "{} modes below the band, {} in it (in air), in vacuo from mode {} of {n}",
        roots.below,
        roots.modes.len(),
        roots.above
    );
    println!(
        "static compliance at the bridge: in air {air_bridge:.4e}, in vacuo {vac_bridge:.4e} m/N (ratio {:.3})",
        air_bridge / vac_bridge
    );
    println!(
        "static transfer to the receiver: in air {air_receiver:.4e}, in vacuo {vac_receiver:.4e} m/N (ratio {:.3})",
        air_receiver / vac_receiver
    );
    let mut largest: Vec<&Mode> = in_air.iter().collect();
    largest.sort_by(|a, b| (b.2 * b.2 / (b.0 * b.0)).total_cmp(&(a.2 * a.2 / (a.0 * a.0))));
    for (o, _, d, _) in largest.iter().take(3) {
        println!(
            "  a mode in air at {:7.1} Hz holds {:.1}% of the bridge's static compliance in air",
            o / TAU,
            100.0 * d * d / (o * o) / air_bridge
        );
    }
    println!("dB against the coupled solution:");
    println!(
        "{:>6} | {:>14} {:>14} | {:>14} {:>14}",
        "Hz", "bridge, in air", "in vacuo", "receiver, air", "in vacuo"
    );
    for f in [
        60.0, 100.0, 160.0, 250.0, 320.0, 400.0, 450.0, 500.0, 600.0, 800.0, 1000.0,
    ] {
        let w = TAU * f;
        let load = body.load(f, &[]).expect("the load");
        let u = body.velocities(f, Some(&load));
        let exact: c64 = (0..n).map(|m| u[m] * body.drive[m]).sum();
        let exact_receiver = body.at_receiver(&u);
        let sum = |modes: &[Mode], at_receiver: bool| -> c64 {
            modes
                .iter()
                .map(|&(o, z, d, x)| {
                    let out = if at_receiver { x } else { d };
                    c64::new(0.0, w) * d * out / c64::new(o * o - w * w, 2.0 * z * o * w)
                })
                .sum()
        };
        let db = |a: c64, b: c64| 20.0 * (a.norm() / b.norm()).log10();
        println!(
            "{f:6.0} | {:+14.2} {:+14.2} | {:+14.2} {:+14.2}",
            db(sum(&in_air, false), exact),
            db(sum(&in_vacuo, false), exact),
            db(sum(&in_air, true), exact_receiver),
            db(sum(&in_vacuo, true), exact_receiver)
        );
    }
}
