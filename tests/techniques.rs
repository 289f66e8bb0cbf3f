//! The player's techniques against their physics, played through the same [`Player`] the
//! plugin runs (the skin velocity heard, the body in air): pressing vibrato's pitch follows
//! the tension by the string formula, a pluck rings at its note and decays as the free
//! string does, tremolo's and spiccato's strokes and the trill's notes come at their rates,
//! the slides keep their shapes, and a keyswitch changes technique without a click.

mod common;

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Body, Coupled, CoupledSettings, Placement};
use erhu::engine::instrument::{Gesture, Instrument};
use erhu::engine::output::Output;
use erhu::engine::performer::{
    Controls, Event, PLAYED_BODY_MAX_HZ, Performer, Player, StringChoice, equal_tempered_hz,
};
use erhu::engine::technique::{SlideKind, Technique, TremoloSync, VibratoKind};
use erhu::figures::measure::{band_envelope, hann_power, modulation, pitch, strongest_line};
use erhu::modal::asset::{Medium, ModalAsset, ValidAsset};
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

const FS: f64 = 48_000.0;

fn cents(f: f64, f0: f64) -> f64 {
    1200.0 * (f / f0).log2()
}

fn controls() -> Controls {
    Controls {
        output: Output::SkinVelocity,
        ..Controls::default()
    }
}

fn on(key: u8, velocity: f64) -> Event {
    Event::NoteOn {
        key,
        hz: equal_tempered_hz(key),
        velocity,
    }
}

/// Plays `events` (at seconds) for `seconds` on the plugin's player; the left channel.
fn play(c: &Controls, events: &[(f64, Event)], seconds: f64) -> Vec<f64> {
    play_with_peg(c, events, seconds).0
}

/// As [`play`], with the pegs' corrections (cents) the ear made, by string index.
fn play_with_peg(c: &Controls, events: &[(f64, Event)], seconds: f64) -> (Vec<f64>, [f64; 2]) {
    play_by(c, events, seconds, true)
}

/// As [`play_with_peg`], with the player's ear on or off (off, the strings keep table 1's
/// tuning whatever was played before).
fn play_by(c: &Controls, events: &[(f64, Event)], seconds: f64, ear: bool) -> (Vec<f64>, [f64; 2]) {
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, PLAYED_BODY_MAX_HZ, Medium::Air).unwrap();
    inst.set_ear(ear);
    let mut player = Player::new(inst, FS);
    let mut next = events.iter().peekable();
    let x = (0..(seconds * FS) as usize)
        .map(|i| {
            while let Some((_, e)) = next.next_if(|(t, _)| (t * FS).round() as usize <= i) {
                player.event(*e, c);
            }
            f64::from(player.sample(c, 1.0)[0])
        })
        .collect();
    let peg = StringId::BOTH.map(|st| player.instrument().peg_cents(st));
    (x, peg)
}

fn span(x: &[f64], t0: f64, t1: f64) -> &[f64] {
    &x[(t0 * FS) as usize..(t1 * FS) as usize]
}

/// The strongest envelope modulation of the component near `f` over `x`, 3-40 Hz.
fn envelope_rate(x: &[f64], f: f64) -> f64 {
    let hop = 120; // 2.5 ms
    let env = band_envelope(x, FS, f, (0.02 * FS) as usize, hop);
    modulation(&env, FS / hop as f64, 3.0, 40.0).freq_hz
}

