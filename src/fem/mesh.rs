//! The mesh as plain data: nodes, elements with their sections, supports and ties.
//! Nothing here knows what the mesh represents; parts are just named groups of elements.

use super::beam::BeamSection;
use super::shell::ShellSection;
use nalgebra::Vector3;

/// Index of a node in [`Mesh::nodes`].
pub type NodeId = usize;

/// A two-node beam.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamElement {
    pub nodes: [NodeId; 2],
    /// Index into [`Mesh::beam_sections`].
    pub section: usize,
    /// A direction that fixes the local y axis (projected off the beam axis).
    pub up: [f64; 3],
    /// Index into [`Mesh::parts`].
    pub part: usize,
    /// Bending moment released (a hinge) at each end; see `beam::element_matrices_released`.
    #[serde(default)]
    pub released: [bool; 2],
}

/// A four-node flat shell, nodes counter-clockwise about its normal.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShellElement {
    pub nodes: [NodeId; 4],
    /// Index into [`Mesh::shell_sections`].
    pub section: usize,
    /// Index into [`Mesh::parts`].
    pub part: usize,
}

/// A resilient pad joining two nodes' translations: a spring along each global axis
/// (N/m) and the pad's mass (kg), half lumped at each node. It carries no moment.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PadElement {
    pub nodes: [NodeId; 2],
    pub stiffness: [f64; 3],
    pub mass: f64,
    /// Index into [`Mesh::parts`].
    pub part: usize,
}

/// DOFs of one node held at zero, in global axes (`u, v, w, θx, θy, θz`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Support {
    pub node: NodeId,
    pub fixed: [bool; 6],
}

impl Support {
    /// All six DOFs held: a clamp.
    pub fn clamped(node: NodeId) -> Self {
        Self {
            node,
            fixed: [true; 6],
        }
    }

    /// Translations held, rotations free: a pin.
    pub fn pinned(node: NodeId) -> Self {
        Self {
            node,
            fixed: [true, true, true, false, false, false],
        }
    }

    /// Only the listed DOFs held.
    pub fn dofs(node: NodeId, dofs: &[usize]) -> Self {
        let mut fixed = [false; 6];
        for &d in dofs {
            fixed[d] = true;
        }
        Self { node, fixed }
    }
}

/// Everything the assembler needs.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mesh {
    /// Node positions (m).
    pub nodes: Vec<[f64; 3]>,
    /// Names of the parts the elements belong to.
    pub parts: Vec<String>,
    pub beam_sections: Vec<BeamSection>,
    pub shell_sections: Vec<ShellSection>,
    pub beams: Vec<BeamElement>,
    pub shells: Vec<ShellElement>,
    /// Pads between nodes (the noise suppressor between the strings and the skin).
    #[serde(default)]
    pub pads: Vec<PadElement>,
    /// Supports: DOFs held at zero.
    pub supports: Vec<Support>,
    /// Pairs of distinct nodes at one place whose six DOFs are equal: where a beam mesh meets
    /// a shell mesh (eq. 13). Coupling either merges them or adds Lagrange multipliers.
    pub ties: Vec<[NodeId; 2]>,
}

impl Mesh {
    /// Position of a node.
    pub fn position(&self, n: NodeId) -> Vector3<f64> {
        Vector3::from(self.nodes[n])
    }

    /// Adds a node and returns its id.
    pub fn add_node(&mut self, p: Vector3<f64>) -> NodeId {
        self.nodes.push([p.x, p.y, p.z]);
        self.nodes.len() - 1
    }

    /// Index of a part by name, adding it if new.
    pub fn part(&mut self, name: &str) -> usize {
        match self.parts.iter().position(|p| p == name) {
            Some(i) => i,
            None => {
                self.parts.push(name.to_string());
                self.parts.len() - 1
            }
        }
    }

    /// Adds a beam section and returns its index.
    pub fn add_beam_section(&mut self, s: BeamSection) -> usize {
        self.beam_sections.push(s);
        self.beam_sections.len() - 1
    }

    /// Adds a shell section and returns its index.
    pub fn add_shell_section(&mut self, s: ShellSection) -> usize {
        self.shell_sections.push(s);
        self.shell_sections.len() - 1
    }

    /// Nodes used by at least one beam.
    pub fn beam_node_count(&self) -> usize {
        let mut used = vec![false; self.nodes.len()];
        for b in &self.beams {
            for &n in &b.nodes {
                used[n] = true;
            }
        }
        used.iter().filter(|&&u| u).count()
    }

    /// Nodes used by at least one shell.
    pub fn shell_node_count(&self) -> usize {
        let mut used = vec![false; self.nodes.len()];
        for s in &self.shells {
            for &n in &s.nodes {
                used[n] = true;
            }
        }
        used.iter().filter(|&&u| u).count()
    }

    /// The node nearest to `p`, among those `keep` accepts.
    pub fn nearest_node(&self, p: Vector3<f64>, keep: impl Fn(NodeId) -> bool) -> Option<NodeId> {
        (0..self.nodes.len()).filter(|&n| keep(n)).min_by(|&a, &b| {
            (self.position(a) - p)
                .norm()
                .total_cmp(&(self.position(b) - p).norm())
        })
    }
}
