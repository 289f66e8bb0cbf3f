//! The plugin's parameters. The `#[id]` strings are the saved state's keys: never rename them.

use std::sync::Arc;

use nice_plug::prelude::*;

use crate::engine::instrument::MAX_PLUCK;
use crate::engine::output::{MAX_MIC_DISTANCE, MAX_MIC_SPREAD, MIN_MIC_DISTANCE};
use crate::engine::tuning::A4_RANGE;

/// Which string the bow plays.
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum StringChoice {
    /// The string a player would pick: the inner for notes below the outer string's open
    /// A4, and through a legato phrase the string already under the bow while it reaches.
    #[id = "auto"]
    Auto,
    #[id = "inner"]
    Inner,
    #[id = "outer"]
    Outer,
}

/// The paper's three models.
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelChoice {
    #[id = "coupled"]
    Coupled,
    #[id = "uncoupled"]
    Uncoupled,
    #[id = "kishi"]
    Kishi,
}

/// Damping presets.
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum DampingChoice {
    /// Per-component loss factors, strings' losses rising with frequency.
    #[id = "default"]
    Default,
    /// The paper's `C = 1e-4 K`.
    #[id = "paper"]
    Paper,
}

/// What the plugin sounds.
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputChoice {
    /// The sound pressure at a stereo pair of microphones around the body in air.
    #[id = "mic"]
    #[name = "Microphone"]
    Microphone,
    /// The skin's velocity at the receiving point (the paper's fig. 16b).
    #[id = "skin"]
    #[name = "Skin velocity"]
    SkinVelocity,
    /// The bowed string's force on the bridge.
    #[id = "bridge"]
    #[name = "Bridge force"]
    BridgeForce,
}

/// How a note sets the string going (keyswitches C2-F2 choose it too).
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum TechniqueChoice {
    #[id = "arco"]
    Arco,
    #[id = "tremolo"]
    Tremolo,
    #[id = "trill"]
    Trill,
    #[id = "spiccato"]
    Spiccato,
    #[id = "pizzicato"]
    Pizzicato,
    #[id = "harmonic"]
    Harmonic,
}

/// What the vibrato moves (keyswitches G2, G#2).
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum VibratoChoice {
    /// The finger rolls along the string: the pitch goes both ways.
    #[id = "rolling"]
    Rolling,
    /// The finger presses the string sideways: the tension, and the pitch, rise.
    #[id = "pressing"]
    Pressing,
}

/// A tremolo's strokes locked to the host's tempo, or free at the tremolo rate.
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum TremoloSyncChoice {
    #[id = "free"]
    Free,
    #[id = "8"]
    #[name = "1/8"]
    Eighths,
    #[id = "8t"]
    #[name = "1/8 triplets"]
    EighthTriplets,
    #[id = "16"]
    #[name = "1/16"]
    Sixteenths,
    #[id = "16t"]
    #[name = "1/16 triplets"]
    SixteenthTriplets,
    #[id = "32"]
    #[name = "1/32"]
    ThirtySeconds,
}

/// How a legato slide moves (keyswitches A2-B2).
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlideChoice {
    #[id = "even"]
    Even,
    #[id = "slow_start"]
    #[name = "Slow start"]
    SlowStart,
    #[id = "fast_start"]
    #[name = "Fast start"]
    FastStart,
}

/// The member of the huqin family played.
#[derive(Enum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum FamilyChoice {
    #[id = "erhu"]
    #[name = "Erhu (D4-A4)"]
    Erhu,
    #[id = "zhonghu"]
    #[name = "Zhonghu (G3-D4)"]
    Zhonghu,
    #[id = "gaohu"]
    #[name = "Gaohu (G4-D5)"]
    Gaohu,
}

/// The luthier's controls: the instrument itself. A change is reduced to a new instrument
/// on a background thread and faded in when it is ready; they are not smoothed (each value
/// is a design) and not meant for fast automation.
#[derive(Params)]
pub struct InstrumentParams {
    #[id = "family"]
    pub family: EnumParam<FamilyChoice>,
    /// Each a ratio to the family member's own value (%).
    #[id = "skin_tension"]
    pub skin_tension: FloatParam,
    #[id = "skin_thickness"]
    pub skin_thickness: FloatParam,
    /// At the same open notes: a heavier gauge above 100%.
    #[id = "string_tension"]
    pub string_tension: FloatParam,
    #[id = "box_depth"]
    pub box_depth: FloatParam,
    /// The sounding length the qianjin leaves.
    #[id = "qianjin"]
    pub qianjin: FloatParam,
    #[id = "suppressor"]
    pub suppressor: BoolParam,
    #[id = "suppressor_pressure"]
    pub suppressor_pressure: FloatParam,
}

