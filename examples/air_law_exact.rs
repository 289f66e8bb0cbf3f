//! What each mode of the body in air radiates to a microphone at every frequency, not only
//! its own: `h_k(ω) = Σ_m P_m(ω) x_mk` from the BEM's pressure per unit velocity of each
//! in-vacuo basis mode, on the coarse body. Checks that the modes in air with their exact
//! `h_k(ω)` give the coupled BEM's transfer (so what the microphone law misses is only the
//! frequency dependence of `h_k`), what a law exact at each mode's own frequency, held
//! there, makes of it, the compact sources (the engine's law) with and without each
//! face's first moments as dipoles, and the compact sources corrected mode by mode to each
//! mode's exact field at its own frequency (the correction scaled as a power of `jω` away
//! from it, for the modes above a frequency).
//! `cargo run --release --example air_law_exact [X,Y,Z]` (cached in the temporary directory)

use erhu::acoustics::{Air, Grid};
use erhu::modal::air::{AirGrid, AirSweep, BodyInAir, air_modes, log_spaced};
use erhu::modal::compact::{CompactSources, volume_velocities};
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize};
use faer::c64;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

#[derive(Serialize, Deserialize)]
struct Data {
    freqs: Vec<f64>,
    truth: Vec<[f64; 2]>,
    /// pressure[f][m] per unit velocity of basis mode m.
    pressure: Vec<Vec<[f64; 2]>>,
    omega: Vec<f64>,
    zeta: Vec<f64>,
    drive: Vec<f64>,
    /// coordinates[k][m].
    coordinates: Vec<Vec<f64>>,
    band: usize,
}

fn c(v: [f64; 2]) -> c64 {
    c64::new(v[0], v[1])
}

