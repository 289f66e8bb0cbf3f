//! Pitch across the erhu's range as the plugin plays it: the performer at the plugin's
//! default controls, one note per semitone from D4 (open inner) to A6 on the string it
//! picks, each bowed for `SECONDS`; per note the pitch over its last 0.5 s in cents from
//! equal temperament and the slip onsets per period there (1 is Helmholtz motion).
//! `cargo run --release --example range_pitch [force N] [speed m/s] [position m]`;
//! `KEYS=84,86` plays only those keys, `GAP=1.0` rests longer between notes, `FRESH=1`
//! builds a new instrument per note, `DETAIL=1` adds the pitch per 0.1 s and the slip
//! intervals.
use erhu::engine::instrument::Instrument;
use erhu::engine::performer::{Controls, Event, Performer};
use erhu::figures::measure::pitch;
use erhu::modal::asset::{Medium, ModalAsset};

const SECONDS: f64 = 1.5;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut num = |d: f64| args.next().map(|s| s.parse().unwrap()).unwrap_or(d);
    let d = Controls::default();
    let c = Controls {
        bow_force: num(d.bow_force),
        bow_speed: num(d.bow_speed),
        bow_position: num(d.bow_position),
        ..d
    };
    let fs = 48_000.0;
    let asset = ModalAsset::embedded();
    let mut inst = Instrument::new(&asset, fs, 10_000.0, Medium::Air).unwrap();
    let mut perf = Performer::new(fs);
    let fresh = std::env::var("FRESH").is_ok();
    let keys: Vec<u8> = match std::env::var("KEYS") {
        Ok(k) => k.split(',').map(|s| s.parse().unwrap()).collect(),
        Err(_) => (62..=93).collect(),
    };
    let gap: f64 = std::env::var("GAP").map_or(0.2, |g| g.parse().unwrap());
    for key in keys {
        if fresh {
            inst = Instrument::new(&asset, fs, 10_000.0, Medium::Air).unwrap();
            perf = Performer::new(fs);
        }
        let hz = 440.0 * ((key as f64 - 69.0) / 12.0).exp2();
        perf.event(
            Event::NoteOn {
                key,
                hz,
                velocity: 0.8,
            },
            &c,
            &inst,
        );
        let n = (SECONDS * fs) as usize;
        let tail = (0.5 * fs) as usize;
        let mut out = Vec::with_capacity(n);
        let (mut was, mut onsets) = (false, 0usize);
        let mut times = Vec::new();
        let mut g = perf.next(&c);
        for i in 0..n {
            g = perf.next(&c);
            out.push(inst.step(&g)[0]);
            let s = inst.slipping();
            if i >= n - tail && s && !was {
                onsets += 1;
                times.push(i);
            }
            was = s;
        }
        if std::env::var("DETAIL").is_ok() {
            for k in 0..(SECONDS / 0.1) as usize {
                let w = &out[(k as f64 * 0.1 * fs) as usize..((k + 1) as f64 * 0.1 * fs) as usize];
                let (f, r) = pitch(w, fs, hz);
                print!("{:+.1}({r:.2}) ", 1200.0 * (f / hz).log2());
            }
            println!();
            let gaps: Vec<usize> = times.windows(2).map(|w| w[1] - w[0]).collect();
            let m = gaps.iter().sum::<usize>() as f64 / gaps.len().max(1) as f64;
            println!(
                "mean slip interval {:.3} samples = {:+.2} c; last {:?}",
                m,
                1200.0 * ((fs / m) / hz).log2(),
                &gaps[gaps.len().saturating_sub(20)..]
            );
        }
        let (f, r) = pitch(&out[n - tail..], fs, hz);
        let peak = out[n - tail..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        println!(
            "key {key} {:?} {hz:7.2} Hz: {:+7.2} c (r {r:.3}), {:.2} slips/period, ear {:+6.1} c, peg {:+5.1} c, force {:.3}, peak {peak:.3}",
            g.string,
            1200.0 * (f / hz).log2(),
            onsets as f64 / (0.5 * hz),
            inst.correction_cents(g.string, hz),
            inst.peg_cents(g.string),
            g.bow.force,
        );
        perf.event(Event::NoteOff { key }, &c, &inst);
        for _ in 0..(gap * fs) as usize {
            let g = perf.next(&c);
            inst.step(&g);
        }
    }
}
