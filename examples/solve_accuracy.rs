//! Accuracy of the shift-inverted solve (K - σM) x = b on the paper mesh, for several shifts.
use erhu::fem::{Coupling, assemble};
use erhu::modal::shift_invert::{LdltShiftInvert, ShiftInvert};
use erhu::model::{ErhuModel, MeshSize};
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, Mat, Par};

fn main() {
    let model = ErhuModel::paper(MeshSize::Paper);
    let sys = assemble(&model.mesh, Coupling::Eliminated).unwrap();
    let (k, m) = (&sys.stiffness, &sys.mass);
    let n = k.nrows();
    let mut op = LdltShiftInvert::new(k, m, Par::Seq).unwrap();
    for f in [0.0f64, 500.0, 2500.0, 8000.0] {
        let sigma = (std::f64::consts::TAU * f).powi(2);
        let neg = op.factor(sigma).unwrap();
        let b = Mat::<f64>::from_fn(n, 1, |i, _| ((i * 7919) % 1000) as f64 / 1000.0 - 0.5);
        // b in the range of M, as the Lanczos right-hand sides are.
        let mut mb = Mat::<f64>::zeros(n, 1);
        sparse_dense_matmul(
            mb.as_mut(),
            Accum::Replace,
            m.as_ref(),
            b.as_ref(),
            1.0,
            Par::Seq,
        );
        let mut x = mb.clone();
        op.solve_in_place(x.as_mut());
        let mut ax = Mat::<f64>::zeros(n, 1);
        sparse_dense_matmul(
            ax.as_mut(),
            Accum::Replace,
            k.as_ref(),
            x.as_ref(),
            1.0,
            Par::Seq,
        );
        sparse_dense_matmul(
            ax.as_mut(),
            Accum::Add,
            m.as_ref(),
            x.as_ref(),
            -sigma,
            Par::Seq,
        );
        let rel = (&ax - &mb).norm_l2() / mb.norm_l2();
        println!("f = {f:>6} Hz: below {neg:?}, relative residual of the solve {rel:e}");
    }
}
