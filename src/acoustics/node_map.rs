//! Values carried from one surface mesh to another lying on the same surfaces: each node of
//! the target is located on a triangle of the source and takes the linear interpolation of
//! that triangle's three nodes. The air's grid may so be coarser than the structure's.

use super::grid::Grid;
use nalgebra::Vector3;

/// Why a target node could not be placed on the source.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "node {node} at {position:?} m is {distance:.2e} m from the source surface (allowed {allowed:.1e} m)"
)]
pub struct OffSurface {
    pub node: usize,
    pub position: [f64; 3],
    pub distance: f64,
    pub allowed: f64,
}

/// For each target node, three source nodes and their weights (summing to one).
#[derive(Clone, Debug)]
pub struct NodeMap {
    pub weights: Vec<Option<([usize; 3], [f64; 3])>>,
}

impl NodeMap {
    /// Locates every node used by `target` on `source`; a node farther than `tolerance` (m)
    /// from it is an error.
    pub fn new(source: &Grid, target: &Grid, tolerance: f64) -> Result<Self, OffSurface> {
        let used = target.used_nodes();
        let mut weights = vec![None; target.node_count()];
        for (node, slot) in weights.iter_mut().enumerate() {
            if !used[node] {
                continue;
            }
            let p = target.position(node);
            let (t, distance) = source
                .triangles()
                .iter()
                .enumerate()
                .map(|(i, t)| (i, super::grid::point_triangle_distance(p, &t.vertices)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("a grid has triangles");
            if distance > tolerance {
                return Err(OffSurface {
                    node,
                    position: [p.x, p.y, p.z],
                    distance,
                    allowed: tolerance,
                });
            }
            let tri = &source.triangles()[t];
            *slot = Some((tri.nodes, barycentric(p, &tri.vertices)));
        }
        Ok(Self { weights })
    }

    /// `values` (indexed by source node) at the target's nodes; zero where unused.
    pub fn apply(&self, values: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        self.weights
            .iter()
            .map(|w| match w {
                Some((nodes, l)) => {
                    values[nodes[0]] * l[0] + values[nodes[1]] * l[1] + values[nodes[2]] * l[2]
                }
                None => Vector3::zeros(),
            })
            .collect()
    }
}

/// Barycentric coordinates of `p`'s projection on the triangle's plane, clamped inside.
fn barycentric(p: Vector3<f64>, v: &[Vector3<f64>; 3]) -> [f64; 3] {
    let (e1, e2, d) = (v[1] - v[0], v[2] - v[0], p - v[0]);
    let (a, b, c) = (e1.dot(&e1), e1.dot(&e2), e2.dot(&e2));
    let (r1, r2) = (d.dot(&e1), d.dot(&e2));
    let det = a * c - b * b;
    let l1 = ((c * r1 - b * r2) / det).max(0.0);
    let l2 = ((a * r2 - b * r1) / det).max(0.0);
    let l0 = (1.0 - l1 - l2).max(0.0);
    let sum = l0 + l1 + l2;
    [l0 / sum, l1 / sum, l2 / sum]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_field_is_carried_exactly_between_two_meshes_of_one_disk() {
        let fine = super::super::shapes::disk(0.1, 9).unwrap();
        let coarse = super::super::shapes::disk(0.1, 4).unwrap();
        // The coarse disk's rim nodes lie on the circle, outside the fine disk's facets by
        // up to r(1 − cos(π/54)) = 0.17 mm.
        let map = NodeMap::new(&fine, &coarse, 2e-4).unwrap();
        let field = |p: Vector3<f64>| Vector3::new(1.0 + 2.0 * p.x - p.y, 0.5, 3.0 * p.y);
        let values: Vec<_> = (0..fine.node_count())
            .map(|n| field(fine.position(n)))
            .collect();
        let carried = map.apply(&values);
        for (n, value) in carried.iter().enumerate() {
            let p = coarse.position(n);
            // Interior nodes exactly; rim nodes at their clamped projection.
            let err = (value - field(p)).norm();
            assert!(err < 1e-3, "node {n}: {err}");
            if !coarse.on_rim(n) {
                assert!(err < 1e-12, "node {n}: {err}");
            }
        }
        assert!(NodeMap::new(&fine, &coarse, 1e-6).is_err());
    }
}
