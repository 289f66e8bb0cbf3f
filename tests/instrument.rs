//! The instrument as the plugin plays it, without a host: the performer turns the phrase of
//! tests/hosts/phrase.json into gestures, the instrument sounds them.

use erhu::engine::friction::FrictionLaw;
use erhu::engine::instrument::{CONTROL_INTERVAL, Instrument};
use erhu::engine::performer::{Controls, Event, Performer};
use erhu::engine::voice::Model;
use erhu::modal::asset::{Medium, ModalAsset};
use erhu::modal::preset::DampingPreset;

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
    let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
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
        out.push(inst.step(&g)[0]);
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
    let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
    assert!(inst.is_idle());
    let mut g = erhu::engine::instrument::Gesture::paper(&asset);
    g.bow.force = 0.5;
    g.bow.speed = 0.4;
    let first: Vec<[f64; 2]> = (0..4800).map(|_| inst.step(&g)).collect();
    assert!(!inst.is_idle());
    inst.reset();
    let again: Vec<[f64; 2]> = (0..4800).map(|_| inst.step(&g)).collect();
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
    assert_eq!(inst.step(&g), [0.0; 2]);
}

/// Out-of-range sample rates are refused with a clear error, not a panic.
#[test]
fn bad_sample_rates_are_refused() {
    let asset = ModalAsset::embedded();
    for fs in [999.0, 800_000.0, 0.0, -48_000.0, f64::INFINITY, f64::NAN] {
        let e = Instrument::new(&asset, fs, 10_000.0, Medium::Air)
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
    let inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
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

/// No clicks on switches and jumps: the model, the damping preset or the output switched
/// (the instrument crossfades over 20 ms), and the friction law's constants (ramped over
/// 20 ms) or the microphones (over 200 ms) moved, as the plugin's smoothers do. A click is
/// a step larger than any the bowed string makes on its own: from the change to 10 ms
/// after its ramp, no sample-to-sample step on either channel exceeds the largest one of
/// the steady motion before (0.3 s) or after (0.3-1.0 s later) it, or of the same bowing
/// left unchanged over the same samples. (Stick-slip has sharp corners of its own,
/// and a change of timbre may bring larger steady steps: the after-window allows for them.
/// It is long because in air the motion at μ_s = 1.2 wanders: its largest step in each
/// 30 ms goes from 0.18 to 0.24 over the second after the change, whether μ_s is ramped
/// over 20 ms, 200 ms or 2 s.) A new friction law is the string's own once the strings
/// have its last value, at the first control tick after the ramp: the switch's window ends
/// there and its own motion begins. The string answers a raised μ_s with sharper slips for
/// a second: on the microphone the sharpest step within the ramp is 0.189 against 0.249 in
/// the motion after it (on the body with the air as states 0.167 against 0.208, and the
/// first of the sharper slips 8 ms after the law has stopped moving, which the window's
/// old 10 ms margin had counted as the switch's). The law's constants act on the force only
/// through the slips, so even a jump
/// (no ramp) stays below the string's steady steps: those cases show the strings take a
/// new law without a step of their own, not that the ramp is needed.
#[test]
fn switching_models_presets_outputs_and_friction_does_not_click() {
    use erhu::engine::instrument::Gesture;
    use erhu::engine::output::{MicPair, Output};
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
    let with = |f: &dyn Fn(&mut Gesture)| {
        let mut g = base;
        f(&mut g);
        g
    };
    let changes: [(&str, Gesture); 11] = [
        (
            "coupled -> uncoupled",
            with(&|g| g.model = Model::Uncoupled),
        ),
        ("coupled -> kishi", with(&|g| g.model = Model::Kishi)),
        (
            "default -> paper damping",
            with(&|g| g.damping = DampingPreset::Paper),
        ),
        ("mu_s 0.8 -> 1.2", with(&|g| g.law = law(1.2, 0.3, 0.01))),
        ("mu_d 0.3 -> 0.5", with(&|g| g.law = law(0.8, 0.5, 0.01))),
        ("v0 0.01 -> 0.05", with(&|g| g.law = law(0.8, 0.3, 0.05))),
        (
            "microphone -> skin velocity",
            with(&|g| g.output = Output::SkinVelocity),
        ),
        (
            "microphone -> bridge force",
            with(&|g| g.output = Output::BridgeForce),
        ),
        ("microphones 1 m -> 3 m", with(&|g| g.mics.distance = 3.0)),
        (
            "microphones in front -> beside",
            with(&|g| g.mics.angle = 90.0),
        ),
        (
            "microphones uncompensated 1 m -> 0.5 m",
            with(&|g| {
                g.mics.compensated = false;
                g.mics.distance = 0.5;
            }),
        ),
    ];
    let ramp = (0.02 * FS) as usize;
    let mic_ramp = (f64::from(erhu::plugin::params::MIC_SMOOTH_MS) * 1e-3 * FS) as usize;
    for (what, to) in changes {
        let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
        let mut g = base;
        g.mics.compensated = to.mics.compensated;
        let before: Vec<[f64; 2]> = (0..(0.6 * FS) as usize).map(|_| inst.step(&g)).collect();
        // The same bowing left unchanged over the change's samples: the motion still
        // settles at 0.6 s (the ear tuning the peg), and its own corners there may pass
        // every one of the 0.3 s before.
        let unchanged: Vec<[f64; 2]> = {
            let mut twin = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
            let n = before.len() + (0.25 * FS) as usize;
            let run: Vec<[f64; 2]> = (0..n).map(|_| twin.step(&g)).collect();
            assert_eq!(run[..before.len()], before[..], "the twin bows alike");
            run[before.len() - 1..].to_vec()
        };
        g.model = to.model;
        g.damping = to.damping;
        g.output = to.output;
        let after: Vec<[f64; 2]> = (0..(1.0 * FS) as usize)
            .map(|i| {
                let w = (i as f64 / ramp as f64).min(1.0);
                let mix = |a: f64, b: f64| a + w * (b - a);
                g.law = law(
                    mix(base.law.mu_s, to.law.mu_s),
                    mix(base.law.mu_d, to.law.mu_d),
                    mix(base.law.v0, to.law.v0),
                );
                let w = (i as f64 / mic_ramp as f64).min(1.0);
                let mix = |a: f64, b: f64| a + w * (b - a);
                g.mics = MicPair {
                    distance: mix(base.mics.distance, to.mics.distance),
                    angle: mix(base.mics.angle, to.mics.angle),
                    ..to.mics
                };
                inst.step(&g)
            })
            .collect();
        // The change and 10 ms after its ramp; a friction law reaches the strings at the
        // control ticks, so it has stopped moving one control interval after its ramp.
        let moved = to.mics != base.mics;
        let relaw = to.law != base.law;
        let change = if moved {
            mic_ramp + (0.01 * FS) as usize
        } else if relaw {
            ramp + CONTROL_INTERVAL
        } else {
            ramp + (0.01 * FS) as usize
        };
        // A moving pair passes places louder than both ends (turned off the axis, one
        // side hears more of the open back): its steady motion there counts as steady.
        // The microphones do not touch the strings, so the same bowing heard by a still
        // pair at each of 33 places along the path, over the same samples, is what the
        // moving pair may reach, raised by its Doppler factor 1 + v/c.
        let along: Vec<[f64; 2]> = if moved {
            let speed = ((to.mics.distance - base.mics.distance).abs()
                + base.mics.distance.max(to.mics.distance)
                    * (to.mics.angle - base.mics.angle).abs().to_radians())
                / (mic_ramp as f64 / FS);
            let doppler = 1.0 + speed / 343.0;
            let mut loudest = [0.0f64; 2];
            for k in 0..=32 {
                let w = k as f64 / 32.0;
                let mut still = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
                let mut h = g;
                h.mics = MicPair {
                    distance: base.mics.distance + w * (to.mics.distance - base.mics.distance),
                    angle: base.mics.angle + w * (to.mics.angle - base.mics.angle),
                    ..to.mics
                };
                h.law = base.law;
                let out: Vec<[f64; 2]> =
                    (0..before.len() + change).map(|_| still.step(&h)).collect();
                for (c, l) in loudest.iter_mut().enumerate() {
                    let x: Vec<f64> = out[before.len() - 1..].iter().map(|y| y[c]).collect();
                    *l = l.max(doppler * max_step(&x));
                }
            }
            vec![loudest]
        } else {
            vec![[0.0; 2]]
        };
        for c in 0..2 {
            let channel = |x: &[[f64; 2]]| x.iter().map(|y| y[c]).collect::<Vec<f64>>();
            let (before, after) = (channel(&before), channel(&after));
            // A new friction law's motion after its ramp is the string's own.
            let own_from = if relaw { change } else { (0.3 * FS) as usize };
            let steady = max_step(&before[(0.3 * FS) as usize..])
                .max(max_step(&after[own_from..]))
                .max(max_step(&channel(&unchanged)[..change + 1]))
                .max(along[0][c]);
            let mut around = vec![*before.last().unwrap()];
            around.extend_from_slice(&after[..change]);
            let switch = max_step(&around);
            eprintln!(
                "{what}, channel {c}: largest step {switch:.4} at the change, {steady:.4} steady"
            );
            assert!(
                switch <= steady,
                "{what}, channel {c}: a step of {switch} at the change, {steady} in steady bowing"
            );
        }
    }
}

/// One implementation per model: the CLI's render (`offline::render`, with table 1's
/// tensions) and the plugin's instrument (its ear off, so it places the finger by the same
/// formula and leaves the pegs) play the paper's bowed A4 to the same samples on every
/// model, in vacuo and in air, and at the microphones, up to the instrument's loudness
/// matching (`output_gain`, `PRESSURE_GAIN`). They step the same `Voice`; this ties the two
/// drivers that place it.
#[test]
fn the_render_and_the_instrument_play_the_same_samples() {
    use erhu::engine::instrument::Gesture;
    use erhu::engine::output::{MicPair, Output, PRESSURE_GAIN, output_gain};
    use erhu::offline::render::{MicPositions, RenderSettings, Tuning, render};
    let asset = ModalAsset::embedded();
    let n = 4_800;
    // The instrument's uncompensated pair at 1.5 m, 40° off the skin's normal.
    let mics = MicPair {
        distance: 1.5,
        angle: 40.0,
        spread: 20.0,
        compensated: false,
    };
    let mut runs = vec![];
    for model in Model::ALL {
        for medium in [Medium::Vacuum, Medium::Air] {
            runs.push((model, medium, Output::SkinVelocity));
        }
    }
    runs.push((Model::Coupled, Medium::Air, Output::Microphone));
    for (model, medium, output) in runs {
        let mut reference = Vec::with_capacity(n);
        let axes = asset.strings[1].axes;
        let heard = output == Output::Microphone;
        let microphones = if heard {
            MicPositions::new(&mics.positions()).unwrap()
        } else {
            MicPositions::default()
        };
        let s = RenderSettings {
            duration: n as f64 / FS,
            tuning: Tuning::Table,
            medium,
            microphones,
            ..RenderSettings::paper(model)
        };
        render(&asset, &s, |row| {
            reference.push(if heard {
                let side = 0.5 * (row.pressure[1] - row.pressure[2]);
                [row.pressure[0] + side, row.pressure[0] - side]
            } else if model == Model::Kishi {
                let [fy, fz] = row.bridge_force;
                [fy * axes[1][2] + fz * axes[2][2]; 2]
            } else {
                [row.receiver_vel; 2]
            })
        })
        .unwrap();
        let mut inst = Instrument::new(&asset, FS, f64::INFINITY, medium).unwrap();
        inst.set_ear(false);
        let mut g = Gesture::paper(&asset);
        g.model = model;
        g.output = output;
        g.mics = mics;
        // Switch to the model at rest, so no crossfade plays into the comparison.
        g.bow.force = 0.0;
        inst.step(&g);
        inst.reset();
        g.bow.force = RenderSettings::paper(model).bow_force;
        let gain = if heard {
            PRESSURE_GAIN
        } else {
            output_gain(model)
        };
        let peak = reference
            .iter()
            .fold(0.0f64, |m, v| m.max(v[0].abs()).max(v[1].abs()));
        assert!(peak > 0.0, "{model:?} {medium:?} {output:?} is silent");
        for (i, want) in reference.iter().enumerate() {
            let got = inst.step(&g).map(|y| y / gain);
            for c in 0..2 {
                assert!(
                    (got[c] - want[c]).abs() <= 1e-9 * peak,
                    "{model:?} {medium:?} {output:?}, sample {i}, channel {c}: instrument {:e}, render {:e}",
                    got[c],
                    want[c]
                );
            }
        }
    }
}

/// Amplitude of `x` at `hz` (Hann-windowed projection).
fn amplitude(x: &[f64], hz: f64) -> f64 {
    let n = x.len() as f64;
    let w = std::f64::consts::TAU * hz / FS;
    let (mut re, mut im) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let hann = 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n).cos();
        re += hann * v * (w * i as f64).cos();
        im -= hann * v * (w * i as f64).sin();
    }
    2.0 * (re * re + im * im).sqrt() / (0.5 * n)
}

