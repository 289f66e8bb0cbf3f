//! The playable instrument: both strings, the bow and the finger, on any of the paper's
//! three models and both damping presets, driven one sample at a time by a [`Gesture`].
//! This is what the plugin plays; it knows nothing of MIDI.
//!
//! Every model and preset is built up front, so switching between them (or between
//! strings, or moving the finger or the bow) never allocates; a switch crossfades from the
//! old model to the new one, which starts at rest, so there is no click. The finger follows
//! the wanted pitch through the player's [`Ear`]. A voice whose bow is off and whose sound
//! has died away is not stepped at all.

use super::bow::BowInput;
use super::coupled::Coupled;
use super::coupled::{CoupledError, CoupledSettings, Placement};
use super::friction::FrictionLaw;
use super::friction::termination_resistance;
use super::intonation::Ear;
use super::monitor::BowView;
use super::output::{MicPair, Output, heard};
use super::segment::Axis;
use super::tuning::A4_RANGE;
use super::voice::{Model, Voice, VoiceSample};
use crate::modal::asset::{Medium, ValidAsset};
use crate::modal::preset::DampingPreset;
use crate::model::tuning::{bench_retune, ideal_string_hz};
use crate::model::{A4_HZ, StringId};

/// Samples between finger and bow-position updates: 0.67 ms at 48 kHz, far below audible
/// stepping, and it keeps the interface refresh (a 16×16 inversion) off most samples.
pub const CONTROL_INTERVAL: usize = 32;
/// Crossfade between models or presets (s).
const SWITCH_SECONDS: f64 = 0.02;
/// A voice with the bow off goes idle once its output has stayed below this level for
/// [`IDLE_SECONDS`]: -100 dB of full scale at unity output level.
const IDLE_LEVEL: f64 = 1e-5;
const IDLE_SECONDS: f64 = 0.1;
/// The bow needs string between it and the finger (m), about a finger's width.
pub const FINGER_CLEARANCE: f64 = 5e-3;
/// A wanted pitch within this ratio (0.9 cents) of the open string is the open string.
pub const OPEN_TOLERANCE: f64 = 1.0005;
/// On a short stopped string the bow stays within this fraction of the sounding length from
/// the bridge, as a player's does: Helmholtz motion needs a small β (Schelleng), and a bow
/// fixed 5 cm from the bridge would be half-way along the string at A6.
pub const MAX_BETA: f64 = 0.2;
/// Most a finger's pressure raises a stopped string's pitch (cents): a player's pressing
/// vibrato reaches about a semitone.
pub const MAX_PRESS_CENTS: f64 = 200.0;
/// Largest pull a finger gives a string (N): at the bow point of the open string it
/// displaces it by a few millimetres.
pub const MAX_PLUCK: f64 = 10.0;
/// The natural harmonics a light finger plays: partial n, touched at 1/n of the open string
/// from the nut.
pub const HARMONICS: std::ops::RangeInclusive<u8> = 2..=6;
/// A light finger's damping on each transverse plane, in the string's wave impedances
/// `Z₀ = √(T μ)`: a point damper of `2 Z₀` absorbs the largest share of a wave passing it
/// (half; `4 c Z₀/(c + 2 Z₀)²`), so the partials with no node there die fastest.
pub const TOUCH_IMPEDANCES: f64 = 2.0;
/// Most a harmonic's bow stands from the bridge, as a share of the loop's length.
pub const HARMONIC_BETA: f64 = 0.18;
/// Share of the set bow force a harmonic is played with: at half, in air, the inner
/// string's fourth harmonic, whose partial meets the body's modes near 1.2 kHz that the
/// air damps together, jumps to its eighth partial; from 0.55 it speaks, and much more
/// force flattens it (at the whole force 15 cents below its modes).
pub const HARMONIC_FORCE_SHARE: f64 = 0.6;
/// A light finger lands on (or leaves) the string over this long (s): its damping ramps, so
/// a ringing string meets no step of force.
const TOUCH_SECONDS: f64 = 0.005;
/// Fastest the pegs turn to a new A4 reference (cents per second): a half-tone retuning
/// takes 0.4 s, heard as a glide, never a jump in tension under the bow.
const RETUNE_CENTS_PER_SECOND: f64 = 250.0;

/// The finger's pressure as placed: within its range, none on an open string, and stepped in
/// tenths of a cent so a held pressure does not refresh the interface at every tick.
fn pressed_cents(cents: f64, open: bool) -> f64 {
    if open || !cents.is_finite() {
        return 0.0;
    }
    (cents.clamp(0.0, MAX_PRESS_CENTS) * 10.0).round() / 10.0
}

