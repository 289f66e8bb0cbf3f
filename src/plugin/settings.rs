//! The plugin's parameters set by name outside a host: `erhu play`'s `--param NAME=VALUE`
//! and preset files. A value is the text a user would type into a host's parameter field, in
//! the parameter's own unit (`bow_force=0.8` is newtons, `level=-6` decibels, `output=mic`
//! or `output=Microphone` a choice by its id or name), refused with the parameter's range or
//! choices when it is outside them, never clamped.

use std::path::Path;

use nice_plug::plugin::ParamValue;
use nice_plug::prelude::*;

use super::params::ErhuParams;
use super::{ParamReader, controls_of};
use crate::engine::performer::Controls;

/// One parameter, by how its text is read.
enum Field<'a> {
    Float(&'a FloatParam),
    /// A gain typed in decibels.
    Gain(&'a FloatParam),
    Choice(&'a dyn Choice),
    Flag(&'a BoolParam),
}

/// Every parameter by its id, in the order of the plugin's parameter list (a test holds the
/// two together).
fn fields(p: &ErhuParams) -> [(&'static str, Field<'_>); FIELDS] {
    use Field::*;
    [
        ("bow_force", Float(&p.bow_force)),
        ("bow_speed", Float(&p.bow_speed)),
        ("bow_angle", Float(&p.bow_angle)),
        ("bow_pos", Float(&p.bow_position)),
        ("string", Choice(&p.string)),
        ("model", Choice(&p.model)),
        ("damping", Choice(&p.damping)),
        ("mu_s", Float(&p.mu_s)),
        ("mu_d", Float(&p.mu_d)),
        ("v0", Float(&p.v0)),
        ("bend_range", Float(&p.bend_range)),
        ("vib_rate", Float(&p.vibrato_rate)),
        ("vib_depth", Float(&p.vibrato_depth)),
        ("portamento", Float(&p.portamento)),
        ("output", Choice(&p.output)),
        ("mic_distance", Float(&p.mic_distance)),
        ("mic_angle", Float(&p.mic_angle)),
        ("mic_spread", Float(&p.mic_spread)),
        ("mic_delay_comp", Flag(&p.mic_compensated)),
        ("level", Gain(&p.level)),
        ("technique", Choice(&p.technique)),
        ("vib_kind", Choice(&p.vibrato_kind)),
        ("slide_kind", Choice(&p.slide_kind)),
        ("tremolo_rate", Float(&p.tremolo_rate)),
        ("tremolo_sync", Choice(&p.tremolo_sync)),
        ("trill_rate", Float(&p.trill_rate)),
        ("trill_interval", Float(&p.trill_interval)),
        ("spiccato_rate", Float(&p.spiccato_rate)),
        ("pluck_force", Float(&p.pluck_force)),
        ("a4", Float(&p.a4)),
        ("family", Choice(&p.instrument.family)),
        ("skin_tension", Float(&p.instrument.skin_tension)),
        ("skin_thickness", Float(&p.instrument.skin_thickness)),
        ("string_tension", Float(&p.instrument.string_tension)),
        ("box_depth", Float(&p.instrument.box_depth)),
        ("qianjin", Float(&p.instrument.qianjin)),
        ("suppressor", Flag(&p.instrument.suppressor)),
        (
            "suppressor_pressure",
            Float(&p.instrument.suppressor_pressure),
        ),
    ]
}

/// How many parameters the plugin has.
const FIELDS: usize = 38;

/// Parameters a preset leaves as they are: the tuning and the instrument are the player's,
/// not the patch's (a preset must not undo a luthier's work).
const NOT_IN_PRESETS: [&str; 9] = [
    "a4",
    "family",
    "skin_tension",
    "skin_thickness",
    "string_tension",
    "box_depth",
    "qianjin",
    "suppressor",
    "suppressor_pressure",
];

/// A choice parameter without its type: its choices by id and name.
trait Choice {
    /// The choice's index from its id or name (case-insensitive).
    fn index_of(&self, text: &str) -> Option<usize>;
    /// "id (Name), ..." for an error message.
    fn listing(&self) -> String;
    /// The id a state stores for choice `index`.
    fn id_of(&self, index: usize) -> String;
    /// The choice's present index.
    fn index_now(&self) -> usize;
}

impl<T: Enum + PartialEq + 'static> Choice for EnumParam<T> {
    fn index_of(&self, text: &str) -> Option<usize> {
        let text = text.trim();
        let ids = T::ids().unwrap_or(T::variants());
        (0..T::variants().len()).find(|&i| {
            ids[i].eq_ignore_ascii_case(text) || T::variants()[i].eq_ignore_ascii_case(text)
        })
    }

    fn id_of(&self, index: usize) -> String {
        T::ids().unwrap_or(T::variants())[index].to_owned()
    }

    fn index_now(&self) -> usize {
        self.value().to_index()
    }

    fn listing(&self) -> String {
        let ids = T::ids().unwrap_or(T::variants());
        ids.iter()
            .zip(T::variants())
            .map(|(id, name)| format!("{id} ({name})"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A set value: a float's plain value, a choice's index, a flag.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Float(f32),
    Index(usize),
    Flag(bool),
}

/// Why a setting was refused.
#[derive(Debug, thiserror::Error)]
pub enum SettingError {
    #[error("no parameter `{id}`; the parameters are: {known}")]
    Unknown { id: String, known: String },
    #[error("`{id}` = `{text}`: {why}")]
    Value {
        id: String,
        text: String,
        why: String,
    },
    #[error("`{0}` is not NAME=VALUE")]
    Malformed(String),
    #[error("the preset {path}: {why}")]
    Preset { path: String, why: String },
}

/// The default patch with some parameters set by name.
pub struct Settings {
    params: ErhuParams,
    /// By field index.
    set: [Option<Value>; FIELDS],
}

impl Default for Settings {
    fn default() -> Self {
        Self::new()
    }
}

impl Settings {
    /// Every parameter at its default.
    pub fn new() -> Self {
        Self {
            params: ErhuParams::default(),
            set: [None; FIELDS],
        }
    }

    /// The parameters' ids, in the plugin's order.
    pub fn ids() -> Vec<&'static str> {
        fields(&ErhuParams::default()).map(|(id, _)| id).to_vec()
    }

    /// Sets parameter `id` from the text a user would type for it.
    pub fn set(&mut self, id: &str, text: &str) -> Result<(), SettingError> {
        let fields = fields(&self.params);
        let Some(index) = fields.iter().position(|(name, _)| *name == id) else {
            return Err(SettingError::Unknown {
                id: id.to_owned(),
                known: Self::ids().join(", "),
            });
        };
        let refuse = |why: String| SettingError::Value {
            id: id.to_owned(),
            text: text.to_owned(),
            why,
        };
        let value = match &fields[index].1 {
            Field::Float(param) => Value::Float(float_in_range(param, text).map_err(refuse)?),
            Field::Gain(param) => {
                let db = number(text.trim().trim_end_matches("dB")).map_err(refuse)?;
                let gain = util::db_to_gain(db);
                let (lo, hi) = bounds(&param.range());
                if !(lo..=hi).contains(&gain) {
                    return Err(refuse(format!(
                        "must be within {:.1} to {:.1} dB",
                        util::gain_to_db(lo),
                        util::gain_to_db(hi)
                    )));
                }
                Value::Float(gain)
            }
            Field::Choice(param) => Value::Index(
                param
                    .index_of(text)
                    .ok_or_else(|| refuse(format!("must be one of {}", param.listing())))?,
            ),
            Field::Flag(_) => Value::Flag(match text.trim().to_ascii_lowercase().as_str() {
                "on" | "true" | "1" => true,
                "off" | "false" | "0" => false,
                _ => return Err(refuse("must be on or off".into())),
            }),
        };
        self.set[index] = Some(value);
        Ok(())
    }

    /// Sets from `NAME=VALUE`.
    pub fn set_assignment(&mut self, assignment: &str) -> Result<(), SettingError> {
        let (id, text) = assignment
            .split_once('=')
            .ok_or_else(|| SettingError::Malformed(assignment.to_owned()))?;
        self.set(id.trim(), text)
    }

    /// Sets every parameter a preset file names. A preset is a JSON object with a `params`
    /// object of ids to values (numbers in the parameter's unit, choices by id or name, flags
    /// as booleans), and optionally a `name` and a `description`:
    /// `{"name": "Near the bridge", "params": {"bow_pos": 0.02, "output": "mic"}}`.
    pub fn load_preset(&mut self, path: &Path) -> Result<(), SettingError> {
        let text = std::fs::read_to_string(path).map_err(|e| SettingError::Preset {
            path: path.display().to_string(),
            why: e.to_string(),
        })?;
        self.apply_preset(&path.display().to_string(), &text)
    }

    /// Sets every parameter the preset text `text` names (`source` names it in errors).
    pub fn apply_preset(&mut self, source: &str, text: &str) -> Result<(), SettingError> {
        let fail = |why: String| SettingError::Preset {
            path: source.to_owned(),
            why,
        };
        let preset: Preset = serde_json::from_str(text).map_err(|e| fail(e.to_string()))?;
        for (id, value) in &preset.params {
            let text = match value {
                serde_json::Value::String(s) => s.clone(),
                serde_json::Value::Number(n) => n.to_string(),
                serde_json::Value::Bool(b) => if *b { "on" } else { "off" }.to_owned(),
                other => return Err(fail(format!("`{id}`: {other} is not a parameter value"))),
            };
            self.set(id, &text).map_err(|e| fail(e.to_string()))?;
        }
        Ok(())
    }

    /// Every parameter a preset sets, as the plugin's state stores it: the value set, or the
    /// default (a preset is a whole patch), all but the tuning.
    pub fn state_values(&self) -> Vec<(&'static str, ParamValue)> {
        fields(&self.params)
            .iter()
            .zip(&self.set)
            .filter(|((id, _), _)| !NOT_IN_PRESETS.contains(id))
            .map(|((id, field), set)| {
                let value = match (field, set) {
                    (Field::Float(_) | Field::Gain(_), Some(Value::Float(v))) => {
                        ParamValue::F32(*v)
                    }
                    (Field::Float(p) | Field::Gain(p), _) => {
                        ParamValue::F32(p.default_plain_value())
                    }
                    (Field::Choice(c), Some(Value::Index(i))) => ParamValue::String(c.id_of(*i)),
                    (Field::Choice(c), _) => ParamValue::String(c.id_of(c.index_now())),
                    (Field::Flag(_), Some(Value::Flag(b))) => ParamValue::Bool(*b),
                    (Field::Flag(p), _) => ParamValue::Bool(p.default_plain_value()),
                };
                (*id, value)
            })
            .collect()
    }

    /// The performer's controls at these settings.
    pub fn controls(&self) -> Controls {
        controls_of(&self.params, self)
    }

    /// The output level (a gain).
    /// The instrument the "Instrument" parameters describe.
    pub fn adjustments(&self) -> crate::model::family::Adjustments {
        super::redesign::adjustments_of(&self.params.instrument)
    }

    pub fn level(&self) -> f32 {
        self.float(&self.params.level)
    }

    /// The value set for the parameter at `param`'s address, if any.
    fn value_of(&self, param: *const ()) -> Option<Value> {
        fields(&self.params)
            .iter()
            .zip(&self.set)
            .find(|((_, field), _)| {
                let address = match field {
                    Field::Float(p) | Field::Gain(p) => *p as *const FloatParam as *const (),
                    Field::Choice(p) => *p as *const dyn Choice as *const (),
                    Field::Flag(p) => *p as *const BoolParam as *const (),
                };
                std::ptr::eq(address, param)
            })
            .and_then(|(_, value)| *value)
    }
}

impl ParamReader for Settings {
    fn float(&self, param: &FloatParam) -> f32 {
        match self.value_of(param as *const FloatParam as *const ()) {
            Some(Value::Float(v)) => v,
            _ => param.value(),
        }
    }

    fn choice<T: Enum + PartialEq + 'static>(&self, param: &EnumParam<T>) -> T {
        match self.value_of(param as *const EnumParam<T> as *const ()) {
            Some(Value::Index(i)) => T::from_index(i),
            _ => param.value(),
        }
    }

    fn flag(&self, param: &BoolParam) -> bool {
        match self.value_of(param as *const BoolParam as *const ()) {
            Some(Value::Flag(b)) => b,
            _ => param.value(),
        }
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Preset {
    #[serde(default)]
    #[allow(dead_code)]
    name: Option<String>,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    params: serde_json::Map<String, serde_json::Value>,
}

fn number(text: &str) -> Result<f32, String> {
    let v: f32 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{}` is not a number", text.trim()))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err("must be a finite number".into())
    }
}

/// A float parameter's plain value from its text (its unit may follow the number).
fn float_in_range(param: &FloatParam, text: &str) -> Result<f32, String> {
    let unit = param.unit().trim();
    let trimmed = text.trim();
    let v = number(if unit.is_empty() {
        trimmed
    } else {
        trimmed.trim_end_matches(unit)
    })?;
    let (lo, hi) = bounds(&param.range());
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("must be within {lo} to {hi}{}", param.unit()))
    }
}

/// A range's smallest and largest plain values.
fn bounds(range: &FloatRange) -> (f32, f32) {
    let (a, b) = (range.unnormalize(0.0), range.unnormalize(1.0));
    (a.min(b), a.max(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ids_are_the_plugins_parameter_ids_in_order() {
        let params = ErhuParams::default();
        let listed: Vec<String> = params.param_map().into_iter().map(|(id, ..)| id).collect();
        assert_eq!(listed, Settings::ids());
    }

    #[test]
    fn values_are_read_as_a_host_reads_them_and_refused_out_of_range() {
        let mut s = Settings::new();
        s.set("bow_force", "0.8 N").unwrap();
        s.set("output", "skin").unwrap();
        s.set("model", "Kishi").unwrap();
        s.set("mic_delay_comp", "off").unwrap();
        s.set("level", "-12").unwrap();
        let c = s.controls();
        assert_eq!(c.bow_force, 0.8f32 as f64);
        assert_eq!(c.output, crate::engine::output::Output::SkinVelocity);
        assert_eq!(c.model, crate::engine::voice::Model::Kishi);
        assert!(!c.mics.compensated);
        assert!((util::gain_to_db(s.level()) + 12.0).abs() < 1e-4);
        // Untouched parameters keep the default patch.
        assert_eq!(c.bow_speed, Controls::default().bow_speed);
        for (id, text) in [
            ("bow_force", "9"),
            ("bow_force", "NaN"),
            ("bow_force", "inf"),
            ("bow_force", "-1"),
            ("level", "20"),
            ("output", "speaker"),
            ("mic_delay_comp", "maybe"),
        ] {
            let e = s.set(id, text).unwrap_err().to_string();
            assert!(e.contains(id) && e.contains(text), "{e}");
        }
        assert!(
            s.set("bow_farce", "1")
                .unwrap_err()
                .to_string()
                .contains("bow_force")
        );
        assert!(s.set_assignment("bow_force").is_err());
    }
}
