//! Every numeric flag of the CLI fed hostile values (NaN, infinities, huge, tiny, negative,
//! not numbers at all) and random ones: a clear error (exit 1, or 2 for a malformed
//! command line) naming the flag's problem, or a render whose every sample is finite; never a
//! panic, an abort or an allocation the value asked for. Renders that a value makes valid are
//! kept short (the note lasts 10 ms; a valid `--duration` is cut to 20 ms).

use std::path::Path;
use std::process::Command;

use proptest::prelude::*;

const SPECIAL: [&str; 16] = [
    "NaN", "inf", "-inf", "1e309", "1e300", "-1e300", "1e9", "-1", "0", "-0", "1e-300", "abc", "",
    "0x10", "5e-324", "1.0.0",
];

/// `(subcommand, flag, extra arguments the flag needs)` of the flags that render quickly.
const RENDER_FLAGS: [(&str, &[&str]); 14] = [
    ("--bow-force", &[]),
    ("--bow-speed", &[]),
    ("--bow-angle", &[]),
    ("--bow-pos", &[]),
    ("--mu-s", &[]),
    ("--mu-d", &[]),
    ("--v0", &[]),
    ("--duration", &[]),
    ("--sample-rate", &[]),
    ("--freq", &[]),
    ("--slide-at", &["--slide-to", "A5"]),
    ("--slide-time", &["--slide-to", "A5"]),
    ("--vibrato-depth", &[]),
    ("--vibrato-rate", &["--vibrato-depth", "10"]),
];
const PLAY_FLAGS: [&str; 4] = ["--tail", "--sample-rate", "--channel", "--a4"];

fn run(args: &[std::ffi::OsString]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_erhu"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The outcome is a clear refusal or a finite render at `out`.
fn judge(what: &str, o: &std::process::Output, out: &Path) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !stderr.contains("panicked") && !stderr.contains("memory allocation"),
        "{what}: {stderr}"
    );
    match o.status.code() {
        Some(0) => {
            let mut r = hound::WavReader::open(out).expect("a WAV was written");
            assert!(
                r.samples::<f32>().all(|s| s.is_ok_and(f32::is_finite)),
                "{what}: a sample is not finite"
            );
        }
        Some(1) | Some(2) => {
            assert!(
                stderr.contains("error"),
                "{what}: refused without a reason: {stderr}"
            );
            assert!(!out.exists(), "{what}: refused but wrote {}", out.display());
        }
        other => panic!("{what}: ended with {other:?}: {stderr}"),
    }
}

/// A valid duration is cut short; anything else stays as it is.
fn keep_short(flag: &str, value: String) -> String {
    match value.parse::<f64>() {
        Ok(v) if flag == "--duration" && v > 0.02 && v <= 600.0 => "0.02".into(),
        _ => value,
    }
}

fn render_case(flag: &str, extra: &[&str], value: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.wav");
    let mut args: Vec<std::ffi::OsString> =
        vec!["render".into(), "--out".into(), out.clone().into()];
    if flag != "--duration" {
        args.extend(["--duration".into(), "0.01".into()]);
    }
    args.extend(extra.iter().map(|a| a.into()));
    let flag_value = format!("{flag}={value}");
    args.push(flag_value.clone().into());
    judge(&format!("render {flag_value}"), &run(&args), &out);
}

fn short_midi(dir: &Path) -> std::path::PathBuf {
    use midly::num::{u4, u7, u15, u28};
    use midly::{
        Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind,
    };
    let note = |delta: u32, message| TrackEvent {
        delta: u28::new(delta),
        kind: TrackEventKind::Midi {
            channel: u4::new(0),
            message,
        },
    };
    let key = u7::new(69);
    let vel = u7::new(100);
    let smf = Smf {
        header: Header::new(Format::SingleTrack, Timing::Metrical(u15::new(480))),
        tracks: vec![vec![
            note(0, MidiMessage::NoteOn { key, vel }),
            note(48, MidiMessage::NoteOff { key, vel }),
            TrackEvent {
                delta: u28::new(0),
                kind: TrackEventKind::Meta(MetaMessage::EndOfTrack),
            },
        ]],
    };
    let path = dir.join("note.mid");
    smf.save(&path).unwrap();
    path
}