/// The bow lightens as the finger climbs, in proportion to the sounding length, so the force
/// keeps its place in Schelleng's playable range: the bow stays at a distance `d` from the
/// bridge, so `β = d/L` and Schelleng's maximum force `2 Z v_B/((μ_s - μ_d) β)`
/// (`Z = sqrt(T μ)`, the string's wave impedance, the same at any length) is
/// `2 Z v_B L/((μ_s - μ_d) d)`, proportional to `L`; the minimum, `Z² v_B/(2 R β²)`, falls
/// as `L²`. The set force is the open string's; a stopped string of length `L` gets
/// `L/L_open` of it. At the open string's force, the default 0.5 N (in the middle of the open
/// string's range) is too heavy from C6 up on the outer string even with the bow brought to
/// [`MAX_BETA`]: the string slips once per period but a free component a few per cent below
/// the note sounds with it (D6 18 cents flat, C#6 15 cents, G#5 5 cents; at 0.8 N the high
/// notes go raucous), while 0.15-0.2 N plays every note from C6 to A6 within 2 cents
/// (`examples/range_pitch.rs`).
fn bow_force_scale(length: f64, open_length: f64) -> f64 {
    (length / open_length).clamp(0.0, 1.0)
}

/// The set bow force is the paper's erhu's; a player bowing another instrument's string
/// presses in proportion to its wave impedance `Z = sqrt(T μ)` to the erhu's same string,
/// to the power 1.5. That keeps the force at its place between Schelleng's limits: the
/// minimum grows as `Z²` and the maximum as `Z`, so their geometric middle as `Z^1.5`. (The
/// zhonghu's inner G3, `Z` 1.35 times the erhu's D4, double-slips under the erhu's 0.5 N for
/// its first 1.5 s and is Helmholtz from 0.5 s at this scale's 0.78 N.) 1 on the paper's
/// strings.
pub fn impedance_force_scale(string: StringId, tension: f64, linear_density: f64) -> f64 {
    let paper = crate::model::Materials::paper();
    let erhu = match string {
        StringId::Inner => paper.inner_string,
        StringId::Outer => paper.outer_string,
    };
    let z = (tension * linear_density).sqrt();
    let z_erhu = (erhu.tension * erhu.linear_density()).sqrt();
    (z / z_erhu).powf(1.5)
}

/// The bow as the player plays it on a sounding `length` of a string `open_length` long, set
/// at `position` from the bridge: (the position, kept within [`MAX_BETA`] of the length and
/// [`FINGER_CLEARANCE`] from the finger, and the share of the set force: [`bow_force_scale`]
/// times the string's `impedance_scale`, [`impedance_force_scale`]), each as given where
/// `as_given` says.
pub fn played_bow(
    position: f64,
    length: f64,
    open_length: f64,
    impedance_scale: f64,
    as_given: BowAsGiven,
) -> (f64, f64) {
    bow_within(
        position,
        length,
        MAX_BETA,
        impedance_scale * bow_force_scale(length, open_length),
        as_given,
    )
}

/// The bow on a natural harmonic whose loops are `loop_length` long (the open length over
/// the partial's number), set at `position` from the bridge: (the position, kept within
/// [`HARMONIC_BETA`] of the loop, and the share of the set force, [`HARMONIC_FORCE_SHARE`]),
/// each as given where `as_given` says. The harmonic's Helmholtz motion lives in the loop at
/// the bridge, so Schelleng's β is the bow's distance over the loop's length; and the finger
/// that selects it also drains the partials with no node under it, which raises the least
/// force that keeps one slip a period above a stopped string's of the loop's length (at a
/// quarter of the open force, or at half in air, the inner string's fourth harmonic does
/// not speak). The
/// share is of the string's force, `impedance_scale` ([`impedance_force_scale`]) times the
/// set force.
pub fn harmonic_bow(
    position: f64,
    loop_length: f64,
    impedance_scale: f64,
    as_given: BowAsGiven,
) -> (f64, f64) {
    bow_within(
        position,
        loop_length,
        HARMONIC_BETA,
        impedance_scale * HARMONIC_FORCE_SHARE,
        as_given,
    )
}

/// The bow at `position` on a vibrating `length` (a sounding string or a harmonic's loop):
/// (the position, kept within `max_beta` of the length and [`FINGER_CLEARANCE`] from its
/// far end, and `force_share` of the set force), each as given where `as_given` says.
fn bow_within(
    position: f64,
    length: f64,
    max_beta: f64,
    force_share: f64,
    as_given: BowAsGiven,
) -> (f64, f64) {
    let placed = if as_given.position {
        position
    } else {
        position.min(max_beta * length)
    };
    let force_scale = if as_given.force { 1.0 } else { force_share };
    (
        placed.clamp(1e-3, (length - FINGER_CLEARANCE).max(1e-3)),
        force_scale,
    )
}