/// The stereo pair is mono-compatible: for the bowed A4 and D4 with the pair at its widest
/// spread (30°, the default) in front, turned 45°, beside the body and behind it, the mono sum
/// `L + R` (a host's fold-down) is never more than 3 dB below the louder channel at any
/// harmonic below 2 kHz within 40 dB of the strongest (below that a harmonic is noise in a
/// 0.5 s window). Losing 3 dB needs the two channels 139° apart in phase at equal levels:
/// the sum cancels only where the pair's paths differ by well over a quarter wavelength.
/// (Half the sum, against the louder, would also count a mere difference of level: with
/// one microphone near a null of the body's pattern it is 6 dB down with nothing
/// cancelled.) The pair being mid-side, the sum is the centre's pressure; what can fail is
/// a side larger than the mid. That is no comb but the body's pattern where the centre
/// stands in a dip of it between the two sides (its pressure 6 dB under each side's, the
/// three pressures read from the engine): the mono sum is then the dip a microphone there
/// hears, and the channels carry the sides' sound. At a dip the test asserts that the sum
/// is the centre's pressure. Behind the body (the pair at 135°, 3 m) the real field itself
/// fails the 3 dB: the coupled BEM, driven at the bridge, gives the same three positions a
/// mid-side sum 4.8 dB under the louder channel at 1.3 kHz, where the skin's and the open
/// back's sound cross; there the test asserts at every harmonic that the sum is the
/// centre's pressure, which is what makes the pair comb-free, and reports the loss. Off the
/// body's axis, the channels must also differ (by more than 1 dB at some harmonic): a pair
/// that were one microphone twice would pass the rest.
#[test]
fn the_stereo_pair_sums_to_mono_without_a_comb() {
    use erhu::engine::instrument::Gesture;
    use erhu::engine::output::{MicPair, PRESSURE_GAIN};
    let asset = ModalAsset::embedded();
    let pairs = [
        MicPair::default(),
        MicPair {
            angle: 45.0,
            ..MicPair::default()
        },
        MicPair {
            angle: 90.0,
            ..MicPair::default()
        },
        MicPair {
            angle: 135.0,
            distance: 3.0,
            ..MicPair::default()
        },
    ];
    for (string, hz) in [
        (erhu::model::StringId::Outer, 440.0),
        (erhu::model::StringId::Inner, 293.66),
    ] {
        for mics in pairs {
            let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
            let mut g = Gesture::paper(&asset);
            g.string = string;
            g.pitch_hz = hz;
            g.bow.force = 0.5;
            g.bow.speed = 0.4;
            g.mics = mics;
            let mut pressures = Vec::with_capacity(FS as usize);
            let out: Vec<[f64; 2]> = (0..FS as usize)
                .map(|_| {
                    let y = inst.step(&g);
                    pressures.push(inst.last_sample().strings.pressure);
                    y
                })
                .collect();
            let tail = &out[out.len() / 2..];
            let heard = &pressures[pressures.len() / 2..];
            let channel = |c: usize| tail.iter().map(|y| y[c]).collect::<Vec<f64>>();
            let (l, r) = (channel(0), channel(1));
            let at = |m: usize| heard.iter().map(|p| p[m]).collect::<Vec<f64>>();
            let (centre, left, right) = (at(0), at(1), at(2));
            let mono: Vec<f64> = l.iter().zip(&r).map(|(a, b)| a + b).collect();
            let f0 = common::pitch(&l, FS, hz);
            let harmonics: Vec<f64> = (1..)
                .map(|h| h as f64 * f0)
                .take_while(|&f| f < 2000.0)
                .collect();
            let levels: Vec<[f64; 3]> = harmonics
                .iter()
                .map(|&f| [amplitude(&l, f), amplitude(&r, f), amplitude(&mono, f)])
                .collect();
            let strongest = levels.iter().fold(0.0f64, |m, a| m.max(a[0]).max(a[1]));
            let mut worst = f64::INFINITY;
            for (h, a) in levels.iter().enumerate() {
                let louder = a[0].max(a[1]);
                if louder < 0.01 * strongest {
                    continue;
                }
                let f = harmonics[h];
                let [c, sl, sr] = [&centre, &left, &right].map(|x| amplitude(x, f));
                let behind = mics.angle > 90.0;
                if behind || c < 0.5 * sl.min(sr) {
                    let sum = 2.0 * PRESSURE_GAIN * c;
                    assert!(
                        (a[2] - sum).abs() <= 1e-9 * sum,
                        "{mics:?} on {hz} Hz: harmonic {}, mono {:.3e} is not the centre's {sum:.3e}",
                        h + 1,
                        a[2]
                    );
                    worst = worst.min(20.0 * (a[2] / louder).log10());
                    eprintln!(
                        "{hz} Hz, {mics:?}: harmonic {} ({f:.0} Hz) behind the body or in a dip of the pattern: the centre {:.1} dB from the quieter side, mono {:.1} dB from the louder",
                        h + 1,
                        20.0 * (c / sl.min(sr)).log10(),
                        20.0 * (a[2] / louder).log10()
                    );
                    continue;
                }
                let db = 20.0 * (a[2] / louder).log10();
                worst = worst.min(db);
                assert!(
                    db > -3.0,
                    "{mics:?} on {hz} Hz: harmonic {} ({:.0} Hz) is {db:.1} dB down in mono",
                    h + 1,
                    harmonics[h]
                );
            }
            // And it is a stereo pair: off the body's axis its channels differ.
            let apart = levels
                .iter()
                .filter(|a| a[0].max(a[1]) >= 0.01 * strongest)
                .map(|a| (20.0 * (a[0] / a[1]).log10()).abs())
                .fold(0.0f64, f64::max);
            eprintln!(
                "{hz} Hz, {mics:?}: mono sum at worst {worst:.2} dB from the louder; channels up to {apart:.2} dB apart"
            );
            if mics.angle != 0.0 {
                assert!(
                    apart > 1.0,
                    "{mics:?} on {hz} Hz: no stereo ({apart:.2} dB)"
                );
            }
        }
    }
}

