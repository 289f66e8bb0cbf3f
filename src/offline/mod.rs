//! Offline drivers: a bowed note rendered to probe rows, a MIDI file played through the
//! plugin's player, and read-only views of the coupled model while it renders. They allocate
//! and are for the CLI, the figures and the tests; nothing on the audio path imports them.

pub mod midi;
pub mod observe;
pub mod play;
pub mod radiate;
pub mod render;