/// A held pressure raises a stopped string's pitch as its tension does: `f ∝ √T`, so a
/// tension `2^(2c/1200)` times higher is `c` cents sharp. The finger stays where it was (the
/// ear off, so nothing corrects it). Bound: 1.5 cents at 60 cents of pressure. The string's
/// stiffness makes its modes slightly less than `√T`-proportional (the inharmonicity
/// `B ∝ 1/T` falls with the tension: at B ~1e-4 that is under 0.1 cent), and the bowed
/// pitch's flattening depends on the bow's place in Schelleng's range, which a 3.5% higher
/// wave impedance moves by as much; the pitch estimate over 0.6 s is good to 0.1 cent.
#[test]
fn pressing_raises_the_pitch_as_the_tension_does() {
    let asset = ModalAsset::embedded();
    let note = equal_tempered_hz(71); // B4, stopped on the outer string
    let heard = |press_cents: f64| {
        let mut inst = Instrument::new(&asset, FS, PLAYED_BODY_MAX_HZ, Medium::Air).unwrap();
        inst.set_ear(false);
        let g = Gesture {
            string: StringId::Outer,
            pitch_hz: note,
            bow: BowInput {
                speed: 0.4,
                force: 0.5,
                angle: 0.0,
            },
            bow_position: 0.03,
            output: Output::SkinVelocity,
            press_cents,
            ..Gesture::paper(&asset)
        };
        let x: Vec<f64> = (0..(1.4 * FS) as usize).map(|_| inst.step(&g)[0]).collect();
        pitch(span(&x, 0.8, 1.4), FS, note).0
    };
    let (free, pressed) = (heard(0.0), heard(60.0));
    let rise = cents(pressed, free);
    assert!(
        (rise - 60.0).abs() < 1.5,
        "60 cents of pressure raised it {rise:.2} cents"
    );
}

