//! Steps the coupled model for a fixed number of samples on one note, for counting
//! instructions under `valgrind --tool=callgrind` (repeatable on a shared machine, where
//! timings are not): `cargo build --release --example step_instructions`, then
//! `valgrind --tool=callgrind target/release/examples/step_instructions [semitones] [samples]`.
//! The bowed outer string is stopped `semitones` above A4 (default 12, A5).

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::modal::asset::ModalAsset;
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

fn main() {
    let mut args = std::env::args().skip(1);
    let semitones: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(12.0);
    let samples: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(20_000);
    let asset = ModalAsset::embedded();
    let open = [asset.strings[0].length, asset.strings[1].length];
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: 0.2 * open[1] * (-semitones / 12.0).exp2(),
        lengths: [open[0], open[1] * (-semitones / 12.0).exp2()],
        damping: DampingPreset::Default,
        sample_rate: 48_000.0,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    let mut model = Coupled::new(&asset, &settings, Default::default()).expect("coupled model");
    let bow = BowInput {
        speed: 0.3,
        force: 0.3,
        angle: 0.0,
    };
    let mut sum = 0.0;
    for _ in 0..samples {
        sum += model.step(bow).receiver_velocity;
    }
    println!("{samples} samples, {semitones} semitones up: receiver sum {sum:e}");
}
