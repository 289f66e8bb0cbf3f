//! The stick/slip pattern of the coupled model on the open D4: one line of the last 330
//! samples (S slipping, . sticking) and the last intervals between slip onsets, which are
//! all one period (163-164 samples at 48 kHz) in Helmholtz motion.
//! `cargo run --release --example slip_pattern -- ANGLE_DEG FORCE_N BOW_POS_M`
use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::modal::asset::ModalAsset;
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers: angle force position"))
        .collect();
    let (angle, force, position) = match args[..] {
        [a, f, p] => (a, f, p),
        _ => (0.0, 0.5, 0.03),
    };
    let asset = ModalAsset::embedded();
    let s = CoupledSettings {
        bowed: StringId::Inner,
        bow_position: position,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Default,
        sample_rate: 48_000.0,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    let mut model = Coupled::new(&asset, &s, FrictionLaw::default()).expect("coupled model");
    let bow = BowInput {
        speed: 0.3,
        force,
        angle: angle.to_radians(),
    };
    let (mut was, mut onsets, mut line) = (false, Vec::new(), String::new());
    for i in 0..48_000 {
        model.step(bow);
        let slipping = model.slipping();
        if slipping && !was {
            onsets.push(i);
        }
        was = slipping;
        if i >= 48_000 - 330 {
            line.push(if slipping { 'S' } else { '.' });
        }
    }
    println!("{line}");
    let gaps: Vec<usize> = onsets.windows(2).map(|w| w[1] - w[0]).collect();
    println!(
        "{} onsets in 1 s; last intervals {:?}",
        onsets.len(),
        &gaps[gaps.len().saturating_sub(12)..]
    );
}
