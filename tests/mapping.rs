//! The controller mapping as a player meets it: every source drives every control through
//! its curve, a controller mapped to the bow's distance moves the bow-point notch of the
//! string's spectrum, the breath profile bows only while the player blows, MIDI's reset
//! returns the controllers to rest, a new mapping glides in, and the plugin keeps the
//! mapping in its state (a corrupt one kept, not lost) and plays it in a CLAP host.

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::engine::instrument::Instrument;
use erhu::engine::mapping::{Curve, Mapping, Profile, Route, Source, Target};
use erhu::engine::output::Output;
use erhu::engine::performer::{
    Controls, Event, PLAYED_BODY_MAX_HZ, Performer, Player, equal_tempered_hz,
};
use erhu::engine::regime::Regime;
use erhu::engine::technique::VibratoKind;
use erhu::figures::measure::{hann_power, pitch, rms};
use erhu::modal::asset::{Medium, ModalAsset};
use erhu::model::StringId;
use erhu::plugin::mapping::MappingStore;
use nice_plug::params::persist::PersistentField;

const FS: f64 = 48_000.0;

fn instrument() -> Instrument {
    Instrument::new(&ModalAsset::embedded(), FS, PLAYED_BODY_MAX_HZ, Medium::Air).unwrap()
}

fn on(key: u8, velocity: f64) -> Event {
    Event::NoteOn {
        key,
        hz: equal_tempered_hz(key),
        velocity,
    }
}

fn cc(number: u8, value: f64) -> Event {
    Event::Controller { number, value }
}

/// A mapping with one route on `target`: `source` linearly from `lo` to `hi`, resting at 0.
fn one_route(target: Target, source: Source, lo: f64, hi: f64) -> Mapping {
    let mut m = Mapping {
        name: Profile::Custom,
        ..Mapping::keyboard()
    };
    let route = Route {
        source,
        curve: Curve::linear(lo, hi),
        rest: 0.0,
    };
    m.set(target, [Some(route), None, None]);
    m
}

/// The event sending `source` at `x`.
fn send(source: Source, x: f64) -> Option<Event> {
    Some(match source {
        Source::Cc(n) => cc(n, x),
        Source::Pressure => Event::Pressure(x),
        Source::Timbre => Event::Timbre(x),
        Source::Bend => Event::PitchBend(-x),
        // The velocity is the note's.
        Source::Velocity => return None,
    })
}

/// Each source routed alone to each control sets it by its curve: after 1.2 s (the
/// controls' 5 ms smoothing long settled, the velocity's accent decayed to 1e-7 of itself),
/// the gesture's force, speed and distance are the set ones times the curve's value, its
/// angle the set one plus it, the rolling vibrato's swing and the pressing vibrato's
/// deepest press the set depth times it. Within 1e-4 relative (the accent's remnant, and
/// the swing's peak between samples: 1.3e-7 at 5.5 Hz).
#[test]
fn every_source_drives_every_control_by_its_curve() {
    let inst = instrument();
    let c = Controls::default();
    let x = 0.3;
    let (lo, hi) = (0.5, 2.5);
    let sources = [
        Source::Cc(21),
        Source::Pressure,
        Source::Velocity,
        Source::Timbre,
        Source::Bend,
    ];
    for target in Target::ALL {
        for source in sources {
            let (lo, hi) = if target == Target::BowAngle {
                (-10.0, 30.0)
            } else {
                (lo, hi)
            };
            let want = lo + (hi - lo) * x;
            let mut p = Performer::new(FS);
            p.set_mapping(one_route(target, source, lo, hi));
            if let Some(e) = send(source, x) {
                p.event(e, &c, &inst);
            }
            let vibrato = match target {
                Target::PressingDepth => VibratoKind::Pressing,
                _ => VibratoKind::Rolling,
            };
            let c = Controls {
                vibrato_kind: vibrato,
                bend_range: 0.0,
                ..c
            };
            p.event(on(69, x), &c, &inst);
            let mut g = p.next(&c);
            for _ in 0..(1.2 * FS) as usize {
                g = p.next(&c);
            }
            let got = match target {
                Target::BowForce => g.bow.force / c.bow_force,
                Target::BowSpeed => g.bow.speed.abs() / c.bow_speed,
                Target::BowPosition => g.bow_position / c.bow_position,
                Target::BowAngle => g.bow.angle.to_degrees() - c.bow_angle,
                Target::VibratoDepth | Target::PressingDepth => {
                    // Over one vibrato period: the rolling swing in cents, or the press.
                    let period = (FS / c.vibrato_rate) as usize + 1;
                    let mut deepest: f64 = 0.0;
                    for _ in 0..period {
                        let g = p.next(&c);
                        let swing = 1200.0 * (g.pitch_hz / 440.0).log2();
                        deepest = deepest.max(swing.abs()).max(g.press_cents);
                    }
                    // Both swing, or press at most, by the set depth.
                    deepest / c.vibrato_depth
                }
            };
            assert!(
                (got - want).abs() <= 1e-4 * want.abs().max(1.0),
                "{target:?} from {source:?}: {got} (want {want})"
            );
        }
    }
}

