//! The erhu's range as the plugin plays it: the performer at the
//! plugin's default controls bows a note on every semitone from D4 (open inner) to A6 on
//! the string it picks, and a legato glide from D4 to D5 slides without a click.

use erhu::engine::instrument::Instrument;
use erhu::engine::performer::{Controls, Event, Performer};
use erhu::figures::measure::pitch;
use erhu::modal::asset::{Medium, ModalAsset};

const FS: f64 = 48_000.0;

/// The plugin's default patch.
fn controls() -> Controls {
    Controls::default()
}

fn hz(key: u8) -> f64 {
    440.0 * ((key as f64 - 69.0) / 12.0).exp2()
}

fn note_on(key: u8) -> Event {
    Event::NoteOn {
        key,
        hz: hz(key),
        velocity: 0.8,
    }
}

/// Renders `seconds` of the performer's gestures; also returns the slip onsets' sample
/// indices.
fn render(
    perf: &mut Performer,
    inst: &mut Instrument,
    c: &Controls,
    seconds: f64,
) -> (Vec<f64>, Vec<usize>) {
    let n = (seconds * FS) as usize;
    let (mut out, mut onsets, mut was) = (Vec::with_capacity(n), Vec::new(), false);
    for i in 0..n {
        let g = perf.next(c);
        out.push(inst.step(&g)[0]);
        let s = inst.slipping();
        if s && !was {
            onsets.push(i);
        }
        was = s;
    }
    (out, onsets)
}

/// Every semitone from D4 to A6, one stroke each (3 s, then 0.1 s of ring), one after
/// another on one instrument as a player would: over each note's last 0.5 s the pitch is
/// within 3 cents of equal temperament and the string slips once per period (Helmholtz
/// motion), and the ear's largest correction is what the physics explains. The bow lightens
/// with the stopped length (at the open string's force C#6 to D6 are 15-18 cents flat), and
/// the finger brings a ringing open string's far end to rest (else every note after an open
/// one grows raucous). A stroke that lands on the last note still ringing may begin in
/// double slip on the inner string's E4 to G#4, where the default force is twice the least
/// of the open string's band (0.5 N against 0.25 N; the outer's is 0.10 N): Helmholtz motion
/// is the steady state, reached within 2.0 s at the latest over rings of 0.1-0.5 s with
/// either model of the air, so the strokes are long enough to be heard past it. (In strokes
/// of 1.5 s F#4 double-slipped to the end after a 0.3 s ring, and on the body with the air
/// as states E4 after a 0.1 s ring: which note a ring throws off is chance.)
#[test]
fn every_semitone_from_d4_to_a6_is_in_tune() {
    let c = controls();
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
    let mut perf = Performer::new(FS);
    let tail = (0.5 * FS) as usize;
    let mut bad = Vec::new();
    let mut settled = 0.0f64;
    for key in 62u8..=93 {
        let want = hz(key);
        perf.event(note_on(key), &c, &inst);
        let (out, onsets) = render(&mut perf, &mut inst, &c, 3.0);
        let n = out.len();
        let (f, _) = pitch(&out[n - tail..], FS, want);
        let cents = 1200.0 * (f / want).log2();
        let slips = onsets.iter().filter(|&&i| i >= n - tail).count() as f64;
        let per_period = slips / (0.5 * want);
        let string = perf.next(&c).string;
        // Where the ear's hand settled for this note: the peg on an open string, else the
        // finger (placed with the peg's wave speed, so the peg's own correction cancels).
        let corrected = if (want / inst.open_hz(string) - 1.0).abs() < 1e-3 {
            inst.peg_cents(string)
        } else {
            inst.correction_cents(string, want)
        };
        eprintln!(
            "key {key} {string:?}: {cents:+.2} cents, {per_period:.3} slips per period, the ear at {corrected:+.2} cents"
        );
        if !(cents.abs() < 3.0 && (per_period - 1.0).abs() < 0.03) {
            bad.push((key, cents, per_period));
        }
        settled = settled.max(corrected.abs());
        perf.event(Event::NoteOff { key }, &c, &inst);
        render(&mut perf, &mut inst, &c, 0.1);
    }
    assert!(bad.is_empty(), "out of tune or not Helmholtz: {bad:?}");
    // What the ear corrects is bounded by the physics, not only by its own 60-cent limit.
    // Where each note settled, the ear's correction is the bowed pitch's distance from the
    // note with the ear off: the formula finger's linear mode off the note (up to 24.5 cents
    // with the body in air, at A#5 on the outer string, tests/intonation.rs) plus the bowed
    // pitch off its partials' own (within 8 cents, asserted there). Measured 12.0 cents, at
    // D6 (13.9 on the body with the air as states).
    eprintln!("largest settled correction: {settled:.2} cents");
    assert!(
        settled < 24.5 + 8.0,
        "the ear settled {settled:.1} cents from the formula finger"
    );
    // On the way it may follow a stroke's double-slipping start, whose pitch is not
    // Helmholtz motion's (18.8 cents: the peg in the first D4's attack; on the states' body
    // the finger in E4's): held to the same bound, the most the physics asks of it
    // anywhere; the clamp at 60 cents is for a misheard note.
    let largest = inst.largest_correction_cents();
    eprintln!("largest correction the ear applied: {largest:+.2} cents");
    assert!(
        largest.abs() < 24.5 + 8.0,
        "the ear corrected the finger by {largest:+.1} cents"
    );
}

