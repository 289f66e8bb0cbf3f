//! Validation: an independent solution the run-time engine is checked against. Offline only;
//! nothing on the audio path imports it.

pub mod reference;