/// Pressing vibrato only ever raises the pitch (the finger cannot lower the tension), up to
/// the depth; rolling vibrato goes both ways by the same depth. Frames of 40 ms (18 periods
/// of B4) follow a 5.5 Hz vibrato to within a fifth of its swing; bounds: the pressing
/// swing's floor within 4 cents of the note, its top between 60% and 105% of the depth.
#[test]
fn pressing_vibrato_rises_from_the_note_and_rolling_goes_both_ways() {
    let note = equal_tempered_hz(71);
    let track = |kind: VibratoKind| {
        let c = Controls {
            vibrato_kind: kind,
            vibrato_depth: 40.0,
            ..controls()
        };
        let x = play(
            &c,
            &[
                (0.0, on(71, 0.7)),
                (
                    0.6,
                    Event::Controller {
                        number: 1,
                        value: 1.0,
                    },
                ),
            ],
            2.2,
        );
        let frame = (0.04 * FS) as usize;
        let settled = span(&x, 0.6, 2.2);
        let mut out = Vec::new();
        let mut s = 0;
        while s + frame <= settled.len() {
            out.push(cents(pitch(&settled[s..s + frame], FS, note).0, note));
            s += frame / 4;
        }
        // The mod wheel's smoothing and the first swing are past after 0.4 s.
        out.split_off(out.len().min(40))
    };
    let range = |t: &[f64]| {
        (
            t.iter().copied().fold(f64::INFINITY, f64::min),
            t.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (lo, hi) = range(&track(VibratoKind::Pressing));
    assert!(lo > -4.0, "pressing dipped {lo:.1} cents below the note");
    assert!(
        hi > 0.6 * 40.0 && hi < 1.05 * 40.0 + 4.0,
        "pressing rose {hi:.1} cents"
    );
    let (lo, hi) = range(&track(VibratoKind::Rolling));
    assert!(
        lo < -0.6 * 40.0 && hi > 0.6 * 40.0,
        "rolling: {lo:.1} to {hi:.1}"
    );
}

/// Both strings open, the outer bowed 5 cm from the bridge, the body in `medium` as played.
fn open_strings(asset: &ValidAsset, medium: Medium) -> CoupledSettings {
    CoupledSettings {
        bowed: StringId::Outer,
        bow_position: 0.05,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Default,
        sample_rate: FS,
        body_max_hz: PLAYED_BODY_MAX_HZ,
        medium,
    }
}

/// The strings' tensions (N) once the ear has turned the pegs `peg` cents (by string
/// index) from table 1's: `f ∝ √T`, so a peg `c` cents up is a tension `2^(c/600)` times.
fn tuned_tension(peg: [f64; 2]) -> [f64; 2] {
    let asset = ModalAsset::embedded();
    [0, 1].map(|i| asset.strings[i].section.tension * (peg[i] / 600.0).exp2())
}

/// The coupled model's modes within 3% of `near_hz`, the open strings at `tension` (N):
/// (Hz, share of the mode's modal mass in `string`'s y_S and z_S sine modes).
fn open_string_modes(string: StringId, tension: [f64; 2], near_hz: f64) -> Vec<(f64, [f64; 2])> {
    let asset = ModalAsset::embedded();
    let settings = open_strings(&asset, Medium::Air);
    let lengths = settings.lengths;
    let mut model = Coupled::new(&asset, &settings, Default::default()).unwrap();
    model.place(&Placement {
        tension,
        length: lengths,
        bowed: string,
        bow_position: 0.05,
        touch: None,
    });
    common::string_modes(&model, string, near_hz)
}

/// The coupled model's string-dominated modes within 3% of `near_hz`, the open strings at
/// `tension` (N): (Hz, share of the mode's modal mass in the outer string's y_S sine modes).
fn open_outer_modes(tension: [f64; 2], near_hz: f64) -> Vec<(f64, f64)> {
    open_string_modes(StringId::Outer, tension, near_hz)
        .into_iter()
        .map(|(f, share)| (f, share[0]))
        .filter(|(_, y)| *y > 0.2)
        .collect()
}

/// The span (Hz) of the coupled linear model's modes near the open `string`'s n-th partial
/// at `tension` that move mostly the string (at least 20% of their modal mass in its two
/// planes): the body splits each partial into the string's two planes and joins it to its
/// own modes nearby, so a partial is a cluster, not one frequency.
fn partial_span(string: StringId, tension: [f64; 2], near_hz: f64) -> (f64, f64) {
    open_string_modes(string, tension, near_hz)
        .into_iter()
        .filter(|(_, share)| share[0] + share[1] >= 0.2)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (f, _)| {
            (lo.min(f), hi.max(f))
        })
}

/// A pluck of the open A4, the bow off, rings at the string's own linear modes and each
/// decays as it does when the bow leaves the string: the finger's pull is gone once it lets
/// go. The A4 is bowed first, so the player's ear has tuned its peg. The body splits the
/// string's fundamental into two modes 1.8 Hz apart (0.26 and 0.73 of their modal mass in
/// y_S); the bow locks to the first (see the intonation test), the pluck rings in both.
/// Bounds: the pluck's strongest line over 1.1 s within 1 cent of a linear mode (the
/// modes are 7 cents apart, the line's peak found to 0.02 Hz), and each mode's decay rate
/// after the pluck within 10% of its rate after the bow, each measured from its line's power
/// in two successive windows of 2/Δf (a Hann window has a zero there, so the other mode
/// leaks nothing into it).
#[test]
fn a_pluck_rings_at_the_strings_own_modes_and_decays_as_the_free_string() {
    let note = equal_tempered_hz(69);
    let pizzicato = 41;
    let (x, peg) = play_with_peg(
        &controls(),
        &[
            (0.0, on(69, 0.8)),
            (1.5, Event::NoteOff { key: 69 }),
            (4.0, on(pizzicato, 1.0)),
            (4.01, Event::NoteOff { key: pizzicato }),
            (4.1, on(69, 0.8)),
            (4.2, Event::NoteOff { key: 69 }),
        ],
        7.0,
    );
    let f = strongest_line(span(&x, 4.2, 5.3), FS, 0.97 * note, 1.03 * note, 0.02);
    let modes = open_outer_modes(tuned_tension(peg), note);
    assert_eq!(
        modes.len(),
        2,
        "the body splits the fundamental in two: {modes:?}"
    );
    let nearest = modes
        .iter()
        .map(|m| cents(f, m.0))
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap();
    assert!(
        nearest.abs() < 1.0,
        "the pluck sounds {f:.2} Hz, {nearest:.2} cents from its nearest mode; modes {modes:?}"
    );
    let window = 2.0 / (modes[1].0 - modes[0].0).abs();
    let decay = |t0: f64, hz: f64| {
        let power = |t: f64| hann_power(span(&x, t, t + window), FS, &[hz])[0];
        10.0 * (power(t0 + window) / power(t0)).log10() / window
    };
    for (hz, _) in &modes {
        let (bowed, plucked) = (decay(1.6, *hz), decay(4.2, *hz));
        assert!(
            plucked < -1.0,
            "the pluck's {hz:.2} Hz decays ({plucked:.1} dB/s)"
        );
        assert!(
            (plucked / bowed - 1.0).abs() < 0.1,
            "{hz:.2} Hz: pluck {plucked:.2} dB/s, bowed release {bowed:.2} dB/s"
        );
    }
}

/// The bow's direction as the output shows it: the bow drags the string with a mean force
/// `μ f_B` along its motion, which the string carries to the bridge, so the bridge force
/// averaged over 10 ms (4.4 periods of A4: the oscillation cancels, the drag stays) takes
/// the sign of the bow's direction. Returns the reversals a second over `bridge`: changes of
/// that sign, each counted once the mean drag has passed a fifth of its largest on the other
/// side (a lifted spiccato bow leaves it near zero between strokes), between the first and
/// the last change over the time between them, whatever the window's edges cut.
fn reversals_per_second(bridge: &[f64]) -> f64 {
    let frame = (0.01 * FS) as usize;
    let drag: Vec<f64> = bridge
        .chunks_exact(frame)
        .map(|c| c.iter().sum::<f64>() / frame as f64)
        .collect();
    let threshold = 0.2 * drag.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (mut sign, mut changes) = (0.0, Vec::new());
    for (i, d) in drag.iter().enumerate() {
        if d.abs() > threshold && d.signum() != sign {
            if sign != 0.0 {
                changes.push((i * frame) as f64 / FS);
            }
            sign = d.signum();
        }
    }
    match (changes.first(), changes.last()) {
        (Some(a), Some(b)) if b > a => (changes.len() - 1) as f64 / (b - a),
        _ => 0.0,
    }
}

/// Tremolo's and spiccato's reversals, measured from the bridge force output: one a stroke.
/// Bound 5%: the reversals' times are found to a 10 ms frame, over a second or more.
#[test]
fn tremolo_and_spiccato_strokes_come_at_their_rates() {
    for (technique, rate) in [(Technique::Tremolo, 12.0), (Technique::Spiccato, 6.0)] {
        let c = Controls {
            technique,
            tremolo_rate: rate,
            spiccato_rate: rate,
            output: Output::BridgeForce,
            ..controls()
        };
        let x = play(&c, &[(0.0, on(69, 0.8))], 1.6);
        let measured = reversals_per_second(span(&x, 0.3, 1.55));
        assert!(
            (measured / rate - 1.0).abs() < 0.05,
            "{technique:?} at {rate} strokes/s measured {measured:.2}"
        );
    }
}

/// A tremolo synced to the tempo strokes at its note value: sixteenths at 90 quarter notes
/// a minute are 6 strokes a second, whatever the free rate says. Bound 5%, as above.
#[test]
fn a_synced_tremolo_follows_the_tempo() {
    let c = Controls {
        technique: Technique::Tremolo,
        tremolo_rate: 20.0,
        tremolo_sync: TremoloSync::Sixteenths,
        tempo_bpm: 90.0,
        output: Output::BridgeForce,
        ..controls()
    };
    let x = play(&c, &[(0.0, on(69, 0.8))], 1.6);
    let measured = reversals_per_second(span(&x, 0.3, 1.55));
    assert!(
        (measured / 6.0 - 1.0).abs() < 0.05,
        "measured {measured:.2} strokes/s"
    );
}

/// The trill's upper note (a tone above B4) sounds every other note: its fundamental's
/// envelope is modulated at half the trill rate. Bound 4%, as the strokes'.
#[test]
fn the_trill_alternates_at_its_rate() {
    let upper = equal_tempered_hz(73);
    let c = Controls {
        technique: Technique::Trill,
        trill_rate: 10.0,
        trill_interval: 2.0,
        ..controls()
    };
    let x = play(&c, &[(0.0, on(71, 0.8))], 1.6);
    let measured = envelope_rate(span(&x, 0.3, 1.6), upper);
    assert!(
        (measured / 5.0 - 1.0).abs() < 0.04,
        "the trill measured {measured:.2} Hz"
    );
}

/// The slides' shapes: at a quarter of the slide's time the slow start has covered less of
/// the interval than the even slide, the fast start more (the performer's pitch, before the
/// instrument).
#[test]
fn the_slides_keep_their_shapes() {
    let asset = ModalAsset::embedded();
    let inst = Instrument::new(&asset, FS, PLAYED_BODY_MAX_HZ, Medium::Vacuum).unwrap();
    let covered = |kind: SlideKind| {
        let c = Controls {
            slide_kind: kind,
            portamento: 0.2,
            vibrato_depth: 0.0,
            ..controls()
        };
        let mut p = Performer::new(FS);
        p.event(on(69, 0.8), &c, &inst);
        (0..1000).for_each(|_| {
            p.next(&c);
        });
        p.event(on(74, 0.8), &c, &inst);
        let mut at_quarter = 0.0;
        for i in 0..(0.2 * FS) as usize {
            let g = p.next(&c);
            if i + 1 == (0.05 * FS) as usize {
                at_quarter = g.pitch_hz;
            }
        }
        cents(at_quarter, equal_tempered_hz(69)) / 500.0
    };
    let (even, slow, fast) = (
        covered(SlideKind::Even),
        covered(SlideKind::SlowStart),
        covered(SlideKind::FastStart),
    );
    assert!((even - 0.25).abs() < 0.01, "even {even:.3}");
    assert!((slow - 0.0625).abs() < 0.01, "slow start {slow:.3}");
    assert!((fast - 0.4375).abs() < 0.01, "fast start {fast:.3}");
}

/// Keyswitches (below the erhu's range) choose the next note's technique and sound nothing
/// themselves; a phrase that switches technique at every note has no click: within 20 ms
/// of each switched note's start, no step from one sample to the next exceeds the largest
/// step of the same technique's note played from silence with the parameter choosing it
/// (its own attack and playing) plus the largest step of the string still ringing from the
/// note before, over the 20 ms before the switch: the new note's motion adds to the ringing
/// (a trill's first hammer and a pluck's release are their notes' largest steps, and land
/// on it). Measured, the onsets reach 0.24-0.98 of that bound.
#[test]
fn keyswitches_switch_technique_without_a_click() {
    let c = controls();
    let silent = play(
        &c,
        &[(0.0, on(37, 1.0)), (0.2, Event::NoteOff { key: 37 })],
        0.5,
    );
    assert!(
        silent.iter().all(|&v| v == 0.0),
        "a keyswitch sounds nothing"
    );
    let mut events = vec![(0.0, on(69, 0.7)), (1.0, Event::NoteOff { key: 69 })];
    // The harmonic plays A5, the outer string's second; a light finger lands on it and
    // leaves it for the arco A4 after.
    let switches = [
        (37u8, Technique::Tremolo, 69u8),
        (40, Technique::Spiccato, 69),
        (38, Technique::Trill, 69),
        (41, Technique::Pizzicato, 69),
        (39, Technique::Harmonic, 81),
        (36, Technique::Arco, 69),
    ];
    for (i, (ks, _, key)) in switches.iter().enumerate() {
        let t = 1.0 + i as f64;
        events.push((t, on(*ks, 1.0)));
        events.push((t + 0.01, Event::NoteOff { key: *ks }));
        events.push((t + 0.02, on(*key, 0.7)));
        events.push((t + 0.98, Event::NoteOff { key: *key }));
    }
    // The ear off: it tunes the pegs by what the phrase played before, and the same note
    // alone would be bowed on a string tuned otherwise (with the ear on, the harmonic after
    // the phrase, its peg 6 cents up, reached 1.15 of the bound its fresh string gives).
    let x = play_by(&c, &events, 7.0, false).0;
    let largest_step = |s: &[f64]| s.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs()));
    for (i, (ks, technique, key)) in switches.iter().enumerate() {
        let alone = play_by(
            &Controls {
                technique: *technique,
                ..c
            },
            &[(0.0, on(*key, 0.7)), (0.96, Event::NoteOff { key: *key })],
            0.96,
            false,
        )
        .0;
        let t = 1.02 + i as f64;
        let bound = largest_step(&alone) + largest_step(span(&x, t - 0.04, t - 0.02));
        let onset = largest_step(span(&x, t - 0.02, t + 0.02));
        eprintln!("switch {ks}: {:.3} of its bound", onset / bound);
        assert!(
            onset <= bound,
            "switch {ks}: step {onset:.3e} against its own and the ringing's {bound:.3e} ({:.2})",
            onset / bound
        );
    }
}

