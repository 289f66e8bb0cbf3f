//! The body's modes in air below 2 kHz whose air share passes 2%, at each box depth asked
//! (ratios to the erhu's): `cargo run --release --example box_depth_air -- 0.9 1 1.1`
use erhu::modal::reduce::reduce;
use erhu::model::MeshSize;
use erhu::model::family::{Adjustments, Family};
use erhu::plugin::redesign::options;

fn main() {
    let ratios: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    for depth in ratios {
        let adj = Adjustments {
            box_depth: depth,
            ..Adjustments::none(Family::Erhu, false)
        };
        let design = adj.design().unwrap();
        let model = design.model(MeshSize::Coarse).unwrap();
        let asset = reduce(&model, &options(), &mut |_, _, _| {}).unwrap();
        let air = asset.air().unwrap();
        println!("box depth x{depth} ({:.3} m)", design.dimensions.box_depth);
        for k in 0..air.body.omega.len() {
            let f = air.body.omega[k] / std::f64::consts::TAU;
            if f > 5000.0 {
                break;
            }
            if f < 2000.0 && air.air_share[k] > 0.02 {
                println!(
                    "  {f:8.1} Hz air {:.3} {:>10} zeta {:.4}",
                    air.air_share[k], air.body.dominant[k], air.body.damping_default[k]
                );
            }
        }
    }
}
