//! The air: the radiated sound field of a thin vibrating obstacle by the boundary-element
//! method of the paper's eqs. 2-4 (the normally differentiated Kirchhoff-Huygens formula).
//! Generic: it knows triangulated surfaces, not erhus.
//!
//! The pieces are separate, as in BEM libraries: a [`Grid`] (the oriented surface), a
//! [`LinearSpace`] on it (the jump of the potential), the [`hypersingular`] operator assembled
//! through Maue's identity, the [`double_layer`] potential that carries the jump into the air,
//! the [`Radiation`] problem that solves one frequency, and the [`BandOperator`] that gives the
//! operator at every frequency of a band from a few assemblies. A surface with mirror
//! symmetries solves block by block ([`Symmetry`]).

pub mod air;
pub mod band;
pub mod double_layer;
pub mod grid;
pub mod hypersingular;
pub mod kernel;
pub mod modal_load;
pub mod node_map;
pub mod potential_integrals;
pub mod quadrature;
pub mod radiation;
pub mod resonance;
pub mod shapes;
pub mod space;
pub mod symmetry;
pub mod tube;

pub use air::Air;
pub use band::{BandError, BandOperator};
pub use grid::{Grid, GridError, Triangle};
pub use modal_load::{ModalLoad, NodalShapes, velocity_loads};
pub use node_map::{NodeMap, OffSurface};
pub use radiation::{
    DecayingRadiation, Factor, Jump, NearbyPreconditioner, Radiation, RadiationError,
};
pub use space::LinearSpace;
pub use symmetry::{SymmetricLu, Symmetry};
pub use tube::{OpenTube, Resonance, Resonances};
