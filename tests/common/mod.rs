//! Helpers shared by the physics tests.
#![allow(dead_code)]

use erhu::fem::{Coupling, Mesh, System, assemble};
use erhu::modal::analysis::{Modes, modes_below};
use erhu::modal::lanczos::EigenOptions;

/// Assembles `mesh` and returns its modes below `max_hz`.
pub fn modes(mesh: &Mesh, coupling: Coupling, max_hz: f64) -> (System, Modes) {
    let system = assemble(mesh, coupling).expect("assembly");
    let modes =
        modes_below(&system, max_hz, &EigenOptions::default(), &mut |_, _| {}).expect("eigen");
    (system, modes)
}

/// Relative error of `got` against `want`.
pub fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// Share of mode `i`'s squared nodal amplitude on global DOF `k` (0..6) over all nodes.
pub fn dof_share(system: &System, modes: &Modes, i: usize, k: usize) -> f64 {
    let mut on_k = 0.0;
    let mut total = 0.0;
    for node in 0..system.dofs.node_count() {
        for kk in 0..6 {
            if let Some(e) = system.dofs.equation(node, kk) {
                let v = modes.shapes[(e, i)].powi(2);
                total += v;
                if kk == k {
                    on_k += v;
                }
            }
        }
    }
    on_k / total
}
