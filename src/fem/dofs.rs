//! Numbering of the equations: six DOFs per node, supported DOFs removed, and the beam-shell
//! ties either eliminated (tied nodes share equations) or kept as Lagrange multipliers.

use super::mesh::{Mesh, NodeId};

/// DOFs per node: `u, v, w, θx, θy, θz` in global axes.
pub const NODE_DOFS: usize = 6;

/// How the ties of eq. 13 enter the system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Coupling {
    /// Tied nodes share their equations: a smaller positive-definite system.
    Eliminated,
    /// Each node keeps its own equations and each tie adds six multiplier rows (eq. 13).
    Lagrange,
}

/// One tie equation: `x[a] - x[b] = 0`, with `None` for a held side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TieRow {
    pub a: Option<usize>,
    pub b: Option<usize>,
}

/// Map from node DOFs to equation numbers.
#[derive(Clone, Debug)]
pub struct DofMap {
    /// Equation of each node DOF (`node * 6 + k`), `None` where held by a support.
    equation: Vec<Option<usize>>,
    /// Number of displacement equations.
    pub n_displacement: usize,
    /// Multiplier rows (Lagrange coupling only), numbered after the displacements.
    pub ties: Vec<TieRow>,
    pub coupling: Coupling,
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

impl DofMap {
    pub fn new(mesh: &Mesh, coupling: Coupling) -> Self {
        let n = mesh.nodes.len();
        let mut owner: Vec<usize> = (0..n).collect();
        if coupling == Coupling::Eliminated {
            for &[a, b] in &mesh.ties {
                let (ra, rb) = (find(&mut owner, a), find(&mut owner, b));
                owner[ra.max(rb)] = ra.min(rb);
            }
        }
        // A DOF held anywhere in a merged group is held for the whole group.
        let mut fixed = vec![false; n * NODE_DOFS];
        for s in &mesh.supports {
            let r = find(&mut owner, s.node);
            for k in 0..NODE_DOFS {
                fixed[r * NODE_DOFS + k] |= s.fixed[k];
            }
        }
        // Nodes no element uses (a substructure cut out of a larger mesh) get no equations;
        // they would only add zero rows.
        let mut used = vec![false; n];
        for e in &mesh.beams {
            e.nodes.iter().for_each(|&i| used[i] = true);
        }
        for e in &mesh.shells {
            e.nodes.iter().for_each(|&i| used[i] = true);
        }
        for e in &mesh.pads {
            e.nodes.iter().for_each(|&i| used[i] = true);
        }
        let mut group_used = vec![false; n];
        for (node, _) in used.iter().enumerate().filter(|(_, u)| **u) {
            let r = find(&mut owner, node);
            group_used[r] = true;
        }
        let mut equation = vec![None; n * NODE_DOFS];
        let mut next = 0;
        for node in 0..n {
            if find(&mut owner, node) == node && group_used[node] {
                for k in 0..NODE_DOFS {
                    if !fixed[node * NODE_DOFS + k] {
                        equation[node * NODE_DOFS + k] = Some(next);
                        next += 1;
                    }
                }
            }
        }
        for node in 0..n {
            let r = find(&mut owner, node);
            if r != node {
                for k in 0..NODE_DOFS {
                    equation[node * NODE_DOFS + k] = equation[r * NODE_DOFS + k];
                }
            }
        }
        let mut ties = Vec::new();
        if coupling == Coupling::Lagrange {
            // A held DOF keeps its tie as `x[other] = 0`, which holds the other node too.
            for &[a, b] in &mesh.ties {
                if !used[a] || !used[b] {
                    continue;
                }
                for k in 0..NODE_DOFS {
                    let row = TieRow {
                        a: equation[a * NODE_DOFS + k],
                        b: equation[b * NODE_DOFS + k],
                    };
                    if row.a.is_some() || row.b.is_some() {
                        ties.push(row);
                    }
                }
            }
        }
        Self {
            equation,
            n_displacement: next,
            ties,
            coupling,
        }
    }

    /// Equation of DOF `k` of `node`.
    pub fn equation(&self, node: NodeId, k: usize) -> Option<usize> {
        self.equation[node * NODE_DOFS + k]
    }

    /// Equations of a node's six DOFs.
    pub fn node_equations(&self, node: NodeId) -> [Option<usize>; NODE_DOFS] {
        std::array::from_fn(|k| self.equation(node, k))
    }

    /// Number of mesh nodes the map covers.
    pub fn node_count(&self) -> usize {
        self.equation.len() / NODE_DOFS
    }

    /// Size of the system: displacements plus multipliers.
    pub fn n_total(&self) -> usize {
        self.n_displacement + self.ties.len()
    }
}
