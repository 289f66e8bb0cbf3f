//! The VST3/CLAP instrument (nice-plug glue): parameters, MIDI and expression in, the
//! [`Instrument`] played by the [`Player`], stereo sound out (a microphone pair, or one
//! structural output on both channels).

pub mod clap_entry;
pub mod controllers_page;
pub mod editor;
pub mod mapping;
pub mod params;
pub mod presets;
pub mod redesign;
pub mod settings;
pub mod tuning;

use std::num::NonZeroU32;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use nice_plug::prelude::*;

use crate::engine::friction::FrictionLaw;
use crate::engine::instrument::CONTROL_INTERVAL;
use crate::engine::monitor::Monitor;
use crate::engine::output::{MicPair, Output};
use crate::engine::performer::{Controls, Event, Player, StringChoice as StringRule};
use crate::engine::technique::{DEFAULT_TEMPO_BPM, SlideKind, Technique, TremoloSync, VibratoKind};
use crate::engine::tuning::Tuning;
use crate::engine::voice::Model;
use crate::modal::asset::{ModalAsset, ValidAsset};
use crate::modal::preset::DampingPreset;
pub use clap_entry::clap_entry;
use params::{
    DampingChoice, ErhuParams, ModelChoice, OutputChoice, SlideChoice, StringChoice,
    TechniqueChoice, TremoloSyncChoice, VibratoChoice,
};

/// Environment variable naming an external asset file to play instead of the embedded one.
pub const ASSET_ENV: &str = "ERHU_ASSET";

pub struct ErhuPlugin {
    params: Arc<ErhuParams>,
    /// The modal asset, loaded once (the embedded one unless `ERHU_ASSET` names a good file).
    asset: Arc<ValidAsset>,
    /// Built in `activate` for the host's sample rate.
    player: Option<Player>,
    /// What the audio thread shows the editor, and the note the editor holds (0: none) with
    /// the one the player was last given.
    monitor: Arc<Monitor>,
    audition: Arc<AtomicU8>,
    auditioned: u8,
    sample_rate: f64,
    /// Samples into the monitor's control tick, and the last block's share of real time.
    ticks: usize,
    cpu: f64,
    /// The loaded key table (at A4 = 440 Hz) and the tuning played: it at the A4 parameter.
    table: Tuning,
    tuning: Tuning,
    /// The controller mapping played (the audio thread's copy, for a new player).
    mapping: crate::engine::mapping::Mapping,
    /// The background re-reduction of the "Instrument" controls, started on activation,
    /// and what it is doing, for the editor.
    redesign: Option<redesign::Redesigner>,
    redesign_progress: Arc<redesign::Progress>,
}

impl Default for ErhuPlugin {
    fn default() -> Self {
        Self {
            params: ErhuParams::new(),
            asset: Arc::new(load_asset()),
            player: None,
            monitor: Arc::new(Monitor::new()),
            audition: Arc::new(AtomicU8::new(audition_from_env())),
            auditioned: 0,
            sample_rate: 48_000.0,
            ticks: 0,
            cpu: 0.0,
            table: Tuning::equal(440.0),
            tuning: Tuning::equal(440.0),
            mapping: crate::engine::mapping::Mapping::default(),
            redesign: None,
            redesign_progress: Arc::default(),
        }
    }
}

/// Environment variable naming a MIDI key the editor's audition holds from the start (for the
/// standalone program without a MIDI device, and the editor's screenshot test).
pub const AUDITION_ENV: &str = "ERHU_AUDITION";

/// The key `ERHU_AUDITION` names, if it is a played note (36-127), else none (0).
fn audition_from_env() -> u8 {
    std::env::var(AUDITION_ENV)
        .ok()
        .and_then(|v| v.trim().parse::<u8>().ok())
        .filter(|k| (36..=127).contains(k))
        .unwrap_or(0)
}

/// The asset named by `ERHU_ASSET`, or the embedded one (with a log line saying why).
fn load_asset() -> ValidAsset {
    let (asset, problem) = asset_or_embedded(std::env::var_os(ASSET_ENV).as_deref());
    if let Some(problem) = problem {
        nice_warn!("erhu: {problem}; playing the embedded asset");
    }
    asset
}

/// The asset at `path`, or the embedded one and why the file could not be used (missing,
/// truncated, corrupt, another version): the host never fails to load the plugin.
pub fn asset_or_embedded(path: Option<&std::ffi::OsStr>) -> (ValidAsset, Option<String>) {
    let Some(path) = path else {
        return (ModalAsset::embedded(), None);
    };
    match ModalAsset::load(std::path::Path::new(path)) {
        Ok(asset) => (asset, None),
        Err(e) => (
            ModalAsset::embedded(),
            Some(format!(
                "cannot use the asset {}: {e}",
                path.to_string_lossy()
            )),
        ),
    }
}