/// Natural harmonics: a light finger at 1/n of the open string from the nut (a point
/// damper of twice the string's wave impedance) leaves the partials with a node there and
/// drains the rest, so the string sounds its n-th partial. Each string's open note is bowed
/// first, so the ear tunes its peg as a player tunes before playing (the ear does not touch
/// the harmonic itself: no finger can correct it); then the 2nd to 4th harmonics, each from
/// a keyswitch. Bounds: the open string's fundamental at least 20 dB below the harmonic at
/// the microphone, and the pitch within 5 cents (the bow's flattening of a note, and the
/// just-noticeable difference) of the partial's own modes in the coupled linear model at
/// the tension the ear set. Those modes are a cluster (the string's two planes split by
/// the bridge's admittance, and the body's modes nearby: measured spans of 6 to 55 cents,
/// the widest where the outer string's 3rd partial meets the skin's mode at 1.3 kHz),
/// not n times the open pitch: the 3rd partial is near a just fifth, and none is exactly
/// n times a fundamental that is split itself.
#[test]
fn natural_harmonics_sound_their_partials() {
    let c = Controls::default();
    for (string, id, open_key) in [
        (StringChoice::Inner, StringId::Inner, 62u8),
        (StringChoice::Outer, StringId::Outer, 69u8),
    ] {
        for (n, semitones) in [(2u8, 12u8), (3, 19), (4, 24)] {
            let key = open_key + semitones;
            let c = Controls { string, ..c };
            let (x, peg) = play_with_peg(
                &c,
                &[
                    (0.0, on(open_key, 0.7)),
                    (1.5, Event::NoteOff { key: open_key }),
                    (1.6, on(39, 1.0)),
                    (1.61, Event::NoteOff { key: 39 }),
                    (1.62, on(key, 0.7)),
                    (3.2, Event::NoteOff { key }),
                ],
                3.2,
            );
            let f_open = equal_tempered_hz(open_key);
            let (lo, hi) = partial_span(id, tuned_tension(peg), f64::from(n) * f_open);
            assert!(
                lo <= hi,
                "{string:?} harmonic {n}: no string mode near the partial"
            );
            let tail = span(&x, 2.4, 3.2);
            let (f, _) = pitch(tail, FS, 0.5 * (lo + hi));
            let p = hann_power(tail, FS, &[f_open, f]);
            let below = 10.0 * (p[1] / p[0]).log10();
            // Cents outside the cluster [lo, hi]; zero inside it.
            let off = cents(f, lo).min(0.0) + cents(f, hi).max(0.0);
            eprintln!(
                "{string:?} harmonic {n}: {f:.2} Hz, {off:+.2} cents outside its modes \
                 {lo:.2}..{hi:.2} Hz ({:+.2} cents from n x the open note); fundamental \
                 {below:.1} dB below",
                cents(f, f64::from(n) * f_open),
            );
            assert!(
                off.abs() <= 5.0,
                "{string:?} harmonic {n}: {f:.2} Hz, {off:+.2} cents outside {lo:.2}..{hi:.2}"
            );
            assert!(
                below >= 20.0,
                "{string:?} harmonic {n}: the fundamental only {below:.1} dB below"
            );
        }
    }
}

