//! The instrument as the plugin plays it, without a host: the performer turns the phrase of
//! tests/hosts/phrase.json into gestures, the instrument sounds them.

use erhu::engine::friction::FrictionLaw;
use erhu::engine::instrument::Instrument;
use erhu::engine::voice::Model;
use erhu::modal::asset::ModalAsset;
use erhu::modal::preset::DampingPreset;
use erhu::plugin::performer::{Controls, Event, Performer};

mod common;

const FS: f64 = 48_000.0;

/// The plugin's default patch.
fn controls() -> Controls {
    Controls::default()
}

/// (key, start s, end s) of the host tests' phrase.
const PHRASE: [(u8, f64, f64); 3] = [(62, 0.0, 1.2), (69, 1.5, 2.7), (76, 3.0, 4.2)];

fn play(c: &Controls, seconds: f64) -> Vec<f64> {
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, 10_000.0).unwrap();
    let mut perf = Performer::new(FS);
    let n = (seconds * FS) as usize;
    let mut events: Vec<(usize, Event)> = Vec::new();
    for (key, t0, t1) in PHRASE {
        let hz = 440.0 * ((key as f64 - 69.0) / 12.0).exp2();
        events.push((
            (t0 * FS) as usize,
            Event::NoteOn {
                key,
                hz,
                velocity: 0.8,
            },
        ));
        events.push(((t1 * FS) as usize, Event::NoteOff { key }));
    }
    let mut out = Vec::with_capacity(n);
    let mut next = 0;
    for i in 0..n {
        while next < events.len() && events[next].0 <= i {
            perf.event(events[next].1, c, &inst);
            next += 1;
        }
        let g = perf.next(c);
        out.push(inst.step(&g));
    }
    out
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// The host tests' phrase (D4 open inner, A4 open outer, E5 stopped): every note sounds,
/// is within 5 cents (the host tests' tolerance; measured -0.5, -0.0 and -0.3 cents: the
/// ear tunes the open strings by their pegs and places the finger for E5; without the pegs
/// the open strings sounded 4 cents flat), and the strings ring down after the last
/// note-off. Switching strings between notes must not excite any instability (it did twice:
/// the ear once moved open strings on and off the nut, and a flat peg once set an open
/// string's finger a hair from the nut).
#[test]
fn the_phrase_is_in_tune_and_decays() {
    let c = controls();
    let out = play(&c, 5.0);
    assert!(out.iter().all(|v| v.is_finite() && v.abs() < 2.0));
    let seg = |a: f64, b: f64| &out[(a * FS) as usize..(b * FS) as usize];
    let mut last = 0.0;
    for (key, t0, t1) in PHRASE {
        let want = 440.0 * ((key as f64 - 69.0) / 12.0).exp2();
        let level = rms(seg(t0 + 0.1, t1));
        let f = common::pitch(seg(t1 - 0.5, t1 - 0.02), FS, want);
        let cents = 1200.0 * (f / want).log2();
        eprintln!("key {key}: rms {level:.4}, {f:.2} Hz ({cents:+.2} cents)");
        assert!(level > 1e-2, "key {key} silent: rms {level}");
        assert!(cents.abs() < 5.0, "key {key}: {f} Hz, {cents} cents");
        last = level;
    }
    // Each 0.25 s after the note-off quieter than the last, by the host tests' criterion
    // (`tests/hosts/host_tests.py`: the open strings' own damping lets a tail keep 0.86-0.90
    // of its amplitude per 0.25 s; below 0.97 fails any output that sustains itself).
    let rings: Vec<f64> = (0..3)
        .map(|i| rms(seg(4.25 + 0.25 * i as f64, 4.5 + 0.25 * i as f64)))
        .collect();
    assert!(
        rings[0] < last && rings[1] < 0.97 * rings[0] && rings[2] < 0.97 * rings[1],
        "no ring-down: {last} then {rings:?}"
    );
}

/// A voice whose bow is off and whose sound has died away (to -100 dB of full scale) stops
/// computing, and a reset
/// instrument renders exactly as a new one.
#[test]
fn silence_is_idle_and_reset_reproduces() {
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, 10_000.0).unwrap();
    assert!(inst.is_idle());
    let mut g = erhu::engine::instrument::Gesture::paper(&asset);
    g.bow.force = 0.5;
    g.bow.speed = 0.4;
    let first: Vec<f64> = (0..4800).map(|_| inst.step(&g)).collect();
    assert!(!inst.is_idle());
    inst.reset();
    let again: Vec<f64> = (0..4800).map(|_| inst.step(&g)).collect();
    assert_eq!(first, again);
    g.bow.force = 0.0;
    let mut samples = 0;
    while !inst.is_idle() && samples < 30 * 48_000 {
        inst.step(&g);
        samples += 1;
    }
    assert!(
        inst.is_idle(),
        "still computing after {samples} samples of silence"
    );
    assert_eq!(inst.step(&g), 0.0);
}

