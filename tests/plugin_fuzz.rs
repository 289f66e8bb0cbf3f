//! The plugin fuzzed through the CLAP ABI, as clap-validator's fuzzer plays it (its ten
//! minutes are run outside CI; this holds the same checks in it): random notes (any key,
//! any velocity), parameter values anywhere in their ranges, MIDI controllers and tuning
//! expressions, at host sample rates from 1 kHz to 192 kHz and any block size. The output
//! stays finite, within the output limit, and free of subnormals.

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::engine::performer::OUTPUT_LIMIT;
use erhu::plugin::params::ErhuParams;
use erhu::plugin::settings::Settings;
use host::{Instance, Note};
use nice_plug::prelude::Params;
use proptest::prelude::*;

/// Plain value of parameter `id` at normalized `n`.
fn plain(id: &str, n: f32) -> f64 {
    let params = ErhuParams::default();
    let map = params.param_map();
    let (_, ptr, _) = map.iter().find(|(pid, ..)| pid == id).expect("a parameter");
    // SAFETY: `ptr` points into `params`, alive for the call.
    f64::from(unsafe { ptr.preview_plain(n) })
}

/// One random event: a note on or off, a parameter, a MIDI controller or pitch bend, or a
/// tuning expression.
fn event() -> impl Strategy<Value = Note> {
    let ids = Settings::ids();
    prop_oneof![
        (0u8..128, 0.0f64..=1.0).prop_map(|(key, velocity)| Note::On { key, velocity }),
        (0u8..128).prop_map(|key| Note::Off { key }),
        (0..ids.len(), 0.0f32..=1.0).prop_map(move |(i, n)| Note::Param {
            id: ids[i],
            value: plain(ids[i], n),
        }),
        (0u8..128, 0u8..128).prop_map(|(cc, v)| Note::Midi([0xB0, cc, v])),
        (0u8..128, 0u8..128).prop_map(|(lo, hi)| Note::Midi([0xE0, lo, hi])),
        (0u8..128, -120.0f64..120.0).prop_map(|(key, semitones)| Note::Tuning { key, semitones }),
    ]
}

proptest! {
    // A fixed seed: CI runs the same cases every time; change it to explore new ones.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0xc1a9_f022),
        ..ProptestConfig::default()
    })]

    #[test]
    fn the_plugin_survives_random_playing(
        fs in prop::sample::select(vec![1_000.0, 8_000.0, 22_050.0, 44_100.0, 48_000.0, 88_200.5, 192_000.0]),
        block in 1usize..2048,
        events in prop::collection::vec((0.0f64..0.4, event()), 1..40),
    ) {
        let n = (0.5 * fs) as usize;
        let mut timeline: Vec<(usize, Note)> =
            events.into_iter().map(|(t, e)| ((t * fs) as usize, e)).collect();
        timeline.sort_by_key(|&(t, _)| t);
        // SAFETY: the entry is a static of the linked plugin crate.
        let mut inst = unsafe { Instance::new(&erhu::plugin::clap_entry, c"erhu (linked)", fs, block) }
            .expect("the plugin activates");
        let x = inst.render(&timeline, n, block);
        for (i, v) in x.iter().enumerate() {
            prop_assert!(v.is_finite(), "sample {i} is {v} at {fs} Hz");
            prop_assert!(v.abs() <= OUTPUT_LIMIT, "sample {i} is {v} at {fs} Hz");
            prop_assert!(!v.is_subnormal(), "sample {i} is subnormal ({v:e}) at {fs} Hz");
        }
    }
}
