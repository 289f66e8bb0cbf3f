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
