//! The plugin's controller mapping: kept in the plugin state as JSON (a project reopens
//! with the player's controllers as they were set), and handed to the audio thread through
//! a lock-free queue, as the tuning is.

use crossbeam::queue::ArrayQueue;
use nice_plug::params::persist::PersistentField;
use std::sync::Mutex;

use super::tuning::lock;
use crate::engine::mapping::Mapping;

/// The mapping as the plugin keeps it: the state's JSON and the mapping it makes (GUI and
/// host threads), and the latest mapping for the audio thread.
pub struct MappingStore {
    saved: Mutex<serde_json::Value>,
    mapping: Mutex<Mapping>,
    latest: ArrayQueue<Mapping>,
    /// Why the state's mapping could not be used, if it could not (a corrupt or hand-edited
    /// state): its JSON is kept as it was, the keyboard profile plays, and the editor says so.
    problem: Mutex<Option<String>>,
}

impl Default for MappingStore {
    fn default() -> Self {
        let mapping = Mapping::default();
        Self {
            saved: Mutex::new(to_json(&mapping)),
            mapping: Mutex::new(mapping),
            latest: ArrayQueue::new(1),
            problem: Mutex::new(None),
        }
    }
}

fn to_json(m: &Mapping) -> serde_json::Value {
    serde_json::to_value(m).unwrap_or(serde_json::Value::Null)
}

impl MappingStore {
    /// Plays `mapping` from the audio thread's next block, if it is within its ranges;
    /// otherwise refuses it with the reason and leaves the mapping as it was.
    pub fn load(&self, mapping: Mapping) -> Result<(), String> {
        mapping.validate().map_err(|e| e.to_string())?;
        *lock(&self.saved) = to_json(&mapping);
        *lock(&self.mapping) = mapping;
        *lock(&self.problem) = None;
        self.latest.force_push(mapping);
        Ok(())
    }

    /// The mapping playing now (the keyboard profile when the state's could not be used).
    pub fn mapping(&self) -> Mapping {
        *lock(&self.mapping)
    }

    /// Why the mapping restored from a state is not playing, if it is not.
    pub fn problem(&self) -> Option<String> {
        lock(&self.problem).clone()
    }

    /// The mapping loaded since the last call, if one was (audio thread: lock-free).
    pub fn take_latest(&self) -> Option<Mapping> {
        self.latest.pop()
    }
}

impl<'a> PersistentField<'a, serde_json::Value> for MappingStore {
    fn set(&self, saved: serde_json::Value) {
        let parsed = serde_json::from_value::<Mapping>(saved.clone()).map_err(|e| e.to_string());
        match parsed.and_then(|m| self.load(m)) {
            Ok(()) => {}
            Err(e) => {
                // Keep what the user had: the JSON stays in the state, the keyboard plays.
                nice_plug::nice_warn!(
                    "erhu: the saved controller mapping cannot be used ({e}); playing the keyboard profile"
                );
                let keyboard = Mapping::keyboard();
                *lock(&self.saved) = saved;
                *lock(&self.mapping) = keyboard;
                *lock(&self.problem) = Some(e);
                self.latest.force_push(keyboard);
            }
        }
    }

    fn map<F, R>(&self, f: F) -> R
    where
        F: Fn(&serde_json::Value) -> R,
    {
        f(&lock(&self.saved))
    }
}