/// An output chosen while the instrument rests is the output from the first sample of the
/// next note (nothing to crossfade from): the skin's velocity on both channels, though the
/// pair stood off the axis, where its channels differ.
#[test]
fn an_output_chosen_at_rest_sounds_from_the_first_sample() {
    use erhu::engine::instrument::Gesture;
    use erhu::engine::output::Output;
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
    let mut g = Gesture::paper(&asset);
    g.mics.angle = 45.0;
    g.bow.force = 0.0;
    for _ in 0..4800 {
        inst.step(&g);
    }
    g.output = Output::SkinVelocity;
    inst.step(&g);
    g.bow.force = 0.5;
    let out: Vec<[f64; 2]> = (0..4800).map(|_| inst.step(&g)).collect();
    assert!(out.iter().any(|y| y[0] != 0.0), "silent");
    assert!(out.iter().all(|y| y[0] == y[1]), "the channels differ");
}

/// An A4 reference of 415 Hz tunes the open strings down a semitone (the outer to 415 Hz,
/// the inner a fifth below): a bowed 415 Hz is the open outer string, no finger on it, and
/// sounds within 3 cents of 415 Hz (the ear's peg corrects the body's 2-6 cents, as at
/// 440). Moved while the string sounds, the pegs turn at 250 cents a second.
#[test]
fn the_strings_tune_to_the_a4_reference() {
    use erhu::engine::instrument::Gesture;
    use erhu::model::StringId;
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
    let open_length = inst.sounding_length(StringId::Outer);
    let at_440 = StringId::BOTH.map(|s| inst.open_hz(s));
    inst.tune_strings(415.0);
    let cents = |a: f64, b: f64| 1200.0 * (a / b).log2();
    for s in StringId::BOTH {
        let moved = cents(inst.open_hz(s), at_440[s.index()]) - cents(415.0, 440.0);
        assert!(moved.abs() < 1e-9, "{s:?} open {:.3} Hz", inst.open_hz(s));
    }
    let mut g = Gesture::paper(&asset);
    g.pitch_hz = 415.0;
    g.bow.force = 0.5;
    g.bow.speed = 0.4;
    g.bow.angle = 0.0;
    g.bow_position = 0.05;
    let x: Vec<f64> = (0..(2.0 * FS) as usize).map(|_| inst.step(&g)[0]).collect();
    assert_eq!(
        inst.sounding_length(StringId::Outer),
        open_length,
        "415 Hz plays the open string"
    );
    let (f, _) = erhu::figures::measure::pitch(&x[(1.5 * FS) as usize..], FS, 415.0);
    assert!(cents(f, 415.0).abs() < 3.0, "sounds {f:.2} Hz");
    // Back to 440 while bowing: 0.1 s later the pegs have turned 25 cents.
    inst.tune_strings(440.0);
    for _ in 0..(0.1 * FS) as usize {
        inst.step(&g);
    }
    let turned = cents(inst.strings_a4_hz(), 415.0);
    assert!(
        (turned - 25.0).abs() < 0.2,
        "turned {turned:.2} cents in 0.1 s"
    );
}

