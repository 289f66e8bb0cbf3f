//! The model's own intonation, the ear off: the finger stops each note where the ideal
//! string's formula puts it, the pegs stay at table 1's tensions, and the performer bows as
//! the plugin does (its default patch: the bow within 0.2 of the sounding length, the force
//! scaled with it). Every semitone of both strings is compared with the coupled model's own
//! linear partials for the length the finger left, not with the equal-tempered note: what
//! the ear would have to correct is then the physics' own pitch error, bounded here.
//!
//! The body splits each string's fundamental into a mode mostly in y_S and one mostly in z_S
//! (their difference is the beat of figs. 17-19), and near a body resonance into several.
//! The plugin bows along y_S (angle 0), and Helmholtz motion locks to the modes it drives
//! there: mostly the one with the larger y_S share, but on some notes the other (the open
//! A4, nearest its mode with 0.26 in y_S; which one a note locks to is as sensitive as any
//! regime boundary). Helmholtz motion is periodic: its partials sound at exact multiples of
//! one frequency, while the string's own modes are not harmonic (its stiffness, and the
//! body's reactance, different at each partial), so the period settles among the partials'
//! own pitches `f_n / n` together (McIntyre, Schumacher & Woodhouse 1983, "On the
//! oscillations of musical instruments": the regime is mode-locked), not at the
//! fundamental's alone. Where the body moves one partial, the pitch stays with the others:
//! at D#6 on the outer string, by the wolf, the two models of the air put the fundamental's
//! y_S mode 5.3 cents apart (1246.1 and 1250.0 Hz) and leave the third partial where it was
//! (1248.2 and 1248.0 Hz per n), and the bowed pitch is the same to 0.01 Hz with both,
//! 1243.52 Hz. So the bowed pitch is compared with the nearest of the first three partials'
//! own pitches among the modes with at least 0.2 of their modal mass in the bowed string's
//! y_S sine modes (the fundamental's pair is 5 cents apart at D4 and 10 to 35 cents above).
//! What separates the pitch from them is the flattening effect: Helmholtz motion sounds
//! below the string's own fundamental by an amount that grows with the bow force, a few
//! cents at ordinary forces and about ten near Schelleng's maximum (McIntyre, Schumacher &
//! Woodhouse 1981, "Aperiodicity in bowed-string motion"). Measured here, the body in air
//! as the plugin plays it, at the plugin's default force: from 3.6 cents flat (D#6 on the
//! outer string) to 2.5 cents sharp (F6 on the outer); on the body with the air as states
//! of its own (`erhu reduce --air-model states`) -6.2 to +1.8 (its fundamental alone gave
//! -8.9 at D#6). Asserted: within 8 cents either way, below the flattening at the maximum
//! force and far inside the 60 cents the ear may correct. The formula finger itself is off
//! the note by what the body and the stiffness do to the linear modes: up to 24.5 cents flat
//! at A#5 on the outer string (the mode its bow locks to, 919 Hz), where the body in air has
//! modes near 0.93 kHz that split the string's fundamental; bowed there, 24.2 cents flat
//! (on the states' body the bow locks to the other mode there, and the worst is 8.8 cents,
//! at D6).

mod common;

use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::instrument::Instrument;
use erhu::engine::performer::StringChoice;
use erhu::engine::performer::{Controls, Event, Performer};
use erhu::figures::measure::pitch;
use erhu::modal::asset::{Medium, ModalAsset, ValidAsset};
use erhu::model::StringId;

const FS: f64 = 48_000.0;
/// As the plugin steps its body.
const BODY_MAX_HZ: f64 = 10_000.0;

fn hz(key: u8) -> f64 {
    440.0 * ((key as f64 - 69.0) / 12.0).exp2()
}

