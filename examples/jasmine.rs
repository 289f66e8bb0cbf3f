//! Writes `assets/jasmine.mid`, the demo piece `./scripts/demo` plays with `erhu play`: the
//! opening phrases of "Mo Li Hua" (Jasmine Flower), a Chinese folk song of the 18th century
//! (public domain), in D for the erhu (its 1 is the inner string's open D4), with what an
//! erhu player brings to it: legato slides between neighbouring notes, pressing vibrato
//! swelling on the long notes, a trill, and a close on the 1 an octave up: a natural harmonic
//! (the inner string touched at its middle), then plucked.
//!
//! `cargo run --example jasmine` rewrites the file.

use midly::num::{u4, u7, u15, u24, u28};
use midly::{Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

/// Ticks a quarter note.
const Q: u32 = 480;

/// Jianpu degree (1-7, +7 an octave up) to the MIDI key in D major.
fn key(degree: i32) -> u8 {
    const D_MAJOR: [u8; 7] = [62, 64, 66, 67, 69, 71, 73];
    let (octave, step) = ((degree - 1).div_euclid(7), (degree - 1).rem_euclid(7));
    (i32::from(D_MAJOR[step as usize]) + 12 * octave) as u8
}

/// One note of the melody: degree, length in ticks, and whether it slides into the next.
struct Note(i32, u32, bool);

fn main() -> std::io::Result<()> {
    let e = Q / 2;
    let s = Q / 4;
    // Degrees: 3 = F#4, 5 = A4, 6 = B4, 8 = D5 (1 an octave up).
    #[rustfmt::skip]
    let phrase_a = [
        Note(3, e, false), Note(3, s, false), Note(5, s, true), Note(6, s, false),
        Note(8, s, false), Note(8, s, true), Note(6, s, false),
        Note(5, e, false), Note(5, s, true), Note(6, s, false), Note(5, Q, false),
    ];
    #[rustfmt::skip]
    let phrase_b = [
        Note(5, e, false), Note(5, e, false), Note(5, e, true), Note(3, s, false), Note(5, s, false),
        Note(6, e, false), Note(6, e, true), Note(5, Q, false),
        Note(3, e, true), Note(2, s, false), Note(3, s, true), Note(5, e, false), Note(3, s, true),
        Note(2, s, false),
    ];
    let cadence = [Note(1, e, false), Note(1, s, true), Note(2, s, false)];

    let mut events: Vec<(u32, TrackEventKind<'static>)> = Vec::new();
    let on = |k: u8, v: u8| TrackEventKind::Midi {
        channel: u4::new(0),
        message: MidiMessage::NoteOn {
            key: u7::new(k),
            vel: u7::new(v),
        },
    };
    let off = |k: u8| TrackEventKind::Midi {
        channel: u4::new(0),
        message: MidiMessage::NoteOff {
            key: u7::new(k),
            vel: u7::new(0),
        },
    };
    let cc = |number: u8, value: u8| TrackEventKind::Midi {
        channel: u4::new(0),
        message: MidiMessage::Controller {
            controller: u7::new(number),
            value: u7::new(value),
        },
    };
    let keyswitch = |events: &mut Vec<(u32, TrackEventKind<'static>)>, at: u32, k: u8| {
        events.push((at.saturating_sub(20), on(k, 100)));
        events.push((at.saturating_sub(10), off(k)));
    };
    events.push((
        0,
        TrackEventKind::Meta(MetaMessage::Tempo(u24::new(900_000))),
    ));
    // Pressing vibrato, and slides that start fast and settle.
    keyswitch(&mut events, 20, 44);
    keyswitch(&mut events, 20, 47);
    let mut t = Q / 4;
    let play = |events: &mut Vec<(u32, TrackEventKind<'static>)>, t: &mut u32, notes: &[Note]| {
        for (i, Note(degree, length, slide)) in notes.iter().enumerate() {
            let k = key(*degree);
            // Long notes swell into vibrato; short ones are plain.
            let vibrato = if *length >= Q { 90 } else { 0 };
            let at = *t;
            events.push((at, cc(1, 0)));
            events.push((at, on(k, 80 + (i % 3) as u8 * 10)));
            if vibrato > 0 {
                events.push((at + length / 3, cc(1, vibrato / 2)));
                events.push((at + 2 * length / 3, cc(1, vibrato)));
            }
            // A slide holds the note into the next (legato); otherwise a small gap.
            let end = if *slide {
                at + length + 30
            } else {
                at + length - 30
            };
            events.push((end, off(k)));
            *t += length;
        }
    };
    play(&mut events, &mut t, &phrase_a);
    play(&mut events, &mut t, &phrase_a);
    play(&mut events, &mut t, &phrase_b);
    play(&mut events, &mut t, &cadence);
    // A trill on the 2 before the last 1, then the 1 held, then D5 as a harmonic and plucked.
    keyswitch(&mut events, t, 38);
    events.push((t, on(key(2), 90)));
    events.push((t + Q - 30, off(key(2))));
    t += Q;
    keyswitch(&mut events, t, 36);
    events.push((t, on(key(1), 90)));
    events.push((t + Q / 2, cc(1, 60)));
    events.push((t + 2 * Q - 60, off(key(1))));
    events.push((t + 2 * Q - 60, cc(1, 0)));
    t += 2 * Q;
    keyswitch(&mut events, t, 39);
    events.push((t, on(key(8), 90)));
    events.push((t + 2 * Q - 60, off(key(8))));
    t += 2 * Q;
    keyswitch(&mut events, t, 41);
    events.push((t, on(key(8), 110)));
    events.push((t + Q, off(key(8))));
    events.sort_by_key(|(tick, _)| *tick);

    let mut last = 0;
    let mut track: Vec<TrackEvent> = events
        .into_iter()
        .map(|(tick, kind)| {
            let delta = tick - last;
            last = tick;
            TrackEvent {
                delta: u28::new(delta),
                kind,
            }
        })
        .collect();
    track.push(TrackEvent {
        delta: u28::new(Q),
        kind: TrackEventKind::Meta(MetaMessage::EndOfTrack),
    });
    let smf = Smf {
        header: Header::new(Format::SingleTrack, Timing::Metrical(u15::new(Q as u16))),
        tracks: vec![track],
    };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/jasmine.mid");
    smf.save(path)?;
    println!("wrote {path}");
    Ok(())
}
