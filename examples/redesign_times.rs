//! Times the plugin's re-reduction (its options: the body to 10 kHz, the air, no validation
//! modes) of the erhu with its suppressor, fresh, and then of the same box with the skin 20%
//! tighter, the first's BEM kept, as the plugin's background thread does.
//! `cargo run --release --example redesign_times`

use erhu::modal::air::SweepCache;
use erhu::modal::reduce::reduce_unless;
use erhu::model::MeshSize;
use erhu::model::family::{Adjustments, Family};
use erhu::plugin::redesign::options;
use std::time::Instant;

fn main() {
    let model = |adj: Adjustments| {
        adj.design()
            .expect("a design")
            .model(MeshSize::Coarse)
            .expect("the coarse mesh")
    };
    let erhu = Adjustments::none(Family::Erhu, true);
    let tighter = Adjustments {
        skin_tension: 1.2,
        ..erhu
    };
    let mut cache = SweepCache::default();
    for (name, adj) in [("fresh box", erhu), ("same box, skin 20% tighter", tighter)] {
        let m = model(adj);
        let t0 = Instant::now();
        let mut stages = Vec::new();
        reduce_unless(
            &m,
            &options(),
            &mut |stage, _, _| {
                if stages.last().map(|(s, _)| *s) != Some(stage) {
                    stages.push((stage, t0.elapsed().as_secs_f64()));
                }
            },
            &|| false,
            &mut cache,
        )
        .expect("reduced");
        let total = t0.elapsed().as_secs_f64();
        let starts: Vec<String> = stages
            .iter()
            .map(|(stage, at)| format!("{stage:?} from {at:.2} s"))
            .collect();
        println!("{name}: {total:.2} s ({})", starts.join(", "));
    }
}
