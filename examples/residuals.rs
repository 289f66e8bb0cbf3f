//! Residual of the paper-mesh modes below a frequency, for a given Lanczos tolerance.
use erhu::fem::{Coupling, assemble};
use erhu::modal::analysis::modes_below;
use erhu::modal::lanczos::EigenOptions;
use erhu::model::{ErhuModel, MeshSize};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let tol: f64 = args.get(1).map_or(1e-7, |s| s.parse().unwrap());
    let fmax: f64 = args.get(2).map_or(2000.0, |s| s.parse().unwrap());
    let model = ErhuModel::paper(MeshSize::Paper);
    let sys = assemble(&model.mesh, Coupling::Eliminated).unwrap();
    let t = std::time::Instant::now();
    let par = if std::env::var("SEQ").is_ok() {
        faer::Par::Seq
    } else {
        faer::Par::rayon(0)
    };
    let slice: usize = args.get(3).map_or(80, |s| s.parse().unwrap());
    let block: usize = args.get(4).map_or(4, |s| s.parse().unwrap());
    let opts = EigenOptions {
        tolerance: tol,
        par,
        slice_size: slice,
        block_size: block,
        ..Default::default()
    };
    let m = modes_below(&sys, fmax, &opts, &mut |_, _| {}).unwrap();
    for i in 0..m.len() {
        if m.residuals[i] > 1e-6 {
            println!(
                "bad mode {i}: {:.3} Hz residual {:e}",
                m.frequency_hz(i),
                m.residuals[i]
            );
        }
    }
    let mut r = m.residuals.clone();
    r.sort_by(f64::total_cmp);
    println!(
        "{} modes in {:?}; residual median {:e}, max {:e}",
        m.len(),
        t.elapsed(),
        r[r.len() / 2],
        r[r.len() - 1]
    );
}
