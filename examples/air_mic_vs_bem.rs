//! The engine's microphone law against the coupled BEM, per third-octave band, on the coarse
//! body: the measurement that says how far the radiation's frequency dependence still is
//! from the frequency-domain solution. `cargo run --release --example air_mic_vs_bem`

use erhu::acoustics::Air;
use erhu::engine::microphone::Fields;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::AirOptions;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::{RadiateOptions, radiate};
use faer::c64;
use std::f64::consts::TAU;

fn main() {
    let mic = [0.0, 0.0, 1.0];
    let model = ErhuModel::paper(MeshSize::Coarse);
    let opts = ReduceOptions {
        max_freq_hz: 20_000.0,
        validation_freq_hz: 500.0,
        air: Some(AirOptions::default()),
    };
    let asset = reduce(&model, &opts, &mut |_, _, _| {}).expect("reduction");
    let air = asset.air().unwrap();
    let body = &air.body;
    let bridge = asset.point("inner_bridge").unwrap();
    let kept: Vec<usize> = (0..body.omega.len()).collect();
    let mut fields = Fields::new(air, &kept);
    fields.gains(mic).unwrap();
    let bands: Vec<f64> = (0..16).map(|b| 160.0 * 2f64.powf(b as f64 / 3.0)).collect();
    let frequencies: Vec<f64> = bands
        .iter()
        .flat_map(|c| (0..5).map(move |i| c * 2f64.powf((i as f64 - 2.0) / 15.0)))
        .collect();
    let reference: Vec<c64> = radiate(
        &model,
        &RadiateOptions {
            frequencies: frequencies.clone(),
            microphones: vec![mic],
            max_mode_hz: 10_000.0,
            damping: DampingPreset::Default,
            air: Air::default(),
            grid: AirGrid::Structural,
        },
        &mut |_, _| {},
    )
    .expect("radiate")
    .into_iter()
    .map(|r| r.coupled[0])
    .collect();
    let law = |f: f64| -> c64 {
        let w = TAU * f;
        let jw = c64::new(0.0, w);
        (0..body.omega.len())
            .map(|k| {
                let o = body.omega[k];
                let z = body.damping_default[k];
                let d = body.points[bridge].shapes[k][2];
                let v = jw * d / c64::new(o * o - w * w, 2.0 * z * o * w);
                (fields.velocity[k] + jw * fields.acceleration[k]) * v
            })
            .sum()
    };
    for (b, centre) in bands.iter().enumerate() {
        let (mut exact, mut modal) = (0.0, 0.0);
        for i in 0..5 {
            exact += reference[5 * b + i].norm_sqr();
            modal += law(frequencies[5 * b + i]).norm_sqr();
        }
        println!(
            "band {centre:5.0} Hz: modes' law {:+6.2} dB against the BEM",
            10.0 * (modal / exact).log10()
        );
    }
}
