//! The BEM offline: assembling the hypersingular matrix `W(k)` and factorising it, per
//! frequency, on spheres of growing size and on the erhu's skin-and-walls surface (coarse and
//! paper meshes), at 1 kHz. Assembly grows as the square of the triangles, the dense LU as the
//! cube of the unknowns; each case prints its sizes so the growth can be read off. Then the
//! band's operator on the erhu's coarse surface (its assemblies from 0 to 5 kHz, and `W` at
//! one frequency interpolated from them): what a sweep pays once, and at each frequency.
//! Beside each whole matrix, what the surface's mirrors leave: the representatives' columns
//! assembled, and the characters' blocks factorised.
//! Run with `cargo bench --bench radiation`.

use criterion::{Criterion, criterion_group, criterion_main};
use erhu::acoustics::{Air, BandOperator, Grid, LinearSpace, SymmetricLu, hypersingular, shapes};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::air_surface;
use std::hint::black_box;

fn cases() -> Vec<(String, Grid)> {
    let mut cases: Vec<(String, Grid)> = (2..=3)
        .map(|l| (format!("sphere level {l}"), shapes::sphere(0.1, l).unwrap()))
        .collect();
    for (name, size) in [
        ("erhu coarse", MeshSize::Coarse),
        ("erhu paper", MeshSize::Paper),
    ] {
        cases.push((name.into(), air_surface(&ErhuModel::paper(size)).unwrap()));
    }
    cases
}

fn radiation(c: &mut Criterion) {
    let k = erhu::acoustics::Air::default().wavenumber(1000.0);
    let mut g = c.benchmark_group("bem_1khz");
    g.sample_size(10);
    for (name, grid) in cases() {
        let space = LinearSpace::new(grid);
        eprintln!(
            "{name}: {} triangles, {} unknowns",
            space.grid().triangles().len(),
            space.dofs()
        );
        g.bench_function(format!("assemble {name}"), |b| {
            b.iter(|| black_box(hypersingular::assemble(&space, k)))
        });
        let w = hypersingular::assemble(&space, k);
        g.bench_function(format!("factorise {name}"), |b| {
            b.iter(|| black_box(w.partial_piv_lu()))
        });
        let symmetry = space.symmetry().clone();
        if symmetry.mirrors().is_empty() {
            continue;
        }
        eprintln!(
            "{name}: mirrors {:?}, blocks {:?}",
            symmetry.mirrors(),
            symmetry.block_sizes()
        );
        let reps = symmetry.representatives();
        g.bench_function(format!("assemble the mirrors' columns {name}"), |b| {
            b.iter(|| {
                black_box(hypersingular::assemble_columns_many(
                    &space,
                    &[k],
                    &reps,
                    &|| false,
                    &mut |_, _| {},
                ))
            })
        });
        let blocks = symmetry.fold_full(w.as_ref());
        g.bench_function(format!("factorise by blocks {name}"), |b| {
            b.iter(|| black_box(SymmetricLu::new(symmetry.clone(), &blocks)))
        });
    }
    g.finish();
}

fn band(c: &mut Criterion) {
    let air = Air::default();
    let space = LinearSpace::new(air_surface(&ErhuModel::paper(MeshSize::Coarse)).unwrap());
    let band = [0.0, air.wavenumber(5000.0)];
    eprintln!(
        "erhu coarse to 5 kHz: {} assemblies",
        BandOperator::points_for(&space, band)
    );
    let mut g = c.benchmark_group("bem_band_5khz");
    g.sample_size(10);
    g.bench_function("operator, erhu coarse", |b| {
        b.iter(|| black_box(BandOperator::new(&space, band, &|| false, &mut |_, _| {}).unwrap()))
    });
    let op = BandOperator::new(&space, band, &|| false, &mut |_, _| {}).unwrap();
    let k = air.wavenumber(1234.5);
    g.bench_function("interpolate at 1234.5 Hz, erhu coarse", |b| {
        b.iter(|| black_box(op.at(k).unwrap()))
    });
    g.bench_function("interpolate the blocks at 1234.5 Hz, erhu coarse", |b| {
        b.iter(|| black_box(op.folded(k).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, radiation, band);
criterion_main!(benches);
