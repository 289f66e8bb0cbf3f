//! The sparse eigen-solver against a dense reference, sweeping its options.
//!
//! A small beam-and-shell structure (a tensioned plate with a stiff post, tied at a node) is
//! solved densely (`M = L Lᵀ`, eig of `L⁻¹ K L⁻ᵀ`) and by the sliced Lanczos with several
//! block and slice sizes, on both coupling routes. Every dense eigenvalue below the cutoff
//! must be found once, to 1e-9 relative: the solver's residual gate (1e-7 in the strict
//! K-space measure) bounds the eigenvalue error far below that for well-separated modes, and
//! multiple eigenvalues (the square plate has them) must come out with full multiplicity.

use erhu::fem::meshgen::{NodePool, beam_line, quad_patch};
use erhu::fem::{BeamSection, Coupling, Mesh, ShellSection, Support, assemble};
use erhu::modal::analysis::modes_below;
use erhu::modal::lanczos::EigenOptions;
use faer::{Mat, Side};
use nalgebra::Vector3;

fn structure() -> Mesh {
    let mut mesh = Mesh::default();
    let plate = mesh.part("plate");
    let post = mesh.part("post");
    let skin = mesh.add_shell_section(ShellSection {
        youngs_modulus: 2e9,
        poisson_ratio: 0.35,
        density: 700.0,
        thickness: 0.8e-3,
        tension: 1176.0,
    });
    let rod = mesh.add_beam_section(BeamSection {
        tension: 0.0,
        ..BeamSection::circular(4e-3, 12e9, 0.35, 1000.0)
    });
    let mut shells = NodePool::default();
    let mut beams = NodePool::default();
    let a = 0.06;
    let grid = quad_patch(
        &mut mesh,
        &mut shells,
        [
            Vector3::zeros(),
            Vector3::new(a, 0.0, 0.0),
            Vector3::new(a, a, 0.0),
            Vector3::new(0.0, a, 0.0),
        ],
        8,
        8,
        skin,
        plate,
    );
    for (i, row) in grid.iter().enumerate() {
        for (j, &n) in row.iter().enumerate() {
            if i == 0 || j == 0 || i == 8 || j == 8 {
                mesh.supports.push(Support::clamped(n));
            }
        }
    }
    // A post standing on the plate at an off-centre node, tied to it (eq. 13).
    let foot = grid[3][4];
    let p = mesh.position(foot);
    let nodes = beam_line(
        &mut mesh,
        &mut beams,
        p,
        p + Vector3::new(0.0, 0.0, 0.03),
        4,
        rod,
        Vector3::x(),
        post,
    );
    mesh.ties.push([nodes[0], foot]);
    mesh
}

/// Dense generalized eigenvalues of the eliminated system.
fn dense_eigenvalues(mesh: &Mesh) -> Vec<f64> {
    let sys = assemble(mesh, Coupling::Eliminated).unwrap();
    let k = sys.stiffness.to_dense();
    let m = sys.mass.to_dense();
    let l = m.llt(Side::Lower).expect("M is positive definite");
    let n = k.nrows();
    // C = L⁻¹ K L⁻ᵀ.
    let linv_tri = faer::linalg::triangular_inverse::invert_lower_triangular;
    let mut li = Mat::<f64>::zeros(n, n);
    linv_tri(li.as_mut(), l.L(), faer::Par::Seq);
    let c = &li * &k * li.transpose();
    let mut ev = c.self_adjoint_eigenvalues(Side::Lower).unwrap();
    ev.sort_by(f64::total_cmp);
    ev
}

#[test]
fn sliced_lanczos_finds_every_dense_eigenvalue() {
    let mesh = structure();
    let dense = dense_eigenvalues(&mesh);
    let max_hz = 25_000.0;
    let upper = (std::f64::consts::TAU * max_hz).powi(2);
    let want: Vec<f64> = dense.iter().copied().filter(|&l| l <= upper).collect();
    assert!(want.len() > 30, "{} modes below {max_hz} Hz", want.len());
    for coupling in [Coupling::Eliminated, Coupling::Lagrange] {
        let sys = assemble(&mesh, coupling).unwrap();
        for block_size in [1, 2, 4, 6] {
            for slice_size in [5, 20, 80] {
                let opts = EigenOptions {
                    block_size,
                    slice_size,
                    ..Default::default()
                };
                let m = modes_below(&sys, max_hz, &opts, &mut |_, _| {}).unwrap_or_else(|e| {
                    panic!("{coupling:?} bs {block_size} slice {slice_size}: {e}")
                });
                let label = format!("{coupling:?}, block {block_size}, slice {slice_size}");
                assert_eq!(m.len(), want.len(), "{label}: mode count");
                for (i, (&got, &exp)) in m.eigenvalues.iter().zip(&want).enumerate() {
                    assert!(
                        (got - exp).abs() <= 1e-9 * exp,
                        "{label}: mode {i}: {got} vs dense {exp}"
                    );
                }
                assert!(
                    m.max_residual() < 1e-7,
                    "{label}: residual {:e}",
                    m.max_residual()
                );
            }
        }
    }
}
