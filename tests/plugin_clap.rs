//! The plugin through the CLAP ABI, as a DAW plays it: the CLAP entry linked into this test
//! binary, driven by the project's own host (`examples/clap_host/host.rs`). Sample rates
//! 44.1 to 192 kHz and block sizes 1 to 8192 must work and sound the same; a CLAP tuning
//! expression retunes a held note. (The real third-party hosts load the bundled VST3 in
//! `tests/hosts/host_tests.py`.)

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::figures::measure::{pitch, rms};
use host::{Instance, Note, Phrase, PhraseNote};

fn instance(sample_rate: f64, max_block: usize) -> Instance {
    // SAFETY: the entry is a static of the linked plugin crate.
    unsafe {
        Instance::new(
            &erhu::plugin::clap_entry,
            c"erhu (linked)",
            sample_rate,
            max_block,
        )
    }
    .expect("the plugin activates")
}

fn phrase() -> Phrase {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/hosts/phrase.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn key_hz(key: u8) -> f64 {
    440.0 * ((f64::from(key) - 69.0) / 12.0).exp2()
}

fn cents(f: f64, f0: f64) -> f64 {
    1200.0 * (f / f0).log2()
}

fn span(x: &[f32], fs: f64, t0: f64, t1: f64) -> Vec<f64> {
    x[(t0 * fs) as usize..(t1 * fs) as usize]
        .iter()
        .map(|&v| f64::from(v))
        .collect()
}

/// Per note of the phrase: (pitch in cents from equal temperament, RMS level) over the
/// span `window` gives for the note (seconds).
fn notes(
    x: &[f32],
    fs: f64,
    phrase: &Phrase,
    window: impl Fn(&PhraseNote) -> (f64, f64),
) -> Vec<(f64, f64)> {
    phrase
        .notes
        .iter()
        .map(|n| {
            let f0 = key_hz(n.key);
            let (t0, t1) = window(n);
            let part = span(x, fs, t0, t1);
            (cents(pitch(&part, fs, f0).0, f0), rms(&part))
        })
        .collect()
}

/// A bowed note's last 0.5 s, where it is steady.
fn bowed_end(n: &PhraseNote) -> (f64, f64) {
    (n.end - 0.5, n.end - 0.02)
}

/// Each note at each of [`OTHER_RATES`] against the 48 kHz render (`measure` gives the
/// notes' pitch and level at a rate): the failures, pitches beyond [`PITCH_CENTS`] and,
/// where `level_db` bounds them, levels beyond it.
fn against_48k(
    phrase: &Phrase,
    what: &str,
    measure: impl Fn(f64) -> Vec<(f64, f64)>,
    level_db: Option<f64>,
) -> Vec<String> {
    let reference = measure(48_000.0);
    let mut failed = Vec::new();
    for fs in OTHER_RATES {
        for ((n, &(c, level)), &(c48, level48)) in
            phrase.notes.iter().zip(&measure(fs)).zip(&reference)
        {
            let db = 20.0 * (level / level48).log10();
            eprintln!(
                "{what} {fs} Hz key {}: {c:+.2} cents ({c48:+.2} at 48 kHz), level {db:+.2} dB",
                n.key
            );
            if c.abs() >= PITCH_CENTS || level_db.is_some_and(|bound| db.abs() >= bound) {
                failed.push(format!("{fs} Hz key {}: {c:+.2} cents, {db:+.2} dB", n.key));
            }
        }
    }
    failed
}

/// After the last note-off the strings ring down freely: each 0.25 s quieter than the last,
/// the criterion of `tests/hosts/host_tests.py` (the open strings ring on sympathetically at
/// their own damping, 0.86-0.90 of the amplitude per 0.25 s, so a tail may decay that slowly;
/// below 0.97 still fails any output that sustains itself).
fn assert_rings_down(x: &[f32], fs: f64, phrase: &Phrase) {
    let end = phrase.notes.last().expect("a phrase has notes").end;
    let bowed = rms(&span(x, fs, end - 0.5, end - 0.02));
    let rings: Vec<f64> = (0..3)
        .map(|i| {
            let t0 = end + 0.05 + 0.25 * i as f64;
            rms(&span(x, fs, t0, t0 + 0.25))
        })
        .collect();
    assert!(
        rings[0] < bowed && rings[1] < 0.97 * rings[0] && rings[2] < 0.97 * rings[1],
        "{fs} Hz: no ring-down after note-off: {bowed:.2e} bowing, then {rings:?}"
    );
}

/// The pizzicato keyswitch (MIDI key 41).
const PIZZICATO: u8 = 41;

/// The host tests' pitch tolerance (cents): about the just-noticeable difference for a
/// sustained tone in this register.
const PITCH_CENTS: f64 = 5.0;

/// Renders `phrase` at `fs` after `keyswitch` (a note before the phrase, if any): finite,
/// and ringing down after the last note-off.
fn render_at(fs: f64, phrase: &Phrase, keyswitch: Option<u8>) -> Vec<f32> {
    let mut timeline = phrase.timeline(fs);
    if let Some(key) = keyswitch {
        timeline.insert(0, (0, Note::On { key, velocity: 0.8 }));
        timeline.insert(1, (1, Note::Off { key }));
    }
    let x = instance(fs, 512).render(&timeline, phrase.samples(fs), 512);
    assert!(
        x.iter().all(|v| v.is_finite()),
        "non-finite output at {fs} Hz"
    );
    assert_rings_down(&x, fs, phrase);
    x
}

/// The rates a host may choose besides the 48 kHz reference.
const OTHER_RATES: [f64; 3] = [44_100.0, 96_000.0, 192_000.0];

/// The bowed phrase at 44.1, 48, 96 and 192 kHz: it rings down after the last note-off and
/// every note is within 5 cents at every rate (measured: within 0.3 cents). Its level is
/// printed, not bounded: a bowed note's steady state is not unique, and which one a note's
/// attack reaches can change with the rate as it does with the attack. Measured on the
/// library's coupled model (the open D4, bow 0.5 m/s, 1 N at a tenth of the string,
/// microphone 1 m in front; `examples/rate_convergence.rs`): from an abrupt start the same
/// Helmholtz motion at 48 to 384 kHz (-23.4 to -23.6 dB, within 0.4 cents), each state
/// converged in the step; with the bow's speed ramped over 0.05 s, 96 to 384 kHz settle in
/// double-slip motion (two slips a period, 10 cents flat, -22.2 dB) where 48 kHz stays in
/// Helmholtz motion. The linear response, which is unique, is held to the rate in
/// [`plucked_phrase_sounds_the_same_at_every_rate`].
#[test]
fn bowed_phrase_plays_in_tune_at_every_rate() {
    let phrase = phrase();
    let measure = |fs: f64| notes(&render_at(fs, &phrase, None), fs, &phrase, bowed_end);
    let failed = against_48k(&phrase, "bowed", measure, None);
    assert!(failed.is_empty(), "{failed:?}");
}

/// The phrase plucked (the pizzicato keyswitch first) at 44.1, 48, 96 and 192 kHz: every
/// note within 5 cents and its level over its first 0.3 s within 1 dB of the 48 kHz
/// render, the just-noticeable level difference of a musical tone (measured: at most
/// 0.52 dB, E5 at 44.1 kHz, and 0.22 dB at 192 kHz). The strings and the body are linear
/// once the finger lets go, so the physics is the same at every rate (modes prewarped to
/// their exact frequencies); what differs is the release, 0.4 ms, sampled at the rate (18
/// samples at 44.1 kHz: its ramp's corners give the upper partials what a sampled ramp
/// gives), and the string modes kept below 0.45 fs.
#[test]
fn plucked_phrase_sounds_the_same_at_every_rate() {
    const LEVEL_DB: f64 = 1.0;
    let phrase = phrase();
    let measure = |fs: f64| {
        let x = render_at(fs, &phrase, Some(PIZZICATO));
        // Plucked, not bowed: each note dies away while its key is held.
        let after_onset = |from: f64, to: f64| move |n: &PhraseNote| (n.start + from, n.start + to);
        let early = notes(&x, fs, &phrase, after_onset(0.05, 0.35));
        let late = notes(&x, fs, &phrase, after_onset(0.85, 1.15));
        for (n, (e, l)) in phrase.notes.iter().zip(early.iter().zip(&late)) {
            eprintln!(
                "plucked {fs} Hz key {}: decays {:.2} dB",
                n.key,
                20.0 * (l.1 / e.1).log10()
            );
            assert!(
                l.1 < 0.5 * e.1,
                "{fs} Hz key {}: sustains ({:.2e} then {:.2e})",
                n.key,
                e.1,
                l.1
            );
        }
        early
    };
    let failed = against_48k(&phrase, "plucked", measure, Some(LEVEL_DB));
    assert!(failed.is_empty(), "{failed:?}");
}

/// Blocks of 1, 64 and 8192 samples render exactly what blocks of 512 do: events land on
/// their own sample and parameters are smoothed per sample, so the block size is invisible.
#[test]
fn block_sizes_from_1_to_8192_render_the_same() {
    let fs = 48_000.0;
    let phrase = phrase();
    let timeline = phrase.timeline(fs);
    let total = (2.8 * fs) as usize; // the first two notes and A4's release
    let reference = instance(fs, 512).render(&timeline, total, 512);
    assert!(
        rms(&span(&reference, fs, 0.1, 1.2)) > 1e-3,
        "the phrase sounds"
    );
    for block in [1, 64, 8192] {
        let x = instance(fs, block).render(&timeline, total, block);
        let diff = x
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(diff == 0.0, "block {block}: differs from 512 by {diff:e}");
    }
}

/// A CLAP tuning expression of +0.5 semitone on a held A4 sounds a quarter tone sharp
/// (MIDI and CLAP tunings play the note's exact frequency).
#[test]
fn clap_tuning_expression_retunes_the_held_note() {
    let fs = 48_000.0;
    let timeline = [
        (
            0,
            Note::On {
                key: 69,
                velocity: 0.8,
            },
        ),
        (
            0,
            Note::Tuning {
                key: 69,
                semitones: 0.5,
            },
        ),
    ];
    let x = instance(fs, 512).render(&timeline, (1.5 * fs) as usize, 512);
    let want = key_hz(69) * (0.5f64 / 12.0).exp2();
    let (f, _) = pitch(&span(&x, fs, 1.0, 1.48), fs, want);
    assert!(
        cents(f, want).abs() < PITCH_CENTS,
        "tuned A4 at {f:.2} Hz, want {want:.2} ({:+.2} cents)",
        cents(f, want)
    );
}

/// A host's parameter event reaches the instrument on its own sample: switching the model
/// to `kishi` (its bridge force, a different sound) mid-note changes the output from the
/// switch on, and not before. (The worst-case benchmark switches models this way.)
#[test]
fn a_parameter_event_switches_the_model_on_its_sample() {
    let fs = 48_000.0;
    let on = (
        0,
        Note::On {
            key: 69,
            velocity: 0.8,
        },
    );
    let at = 24_000 + 100;
    let plain = instance(fs, 512).render(&[on], 48_000, 512);
    let switched = instance(fs, 512).render(
        &[
            on,
            (
                at,
                Note::Param {
                    id: "model",
                    value: 2.0,
                },
            ),
        ],
        48_000,
        512,
    );
    assert_eq!(
        plain[..at],
        switched[..at],
        "the output changed before the event"
    );
    let after = plain[at..]
        .iter()
        .zip(&switched[at..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        after > 1e-3,
        "the switch did not reach the instrument ({after})"
    );
}

/// An external asset (`ERHU_ASSET`) that is missing, truncated or corrupt falls back to the
/// embedded one with a message naming the file and the problem; a good file is played.
#[test]
fn a_bad_external_asset_falls_back_to_the_embedded_one() {
    use erhu::modal::asset::ModalAsset;
    use erhu::plugin::asset_or_embedded;
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.asset");
    let embedded = ModalAsset::embedded();
    embedded.save(&good).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let truncated = dir.path().join("truncated.asset");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let corrupt = dir.path().join("corrupt.asset");
    let mut flipped = bytes.clone();
    let at = bytes.len() - 100;
    flipped[at] ^= 0x20;
    std::fs::write(&corrupt, &flipped).unwrap();
    let missing = dir.path().join("missing.asset");

    let (asset, problem) = asset_or_embedded(Some(good.as_os_str()));
    assert!(problem.is_none(), "{problem:?}");
    assert_eq!(asset.body.omega, embedded.body.omega);
    for path in [&truncated, &corrupt, &missing] {
        let (asset, problem) = asset_or_embedded(Some(path.as_os_str()));
        let problem = problem.expect("the problem is reported");
        assert!(
            problem.contains(&*path.to_string_lossy()),
            "names the file: {problem}"
        );
        assert_eq!(
            asset.body.omega, embedded.body.omega,
            "plays the embedded asset"
        );
    }
    assert!(asset_or_embedded(None).1.is_none());
}

/// The CLAP state keeps what the editor sets: a Scala scale loaded into it (31-tone equal
/// temperament, here through the state as a project would restore it), the A4 reference
/// and the editor's size survive a save into a second instance, which plays key 70 a 31st
/// of an octave above A4 = 415 Hz, within 3 cents.
#[test]
fn the_state_keeps_the_tuning_and_the_editor_size() {
    let fs = 48_000.0;
    // nice-plug frames the CLAP state: a little-endian u64 length, then the JSON.
    let json =
        |framed: &[u8]| -> serde_json::Value { serde_json::from_slice(&framed[8..]).unwrap() };
    let frame = |v: &serde_json::Value| {
        let body = serde_json::to_vec(v).unwrap();
        let mut b = (body.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(&body);
        b
    };
    let first = instance(fs, 512);
    let mut state = json(&first.save_state().expect("a state"));
    let mut scl = String::from("! 31-tet.scl\n31-tone equal temperament\n31\n");
    for i in 1..=31 {
        scl.push_str(&format!("{:.5}\n", 1200.0 * f64::from(i) / 31.0));
    }
    let tuning = serde_json::json!({"scale": {"name": "31-tet.scl", "text": scl}, "keymap": null});
    state["fields"]["tuning"] = tuning.to_string().into();
    state["fields"]["editor_size"] = "[1111,777]".into();
    state["params"]["a4"] = serde_json::json!({"f32": 415.0});
    assert!(first.load_state(&frame(&state)));
    let saved = first.save_state().unwrap();
    let second = instance(fs, 512);
    assert!(second.load_state(&saved));
    let again = json(&second.save_state().unwrap());
    // Each field is JSON in a string.
    let field = |v: &serde_json::Value, f: &str| -> serde_json::Value {
        serde_json::from_str(v["fields"][f].as_str().unwrap()).unwrap()
    };
    for f in ["tuning", "editor_size"] {
        assert_eq!(field(&again, f), field(&state, f), "{f}");
    }
    assert_eq!(again["params"]["a4"], state["params"]["a4"]);
    let mut second = second;
    let on = Note::On {
        key: 70,
        velocity: 0.8,
    };
    let x = second.render(&[(0, on)], (1.5 * fs) as usize, 512);
    let want = 415.0 * (1.0f64 / 31.0).exp2();
    let (f, _) = pitch(&span(&x, fs, 1.0, 1.48), fs, want);
    assert!(
        cents(f, want).abs() < 3.0,
        "key 70 at {f:.2} Hz, want {want:.2} ({:+.2} cents)",
        cents(f, want)
    );
}

/// A host may choose any rate, as clap-validator's varying-rate test does: from 1 kHz to
/// 768 kHz, fractional ones included, the plugin activates and plays a note, its output
/// (the microphones, and the bridge force) finite, within the output limit and free of
/// subnormals. Down to 8 kHz the strings' motion (the bridge force: at low rates the body
/// keeps few of its modes, and the microphones' fundamental is weak) is A4 within 5 cents.
#[test]
fn any_host_rate_activates_and_plays() {
    for fs in [
        1_000.0, 8_000.0, 11_025.0, 22_050.0, 44_099.5, 352_800.0, 768_000.0,
    ] {
        let on = Note::On {
            key: 69,
            velocity: 0.8,
        };
        let bridge = Note::Param {
            id: "output",
            value: 2.0,
        };
        let n = (0.8 * fs) as usize;
        let mic = instance(fs, 512).render(&[(0, on)], n, 512);
        let force = instance(fs, 512).render(&[(0, bridge), (0, on)], n, 512);
        for (x, what) in [(&mic, "microphones"), (&force, "bridge force")] {
            assert!(
                x.iter().all(|v| v.is_finite()),
                "{fs} Hz {what}: non-finite"
            );
            let peak = x.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            assert!(
                peak <= erhu::engine::performer::OUTPUT_LIMIT,
                "{fs} Hz {what}: peak {peak}"
            );
            let subnormal = x.iter().filter(|v| v.is_subnormal()).count();
            assert_eq!(subnormal, 0, "{fs} Hz {what}: subnormal samples");
            eprintln!("{fs} Hz {what}: peak {peak:.3}");
        }
        if fs >= 8_000.0 {
            let (f, _) = pitch(&span(&force, fs, 0.5, 0.78), fs, 440.0);
            eprintln!("{fs} Hz: A4's bridge force at {f:.2} Hz");
            assert!(
                cents(f, 440.0).abs() < PITCH_CENTS,
                "{fs} Hz: A4 at {f:.2} Hz"
            );
        }
    }
}
