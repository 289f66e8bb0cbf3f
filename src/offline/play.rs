//! A whole performance played headless: a [`Timeline`] of MIDI messages through the same
//! [`Player`] the plugin runs, each sample handed to a sink as it is made (so a long piece
//! is streamed, never held).

use crate::engine::instrument::{Instrument, InstrumentError};
use crate::engine::mapping::Mapping;
use crate::engine::performer::{Controls, Event, PLAYED_BODY_MAX_HZ, Player};
use crate::engine::tuning::Tuning;
use crate::modal::asset::{Medium, ValidAsset};

use super::midi::Timeline;

/// Lowest and highest sample rates a performance renders at (Hz).
pub const SAMPLE_RATES: (f64, f64) = (22_050.0, 384_000.0);
/// Longest ring after the last event (s).
pub const MAX_TAIL: f64 = 30.0;

/// How a performance is played.
#[derive(Clone, Copy, Debug)]
pub struct PlaySettings {
    pub sample_rate: f64,
    /// The parameters, held for the whole performance.
    pub controls: Controls,
    /// The output level (a gain).
    pub level: f32,
    /// After the last event, the sound rings until it dies away, at most this long (s).
    pub tail: f64,
    /// The pitch each key sounds: equal temperament at A4 = 440 Hz as the plugin plays by
    /// default, another A4, or a Scala scale. A key the tuning leaves silent plays nothing.
    pub tuning: Tuning,
    /// How the file's controllers drive the bow and the finger (the plugin's default: the
    /// keyboard profile).
    pub mapping: Mapping,
}

#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    #[error("the sample rate {0} Hz is outside {lo} to {hi} Hz", lo = SAMPLE_RATES.0, hi = SAMPLE_RATES.1)]
    SampleRate(f64),
    #[error("the tail {0} s is outside 0 to {MAX_TAIL} s")]
    Tail(f64),
    #[error(transparent)]
    Instrument(#[from] InstrumentError),
    #[error("writing the sound: {0}")]
    Write(#[from] std::io::Error),
}

/// What was played.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Played {
    pub samples: u64,
    /// Largest magnitude of any sample.
    pub peak: f32,
    /// The body played in vacuo: the asset has no air (its microphone output is the skin's
    /// velocity, as the plugin's).
    pub in_vacuo: bool,
}

/// Plays `timeline` on `asset`: every stereo sample goes to `sink`, and `progress` hears
/// (samples done, samples at most) now and then.
pub fn play(
    asset: &ValidAsset,
    timeline: &Timeline,
    settings: &PlaySettings,
    mut sink: impl FnMut([f32; 2]) -> std::io::Result<()>,
    mut progress: impl FnMut(u64, u64),
) -> Result<Played, PlayError> {
    let fs = settings.sample_rate;
    if !(fs.is_finite() && (SAMPLE_RATES.0..=SAMPLE_RATES.1).contains(&fs)) {
        return Err(PlayError::SampleRate(fs));
    }
    if !(settings.tail.is_finite() && (0.0..=MAX_TAIL).contains(&settings.tail)) {
        return Err(PlayError::Tail(settings.tail));
    }
    let medium = asset.medium();
    let instrument = Instrument::new(asset, fs, PLAYED_BODY_MAX_HZ, medium)?;
    let mut player = Player::new(instrument, fs);
    player.tune_strings(settings.tuning.a4_hz());
    player.set_mapping(settings.mapping);
    let mut controls = settings.controls;
    let c = &mut controls;
    let most = timeline.end + (settings.tail * fs).round() as u64;
    let mut next = timeline.messages.iter().peekable();
    let mut tempi = timeline.tempi.iter().peekable();
    let mut played = Played {
        samples: 0,
        peak: 0.0,
        in_vacuo: medium == Medium::Vacuum,
    };
    for i in 0..most {
        // The file's tempo, for a tremolo synced to it.
        while let Some(&(_, bpm)) = tempi.next_if(|t| t.0 <= i) {
            c.tempo_bpm = bpm;
        }
        while let Some(m) = next.next_if(|m| m.sample <= i) {
            match m.event() {
                Some(Event::NoteOn { key, velocity, .. }) => {
                    if let Some(hz) = settings.tuning.hz(key) {
                        player.event(Event::NoteOn { key, hz, velocity }, c);
                    }
                }
                Some(e) => player.event(e, c),
                None => {}
            }
        }
        if i > timeline.end && player.is_silent() {
            break;
        }
        let y = player.sample(c, settings.level);
        played.peak = y.iter().fold(played.peak, |p, v| p.max(v.abs()));
        sink(y)?;
        played.samples += 1;
        if i % 8192 == 0 {
            progress(i, most);
        }
    }
    progress(played.samples, played.samples);
    Ok(played)
}