/// The light finger's damping, against the analytic result. On Kishi's ideal string (fixed
/// ends, no stiffness, exact harmonic modes), a point damper `c` at `x` adds to partial k's
/// amplitude decay rate `c φ_k(x)²/2 = c sin²(kπx/L)/(μL)` (first order in `c`, exact as
/// `c` falls against the partials' spacing; at `c = Z₀/50` the next order is ~1e-4 of it).
/// Plucked at the bow point, with and without the finger at `0.3 L`: each of the first three
/// partials' added decay within 1% of the formula (measured from the line's power in two
/// successive 0.1 s windows, exact for an exponential but for the other partials' leakage;
/// the third partial's sin² is 0.1, so its bound is 1% of the first partial's). Measured:
/// 0.1%, 0.3% and 0.8% of each one's own.
#[test]
fn a_light_finger_damps_each_partial_as_the_point_damper_formula() {
    let asset = ModalAsset::embedded();
    let settings = open_strings(&asset, Medium::Vacuum);
    let length = settings.lengths[StringId::Outer.index()];
    let plucked = |touch: bool| {
        let mut model =
            Coupled::with_body(&asset, &settings, Default::default(), Body::RigidIdeal).unwrap();
        model.place(&Placement {
            touch: touch.then_some(0.3 * length),
            ..model.placement()
        });
        model.set_touch_damping(0.02);
        let still = BowInput {
            speed: 0.0,
            force: 0.0,
            angle: 0.0,
        };
        (0..(1.0 * FS) as usize)
            .map(|i| {
                model.set_pluck(if i < 240 { 0.5 } else { 0.0 });
                model.step(still).bridge_force[0]
            })
            .collect::<Vec<f64>>()
    };
    let (free, touched) = (plucked(false), plucked(true));
    let sec = &asset.strings[StringId::Outer.index()].section;
    let (tension, mu) = (sec.tension, sec.linear_density());
    let c = 0.02 * (tension * mu).sqrt();
    let f0 = (tension / mu).sqrt() / (2.0 * length);
    let window = 0.1;
    // Amplitude decay rate (1/s) of the line at `hz` from 0.1 s on.
    let rate = |x: &[f64], hz: f64| {
        let power = |t: f64| hann_power(span(x, t, t + window), FS, &[hz])[0];
        -0.5 * (power(0.1 + window) / power(0.1)).ln() / window
    };
    let first = c / (mu * length) * (0.3 * std::f64::consts::PI).sin().powi(2);
    for k in 1..=3 {
        let hz = f64::from(k) * f0;
        let added = rate(&touched, hz) - rate(&free, hz);
        let want = c / (mu * length) * (f64::from(k) * 0.3 * std::f64::consts::PI).sin().powi(2);
        eprintln!("partial {k}: added decay {added:.3}/s, formula {want:.3}/s");
        assert!(
            (added - want).abs() <= 0.01 * want.max(first),
            "partial {k}: added decay {added:.3}/s, formula {want:.3}/s"
        );
    }
}
