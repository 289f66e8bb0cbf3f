//! How well the sweep's factorisations would serve each mode's field solve: `W(k) μ = b` at
//! the frequency midway (in log) between two of the sweep's 40, preconditioned by the LU of
//! `W` at the nearer one. Preconditioned Richardson steps, `μ += LU⁻¹ (b − W μ)`, measure
//! `I − W LU⁻¹`'s contraction: the steps to a relative residual of 1e-12 and the error
//! against the direct LU, for every third interval, each with a mode that moves the surface.
//! A Krylov method (GMRES) would take fewer steps and converge where Richardson does not.
//! `cargo run --release --example field_iterative -- [coarse|paper]`

use erhu::acoustics::{Air, BandOperator};
use erhu::modal::air::{AirGrid, BodyInAir, log_spaced};
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize};
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};
use std::time::Instant;

fn main() {
    let size = match std::env::args().nth(1).as_deref() {
        Some("paper") => MeshSize::Paper,
        _ => MeshSize::Coarse,
    };
    let model = ErhuModel::paper(size);
    let air = Air::default();
    let body = BodyInAir::new(
        &model,
        5000.0,
        DampingPreset::Default,
        air,
        AirGrid::Structural,
    )
    .expect("the body in air");
    let space = &body.space;
    let grid = space.grid();
    let op = BandOperator::new(
        space,
        [0.0, air.wavenumber(5000.0)],
        &|| false,
        &mut |_, _| {},
    )
    .expect("the band's operator");
    // Each mode's normal-velocity load, as `ModalLoad` builds it.
    let load = |m: usize| {
        let mut b = Mat::<c64>::zeros(space.dofs(), 1);
        for (t, tri) in grid.triangles().iter().enumerate() {
            let vn = tri.nodes.map(|n| body.shapes[m][n].dot(&tri.normal));
            for (i, d) in space.triangle_dofs(t).iter().enumerate() {
                if let Some(d) = d {
                    b[(*d, 0)].re -= (vn[0] + vn[1] + vn[2] + vn[i]) * tri.area / 12.0;
                }
            }
        }
        b
    };
    let loads: Vec<Mat<c64>> = (0..body.len()).map(load).collect();
    let loudest = loads.iter().map(|b| b.norm_l2()).fold(0.0, f64::max);
    let moving: Vec<usize> = (0..body.len())
        .filter(|&m| loads[m].norm_l2() > 1e-3 * loudest)
        .collect();
    println!(
        "{} unknowns. f (Hz), the sweep's nearer f, Richardson steps, residual, error, s a step, s an LU",
        space.dofs()
    );
    let sweep = log_spaced(80.0, 5000.0, 40);
    for (i, w) in sweep.windows(2).enumerate().step_by(3) {
        let f = (w[0] * w[1]).sqrt();
        let w_f = op.at(air.wavenumber(f)).expect("in the band");
        let t = Instant::now();
        let direct_lu = w_f.partial_piv_lu();
        let lu_time = t.elapsed().as_secs_f64();
        let nearest = op
            .at(air.wavenumber(w[0]))
            .expect("in the band")
            .partial_piv_lu();
        let b = &loads[moving[(i * 7) % moving.len()]];
        let direct = direct_lu.solve(b);
        let mut mu = Mat::<c64>::zeros(space.dofs(), 1);
        let (mut steps, mut residual) = (0, 1.0);
        let t = Instant::now();
        while steps < 200 {
            let r = b - &w_f * &mu;
            residual = r.norm_l2() / b.norm_l2();
            if residual < 1e-12 || !residual.is_finite() || residual > 1e6 {
                break;
            }
            mu += nearest.solve(&r);
            steps += 1;
        }
        let step_time = t.elapsed().as_secs_f64() / steps.max(1) as f64;
        let error = (&mu - &direct).norm_l2() / direct.norm_l2();
        println!(
            "{f:8.1} {:8.1} {steps:4} {residual:8.1e} {error:8.1e} {step_time:.4} {lu_time:.4}",
            w[0]
        );
    }
}