/// Largest sample-to-sample step of `x`.
fn max_step(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max)
}

/// A legato glide from the open D4 to D5 on the inner string (the portamento, 0.12 s) is
/// continuous: the finger moves at the instrument's control updates (every
/// `CONTROL_INTERVAL` samples, the bow force following the length), and no jump between
/// samples on an update (into the update's sample or the one after) exceeds the largest
/// between updates, as in tests/coupled.rs's slide. (The sliding string's own slips are
/// sharper than a steady note's, about 1.8 times D4's, between updates as much as at them.)
/// The glide lands on D5 within 3 cents in Helmholtz motion.
#[test]
fn a_glide_from_d4_to_d5_is_continuous() {
    use erhu::engine::instrument::CONTROL_INTERVAL;
    let c = controls();
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, FS, 10_000.0, Medium::Air).unwrap();
    let mut perf = Performer::new(FS);
    perf.event(note_on(62), &c, &inst);
    // A whole number of control intervals, so the updates fall on `after`'s multiples.
    let (before, _) = render(&mut perf, &mut inst, &c, 1.0);
    assert_eq!(before.len() % CONTROL_INTERVAL, 0);
    perf.event(note_on(74), &c, &inst);
    let (after, onsets) = render(&mut perf, &mut inst, &c, 1.5);
    assert_eq!(perf.next(&c).string, erhu::model::StringId::Inner);
    let glide = ((c.portamento + 0.03) * FS) as usize;
    let jump = |on_update: bool| {
        (1..glide)
            .filter(|i| (i % CONTROL_INTERVAL <= 1) == on_update)
            .map(|i| (after[i] - after[i - 1]).abs())
            .fold(0.0, f64::max)
    };
    let (at_updates, between) = (jump(true), jump(false));
    let steady = max_step(&before[(0.7 * FS) as usize..]);
    let n = after.len();
    let tail = (0.5 * FS) as usize;
    let (f, _) = pitch(&after[n - tail..], FS, hz(74));
    let cents = 1200.0 * (f / hz(74)).log2();
    let per_period = onsets.iter().filter(|&&i| i >= n - tail).count() as f64 / (0.5 * hz(74));
    eprintln!(
        "glide: largest jump {at_updates:.4} at updates, {between:.4} between, {steady:.4} in the steady D4; \
         D5 {cents:+.2} cents, {per_period:.3} slips per period"
    );
    assert!(
        at_updates <= between,
        "the glide clicks: {at_updates} at the updates, {between} between"
    );
    assert!(cents.abs() < 3.0, "D5 after the glide: {cents} cents");
    assert!(
        (per_period - 1.0).abs() < 0.03,
        "{per_period} slips per period"
    );
}