fn play_case(flag: &str, value: &str) {
    let dir = tempfile::tempdir().unwrap();
    let midi = short_midi(dir.path());
    let out = dir.path().join("out.wav");
    let flag_value = format!("{flag}={value}");
    let mut args: Vec<std::ffi::OsString> = vec![
        "play".into(),
        midi.into(),
        "--out".into(),
        out.clone().into(),
    ];
    if flag != "--tail" {
        args.extend(["--tail".into(), "0.05".into()]);
    }
    args.push(flag_value.clone().into());
    judge(&format!("play {flag_value}"), &run(&args), &out);
}

#[test]
fn every_render_and_play_flag_refuses_hostile_values_clearly() {
    for (flag, extra) in RENDER_FLAGS {
        for value in SPECIAL {
            render_case(flag, extra, &keep_short(flag, value.to_owned()));
        }
    }
    for flag in PLAY_FLAGS {
        for value in SPECIAL {
            play_case(flag, value);
        }
    }
}

#[test]
fn the_slow_subcommands_refuse_hostile_frequencies_before_working() {
    // A valid value would start an eigen-solve or a BEM sweep: only refusals are fed here,
    // each of which must come before any work.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for value in ["NaN", "inf", "1e309", "1e9", "40001", "-1", "0", "abc", ""] {
        for args in [
            vec!["modes".to_owned(), format!("--max-freq={value}")],
            vec![
                "reduce".to_owned(),
                format!("--max-freq={value}"),
                "--out".into(),
            ],
            vec![
                "reduce".to_owned(),
                format!("--validation-freq={value}"),
                "--out".into(),
            ],
            vec![
                "radiate".to_owned(),
                format!("--freq-range=100:{value}"),
                "--out".into(),
            ],
            vec![
                "radiate".to_owned(),
                format!("--air-size={value}"),
                "--out".into(),
            ],
            vec![
                "figures".to_owned(),
                format!("--max-freq={value}"),
                "--out".into(),
            ],
            vec![
                "figures".to_owned(),
                format!("--duration={value}"),
                "--out".into(),
            ],
            vec![
                "figures".to_owned(),
                format!("--grid={value}"),
                "--out".into(),
            ],
        ] {
            let mut args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
            if args.last().is_some_and(|a| a == "--out") {
                args.push(out.clone().into_os_string());
            }
            let o = Command::new(env!("CARGO_BIN_EXE_erhu"))
                .args(&args)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert!(
                matches!(o.status.code(), Some(1) | Some(2)) && stderr.contains("error"),
                "{args:?}: {:?} {stderr}",
                o.status.code()
            );
            assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
            assert!(!out.exists(), "{args:?} wrote {}", out.display());
        }
    }
}

#[test]
fn the_air_model_flag_names_its_choices_and_needs_the_air() {
    // An unknown model, and `modes --air-model` without `--air`: refused by the command line
    // (exit 2) before any work, naming the problem.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.asset");
    let cases: [(&[&str], &str); 3] = [
        (&["reduce", "--air-model", "lumped", "--out"], "states"),
        (&["modes", "--air", "--air-model", "lumped"], "states"),
        (&["modes", "--air-model", "states"], "--air"),
    ];
    for (args, named) in cases {
        let mut args: Vec<std::ffi::OsString> = args.iter().map(Into::into).collect();
        if args.last().is_some_and(|a| a == "--out") {
            args.push(out.clone().into_os_string());
        }
        let o = run(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("error") && stderr.contains(named),
            "{args:?}: {stderr}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Random values of every magnitude and sign, to every quick flag.
    #[test]
    fn random_values_are_refused_clearly_or_render_finite(
        which in 0..RENDER_FLAGS.len() + PLAY_FLAGS.len(),
        mantissa in -10.0f64..10.0,
        exponent in -12i32..12,
    ) {
        let value = format!("{}", mantissa * 10f64.powi(exponent));
        if which < RENDER_FLAGS.len() {
            let (flag, extra) = RENDER_FLAGS[which];
            render_case(flag, extra, &keep_short(flag, value));
        } else {
            play_case(PLAY_FLAGS[which - RENDER_FLAGS.len()], &value);
        }
    }
}
