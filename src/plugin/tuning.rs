//! The plugin's microtuning: the Scala files the player loaded, kept in the plugin state as
//! text (a project reopens in its tuning without the files), and the key table they give,
//! handed to the audio thread through a lock-free queue.

use crossbeam::queue::ArrayQueue;
use nice_plug::params::persist::PersistentField;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

use crate::engine::tuning::{Keymap, Scale, Tuning};

/// One Scala file as loaded: its file name (for the editor) and its whole text.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScalaFile {
    pub name: String,
    pub text: String,
}

/// The tuning files in the state: none (equal temperament), a scale, or a scale and its
/// keyboard map.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TuningFiles {
    pub scale: Option<ScalaFile>,
    pub keymap: Option<ScalaFile>,
}

/// The A4 a key table is built at before the reference parameter moves it.
const TABLE_A4_HZ: f64 = 440.0;

impl TuningFiles {
    /// The key table these files give (at A4 = 440 Hz), or why they give none.
    pub fn tuning(&self) -> Result<Tuning, String> {
        let Some(scl) = &self.scale else {
            if self.keymap.is_some() {
                return Err("a keyboard map needs a scale".into());
            }
            return Ok(Tuning::equal(TABLE_A4_HZ));
        };
        let scale = Scale::parse(&scl.text).map_err(|e| format!("{}: {e}", scl.name))?;
        let keymap = match &self.keymap {
            Some(kbm) => Some(Keymap::parse(&kbm.text).map_err(|e| format!("{}: {e}", kbm.name))?),
            None => None,
        };
        Tuning::scala(&scale, keymap.as_ref(), TABLE_A4_HZ).map_err(|e| e.to_string())
    }

    /// A short description for the editor: the scale's own, or equal temperament.
    pub fn describe(&self) -> String {
        match (&self.scale, &self.keymap) {
            (None, _) => "12-tone equal temperament".into(),
            (Some(s), None) => s.name.clone(),
            (Some(s), Some(k)) => format!("{} mapped by {}", s.name, k.name),
        }
    }
}

/// The tuning as the plugin keeps it: the files (GUI and host threads) and the latest key
/// table for the audio thread, which takes it without locking or allocating.
pub struct TuningStore {
    files: Mutex<TuningFiles>,
    latest: ArrayQueue<Tuning>,
    /// Why the state's files could not be used, if they could not (a corrupt or hand-edited
    /// state): the files are kept, equal temperament plays, and the editor says so.
    problem: Mutex<Option<String>>,
}

impl Default for TuningStore {
    fn default() -> Self {
        Self {
            files: Mutex::new(TuningFiles::default()),
            latest: ArrayQueue::new(1),
            problem: Mutex::new(None),
        }
    }
}

impl TuningStore {
    /// Loads `files` if they make a tuning; otherwise refuses them with the reason and
    /// leaves the tuning as it was.
    pub fn load(&self, files: TuningFiles) -> Result<(), String> {
        let tuning = files.tuning()?;
        *lock(&self.files) = files;
        *lock(&self.problem) = None;
        self.latest.force_push(tuning);
        Ok(())
    }

    /// The files loaded now.
    pub fn files(&self) -> TuningFiles {
        lock(&self.files).clone()
    }

    /// Why the files restored from a state are not playing, if they are not.
    pub fn problem(&self) -> Option<String> {
        lock(&self.problem).clone()
    }

    /// The key table loaded since the last call, if one was (audio thread: lock-free).
    pub fn take_latest(&self) -> Option<Tuning> {
        self.latest.pop()
    }
}

/// A poisoned lock still holds what the user made (the tuning files, the mapping): a panic
/// elsewhere must not lose it.
pub(super) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl<'a> PersistentField<'a, TuningFiles> for TuningStore {
    fn set(&self, files: TuningFiles) {
        if let Err(e) = self.load(files.clone()) {
            // Keep what the user had: the files stay in the state, equal temperament plays.
            nice_plug::nice_warn!(
                "erhu: the saved tuning cannot be used ({e}); playing equal temperament"
            );
            *lock(&self.files) = files;
            *lock(&self.problem) = Some(e);
            self.latest.force_push(Tuning::equal(TABLE_A4_HZ));
        }
    }

    fn map<F, R>(&self, f: F) -> R
    where
        F: Fn(&TuningFiles) -> R,
    {
        f(&lock(&self.files))
    }
}
