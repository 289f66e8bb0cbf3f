//! The body's modes in air for two box depths: the air-dominated ones, with their share.
//! `cargo run --release --example box_depth_air -- [ratio]`
use erhu::model::MeshSize;
use erhu::model::family::{Adjustments, Family};
use erhu::modal::reduce::reduce;
use erhu::plugin::redesign::options;

fn main() {
    let ratio: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1.25);
    for depth in [1.0, ratio] {
        let adj = Adjustments { box_depth: depth, ..Adjustments::none(Family::Erhu, false) };
        let design = adj.design().unwrap();
        let model = design.model(MeshSize::Coarse).unwrap();
        let asset = reduce(&model, &options(), &mut |_, _, _| {}).unwrap();
        let air = asset.air().unwrap();
        println!("box depth x{depth} ({:.3} m)", design.dimensions.box_depth);
        for k in 0..air.body.omega.len() {
            let f = air.body.omega[k] / std::f64::consts::TAU;
            if f > 5000.0 { break; }
            if air.air_share[k] > 0.05 {
                println!("  {f:8.1} Hz air {:.3} {:>10} zeta {:.4}", air.air_share[k], air.body.dominant[k], air.body.damping_default[k]);
            }
        }
    }
}
