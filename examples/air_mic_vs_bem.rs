//! The engine's microphone law (the compact sources, `modal::compact`) against the coupled
//! BEM, per third-octave band, on the coarse body, at microphones 1 m away in front, at 45°,
//! behind and beside the box: the measurement that says how far the radiation law is from the
//! frequency-domain solution.
//!
//! Beside the law as the engine runs it, the same sources as older assets hear them:
//! without the skin's and the back's shadows (version 5) and without the faces' dipoles
//! (version 4), their modes each damped alone as those assets' were.
//!
//! Last, a law the engine does not run: each mode heard through its own field as the asset
//! holds it (`AirBody::fields`; with the states the decaying mode's at its complex
//! frequency, so the modes each damped alone, as their decaying modes are), a complex gain
//! held at every frequency with the propagation delay put back, alone and crossed over
//! (Linkwitz-Riley, fourth order) from the compact sources below `f_c`. Measured with the
//! states (5 microphones × 16 bands): the compact sources leave 19 of the 80 outside 2 dB
//! with the damping between modes (18 with each mode damped alone: the tube-skin pair's band
//! at 508 Hz falls from -1.0..-1.4 dB to -2.1..-2.5, the compact sources' own deficit there,
//! and the tube's second resonance at 1.6 kHz rises from -2.2..-4.5 to -0.1..-2.0), the
//! worst +7.7 dB (beside, 5 kHz) and -6.3 dB (45°, 3.2 kHz); the held fields crossed over
//! at 1 kHz, 12 of 80, the worst +6.0 dB (beside, 3.2 kHz), every band to 1.6 kHz within
//! 1.2 dB but one (+5.0 dB behind at 1 kHz). The fields alone are 10-27 dB loud below 400 Hz
//! (a field held from one frequency misses the front and the back cancelling) and loud above
//! 2 kHz, where the tube-skin pair at 1680 and 1820 Hz (the tube's second resonance, Q 8.5,
//! shared by two modes) keep their resonant fields far above their frequency: at 3.2 kHz
//! each alone is 1.2-2.2 times the whole true field, which their fields, taken at 1680 and
//! 1820 Hz, no longer cancel (held fields scaled as `(ω/ω_k)^α` from each mode, tried and
//! not printed, are louder still: α 0.5 up to +8 dB, α 1 +12.5). With the real modes the
//! held fields are 6-10 dB loud above 2 kHz. The engine would need two gains a mode a
//! microphone (`a q̇ + b ω q`) and each mode's field evaluated again as a microphone moves.
//! `cargo run --release --example air_mic_vs_bem [-- real]` (the body in air as the asset
//! builds it, with the air as states of its own; `real`: the real modes in air,
//! `AirModel::RealModes`).

use erhu::acoustics::Air;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::{AirModel, AirOptions};
use erhu::modal::asset::ModalAsset;
use erhu::modal::multipole::Scratch;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use erhu::offline::radiate::{RadiateOptions, TransferRow, radiate, realtime_transfer};
use faer::c64;
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2, TAU};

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
            model: if std::env::args().any(|a| a == "real") {
                AirModel::RealModes
            } else {
                AirModel::States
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
            air.cross_damping.clear();
            if version < 5 {
                air.sources.skin_moment.clear();
                air.sources.walls_moment.clear();
            }
        }
        ModalAsset::from_bytes(&a.to_bytes()).expect("an older asset")
    };
    let (unshadowed, monopoles) = (older(5), older(4));
    let alone = {
        let mut a = asset.clone().into_inner();
        if let Some(air) = a.air.as_mut() {
            air.cross_damping.clear();
        }
        ModalAsset::from_bytes(&a.to_bytes()).expect("the asset without its terms")
    };
    let laws = [
        ("the engine's law: dipoles and shadows", &asset),
        ("the same with each mode damped alone (version 6)", &alone),
        ("without the shadows (version 5)", &unshadowed),
        ("monopoles alone (version 4)", &monopoles),
    ];
    for (name, asset) in laws {
        table(name, &mics, &bands, per_band, &rows, &mut |m, row| {
            realtime_transfer(asset, row.frequency, &[mics[m]]).unwrap()[0]
        });
    }
    // A mode's field is its decaying mode's, which pairs with the modes each damped alone.
    held_fields(&alone, &mics, &bands, per_band, &rows);
}