/// What the player does at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gesture {
    /// The bowed string.
    pub string: StringId,
    /// The pitch wanted (Hz); the finger stops the string where the ear hears it. At or
    /// below the open pitch the string is open.
    pub pitch_hz: f64,
    pub bow: BowInput,
    /// Bowing point, distance from the bridge (m).
    pub bow_position: f64,
    pub law: FrictionLaw,
    pub model: Model,
    pub damping: DampingPreset,
    /// What the instrument sounds.
    pub output: Output,
    /// Where the microphones stand.
    pub mics: MicPair,
    /// Pressing vibrato: the finger's sideways pressure on a stopped string raises its
    /// tension by the ratio that raises its pitch this many cents (`T' = T·2^(2c/1200)`, the
    /// string's `f ∝ √T`), 0 to [`MAX_PRESS_CENTS`]. An open string has no finger to press.
    pub press_cents: f64,
    /// A finger's pull on the bowed string at the bow point along the bowing direction
    /// (N); its release plucks the string. Zero when bowing.
    pub pluck: f64,
    /// A natural harmonic: a light finger touches the bowed string, open, at 1/n of its
    /// length from the nut (n in [`HARMONICS`]; `pitch_hz` is then not used), and the bow
    /// plays the loop nearest the bridge ([`harmonic_bow`]). `None`: no light finger.
    pub harmonic: Option<u8>,
    /// Whether the player's ear corrects the finger and the pegs by what it hears: not
    /// through short strokes (a tremolo's, a spiccato's), whose pitch is still settling from
    /// each reversal (a tremolo heard as the open A4's pitch tunes its peg 13-15 cents sharp).
    pub by_ear: bool,
}

impl Gesture {
    /// The paper's bow (section 4.3) on the open outer string, coupled model.
    pub fn paper(asset: &ValidAsset) -> Self {
        Self {
            string: StringId::Outer,
            pitch_hz: asset.open_notes.outer_hz,
            bow: BowInput {
                speed: 0.70,
                force: 1.46,
                angle: 45f64.to_radians(),
            },
            bow_position: asset.strings[StringId::Outer.index()].paper_bow_distance,
            law: FrictionLaw::default(),
            model: Model::Coupled,
            damping: DampingPreset::Default,
            output: Output::Microphone,
            mics: MicPair::default(),
            press_cents: 0.0,
            pluck: 0.0,
            harmonic: None,
            by_ear: true,
        }
    }
}

/// What a sample rate holds of the instrument: modes above `highest_mode_hz` are not
/// stepped (a string's fundamental above it cannot sound), and the share of the skin's
/// modal response the body modes kept carry ([`Coupled::receiver_share`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLimits {
    pub sample_rate: f64,
    pub highest_mode_hz: f64,
    pub receiver_share: f64,
}

/// Least share of the skin's modal response a rate keeps without the log saying so: at
/// 16 kHz 0.69, at 8 kHz 0.38.
const FAINT_RECEIVER_SHARE: f64 = 0.5;

/// The erhu's highest note a player reaches (A6, Hz): a rate that holds its fundamental
/// holds every note.
pub const HIGHEST_NOTE_HZ: f64 = 1760.0;

impl RateLimits {
    /// What a player would miss at this rate, one sentence each; none at the usual rates.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let fs = self.sample_rate;
        if self.highest_mode_hz < HIGHEST_NOTE_HZ {
            let key = 69.0 + 12.0 * (self.highest_mode_hz / 440.0).log2();
            w.push(format!(
                "at {fs} Hz no mode above {:.0} Hz is stepped: a note whose fundamental is \
                 higher (above MIDI key {}) is silent",
                self.highest_mode_hz,
                key.floor().max(0.0)
            ));
        }
        if self.receiver_share < FAINT_RECEIVER_SHARE {
            w.push(format!(
                "at {fs} Hz the body modes below {:.0} Hz carry {:.1}% of the skin's modal \
                 response: the body does not sound as it does at 44.1 kHz and up (the \
                 bridge force output is the strings' own)",
                self.highest_mode_hz,
                100.0 * self.receiver_share
            ));
        }
        w
    }
}

/// Why an instrument cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum InstrumentError {
    #[error(transparent)]
    Model(#[from] CoupledError),
}