/// Out-of-range sample rates are refused with a clear error, not a panic.
#[test]
fn bad_sample_rates_are_refused() {
    let asset = ModalAsset::embedded();
    for fs in [8_000.0, 400_000.0, f64::NAN] {
        let e = Instrument::new(&asset, fs, 10_000.0)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("sample rate"), "{e}");
    }
}

/// Overlapping notes slide the finger on one stroke; a note after a gap starts a new stroke
/// the other way; a wildcard tuning (CLAP "any key") retunes the sounding note.
#[test]
fn legato_slides_a_gap_reverses_the_bow_and_tuning_follows() {
    let asset = ModalAsset::embedded();
    let inst = Instrument::new(&asset, FS, 10_000.0).unwrap();
    let c = controls();
    let mut perf = Performer::new(FS);
    let hz = |key: u8| 440.0 * ((key as f64 - 69.0) / 12.0).exp2();
    let run = |perf: &mut Performer, seconds: f64| {
        let mut g = perf.next(&c);
        for _ in 1..(seconds * FS) as usize {
            g = perf.next(&c);
        }
        g
    };
    perf.event(
        Event::NoteOn {
            key: 69,
            hz: hz(69),
            velocity: 0.5,
        },
        &c,
        &inst,
    );
    let first = run(&mut perf, 0.3);
    assert!((first.pitch_hz / hz(69) - 1.0).abs() < 1e-9);
    perf.event(
        Event::NoteOn {
            key: 71,
            hz: hz(71),
            velocity: 0.5,
        },
        &c,
        &inst,
    );
    let mid = run(&mut perf, 0.5 * c.portamento);
    assert!(
        mid.pitch_hz > hz(69) * 1.01 && mid.pitch_hz < hz(71) * 0.99,
        "{}",
        mid.pitch_hz
    );
    let slid = run(&mut perf, c.portamento);
    assert!((slid.pitch_hz / hz(71) - 1.0).abs() < 1e-9);
    assert_eq!(
        slid.bow.speed.signum(),
        first.bow.speed.signum(),
        "legato kept the stroke"
    );
    perf.event(
        Event::Tuning {
            key: None,
            semitones: 1.0,
        },
        &c,
        &inst,
    );
    let tuned = run(&mut perf, 0.01);
    assert!(
        (tuned.pitch_hz / hz(72) - 1.0).abs() < 1e-9,
        "{}",
        tuned.pitch_hz
    );
    perf.event(
        Event::Tuning {
            key: None,
            semitones: 0.0,
        },
        &c,
        &inst,
    );
    perf.event(Event::NoteOff { key: 69 }, &c, &inst);
    perf.event(Event::NoteOff { key: 71 }, &c, &inst);
    let lifted = run(&mut perf, 0.1);
    assert_eq!(
        lifted.bow.force, 0.0,
        "the bow lifts after the last note-off"
    );
    perf.event(
        Event::NoteOn {
            key: 69,
            hz: hz(69),
            velocity: 0.5,
        },
        &c,
        &inst,
    );
    let next = run(&mut perf, 0.3);
    assert_eq!(
        next.bow.speed.signum(),
        -first.bow.speed.signum(),
        "a new stroke reverses"
    );
}

/// Largest sample-to-sample step of `x`.
fn max_step(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max)
}

