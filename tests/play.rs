//! Standard MIDI Files played headless (`offline::midi`, `offline::play`): the file's timing
//! (tempo map, SMPTE, format 0 and 1, running status), its messages decoded as the plugin's
//! host input decodes them, and the samples identical to the plugin's through the CLAP ABI
//! given the same MIDI messages.

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::engine::performer::{Controls, Event};
use erhu::engine::tuning::Tuning;
use erhu::modal::asset::ModalAsset;
use erhu::offline::midi::{self, MidiError, Timeline};
use erhu::offline::play::{PlaySettings, play};
use midly::num::{u4, u7, u15, u24, u28};
use midly::{
    Format, Header, MetaMessage, MidiMessage, PitchBend, Smf, Timing, TrackEvent, TrackEventKind,
};
use nice_plug::prelude::NoteEvent;

const FS: f64 = 48_000.0;

fn midi(channel: u8, message: MidiMessage) -> TrackEventKind<'static> {
    TrackEventKind::Midi {
        channel: u4::new(channel),
        message,
    }
}

fn on(channel: u8, key: u8, vel: u8) -> TrackEventKind<'static> {
    midi(
        channel,
        MidiMessage::NoteOn {
            key: u7::new(key),
            vel: u7::new(vel),
        },
    )
}

fn off(channel: u8, key: u8) -> TrackEventKind<'static> {
    midi(
        channel,
        MidiMessage::NoteOff {
            key: u7::new(key),
            vel: u7::new(0),
        },
    )
}

fn tempo(microseconds_per_beat: u32) -> TrackEventKind<'static> {
    TrackEventKind::Meta(MetaMessage::Tempo(u24::new(microseconds_per_beat)))
}

/// A file of `tracks`, each a list of (absolute tick, event); midly writes it with running
/// status.
fn smf(
    format: Format,
    timing: Timing,
    tracks: Vec<Vec<(u32, TrackEventKind<'static>)>>,
) -> Vec<u8> {
    let tracks = tracks
        .into_iter()
        .map(|events| {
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
                delta: u28::new(0),
                kind: TrackEventKind::Meta(MetaMessage::EndOfTrack),
            });
            track
        })
        .collect();
    let file = Smf {
        header: Header::new(format, timing),
        tracks,
    };
    let mut bytes = Vec::new();
    file.write_std(&mut bytes).unwrap();
    bytes
}

fn metrical(ticks_per_beat: u16) -> Timing {
    Timing::Metrical(u15::new(ticks_per_beat))
}

fn note_samples(t: &Timeline) -> Vec<u64> {
    t.messages
        .iter()
        .filter(|m| matches!(m.event(), Some(Event::NoteOn { .. })))
        .map(|m| m.sample)
        .collect()
}

#[test]
fn a_format_1_files_tempo_map_places_its_notes() {
    // 480 ticks a beat; 120 bpm for two beats (1 s), then 240 bpm (a beat is 0.25 s). The
    // tempo track is track 0, the notes track 1.
    let bytes = smf(
        Format::Parallel,
        metrical(480),
        vec![
            vec![(0, tempo(500_000)), (960, tempo(250_000))],
            vec![
                (0, on(0, 62, 100)),
                (480, off(0, 62)),
                (960, on(0, 64, 100)),
                (1440, off(0, 64)),
                (1920, on(0, 66, 100)),
                (2400, off(0, 66)),
            ],
        ],
    );
    let t = midi::read(&bytes, FS, None).unwrap();
    assert_eq!(t.tracks, 2);
    assert_eq!(t.notes, 3);
    // 0 s; two beats at 0.5 s = 1 s; then two more at 0.25 s = 1.5 s; the last off 1.75 s.
    assert_eq!(note_samples(&t), [0, 48_000, 72_000]);
    assert_eq!(t.end, 84_000);
}

#[test]
fn format_0_and_smpte_timing_and_one_channel() {
    // 25 frames of 40 ticks: 1000 ticks a second, whatever the tempo says.
    let bytes = smf(
        Format::SingleTrack,
        Timing::Timecode(midly::Fps::Fps25, 40),
        vec![vec![
            (0, tempo(1_000_000)),
            (250, on(0, 69, 90)),
            (250, on(3, 57, 90)),
            (750, off(0, 69)),
            (1500, off(3, 57)),
        ]],
    );
    let all = midi::read(&bytes, FS, None).unwrap();
    assert_eq!(note_samples(&all), [12_000, 12_000]);
    let fourth = midi::read(&bytes, FS, Some(4)).unwrap();
    assert_eq!(fourth.notes, 1);
    assert_eq!(fourth.messages.len(), 2);
    assert_eq!(fourth.messages[1].sample, 72_000);
    assert!(matches!(
        midi::read(&bytes, FS, Some(0)),
        Err(MidiError::Channel(0))
    ));
    assert!(matches!(
        midi::read(&bytes, FS, Some(17)),
        Err(MidiError::Channel(17))
    ));
}

