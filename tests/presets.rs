//! The factory presets: every file of `assets/presets/` is built in and names only
//! parameters in range; loaded into the plugin through its CLAP state, a preset sets its
//! whole patch and keeps the tuning; and they sound as they say: the bow near the bridge
//! is brighter than far from it, and each plays A4 in Helmholtz motion at its pitch.

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::engine::instrument::Instrument;
use erhu::engine::output::Output;
use erhu::engine::performer::{Controls, Event, PLAYED_BODY_MAX_HZ, Player};
use erhu::engine::regime::Regime;
use erhu::figures::measure::pitch;
use erhu::modal::asset::{Medium, ModalAsset};
use erhu::plugin::presets::{FACTORY, FactoryPreset, PRESET_FIELD};
use nice_plug::plugin::{ParamValue, PluginState};

const FS: f64 = 48_000.0;

#[test]
fn every_preset_file_is_built_in_and_valid() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/presets");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut built: Vec<String> = FACTORY.iter().map(|p| p.id.to_owned()).collect();
    built.sort();
    assert_eq!(files, built, "the files and the built-in presets");
    for preset in FACTORY {
        preset
            .settings()
            .unwrap_or_else(|e| panic!("{}: {e}", preset.id));
        let info = preset.info();
        assert!(
            !info.name.is_empty() && info.description.len() > 20,
            "{}: a name and a description",
            preset.id
        );
    }
}

