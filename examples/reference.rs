//! The reference solver against the run-time coupled model on the coarse mesh: the first
//! 50 ms of the paper's bowed open outer string, bow-point velocity along the bow.
//!
//! `cargo run --example reference -- [fs] [max_freq_hz] [rtol] [damping: paper|default] [csv]`

use erhu::engine::bow::{BowInput, directions};
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize, StringId};
use erhu::validation::reference::{Reference, ReferenceSettings};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let fs = arg(1, 48_000.0);
    let cut = arg(2, 24_000.0);
    let rtol = arg(3, 1e-6);
    let damping = match args.get(4).map(String::as_str) {
        Some("default") => DampingPreset::Default,
        _ => DampingPreset::Paper,
    };
    let csv = args.get(5).cloned();
    // `linear`: friction made negligible (μ_s = 1e-3), only the pressing force drives.
    let law = if args.get(6).map(String::as_str) == Some("linear") {
        FrictionLaw {
            mu_s: 1e-3,
            mu_d: 0.0,
            v0: 0.01,
        }
    } else {
        FrictionLaw::default()
    };
    let bow = BowInput {
        speed: 0.7,
        force: 1.46,
        angle: std::f64::consts::FRAC_PI_4,
    };
    let model = ErhuModel::paper(MeshSize::Coarse);
    let t0 = Instant::now();
    let settings = ReferenceSettings {
        bowed: StringId::Outer,
        damping,
        max_freq_hz: cut,
        rtol,
        atol: rtol * 0.1,
    };
    let mut reference = Reference::new(&model, &settings, law).unwrap();
    eprintln!(
        "reference: {} modes below {cut} Hz in {:.1} s (worst residual {:.1e}); bow mass {:.3e} kg",
        reference.modes(),
        t0.elapsed().as_secs_f64(),
        reference.max_residual(),
        reference.bow_mass(bow.angle)
    );
    let n = (0.05 * fs).round() as usize;
    let t0 = Instant::now();
    // REF_SHIFT=s samples the reference at (i + 1 - s) / fs instead of (i + 1) / fs.
    let shift: f64 = std::env::var("REF_SHIFT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    // BOW_RAMP=s ramps the bow speed linearly from 0 over s seconds (per sample, the same
    // in both models): a smooth onset that seeds no stick-force chatter in the engine.
    let ramp: f64 = std::env::var("BOW_RAMP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let bow_at = |i: usize| BowInput {
        speed: bow.speed * ((i as f64 + 1.0) / (ramp * fs)).min(1.0),
        ..bow
    };
    let r: Vec<_> = (0..n)
        .map(|i| {
            reference
                .advance_to((i as f64 + 1.0 - shift) / fs, bow_at(i))
                .unwrap();
            reference.sample(bow_at(i))
        })
        .collect();
    let st = reference.stats;
    eprintln!(
        "reference: 50 ms in {:.1} s: {} steps ({} rejected, {} rhs), h min {:.2e} max {:.2e} mean {:.2e}",
        t0.elapsed().as_secs_f64(),
        st.accepted,
        st.rejected,
        st.rhs_evaluations,
        st.h_min,
        st.h_max,
        st.mean_step(0.05)
    );

    let t0 = Instant::now();
    let opts = ReduceOptions {
        max_freq_hz: 20_000.0,
        validation_freq_hz: 100.0,
        air: None,
    };
    let asset = reduce(&model, &opts, &mut |_, _, _| {}).unwrap();
    eprintln!("asset in {:.1} s", t0.elapsed().as_secs_f64());
    let cs = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping,
        sample_rate: fs,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    let mut engine = Coupled::new(&asset, &cs, law).expect("coupled model");
    let (along, _) = directions(bow.angle);
    let eo: Vec<_> = (0..n).map(|i| engine.step(bow_at(i))).collect();
    let e: Vec<f64> = eo
        .iter()
        .map(|o| along[0] * o.velocity[0] + along[1] * o.velocity[1])
        .collect();
    let rv: Vec<f64> = r.iter().map(|s| s.along).collect();
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let diff: Vec<f64> = e.iter().zip(&rv).map(|(a, b)| a - b).collect();
    eprintln!(
        "bow velocity along: rms ref {:.4} engine {:.4}, rel rms diff {:.4}",
        rms(&rv),
        rms(&e),
        rms(&diff) / rms(&rv)
    );
    for ms in [5usize, 10, 20, 30, 40, 50] {
        let k = (ms as f64 * 1e-3 * fs) as usize;
        let lo = k.saturating_sub((5e-3 * fs) as usize);
        eprintln!(
            "  window {:>2}-{:>2} ms: rel rms diff {:.4}",
            ms - 5,
            ms,
            rms(&diff[lo..k]) / rms(&rv[lo..k])
        );
    }
    if let Some(path) = csv {
        let mut s = String::from("t,reference,engine,ref_vy,ref_vz,eng_vy,eng_vz,ref_f,eng_f\n");
        for i in 0..n {
            s += &format!(
                "{},{},{},{},{},{},{},{},{}\n",
                (i + 1) as f64 / fs,
                rv[i],
                e[i],
                r[i].velocity[0],
                r[i].velocity[1],
                eo[i].velocity[0],
                eo[i].velocity[1],
                r[i].friction,
                eo[i].friction
            );
        }
        std::fs::write(path, s).unwrap();
    }
}
