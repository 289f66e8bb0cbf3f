//! Assembles the BEM matrix of the erhu's paper-mesh surface once at 1 kHz: a target for a
//! profiler (`valgrind --tool=callgrind`, `perf record`).

use erhu::acoustics::{Air, LinearSpace, hypersingular};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::air_surface;

fn main() {
    let size = if std::env::args().any(|a| a == "--coarse") {
        MeshSize::Coarse
    } else {
        MeshSize::Paper
    };
    let space = LinearSpace::new(air_surface(&ErhuModel::paper(size)).expect("the erhu's surface"));
    let k = Air::default().wavenumber(1000.0);
    let start = std::time::Instant::now();
    let w = hypersingular::assemble(&space, k);
    eprintln!(
        "{} triangles, {} unknowns: assembled in {:.2} s (W[0,0] = {})",
        space.grid().triangles().len(),
        space.dofs(),
        start.elapsed().as_secs_f64(),
        w[(0, 0)]
    );
}
