//! The factory presets: the files of `assets/presets/`, built into the plugin so a host or
//! the editor finds them without the files. Each is a whole patch (every parameter it does
//! not name at its default) over everything but the tuning, in the format `erhu play
//! --preset` reads.

use nice_plug::plugin::PluginState;

use super::settings::{SettingError, Settings};

/// A factory preset: its id (the file's stem, also the CLAP load key) and its file's text.
#[derive(Clone, Copy, Debug)]
pub struct FactoryPreset {
    pub id: &'static str,
    pub text: &'static str,
}

macro_rules! preset {
    ($id:literal) => {
        FactoryPreset {
            id: $id,
            text: include_str!(concat!("../../assets/presets/", $id, ".json")),
        }
    };
}

/// Every factory preset, in the order the editor lists them.
pub const FACTORY: [FactoryPreset; 5] = [
    preset!("paper-run"),
    preset!("sweet-far"),
    preset!("bright-near"),
    preset!("slow-legato"),
    preset!("paper-damping"),
];

/// What a preset file says of itself.
#[derive(Clone, Debug, serde::Deserialize)]
pub struct PresetInfo {
    pub name: String,
    #[serde(default)]
    pub description: String,
}

impl FactoryPreset {
    /// The factory preset with this id.
    pub fn find(id: &str) -> Option<FactoryPreset> {
        FACTORY.iter().copied().find(|p| p.id == id)
    }

    /// Its name and description.
    pub fn info(&self) -> PresetInfo {
        serde_json::from_str(self.text).unwrap_or_else(|_| PresetInfo {
            name: self.id.to_owned(),
            description: String::new(),
        })
    }

    /// The patch it sets.
    pub fn settings(&self) -> Result<Settings, SettingError> {
        let mut s = Settings::new();
        s.apply_preset(self.id, self.text)?;
        Ok(s)
    }

    /// `state` with this preset's patch: every parameter but the tuning set, the other
    /// saved fields (the tuning files, the editor's size) kept, and its id noted as the
    /// preset loaded.
    pub fn apply_to(&self, state: &mut PluginState) -> Result<(), SettingError> {
        for (id, value) in self.settings()?.state_values() {
            state.params.insert(id.to_owned(), value);
        }
        state.fields.insert(
            PRESET_FIELD.to_owned(),
            serde_json::to_string(self.id).unwrap_or_default(),
        );
        Ok(())
    }
}

/// The state's field naming the preset last loaded.
pub const PRESET_FIELD: &str = "preset";
