//! Builds the coarse or paper asset with the air and prints what it holds: per mode the
//! frequency in vacuo and in air, the damping, the air's share and the field's misfit.
//! `cargo run --release --example air_asset -- coarse|paper|FILE.asset` (a file: what an
//! asset already built holds).

use erhu::modal::asset::ModalAsset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use std::time::Instant;

fn main() {
    let size = match std::env::args().nth(1).as_deref() {
        Some("paper") => MeshSize::Paper,
        _ => MeshSize::Coarse,
    };
    let file = std::env::args().nth(1).filter(|a| a.ends_with(".asset"));
    let asset = match file {
        Some(path) => ModalAsset::load(std::path::Path::new(&path)).expect("the asset"),
        None => {
            let model = ErhuModel::paper(size);
            let t0 = Instant::now();
            let asset = reduce(&model, &ReduceOptions::default(), &mut |s, d, t| {
                if d % 10 == 0 {
                    eprintln!("{s:?} {d}/{t:?} {:.1} s", t0.elapsed().as_secs_f64());
                }
            })
            .expect("reduction");
            eprintln!("reduced in {:.1} s", t0.elapsed().as_secs_f64());
            asset
        }
    };
    let air = asset.air.as_ref().expect("air");
    let tau = std::f64::consts::TAU;
    println!("centre {:?} radius {}", air.centre, air.radius);
    for k in 0..air.body.omega.len().min(400) {
        println!(
            "{k:3} {:8.1} Hz zeta {:.4} rad {:.2e} air {:.3} {:>10} L{:2} misfit {:.1e}",
            air.body.omega[k] / tau,
            air.body.damping_default[k],
            air.radiation_damping[k],
            air.air_share[k],
            air.body.dominant[k],
            air.fields[k].degree,
            air.fit_error[k]
        );
    }
    let r = &air.body.residual_flexibility;
    let d = (r.len() as f64).sqrt() as usize;
    let diag: Vec<f64> = (0..d).map(|i| r[i * d + i]).collect();
    println!(
        "residual diag min {:e} max {:e}",
        diag.iter().cloned().fold(f64::INFINITY, f64::min),
        diag.iter().cloned().fold(0.0, f64::max)
    );
}