/// How the controls read the parameters: each continuous one by `float` (its smoothed next
/// value on the audio thread, its plain value elsewhere); choices and flags by their present
/// values unless a reader says otherwise.
pub trait ParamReader {
    fn float(&self, param: &FloatParam) -> f32;
    fn choice<T: Enum + PartialEq + 'static>(&self, param: &EnumParam<T>) -> T {
        param.value()
    }
    fn flag(&self, param: &BoolParam) -> bool {
        param.value()
    }
}

/// The host's values as the audio thread reads them: each continuous one smoothed.
struct Smoothed;

impl ParamReader for Smoothed {
    fn float(&self, param: &FloatParam) -> f32 {
        param.smoothed.next()
    }
}

/// Each parameter's present (plain) value.
struct Present;

impl ParamReader for Present {
    fn float(&self, param: &FloatParam) -> f32 {
        param.value()
    }
}

/// The performer's controls from the parameters as `read` reads them.
pub fn controls_of(p: &ErhuParams, read: &impl ParamReader) -> Controls {
    let f = |param: &FloatParam| f64::from(read.float(param));
    Controls {
        bow_force: f(&p.bow_force),
        bow_speed: f(&p.bow_speed),
        bow_angle: f(&p.bow_angle),
        bow_position: f(&p.bow_position),
        string: match read.choice(&p.string) {
            StringChoice::Auto => StringRule::Auto,
            StringChoice::Inner => StringRule::Inner,
            StringChoice::Outer => StringRule::Outer,
        },
        model: match read.choice(&p.model) {
            ModelChoice::Coupled => Model::Coupled,
            ModelChoice::Uncoupled => Model::Uncoupled,
            ModelChoice::Kishi => Model::Kishi,
        },
        damping: match read.choice(&p.damping) {
            DampingChoice::Default => DampingPreset::Default,
            DampingChoice::Paper => DampingPreset::Paper,
        },
        law: FrictionLaw {
            mu_s: f(&p.mu_s),
            mu_d: f(&p.mu_d),
            v0: f(&p.v0),
        },
        bend_range: f(&p.bend_range),
        vibrato_rate: f(&p.vibrato_rate),
        vibrato_depth: f(&p.vibrato_depth),
        portamento: f(&p.portamento) * 1e-3,
        output: match read.choice(&p.output) {
            OutputChoice::Microphone => Output::Microphone,
            OutputChoice::SkinVelocity => Output::SkinVelocity,
            OutputChoice::BridgeForce => Output::BridgeForce,
        },
        mics: MicPair {
            distance: f(&p.mic_distance),
            angle: f(&p.mic_angle),
            spread: f(&p.mic_spread),
            compensated: read.flag(&p.mic_compensated),
        },
        technique: match read.choice(&p.technique) {
            TechniqueChoice::Arco => Technique::Arco,
            TechniqueChoice::Tremolo => Technique::Tremolo,
            TechniqueChoice::Trill => Technique::Trill,
            TechniqueChoice::Spiccato => Technique::Spiccato,
            TechniqueChoice::Pizzicato => Technique::Pizzicato,
            TechniqueChoice::Harmonic => Technique::Harmonic,
        },
        vibrato_kind: match read.choice(&p.vibrato_kind) {
            VibratoChoice::Rolling => VibratoKind::Rolling,
            VibratoChoice::Pressing => VibratoKind::Pressing,
        },
        slide_kind: match read.choice(&p.slide_kind) {
            SlideChoice::Even => SlideKind::Even,
            SlideChoice::SlowStart => SlideKind::SlowStart,
            SlideChoice::FastStart => SlideKind::FastStart,
        },
        tremolo_rate: f(&p.tremolo_rate),
        tremolo_sync: match read.choice(&p.tremolo_sync) {
            TremoloSyncChoice::Free => TremoloSync::Free,
            TremoloSyncChoice::Eighths => TremoloSync::Eighths,
            TremoloSyncChoice::EighthTriplets => TremoloSync::EighthTriplets,
            TremoloSyncChoice::Sixteenths => TremoloSync::Sixteenths,
            TremoloSyncChoice::SixteenthTriplets => TremoloSync::SixteenthTriplets,
            TremoloSyncChoice::ThirtySeconds => TremoloSync::ThirtySeconds,
        },
        // The host's tempo is not a parameter: `process` sets it from the transport.
        tempo_bpm: DEFAULT_TEMPO_BPM,
        trill_rate: f(&p.trill_rate),
        trill_interval: f(&p.trill_interval),
        spiccato_rate: f(&p.spiccato_rate),
        pluck_force: f(&p.pluck_force),
    }
}

impl Default for Controls {
    /// The plugin's default patch: every parameter at its default.
    fn default() -> Self {
        controls_of(&ErhuParams::default(), &Present)
    }
}