fn main() {
    let mic: [f64; 3] = std::env::args()
        .nth(1)
        .map(|s| {
            let v: Vec<f64> = s.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .unwrap_or([0.0, 0.0, 1.0]);
    let bands: Vec<f64> = (0..16).map(|b| 160.0 * 2f64.powf(b as f64 / 3.0)).collect();
    let cache = std::env::temp_dir().join(format!(
        "erhu_air_law_exact_{}_{}_{}.json",
        mic[0], mic[1], mic[2]
    ));
    let model = ErhuModel::paper(MeshSize::Coarse);
    let body = BodyInAir::new(
        &model,
        10_000.0,
        DampingPreset::Default,
        Air::default(),
        AirGrid::Structural,
    )
    .unwrap();
    let data: Data = match std::fs::read_to_string(&cache) {
        Ok(text) => serde_json::from_str(&text).unwrap(),
        Err(_) => {
            let sweep = AirSweep::new(&body, 80.0, 5000.0, 40, &mut |_, _| {}).unwrap();
            let roots = air_modes(&body, &sweep).unwrap();
            let nb = body.len();
            let unit = |i: usize| (0..nb).map(|m| f64::from(m == i)).collect::<Vec<_>>();
            let mut omega = Vec::new();
            let mut zeta = Vec::new();
            let mut coordinates = Vec::new();
            for i in 0..roots.below {
                omega.push(body.omega[i]);
                zeta.push(body.zeta[i]);
                coordinates.push(unit(i));
            }
            for m in &roots.modes {
                omega.push(m.omega);
                zeta.push(m.zeta());
                coordinates.push(m.coordinates.clone());
            }
            let band = roots.modes.len();
            for i in roots.above..nb {
                omega.push(body.omega[i]);
                zeta.push(body.zeta[i]);
                coordinates.push(unit(i));
            }
            let drive = coordinates
                .iter()
                .map(|x| x.iter().zip(&body.drive).map(|(a, b)| a * b).sum())
                .collect();
            let freqs: Vec<f64> = log_spaced(120.0, 6000.0, 160);
            let mics = [Vector3::from(mic)];
            let mut truth = Vec::new();
            let mut pressure = Vec::new();
            for &f in &freqs {
                let load = body.load(f, &mics).unwrap();
                let u = body.velocities(f, Some(&load));
                let p: c64 = (0..nb).map(|m| load.pressure[(0, m)] * u[m]).sum();
                truth.push([p.re, p.im]);
                pressure.push(
                    (0..nb)
                        .map(|m| [load.pressure[(0, m)].re, load.pressure[(0, m)].im])
                        .collect(),
                );
            }
            let data = Data {
                freqs,
                truth,
                pressure,
                omega,
                zeta,
                drive,
                coordinates,
                band,
            };
            std::fs::write(&cache, serde_json::to_string(&data).unwrap()).unwrap();
            data
        }
    };
    let n = data.omega.len();
    let h = |k: usize, fi: usize| -> c64 {
        data.coordinates[k]
            .iter()
            .zip(&data.pressure[fi])
            .map(|(x, p)| c(*p) * *x)
            .sum()
    };
    let velocity = |k: usize, f: f64| -> c64 {
        let (w, o, z) = (TAU * f, data.omega[k], data.zeta[k]);
        c64::new(0.0, w) * data.drive[k] / c64::new(o * o - w * w, 2.0 * z * o * w)
    };
    let band_of = |f: f64| bands.iter().position(|b| (f / b).log2().abs() <= 1.0 / 6.0);
    let per_band = |value: &dyn Fn(usize) -> c64| -> String {
        let mut exact = [0.0; 16];
        let mut got = [0.0; 16];
        for (fi, &f) in data.freqs.iter().enumerate() {
            if let Some(b) = band_of(f) {
                exact[b] += c(data.truth[fi]).norm_sqr();
                got[b] += value(fi).norm_sqr();
            }
        }
        (0..16)
            .map(|b| format!(" {:+.1}", 10.0 * (got[b] / exact[b]).log10()))
            .collect()
    };
    println!(
        "{} modes ({} in the band), {} frequencies",
        n,
        data.band,
        data.freqs.len()
    );
    println!(
        "exact h_k(ω), modes in air:   |{}",
        per_band(&|fi| {
            let f = data.freqs[fi];
            (0..n).map(|k| h(k, fi) * velocity(k, f)).sum()
        })
    );
    // The own-frequency value by interpolation in the fine grid (log-linear on re, im).
    let own = |k: usize| -> c64 {
        let f = data.omega[k] / TAU;
        let fs = &data.freqs;
        if f <= fs[0] {
            return h(k, 0);
        }
        if f >= fs[fs.len() - 1] {
            return h(k, fs.len() - 1);
        }
        let i = fs.partition_point(|&x| x <= f) - 1;
        let t = (f / fs[i]).ln() / (fs[i + 1] / fs[i]).ln();
        h(k, i) * (1.0 - t) + h(k, i + 1) * t
    };
    let owns: Vec<c64> = (0..n).map(own).collect();
    println!(
        "own-frequency (1, jω) law:    |{}",
        per_band(&|fi| {
            let f = data.freqs[fi];
            let w = TAU * f;
            (0..n)
                .map(|k| {
                    let o = data.omega[k];
                    c64::new(owns[k].re, owns[k].im * w / o) * velocity(k, f)
                })
                .sum()
        })
    );
    // The engine's compact sources, and the same with each face's first moments as dipoles.
    let grid = body.space.grid();
    let nodes = grid.node_count();
    let shapes: Vec<Vec<Vector3<f64>>> = (0..n)
        .map(|k| {
            (0..nodes)
                .map(|node| {
                    data.coordinates[k]
                        .iter()
                        .zip(&body.shapes)
                        .map(|(x, s)| s[node] * *x)
                        .sum()
                })
                .collect()
        })
        .collect();
    let volumes: Vec<(f64, f64)> = shapes
        .iter()
        .map(|v| volume_velocities(grid, 0.0, &|node| v[node]))
        .collect();
    let dims = &model.dimensions;
    let air = Air::default();
    let sources = CompactSources::new(
        volumes.iter().map(|v| v.0).collect(),
        volumes.iter().map(|v| v.1).collect(),
        [0.0; 3],
        dims.box_depth,
        1.5 * 3f64.sqrt() * dims.hex_radius().powi(2),
        air.sound_speed,
    );
    let centres = [
        Vector3::from(sources.skin_centre),
        Vector3::from(sources.walls_centre),
    ];
    let dipoles: Vec<[Vector3<f64>; 2]> = shapes
        .iter()
        .map(|v| first_moments(grid, &|node| v[node], centres))
        .collect();
    let x = Vector3::from(mic);
    let compact = |fi: usize, with_dipoles: bool| -> c64 {
        let f = data.freqs[fi];
        let w = TAU * f;
        let k_air = w / air.sound_speed;
        (0..n)
            .map(|k| {
                let mut h = sources.transfer(k, w, mic, air);
                if with_dipoles {
                    for (d, c) in dipoles[k].iter().zip(&centres) {
                        let r = (x - c).norm();
                        let along = d.dot(&((x - c) / r));
                        let g = c64::new((k_air * r).cos(), -(k_air * r).sin())
                            * (air.density / (4.0 * std::f64::consts::PI * r));
                        h += c64::new(0.0, w) * g * c64::new(1.0 / r, k_air) * along;
                    }
                }
                h * velocity(k, f)
            })
            .sum()
    };
    println!(
        "compact sources:              |{}",
        per_band(&|fi| compact(fi, false))
    );
    println!(
        "compact sources + dipoles:    |{}",
        per_band(&|fi| compact(fi, true))
    );
    // The compact sources corrected, mode by mode, to each mode's exact field at its own
    // frequency: the correction's propagation taken out at the microphone's distance and put
    // back at each frequency, and its frequency dependence as a power of jω.
    let r_mic = x.norm();
    let deltas: Vec<c64> = (0..n)
        .map(|k| {
            let o = data.omega[k];
            let d = owns[k] - sources.transfer(k, o, mic, air);
            d * c64::new(
                (o * r_mic / air.sound_speed).cos(),
                (o * r_mic / air.sound_speed).sin(),
            )
        })
        .collect();
    // The compact sources plus the corrections of the modes from `lowest` to 6 kHz, each
    // `Δ_k` shaped in frequency by `shape(k, ω)`, the whole by `whole(f)`.
    let corrected = |fi: usize,
                     lowest: f64,
                     shape: &dyn Fn(usize, f64) -> c64,
                     whole: &dyn Fn(f64) -> c64|
     -> c64 {
        let f = data.freqs[fi];
        let w = TAU * f;
        let k_air = w / air.sound_speed;
        let prop = c64::new((k_air * r_mic).cos(), -(k_air * r_mic).sin());
        let correction: c64 = (0..n)
            .filter(|&k| data.omega[k] >= TAU * lowest && data.omega[k] <= TAU * 6000.0)
            .map(|k| shape(k, w) * prop * velocity(k, f))
            .sum();
        compact(fi, false) + whole(f) * correction
    };
    let flat = |_: f64| c64::new(1.0, 0.0);
    for lowest in [0.0, 800.0, 1500.0] {
        for power in [0i32, 1, 2] {
            // d = (jω)^p (C + jωD), C + jω_k D = Δ/(jω_k)^p.
            let shaped = |k: usize, w: f64| {
                let o = data.omega[k];
                let target = deltas[k] / c64::new(0.0, o).powi(power);
                let (cc, dd) = (target.re, target.im / o);
                c64::new(0.0, w).powi(power) * c64::new(cc, w * dd)
            };
            let label = format!("compact + own (jω)^{power}, above {lowest:.0}:");
            println!(
                "{label:>30}|{}",
                per_band(&|fi| corrected(fi, lowest, &shaped, &flat))
            );
        }
    }
    // The flat correction through a second-order high-pass (Butterworth) at the lowest
    // corrected mode's frequency, so that it does not leak below the modes it corrects.
    for lowest in [800.0, 1000.0, 1300.0] {
        let high_pass = |f: f64| {
            let s = c64::new(0.0, f / lowest);
            s * s / (s * s + s * std::f64::consts::SQRT_2 + 1.0)
        };
        let label = format!("compact + own, high-passed at {lowest:.0}:");
        println!(
            "{label:>30}|{}",
            per_band(&|fi| corrected(fi, lowest, &|k, _| deltas[k], &high_pass))
        );
    }
    let header: String = bands.iter().map(|c| format!(" {c:4.0}")).collect();
    println!("{:>30}|{header}", "band (Hz)");
}

/// Each face's first moment of its outward normal velocity (m³/s per unit modal velocity)
/// about its source's centre: the skin's front face about `centres[0]`, the walls' outer
/// faces about `centres[1]`, faces told apart as `volume_velocities` does.
fn first_moments(
    grid: &Grid,
    velocity: &dyn Fn(usize) -> Vector3<f64>,
    centres: [Vector3<f64>; 2],
) -> [Vector3<f64>; 2] {
    let mut moments = [Vector3::zeros(); 2];
    for t in grid.triangles() {
        let v: Vector3<f64> = t.nodes.iter().map(|&n| velocity(n)).sum::<Vector3<f64>>() / 3.0;
        let flux = v.dot(&t.normal) * t.area;
        let skin = t.normal.z.abs() > 0.9 && t.centroid.z.abs() < 1e-4;
        if skin {
            moments[0] += (t.centroid - centres[0]) * (flux * t.normal.z.signum());
        } else {
            let radial = Vector3::new(t.centroid.x, t.centroid.y, 0.0);
            moments[1] += (t.centroid - centres[1]) * (flux * t.normal.dot(&radial).signum());
        }
    }
    moments
}