/// The coupled model's string-dominated modes within 3% of each of `near_hz` with `string`
/// stopped at `length`: (Hz, share of the mode's modal mass in the string's y_S and z_S sine
/// modes).
fn linear_modes(
    asset: &ValidAsset,
    string: StringId,
    length: f64,
    near_hz: &[f64],
) -> Vec<Vec<(f64, [f64; 2])>> {
    let mut lengths = [asset.strings[0].length, asset.strings[1].length];
    lengths[string.index()] = length;
    let settings = CoupledSettings {
        bowed: string,
        bow_position: 0.1 * length,
        lengths,
        damping: erhu::modal::preset::DampingPreset::Default,
        sample_rate: FS,
        body_max_hz: BODY_MAX_HZ,
        medium: Medium::Air,
    };
    let model = Coupled::new(asset, &settings, Default::default()).expect("coupled model");
    common::string_modes_near(&model, string, near_hz)
        .into_iter()
        .map(|modes| {
            modes
                .into_iter()
                .filter(|(_, s)| s[0] + s[1] > 0.3)
                .collect()
        })
        .collect()
}

#[test]
fn the_bowed_pitch_is_the_coupled_strings_own() {
    let asset = ModalAsset::embedded();
    let mut worst = (0.0f64, StringId::Inner, 0u8);
    for (string, choice, keys) in [
        (StringId::Inner, StringChoice::Inner, 62u8..=81),
        (StringId::Outer, StringChoice::Outer, 69u8..=93),
    ] {
        let c = Controls {
            string: choice,
            ..Controls::default()
        };
        let mut inst = Instrument::new(&asset, FS, BODY_MAX_HZ, Medium::Air).unwrap();
        inst.set_ear(false);
        let mut perf = Performer::new(FS);
        for key in keys {
            perf.event(
                Event::NoteOn {
                    key,
                    hz: hz(key),
                    velocity: 0.8,
                },
                &c,
                &inst,
            );
            let n = (1.5 * FS) as usize;
            let (mut out, mut slips, mut was) = (Vec::with_capacity(n), 0, false);
            for i in 0..n {
                let g = perf.next(&c);
                out.push(inst.step(&g)[0]);
                let s = inst.slipping();
                if i >= n / 3 * 2 && s && !was {
                    slips += 1;
                }
                was = s;
            }
            let tail = &out[n / 3 * 2..];
            let (bowed, _) = pitch(tail, FS, hz(key));
            let length = inst.sounding_length(string);
            // Each of the first three partials' own modes, as the pitch each would give
            // (f / n), with their shares in y_S and z_S.
            let numbers = [1.0, 2.0, 3.0];
            let nears = numbers.map(|n| n * hz(key));
            let partials: Vec<Vec<(f64, [f64; 2])>> = linear_modes(&asset, string, length, &nears)
                .into_iter()
                .zip(numbers)
                .map(|(modes, n)| modes.into_iter().map(|(f, s)| (f / n, s)).collect())
                .collect();
            let per_period = slips as f64 / (0.5 * bowed);
            eprintln!(
                "{string:?} key {key}: bowed {bowed:.2} Hz, {per_period:.3} slips/period, length {length:.4}"
            );
            for (n, modes) in partials.iter().enumerate() {
                eprintln!(
                    "  partial {}: {:?}",
                    n + 1,
                    modes
                        .iter()
                        .map(|(f, s)| format!(
                            "{f:.2} ({:.2}/{:.2}, {:+.1} c)",
                            s[0],
                            s[1],
                            1200.0 * (bowed / f).log2()
                        ))
                        .collect::<Vec<_>>()
                );
            }
            // The partials' own pitches the bow along y_S can drive: those with a share there.
            let own = partials
                .iter()
                .flatten()
                .filter(|(_, share)| share[0] >= 0.2)
                .map(|(f, _)| *f)
                .min_by(|a, b| (bowed / a).ln().abs().total_cmp(&(bowed / b).ln().abs()))
                .unwrap_or_else(|| panic!("{string:?} key {key}: no string mode near the note"));
            let cents = 1200.0 * (bowed / own).log2();
            if cents.abs() > worst.0.abs() {
                worst = (cents, string, key);
            }
            assert!(
                cents.abs() < 8.0,
                "{string:?} key {key}: bowed {bowed:.2} Hz is {cents:+.1} cents from the nearest of its partials' own pitches, {own:.2} Hz"
            );
            perf.event(Event::NoteOff { key }, &c, &inst);
            for _ in 0..(0.1 * FS) as usize {
                let g = perf.next(&c);
                inst.step(&g);
            }
        }
        assert_eq!(inst.largest_correction_cents(), 0.0, "the ear is off");
    }
    eprintln!(
        "worst: {:+.2} cents ({:?} key {})",
        worst.0, worst.1, worst.2
    );
}