#[test]
fn bad_files_are_refused_with_a_reason() {
    let good = smf(
        Format::SingleTrack,
        metrical(96),
        vec![vec![(0, on(0, 62, 100)), (96, off(0, 62))]],
    );
    assert!(midi::read(&good, FS, None).is_ok());
    // Cut inside the track.
    let cut = &good[..good.len() - 5];
    assert!(matches!(
        midi::read(cut, FS, None),
        Err(MidiError::Parse(_))
    ));
    // A track whose length runs past the file's end.
    let mut long = good.clone();
    let at = long.windows(4).position(|w| w == b"MTrk").unwrap() + 4;
    long[at..at + 4].copy_from_slice(&10_000u32.to_be_bytes());
    let e = midi::read(&long, FS, None).unwrap_err();
    assert!(matches!(e, MidiError::Parse(_)), "{e}");
    // Not MIDI at all, and nothing.
    assert!(matches!(
        midi::read(b"RIFF....WAVE", FS, None),
        Err(MidiError::Parse(_))
    ));
    assert!(matches!(
        midi::read(&[], FS, None),
        Err(MidiError::Parse(_))
    ));
    // Format 2.
    let sequential = smf(Format::Sequential, metrical(96), vec![vec![], vec![]]);
    assert!(matches!(
        midi::read(&sequential, FS, None),
        Err(MidiError::Sequential)
    ));
    // Hours long: a delta of 2^28 - 1 ticks at 1 tick a beat at 120 bpm is 4 years.
    let endless = smf(
        Format::SingleTrack,
        metrical(1),
        vec![vec![(0, on(0, 62, 100)), ((1 << 28) - 1, off(0, 62))]],
    );
    assert!(matches!(
        midi::read(&endless, FS, None),
        Err(MidiError::TooLong(_))
    ));
    // Every prefix of a good file is a result or an error, never a panic.
    for n in 0..good.len() {
        let _ = midi::read(&good[..n], FS, None);
    }
}

#[test]
fn a_file_with_no_notes_plays_silence() {
    let bytes = smf(
        Format::Parallel,
        metrical(480),
        vec![vec![(0, tempo(500_000)), (960, tempo(600_000))]],
    );
    let t = midi::read(&bytes, FS, None).unwrap();
    assert_eq!(t.notes, 0);
    let settings = PlaySettings {
        sample_rate: FS,
        controls: Controls::default(),
        level: 0.5,
        tail: 0.5,
        tuning: Tuning::equal(440.0),
        mapping: erhu::engine::mapping::Mapping::default(),
    };
    let mut peak = 0.0f32;
    let played = play(
        &ModalAsset::embedded(),
        &t,
        &settings,
        |y| {
            peak = y.iter().fold(peak, |p, v| p.max(v.abs()));
            Ok(())
        },
        |_, _| {},
    )
    .unwrap();
    assert_eq!(peak, 0.0);
    assert_eq!(played.samples, t.end + 1);
}

/// Every channel message decodes as the plugin decodes the host's MIDI input
/// (nice-plug's `NoteEvent::from_midi`, then the plugin's own mapping).
#[test]
fn messages_decode_as_the_plugin_decodes_them() {
    for status in [0x80u8, 0x90, 0xa0, 0xb0, 0xc0, 0xd0, 0xe0] {
        for channel in [0u8, 9, 15] {
            for a in 0..128u8 {
                for b in 0..128u8 {
                    let bytes = [status | channel, a, b];
                    let host = NoteEvent::<()>::from_midi(0, &bytes).ok().and_then(|e| {
                        erhu::plugin::decode(&e, &erhu::engine::tuning::Tuning::equal(440.0))
                    });
                    assert_eq!(midi::decode(bytes), host, "{bytes:02x?}");
                }
            }
        }
    }
}

