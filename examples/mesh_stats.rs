//! Prints the size of both erhu meshes: nodes, elements and DOFs.
use erhu::fem::{Coupling, DofMap};
use erhu::model::{ErhuModel, MeshSize};

fn main() {
    for size in [MeshSize::Paper, MeshSize::Coarse] {
        let m = ErhuModel::paper(size);
        let dofs = DofMap::new(&m.mesh, Coupling::Eliminated);
        println!(
            "{size:?}: {} beam elements / {} beam nodes, {} shell elements / {} shell nodes, {} ties, {} DOFs",
            m.mesh.beams.len(),
            m.mesh.beam_node_count(),
            m.mesh.shells.len(),
            m.mesh.shell_node_count(),
            m.mesh.ties.len(),
            dofs.n_displacement
        );
    }
}
