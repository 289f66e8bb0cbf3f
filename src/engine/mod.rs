//! The real-time engine: modal state advanced per sample with the bow-friction law.
//!
//! Everything here runs on, or is built for, the audio thread. The per-sample paths (`step`,
//! `set_length`, `set_bow`, `set_tension`) do not allocate, lock or do I/O; constructors do,
//! and are called off the audio thread. The engine reads the reduced [`ModalAsset`] and
//! knows nothing of the FEM that made it, of files, or of the CLI.
//!
//! [`ModalAsset`]: crate::modal::asset::ModalAsset

pub mod body;
pub mod bow;
pub mod coupled;
pub mod friction;
pub mod instrument;
pub mod intonation;
pub mod mapping;
pub mod microphone;
pub mod mode_coupling;
pub mod monitor;
pub mod output;
pub mod performer;
pub mod regime;
pub mod segment;
pub mod simd;
pub mod technique;
pub mod trapezoid;
pub mod tuning;
pub mod voice;
