//! Times each stage of a reduction with the air, as the plugin's re-design runs it (the
//! body to 10 kHz unless told) or on the paper mesh:
//! `cargo run --release --example reduce_stages -- coarse|paper [max_hz]`
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use std::time::Instant;

fn main() {
    let size = match std::env::args().nth(1).as_deref() {
        Some("paper") => MeshSize::Paper,
        _ => MeshSize::Coarse,
    };
    let max: f64 = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000.0);
    let t0 = Instant::now();
    let model = ErhuModel::paper(size);
    eprintln!("model {:.2} s", t0.elapsed().as_secs_f64());
    let mut last = None;
    let opts = ReduceOptions {
        max_freq_hz: max,
        ..Default::default()
    };
    let asset = reduce(&model, &opts, &mut |s, d, t| {
        if last != Some(s) {
            eprintln!(
                "{s:?} starts at {:.2} s (total {t:?})",
                t0.elapsed().as_secs_f64()
            );
            last = Some(s);
        }
        if d == 1 || t == Some(d) {
            eprintln!("  {s:?} {d}/{t:?} at {:.2} s", t0.elapsed().as_secs_f64());
        }
    })
    .expect("reduction");
    eprintln!(
        "done {:.2} s: {} modes",
        t0.elapsed().as_secs_f64(),
        asset.body.omega.len()
    );
}