/// A phrase with a legato slide, a new stroke, mod wheel, expression, pitch bend and
/// pressure on two channels.
fn phrase() -> Vec<u8> {
    let cc = |number: u8, value: u8| {
        midi(
            0,
            MidiMessage::Controller {
                controller: u7::new(number),
                value: u7::new(value),
            },
        )
    };
    smf(
        Format::Parallel,
        metrical(480),
        vec![
            vec![(0, tempo(600_000))],
            vec![
                (0, cc(1, 40)),
                (10, on(0, 69, 90)),
                (500, on(0, 71, 70)),
                (520, off(0, 69)),
                (700, cc(11, 90)),
                (
                    800,
                    midi(
                        0,
                        MidiMessage::PitchBend {
                            bend: PitchBend::from_int(-3000),
                        },
                    ),
                ),
                (
                    900,
                    midi(0, MidiMessage::ChannelAftertouch { vel: u7::new(60) }),
                ),
                (1000, off(0, 71)),
                (1200, on(1, 62, 120)),
                (1700, off(1, 62)),
            ],
        ],
    )
}

#[test]
fn a_file_plays_the_samples_the_plugin_plays_through_clap() {
    let t = midi::read(&phrase(), FS, None).unwrap();
    let settings = PlaySettings {
        sample_rate: FS,
        controls: Controls::default(),
        level: erhu::plugin::settings::Settings::new().level(),
        tail: 0.2,
        tuning: Tuning::equal(440.0),
        mapping: erhu::engine::mapping::Mapping::default(),
    };
    let mut left = Vec::new();
    let played = play(
        &ModalAsset::embedded(),
        &t,
        &settings,
        |y| {
            left.push(y[0]);
            Ok(())
        },
        |_, _| {},
    )
    .unwrap();
    assert!(!played.in_vacuo);
    let timeline: Vec<(usize, host::Note)> = t
        .messages
        .iter()
        .map(|m| (m.sample as usize, host::Note::Midi(m.bytes)))
        .collect();
    // SAFETY: the entry is a static of the linked plugin crate.
    let mut plugin =
        unsafe { host::Instance::new(&erhu::plugin::clap_entry, c"erhu (linked)", FS, 512) }
            .expect("the plugin activates");
    let heard = plugin.render(&timeline, left.len(), 512);
    let rms = (left.iter().map(|v| v * v).sum::<f32>() / left.len() as f32).sqrt();
    assert!(rms > 1e-3, "the phrase sounds (RMS {rms})");
    let first_difference = left.iter().zip(&heard).position(|(a, b)| a != b);
    assert_eq!(first_difference, None, "the play and the plugin part");
}

fn erhu(args: &[&std::ffi::OsStr]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_erhu"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn wav(path: &std::path::Path) -> (hound::WavSpec, Vec<f32>) {
    let mut r = hound::WavReader::open(path).unwrap();
    let spec = r.spec();
    (spec, r.samples::<f32>().map(Result::unwrap).collect())
}

/// A short bowed note.
fn short_note() -> Vec<u8> {
    smf(
        Format::SingleTrack,
        metrical(480),
        vec![vec![(0, on(0, 69, 100)), (480, off(0, 69))]],
    )
}

#[test]
fn erhu_play_writes_the_plugins_stereo_with_its_parameters_and_presets() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("note.mid");
    std::fs::write(&input, short_note()).unwrap();
    let out = |name: &str| dir.path().join(name);
    let run = |args: &[&str], name: &str| {
        let mut all: Vec<&std::ffi::OsStr> = vec!["play".as_ref(), input.as_os_str()];
        let target = out(name);
        all.extend(args.iter().map(|a| std::ffi::OsStr::new(*a)));
        all.extend([
            "--out".as_ref(),
            target.as_os_str(),
            "--tail".as_ref(),
            "0.5".as_ref(),
        ]);
        let o = erhu(&all);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        wav(&target)
    };
    let (spec, mic) = run(&[], "mic.wav");
    assert_eq!((spec.channels, spec.sample_rate), (2, 48_000));
    assert_eq!(spec.sample_format, hound::SampleFormat::Float);
    // The note's half second, then the ring, cut at the tail.
    assert!(
        mic.len() / 2 > 24_000 && mic.len() / 2 <= 48_001,
        "{}",
        mic.len() / 2
    );
    let (_, skin) = run(&["--output", "skin"], "skin.wav");
    assert!(
        skin.chunks(2).all(|lr| lr[0] == lr[1]),
        "one output on both channels"
    );
    let (_, turned) = run(&["--param", "mic_angle=45"], "turned.wav");
    assert!(
        turned.chunks(2).any(|lr| lr[0] != lr[1]),
        "the pair differs off the axis"
    );
    // The output level is a gain: -12 dB against the default -6 dB.
    let (_, quiet) = run(&["--output", "skin", "--param", "level=-12"], "quiet.wav");
    let peak = |x: &[f32]| x.iter().fold(0.0f32, |p, v| p.max(v.abs()));
    let ratio = peak(&quiet) / peak(&skin);
    assert!((ratio - 10f32.powf(-6.0 / 20.0)).abs() < 1e-4, "{ratio}");
    // A preset sets the same parameters.
    let preset = dir.path().join("quiet.json");
    std::fs::write(
        &preset,
        r#"{"name": "quiet skin", "params": {"output": "Skin velocity", "level": -12}}"#,
    )
    .unwrap();
    let (_, from_preset) = run(&["--preset", preset.to_str().unwrap()], "preset.wav");
    assert_eq!(from_preset, quiet);
    // The breath profile: the file sends no breath, so the bow never bows.
    let (_, breathless) = run(&["--mapping", "breath"], "breath.wav");
    assert_eq!(peak(&breathless), 0.0, "no breath, no sound");
    // A mapping file: the mod wheel (never sent here) would take the bow's distance from
    // twice the set one; at rest (0) it plays there, so not as the default does.
    let mapping = dir.path().join("far.json");
    std::fs::write(
        &mapping,
        r#"{"bow_position": [{"source": {"cc": 1}, "curve": {"lo": 2.0, "hi": 1.0}}]}"#,
    )
    .unwrap();
    let (_, far) = run(&["--mapping", mapping.to_str().unwrap()], "far.wav");
    assert!(
        peak(&far) > 0.0 && far != mic,
        "the mapping file plays its bow"
    );
}