/// Both strings on every model, the ear, and the switch between models.
pub struct Instrument {
    /// Indexed by [`slot`]: model × damping preset.
    voices: Vec<Voice>,
    active: usize,
    /// The voice being faded out and the samples left in the fade.
    fading: Option<(usize, usize)>,
    /// What the instrument sounds, and the output being faded out with the samples left.
    output: Output,
    output_fading: Option<(Output, usize)>,
    /// Where the voices' microphones were last placed (`None` before the first placement).
    set_mics: Option<MicPair>,
    /// Whether the voice switched to still waits for its first placement (at the next
    /// control tick).
    unplaced: bool,
    /// Whether the strings were tuned at the bench (a new or reset instrument places them
    /// before its first sample).
    bench_tuned: bool,
    fade_len: usize,
    ear: Ear,
    open_length: [f64; 2],
    /// Length × pitch of each string at its nominal tension: the finger's place for a
    /// pitch, before the ear and the peg.
    length_times_hz: [f64; 2],
    /// Table 1's tension of each string (N), before the peg.
    nominal_tension: [f64; 2],
    /// The pegs' corrections (cents) last applied: the ear's and the reference's.
    set_peg: [f64; 2],
    /// The strings' tuning from table 1's (cents): where the A4 reference wants them, and
    /// where the pegs have turned them so far.
    reference_cents: f64,
    reference_applied: f64,
    /// `reference_applied` as a ratio of frequencies, kept with it (read every sample).
    reference_ratio: f64,
    /// The largest turn of the pegs in one control tick (cents).
    retune_step: f64,
    sample_rate: f64,
    /// Each string's open pitch, below which (within [`OPEN_TOLERANCE`]) it sounds open.
    open_limit_hz: [f64; 2],
    /// What the strings were last set to, so unchanged controls cost nothing.
    set_string: StringId,
    set_position: f64,
    /// Where the finger was last placed: `None` before the first placement (so the first
    /// control tick always places), `Some(None)` for the open string, `Some(Some(hz))` for a
    /// stopped one.
    set_finger_hz: Option<Option<f64>>,
    /// The finger's pressure last placed (cents; zero on an open string).
    set_press: f64,
    /// The natural harmonic a light finger touches, as last placed (it stays placed while
    /// its damping fades out), and that damping now as a share of its full strength.
    set_harmonic: Option<u8>,
    touch_share: f64,
    /// Samples a light finger takes to land or leave.
    touch_samples: f64,
    law: FrictionLaw,
    /// Share of the gesture's bow force the player uses at the current sounding length
    /// ([`bow_force_scale`]).
    force_scale: f64,
    /// Each string's share of the set force for its wave impedance
    /// ([`impedance_force_scale`]).
    impedance_scale: [f64; 2],
    counter: usize,
    /// How long the output has been below the idle level with the bow off.
    quiet: usize,
    idle_after: usize,
    idle: bool,
    /// The bow's position and force used as the gesture gives them (not kept within
    /// [`MAX_BETA`] of the sounding length, not lightened with it): for studies.
    bow_as_given: BowAsGiven,
    /// Microphones placed by [`Instrument::set_microphones`], which the gesture's pair does
    /// not move.
    fixed_mics: bool,
    /// The sounding voice's last sample, for offline drivers that probe it; while resting,
    /// a still sample.
    last: VoiceSample,
    /// The bow as last played (its force lightened with the length), and the pitch wanted.
    played: BowInput,
    wanted_hz: f64,
}

/// Which of the bow's settings the instrument takes as the gesture gives them, instead of
/// as a player would adjust them to the sounding length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BowAsGiven {
    pub position: bool,
    pub force: bool,
}

fn slot(model: Model, damping: DampingPreset) -> usize {
    let m = match model {
        Model::Kishi => 0,
        Model::Uncoupled => 1,
        Model::Coupled => 2,
    };
    let d = match damping {
        DampingPreset::Default => 0,
        DampingPreset::Paper => 1,
    };
    2 * m + d
}

impl Instrument {
    /// Builds every model at `sample_rate` with the body in `medium`, stepping body modes
    /// up to `body_max_hz` (their static compliance above it stays). In air the coupled
    /// model radiates to the microphones. Allocates: call off the audio thread.
    pub fn new(
        asset: &ValidAsset,
        sample_rate: f64,
        body_max_hz: f64,
        medium: Medium,
    ) -> Result<Self, InstrumentError> {
        let g = Gesture::paper(asset);
        let open_length = [asset.strings[0].length, asset.strings[1].length];
        let mut voices = Vec::new();
        for model in Model::ALL {
            for damping in DampingPreset::ALL {
                let settings = CoupledSettings {
                    bowed: g.string,
                    bow_position: g.bow_position,
                    lengths: open_length,
                    damping,
                    sample_rate,
                    body_max_hz,
                    medium,
                };
                voices.push(Voice::new(asset, model, &settings, g.law)?);
            }
        }
        // An ideal string's f·L, whatever its length.
        let mut length_times_hz =
            StringId::BOTH.map(|st| ideal_string_hz(&asset.strings[st.index()].section, 1.0));
        let mut nominal_tension = [0, 1].map(|i| asset.strings[i].section.tension);
        // A string its tension leaves more than the bench's tolerance from its note (a
        // design that states a string's tension) is tuned at the bench, by tension, before
        // it is played: the ear's pegs correct at most 60 cents.
        let mut bench_tuned = false;
        for st in StringId::BOTH {
            let i = st.index();
            let sounds = length_times_hz[i] / open_length[i];
            if let Some(ratio) = bench_retune(sounds, asset.open_notes.hz(st)) {
                nominal_tension[i] *= ratio * ratio;
                length_times_hz[i] *= ratio;
                bench_tuned = true;
            }
        }
        let open_limit_hz = [0, 1].map(|i| OPEN_TOLERANCE * length_times_hz[i] / open_length[i]);
        let impedance_scale = StringId::BOTH.map(|st| {
            let sec = &asset.strings[st.index()].section;
            impedance_force_scale(st, nominal_tension[st.index()], sec.linear_density())
        });
        Ok(Self {
            nominal_tension,
            set_peg: [0.0; 2],
            reference_cents: 0.0,
            reference_applied: 0.0,
            reference_ratio: 1.0,
            retune_step: RETUNE_CENTS_PER_SECOND * CONTROL_INTERVAL as f64 / sample_rate,
            sample_rate,
            voices,
            open_limit_hz,
            impedance_scale,
            active: slot(g.model, g.damping),
            fading: None,
            output: g.output,
            output_fading: None,
            set_mics: None,
            // A bench tuning is the first placement's to apply.
            unplaced: bench_tuned,
            bench_tuned,
            fade_len: (SWITCH_SECONDS * sample_rate).round() as usize,
            ear: Ear::new(sample_rate, asset.open_notes),
            open_length,
            length_times_hz,
            set_string: g.string,
            set_position: g.bow_position,
            set_finger_hz: None,
            set_press: 0.0,
            set_harmonic: None,
            touch_share: 0.0,
            touch_samples: (TOUCH_SECONDS * sample_rate).max(1.0),
            law: g.law,
            force_scale: 1.0,
            counter: 0,
            quiet: 0,
            idle_after: (IDLE_SECONDS * sample_rate).round() as usize,
            idle: true,
            bow_as_given: BowAsGiven::default(),
            fixed_mics: false,
            last: VoiceSample {
                receiver_velocity: Some(0.0),
                ..VoiceSample::default()
            },
            played: BowInput::default(),
            wanted_hz: 0.0,
        })
    }

