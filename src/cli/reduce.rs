//! `erhu reduce`: writes the modal asset the engine runs on.

use super::{MeshArg, positive_hz};
use anyhow::Context;
use erhu::modal::air_body::AirOptions;
use erhu::modal::reduce::{ReduceOptions, Stage, reduce};
use erhu::model::ErhuModel;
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
    /// Where to write the asset.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = ErhuModel::paper(a.mesh.into());
    let bar = super::progress_bar(0, "modes");
    let start = std::time::Instant::now();
    let asset = reduce(
        &model,
        &ReduceOptions {
            max_freq_hz: a.max_freq,
            validation_freq_hz: a.validation_freq,
            air: (!a.no_air).then(AirOptions::default),
        },
        &mut |stage, found, total| {
            bar.set_message(match stage {
                Stage::BodyModes => "body modes",
                Stage::FullModes => "full modes",
                Stage::AirSweep => "air's load",
                Stage::AirFields => "radiated fields",
            });
            if let Some(t) = total {
                bar.set_length(t as u64);
            }
            bar.set_position(found as u64);
        },
    )?;
    bar.finish_and_clear();
    asset
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    eprintln!(
        "wrote {}: {} body modes below {} Hz, {} full modes below {} Hz ({:.1} s)",
        a.out.display(),
        asset.body.omega.len(),
        a.max_freq,
        asset.full_modes.len(),
        a.validation_freq,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
