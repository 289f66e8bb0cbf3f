//! A diagnostic of the compact law on the soundbox's axis: near the tube's half wave the
//! back's volume velocity is in phase with the skin's and the two point sources, half a
//! wavelength apart on the axis, cancel there; the real box shadows each face's sound from
//! the far side. This adds to the skin and to the open back an axial dipole `a Q n̂` (n̂ the
//! face's outward normal, `a` a length: a face that radiates more to its own side) and prints
//! the bands' error against the coupled BEM for a few `a`, on the coarse body.
//! `cargo run --release --example air_axial_shadow`

use erhu::acoustics::Air;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::AirOptions;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::{RadiateOptions, radiate};
use faer::c64;
use std::f64::consts::FRAC_1_SQRT_2;

fn main() {
    let mics = [
        [0.0, 0.0, 1.0],
        [FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2],
        [0.0, 0.0, -1.0],
        [1.0, 0.0, -0.065],
    ];
    let model = ErhuModel::paper(MeshSize::Coarse);
    let opts = ReduceOptions {
        max_freq_hz: 20_000.0,
        validation_freq_hz: 500.0,
        air: Some(AirOptions::default()),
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
    let air = asset.air().expect("air");
    let medium = Air {
        density: air.density,
        sound_speed: air.sound_speed,
    };
    let body = &air.body;
    let s = &air.sources;
    let bridge = asset.point("inner_bridge").expect("bridge");
    println!(
        "tube length {:.4} m, area {:.5} m²",
        s.tube_length, s.tube_area
    );
    let header: String = bands.iter().map(|c| format!(" {c:5.0}")).collect();
    for a in [0.0, 0.01, 0.02, 0.03, 0.045] {
        println!("axial dipole length a = {a} m, dB against the coupled BEM");
        println!("{:>22} |{header}", "band (Hz)");
        for (m, &x) in mics.iter().enumerate() {
            let mut line = String::new();
            for b in 0..bands.len() {
                let (mut exact, mut modal) = (0.0, 0.0);
                for i in 0..per_band {
                    let row = &rows[per_band * b + i];
                    exact += row.coupled[m].norm_sqr();
                    let w = std::f64::consts::TAU * row.frequency;
                    let k = w / medium.sound_speed;
                    let [rs, rw, rb] = s.distances(x);
                    let green = |r: f64| {
                        c64::new((k * r).cos(), -(k * r).sin())
                            * (medium.density / (4.0 * std::f64::consts::PI * r))
                    };
                    let t = s.tube.at(w);
                    let face = |q: c64, m: [f64; 3], c: [f64; 3], r: f64| {
                        let along: f64 = (0..3).map(|i| m[i] * (x[i] - c[i])).sum::<f64>() / r;
                        q + c64::new(1.0 / r, k) * along
                    };
                    let p: c64 = (0..body.omega.len())
                        .map(|mode| {
                            let (o, z) = (body.omega[mode], body.damping_default[mode]);
                            let v = c64::new(0.0, w) * body.points[bridge].shapes[mode][2]
                                / c64::new(o * o - w * w, 2.0 * z * o * w);
                            let (qs, qw) = (s.skin[mode], s.walls[mode]);
                            let [ms, mw] = s.moments(mode);
                            let ms = [ms[0], ms[1], ms[2] + a * qs];
                            let qb = -t * (qs + qw);
                            // The back's axial dipole: its outward normal is −z.
                            let back_along = -a * (x[2] - s.back_centre[2]) / rb;
                            let back =
                                qb * (c64::new(1.0, 0.0) + c64::new(1.0 / rb, k) * back_along);
                            c64::new(0.0, w)
                                * (green(rs) * face(c64::new(qs, 0.0), ms, s.skin_centre, rs)
                                    + green(rw) * face(c64::new(qw, 0.0), mw, s.walls_centre, rw)
                                    + green(rb) * back)
                                * v
                        })
                        .sum();
                    modal += p.norm_sqr();
                }
                line.push_str(&format!(" {:+5.1}", 10.0 * (modal / exact).log10()));
            }
            println!("{:>22} |{line}", format!("{x:?}"));
        }
    }
}
