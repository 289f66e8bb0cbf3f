//! Which of the plugin's controls keep the air's surface, so a kept BEM serves them:
//! `cargo run --release --example sweep_cache_hits`
use erhu::acoustics::Air;
use erhu::modal::air::{AirGrid, AirSweep, BodyInAir, SweepCache};
use erhu::modal::preset::DampingPreset;
use erhu::model::MeshSize;
use erhu::model::family::{Adjustments, Family};

fn main() {
    let erhu = Adjustments::none(Family::Erhu, false);
    let body = |adj: Adjustments| {
        let model = adj.design().unwrap().model(MeshSize::Coarse).unwrap();
        BodyInAir::new(
            &model,
            2000.0,
            DampingPreset::Default,
            Air::default(),
            AirGrid::Structural,
        )
        .unwrap()
    };
    let cases = [
        (
            "skin tension",
            Adjustments {
                skin_tension: 1.2,
                ..erhu
            },
        ),
        (
            "skin thickness",
            Adjustments {
                skin_thickness: 1.2,
                ..erhu
            },
        ),
        (
            "string tension",
            Adjustments {
                string_tension: 1.2,
                ..erhu
            },
        ),
        (
            "qianjin",
            Adjustments {
                qianjin: 0.95,
                ..erhu
            },
        ),
        (
            "suppressor on",
            Adjustments {
                suppressor: true,
                ..erhu
            },
        ),
        (
            "box depth",
            Adjustments {
                box_depth: 1.1,
                ..erhu
            },
        ),
    ];
    let sweep = |body: &BodyInAir, cache: &mut SweepCache| {
        AirSweep::new_unless(body, 300.0, 600.0, 4, &mut |_, _| {}, &|| false, cache).unwrap();
    };
    for (name, adj) in cases {
        let mut cache = SweepCache::default();
        sweep(&body(erhu), &mut cache);
        sweep(&body(adj), &mut cache);
        println!(
            "{name}: {} of the erhu's 4 factorisations reused",
            cache.hits()
        );
    }
}