impl ErhuPlugin {
    fn controls(&self) -> Controls {
        controls_of(&self.params, &Smoothed)
    }

    /// Takes a newly loaded key table and the A4 reference, and tunes the strings to it
    /// (audio thread: a lock-free pop and 128 multiplications at most).
    fn retune(&mut self, player: &mut Player) {
        let mut fresh = false;
        while let Some(table) = self.params.tuning.take_latest() {
            self.table = table;
            fresh = true;
        }
        let a4 = f64::from(self.params.a4.value());
        if fresh || a4 != self.tuning.a4_hz() {
            self.tuning = self.table.with_a4(a4);
            player.tune_strings(a4);
        }
    }

    /// At a control tick: sends the instruments a hand-over retired to be dropped, and starts
    /// the hand-over to a newly reduced instrument if one has arrived (audio thread: lock-free
    /// tries, the tuning's few multiplications).
    fn take_redesign(&mut self, player: &mut Player) {
        let Some(r) = &mut self.redesign else {
            return;
        };
        // The retired first: with their places free a hand-over is never refused.
        while let Some(old) = player.take_retired() {
            r.retire(old);
        }
        if let Some(mut next) = r.delivery(self.sample_rate) {
            next.tune_strings(self.tuning.a4_hz());
            match player.hand_over(next) {
                Ok(()) => {
                    redesign::HANDOVERS.fetch_add(1, Ordering::Relaxed);
                }
                Err(back) => r.retire(back),
            }
        }
    }

    /// Takes a newly loaded controller mapping (audio thread: a lock-free pop).
    fn remap(&mut self, player: &mut Player) {
        while let Some(mapping) = self.params.mapping.take_latest() {
            self.mapping = mapping;
            player.set_mapping(mapping);
        }
    }
}

/// Decodes a host event into the performer's terms, its key's pitch from `tuning`; `None`
/// for events it does not play (a key the tuning leaves silent among them).
pub fn decode(event: &NoteEvent<()>, tuning: &Tuning) -> Option<Event> {
    Some(match *event {
        NoteEvent::NoteOn { key, velocity, .. } => Event::NoteOn {
            key: key.number()?,
            hz: tuning.hz(key.number()?)?,
            velocity: f64::from(velocity),
        },
        NoteEvent::NoteOff { key, .. } | NoteEvent::Choke { key, .. } => match key.number() {
            Some(key) => Event::NoteOff { key },
            None => Event::AllNotesOff,
        },
        NoteEvent::MidiPitchBend { value, .. } => Event::PitchBend(2.0 * f64::from(value) - 1.0),
        NoteEvent::MidiChannelPressure { pressure, .. } => Event::Pressure(f64::from(pressure)),
        NoteEvent::PolyPressure { pressure, .. } => Event::Pressure(f64::from(pressure)),
        NoteEvent::PolyBrightness { brightness, .. } => Event::Timbre(f64::from(brightness)),
        // A wildcard key (CLAP's "any note") tunes every note.
        NoteEvent::PolyTuning { key, tuning, .. } => Event::Tuning {
            key: key.number(),
            semitones: f64::from(tuning),
        },
        NoteEvent::MidiCC { cc, value, .. } => Event::controller(cc, f64::from(value))?,
        _ => return None,
    })
}

impl Plugin for ErhuPlugin {
    const NAME: &'static str = "Erhu";
    const VENDOR: &'static str = "erhu project";
    const URL: &'static str = "https://example.invalid/erhu";
    const EMAIL: &'static str = "erhu@example.invalid";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");

