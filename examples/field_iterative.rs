//! How well the sweep's factorisations would serve each mode's field solve: `W(k) μ = b` at
//! the frequency midway (in log) between two of the sweep's 40, preconditioned by the LU of
//! `W` at the nearer one, against the direct LU, for every third interval, each with a mode
//! that moves the surface. Two solvers: preconditioned Richardson steps, `μ += LU⁻¹ (b − W
//! μ)`, whose count measures `I − W LU⁻¹`'s contraction, and faer's BiCGSTAB with the LU as
//! its right preconditioner; each to a relative residual of 1e-12.
//! `cargo run --release --example field_iterative -- [coarse|paper]`

use erhu::acoustics::{Air, BandOperator, NearbyPreconditioner, velocity_loads};
use erhu::modal::air::{AirGrid, BodyInAir, log_spaced};
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::matrix_free::bicgstab::{BicgParams, bicgstab, bicgstab_scratch};
use faer::matrix_free::{IdentityPrecond, InitialGuessStatus};
use faer::{Mat, Par, c64};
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
    let n = space.dofs();
    let op = BandOperator::new(
        space,
        [0.0, air.wavenumber(5000.0)],
        &|| false,
        &mut |_, _| {},
    )
    .expect("the band's operator");
    let all = velocity_loads(space, &body.shapes).expect("the modes' loads");
    let loads: Vec<Mat<c64>> = (0..body.len())
        .map(|m| all.subcols(m, 1).to_owned())
        .collect();
    let loudest = loads.iter().map(|b| b.norm_l2()).fold(0.0, f64::max);
    let moving: Vec<usize> = (0..body.len())
        .filter(|&m| loads[m].norm_l2() > 1e-3 * loudest)
        .collect();
    println!("{n} unknowns; the LU's time, then for each solver its steps, residual, error");
    println!("f (Hz), nearer sweep f | LU (s) | Richardson | BiCGSTAB (s)");
    let sweep = log_spaced(80.0, 5000.0, 40);
    for (i, w) in sweep.windows(2).enumerate().step_by(3) {
        let f = (w[0] * w[1]).sqrt();
        let w_f = op.at(air.wavenumber(f)).expect("in the band");
        let t = Instant::now();
        let direct = w_f.partial_piv_lu();
        let lu_time = t.elapsed().as_secs_f64();
        let nearest_lu = op
            .at(air.wavenumber(w[0]))
            .expect("in the band")
            .partial_piv_lu();
        let nearest = NearbyPreconditioner(&nearest_lu);
        let b = &loads[moving[(i * 7) % moving.len()]];
        let exact = direct.solve(b);
        let error = |x: &Mat<c64>| (x - &exact).norm_l2() / exact.norm_l2();
        let mut mu = Mat::<c64>::zeros(n, 1);
        let (mut steps, mut residual) = (0, 1.0);
        while steps < 200 {
            let r = b - &w_f * &mu;
            residual = r.norm_l2() / b.norm_l2();
            if residual < 1e-12 || !residual.is_finite() || residual > 1e6 {
                break;
            }
            mu += nearest_lu.solve(&r);
            steps += 1;
        }
        // faer 0.24's `InitialGuessStatus::Zero` leaves the first residual uninitialised:
        // start from an explicit zero instead.
        let mut x = Mat::<c64>::zeros(n, 1);
        let identity = IdentityPrecond { dim: n };
        let params = BicgParams {
            initial_guess: InitialGuessStatus::MaybeNonZero,
            rel_tolerance: 1e-12,
            max_iters: 200,
            ..Default::default()
        };
        let scratch = bicgstab_scratch(&identity, &nearest, &w_f, 1, Par::Seq);
        let t = Instant::now();
        let info = bicgstab(
            x.as_mut(),
            &identity,
            &nearest,
            &w_f,
            b.as_ref(),
            params,
            |_| {},
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        let krylov_time = t.elapsed().as_secs_f64();
        let krylov = match info {
            Ok(info) => format!(
                "{:3} {:.1e} {:.1e} ({krylov_time:.4})",
                info.iter_count,
                info.rel_residual,
                error(&x)
            ),
            Err(e) => format!("failed: {e:?}"),
        };
        println!(
            "{f:8.1} {:8.1} | {lu_time:.4} | {steps:3} {residual:.1e} {:.1e} | {krylov}",
            w[0],
            error(&mu)
        );
    }
}
