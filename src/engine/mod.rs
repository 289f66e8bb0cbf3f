//! The real-time engine: modal state advanced per sample with the bow-friction law.
//! Nothing here allocates, locks or does I/O after construction.

pub mod body;
pub mod bow;
pub mod coupled;
pub mod friction;
pub mod kishi;
pub mod modal_bank;
pub mod render;
pub mod segment;