/// A ratio to a design's value, shown in percent.
fn percent(name: &str, min: f32, max: f32) -> FloatParam {
    FloatParam::new(name, 100.0, FloatRange::Linear { min, max })
        .with_unit(" %")
        .with_step_size(0.5)
        .with_value_to_string(formatters::v2s_f32_rounded(1))
}

impl Default for InstrumentParams {
    fn default() -> Self {
        Self {
            family: EnumParam::new("Family", FamilyChoice::Erhu),
            skin_tension: percent("Skin tension", 50.0, 150.0),
            skin_thickness: percent("Skin thickness", 50.0, 200.0),
            string_tension: percent("String tension", 70.0, 150.0),
            box_depth: percent("Box depth", 70.0, 140.0),
            qianjin: percent("Qianjin (sounding length)", 85.0, 110.0),
            // Off, as the embedded asset (the paper's erhu) is: on, the first note waits for
            // nothing, but the suppressed erhu is a reduction away.
            suppressor: BoolParam::new("Suppressor", false),
            suppressor_pressure: FloatParam::new(
                "Suppressor pressure",
                100.0,
                FloatRange::Skewed {
                    min: 25.0,
                    max: 400.0,
                    factor: FloatRange::skew_factor(-1.0),
                },
            )
            .with_unit(" %")
            .with_value_to_string(formatters::v2s_f32_rounded(0)),
        }
    }
}

/// Smoothing of the continuous bow controls: 20 ms, short of audible lag, long enough that
/// a jump in automation is not a click.
const SMOOTH_MS: f32 = 20.0;

#[derive(Params)]
pub struct ErhuParams {
    #[id = "bow_force"]
    pub bow_force: FloatParam,
    #[id = "bow_speed"]
    pub bow_speed: FloatParam,
    #[id = "bow_angle"]
    pub bow_angle: FloatParam,
    #[id = "bow_pos"]
    pub bow_position: FloatParam,
    #[id = "string"]
    pub string: EnumParam<StringChoice>,
    #[id = "model"]
    pub model: EnumParam<ModelChoice>,
    #[id = "damping"]
    pub damping: EnumParam<DampingChoice>,
    #[id = "mu_s"]
    pub mu_s: FloatParam,
    #[id = "mu_d"]
    pub mu_d: FloatParam,
    #[id = "v0"]
    pub v0: FloatParam,
    #[id = "bend_range"]
    pub bend_range: FloatParam,
    #[id = "vib_rate"]
    pub vibrato_rate: FloatParam,
    #[id = "vib_depth"]
    pub vibrato_depth: FloatParam,
    #[id = "portamento"]
    pub portamento: FloatParam,
    #[id = "output"]
    pub output: EnumParam<OutputChoice>,
    #[id = "mic_distance"]
    pub mic_distance: FloatParam,
    #[id = "mic_angle"]
    pub mic_angle: FloatParam,
    #[id = "mic_spread"]
    pub mic_spread: FloatParam,
    #[id = "mic_delay_comp"]
    pub mic_compensated: BoolParam,
    #[id = "level"]
    pub level: FloatParam,
    #[id = "technique"]
    pub technique: EnumParam<TechniqueChoice>,
    #[id = "vib_kind"]
    pub vibrato_kind: EnumParam<VibratoChoice>,
    #[id = "slide_kind"]
    pub slide_kind: EnumParam<SlideChoice>,
    #[id = "tremolo_rate"]
    pub tremolo_rate: FloatParam,
    #[id = "tremolo_sync"]
    pub tremolo_sync: EnumParam<TremoloSyncChoice>,
    #[id = "trill_rate"]
    pub trill_rate: FloatParam,
    #[id = "trill_interval"]
    pub trill_interval: FloatParam,
    #[id = "spiccato_rate"]
    pub spiccato_rate: FloatParam,
    #[id = "pluck_force"]
    pub pluck_force: FloatParam,
    /// The pitch the open strings are tuned to, and the keys unless a keyboard map names
    /// its own reference (Hz).
    #[id = "a4"]
    pub a4: FloatParam,
    #[nested(group = "Instrument")]
    pub instrument: InstrumentParams,
    /// The Scala scale and keyboard map loaded, kept as text in the state.
    #[persist = "tuning"]
    pub tuning: super::tuning::TuningStore,
    /// The controllers' mapping to the bow and the finger, kept as JSON in the state.
    #[persist = "mapping"]
    pub mapping: super::mapping::MappingStore,
    /// The factory preset last loaded (its id; empty for none).
    #[persist = "preset"]
    pub preset: Arc<std::sync::Mutex<String>>,
    /// The editor's size (logical pixels), saved with the state so a project reopens it as
    /// it was left.
    #[persist = "editor_size"]
    pub editor_size: Arc<std::sync::Mutex<(u32, u32)>>,
}