#[test]
fn erhu_play_renders_several_files_into_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.mid");
    let b = dir.path().join("b.mid");
    std::fs::write(&a, short_note()).unwrap();
    std::fs::write(&b, short_note()).unwrap();
    let outs = dir.path().join("out");
    let o = erhu(&[
        "play".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "--out-dir".as_ref(),
        outs.as_os_str(),
        "--tail".as_ref(),
        "0.2".as_ref(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, x) = wav(&outs.join("a.wav"));
    let (_, y) = wav(&outs.join("b.wav"));
    assert_eq!(x, y, "the same file renders the same in parallel");
}

#[test]
fn erhu_play_refuses_bad_input_clearly_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.mid");
    let cut = dir.path().join("cut.mid");
    let bytes = short_note();
    std::fs::write(&good, &bytes).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() - 4]).unwrap();
    let bad_preset = dir.path().join("bad.json");
    std::fs::write(&bad_preset, r#"{"params": {"bow_force": "a lot"}}"#).unwrap();
    let bad_scale = dir.path().join("bad.scl");
    std::fs::write(&bad_scale, "two notes\n2\n100.0\n0/1\n").unwrap();
    let short_scale = dir.path().join("short.scl");
    std::fs::write(&short_scale, "three notes\n3\n100.0\n").unwrap();
    let good_scale = dir.path().join("good.scl");
    std::fs::write(&good_scale, "one note\n1\n2/1\n").unwrap();
    let bad_map = dir.path().join("bad.kbm");
    std::fs::write(&bad_map, "1\n0\n127\n60\n69\n-440\n1\n0\n").unwrap();
    let wild_mapping = dir.path().join("wild.json");
    std::fs::write(
        &wild_mapping,
        r#"{"bow_angle": [{"source": "bend", "curve": {"lo": 0, "hi": 90}}]}"#,
    )
    .unwrap();
    let typo_mapping = dir.path().join("typo.json");
    std::fs::write(&typo_mapping, r#"{"bow_forse": []}"#).unwrap();
    let (bs, ss, gs, bm) = (
        bad_scale.to_str().unwrap(),
        short_scale.to_str().unwrap(),
        good_scale.to_str().unwrap(),
        bad_map.to_str().unwrap(),
    );
    let out = dir.path().join("out.wav");
    let g = good.to_str().unwrap();
    let p = bad_preset.to_str().unwrap();
    let o = out.to_str().unwrap();
    for (args, says) in [
        (
            vec![cut.to_str().unwrap(), "--out", o],
            "not a readable Standard MIDI File",
        ),
        (
            vec![g, "--out", o, "--param", "bow_force=9"],
            "must be within",
        ),
        (vec![g, "--out", o, "--param", "bow_farce=1"], "bow_force"),
        (vec![g, "--out", o, "--param", "bow_force"], "NAME=VALUE"),
        (
            vec![g, "--out", o, "--param", "output=speaker"],
            "mic (Microphone)",
        ),
        (
            vec![g, "--out", o, "--sample-rate", "1000000"],
            "--sample-rate",
        ),
        (vec![g, "--out", o, "--sample-rate", "-5"], "sample-rate"),
        (vec![g, "--out", o, "--tail", "-1"], "--tail"),
        (vec![g, "--out", o, "--tail", "NaN"], "--tail"),
        (vec![g, "--out", o, "--channel", "17"], "channel"),
        (vec![g, "--out", o, "--preset", p], "a lot"),
        (vec![g, "--out", o, "--a4", "500"], "--a4"),
        (vec![g, "--out", o, "--scale", bs], "line 4"),
        (vec![g, "--out", o, "--scale", ss], "1 pitches, 3 announced"),
        (vec![g, "--out", o, "--scale", "missing.scl"], "missing.scl"),
        (vec![g, "--out", o, "--keymap", bm], "--scale"),
        (
            vec![g, "--out", o, "--scale", ss, "--keymap", bm],
            "short.scl",
        ),
        (vec![g, "--out", o, "--scale", gs, "--keymap", bm], "line 6"),
        (
            vec![g, "--out", o, "--mapping", wild_mapping.to_str().unwrap()],
            "Bow angle: the curve's high end 90 is outside -60..60",
        ),
        (
            vec![g, "--out", o, "--mapping", typo_mapping.to_str().unwrap()],
            "bow_forse",
        ),
        (vec![g, "--out", o, "--mapping", "violin"], "not a profile"),
        (vec![g, g, "--out", o], "--out-dir"),
        (vec![g], "--out"),
        (vec!["missing.mid", "--out", o], "missing.mid"),
    ] {
        let mut all = vec!["play"];
        all.extend(&args);
        let run = erhu(&all.iter().map(std::ffi::OsStr::new).collect::<Vec<_>>());
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote the WAV");
        assert!(
            !dir.path().join("out.wav.partial").exists(),
            "{args:?} left a partial file"
        );
    }
}

/// Microtuning and the A4 reference through `erhu play`'s player: keys under 31-tone equal
/// temperament (each key a 31st of an octave, A4 the reference at 440 Hz), and keys in equal
/// temperament at A4 = 415 Hz. Each note sounds within 3 cents of its tuned pitch over its
/// last 0.4 s: the ear places the finger for any pitch (between semitones it interpolates
/// what it learned for the neighbours), and the note's own pitch is what it listens for.
#[test]
fn notes_sound_the_tunings_pitches() {
    let mut scl = String::from("! 31 equal\n31-tone equal temperament\n31\n");
    for i in 1..=31 {
        scl.push_str(&format!("{:.5}\n", 1200.0 * f64::from(i) / 31.0));
    }
    let scale = erhu::engine::tuning::Scale::parse(&scl).unwrap();
    let tet31 = Tuning::scala(&scale, None, 440.0).unwrap();
    for (tuning, keys, name) in [
        (tet31, vec![69u8, 71, 74, 77, 80, 62, 65], "31-tone"),
        (
            Tuning::equal(415.0),
            vec![72u8, 76, 79, 66, 69, 62],
            "A4 = 415 Hz",
        ),
    ] {
        let beat = 480;
        let mut events = vec![(0, tempo(500_000))];
        for (i, &k) in keys.iter().enumerate() {
            let start = i as u32 * 3 * beat;
            events.push((start, on(0, k, 90)));
            events.push((start + 2 * beat + beat / 2, off(0, k)));
        }
        events.sort_by_key(|e| e.0);
        let bytes = smf(Format::SingleTrack, metrical(480), vec![events]);
        let t = midi::read(&bytes, FS, None).unwrap();
        let settings = PlaySettings {
            sample_rate: FS,
            controls: Controls::default(),
            level: 1.0,
            tail: 0.2,
            tuning,
            mapping: erhu::engine::mapping::Mapping::default(),
        };
        let mut left = Vec::new();
        play(
            &ModalAsset::embedded(),
            &t,
            &settings,
            |y| {
                left.push(f64::from(y[0]));
                Ok(())
            },
            |_, _| {},
        )
        .unwrap();
        for (i, &k) in keys.iter().enumerate() {
            // Each note is 1.25 s of a 1.5 s slot (120 bpm, 480 ticks a beat).
            let start = i as f64 * 1.5;
            let span = &left[((start + 0.85) * FS) as usize..((start + 1.25) * FS) as usize];
            let want = tuning.hz(k).unwrap();
            let (f, _) = erhu::figures::measure::pitch(span, FS, want);
            let cents = 1200.0 * (f / want).log2();
            eprintln!("{name}: key {k} at {want:.2} Hz sounds {f:.2} Hz ({cents:+.2} cents)");
            assert!(
                cents.abs() < 3.0,
                "{name}: key {k} at {want:.2} Hz sounds {f:.2} Hz"
            );
        }
    }
}