    /// The open pitch of `string` (Hz) on this model: the string's own, from its tension,
    /// tuned to the A4 reference.
    pub fn open_hz(&self, string: StringId) -> f64 {
        self.reference_ratio() * self.length_times_hz[string.index()]
            / self.open_length[string.index()]
    }

    /// Highest pitch `string` plays with the bow at `bow_position` (Hz).
    pub fn highest_hz(&self, string: StringId, bow_position: f64) -> f64 {
        self.reference_ratio() * self.length_times_hz[string.index()]
            / (bow_position + FINGER_CLEARANCE).max(1e-3)
    }

    /// Tunes the open strings to an A4 reference (Hz, within [`A4_RANGE`]): each string's
    /// note moves by the reference's ratio to 440 Hz (the erhu's outer string to the A4
    /// itself, as table 1 tunes it to 440 Hz). The pegs turn there at
    /// [`RETUNE_CENTS_PER_SECOND`].
    pub fn tune_strings(&mut self, a4_hz: f64) {
        let a4 = if a4_hz.is_finite() {
            a4_hz.clamp(*A4_RANGE.start(), *A4_RANGE.end())
        } else {
            A4_HZ
        };
        self.reference_cents = 1200.0 * (a4 / A4_HZ).log2();
        if self.idle {
            // Nothing sounds: tuned before the next note, as a player tunes between pieces.
            self.apply_reference(self.reference_cents);
        }
    }

    /// The A4 the strings are tuned to now (Hz): where the pegs have turned them.
    pub fn strings_a4_hz(&self) -> f64 {
        A4_HZ * self.reference_ratio()
    }

    fn reference_ratio(&self) -> f64 {
        self.reference_ratio
    }

    /// Turns the pegs' reference to `cents` from table 1's tuning.
    fn apply_reference(&mut self, cents: f64) {
        self.reference_applied = cents;
        self.reference_ratio = (cents / 1200.0).exp2();
    }

    /// The finger correction the ear has learned for `pitch_hz` on `string` (cents).
    pub fn correction_cents(&self, string: StringId, pitch_hz: f64) -> f64 {
        self.ear.correction_cents(string, pitch_hz)
    }

    /// Whether the bow slipped on the sounding model in the last sample (one slip per period
    /// is Helmholtz motion).
    pub fn slipping(&self) -> bool {
        self.voices[self.active].strings().slipping()
    }

    /// Whether the voice is resting (bow off, sound died away, nothing computed).
    pub fn is_idle(&self) -> bool {
        self.idle
    }

    /// Sounding length of `string` on the model playing now (m): where the finger stops it,
    /// or the open length.
    pub fn sounding_length(&self, string: StringId) -> f64 {
        self.voices[self.active].strings().length(string)
    }

    /// Turns the player's ear on (the default) or off. Off, the pegs stay at table 1's
    /// tensions and the finger stops each note where the ideal string's formula puts it: the
    /// model's own intonation, uncorrected.
    pub fn set_ear(&mut self, on: bool) {
        self.ear.set_hearing(on);
    }

    /// The largest correction (cents, finger or peg) the ear has applied since the last
    /// reset: how far the model's own intonation was off where it played.
    pub fn largest_correction_cents(&self) -> f64 {
        self.ear.largest_correction_cents()
    }

    /// The peg's correction the ear has learned for `string` (cents).
    pub fn peg_cents(&self, string: StringId) -> f64 {
        self.ear.peg_cents(string)
    }

