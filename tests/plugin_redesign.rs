//! Re-designing while playing, through the CLAP ABI as a DAW drives it: the "Instrument"
//! controls changed mid-note start a reduction on the plugin's background thread while the
//! old instrument plays on; the new one is faded in without a click and is then the
//! instrument heard. (The bundle built with `assert_process_allocs` plays a hand-over in the
//! project's CLAP host, `scripts/test`: no allocation on the audio thread.)

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::figures::measure::{hann_power, pitch};
use erhu::plugin::redesign::HANDOVERS;
use host::{Instance, Note};
use std::sync::atomic::Ordering;
use std::time::Duration;

const FS: f64 = 48_000.0;
const BLOCK: usize = 256;
/// The hand-over's pre-roll and fade (0.25 + 0.1 s) and a margin.
const HANDOVER_SECONDS: f64 = 0.4;
/// The hand-over's fade, its weights linear in time.
const FADE_SECONDS: f64 = 0.1;
/// Seconds of sound played, each block followed by a sleep of its own length, before the
/// test gives up on a hand-over: a reduction on the coarse mesh takes some 18 s in release
/// here, and a test build on a busy machine several times that.
const PATIENCE_SECONDS: f64 = 900.0;
/// The gaohu: the family choice's third variant.
const GAOHU: f64 = 2.0;
const A4: u8 = 69;

fn instance() -> Instance {
    // SAFETY: the entry is a static of the linked plugin crate.
    unsafe { Instance::new(&erhu::plugin::clap_entry, c"erhu (linked)", FS, BLOCK) }
        .expect("the plugin activates")
}

/// Renders blocks into `out`, the first with `events`, until `samples` more are rendered.
fn render(inst: &mut Instance, out: &mut Vec<f32>, events: &[(u32, Note)], samples: usize) {
    let mut block = vec![0.0f32; BLOCK];
    let mut first = true;
    let end = out.len() + samples;
    while out.len() < end {
        inst.process(if first { events } else { &[] }, &mut block);
        first = false;
        out.extend_from_slice(&block);
    }
}

/// Renders blocks at most at real time (the thread reduces while the host plays) until a
/// hand-over begins after `since` of them; the sample it began at.
fn render_until_handover(inst: &mut Instance, out: &mut Vec<f32>, since: u64) -> usize {
    let blocks = (PATIENCE_SECONDS * FS) as usize / BLOCK;
    for _ in 0..blocks {
        if HANDOVERS.load(Ordering::Relaxed) != since {
            return out.len();
        }
        render(inst, out, &[], BLOCK);
        std::thread::sleep(Duration::from_secs_f64(BLOCK as f64 / FS));
    }
    panic!("no hand-over within {PATIENCE_SECONDS} s of sound");
}

fn seconds(t: f64) -> usize {
    (t * FS) as usize
}

fn largest_step(x: &[f32]) -> f32 {
    x.windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f32::max)
}

/// The levels (dB) of the first `n` harmonics of `f0` in `x`.
fn harmonic_levels(x: &[f32], f0: f64, n: usize) -> Vec<f64> {
    let x: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    let freqs: Vec<f64> = (1..=n).map(|k| k as f64 * f0).collect();
    hann_power(&x, FS, &freqs)
        .iter()
        .map(|p| 10.0 * p.max(1e-30).log10())
        .collect()
}

/// The root-mean-square difference of two level lists, each taken relative to its own
/// fundamental (the level control and the distance do not enter).
fn timbre_distance(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - a[0]) - (y - b[0]))
        .collect();
    (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt()
}

