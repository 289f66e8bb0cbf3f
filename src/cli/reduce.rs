//! `erhu reduce`: writes the modal asset the engine runs on.

use super::{AirModelArg, MeshArg, positive_hz};
use anyhow::Context;
use erhu::modal::air_body::AirOptions;
use erhu::modal::reduce::ReduceOptions;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Mesh density.
    #[arg(long, value_enum, default_value = "paper")]
    mesh: MeshArg,
    /// Keep body modes up to this frequency (Hz).
    #[arg(long, default_value = "20000", value_parser = positive_hz, allow_hyphen_values = true)]
    max_freq: f64,
    /// Store the full instrument's modes up to this frequency (Hz), for validation.
    #[arg(long, default_value = "5000", value_parser = positive_hz, allow_hyphen_values = true)]
    validation_freq: f64,
    /// Leave the air out (an asset for the in-vacuo body only, built in a fraction of the time).
    #[arg(long)]
    no_air: bool,
    /// How the body in air's modes are found: `states` (the air's resonances as states of
    /// their own, coupled to the modes; the static compliance kept) or `real` (each mode with
    /// the air's load at its own frequency).
    #[arg(long, value_enum, default_value = "states")]
    air_model: AirModelArg,
    /// A design (JSON) over the paper's erhu: its dimensions and materials.
    #[arg(long, value_name = "FILE.json")]
    design: Option<PathBuf>,
    /// Where to write the asset.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = super::design_model(a.design.as_deref(), a.mesh.into())?;
    let start = std::time::Instant::now();
    let asset = super::reduce_with_progress(
        &model,
        &ReduceOptions {
            max_freq_hz: a.max_freq,
            validation_freq_hz: a.validation_freq,
            air: (!a.no_air).then(|| AirOptions {
                model: a.air_model.into(),
                ..AirOptions::default()
            }),
        },
    )?;
    asset
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    // The body in air has modes of its own (the air's, coupled to the shells): say both.
    let in_air = asset
        .air()
        .map(|air| format!(" ({} in air)", air.body.omega.len()))
        .unwrap_or_default();
    eprintln!(
        "wrote {}: {} body modes below {} Hz{in_air}, {} full modes below {} Hz ({:.1} s)",
        a.out.display(),
        asset.body.omega.len(),
        a.max_freq,
        asset.full_modes.len(),
        a.validation_freq,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