    /// Sounding length the finger leaves for `hz` on `string` (m). The peg raises the wave
    /// speed by its ratio, and the finger's place for a pitch with it.
    fn finger_length(&self, string: StringId, hz: f64) -> f64 {
        let open = self.open_length[string.index()];
        if !(hz.is_finite() && hz > 0.0) {
            return open;
        }
        let peg = (self.set_peg[string.index()] / 1200.0).exp2();
        (peg * self.length_times_hz[string.index()] / hz).min(open)
    }

    /// Applies the pegs, the finger (stopping, or touching for `harmonic`) and the bow of
    /// `g` to one voice, with one refresh of its interface solve.
    fn place(
        &mut self,
        voice: usize,
        g: &Gesture,
        finger_hz: Option<f64>,
        press: f64,
        harmonic: Option<u8>,
    ) {
        let mut tension = [0, 1].map(|i| {
            let ratio = (self.set_peg[i] / 1200.0).exp2();
            self.nominal_tension[i] * ratio * ratio
        });
        tension[g.string.index()] *= (2.0 * press / 1200.0).exp2();
        // Open is the nut's length, whatever the peg: a finger a hair from the nut would
        // stop the string there, and its held end pumps energy.
        let length = match finger_hz {
            Some(hz) => self.finger_length(g.string, hz),
            None => self.open_length[g.string.index()],
        };
        let impedance_scale = self.impedance_scale[g.string.index()];
        let (bow_position, force_scale) = match harmonic {
            Some(n) => harmonic_bow(
                g.bow_position,
                length / f64::from(n),
                impedance_scale,
                self.bow_as_given,
            ),
            None => played_bow(
                g.bow_position,
                length,
                self.open_length[g.string.index()],
                impedance_scale,
                self.bow_as_given,
            ),
        };
        let touch = harmonic.map(|n| length * (1.0 - 1.0 / f64::from(n)));
        // The finger has left the other string: it sounds open.
        let mut lengths = self.open_length;
        lengths[g.string.index()] = length;
        let strings = self.voices[voice].strings_mut();
        strings.place(&Placement {
            tension,
            length: lengths,
            bowed: g.string,
            bow_position,
            touch,
        });
        strings.set_law(g.law);
        self.force_scale = force_scale;
    }

    /// Takes the bow's position or force as the gestures give them, from the next
    /// placement on (see [`BowAsGiven`]).
    pub fn set_bow_as_given(&mut self, as_given: BowAsGiven) {
        self.bow_as_given = as_given;
        self.unplaced = true;
    }

    /// Places microphones at `positions` (at most eight) on every voice that hears the air,
    /// where the gestures' pair no longer moves them. Allocates nothing; an error if a
    /// position is inside the body's sphere or too far.
    pub fn set_microphones(&mut self, positions: &[[f64; 3]]) -> Result<(), CoupledError> {
        for voice in &mut self.voices {
            let strings = voice.strings_mut();
            if !strings.hears_air() {
                continue;
            }
            strings.set_microphone_advance(0.0);
            for (i, &at) in positions.iter().enumerate() {
                strings.set_microphone(i, at)?;
            }
        }
        self.fixed_mics = true;
        Ok(())
    }

    /// A resting voice's sample: everything still (the receiver too, where there is a body).
    fn silence(&self) -> VoiceSample {
        let has_body = self.voices[self.active].model() != Model::Kishi;
        VoiceSample {
            receiver_velocity: has_body.then_some(0.0),
            ..VoiceSample::default()
        }
    }

    /// The sounding voice's last sample: the bow point, the contact, the bridge force, the
    /// receiver and the microphones' pressures.
    pub fn last_sample(&self) -> &VoiceSample {
        &self.last
    }

    /// The bow as the sounding voice plays it, for the editor's Schelleng diagram: the
    /// bowed string, its sounding length (on a harmonic the loop at the bridge, whose
    /// fundamental is the harmonic), the bow's place, force and speed as played, and the
    /// string's impedance, the friction's `μ_s - μ_d` and Schelleng's resistance from the
    /// decay of the sounding mode on the string alone (the body's losses, which the
    /// diagram's renders measure, are left out: the minimum force shown is the string's own).
    /// Nothing is bowing (`string: None`) while the instrument rests.
    pub fn bow_view(&self) -> BowView {
        let strings = self.strings();
        let st = strings.bowed();
        let open_length = self.open_length[st.index()];
        let partial = self.set_harmonic.map_or(1, usize::from);
        let length = strings.length(st) / partial as f64;
        let segment = strings.segment(st, Axis::Y);
        let impedance = strings.bowed_impedance();
        let sigma = segment.decay_rate(partial - 1);
        let f0 = segment.omega.get(partial - 1).copied().unwrap_or(0.0) / std::f64::consts::TAU;
        BowView {
            string: (!self.idle).then_some(st),
            wanted_hz: self.wanted_hz,
            length,
            open_length,
            bow_position: strings.placement().bow_position,
            bow_force: self.played.force,
            bow_speed: self.played.speed,
            impedance,
            dmu: self.law.mu_s - self.law.mu_d,
            resistance: termination_resistance(impedance, f0, sigma),
            open_hz: StringId::BOTH.map(|s| self.open_hz(s) / self.reference_ratio()),
            ..BowView::default()
        }
    }