/// Raman's law of Helmholtz motion: the string's velocity amplitude, so its force on the
/// bridge, is the bow speed over beta, the bow's relative distance from the bridge. A
/// controller (CC21) mapped to the distance by equal ratios (half to twice the set one)
/// moves the bow on the open A string from a twelfth to a sixth of it: the fundamental
/// of the bridge force halves, within 10% (the law is the ideal string's; the model's
/// corners are rounded by the friction and its losses). Measured: see the message. The tone
/// stays in Helmholtz motion at both.
#[test]
fn a_controller_mapped_to_the_bow_distance_moves_the_bow_by_ramans_law() {
    let probe = instrument();
    let open = probe.sounding_length(StringId::Outer);
    let mut m = Mapping {
        name: Profile::Custom,
        ..Mapping::keyboard()
    };
    let route = Route {
        source: Source::Cc(21),
        curve: Curve {
            lo: 0.5,
            hi: 2.0,
            shape: 1.0,
            geometric: true,
        },
        rest: 0.5,
    };
    m.set(Target::BowPosition, [Some(route), None, None]);
    // CC21 at 0.25 is sqrt(1/2) of the set distance, at 0.75 sqrt(2).
    let set = open / 12.0 / 0.5f64.sqrt();
    let c = Controls {
        output: Output::BridgeForce,
        bow_position: set,
        ..Controls::default()
    };
    let fundamental = |cc21: f64| {
        let mut player = Player::new(instrument(), FS);
        player.set_mapping(m);
        player.event(cc(21, cc21), &c);
        player.event(on(69, 0.6), &c);
        let x: Vec<f64> = (0..(1.5 * FS) as usize)
            .map(|_| f64::from(player.sample(&c, 1.0)[0]))
            .collect();
        let view = player.view();
        let tail = &x[(0.7 * FS) as usize..];
        let (f0, _) = pitch(tail, FS, 440.0);
        let p = hann_power(tail, FS, &[f0]);
        (p[0].sqrt(), view.beta(), view.regime)
    };
    let (near, beta_near, r_near) = fundamental(0.25);
    let (far, beta_far, r_far) = fundamental(0.75);
    let ratio = far / near;
    eprintln!(
        "beta {beta_near:.4} -> {beta_far:.4}: the bridge force's fundamental x{ratio:.3} \
         (Raman: x{:.3})",
        beta_near / beta_far
    );
    assert!((beta_near * 12.0 - 1.0).abs() < 0.02 && (beta_far * 6.0 - 1.0).abs() < 0.02);
    assert_eq!((r_near, r_far), (Regime::Helmholtz, Regime::Helmholtz));
    assert!((ratio / 0.5 - 1.0).abs() < 0.1, "x{ratio:.3}");
}

