//! The erhu itself: dimensions, materials (tables 1-2), and the finite-element mesh.
//! Knows the instrument's shape; knows nothing of audio.

pub mod air_surface;
pub mod design;
pub mod dimensions;
pub mod erhu;
pub mod family;
pub mod materials;
pub mod tuning;

pub use dimensions::Dimensions;
pub use erhu::{ErhuModel, MeshSize, Part, StringId, StringPoints, build};
pub use materials::{LossFactors, Materials};
pub use tuning::{A4_HZ, OpenNotes, equal_tempered_hz, nearest_key, note_hz, note_name};