/// Each mode's own held field against the coupled BEM, alone and crossed over from the
/// compact sources, and how many bands each leaves outside 2 dB.
fn held_fields(
    asset: &erhu::modal::asset::ValidAsset,
    mics: &[[f64; 3]],
    bands: &[f64],
    per_band: usize,
    rows: &[TransferRow],
) {
    let air = asset.air().expect("the asset's air");
    let medium = Air {
        density: air.density,
        sound_speed: air.sound_speed,
    };
    let body = &air.body;
    let bridge = asset.point("inner_bridge").expect("the inner bridge");
    let force: Vec<f64> = (0..body.omega.len())
        .map(|k| body.points[bridge].shapes[k][2])
        .collect();
    let mut scratch = Scratch::default();
    // Each microphone's distance from the fields' centre and each mode's held field there.
    let heard: Vec<(f64, Vec<c64>)> = mics
        .iter()
        .map(|mic| {
            let relative: [f64; 3] = std::array::from_fn(|i| mic[i] - air.centre[i]);
            let r = relative.iter().map(|x| x * x).sum::<f64>().sqrt();
            let held = air
                .fields
                .iter()
                .map(|f| f.delayed(air.radius, relative, &mut scratch))
                .collect();
            (r, held)
        })
        .collect();
    // (name, crossover in Hz: 0 the fields alone)
    let laws = [
        ("each mode's held field", 0.0),
        ("crossed over at 700 Hz to the held fields", 700.0),
        ("crossed over at 1 kHz to the held fields", 1000.0),
    ];
    for (name, crossover) in laws {
        table(name, mics, bands, per_band, rows, &mut |m, row| {
            let (r, held) = &heard[m];
            let w = TAU * row.frequency;
            let jw = c64::new(0.0, w);
            let delay = c64::new(0.0, -w * r / medium.sound_speed).exp();
            let (mut compact, mut fields) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
            let velocities = air.velocities(w, &force);
            for (k, &field) in held.iter().enumerate() {
                let v = velocities[k];
                let law = air.sources.transfer(k, w, mics[m], medium) * v;
                compact += law;
                // Modes with no field of their own (silent, or above the band's operator)
                // are heard through the compact sources.
                fields += if air.fields[k].degree > 0 {
                    field * delay * v
                } else {
                    law
                };
            }
            if crossover == 0.0 {
                fields
            } else {
                let s = jw / (TAU * crossover);
                let butterworth = c64::new(1.0, 0.0) + s * SQRT_2 + s * s;
                let low = (butterworth * butterworth).inv();
                low * compact + s * s * s * s * low * fields
            }
        });
    }
}

/// One law's table against the coupled BEM: each microphone's power per band in dB over the
/// BEM's (`law` gives the pressure at microphone `m` for a row's frequency), and how many
/// bands are outside 2 dB.
fn table(
    name: &str,
    mics: &[[f64; 3]],
    bands: &[f64],
    per_band: usize,
    rows: &[TransferRow],
    law: &mut dyn FnMut(usize, &TransferRow) -> c64,
) {
    let header: String = bands.iter().map(|c| format!(" {c:5.0}")).collect();
    println!("{name}, dB against the coupled BEM");
    println!("{:>22} |{header}", "band (Hz)");
    let mut outside = 0;
    for (m, mic) in mics.iter().enumerate() {
        let mut line = String::new();
        for b in 0..bands.len() {
            let (mut exact, mut modal) = (0.0, 0.0);
            for row in &rows[per_band * b..per_band * (b + 1)] {
                exact += row.coupled[m].norm_sqr();
                modal += law(m, row).norm_sqr();
            }
            let db = 10.0 * (modal / exact).log10();
            if db.abs() > 2.0 {
                outside += 1;
            }
            line.push_str(&format!(" {db:+5.1}"));
        }
        println!("{:>22} |{line}", format!("{mic:?}"));
    }
    println!(
        "{outside} of {} bands outside 2 dB",
        mics.len() * bands.len()
    );
}