/// Through the CLAP state, as the editor loads one (a state with the preset's patch): the
/// preset's own values land, every other parameter goes to its default, the tuning field
/// and the A4 reference stay, and the state names the preset.
#[test]
fn a_preset_loads_its_whole_patch_and_keeps_the_tuning() {
    let inst = unsafe { host::Instance::new(&erhu::plugin::clap_entry, c"erhu (linked)", FS, 512) }
        .unwrap();
    let framed = |state: &PluginState| {
        let body = serde_json::to_vec(state).unwrap();
        let mut b = (body.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(&body);
        b
    };
    let read = |bytes: Vec<u8>| -> PluginState { serde_json::from_slice(&bytes[8..]).unwrap() };
    let mut state = read(inst.save_state().unwrap());
    // The player's own: a tuning and a reference, and a parameter the preset does not name.
    let tuning = r#"{"scale":{"name":"5.scl","text":"five\n5\n240.0\n480.0\n720.0\n960.0\n2/1\n"},"keymap":null}"#;
    state.fields.insert("tuning".into(), tuning.into());
    state.params.insert("a4".into(), ParamValue::F32(432.0));
    state.params.insert("mu_s".into(), ParamValue::F32(1.1));
    assert!(inst.load_state(&framed(&state)));
    let bright = FactoryPreset::find("bright-near").unwrap();
    let mut with = read(inst.save_state().unwrap());
    bright.apply_to(&mut with).unwrap();
    assert!(inst.load_state(&framed(&with)));
    let after = read(inst.save_state().unwrap());
    let f32_of = |s: &PluginState, id: &str| match s.params.get(id) {
        Some(ParamValue::F32(v)) => *v,
        other => panic!("{id}: {other:?}"),
    };
    assert_eq!(f32_of(&after, "bow_pos"), 0.025);
    assert_eq!(f32_of(&after, "bow_force"), 1.4);
    assert_eq!(
        f32_of(&after, "mu_s"),
        0.8,
        "an unnamed parameter at its default"
    );
    assert_eq!(f32_of(&after, "a4"), 432.0, "the reference stays");
    assert_eq!(after.fields["tuning"], tuning, "the tuning stays");
    assert_eq!(after.fields[PRESET_FIELD], "\"bright-near\"");
}

/// A4 (open outer string) bowed with a preset's patch for 1.5 s: its regime over the last
/// window and the bridge force (the string's motion), or the output the preset listens to.
fn bow_a4(preset: &str) -> (Regime, Vec<f64>, Controls) {
    let mut c = FactoryPreset::find(preset)
        .unwrap()
        .settings()
        .unwrap()
        .controls();
    let asset = ModalAsset::embedded();
    let inst = Instrument::new(&asset, FS, PLAYED_BODY_MAX_HZ, Medium::Air).unwrap();
    let mut player = Player::new(inst, FS);
    c.output = Output::BridgeForce;
    player.event(
        Event::NoteOn {
            key: 69,
            hz: 440.0,
            velocity: 0.8,
        },
        &c,
    );
    let x: Vec<f64> = (0..(1.5 * FS) as usize)
        .map(|_| f64::from(player.sample(&c, 1.0)[0]))
        .collect();
    (player.view().regime, x, c)
}

/// Amplitude of harmonic `h` of 440 Hz in `x`.
fn harmonic(x: &[f64], h: u32) -> f64 {
    let w = std::f64::consts::TAU * 440.0 * f64::from(h) / FS;
    let (re, im) = x.iter().enumerate().fold((0.0, 0.0), |(re, im), (n, v)| {
        (re + v * (w * n as f64).cos(), im - v * (w * n as f64).sin())
    });
    (re * re + im * im).sqrt()
}

/// The energy of harmonics 6-20 over that of harmonics 1-5 (dB): the upper partials
/// against the body of the tone.
fn brightness(x: &[f64]) -> f64 {
    let energy =
        |hs: std::ops::RangeInclusive<u32>| hs.map(|h| harmonic(x, h).powi(2)).sum::<f64>();
    10.0 * (energy(6..=20) / energy(1..=5)).log10()
}

/// Every playing preset bows A4 in Helmholtz motion at its pitch (within 5 cents: the ear
/// settles within 0.5 s; vibrato comes from the mod wheel, at rest here). The bright one
/// (1.4 N, slowly, 2.5 cm from the bridge: below Schelleng's maximum force, sharp corners)
/// has its upper partials (6-20) at least 6 dB stronger against the lower ones (1-5) than
/// the sweet one (0.22 N, fast, 9 cm: above the minimum force, rounded corners, and the
/// first notch of the bow point at the 5th harmonic). Measured: 10.3 dB (8.6 on the body
/// with the air as states). Each sits inside a steady band of Helmholtz motion, not on its
/// edge: bowed as here, with either model of the air, in steps of 0.1 N the bright patch is
/// Helmholtz from 0.8 to 1.6 N and flickers between Helmholtz and raucous from 1.7 N up
/// (the maximum force's ragged edge: 2.0 N, where it sat before, is raucous on the states'
/// body); in steps of 0.02 N the sweet one is Helmholtz from 0.18 N up and flickers with
/// multiple slips below (0.12 N, where it sat, is an island). The study preset's
/// damping (the paper's, Q 3.6 at 440 Hz) is far above a real string's: it sounds, but not
/// in Helmholtz motion, even at the paper's own bowing.
#[test]
fn the_presets_sound_as_they_say() {
    let mut brightnesses = Vec::new();
    for preset in FACTORY {
        let (regime, x, c) = bow_a4(preset.id);
        let tail = &x[(1.0 * FS) as usize..];
        let (f, _) = pitch(tail, FS, 440.0);
        let cents = 1200.0 * (f / 440.0).log2();
        eprintln!(
            "{}: {regime:?}, {f:.2} Hz ({cents:+.2} cents), vibrato {} cents",
            preset.id, c.vibrato_depth
        );
        if preset.id == "paper-damping" {
            let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt();
            assert!(
                regime != Regime::Silent && rms > 1e-3,
                "{regime:?}, rms {rms}"
            );
            continue;
        }
        assert_eq!(regime, Regime::Helmholtz, "{}", preset.id);
        // Vibrato (from the mod wheel, at rest here) does not move a held note.
        assert!(cents.abs() < 5.0, "{}: {f:.2} Hz", preset.id);
        brightnesses.push((preset.id, brightness(tail)));
    }
    let of = |id| brightnesses.iter().find(|(p, _)| *p == id).unwrap().1;
    eprintln!("upper partials against the lower (dB): {brightnesses:?}");
    assert!(
        of("bright-near") - of("sweet-far") >= 6.0,
        "bright {:.1} dB, sweet {:.1} dB",
        of("bright-near"),
        of("sweet-far")
    );
}

/// CLAP's preset discovery, as a host's preset browser indexes the plugin: one provider
/// declares one location inside the plugin and lists every factory preset by name, with
/// its id as the load key, for this plugin, flagged factory content; the `preset-load`
/// extension loads each by its key (the state then names it and holds its patch), and
/// refuses a key it does not know.
#[test]
fn hosts_find_and_load_the_factory_presets_through_clap() {
    let entry = &erhu::plugin::clap_entry;
    let inst = unsafe { host::Instance::new(entry, c"erhu (linked)", FS, 512) }.unwrap();
    let host::Crawl {
        locations,
        presets: listed,
    } = unsafe { host::crawl_presets(entry) }.unwrap();
    assert_eq!(locations, vec![(1, true)], "one location inside the plugin");
    assert_eq!(listed.len(), FACTORY.len());
    for (l, f) in listed.iter().zip(FACTORY) {
        assert_eq!(l.name, f.info().name);
        assert_eq!(l.load_key, f.id);
        assert_eq!(l.plugin_ids, vec!["clap:org.erhu-project.erhu".to_string()]);
        assert_eq!(l.flags, 1, "factory content");
    }
    let read = |bytes: Vec<u8>| -> PluginState { serde_json::from_slice(&bytes[8..]).unwrap() };
    for f in FACTORY {
        assert!(inst.load_preset(f.id), "{} loads", f.id);
        let state = read(inst.save_state().unwrap());
        assert_eq!(state.fields[PRESET_FIELD], format!("\"{}\"", f.id));
        for (id, value) in f.settings().unwrap().state_values() {
            // ParamValue has no PartialEq: compare as the state writes them.
            let got = serde_json::to_value(state.params.get(id)).unwrap();
            let want = serde_json::to_value(Some(&value)).unwrap();
            assert_eq!(got, want, "{}: {id}", f.id);
        }
    }
    assert!(!inst.load_preset("no-such-preset"));
}