    /// The bow's speed as last played (m/s, signed).
    pub fn played_speed(&self) -> f64 {
        self.played.speed
    }

    /// What this sample rate can hold: the highest mode it steps and the body modes kept.
    pub fn rate_limits(&self) -> RateLimits {
        RateLimits {
            sample_rate: self.sample_rate,
            highest_mode_hz: super::trapezoid::MAX_FREQ_FRACTION * self.sample_rate,
            // The models with a moving body: the rigid ones keep all they have.
            receiver_share: self
                .voices
                .iter()
                .map(|v| v.strings().receiver_share())
                .fold(1.0, f64::min),
        }
    }

    /// The sounding voice's strings, read-only.
    pub fn strings(&self) -> &Coupled {
        self.voices[self.active].strings()
    }

    /// Places every voice's microphones where `mics` stands them, when it moves.
    fn place_mics(&mut self, mics: MicPair) {
        if self.fixed_mics || self.set_mics == Some(mics) {
            return;
        }
        self.set_mics = Some(mics);
        let positions = mics.positions();
        for voice in &mut self.voices {
            let strings = voice.strings_mut();
            if !strings.hears_air() {
                continue;
            }
            strings.set_microphone_advance(mics.advance());
            for (i, &at) in positions.iter().enumerate() {
                // The pair's ranges keep it outside the body's sphere on the embedded asset;
                // on another where a position is refused, that microphone stays put.
                let _ = strings.set_microphone(i, at);
            }
        }
    }

    /// Renders one sample of `g`: the left and right channels.
    pub fn step(&mut self, g: &Gesture) -> [f64; 2] {
        let (_, force, _) = g.bow.sanitized();
        let pluck = if g.pluck.is_finite() {
            g.pluck.clamp(-MAX_PLUCK, MAX_PLUCK)
        } else {
            0.0
        };
        let touched = force > 0.0 || pluck != 0.0;
        if g.output != self.output {
            // The outputs are heard from the same sample of the same voice: a short fade
            // from one to the other, no restart; a resting instrument has nothing to fade.
            self.output_fading = (!self.idle).then_some((self.output, self.fade_len));
            self.output = g.output;
        }
        self.place_mics(g.mics);
        let wanted = slot(g.model, g.damping);
        if wanted != self.active {
            // Fade the old model out; the new one starts at rest under the same gesture.
            self.fading = Some((self.active, self.fade_len));
            self.active = wanted;
            self.voices[wanted].reset();
            self.last = self.silence();
            self.unplaced = true;
            self.counter = 0;
        }
        if self.idle {
            if !touched {
                return [0.0; 2];
            }
            self.idle = false;
            self.quiet = 0;
            self.ear.restart();
            self.counter = 0;
        }
        // A light finger leaves the string open.
        let harmonic = g.harmonic.filter(|n| HARMONICS.contains(n));
        // An open string is tuned by its peg: the ear's correction goes to its tension.
        if self.counter == 0 {
            let step = self.retune_step;
            let moved = (self.reference_cents - self.reference_applied).clamp(-step, step);
            if moved != 0.0 {
                self.apply_reference(self.reference_applied + moved);
            }
        }
        let open = harmonic.is_some()
            || g.pitch_hz <= self.reference_ratio() * self.open_limit_hz[g.string.index()];
        if self.counter == 0 {
            self.ear
                .move_hand(g.string, g.pitch_hz, open, CONTROL_INTERVAL);
            let finger_hz = (!open).then(|| self.ear.finger_hz(g.string, g.pitch_hz));
            let press = pressed_cents(g.press_cents, open);
            let pegs = StringId::BOTH.map(|st| self.ear.peg_cents(st) + self.reference_applied);
            // A light finger lifting stays where it was until its damping has faded, unless
            // a finger now stops the string.
            if !open {
                self.touch_share = 0.0;
            }
            let touched = harmonic.or(self.set_harmonic.filter(|_| self.touch_share > 0.0));
            let changed = touched != self.set_harmonic
                || g.string != self.set_string
                || g.bow_position != self.set_position
                || self.set_finger_hz != Some(finger_hz)
                || press != self.set_press
                || pegs != self.set_peg
                || g.law != self.law;
            if changed || self.unplaced {
                self.set_peg = pegs;
                if g.string != self.set_string {
                    self.ear.restart();
                }
                // One refresh a voice: the voice switched to is placed once, the one fading
                // out only when the player moves, not at every tick of the fade.
                self.place(self.active, g, finger_hz, press, touched);
                if let Some((old, _)) = self.fading.filter(|_| changed) {
                    self.place(old, g, finger_hz, press, touched);
                }
                self.unplaced = false;
                self.set_string = g.string;
                self.set_position = g.bow_position;
                self.set_finger_hz = Some(finger_hz);
                self.set_press = press;
                self.set_harmonic = touched;
                self.law = g.law;
            }
        }
        // The finger lands once it is placed, and leaves before it is lifted off.
        self.ramp_touch(harmonic.is_some() && self.set_harmonic.is_some());
        self.counter = (self.counter + 1) % CONTROL_INTERVAL;
        // A voice fading in starts at rest: its bow comes in with the fade, as a stroke's
        // attack, not at full speed and force at once (an abrupt start's first slips would
        // be the loudest steps of the switch).
        let played = BowInput {
            force: self.force_scale * g.bow.force,
            ..g.bow
        };
        let bow = match self.fading {
            Some((_, left)) => {
                let r = 1.0 - left as f64 / self.fade_len.max(1) as f64;
                BowInput {
                    speed: r * played.speed,
                    force: r * played.force,
                    ..played
                }
            }
            None => played,
        };
        self.played = bow;
        self.wanted_hz = match self.set_harmonic {
            Some(n) => f64::from(n) * self.open_hz(g.string),
            None => g.pitch_hz,
        };
        let mut out = self.sound(self.active, bow, pluck);
        // The ear expects the pitch the pressure raises; it corrects only the finger. A
        // harmonic's pitch is the open string's partial, which no finger corrects.
        if self.set_harmonic.is_none() && g.by_ear {
            self.ear.listen(
                g.string,
                g.pitch_hz * (self.set_press / 1200.0).exp2(),
                force > 0.0 && self.voices[self.active].strings().slipping(),
                open,
                force,
            );
        }
        if let Some((old, left)) = self.fading {
            let w = left as f64 / self.fade_len.max(1) as f64;
            let faded = self.sound(old, played, pluck);
            out = [0, 1].map(|c| (1.0 - w) * out[c] + w * faded[c]);
            self.fading = (left > 1).then_some((old, left - 1));
        }
        if let Some((old, left)) = self.output_fading {
            self.output_fading = (left > 1).then_some((old, left - 1));
        }
        if !out.iter().all(|x| x.is_finite()) {
            // Unreachable with sanitised inputs; if it ever happens, fall silent, not loud.
            self.reset();
            return [0.0; 2];
        }
        self.watch_silence(out, touched);
        out
    }

