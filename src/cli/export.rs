//! `erhu export`: K, M and C in Matrix Market format with a DOF map.

use super::{CouplingArg, MeshArg};
use anyhow::Context;
use erhu::fem::export::{write_dof_map, write_matrix_market};
use erhu::fem::{Sparse, assemble};
use erhu::modal::preset::PAPER_STIFFNESS_DAMPING;
use erhu::model::ErhuModel;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Mesh density.
    #[arg(long, value_enum, default_value = "paper")]
    mesh: MeshArg,
    /// How the beam-shell ties are imposed.
    #[arg(long, value_enum, default_value = "eliminated")]
    coupling: CouplingArg,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
}

fn write(
    path: &Path,
    f: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    // Write beside the target and rename, so an interrupted export leaves no half file.
    let tmp = path.with_extension("partial");
    let file =
        fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    let mut w = BufWriter::new(file);
    let result = f(&mut w).and_then(|_| std::io::Write::flush(&mut w));
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    fs::rename(&tmp, path).with_context(|| format!("cannot move {} into place", path.display()))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = ErhuModel::paper(a.mesh.into());
    let system = assemble(&model.mesh, a.coupling.into())?;
    fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let note = format!(
        "erhu {} mesh, {:?} coupling, SI units (N/m, kg)\nDOF map: dofs.csv",
        model.size_name(),
        system.dofs.coupling
    );
    write(&a.out.join("K.mtx"), |w| {
        write_matrix_market(w, &system.stiffness, &format!("stiffness K\n{note}"))
    })?;
    write(&a.out.join("M.mtx"), |w| {
        write_matrix_market(w, &system.mass, &format!("mass M\n{note}"))
    })?;
    let c = paper_damping(&system.stiffness);
    write(&a.out.join("C.mtx"), |w| {
        write_matrix_market(
            w,
            &c,
            &format!("damping C = {PAPER_STIFFNESS_DAMPING:e} K (the paper's preset)\n{note}"),
        )
    })?;
    write(&a.out.join("dofs.csv"), |w| {
        write_dof_map(w, &model.mesh, &system)
    })?;
    eprintln!(
        "wrote K, M, C ({} equations, {} nonzeros) and dofs.csv to {}",
        system.dofs.n_total(),
        system.stiffness.compute_nnz(),
        a.out.display()
    );
    Ok(())
}

/// The paper's `C = β K` on K's pattern; multiplier rows carry no damping.
fn paper_damping(k: &Sparse) -> Sparse {
    let mut c = k.clone();
    for v in c.val_mut() {
        *v *= PAPER_STIFFNESS_DAMPING;
    }
    c
}