/// The breath profile bows with the breath alone: a note held without breath is silent,
/// the breath brings the tone in (Helmholtz motion at half breath and at 0.9), and more
/// breath bows faster by the profile's law (speed as the breath to the 1.5) and plays
/// louder. Raman: in Helmholtz motion the string sticks to the bow for (1 - β) of each
/// period, so the bow point's swing is `v_b (1 - β) / f0` and grows by the speed's ratio
/// at the same note and bow place; bound 5%, the ripple a sticking string carries
/// (measured 1.2%). The output's level is not bounded to that ratio: the upper partials,
/// which the skin's resonances weigh, follow the corner's rounding, and the fundamental
/// sits between the string's two planes' modes (measured: the skin velocity x2.31 for a
/// swing x2.44; with a body whose air resonance is stronger, x2.10 for x2.43, its
/// partials from x1.7 to x6.6).
#[test]
fn the_breath_profile_bows_only_while_the_player_blows() {
    let c = Controls {
        output: Output::SkinVelocity,
        ..Controls::default()
    };
    let mut player = Player::new(instrument(), FS);
    player.set_mapping(Mapping::breath());
    player.event(on(69, 0.6), &c);
    // The output, and the bow point's displacement along the bow (the bow acts along y).
    let run_both = |player: &mut Player, seconds: f64| -> (Vec<f64>, Vec<f64>) {
        (0..(seconds * FS) as usize)
            .map(|_| {
                let out = f64::from(player.sample(&c, 1.0)[0]);
                (
                    out,
                    player.instrument().last_sample().strings.displacement[0],
                )
            })
            .unzip()
    };
    let run = |player: &mut Player, seconds: f64| run_both(player, seconds).0;
    let held = run(&mut player, 0.5);
    // The player breathes in over 0.1 s, as a wind player attacks, a controller step each
    // 5 ms.
    let breathe = |player: &mut Player, from: f64, to: f64| {
        let mut x = Vec::new();
        for k in 1..=20 {
            player.event(cc(2, from + (to - from) * f64::from(k) / 20.0), &c);
            x.extend(run(player, 0.005));
        }
        x
    };
    breathe(&mut player, 0.0, 0.5);
    let (soft, soft_at_bow) = run_both(&mut player, 1.0);
    let soft_regime = player.view().regime;
    breathe(&mut player, 0.5, 0.9);
    let (loud, loud_at_bow) = run_both(&mut player, 1.0);
    let swing = |x: &[f64]| {
        let x = &x[24_000..];
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - x.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let loud_regime = player.view().regime;
    let (held, soft, loud) = (rms(&held), rms(&soft[24_000..]), rms(&loud[24_000..]));
    eprintln!("rms without breath {held:.3e}, at 0.5 {soft:.3e}, at 0.9 {loud:.3e}");
    assert_eq!(held, 0.0, "no breath, no bow");
    assert_eq!(
        (soft_regime, loud_regime),
        (Regime::Helmholtz, Regime::Helmholtz)
    );
    let speeds = (0.9f64 / 0.5).powf(1.5);
    let swings = swing(&loud_at_bow) / swing(&soft_at_bow);
    eprintln!(
        "the swing at the bow x{swings:.3}, the output x{:.3}",
        loud / soft
    );
    assert!(
        (swings / speeds - 1.0).abs() < 0.05,
        "the swing at the bow x{swings:.3}, the bow x{speeds:.3} faster"
    );
    assert!(loud > soft, "more breath, not louder: x{:.3}", loud / soft);
}

/// MIDI's "reset all controllers" (CC121) returns every source to its resting value, so
/// each control to what its routes give at rest; a mapping changed while a note sounds
/// reaches its new value by the controls' smoothing, never in a step, and a force gliding
/// to zero reaches it.
#[test]
fn reset_returns_the_controllers_to_rest_and_a_new_mapping_glides_in() {
    let inst = instrument();
    let c = Controls::default();
    let mut p = Performer::new(FS);
    p.set_mapping(one_route(Target::BowForce, Source::Cc(21), 0.2, 1.0));
    p.event(on(69, 0.0), &c, &inst);
    p.event(cc(21, 1.0), &c, &inst);
    let settle = |p: &mut Performer| {
        let mut g = p.next(&c);
        for _ in 0..(0.3 * FS) as usize {
            g = p.next(&c);
        }
        g.bow.force / c.bow_force
    };
    assert!((settle(&mut p) - 1.0).abs() < 1e-9);
    p.event(erhu::engine::performer::Event::ResetControllers, &c, &inst);
    assert!((settle(&mut p) - 0.2).abs() < 1e-9, "CC21 at rest (0)");
    p.event(cc(21, 1.0), &c, &inst);
    settle(&mut p);
    // A new mapping halves the force: the first sample moves 1/240 of the way (5 ms at
    // 48 kHz), not the whole.
    let before = p.next(&c).bow.force;
    p.set_mapping(one_route(Target::BowForce, Source::Cc(21), 0.1, 0.5));
    let first = p.next(&c).bow.force;
    let step = (before - first) / (before - 0.5 * c.bow_force);
    assert!(
        step > 0.0 && step < 0.01,
        "moved {step:.4} of the way at once"
    );
    assert!((settle(&mut p) - 0.5).abs() < 1e-9);
    // A force gliding to nothing arrives there: the bow lifts.
    p.set_mapping(one_route(Target::BowForce, Source::Cc(21), 0.0, 1.0));
    p.event(cc(21, 0.0), &c, &inst);
    assert_eq!(settle(&mut p), 0.0);
}

/// The store a plugin keeps: a mapping it loads reaches the audio thread and the state; a
/// state's mapping is restored; an out-of-range one is refused with the reason and the
/// mapping left as it was; a corrupt saved one is kept as it was (saving again loses
/// nothing) while the keyboard profile plays and the editor is told why.
#[test]
fn the_store_keeps_the_mapping_and_never_loses_a_saved_one() {
    let store = MappingStore::default();
    let breath = Mapping::breath();
    store.load(breath).unwrap();
    assert_eq!(store.take_latest(), Some(breath));
    assert!(store.take_latest().is_none(), "taken once");
    let saved = store.map(serde_json::to_string).unwrap();
    let restored = MappingStore::default();
    restored.set(serde_json::from_str(&saved).unwrap());
    assert_eq!(restored.mapping(), breath);
    assert_eq!(restored.take_latest(), Some(breath));

    let mut wild = breath;
    wild.set(
        Target::BowAngle,
        [
            Some(Route {
                source: Source::Bend,
                curve: Curve::linear(0.0, 75.0),
                rest: 0.0,
            }),
            None,
            None,
        ],
    );
    let refused = store.load(wild).unwrap_err();
    assert!(
        refused.contains("Bow angle") && refused.contains("75"),
        "{refused}"
    );
    assert_eq!(store.mapping(), breath);
    assert!(store.take_latest().is_none());

    let corrupt: serde_json::Value =
        serde_json::json!({"name": "custom", "bow_force": [{"source": {"cc": 200}}]});
    let store = MappingStore::default();
    store.set(corrupt.clone());
    assert_eq!(store.mapping(), Mapping::keyboard(), "the keyboard plays");
    assert_eq!(store.take_latest(), Some(Mapping::keyboard()));
    assert!(store.problem().is_some());
    let again: serde_json::Value = store.map(|v| v.clone());
    assert_eq!(again, corrupt, "kept as the user had it");
}

/// Through the CLAP ABI, as a project reopens: a state whose mapping routes CC21 to the
/// bow force, resting at nothing, plays no sound for a note alone, and the note sounds once
/// the host sends CC21; the state saved again holds the same mapping.
#[test]
fn a_mapping_in_the_plugin_state_plays_in_a_clap_host() {
    let json =
        |framed: &[u8]| -> serde_json::Value { serde_json::from_slice(&framed[8..]).unwrap() };
    let frame = |v: &serde_json::Value| {
        let body = serde_json::to_vec(v).unwrap();
        let mut b = (body.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(&body);
        b
    };
    let mapping = one_route(Target::BowForce, Source::Cc(21), 0.0, 1.0);
    let mut inst = unsafe { host::Instance::new(&erhu::plugin::clap_entry, c"erhu", FS, 512) }
        .expect("the plugin activates");
    let mut state = json(&inst.save_state().unwrap());
    state["fields"]["mapping"] = serde_json::to_string(&mapping).unwrap().into();
    assert!(inst.load_state(&frame(&state)));
    let again = json(&inst.save_state().unwrap());
    let restored: Mapping =
        serde_json::from_str(again["fields"]["mapping"].as_str().unwrap()).unwrap();
    assert_eq!(restored, mapping);
    let note = host::Note::On {
        key: 69,
        velocity: 0.7,
    };
    let second = (FS as usize, host::Note::Midi([0xB0, 21, 127]));
    let x = inst.render(&[(0, note), second], 2 * FS as usize, 512);
    let left = |t0: f64, t1: f64| -> Vec<f64> {
        x[(t0 * FS) as usize..(t1 * FS) as usize]
            .iter()
            .map(|&v| f64::from(v))
            .collect()
    };
    let (silent, sounding) = (rms(&left(0.2, 1.0)), rms(&left(1.5, 2.0)));
    eprintln!("rms before CC21 {silent:.3e}, after {sounding:.3e}");
    assert_eq!(silent, 0.0, "no force before the controller");
    assert!(sounding > 1e-3, "{sounding}");
}