/// Smoothing of the microphones' placement: a 90° turn of the pair at 1 m within 20 ms
/// would sweep it at 78 m/s, a 23% Doppler shift; over 200 ms it moves as a stand is moved.
pub const MIC_SMOOTH_MS: f32 = 200.0;

fn mic(name: &str, default: f32, range: FloatRange, unit: &'static str) -> FloatParam {
    float(name, default, range, unit).with_smoother(SmoothingStyle::Linear(MIC_SMOOTH_MS))
}

fn float(name: &str, default: f32, range: FloatRange, unit: &'static str) -> FloatParam {
    FloatParam::new(name, default, range)
        .with_smoother(SmoothingStyle::Linear(SMOOTH_MS))
        .with_unit(unit)
}

impl Default for ErhuParams {
    fn default() -> Self {
        Self {
            editor_size: Arc::new(std::sync::Mutex::new(super::editor::DEFAULT_SIZE)),
            tuning: super::tuning::TuningStore::default(),
            mapping: super::mapping::MappingStore::default(),
            preset: Arc::new(std::sync::Mutex::new(String::new())),
            instrument: InstrumentParams::default(),
            a4: FloatParam::new(
                "A4",
                440.0,
                FloatRange::Linear {
                    min: *A4_RANGE.start() as f32,
                    max: *A4_RANGE.end() as f32,
                },
            )
            .with_unit(" Hz")
            .with_step_size(0.1)
            .with_value_to_string(formatters::v2s_f32_rounded(1)),
            bow_force: float(
                "Bow force",
                0.5,
                FloatRange::Skewed {
                    min: 0.05,
                    max: 4.0,
                    factor: FloatRange::skew_factor(-1.0),
                },
                " N",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
            bow_speed: float(
                "Bow speed",
                0.4,
                FloatRange::Skewed {
                    min: 0.02,
                    max: 1.5,
                    factor: FloatRange::skew_factor(-1.0),
                },
                " m/s",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
            bow_angle: float(
                "Bow angle",
                0.0,
                FloatRange::Linear {
                    min: -60.0,
                    max: 60.0,
                },
                " deg",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(1)),
            bow_position: float(
                "Bow position",
                0.05,
                FloatRange::Skewed {
                    min: 0.01,
                    max: 0.15,
                    factor: FloatRange::skew_factor(-1.0),
                },
                " m",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(3)),
            string: EnumParam::new("String", StringChoice::Auto),
            model: EnumParam::new("Model", ModelChoice::Coupled),
            damping: EnumParam::new("Damping", DampingChoice::Default),
            mu_s: FloatParam::new(
                "Static friction",
                0.8,
                FloatRange::Linear { min: 0.2, max: 1.5 },
            )
            .with_smoother(SmoothingStyle::Linear(SMOOTH_MS))
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
            mu_d: FloatParam::new(
                "Dynamic friction",
                0.3,
                FloatRange::Linear {
                    min: 0.05,
                    max: 1.2,
                },
            )
            .with_smoother(SmoothingStyle::Linear(SMOOTH_MS))
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
            v0: FloatParam::new(
                "Friction velocity",
                0.01,
                FloatRange::Skewed {
                    min: 0.001,
                    max: 0.2,
                    factor: FloatRange::skew_factor(-2.0),
                },
            )
            .with_smoother(SmoothingStyle::Logarithmic(SMOOTH_MS))
            .with_unit(" m/s")
            .with_value_to_string(formatters::v2s_f32_rounded(3)),
            bend_range: FloatParam::new(
                "Pitch-bend range",
                2.0,
                FloatRange::Linear {
                    min: 0.0,
                    max: 24.0,
                },
            )
            .with_unit(" st")
            .with_value_to_string(formatters::v2s_f32_rounded(1)),
            vibrato_rate: FloatParam::new(
                "Vibrato rate",
                5.5,
                FloatRange::Linear {
                    min: 0.5,
                    max: 12.0,
                },
            )
            .with_unit(" Hz")
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
            vibrato_depth: FloatParam::new(
                "Vibrato depth",
                30.0,
                FloatRange::Linear {
                    min: 0.0,
                    max: 100.0,
                },
            )
            .with_unit(" cents")
            .with_value_to_string(formatters::v2s_f32_rounded(1)),
            portamento: FloatParam::new(
                "Portamento",
                120.0,
                FloatRange::Skewed {
                    min: 0.0,
                    max: 1000.0,
                    factor: FloatRange::skew_factor(-1.0),
                },
            )
            .with_unit(" ms")
            .with_value_to_string(formatters::v2s_f32_rounded(0)),
            output: EnumParam::new("Output", OutputChoice::Microphone),
            mic_distance: mic(
                "Mic distance",
                1.0,
                FloatRange::Skewed {
                    min: MIN_MIC_DISTANCE as f32,
                    max: MAX_MIC_DISTANCE as f32,
                    factor: FloatRange::skew_factor(-2.0),
                },
                " m",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
            mic_angle: mic(
                "Mic angle",
                0.0,
                FloatRange::Linear {
                    min: -180.0,
                    max: 180.0,
                },
                " deg",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(0)),
            mic_spread: mic(
                "Mic spread",
                30.0,
                FloatRange::Linear {
                    min: 0.0,
                    max: MAX_MIC_SPREAD as f32,
                },
                " deg",
            )
            .with_value_to_string(formatters::v2s_f32_rounded(0)),
            mic_compensated: BoolParam::new("Mic delay compensation", true),
            level: FloatParam::new(
                "Output level",
                util::db_to_gain(-6.0),
                FloatRange::Skewed {
                    min: util::db_to_gain(-60.0),
                    max: util::db_to_gain(12.0),
                    factor: FloatRange::gain_skew_factor(-60.0, 12.0),
                },
            )
            .with_smoother(SmoothingStyle::Logarithmic(SMOOTH_MS))
            .with_unit(" dB")
            .with_value_to_string(formatters::v2s_f32_gain_to_db(1))
            .with_string_to_value(formatters::s2v_f32_gain_to_db()),
            technique: EnumParam::new("Technique", TechniqueChoice::Arco),
            vibrato_kind: EnumParam::new("Vibrato kind", VibratoChoice::Rolling),
            slide_kind: EnumParam::new("Slide kind", SlideChoice::Even),
            tremolo_rate: rate("Tremolo rate", 12.0, 2.0, 30.0, " strokes/s"),
            tremolo_sync: EnumParam::new("Tremolo sync", TremoloSyncChoice::Free),
            trill_rate: rate("Trill rate", 12.0, 2.0, 24.0, " notes/s"),
            trill_interval: FloatParam::new(
                "Trill interval",
                2.0,
                FloatRange::Linear { min: 1.0, max: 4.0 },
            )
            .with_step_size(1.0)
            .with_unit(" st"),
            spiccato_rate: rate("Spiccato rate", 6.0, 1.0, 16.0, " strokes/s"),
            pluck_force: FloatParam::new(
                "Pluck force",
                3.0,
                FloatRange::Skewed {
                    min: 0.2,
                    max: MAX_PLUCK as f32,
                    factor: FloatRange::skew_factor(-1.0),
                },
            )
            .with_unit(" N")
            .with_value_to_string(formatters::v2s_f32_rounded(2)),
        }
    }
}

/// A rate the performer counts strokes or notes by (not smoothed: it is read as a clock).
fn rate(name: &str, default: f32, min: f32, max: f32, unit: &'static str) -> FloatParam {
    FloatParam::new(name, default, FloatRange::Linear { min, max })
        .with_unit(unit)
        .with_value_to_string(formatters::v2s_f32_rounded(1))
}

impl ErhuParams {
    pub fn new() -> Arc<Self> {
        Arc::new(Self::default())
    }
}
