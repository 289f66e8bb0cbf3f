//! Beats of the bowed D4 string at the receiving point, coupled vs uncoupled (figs. 18-19):
//! the modulation depth of the per-period peak amplitude after the attack.
use erhu::engine::render::{Model, RenderSettings, render};
use erhu::modal::asset::ModalAsset;
use erhu::model::StringId;

fn depth(x: &[f64], period: usize) -> f64 {
    let peaks: Vec<f64> = x
        .chunks(period)
        .filter(|c| c.len() == period)
        .map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .collect();
    let max = peaks.iter().copied().fold(0.0, f64::max);
    let min = peaks.iter().copied().fold(f64::INFINITY, f64::min);
    (max - min) / (max + min)
}

fn main() {
    let asset = ModalAsset::embedded();
    for model in [Model::Coupled, Model::Uncoupled] {
        let s = RenderSettings {
            model,
            string: StringId::Inner,
            duration: 0.6,
            ..RenderSettings::paper(model)
        };
        let mut rec = Vec::new();
        let mut vel = Vec::new();
        render(&asset, &s, |r| {
            rec.push(r.receiver_vel);
            vel.push(r.vel_bow);
        })
        .unwrap();
        let period = (48_000.0 / 293.66f64).round() as usize;
        let start = (0.1 * 48_000.0) as usize;
        println!(
            "{model:?}: receiver modulation depth {:.3}, bow-velocity depth {:.3}",
            depth(&rec[start..], period),
            depth(&vel[start..], period)
        );
    }
}
