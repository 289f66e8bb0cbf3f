//! Sparse assembly of the global stiffness and mass matrices (eq. 13) on faer.

use super::dofs::{Coupling, DofMap};
use super::mesh::Mesh;
use super::{beam, shell};
use faer::sparse::{Pair, SparseColMat, SymbolicSparseColMat, Triplet};
use nalgebra::Vector3;

/// Sparse symmetric matrix, both triangles stored.
pub type Sparse = SparseColMat<usize, f64>;

/// The assembled system `M ẍ + C ẋ + K x = f` without damping (see `damping`).
pub struct System {
    /// Stiffness, elastic plus geometric (tension). With Lagrange coupling it carries the
    /// multiplier rows `[[K, Lᵀ], [L, 0]]`.
    pub stiffness: Sparse,
    /// Mass on the same pattern as `stiffness` (zero on multiplier rows).
    pub mass: Sparse,
    /// Per-part stiffness and mass over the displacement equations, for energy fractions.
    pub part_stiffness: Vec<Sparse>,
    pub part_mass: Vec<Sparse>,
    pub dofs: DofMap,
}

/// Why assembly failed.
#[derive(Debug, thiserror::Error)]
pub enum AssemblyError {
    #[error("element {kind} #{index} refers to node {node}, but the mesh has {count} nodes")]
    NodeOutOfRange {
        kind: &'static str,
        index: usize,
        node: usize,
        count: usize,
    },
    #[error("element {kind} #{index} has zero length or area")]
    Degenerate { kind: &'static str, index: usize },
    #[error("sparse matrix construction failed: {0}")]
    Sparse(String),
}

/// Collects `(row, col, k, m)` entries with the part they come from.
#[derive(Default)]
struct Entries {
    idx: Vec<Pair<usize, usize>>,
    k: Vec<f64>,
    m: Vec<f64>,
    part: Vec<usize>,
}

impl Entries {
    fn add_element<const N: usize>(
        &mut self,
        eqs: &[Option<usize>],
        k: &nalgebra::SMatrix<f64, N, N>,
        m: &nalgebra::SMatrix<f64, N, N>,
        part: usize,
    ) {
        for (a, ea) in eqs.iter().enumerate() {
            let Some(i) = ea else { continue };
            for (b, eb) in eqs.iter().enumerate() {
                let Some(j) = eb else { continue };
                self.idx.push(Pair { row: *i, col: *j });
                self.k.push(k[(a, b)]);
                self.m.push(m[(a, b)]);
                self.part.push(part);
            }
        }
    }
}

fn check_nodes(
    mesh: &Mesh,
    kind: &'static str,
    index: usize,
    nodes: &[usize],
) -> Result<(), AssemblyError> {
    for &n in nodes {
        if n >= mesh.nodes.len() {
            return Err(AssemblyError::NodeOutOfRange {
                kind,
                index,
                node: n,
                count: mesh.nodes.len(),
            });
        }
    }
    Ok(())
}

fn sparse_error(e: impl std::fmt::Debug) -> AssemblyError {
    AssemblyError::Sparse(format!("{e:?}"))
}

/// A pad's stiffness and mass over its two nodes' six DOFs each: a spring per axis between
/// the translations, half the mass on each.
fn pad_matrices(
    pad: &super::PadElement,
) -> (
    nalgebra::SMatrix<f64, 12, 12>,
    nalgebra::SMatrix<f64, 12, 12>,
) {
    let mut k = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    let mut m = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    for axis in 0..3 {
        let (a, b) = (axis, 6 + axis);
        let s = pad.stiffness[axis];
        k[(a, a)] = s;
        k[(b, b)] = s;
        k[(a, b)] = -s;
        k[(b, a)] = -s;
        m[(a, a)] = 0.5 * pad.mass;
        m[(b, b)] = 0.5 * pad.mass;
    }
    (k, m)
}

/// Assembles `K` and `M` for `mesh` with the given coupling of its ties.
pub fn assemble(mesh: &Mesh, coupling: Coupling) -> Result<System, AssemblyError> {
    let dofs = DofMap::new(mesh, coupling);
    let mut e = Entries::default();

    for (index, el) in mesh.beams.iter().enumerate() {
        check_nodes(mesh, "beam", index, &el.nodes)?;
        let (p0, p1) = (mesh.position(el.nodes[0]), mesh.position(el.nodes[1]));
        if (p1 - p0).norm() <= 0.0 {
            return Err(AssemblyError::Degenerate {
                kind: "beam",
                index,
            });
        }
        let (k, m) = beam::element_matrices_released(
            &mesh.beam_sections[el.section],
            p0,
            p1,
            Vector3::from(el.up),
            el.released,
        );
        let mut eqs = [None; 12];
        for (a, &n) in el.nodes.iter().enumerate() {
            eqs[6 * a..6 * a + 6].copy_from_slice(&dofs.node_equations(n));
        }
        e.add_element(&eqs, &k, &m, el.part);
    }
    for (index, el) in mesh.shells.iter().enumerate() {
        check_nodes(mesh, "shell", index, &el.nodes)?;
        let p = el.nodes.map(|n| mesh.position(n));
        if shell::area(&p) <= 0.0 {
            return Err(AssemblyError::Degenerate {
                kind: "shell",
                index,
            });
        }
        let (k, m) = shell::element_matrices(&mesh.shell_sections[el.section], &p).ok_or(
            AssemblyError::Degenerate {
                kind: "shell",
                index,
            },
        )?;
        let mut eqs = [None; 24];
        for (a, &n) in el.nodes.iter().enumerate() {
            eqs[6 * a..6 * a + 6].copy_from_slice(&dofs.node_equations(n));
        }
        e.add_element(&eqs, &k, &m, el.part);
    }

    for (index, el) in mesh.pads.iter().enumerate() {
        check_nodes(mesh, "pad", index, &el.nodes)?;
        let bad = |v: f64| !(v.is_finite() && v >= 0.0);
        if el.stiffness.iter().any(|&k| bad(k)) || bad(el.mass) || el.nodes[0] == el.nodes[1] {
            return Err(AssemblyError::Degenerate { kind: "pad", index });
        }
        let (k, m) = pad_matrices(el);
        let mut eqs = [None; 12];
        for (a, &n) in el.nodes.iter().enumerate() {
            eqs[6 * a..6 * a + 6].copy_from_slice(&dofs.node_equations(n));
        }
        e.add_element(&eqs, &k, &m, el.part);
    }

    let n_disp = dofs.n_displacement;
    // Per-part matrices before the multiplier rows are appended.
    let mut part_stiffness = Vec::with_capacity(mesh.parts.len());
    let mut part_mass = Vec::with_capacity(mesh.parts.len());
    for p in 0..mesh.parts.len() {
        let mut kt = Vec::new();
        let mut mt = Vec::new();
        for i in 0..e.idx.len() {
            if e.part[i] == p {
                kt.push(Triplet::new(e.idx[i].row, e.idx[i].col, e.k[i]));
                mt.push(Triplet::new(e.idx[i].row, e.idx[i].col, e.m[i]));
            }
        }
        part_stiffness
            .push(Sparse::try_new_from_triplets(n_disp, n_disp, &kt).map_err(sparse_error)?);
        part_mass.push(Sparse::try_new_from_triplets(n_disp, n_disp, &mt).map_err(sparse_error)?);
    }

    if coupling == Coupling::Lagrange {
        // Scale the multiplier rows like the stiffness so the saddle-point matrix stays well
        // conditioned; the eigenpairs do not depend on it.
        let scale = mean_diagonal(&e, n_disp);
        for (r, tie) in dofs.ties.iter().enumerate() {
            let row = n_disp + r;
            for (eq, sign) in [(tie.a, 1.0), (tie.b, -1.0)] {
                if let Some(c) = eq {
                    for (i, j) in [(row, c), (c, row)] {
                        e.idx.push(Pair { row: i, col: j });
                        e.k.push(sign * scale);
                        e.m.push(0.0);
                    }
                }
            }
            // Keep the diagonal in the pattern: the factorisation expects it.
            e.idx.push(Pair { row, col: row });
            e.k.push(0.0);
            e.m.push(0.0);
        }
    }
    let n = dofs.n_total();
    let (symbolic, argsort) =
        SymbolicSparseColMat::try_new_from_indices(n, n, &e.idx).map_err(sparse_error)?;
    let stiffness =
        Sparse::new_from_argsort(symbolic.clone(), &argsort, &e.k).map_err(sparse_error)?;
    let mass = Sparse::new_from_argsort(symbolic, &argsort, &e.m).map_err(sparse_error)?;
    Ok(System {
        stiffness,
        mass,
        part_stiffness,
        part_mass,
        dofs,
    })
}

fn mean_diagonal(e: &Entries, n_disp: usize) -> f64 {
    let mut diag = vec![0.0; n_disp];
    for (i, p) in e.idx.iter().enumerate() {
        if p.row == p.col {
            diag[p.row] += e.k[i];
        }
    }
    let sum: f64 = diag.iter().map(|d| d.abs()).sum();
    if n_disp == 0 {
        1.0
    } else {
        sum / n_disp as f64
    }
}
