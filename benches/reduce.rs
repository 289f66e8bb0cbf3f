//! The re-reduction the plugin runs when its "Instrument" controls change: the coarse mesh,
//! the body to the played 10 kHz, with and without the air, no validation modes (as
//! `plugin::redesign::options`). Seconds an iteration, so ten samples each:
//! `cargo bench --bench reduce`. The paper mesh's stages, minutes with the air, are timed
//! once by `cargo run --release --example reduce_stages -- paper`.

use criterion::{Criterion, criterion_group, criterion_main};
use erhu::modal::reduce::reduce;
use erhu::model::MeshSize;
use erhu::model::design::Design;
use erhu::model::family::Family;
use erhu::plugin::redesign::options;

fn redesigned() -> erhu::model::ErhuModel {
    // A design the built-in asset is not: the erhu with its suppressor.
    let design: Design = Family::Erhu.design().expect("the erhu's design");
    design.model(MeshSize::Coarse).expect("the coarse erhu")
}

fn bench(c: &mut Criterion) {
    let model = redesigned();
    let mut group = c.benchmark_group("reduce");
    group.sample_size(10);
    group.bench_function("coarse, in vacuo", |b| {
        let opts = erhu::modal::reduce::ReduceOptions {
            air: None,
            ..options()
        };
        b.iter(|| reduce(&model, &opts, &mut |_, _, _| {}).expect("reduction"))
    });
    group.bench_function("coarse, with the air (the plugin's)", |b| {
        b.iter(|| reduce(&model, &options(), &mut |_, _, _| {}).expect("reduction"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
