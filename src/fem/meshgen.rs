//! Structured mesh generators: straight beam lines and bilinear quad patches, with shared
//! nodes found by position so patches meet conformingly.

use super::mesh::{BeamElement, Mesh, NodeId, ShellElement};
use nalgebra::Vector3;
use std::collections::HashMap;

/// Merges nodes of one family (beams, or shells) that fall at the same place. Beams and
/// shells use separate pools: where they meet, the model ties them (eq. 13).
#[derive(Default)]
pub struct NodePool {
    index: HashMap<[i64; 3], NodeId>,
}

/// Positions closer than this are one node (m).
const MERGE_TOLERANCE: f64 = 1e-7;

impl NodePool {
    fn key(p: Vector3<f64>) -> [i64; 3] {
        [p.x, p.y, p.z].map(|c| (c / MERGE_TOLERANCE).round() as i64)
    }

    /// The node at `p`, created if none is there yet.
    pub fn node(&mut self, mesh: &mut Mesh, p: Vector3<f64>) -> NodeId {
        *self
            .index
            .entry(Self::key(p))
            .or_insert_with(|| mesh.add_node(p))
    }

    /// The node at `p`, if any.
    pub fn find(&self, p: Vector3<f64>) -> Option<NodeId> {
        self.index.get(&Self::key(p)).copied()
    }
}

/// A straight run of `n` beam elements from `p0` to `p1`; returns its `n + 1` nodes.
#[allow(clippy::too_many_arguments)]
pub fn beam_line(
    mesh: &mut Mesh,
    pool: &mut NodePool,
    p0: Vector3<f64>,
    p1: Vector3<f64>,
    n: usize,
    section: usize,
    up: Vector3<f64>,
    part: usize,
) -> Vec<NodeId> {
    let n = n.max(1);
    let nodes: Vec<NodeId> = (0..=n)
        .map(|i| pool.node(mesh, p0 + (p1 - p0) * (i as f64 / n as f64)))
        .collect();
    for w in nodes.windows(2) {
        mesh.beams.push(BeamElement {
            nodes: [w[0], w[1]],
            section,
            up: up.into(),
            part,
            released: [false; 2],
        });
    }
    nodes
}

/// A patch of `nu × nv` quads over the bilinear map of the corners `c[0..4]` (counter-
/// clockwise about the patch normal); returns the node grid `[iu][iv]`.
pub fn quad_patch(
    mesh: &mut Mesh,
    pool: &mut NodePool,
    c: [Vector3<f64>; 4],
    nu: usize,
    nv: usize,
    section: usize,
    part: usize,
) -> Vec<Vec<NodeId>> {
    quad_patch_graded(mesh, pool, c, &uniform(nu), &uniform(nv), section, part)
}

/// `n + 1` evenly spaced parameters on [0, 1].
pub fn uniform(n: usize) -> Vec<f64> {
    let n = n.max(1);
    (0..=n).map(|i| i as f64 / n as f64).collect()
}

/// Parameters on [0, 1] evenly spaced within each of the intervals between `breaks`
/// (ascending, from 0 to 1), with `counts[i]` elements in interval `i`.
pub fn graded(breaks: &[f64], counts: &[usize]) -> Vec<f64> {
    assert_eq!(breaks.len(), counts.len() + 1, "one count per interval");
    let mut out = vec![breaks[0]];
    for (w, &n) in breaks.windows(2).zip(counts) {
        let n = n.max(1);
        for i in 1..=n {
            out.push(w[0] + (w[1] - w[0]) * i as f64 / n as f64);
        }
    }
    out
}

/// As [`quad_patch`], with the node parameters along each direction given explicitly, so a
/// patch can place nodes where other parts must attach.
pub fn quad_patch_graded(
    mesh: &mut Mesh,
    pool: &mut NodePool,
    c: [Vector3<f64>; 4],
    us: &[f64],
    vs: &[f64],
    section: usize,
    part: usize,
) -> Vec<Vec<NodeId>> {
    let grid: Vec<Vec<NodeId>> = us
        .iter()
        .map(|&s| {
            vs.iter()
                .map(|&t| {
                    let p = c[0] * ((1.0 - s) * (1.0 - t))
                        + c[1] * (s * (1.0 - t))
                        + c[2] * (s * t)
                        + c[3] * ((1.0 - s) * t);
                    pool.node(mesh, p)
                })
                .collect()
        })
        .collect();
    for i in 0..us.len() - 1 {
        for j in 0..vs.len() - 1 {
            mesh.shells.push(ShellElement {
                nodes: [
                    grid[i][j],
                    grid[i + 1][j],
                    grid[i + 1][j + 1],
                    grid[i][j + 1],
                ],
                section,
                part,
            });
        }
    }
    grid
}
