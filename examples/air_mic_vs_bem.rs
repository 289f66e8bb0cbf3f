//! The engine's microphone law (the compact sources, `modal::compact`) against the coupled
//! BEM, per third-octave band, on the coarse body, at microphones 1 m away in front, at 45°,
//! behind and beside the box: the measurement that says how far the radiation law is from the
//! frequency-domain solution.
//!
//! Beside the law as the engine runs it, the same sources as older assets hear them:
//! without the skin's and the back's shadows (version 5) and without the faces' dipoles
//! (version 4).
//! `cargo run --release --example air_mic_vs_bem [-- states]` (`states`: the body in air
//! with the air as states of its own, `AirModel::States`).

use erhu::acoustics::Air;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::{AirModel, AirOptions};
use erhu::modal::asset::ModalAsset;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::{RadiateOptions, radiate, realtime_transfer};
use std::f64::consts::FRAC_1_SQRT_2;

fn main() {
    let mics = [
        [0.0, 0.0, 1.0],
        [FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2],
        [0.0, 0.0, -1.0],
        [1.0, 0.0, -0.065],
        [0.0, 1.0, -0.065],
    ];
    let model = ErhuModel::paper(MeshSize::Coarse);
    let opts = ReduceOptions {
        max_freq_hz: 20_000.0,
        validation_freq_hz: 500.0,
        air: Some(AirOptions {
            model: if std::env::args().any(|a| a == "states") {
                AirModel::States
            } else {
                AirModel::RealModes
            },
            ..AirOptions::default()
        }),
    };
    let asset = reduce(&model, &opts, &mut |_, _, _| {}).expect("reduction");
    let bands: Vec<f64> = (0..16).map(|b| 160.0 * 2f64.powf(b as f64 / 3.0)).collect();
    let per_band = 7;
    let frequencies: Vec<f64> = bands
        .iter()
        .flat_map(|c| {
            (0..per_band).map(move |i| {
                c * 2f64.powf((i as f64 - (per_band - 1) as f64 / 2.0) / (3.0 * per_band as f64))
            })
        })
        .collect();
    let rows = radiate(
        &model,
        &RadiateOptions {
            frequencies,
            microphones: mics.to_vec(),
            max_mode_hz: 10_000.0,
            damping: DampingPreset::Default,
            air: Air::default(),
            grid: AirGrid::Structural,
        },
        &mut |_, _| {},
    )
    .expect("radiate");
    let older = |version: u32| {
        let mut a = asset.clone().into_inner();
        a.format_version = version;
        if let Some(air) = a.air.as_mut() {
            air.sources = air
                .sources
                .clone()
                .with_tube_length(model.dimensions.box_depth, air.sound_speed);
            air.sources.shadows = None;
            if version < 5 {
                air.sources.skin_moment.clear();
                air.sources.walls_moment.clear();
            }
        }
        ModalAsset::from_bytes(&a.to_bytes()).expect("an older asset")
    };
    let (unshadowed, monopoles) = (older(5), older(4));
    let header: String = bands.iter().map(|c| format!(" {c:5.0}")).collect();
    let laws = [
        ("the engine's law: dipoles and shadows", &asset),
        ("without the shadows (version 5)", &unshadowed),
        ("monopoles alone (version 4)", &monopoles),
    ];
    for (name, asset) in laws {
        println!("{name}, dB against the coupled BEM");
        println!("{:>22} |{header}", "band (Hz)");
        for (m, &mic) in mics.iter().enumerate() {
            let mut line = String::new();
            for b in 0..bands.len() {
                let (mut exact, mut modal) = (0.0, 0.0);
                for i in 0..per_band {
                    let row = &rows[per_band * b + i];
                    exact += row.coupled[m].norm_sqr();
                    let law = realtime_transfer(asset, row.frequency, &[mic]).unwrap()[0];
                    modal += law.norm_sqr();
                }
                line.push_str(&format!(" {:+5.1}", 10.0 * (modal / exact).log10()));
            }
            println!("{:>22} |{line}", format!("{mic:?}"));
        }
    }
}
