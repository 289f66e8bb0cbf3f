//! Each output's level on the paper's bowed A4 and a soft bowing (peak and RMS over the
//! last half of a second), the numbers the instrument's output gains are set from:
//! `cargo run --release --example output_levels`.

use erhu::engine::instrument::{Gesture, Instrument};
use erhu::engine::output::Output;
use erhu::engine::voice::Model;
use erhu::modal::asset::{Medium, ModalAsset};

fn main() {
    let asset = ModalAsset::embedded();
    let fs = 48_000.0;
    for (what, force, speed) in [("paper bow", 1.46, 0.7), ("soft bow", 0.5, 0.4)] {
        for model in Model::ALL {
            for output in Output::ALL {
                let mut inst = Instrument::new(&asset, fs, 10_000.0, Medium::Air).unwrap();
                let mut g = Gesture::paper(&asset);
                g.bow.force = force;
                g.bow.speed = speed;
                g.model = model;
                g.output = output;
                let out: Vec<[f64; 2]> = (0..fs as usize).map(|_| inst.step(&g)).collect();
                let tail = &out[out.len() / 2..];
                let peak = tail
                    .iter()
                    .fold(0.0f64, |m, y| m.max(y[0].abs()).max(y[1].abs()));
                let rms =
                    (tail.iter().map(|y| y[0] * y[0]).sum::<f64>() / tail.len() as f64).sqrt();
                println!("{what}, {model:?}, {output:?}: peak {peak:.3}, rms {rms:.3}");
            }
        }
    }
}