/// No clicks on switches and jumps: the model or the damping preset switched (the
/// instrument crossfades over 20 ms) and the friction law's constants jumped (ramped over
/// 20 ms, as the plugin's smoothers do). A click is a step larger than any the bowed string
/// makes on its own: within 30 ms of the change, no sample-to-sample step exceeds the
/// largest one of the steady motion before (0.3 s) or after (0.2-0.5 s later) it.
/// (Stick-slip has sharp corners of its own, and a change of timbre may bring larger steady
/// steps: the after-window allows for them.)
#[test]
fn switching_models_presets_and_friction_does_not_click() {
    use erhu::engine::instrument::Gesture;
    let asset = ModalAsset::embedded();
    let base = {
        let mut g = Gesture::paper(&asset);
        g.bow.force = 0.5;
        g.bow.speed = 0.4;
        g.bow.angle = 0.0;
        g.bow_position = 0.05;
        g
    };
    let law = |mu_s, mu_d, v0| FrictionLaw { mu_s, mu_d, v0 };
    let changes: [(&str, Model, DampingPreset, FrictionLaw); 6] = [
        (
            "coupled -> uncoupled",
            Model::Uncoupled,
            DampingPreset::Default,
            base.law,
        ),
        (
            "coupled -> kishi",
            Model::Kishi,
            DampingPreset::Default,
            base.law,
        ),
        (
            "default -> paper damping",
            Model::Coupled,
            DampingPreset::Paper,
            base.law,
        ),
        (
            "mu_s 0.8 -> 1.2",
            Model::Coupled,
            DampingPreset::Default,
            law(1.2, 0.3, 0.01),
        ),
        (
            "mu_d 0.3 -> 0.5",
            Model::Coupled,
            DampingPreset::Default,
            law(0.8, 0.5, 0.01),
        ),
        (
            "v0 0.01 -> 0.05",
            Model::Coupled,
            DampingPreset::Default,
            law(0.8, 0.3, 0.05),
        ),
    ];
    let ramp = (0.02 * FS) as usize;
    for (what, model, damping, to) in changes {
        let mut inst = Instrument::new(&asset, FS, 10_000.0).unwrap();
        let mut g = base;
        let before: Vec<f64> = (0..(0.6 * FS) as usize).map(|_| inst.step(&g)).collect();
        g.model = model;
        g.damping = damping;
        let after: Vec<f64> = (0..(0.5 * FS) as usize)
            .map(|i| {
                let w = (i as f64 / ramp as f64).min(1.0);
                let mix = |a: f64, b: f64| a + w * (b - a);
                g.law = law(
                    mix(base.law.mu_s, to.mu_s),
                    mix(base.law.mu_d, to.mu_d),
                    mix(base.law.v0, to.v0),
                );
                inst.step(&g)
            })
            .collect();
        let steady =
            max_step(&before[(0.3 * FS) as usize..]).max(max_step(&after[(0.2 * FS) as usize..]));
        let mut around = vec![*before.last().unwrap()];
        around.extend_from_slice(&after[..(0.03 * FS) as usize]);
        let switch = max_step(&around);
        eprintln!("{what}: largest step {switch:.4} at the change, {steady:.4} steady");
        assert!(
            switch <= steady,
            "{what}: a step of {switch} at the change, {steady} in steady bowing"
        );
    }
}

/// One implementation per model: the CLI's render (`offline::render`, with table 1's
/// tensions) and the plugin's instrument (its ear off, so it places the finger by the same
/// formula and leaves the pegs) play the paper's bowed A4 to the same samples on every
/// model, up to the instrument's loudness matching (`output_gain`). They step the same `Voice`; this ties the two drivers
/// that place it.
#[test]
fn the_render_and_the_instrument_play_the_same_samples() {
    use erhu::engine::instrument::{Gesture, output_gain};
    use erhu::offline::render::{RenderSettings, Tuning, render};
    let asset = ModalAsset::embedded();
    let n = 4_800;
    for model in Model::ALL {
        let mut reference = Vec::with_capacity(n);
        let axes = asset.strings[1].axes;
        let s = RenderSettings {
            duration: n as f64 / FS,
            tuning: Tuning::Table,
            ..RenderSettings::paper(model)
        };
        render(&asset, &s, |row| {
            reference.push(if model == Model::Kishi {
                let [fy, fz] = row.bridge_force;
                fy * axes[1][2] + fz * axes[2][2]
            } else {
                row.receiver_vel
            })
        })
        .unwrap();
        let mut inst = Instrument::new(&asset, FS, f64::INFINITY).unwrap();
        inst.set_ear(false);
        let mut g = Gesture::paper(&asset);
        g.model = model;
        // Switch to the model at rest, so no crossfade plays into the comparison.
        g.bow.force = 0.0;
        inst.step(&g);
        inst.reset();
        g.bow.force = RenderSettings::paper(model).bow_force;
        let gain = output_gain(model);
        let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak > 0.0, "{model:?} is silent");
        for (i, want) in reference.iter().enumerate() {
            let got = inst.step(&g) / gain;
            assert!(
                (got - want).abs() <= 1e-9 * peak,
                "{model:?}, sample {i}: instrument {got:e}, render {want:e}"
            );
        }
    }
}
