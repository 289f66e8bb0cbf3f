//! Subcommands of the `erhu` binary.

mod export;
mod figures;
mod modes;
mod play;
mod radiate;
mod reduce;
mod render;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "erhu",
    version,
    about = "A physically modelled erhu: FEM modes, reduction and rendering"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Eigenmodes of the full coupled instrument (the paper's figs. 10-11).
    Modes(modes::Args),
    /// Reduce the model to the modal asset the real-time engine runs on.
    Reduce(reduce::Args),
    /// Write K, M and C in Matrix Market format with a DOF map.
    Export(export::Args),
    /// Render one bowed note to WAV (and a probe CSV).
    Render(Box<render::Args>),
    /// Play Standard MIDI Files through the plugin's player to WAV, headless.
    Play(Box<play::Args>),
    /// The radiated sound: bridge force to microphone pressure by the BEM (CSV and PNG).
    Radiate(radiate::Args),
    /// Regenerate the paper's figures as PNG, with the measured numbers in results.md.
    Figures(figures::Args),
}

/// Mesh density flag.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum MeshArg {
    Paper,
    Coarse,
}

impl From<MeshArg> for erhu::model::MeshSize {
    fn from(m: MeshArg) -> Self {
        match m {
            MeshArg::Paper => Self::Paper,
            MeshArg::Coarse => Self::Coarse,
        }
    }
}

/// How the body in air's modes are found, flag.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum AirModelArg {
    /// Each mode with the air's load at its own frequency.
    Real,
    /// The air's resonances as states of their own, coupled to the modes.
    States,
}

impl From<AirModelArg> for erhu::modal::air_body::AirModel {
    fn from(m: AirModelArg) -> Self {
        match m {
            AirModelArg::Real => Self::RealModes,
            AirModelArg::States => Self::States,
        }
    }
}

/// The instrument a command works on: the design in `path` over the paper's erhu, or the
/// paper's erhu itself, meshed at `mesh`.
pub fn design_model(
    path: Option<&std::path::Path>,
    mesh: erhu::model::MeshSize,
) -> anyhow::Result<erhu::model::ErhuModel> {
    let Some(path) = path else {
        return Ok(erhu::model::ErhuModel::paper(mesh));
    };
    let design = erhu::model::design::Design::load(path).map_err(anyhow::Error::msg)?;
    eprintln!("{}", design.summary());
    design
        .model(mesh)
        .map_err(|e| anyhow::anyhow!("the design {}: {e}", path.display()))
}

/// Reduces `model` to a modal asset with the air (as `erhu reduce` does by default), its
/// stages on a progress bar.
pub fn reduce_with_progress(
    model: &erhu::model::ErhuModel,
    opts: &erhu::modal::reduce::ReduceOptions,
) -> anyhow::Result<erhu::modal::asset::ValidAsset> {
    use erhu::modal::reduce::Stage;
    let bar = progress_bar(0, "modes");
    let asset = erhu::modal::reduce::reduce(model, opts, &mut |stage, found, total| {
        bar.set_message(match stage {
            Stage::BodyModes => "body modes",
            Stage::FullModes => "full modes",
            Stage::AirOperator => "air's operator",
            Stage::AirSweep => "air's load",
            Stage::AirFields => "radiated fields",
        });
        if let Some(t) = total {
            bar.set_length(t as u64);
        }
        bar.set_position(found as u64);
    })?;
    bar.finish_and_clear();
    Ok(asset)
}

/// Coupling flag.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CouplingArg {
    /// Tied DOFs merged: the smaller, positive-definite system.
    Eliminated,
    /// Lagrange multipliers, as eq. 13.
    Lagrange,
}

impl From<CouplingArg> for erhu::fem::Coupling {
    fn from(c: CouplingArg) -> Self {
        match c {
            CouplingArg::Eliminated => Self::Eliminated,
            CouplingArg::Lagrange => Self::Lagrange,
        }
    }
}

/// Damping preset flag.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum DampingArg {
    /// Per-part loss factors: strings 4e-4, wood 0.01, skin 0.04, nut 0.05.
    Default,
    /// The paper's C = 1e-4 K.
    Paper,
}

impl From<DampingArg> for erhu::modal::preset::DampingPreset {
    fn from(d: DampingArg) -> Self {
        match d {
            DampingArg::Default => Self::Default,
            DampingArg::Paper => Self::Paper,
        }
    }
}

/// A progress bar of `len` steps counted in `unit` ("modes", "frequencies"), on stderr.
pub fn progress_bar(len: u64, unit: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{msg:>12}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed}}"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

/// `path` with `suffix` after its whole name: `out.wav` to `out.wav.partial`.
pub fn beside(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Writes via a temporary file renamed into place; on failure nothing is left behind.
pub fn write_atomic<T>(
    path: &Path,
    f: impl FnOnce(&Path) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let tmp = beside(path, ".partial");
    let written = f(&tmp).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })?;
    Ok(written)
}

/// Highest frequency any flag takes (Hz): twice the 20 kHz the reduction keeps.
pub const MAX_HZ: f64 = 40_000.0;

/// Parses a positive frequency up to [`MAX_HZ`].
pub fn positive_hz(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= MAX_HZ {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` must be a frequency above 0 and at most {MAX_HZ} Hz"
        ))
    }
}

pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Modes(a) => modes::run(a),
        Command::Reduce(a) => reduce::run(a),
        Command::Export(a) => export::run(a),
        Command::Render(a) => render::run(*a),
        Command::Play(a) => play::run(*a),
        Command::Radiate(a) => radiate::run(a),
        Command::Figures(a) => figures::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
