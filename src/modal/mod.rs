//! Modal analysis: the sparse generalized eigen-solver, mode classification and damping,
//! and the reduced asset the run-time engine loads.

pub mod air;
pub mod air_body;
pub mod air_states;
pub mod analysis;
pub mod asset;
pub mod compact;
pub mod dense;
pub mod foster;
pub mod lanczos;
pub mod multipole;
pub mod preset;
pub mod reduce;
pub mod report;
pub mod shadow;
pub mod shift_invert;
