//! The engine's microphone law (the compact sources, `modal::compact`) against the coupled
//! BEM, per third-octave band, on the coarse body, at microphones 1 m away in front, at 45°,
//! behind and beside the box: the measurement that says how far the radiation law is from the
//! frequency-domain solution, with the faces' dipoles and (as a version-4 asset hears it)
//! without them.
//!
//! Then a diagnostic of the axis: near the tube's half wave the back's volume velocity is in
//! phase with the skin's and the two point sources, half a wavelength apart on the axis,
//! cancel there; the real box shadows each face's sound from the far side. The last tables
//! add to the skin and to the open back an axial dipole `a Q n̂` (n̂ the face's outward
//! normal, `a` a length: a face that radiates more to its own side) for a few `a`.
//! `cargo run --release --example air_mic_vs_bem`

use erhu::acoustics::Air;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::AirOptions;
use erhu::modal::asset::{ModalAsset, ValidAsset};
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::{RadiateOptions, radiate, realtime_transfer};
use faer::c64;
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
    let mut monopoles = asset.clone().into_inner();
    monopoles.format_version = 4;
    if let Some(air) = monopoles.air.as_mut() {
        air.sources.skin_moment.clear();
        air.sources.walls_moment.clear();
    }
    let monopoles = ModalAsset::from_bytes(&monopoles.to_bytes()).expect("a version-4 asset");
    let header: String = bands.iter().map(|c| format!(" {c:5.0}")).collect();
    let laws = [
        ("with the faces' dipoles".to_string(), &asset, None),
        ("monopoles alone".to_string(), &monopoles, None),
    ]
    .into_iter()
    .chain([0.01, 0.02, 0.03, 0.045].map(|a| {
        (
            format!("with the dipoles and an axial dipole of length a = {a} m"),
            &asset,
            Some(a),
        )
    }));
    for (name, asset, axial) in laws {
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
                    let extra = axial.map_or(c64::new(0.0, 0.0), |a| {
                        axial_dipoles(asset, row.frequency, mic, a)
                    });
                    modal += (law + extra).norm_sqr();
                }
                line.push_str(&format!(" {:+5.1}", 10.0 * (modal / exact).log10()));
            }
            println!("{:>22} |{line}", format!("{mic:?}"));
        }
    }
}

/// What an axial dipole `a Q n̂` on the skin and on the open back adds to the law's bridge
/// force to pressure at `mic` (`a` in m; the bridge driven as `realtime_transfer` drives it).
fn axial_dipoles(asset: &ValidAsset, frequency: f64, mic: [f64; 3], a: f64) -> c64 {
    let air = asset.air().expect("the body in air");
    let (body, s) = (&air.body, &air.sources);
    let bridge = asset.point("inner_bridge").expect("the bridge point");
    let w = std::f64::consts::TAU * frequency;
    let k = w / air.sound_speed;
    let [rs, _, rb] = s.distances(mic);
    // ρ/(4πr) e^{−jkr} (1/r + jk) times the dipole's projection on the way to the microphone.
    let dipole = |r: f64, along: f64| {
        c64::new((k * r).cos(), -(k * r).sin())
            * (air.density / (4.0 * std::f64::consts::PI * r))
            * c64::new(1.0 / r, k)
            * along
    };
    // The skin's outward normal is +z, the open back's −z.
    let skin = dipole(rs, a * (mic[2] - s.skin_centre[2]) / rs);
    let back = dipole(rb, -a * (mic[2] - s.back_centre[2]) / rb);
    let t = s.tube.at(w);
    (0..body.omega.len())
        .map(|mode| {
            let (o, z) = (body.omega[mode], body.damping_default[mode]);
            let v = c64::new(0.0, w) * body.points[bridge].shapes[mode][2]
                / c64::new(o * o - w * w, 2.0 * z * o * w);
            let (qs, qw) = (s.skin[mode], s.walls[mode]);
            c64::new(0.0, w) * (skin * qs - back * t * (qs + qw)) * v
        })
        .sum()
}
