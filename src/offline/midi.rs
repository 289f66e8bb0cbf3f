//! Standard MIDI Files (formats 0 and 1) read into timed channel messages: the tracks merged
//! in time order, ticks turned into samples through the file's tempo map (or its SMPTE
//! timing), and each message decoded into the performer's terms as a host decodes MIDI.

use midly::{Format, MetaMessage, MidiMessage, Smf, Timing, TrackEventKind};

use crate::engine::performer::{Event, equal_tempered_hz};
use crate::engine::technique::keyswitch;

/// A performance's longest length: a longer file is refused rather than rendered for hours.
pub const MAX_SECONDS: f64 = 3600.0;
/// MIDI's default tempo: 120 beats a minute.
const DEFAULT_MICROSECONDS_PER_BEAT: f64 = 500_000.0;

/// A channel message at a sample: its status byte and data bytes, as a host would pass it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timed {
    pub sample: u64,
    pub bytes: [u8; 3],
}

impl Timed {
    /// The performer's event for this message.
    pub fn event(&self) -> Option<Event> {
        decode(self.bytes)
    }
}

/// A file's channel messages in the order they play.
#[derive(Clone, Debug, Default)]
pub struct Timeline {
    pub messages: Vec<Timed>,
    /// The sample of the last event of any kind (an end-of-track after the last note too).
    pub end: u64,
    pub tracks: usize,
    /// How many notes it plays (keyswitches are not notes).
    pub notes: usize,
    /// The tempo map: from each sample on, quarter notes a minute (120 before the first).
    pub tempi: Vec<(u64, f64)>,
}

#[derive(Debug, thiserror::Error)]
pub enum MidiError {
    #[error("not a readable Standard MIDI File: {0}")]
    Parse(String),
    #[error("a format-2 file (independent sequences) is not played; save it as format 0 or 1")]
    Sequential,
    #[error("channel {0} is not a MIDI channel (1-16)")]
    Channel(u8),
    #[error("the file lasts {0:.0} s; at most {MAX_SECONDS} s are played")]
    TooLong(f64),
    #[error("the sample rate {0} Hz is out of range")]
    SampleRate(f64),
}

/// Reads `bytes` as a Standard MIDI File into messages at `sample_rate`, all channels or
/// only `channel` (1-16).
pub fn read(bytes: &[u8], sample_rate: f64, channel: Option<u8>) -> Result<Timeline, MidiError> {
    if !(sample_rate.is_finite() && sample_rate > 0.0) {
        return Err(MidiError::SampleRate(sample_rate));
    }
    if let Some(c) = channel
        && !(1..=16).contains(&c)
    {
        return Err(MidiError::Channel(c));
    }
    let smf = Smf::parse(bytes).map_err(|e| MidiError::Parse(e.to_string()))?;
    if smf.header.format == Format::Sequential {
        return Err(MidiError::Sequential);
    }
    // Every track's events at absolute ticks; a stable sort keeps, at one tick, the tracks'
    // order and each track's own.
    let mut events = Vec::new();
    for (track, list) in smf.tracks.iter().enumerate() {
        let mut tick = 0u64;
        for e in list {
            tick += u64::from(u32::from(e.delta));
            events.push((tick, track, e.kind));
        }
    }
    events.sort_by_key(|&(tick, track, _)| (tick, track));

    let seconds_per_tick = |tempo: f64| match smf.header.timing {
        Timing::Metrical(per_beat) => tempo * 1e-6 / f64::from(u16::from(per_beat).max(1)),
        Timing::Timecode(fps, per_frame) => {
            1.0 / (f64::from(fps.as_f32()) * f64::from(per_frame.max(1)))
        }
    };
    let mut timeline = Timeline {
        tracks: smf.tracks.len(),
        ..Timeline::default()
    };
    let (mut last_tick, mut seconds) = (0u64, 0.0f64);
    let mut per_tick = seconds_per_tick(DEFAULT_MICROSECONDS_PER_BEAT);
    for (tick, _, kind) in events {
        seconds += (tick - last_tick) as f64 * per_tick;
        last_tick = tick;
        if seconds > MAX_SECONDS {
            return Err(MidiError::TooLong(seconds));
        }
        let sample = (seconds * sample_rate).round() as u64;
        timeline.end = sample;
        match kind {
            // A tempo change holds from its own tick on (SMPTE timing ignores it).
            TrackEventKind::Meta(MetaMessage::Tempo(t)) => {
                let microseconds_per_beat = f64::from(u32::from(t)).max(1.0);
                per_tick = seconds_per_tick(microseconds_per_beat);
                timeline.tempi.push((sample, 60e6 / microseconds_per_beat));
            }
            TrackEventKind::Midi {
                channel: c,
                message,
            } => {
                if channel.is_some_and(|want| u8::from(c) + 1 != want) {
                    continue;
                }
                let bytes = encode(u8::from(c), message);
                if let Some(Event::NoteOn { key, .. }) = decode(bytes)
                    && keyswitch(key).is_none()
                {
                    timeline.notes += 1;
                }
                timeline.messages.push(Timed { sample, bytes });
            }
            _ => {}
        }
    }
    Ok(timeline)
}

/// A channel message's bytes (one data byte padded with zero).
fn encode(channel: u8, message: MidiMessage) -> [u8; 3] {
    let c = channel & 0x0f;
    match message {
        MidiMessage::NoteOff { key, vel } => [0x80 | c, key.into(), vel.into()],
        MidiMessage::NoteOn { key, vel } => [0x90 | c, key.into(), vel.into()],
        MidiMessage::Aftertouch { key, vel } => [0xa0 | c, key.into(), vel.into()],
        MidiMessage::Controller { controller, value } => {
            [0xb0 | c, controller.into(), value.into()]
        }
        MidiMessage::ProgramChange { program } => [0xc0 | c, program.into(), 0],
        MidiMessage::ChannelAftertouch { vel } => [0xd0 | c, vel.into(), 0],
        MidiMessage::PitchBend { bend } => {
            let raw = u16::from(bend.0);
            [0xe0 | c, (raw & 0x7f) as u8, (raw >> 7) as u8]
        }
    }
}

/// A channel message in the performer's terms, with the arithmetic a host's MIDI input uses
/// (nice-plug's: 7-bit values over 127 and the 14-bit bend over 16383, in `f32`), so a file
/// plays the samples a host playing it would. `None` for what the performer does not play.
pub fn decode(bytes: [u8; 3]) -> Option<Event> {
    let seven = |b: u8| f64::from(f32::from(b & 0x7f) / 127.0);
    let [status, a, b] = bytes;
    Some(match status & 0xf0 {
        0x90 if b & 0x7f != 0 => Event::NoteOn {
            key: a & 0x7f,
            hz: equal_tempered_hz(a & 0x7f),
            velocity: seven(b),
        },
        0x80 | 0x90 => Event::NoteOff { key: a & 0x7f },
        0xa0 => Event::Pressure(seven(b)),
        0xb0 => Event::controller(a & 0x7f, seven(b))?,
        0xd0 => Event::Pressure(seven(a)),
        0xe0 => {
            let raw = u16::from(a & 0x7f) | (u16::from(b & 0x7f) << 7);
            Event::PitchBend(2.0 * f64::from(f32::from(raw) / 16383.0) - 1.0)
        }
        _ => return None,
    })
}