    /// Moves a light finger's damping one sample towards full (`on`) or none, on the
    /// sounding voice and the one fading out: sample by sample, since a ringing string's
    /// velocity under the finger turns each step of damping into a step of force.
    fn ramp_touch(&mut self, on: bool) {
        let step = 1.0 / self.touch_samples;
        self.touch_share = if on {
            (self.touch_share + step).min(1.0)
        } else {
            (self.touch_share - step).max(0.0)
        };
        let share = self.touch_share;
        let voices = [Some(self.active), self.fading.map(|(old, _)| old)];
        for v in voices.into_iter().flatten() {
            let strings = self.voices[v].strings_mut();
            strings.set_touch_damping(share * TOUCH_IMPEDANCES);
        }
    }

    /// One sample of voice `v` as the instrument outputs it (left, right), at the outputs'
    /// common loudness, faded from the previous output after a change of output.
    fn sound(&mut self, v: usize, bow: BowInput, pluck: f64) -> [f64; 2] {
        let voice = &mut self.voices[v];
        voice.strings_mut().set_pluck(pluck);
        let sample = voice.step(bow);
        if v == self.active {
            self.last = sample;
        }
        let hears = voice.strings().hears_air();
        let axes = voice.axes();
        let now = heard(self.output, &sample, axes, hears);
        match self.output_fading {
            Some((old, left)) => {
                let w = left as f64 / self.fade_len.max(1) as f64;
                let before = heard(old, &sample, axes, hears);
                [0, 1].map(|c| (1.0 - w) * now[c] + w * before[c])
            }
            None => now,
        }
    }

    fn watch_silence(&mut self, out: [f64; 2], touched: bool) {
        let level = out[0].abs().max(out[1].abs());
        if touched || level > IDLE_LEVEL {
            self.quiet = 0;
            return;
        }
        self.quiet += 1;
        if self.quiet >= self.idle_after && self.fading.is_none() {
            // Died away: stop computing, and clear states that would otherwise decay into
            // denormals.
            self.voices[self.active].reset();
            self.last = self.silence();
            self.idle = true;
        }
    }

    /// Silences everything and forgets what the ear learned, so a reset instrument renders
    /// exactly as a new one.
    pub fn reset(&mut self) {
        self.voices.iter_mut().for_each(Voice::reset);
        self.fading = None;
        self.output_fading = None;
        self.unplaced = self.bench_tuned;
        self.idle = true;
        self.last = self.silence();
        self.ear.reset();
        self.counter = 0;
        self.set_finger_hz = None;
        self.set_press = 0.0;
        self.set_harmonic = None;
        self.touch_share = 0.0;
        self.voices
            .iter_mut()
            .for_each(|v| v.strings_mut().set_touch_damping(0.0));
        self.set_peg = [0.0; 2];
        self.apply_reference(self.reference_cents);
        self.force_scale = 1.0;
    }
}
