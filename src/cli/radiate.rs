//! `erhu radiate`: the bridge-force-to-pressure transfer from the BEM, as CSV and PNG.

use super::DampingArg;
use super::MeshArg;
use anyhow::Context;
use erhu::acoustics::Air;
use erhu::figures::radiation::{db, transfer_png};
use erhu::figures::write_atomic;
use erhu::modal::air::AirGrid;
use erhu::modal::air_body::AirOptions;
use erhu::modal::asset::{ModalAsset, ValidAsset};
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::ErhuModel;
use erhu::model::MeshSize;
use erhu::offline::radiate::{
    RadiateOptions, TransferRow, log_frequencies, radiate, realtime_transfer,
};
use std::fmt::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Mesh density.
    #[arg(long, value_enum, default_value = "paper")]
    mesh: MeshArg,
    /// Frequency range LO:HI (Hz).
    #[arg(long, default_value = "100:5000", value_parser = freq_range, allow_hyphen_values = true)]
    freq_range: (f64, f64),
    /// Number of log-spaced frequencies.
    #[arg(long, default_value = "120", value_parser = clap::value_parser!(u32).range(2..=5000))]
    points: u32,
    /// A microphone at X,Y,Z (m; z out of the skin toward the listener). Repeat for more.
    #[arg(long = "mic", value_parser = point, allow_hyphen_values = true)]
    mics: Vec<[f64; 3]>,
    /// Solve the air on a mesh of its own with elements of this size (mm), the structure's
    /// motion interpolated onto it, instead of on the structure's shells (the default: finer
    /// and slower; the skin's bending waves above about 2.5 kHz need its resolution).
    #[arg(long, value_parser = air_size)]
    air_size: Option<f64>,
    /// Damping preset of the body's modes.
    #[arg(long, value_enum, default_value = "default")]
    damping: DampingArg,
    /// The real-time model to set beside the BEM: a modal asset with the air of the same
    /// mesh (default: the built-in one for the paper mesh; for the coarse mesh one is
    /// reduced on the fly, about a minute).
    #[arg(long)]
    asset: Option<PathBuf>,
    /// Directory for transfer.csv and transfer.png (created if missing).
    #[arg(long)]
    out: PathBuf,
}

fn freq_range(s: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}` is not LO:HI"))?;
    let parse = |v: &str| -> Result<f64, String> {
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("`{v}` is not a number"))?;
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(format!("`{v}` must be a positive frequency in Hz"))
        }
    };
    let (lo, hi) = (parse(lo)?, parse(hi)?);
    if hi <= lo {
        return Err(format!(
            "the range {lo}:{hi} Hz is out of order: LO must be below HI"
        ));
    }
    if hi > 20_000.0 {
        return Err(format!(
            "{hi} Hz is above the audible range the model is built for (20 kHz)"
        ));
    }
    Ok((lo, hi))
}

/// The mesh the air is solved on, from `--air-size` (mm): the structure's shells without it.
pub fn air_grid(air_size_mm: Option<f64>) -> AirGrid {
    match air_size_mm {
        None => AirGrid::Structural,
        Some(mm) => AirGrid::Own { size: mm * 1e-3 },
    }
}

pub fn air_size(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if (2.0..=40.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` mm is outside 2..40 mm (the BEM needs about six elements a wavelength)"
        ))
    }
}

fn point(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<&str> = s.split(',').collect();
    if v.len() != 3 {
        return Err(format!("`{s}` is not X,Y,Z"));
    }
    let mut p = [0.0; 3];
    for (c, t) in p.iter_mut().zip(v) {
        let x: f64 = t
            .trim()
            .parse()
            .map_err(|_| format!("`{t}` is not a number"))?;
        *c = x;
        if !x.is_finite() || x.abs() > 100.0 {
            return Err(format!(
                "`{t}` m is not a position within 100 m of the instrument"
            ));
        }
    }
    Ok(p)
}