/// What a rate holds, as the plugin logs it: nothing to say at 44.1 kHz and up; at 3 kHz
/// the top notes (fundamentals above 1350 Hz) are lost and the skin's modes with them; at
/// 1 kHz none of the skin's response is left.
#[test]
fn low_rates_say_what_they_cannot_hold() {
    let asset = ModalAsset::embedded();
    let limits = |fs| {
        Instrument::new(&asset, fs, 10_000.0, Medium::Air)
            .unwrap()
            .rate_limits()
    };
    for fs in [44_100.0, 48_000.0, 768_000.0] {
        let l = limits(fs);
        assert!(l.warnings().is_empty(), "{fs} Hz: {:?}", l.warnings());
        assert_eq!(
            l.receiver_share, 1.0,
            "{fs} Hz keeps every body mode asked for"
        );
    }
    let at3k = limits(3_000.0);
    assert_eq!(at3k.highest_mode_hz, 1350.0);
    let w = at3k.warnings();
    assert!(w.len() == 2 && w[0].contains("above MIDI key 88"), "{w:?}");
    let at1k = limits(1_000.0);
    assert!(at1k.receiver_share < 1e-6, "{}", at1k.receiver_share);
    assert!(
        at1k.warnings()[1].contains("0.0% of the skin"),
        "{:?}",
        at1k.warnings()
    );
}