    const AUDIO_IO_LAYOUTS: &'static [AudioIOLayout] = &[AudioIOLayout {
        main_input_channels: None,
        main_output_channels: NonZeroU32::new(2),
        ..AudioIOLayout::const_default()
    }];
    const MIDI_INPUT: MidiConfig = MidiConfig::MidiCCs;
    const SAMPLE_ACCURATE_AUTOMATION: bool = true;

    type Editor = nice_plug_egui::EguiEditor<editor::App>;
    type SysExMessage = ();
    type BackgroundTask = ();

    fn params(&self) -> Arc<dyn Params> {
        self.params.clone()
    }

    fn editor(&mut self, _executor: AsyncExecutor<Self>) -> Option<Self::Editor> {
        editor::create(
            self.params.clone(),
            self.monitor.clone(),
            self.audition.clone(),
            self.redesign_progress.clone(),
        )
    }

    fn activate(
        &mut self,
        _layout: &AudioIOLayout,
        config: &BufferConfig,
        _context: &mut impl ActivateContext<Self>,
    ) -> bool {
        let fs = f64::from(config.sample_rate);
        self.sample_rate = fs;
        // The instrument the "Instrument" controls last gave (the base asset until they
        // change), built for this rate.
        let redesign = self.redesign.get_or_insert_with(|| {
            redesign::Redesigner::spawn(
                self.params.clone(),
                self.asset.clone(),
                fs,
                self.redesign_progress.clone(),
            )
        });
        redesign.set_sample_rate(fs);
        let asset = redesign.current();
        // An older asset has no air: it plays in vacuo, its microphone output the skin's
        // velocity.
        if let Err(e) = asset.air() {
            nice_warn!("erhu: {e}; the microphone output plays the skin's velocity");
        }
        match redesign::instrument_of(&asset, fs) {
            Ok(inst) => {
                for warning in inst.rate_limits().warnings() {
                    nice_warn!("erhu: {warning}");
                }
                let mut player = Player::new(inst, fs);
                self.retune(&mut player);
                self.remap(&mut player);
                player.set_mapping(self.mapping);
                // A new player's strings are at 440 Hz whatever was played before.
                player.tune_strings(self.tuning.a4_hz());
                self.player = Some(player);
                true
            }
            Err(e) => {
                nice_error!("erhu: {e}");
                false
            }
        }
    }

    fn reset(&mut self) {
        if let Some(player) = &mut self.player {
            player.reset();
        }
    }

    fn process(
        &mut self,
        buffer: &mut Buffer,
        _aux: &mut AuxiliaryBuffers,
        context: &mut impl ProcessContext<Self>,
    ) -> ProcessStatus {
        let Some(mut player) = self.player.take() else {
            return ProcessStatus::Error("not activated");
        };
        let started = std::time::Instant::now();
        let tempo = context.transport().tempo.unwrap_or(DEFAULT_TEMPO_BPM);
        let samples = buffer.samples();
        // The last block's share of real time: the CPU meter's.
        let cpu = self.cpu;
        let mut peak = 0.0f32;
        let mut next_event = context.next_event();
        self.retune(&mut player);
        self.remap(&mut player);
        // The editor's held note, as a note off and a note on at the block's start.
        let held = self.audition.load(Ordering::Relaxed);
        if held != self.auditioned {
            let c = self.controls();
            if self.auditioned != 0 {
                player.event(
                    Event::NoteOff {
                        key: self.auditioned,
                    },
                    &c,
                );
            }
            if let Some(hz) = self.tuning.hz(held).filter(|_| held != 0) {
                player.event(
                    Event::NoteOn {
                        key: held,
                        hz,
                        velocity: 0.7,
                    },
                    &c,
                );
            }
            self.auditioned = held;
        }
        for (i, mut frame) in buffer.iter_samples().enumerate() {
            let controls = Controls {
                tempo_bpm: tempo,
                ..self.controls()
            };
            // Events land on their own sample: the host's timing is kept exactly.
            while let Some(event) = next_event {
                if event.timing() > i as u32 {
                    break;
                }
                if let Some(e) = decode(&event, &self.tuning) {
                    if let Event::Controller { number, .. } = e {
                        self.monitor.heard_controller(number);
                    }
                    player.event(e, &controls);
                }
                next_event = context.next_event();
            }
            let level = self.params.level.smoothed.next();
            for (sample, y) in frame.iter_mut().zip(player.sample(&controls, level)) {
                *sample = y;
                peak = peak.max(y.abs());
            }
            self.ticks = (self.ticks + 1) % CONTROL_INTERVAL;
            player.monitor(&self.monitor, self.ticks == 0, f64::from(peak), cpu);
            if self.ticks == 0 {
                peak = 0.0;
                self.take_redesign(&mut player);
            }
        }
        let real = samples as f64 / self.sample_rate;
        self.cpu = started.elapsed().as_secs_f64() / real.max(1e-9);
        let silent = player.is_silent();
        self.player = Some(player);
        if silent {
            ProcessStatus::Normal
        } else {
            ProcessStatus::KeepAlive
        }
    }
}

impl ClapPlugin for ErhuPlugin {
    const CLAP_ID: &'static str = "org.erhu-project.erhu";
    const CLAP_DESCRIPTION: Option<&'static str> =
        Some("A physically modelled erhu: FEM strings, skin and soundbox, bowed by a friction law");
    const CLAP_MANUAL_URL: Option<&'static str> = None;
    const CLAP_SUPPORT_URL: Option<&'static str> = None;
    const CLAP_FEATURES: &'static [ClapFeature] = &[
        ClapFeature::Instrument,
        ClapFeature::Synthesizer,
        ClapFeature::Stereo,
    ];
}

impl Vst3Plugin for ErhuPlugin {
    const VST3_CLASS_ID: [u8; 16] = *b"ErhuFemBowString";
    const VST3_SUBCATEGORIES: &'static [Vst3SubCategory] =
        &[Vst3SubCategory::Instrument, Vst3SubCategory::Synth];
}

nice_export_vst3!(ErhuPlugin);
