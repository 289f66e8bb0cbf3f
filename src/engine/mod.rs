//! The real-time engine: modal state advanced per sample with the bow-friction law.
//! The per-sample paths (`step`, `predict`/`commit`, `set_length`) do not allocate, lock or
//! do I/O; construction, the offline `render` driver and the dense eigen-check helpers do,
//! and so does the offline [`reference`] solver, which is validation only.

pub mod body;
pub mod bow;
pub mod coupled;
pub mod friction;
pub mod instrument;
pub mod intonation;
pub mod kishi;
pub mod modal_bank;
pub mod observe;
pub mod reference;
pub mod render;
pub mod segment;
pub mod simd;
