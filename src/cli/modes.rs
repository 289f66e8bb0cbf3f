//! `erhu modes`: the full coupled system's eigenmodes.

use super::{CouplingArg, DampingArg, MeshArg, positive_hz};
use erhu::acoustics::Air;
use erhu::modal::air::{AirSweep, BodyInAir, SweepCache, air_modes};
use erhu::modal::air_body::AirModel;
use erhu::modal::air_states::{air_resonances, air_states, poles_of};
use erhu::modal::lanczos::EigenOptions;
use erhu::modal::preset::DampingPreset;
use erhu::modal::report::{ModeReport, solve_full_with, tabulate, tabulate_in_air};
use erhu::model::ErhuModel;
use std::f64::consts::TAU;
use std::io::Write;

#[derive(clap::Args)]
pub struct Args {
    /// Mesh density.
    #[arg(long, value_enum, default_value = "paper")]
    mesh: MeshArg,
    /// A design (JSON) over the paper's erhu: its dimensions and materials.
    #[arg(long, value_name = "FILE.json")]
    design: Option<std::path::PathBuf>,
    /// Highest frequency to report (Hz).
    #[arg(long, default_value = "2000", value_parser = positive_hz, allow_hyphen_values = true)]
    max_freq: f64,
    /// How the beam-shell ties are imposed.
    #[arg(long, value_enum, default_value = "eliminated")]
    coupling: CouplingArg,
    /// Damping preset used for the reported damping ratios.
    #[arg(long, value_enum, default_value = "default")]
    damping: DampingArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// The modes in air: the air's load from the BEM over the band (a progress bar), each
    /// mode's share of energy in the air (`air` in `fractions`) and its radiation loss factor.
    #[arg(long)]
    air: bool,
    /// With `--air`: solve the air on a mesh of its own with elements of this size (mm)
    /// instead of on the structure's shells.
    #[arg(long, requires = "air", value_parser = super::radiate::air_size)]
    air_size: Option<f64>,
    /// With `--air`: how the modes in air are found, `states` (the air's resonances as states
    /// of their own, coupled to the modes; the air-led modes appear with `air` dominant) or
    /// `real` (each with the air's load at its own frequency).
    #[arg(long, requires = "air", value_enum, default_value = "states")]
    air_model: super::AirModelArg,
    /// Print solver statistics (DOFs, modes, wall time, residuals) to stderr.
    #[arg(long)]
    stats: bool,
    /// Relative residual ‖Kx - λMx‖ / (‖Kx‖ + |λ|‖Mx‖) each mode must reach (or its
    /// rounding floor, where that is higher).
    #[arg(long, default_value_t = EigenOptions::default().tolerance, value_parser = tolerance)]
    tol: f64,
}

fn tolerance(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(format!("`{s}` must be a relative residual between 0 and 1"))
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = super::design_model(a.design.as_deref(), a.mesh.into())?;
    let start = std::time::Instant::now();
    let opts = EigenOptions {
        tolerance: a.tol,
        par: faer::Par::rayon(0),
        ..Default::default()
    };
    // In air, the modes a little above the band too: they carry some of its load.
    let solve_to = if a.air { 1.25 * a.max_freq } else { a.max_freq };
    let (system, modes) =
        solve_full_with(&model, a.coupling.into(), solve_to, &opts, &mut |_, _| {})?;
    let seconds = start.elapsed().as_secs_f64();
    if a.stats {
        let mut r = modes.residuals.clone();
        r.sort_by(f64::total_cmp);
        let stats = serde_json::json!({
            "dofs": system.dofs.n_total(),
            "modes": modes.len(),
            "seconds": seconds,
            "max_residual": r.last().copied().unwrap_or(0.0),
            "median_residual": r.get(r.len() / 2).copied().unwrap_or(0.0),
            "tolerance": a.tol,
        });
        eprintln!("{stats}");
    }
    let damping: DampingPreset = a.damping.into();
    let report: Vec<ModeReport> = if a.air {
        in_air(
            &model,
            &system,
            &modes,
            damping,
            a.max_freq,
            a.air_size,
            a.air_model.into(),
        )?
    } else {
        tabulate(&modes, &damping.damping_of(&model.materials))
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if a.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "{:>5} {:>11} {:>10}  {:<13} {:>6} {:>6} {:>10}",
            "index", "freq_hz", "damping", "dominant", "share", "air", "eta_rad"
        )?;
        for m in &report {
            let air = m
                .fractions
                .get("air")
                .map_or("-".to_string(), |v| format!("{:.1}%", 100.0 * v));
            let eta = m
                .radiation_loss_factor
                .map_or("-".to_string(), |v| format!("{v:.2e}"));
            writeln!(
                out,
                "{:>5} {:>11.3} {:>10.2e}  {:<13} {:>5.1}% {:>6} {:>10}",
                m.index,
                m.freq_hz,
                m.damping_ratio,
                m.dominant,
                100.0 * m.fractions[&m.dominant],
                air,
                eta
            )?;
        }
    }
    Ok(())
}

/// The modes in air up to `max_freq`, from the BEM's load sampled every 2% over the band.
fn in_air(
    model: &ErhuModel,
    system: &erhu::fem::System,
    modes: &erhu::modal::analysis::Modes,
    damping: DampingPreset,
    max_freq: f64,
    air_size: Option<f64>,
    model_of_air: AirModel,
) -> anyhow::Result<Vec<ModeReport>> {
    let grid = super::radiate::air_grid(air_size);
    let d = damping.damping_of(&model.materials);
    let body = BodyInAir::from_modes(model, system, modes, &d, Air::default(), grid)?;
    let lowest = modes.frequencies_hz().first().copied().unwrap_or(max_freq);
    let lo = (0.8 * lowest).clamp(20.0, 0.5 * max_freq);
    let hi = 1.1 * max_freq;
    let count = ((hi / lo).ln() / 1.02f64.ln()).ceil() as usize + 1;
    let bar = super::progress_bar(count as u64, "frequencies");
    bar.set_message("air (BEM)");
    let mut cache = SweepCache::default();
    let sweep = AirSweep::new_unless(
        &body,
        lo,
        hi,
        count,
        &mut |done, _| bar.set_position(done as u64),
        &|| false,
        &mut cache,
    )?;
    bar.finish_and_clear();
    let found = match model_of_air {
        AirModel::RealModes => air_modes(&body, &sweep)?,
        AirModel::States => {
            let operator = cache
                .band_operator()
                .ok_or_else(|| anyhow::anyhow!("the sweep kept no operator"))?;
            let air = Air::default();
            let resonances = air_resonances(operator, air.wavenumber(lo))?;
            let states = air_states(&body, &sweep, &resonances)?;
            let poles = poles_of(&resonances, air.sound_speed);
            let listed: Vec<String> = poles
                .iter()
                .map(|p| format!("{:.0} Hz (Q {:.0})", p.omega / TAU, p.omega / p.width))
                .collect();
            eprintln!(
                "the air's resonances: {}; {} air coordinates on {} modes",
                listed.join(", "),
                states.load.coordinates.len(),
                states.coupled.len()
            );
            states.modes
        }
    };
    Ok(tabulate_in_air(system, modes, &d, &found, max_freq))
}
