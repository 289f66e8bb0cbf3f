//! The finite-element method: elements, sparse assembly, supports, coupling, damping.
//! Generic: it knows beams and shells, not erhus.

pub mod assembly;
pub mod beam;
pub mod damping;
pub mod dofs;
pub mod export;
pub mod mesh;
pub mod meshgen;
pub mod shell;

pub use assembly::{AssemblyError, Sparse, System, assemble};
pub use beam::BeamSection;
pub use damping::Damping;
pub use dofs::{Coupling, DofMap};
pub use mesh::{BeamElement, Mesh, NodeId, PadElement, ShellElement, Support};
pub use shell::ShellSection;
