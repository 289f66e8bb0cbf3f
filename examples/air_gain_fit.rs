//! A trial of the microphone law's next form: each band mode's velocity and acceleration
//! gains fitted jointly to the coupled BEM's transfer (bridge force to one microphone) at
//! frequencies of a fit grid, then checked per third-octave band at other frequencies.
//! The BEM runs once (2-3 minutes) and is cached in the temporary directory.
//! `cargo run --release --example air_gain_fit`

use erhu::acoustics::Air;
use erhu::engine::microphone::Fields;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::AirOptions;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::{RadiateOptions, radiate};
use faer::c64;
use faer::linalg::solvers::SolveLstsq;
use std::f64::consts::TAU;

fn main() {
    let mic = [0.0, 0.0, 1.0];
    let model = ErhuModel::paper(MeshSize::Coarse);
    let opts = ReduceOptions {
        max_freq_hz: 20_000.0,
        validation_freq_hz: 300.0,
        air: Some(AirOptions::default()),
    };
    let asset = reduce(&model, &opts, &mut |_, _, _| {}).expect("reduction");
    let air = asset.air().unwrap();
    let body = &air.body;
    let n = body.omega.len();
    let bridge = asset.point("inner_bridge").unwrap();
    let kept: Vec<usize> = (0..n).collect();
    let mut fields = Fields::new(air, &kept);
    let delay = fields.gains(mic).unwrap();
    let (b0, a0) = (fields.velocity.clone(), fields.acceleration.clone());

    let fit: Vec<f64> = (0..240)
        .map(|i| 100.0 * 60f64.powf(i as f64 / 239.0))
        .collect();
    let bands: Vec<f64> = (0..16).map(|b| 160.0 * 2f64.powf(b as f64 / 3.0)).collect();
    let test: Vec<f64> = bands
        .iter()
        .flat_map(|c| (0..5).map(move |i| c * 2f64.powf((i as f64 - 2.0) / 15.0)))
        .collect();
    let mut all: Vec<f64> = fit.iter().chain(&test).copied().collect();
    all.sort_by(f64::total_cmp);
    all.dedup();
    let t0 = std::time::Instant::now();
    let cache = std::env::temp_dir().join("erhu_air_gain_fit_bem.txt");
    let values: Vec<c64> = if let Ok(text) = std::fs::read_to_string(&cache) {
        text.lines()
            .map(|l| {
                let v: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
                c64::new(v[0], v[1])
            })
            .collect()
    } else {
        let rows = radiate(
            &model,
            &RadiateOptions {
                frequencies: all.clone(),
                microphones: vec![mic],
                max_mode_hz: 10_000.0,
                damping: DampingPreset::Default,
                air: Air::default(),
                grid: AirGrid::Structural,
            },
            &mut |_, _| {},
        )
        .expect("radiate");
        let v: Vec<c64> = rows.iter().map(|r| r.coupled[0]).collect();
        std::fs::write(
            &cache,
            v.iter()
                .map(|c| format!("{} {}\n", c.re, c.im))
                .collect::<String>(),
        )
        .unwrap();
        v
    };
    eprintln!(
        "{} BEM frequencies in {:.1} s",
        all.len(),
        t0.elapsed().as_secs_f64()
    );
    let bem = |f: f64| -> c64 {
        let i = (0..all.len())
            .min_by(|&a, &b| (all[a] / f).ln().abs().total_cmp(&(all[b] / f).ln().abs()))
            .unwrap();
        values[i] * c64::new((TAU * f * delay).cos(), (TAU * f * delay).sin())
    };
    let velocity = |k: usize, f: f64| -> c64 {
        let (w, o, z) = (TAU * f, body.omega[k], body.damping_default[k]);
        c64::new(0.0, w) * body.points[bridge].shapes[k][2]
            / c64::new(o * o - w * w, 2.0 * z * o * w)
    };
    let law = |b: &[f64], a: &[f64], f: f64| -> c64 {
        let jw = c64::new(0.0, TAU * f);
        (0..n).map(|k| (b[k] + jw * a[k]) * velocity(k, f)).sum()
    };
    // Unknowns: the band's modes that radiate.
    let top = TAU * air.band_hz[1] * 1.25;
    let free: Vec<usize> = (0..n)
        .filter(|&k| body.omega[k] <= top && (b0[k] != 0.0 || a0[k] != 0.0))
        .collect();
    let m = free.len();
    for lambda in [1e-5, 1e-4, 1e-3, 1e-2] {
        let eqs = 2 * fit.len() + 2 * m;
        let mut design = faer::Mat::<f64>::zeros(eqs, 2 * m);
        let mut rhs = faer::Mat::<f64>::zeros(eqs, 1);
        for (i, &f) in fit.iter().enumerate() {
            let target = bem(f);
            // The level around f (a third-octave), not at f: notches must not outweigh peaks.
            let around: Vec<f64> = fit
                .iter()
                .filter(|&&g| (g / f).ln().abs() < 0.115)
                .map(|&g| bem(g).norm_sqr())
                .collect();
            let weight = 1.0 / (around.iter().sum::<f64>() / around.len() as f64).sqrt();
            let jw = c64::new(0.0, TAU * f);
            let fixed: c64 = (0..n)
                .filter(|k| !free.contains(k))
                .map(|k| (b0[k] + jw * a0[k]) * velocity(k, f))
                .sum();
            let r = (target - fixed) * weight;
            rhs[(2 * i, 0)] = r.re;
            rhs[(2 * i + 1, 0)] = r.im;
            for (j, &k) in free.iter().enumerate() {
                let v = velocity(k, f) * weight;
                let av = jw * v;
                design[(2 * i, 2 * j)] = v.re;
                design[(2 * i + 1, 2 * j)] = v.im;
                design[(2 * i, 2 * j + 1)] = av.re;
                design[(2 * i + 1, 2 * j + 1)] = av.im;
            }
        }
        // Toward the own-frequency gains, each scaled by its mode's peak response.
        for (j, &k) in free.iter().enumerate() {
            let peak = velocity(k, body.omega[k] / TAU).norm()
                / bem(body.omega[k] / TAU).norm().max(1e-12);
            let s = lambda * peak.min(1e6);
            let row = 2 * fit.len() + 2 * j;
            design[(row, 2 * j)] = s;
            rhs[(row, 0)] = s * b0[k];
            design[(row + 1, 2 * j + 1)] = s * body.omega[k];
            rhs[(row + 1, 0)] = s * body.omega[k] * a0[k];
        }
        let x = design.qr().solve_lstsq(&rhs);
        let (mut b, mut a) = (b0.clone(), a0.clone());
        for (j, &k) in free.iter().enumerate() {
            b[k] = x[(2 * j, 0)];
            a[k] = x[(2 * j + 1, 0)];
        }
        let mut worst: f64 = 0.0;
        let mut line = String::new();
        for (bi, centre) in bands.iter().enumerate() {
            let (mut exact, mut got) = (0.0, 0.0);
            for i in 0..5 {
                let f = test[5 * bi + i];
                exact += bem(f).norm_sqr();
                got += law(&b, &a, f).norm_sqr();
            }
            let db = 10.0 * (got / exact).log10();
            worst = worst.max(db.abs());
            line.push_str(&format!(" {centre:.0}:{db:+.1}"));
        }
        println!("λ {lambda:e}: worst {worst:.2} dB |{line}");
    }
    let mut line = String::new();
    for (bi, centre) in bands.iter().enumerate() {
        let (mut exact, mut got) = (0.0, 0.0);
        for i in 0..5 {
            let f = test[5 * bi + i];
            exact += bem(f).norm_sqr();
            got += law(&b0, &a0, f).norm_sqr();
        }
        line.push_str(&format!(
            " {centre:.0}:{:+.1}",
            10.0 * (got / exact).log10()
        ));
    }
    println!("own-frequency gains: |{line}");
}
