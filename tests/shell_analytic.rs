//! Shell element against closed-form plate and membrane solutions, with mesh convergence.
//!
//! The simply supported square plate with tension `T` has the exact (Kirchhoff) modes
//! `ω² ρh = T k² + D k⁴`, `k² = π² (m² + n²) / a²`. With `T = 0` it is the plate; with a
//! thin skin under the paper's `T_H` the tension dominates and it is the membrane. The
//! Mindlin (MITC4) element differs from Kirchhoff by O(k²h²) ≈ 1e-3 here (shear and rotary
//! inertia), inside the stated 2% but enough to blur an error ratio against Kirchhoff, so
//! the convergence rate is measured on successive differences: bilinear w converges as h²,
//! so `(f8 - f16) / (f16 - f32)` is about four (we require at least three).

mod common;

use common::{modes, rel};
use erhu::fem::meshgen::{NodePool, quad_patch};
use erhu::fem::{Coupling, Mesh, ShellSection, Support};
use nalgebra::Vector3;
use std::f64::consts::PI;

const SIDE: f64 = 0.08;

fn plate_mesh(n: usize, section: ShellSection) -> Mesh {
    let mut mesh = Mesh::default();
    let part = mesh.part("plate");
    let sec = mesh.add_shell_section(section);
    let mut pool = NodePool::default();
    // Tilted out of every coordinate plane so the frame transforms take part.
    let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.4, 0.7);
    let corners = [(0.0, 0.0), (SIDE, 0.0), (SIDE, SIDE), (0.0, SIDE)]
        .map(|(x, y)| rot * Vector3::new(x, y, 0.0));
    let grid = quad_patch(&mut mesh, &mut pool, corners, n, n, sec, part);
    for (i, row) in grid.iter().enumerate() {
        for (j, &node) in row.iter().enumerate() {
            if i == 0 || j == 0 || i == n || j == n {
                // Simply supported edge: all translations held (the in-plane ones only
                // remove membrane rigid motions), rotations free.
                mesh.supports.push(Support::pinned(node));
            }
        }
    }
    mesh
}

fn exact(sec: &ShellSection, m: usize, n: usize) -> f64 {
    let k2 = PI * PI * ((m * m + n * n) as f64) / (SIDE * SIDE);
    ((sec.tension * k2 + sec.flexural_rigidity() * k2 * k2) / sec.areal_density()).sqrt()
        / (2.0 * PI)
}

/// Frequencies of modes (1,1), (1,2), (2,1), (2,2) on an n×n mesh, and the exact values.
fn frequencies(sec: ShellSection, n: usize) -> ([f64; 4], [f64; 4]) {
    let max = exact(&sec, 2, 2) * 1.2;
    let (_s, m) = modes(&plate_mesh(n, sec), Coupling::Eliminated, max);
    assert!(m.max_residual() < 1e-8);
    let f = m.frequencies_hz();
    assert!(f.len() >= 4, "only {} modes below {max} Hz", f.len());
    (
        [f[0], f[1], f[2], f[3]],
        [
            exact(&sec, 1, 1),
            exact(&sec, 1, 2),
            exact(&sec, 2, 1),
            exact(&sec, 2, 2),
        ],
    )
}

fn check_convergence(sec: ShellSection, label: &str) {
    let (f8, _) = frequencies(sec, 8);
    let (f16, _) = frequencies(sec, 16);
    let (f32, want) = frequencies(sec, 32);
    for i in 0..4 {
        let err = rel(f32[i], want[i]);
        assert!(
            err < 0.02,
            "{label} mode {i}: {} Hz vs exact {} Hz ({err})",
            f32[i],
            want[i]
        );
        assert!(
            rel(f16[i], want[i]) < 0.02,
            "{label} mode {i} on 16x16: {} vs {}",
            f16[i],
            want[i]
        );
        let ratio = (f8[i] - f16[i]) / (f16[i] - f32[i]);
        assert!(
            ratio > 3.0,
            "{label} mode {i}: {} → {} → {} Hz converges at ratio {ratio}, not h²",
            f8[i],
            f16[i],
            f32[i]
        );
        // Conforming-in-energy elements converge from above.
        assert!(
            f8[i] > f16[i] && f16[i] > f32[i],
            "{label} mode {i} not monotone"
        );
    }
}

#[test]
fn simply_supported_plate_converges_to_kirchhoff() {
    // The soundbox's wood (table 2), 1 mm: span / thickness = 80.
    let sec = ShellSection {
        youngs_modulus: 12.4e9,
        poisson_ratio: 0.35,
        density: 1050.0,
        thickness: 1e-3,
        tension: 0.0,
    };
    check_convergence(sec, "plate");
}

#[test]
fn tensioned_skin_converges_to_the_membrane_with_stiffness() {
    // The python skin of table 2 under T_H = 1,176 N/m.
    let sec = ShellSection {
        youngs_modulus: 2e9,
        poisson_ratio: 0.35,
        density: 700.0,
        thickness: 0.8e-3,
        tension: 1176.0,
    };
    // Tension carries most of the (1,1) stiffness (about 80%): it is a membrane test.
    let k2 = 2.0 * PI * PI / (SIDE * SIDE);
    assert!(sec.tension * k2 > 3.0 * sec.flexural_rigidity() * k2 * k2);
    check_convergence(sec, "skin");
}
