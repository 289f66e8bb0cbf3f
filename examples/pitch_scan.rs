//! Bowed pitch error (cents) of Kishi's string across notes and sample rates.
use erhu::engine::render::{Model, RenderSettings, render};
use erhu::modal::asset::ModalAsset;
use erhu::model::StringId;

fn pitch(x: &[f64], fs: f64, near_hz: f64) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let x: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let r = |lag: usize| -> f64 {
        x[..x.len() - lag]
            .iter()
            .zip(&x[lag..])
            .map(|(a, b)| a * b)
            .sum()
    };
    let guess = fs / near_hz;
    let (lo, hi) = ((guess * 0.8) as usize, (guess * 1.25) as usize);
    let best = (lo..=hi).max_by(|&a, &b| r(a).total_cmp(&r(b))).unwrap();
    let (a, b, c) = (r(best - 1), r(best), r(best + 1));
    fs / (best as f64 + 0.5 * (a - c) / (a - 2.0 * b + c))
}

fn main() {
    let asset = ModalAsset::embedded();
    let force: f64 = std::env::args().nth(1).map_or(0.3, |s| s.parse().unwrap());
    for fs in [44_100.0, 48_000.0, 96_000.0] {
        let mut line = format!("{fs:>6}:");
        for midi in (69..=93).step_by(4) {
            let want = 440.0 * 2f64.powf((midi as f64 - 69.0) / 12.0);
            let s = RenderSettings {
                model: Model::Kishi,
                string: StringId::Outer,
                freq_hz: Some(want),
                bow_speed: 0.2,
                bow_force: force,
                bow_angle: 0.0,
                bow_position: Some(0.03),
                sample_rate: fs,
                duration: 0.5,
                ..RenderSettings::paper(Model::Kishi)
            };
            let mut x = Vec::new();
            render(&asset, &s, |r| x.push(r.bridge_force[0])).unwrap();
            let f = pitch(&x[x.len() / 2..], fs, want);
            line += &format!(" {:+.2}", 1200.0 * (f / want).log2());
        }
        println!("{line}");
    }
}
