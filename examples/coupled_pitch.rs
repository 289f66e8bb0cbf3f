//! Bowed pitch across the erhu's range, in cents from equal temperament, with the finger
//! placed by the ideal-string formula alone and with the player's ear:
//! `cargo run --release --example coupled_pitch [force N] [speed m/s] [position m] [angle deg], MODEL=kishi|uncoupled`.
use erhu::engine::instrument::{Gesture, Instrument};
use erhu::engine::voice::Model;
use erhu::figures::measure::pitch;
use erhu::modal::asset::{Medium, ModalAsset};
use erhu::model::StringId;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut num = |d: f64| args.next().map(|s| s.parse().unwrap()).unwrap_or(d);
    let (force, speed, position, angle) = (num(1.0), num(0.4), num(0.05), num(0.0));
    let model = match std::env::var("MODEL").ok().as_deref() {
        Some("kishi") => Model::Kishi,
        Some("uncoupled") => Model::Uncoupled,
        _ => Model::Coupled,
    };
    let asset = ModalAsset::embedded();
    let fs = 48_000.0;
    for (st, notes) in [
        (StringId::Inner, [62, 66, 69, 74, 81]),
        (StringId::Outer, [69, 74, 81, 86, 93]),
    ] {
        for midi in notes {
            let f0 = 440.0 * 2f64.powf((midi as f64 - 69.0) / 12.0);
            let mut inst = Instrument::new(&asset, fs, f64::INFINITY, Medium::Air).unwrap();
            let mut g = Gesture::paper(&asset);
            g.string = st;
            g.pitch_hz = f0;
            g.bow.force = force;
            g.bow.speed = speed;
            g.bow.angle = angle.to_radians();
            g.bow_position = position;
            g.model = model;
            let out: Vec<f64> = (0..(1.0 * fs) as usize).map(|_| inst.step(&g)[0]).collect();
            let (early, _) = pitch(&out[4800..14400], fs, f0);
            let (late, _) = pitch(&out[out.len() - 14400..], fs, f0);
            let peak = out.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            println!(
                "{st:?} midi {midi} {f0:7.2} Hz: first 0.1-0.3 s {:+6.1} c, last 0.3 s {:+6.1} c, ear {:+6.1} c, peak {peak:.3}",
                1200.0 * (early / f0).log2(),
                1200.0 * (late / f0).log2(),
                inst.correction_cents(st, f0),
            );
        }
    }
}
