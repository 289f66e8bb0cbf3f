//! `erhu modes`: the full coupled system's eigenmodes.

use super::{CouplingArg, DampingArg, MeshArg, positive_hz};
use erhu::modal::lanczos::EigenOptions;
use erhu::modal::preset::DampingPreset;
use erhu::modal::report::{ModeReport, solve_full_with, tabulate};
use erhu::model::ErhuModel;
use std::io::Write;

#[derive(clap::Args)]
pub struct Args {
    /// Mesh density.
    #[arg(long, value_enum, default_value = "paper")]
    mesh: MeshArg,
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
    let model = ErhuModel::paper(a.mesh.into());
    let start = std::time::Instant::now();
    let opts = EigenOptions {
        tolerance: a.tol,
        par: faer::Par::rayon(0),
        ..Default::default()
    };
    let (system, modes) =
        solve_full_with(&model, a.coupling.into(), a.max_freq, &opts, &mut |_, _| {})?;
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
    let report: Vec<ModeReport> = tabulate(&modes, &damping.damping());
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if a.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "{:>5} {:>11} {:>10}  {:<13} {:>6}",
            "index", "freq_hz", "damping", "dominant", "share"
        )?;
        for m in &report {
            writeln!(
                out,
                "{:>5} {:>11.3} {:>10.2e}  {:<13} {:>5.1}%",
                m.index,
                m.freq_hz,
                m.damping_ratio,
                m.dominant,
                100.0 * m.fractions[&m.dominant]
            )?;
        }
    }
    Ok(())
}
