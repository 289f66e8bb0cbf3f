//! The function space of the jump of the potential: continuous, piecewise linear (hat
//! functions at the nodes), zero on the rim of an open surface. Maue's form of the
//! hypersingular operator needs exactly this: the surface curl of a continuous function.

use super::grid::Grid;
use super::symmetry::Symmetry;
use std::sync::Arc;

/// Continuous piecewise-linear functions on a grid, one coefficient per free node.
#[derive(Clone, Debug)]
pub struct LinearSpace {
    grid: Grid,
    dof_of_node: Vec<Option<usize>>,
    node_of_dof: Vec<usize>,
    symmetry: Arc<Symmetry>,
}

impl LinearSpace {
    /// Hat functions at every node of the grid's triangles except those on its rim.
    pub fn new(grid: Grid) -> Self {
        let used = grid.used_nodes();
        let mut dof_of_node = vec![None; grid.node_count()];
        let mut node_of_dof = Vec::new();
        for n in 0..grid.node_count() {
            if used[n] && !grid.on_rim(n) {
                dof_of_node[n] = Some(node_of_dof.len());
                node_of_dof.push(n);
            }
        }
        let mut space = Self {
            grid,
            dof_of_node,
            node_of_dof,
            symmetry: Arc::new(Symmetry::trivial(0)),
        };
        space.symmetry = Arc::new(Symmetry::of(&space));
        space
    }

    /// The mirrors that map the surface onto itself, by which its systems split.
    pub fn symmetry(&self) -> &Arc<Symmetry> {
        &self.symmetry
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Number of coefficients.
    pub fn dofs(&self) -> usize {
        self.node_of_dof.len()
    }

    /// The coefficient of a node's hat function, if it has one.
    pub fn dof(&self, node: usize) -> Option<usize> {
        self.dof_of_node[node]
    }

    /// The node of each coefficient.
    pub fn node(&self, dof: usize) -> usize {
        self.node_of_dof[dof]
    }

    /// The coefficients of each triangle's three corners.
    pub fn triangle_dofs(&self, triangle: usize) -> [Option<usize>; 3] {
        self.grid.triangles()[triangle]
            .nodes
            .map(|n| self.dof_of_node[n])
    }
}