fn csv(rows: &[TransferRow], mics: &[[f64; 3]]) -> String {
    let mut s = String::from("freq_hz");
    for i in 0..mics.len() {
        let _ = write!(
            s,
            ",mic{i}_coupled_db,mic{i}_coupled_phase_deg,mic{i}_in_vacuo_db,mic{i}_in_vacuo_phase_deg,mic{i}_realtime_db,mic{i}_realtime_phase_deg"
        );
    }
    s.push_str(",receiver_coupled_db,receiver_in_vacuo_db\n");
    for r in rows {
        let _ = write!(s, "{:.4}", r.frequency);
        for ((c, v), t) in r.coupled.iter().zip(&r.in_vacuo).zip(&r.realtime) {
            let _ = write!(
                s,
                ",{:.4},{:.2},{:.4},{:.2},{:.4},{:.2}",
                db(*c),
                c.arg().to_degrees(),
                db(*v),
                v.arg().to_degrees(),
                db(*t),
                t.arg().to_degrees()
            );
        }
        let _ = writeln!(
            s,
            ",{:.4},{:.4}",
            db(r.receiver_coupled),
            db(r.receiver_in_vacuo)
        );
    }
    s
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = ErhuModel::paper(a.mesh.into());
    let mics = if a.mics.is_empty() {
        // The paper's fig. 20(c): 1 m in front of the skin.
        vec![[0.0, 0.0, 1.0]]
    } else {
        a.mics.clone()
    };
    let (lo, hi) = a.freq_range;
    let opts = RadiateOptions {
        frequencies: log_frequencies(lo, hi, a.points as usize)?,
        microphones: mics.clone(),
        max_mode_hz: 2.0 * hi,
        damping: a.damping.into(),
        air: Air::default(),
        grid: air_grid(a.air_size),
    };
    erhu::offline::radiate::check_microphones(&model, &mics)?;
    let asset = realtime_asset(&a, a.mesh.into())?;
    let heard = erhu::engine::microphone::Microphones::new(asset.air()?, 48_000.0);
    for (i, &mic) in mics.iter().enumerate() {
        heard
            .check(mic)
            .with_context(|| format!("microphone {i} for the real-time model"))?;
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let bar = super::progress_bar(opts.frequencies.len() as u64, "frequencies");
    bar.set_message("BEM");
    let start = std::time::Instant::now();
    let mut rows = radiate(&model, &opts, &mut |done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    for r in &mut rows {
        r.realtime = realtime_transfer(&asset, r.frequency, &mics)?;
    }
    let png = transfer_png(
        &rows,
        0,
        &format!(
            "bridge force to pressure at ({:.2}, {:.2}, {:.2}) m",
            mics[0][0], mics[0][1], mics[0][2]
        ),
    )?;
    write_atomic(&a.out.join("transfer.csv"), csv(&rows, &mics).as_bytes())?;
    write_atomic(&a.out.join("transfer.png"), &png)?;
    eprintln!(
        "wrote {}/transfer.csv and transfer.png: {} frequencies, {} microphone(s) ({:.1} s)",
        a.out.display(),
        rows.len(),
        mics.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The asset whose real-time law is set beside the BEM: `--asset`, the built-in one, or (for
/// the coarse mesh) one reduced now; its mesh must be the BEM's.
fn realtime_asset(a: &Args, mesh: MeshSize) -> anyhow::Result<ValidAsset> {
    let asset = match (&a.asset, mesh) {
        (Some(p), _) => ModalAsset::load(p).with_context(|| format!("loading {}", p.display()))?,
        (None, MeshSize::Paper) => ModalAsset::embedded(),
        (None, MeshSize::Coarse) => {
            let bar = super::progress_bar(1, "stages");
            bar.set_message("reducing the coarse body for the real-time column");
            let asset = reduce(
                &ErhuModel::paper(MeshSize::Coarse),
                &ReduceOptions {
                    max_freq_hz: 20_000.0,
                    validation_freq_hz: 500.0,
                    air: Some(AirOptions::default()),
                },
                &mut |_, _, _| bar.tick(),
            )?;
            bar.finish_and_clear();
            asset
        }
    };
    anyhow::ensure!(
        asset.mesh == mesh,
        "the asset is of the {:?} mesh, the BEM of the {mesh:?} one: give --mesh or --asset to match",
        asset.mesh
    );
    asset.air()?;
    Ok(asset)
}
