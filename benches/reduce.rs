//! The re-reduction the plugin runs when its "Instrument" controls change: the coarse mesh,
//! the body to the played 10 kHz, with and without the air, no validation modes (as
//! `plugin::redesign::options`), and a second design on the same box with the first's BEM
//! factorisations kept, as the plugin's thread keeps them. Seconds an iteration, so ten
//! samples each:
//! `cargo bench --bench reduce`. The paper mesh's stages, over a minute with the air, are timed
//! once by `cargo run --release --example reduce_stages -- paper`.

use criterion::{Criterion, criterion_group, criterion_main};
use erhu::modal::air::SweepCache;
use erhu::modal::reduce::{reduce, reduce_unless};
use erhu::model::MeshSize;
use erhu::model::design::Design;
use erhu::model::family::{Adjustments, Family};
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
    // A second design on the same box (the skin 20% tighter), the first's BEM kept.
    let tighter = Adjustments {
        skin_tension: 1.2,
        ..Adjustments::none(Family::Erhu, true)
    }
    .design()
    .expect("a tighter skin")
    .model(MeshSize::Coarse)
    .expect("the coarse erhu");
    let mut cache = SweepCache::default();
    reduce_unless(&model, &options(), &mut |_, _, _| {}, &|| false, &mut cache).expect("reduction");
    group.bench_function("coarse, with the air, the same box's BEM kept", |b| {
        b.iter(|| {
            reduce_unless(
                &tighter,
                &options(),
                &mut |_, _, _| {},
                &|| false,
                &mut cache,
            )
            .expect("reduction")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