#[test]
fn a_family_change_mid_note_fades_in_the_new_instrument() {
    // Held A4 on the erhu (its open outer string), then the gaohu chosen.
    let mut inst = instance();
    let mut out = Vec::new();
    let on = (
        0,
        Note::On {
            key: A4,
            velocity: 0.8,
        },
    );
    render(&mut inst, &mut out, &[on], seconds(1.5));
    let change = out.len();
    let since = HANDOVERS.load(Ordering::Relaxed);
    let family = (
        0,
        Note::Param {
            id: "family",
            value: GAOHU,
        },
    );
    render(&mut inst, &mut out, &[family], BLOCK);
    let handover = render_until_handover(&mut inst, &mut out, since);
    render(&mut inst, &mut out, &[], seconds(HANDOVER_SECONDS + 1.5));

    // The old instrument plays on, unchanged, while the new one is reduced: sample for
    // sample what it plays when nothing changes.
    let fade_end = handover + seconds(HANDOVER_SECONDS);
    let mut plain = Vec::new();
    render(&mut instance(), &mut plain, &[on], fade_end);
    assert!(
        out[..handover] == plain[..handover],
        "the sound changed before the hand-over"
    );
    let old = &out[change - seconds(0.8)..change];
    let (old_hz, _) = pitch(&as_f64(old), FS, 440.0);
    // The change is heard only through the hand-over: none begins with the change's block.
    assert!(
        handover > change + BLOCK,
        "the hand-over began with the change, at sample {handover}"
    );
    // The new instrument is in force: its timbre is the gaohu's, as a gaohu rendered from
    // the start plays it, and far from the erhu's.
    let new = &out[fade_end + seconds(0.7)..fade_end + seconds(1.5)];
    let (new_hz, _) = pitch(&as_f64(new), FS, 440.0);
    for (what, hz) in [("before", old_hz), ("after", new_hz)] {
        let cents = 1200.0 * (hz / 440.0).log2();
        assert!(
            cents.abs() < 10.0,
            "A4 {what} the change is {cents:.1} cents off"
        );
    }

    let mut gaohu = instance();
    let mut fresh = Vec::new();
    let since = HANDOVERS.load(Ordering::Relaxed);
    render(&mut gaohu, &mut fresh, &[family], BLOCK);
    render_until_handover(&mut gaohu, &mut fresh, since);
    render(&mut gaohu, &mut fresh, &[], seconds(0.1));
    let start = fresh.len();
    render(&mut gaohu, &mut fresh, &[on], seconds(3.0));
    let reference = &fresh[start + seconds(2.2)..start + seconds(3.0)];

    let levels = |x: &[f32]| harmonic_levels(x, 440.0, 10);
    let (l_old, l_new, l_ref) = (levels(old), levels(new), levels(reference));
    let to_new = timbre_distance(&l_new, &l_ref);
    let to_old = timbre_distance(&l_old, &l_ref);
    eprintln!(
        "timbre distance to a gaohu played from the start: after the change {to_new:.2} dB, \
         before {to_old:.2} dB"
    );
    // One steady note on one instrument, begun differently (on the erhu, or afresh): the
    // bow's memory of its start is gone within a second, so 1 dB over ten harmonics is
    // ample. The erhu's open A and the gaohu's fingered one differ by far more.
    assert!(
        to_new < 1.0,
        "after the change: {to_new:.2} dB from the gaohu's"
    );
    assert!(
        to_old > 2.0 * to_new,
        "the erhu is only {to_old:.2} dB from the gaohu"
    );

    // No click: the hand-over's largest step is no larger than the larger of the two
    // instruments' own (the erhu's as it plays on through the same span unchanged, which
    // the pre-roll is, and the gaohu's steady note) and the ramp's: a linear fade over N
    // samples of two signals a and b steps at most max(|Δa|, |Δb|) + |b − a|/N.
    let fade = &out[handover..fade_end];
    let erhu_own = largest_step(&plain[change - seconds(0.8)..fade_end]);
    let peak = fade.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let ramp = 2.0 * peak / seconds(FADE_SECONDS) as f32;
    let own = erhu_own.max(largest_step(new));
    let worst = largest_step(fade);
    eprintln!("largest step: {worst:.6} in the hand-over, {own:.6} in the notes, ramp {ramp:.6}");
    assert!(
        worst <= own + ramp,
        "the hand-over steps {worst:.6} where the notes step at most {own:.6} (ramp {ramp:.6})"
    );
}

fn as_f64(x: &[f32]) -> Vec<f64> {
    x.iter().map(|&v| f64::from(v)).collect()
}
