//! The surface the air sees: flat triangles over shared nodes, oriented so that neighbours
//! agree on which side is `+`. A thin obstacle has one grid for both of its faces; the jump of
//! the potential across it is defined relative to the grid's normal, so the orientation must
//! be consistent over each connected piece.

use nalgebra::Vector3;
use std::collections::HashMap;

/// Why a set of triangles is not a usable surface.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    #[error("the surface has no triangles")]
    Empty,
    #[error("triangle {triangle} names node {node}, but there are {nodes} nodes")]
    NodeOutOfRange {
        triangle: usize,
        node: usize,
        nodes: usize,
    },
    #[error("triangle {triangle} is degenerate (area {area:.3e} m²)")]
    Degenerate { triangle: usize, area: f64 },
    #[error("node {node} is not finite")]
    NotFinite { node: usize },
    #[error("edge {a}-{b} is shared by {count} triangles: the surface branches there")]
    NonManifold { a: usize, b: usize, count: usize },
    #[error(
        "the surface cannot be oriented consistently (a Möbius-like piece near triangle {triangle})"
    )]
    NonOrientable { triangle: usize },
}

/// Geometry of one flat triangle, precomputed for the integrals.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    /// Node ids, counter-clockwise about `normal`.
    pub nodes: [usize; 3],
    pub vertices: [Vector3<f64>; 3],
    pub normal: Vector3<f64>,
    pub area: f64,
    pub centroid: Vector3<f64>,
    /// Longest edge: the size that decides how close another triangle is.
    pub diameter: f64,
    /// In-plane gradients of the three barycentric (hat) functions.
    pub gradients: [Vector3<f64>; 3],
    /// Their surface curls `n × ∇λ_i`, which Maue's form takes for every pair of triangles.
    pub curls: [Vector3<f64>; 3],
}

impl Triangle {
    fn new(nodes: [usize; 3], positions: &[Vector3<f64>]) -> Self {
        let vertices = nodes.map(|n| positions[n]);
        let [p0, p1, p2] = vertices;
        let cross = (p1 - p0).cross(&(p2 - p0));
        let area = 0.5 * cross.norm();
        let normal = cross / (2.0 * area);
        // ∇λ_i = n × (edge opposite i, counter-clockwise) / 2A.
        let opposite = [p2 - p1, p0 - p2, p1 - p0];
        let gradients = opposite.map(|e| normal.cross(&e) / (2.0 * area));
        let diameter = opposite.iter().map(|e| e.norm()).fold(0.0, f64::max);
        let curls = gradients.map(|g| normal.cross(&g));
        Self {
            nodes,
            vertices,
            normal,
            area,
            centroid: (p0 + p1 + p2) / 3.0,
            diameter,
            gradients,
            curls,
        }
    }

    /// The point at barycentric coordinates `b`.
    pub fn point(&self, b: &[f64; 3]) -> Vector3<f64> {
        self.vertices[0] * b[0] + self.vertices[1] * b[1] + self.vertices[2] * b[2]
    }
}

/// An oriented triangulated surface.
#[derive(Clone, Debug)]
pub struct Grid {
    positions: Vec<Vector3<f64>>,
    triangles: Vec<Triangle>,
    /// Nodes on an edge that only one triangle uses: the rim of an open thin surface, where the
    /// jump of the potential across it vanishes.
    rim: Vec<bool>,
}

impl Grid {
    /// A grid over `positions` and `triangles`. Each connected piece keeps the orientation of
    /// its first triangle; the others are turned to agree with it.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[usize; 3]>) -> Result<Self, GridError> {
        if triangles.is_empty() {
            return Err(GridError::Empty);
        }
        let positions: Vec<Vector3<f64>> = positions.into_iter().map(Vector3::from).collect();
        if let Some(node) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(GridError::NotFinite { node });
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&node) = tri.iter().find(|&&n| n >= positions.len()) {
                return Err(GridError::NodeOutOfRange {
                    triangle: t,
                    node,
                    nodes: positions.len(),
                });
            }
        }
        let oriented = orient(&triangles)?;
        let mut built = Vec::with_capacity(oriented.len());
        for (t, nodes) in oriented.into_iter().enumerate() {
            let tri = Triangle::new(nodes, &positions);
            let scale = tri.diameter.max(f64::MIN_POSITIVE);
            if !tri.area.is_finite() || tri.area <= 1e-12 * scale * scale {
                return Err(GridError::Degenerate {
                    triangle: t,
                    area: tri.area,
                });
            }
            built.push(tri);
        }
        let mut rim = vec![false; positions.len()];
        for ((a, b), users) in edge_users(&triangles) {
            if users.len() == 1 {
                rim[a] = true;
                rim[b] = true;
            }
        }
        Ok(Self {
            positions,
            triangles: built,
            rim,
        })
    }

    /// The shells of the listed parts of a FEM mesh, each quad split along a diagonal. The
    /// nodes keep the mesh's numbering, so a FEM displacement maps straight onto the grid.
    /// The diagonal is chosen alike in a quad and in its mirror images in `x = 0` and
    /// `y = 0`, so a mesh with those symmetries keeps them (and its BEM splits by them,
    /// [`super::symmetry`]).
    pub fn from_shells(mesh: &crate::fem::Mesh, parts: &[usize]) -> Result<Self, GridError> {
        let mut triangles = Vec::new();
        for e in mesh.shells.iter().filter(|e| parts.contains(&e.part)) {
            let [a, b, c, d] = e.nodes;
            if mirror_invariant_first(&mesh.nodes, [a, b, c, d]) {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([b, c, d]);
                triangles.push([b, d, a]);
            }
        }
        Self::new(mesh.nodes.clone(), triangles)
    }

    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    pub fn position(&self, node: usize) -> Vector3<f64> {
        self.positions[node]
    }

    pub fn node_count(&self) -> usize {
        self.positions.len()
    }

    /// Whether `node` lies on a free edge.
    pub fn on_rim(&self, node: usize) -> bool {
        self.rim[node]
    }

    /// Whether `node` belongs to any triangle.
    pub fn used_nodes(&self) -> Vec<bool> {
        let mut used = vec![false; self.positions.len()];
        for t in &self.triangles {
            for &n in &t.nodes {
                used[n] = true;
            }
        }
        used
    }

    /// Total area (m²).
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| t.area).sum()
    }

    /// Longest triangle edge: the mesh size `h`.
    pub fn mesh_size(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| t.diameter)
            .fold(0.0, f64::max)
    }

    /// Distance from `p` to the nearest triangle (exact point-triangle distance).
    pub fn distance_to(&self, p: Vector3<f64>) -> f64 {
        self.triangles
            .iter()
            .map(|t| point_triangle_distance(p, &t.vertices))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Whether quad `q` is split along its diagonal `q[0]-q[2]`: the one through the corner
/// that comes first by `(|x|, |y|, z)`, the same in the quad's mirror images in `x = 0` and
/// `y = 0` (a quad those mirrors map onto itself with its diagonals swapped has no such
/// split; the grid then lacks that symmetry).
fn mirror_invariant_first(positions: &[[f64; 3]], q: [usize; 4]) -> bool {
    // Coordinates to a ten-thousandth of a micrometre: a mirror image's agree to rounding.
    let key = |n: usize| {
        let [x, y, z] = positions[n];
        [x.abs(), y.abs(), z].map(|c| (c * 1e10).round() as i64)
    };
    let first = (0..4)
        .min_by_key(|&i| key(q[i]))
        .expect("a quad has corners");
    first % 2 == 0
}

/// The triangles using each undirected edge.
fn edge_users(triangles: &[[usize; 3]]) -> HashMap<(usize, usize), Vec<usize>> {
    let mut users: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (t, tri) in triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            users.entry((a.min(b), a.max(b))).or_default().push(t);
        }
    }
    users
}

/// Turns triangles so that every shared edge is traversed in opposite directions by its two
/// triangles (a breadth-first walk from each piece's first triangle).
fn orient(triangles: &[[usize; 3]]) -> Result<Vec<[usize; 3]>, GridError> {
    let users = edge_users(triangles);
    for (&(a, b), u) in &users {
        if u.len() > 2 {
            return Err(GridError::NonManifold {
                a,
                b,
                count: u.len(),
            });
        }
    }
    let has_edge =
        |tri: &[usize; 3], a: usize, b: usize| (0..3).any(|i| tri[i] == a && tri[(i + 1) % 3] == b);
    let mut out = triangles.to_vec();
    let mut done = vec![false; triangles.len()];
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..triangles.len() {
        if done[seed] {
            continue;
        }
        done[seed] = true;
        queue.push_back(seed);
        while let Some(t) = queue.pop_front() {
            let tri = out[t];
            for i in 0..3 {
                let (a, b) = (tri[i], tri[(i + 1) % 3]);
                for &u in &users[&(a.min(b), a.max(b))] {
                    if u == t {
                        continue;
                    }
                    // A consistent neighbour runs this edge b -> a.
                    if done[u] {
                        if has_edge(&out[u], a, b) {
                            return Err(GridError::NonOrientable { triangle: u });
                        }
                        continue;
                    }
                    if has_edge(&out[u], a, b) {
                        out[u].swap(1, 2);
                    }
                    done[u] = true;
                    queue.push_back(u);
                }
            }
        }
    }
    Ok(out)
}

/// Distance from `p` to the triangle `v` (Ericson's closest-point construction).
pub(crate) fn point_triangle_distance(p: Vector3<f64>, v: &[Vector3<f64>; 3]) -> f64 {
    let (a, b, c) = (v[0], v[1], v[2]);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).norm();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).norm();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).norm();
    }
    let denom = 1.0 / (va + vb + vc);
    let closest = a + ab * (vb * denom) + ac * (vc * denom);
    (p - closest).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flipped_neighbour_is_turned_and_the_rim_found() {
        // Two triangles of a square, the second given clockwise.
        let nodes = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let grid = Grid::new(nodes, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        assert!(grid.triangles().iter().all(|t| t.normal.z > 0.999));
        let nodes = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let grid = Grid::new(nodes, vec![[0, 1, 2], [0, 3, 2]]).unwrap();
        assert!(grid.triangles().iter().all(|t| t.normal.z > 0.999));
        assert!((0..4).all(|n| grid.on_rim(n)));
        assert!((grid.area() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn branching_and_degenerate_surfaces_are_refused() {
        let nodes = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let fins = vec![[0, 1, 2], [0, 1, 3], [0, 1, 4]];
        assert!(matches!(
            Grid::new(nodes.clone(), fins),
            Err(GridError::NonManifold { count: 3, .. })
        ));
        let flat = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert!(matches!(
            Grid::new(flat, vec![[0, 1, 2]]),
            Err(GridError::Degenerate { .. })
        ));
        assert!(matches!(
            Grid::new(nodes, vec![[0, 1, 9]]),
            Err(GridError::NodeOutOfRange { node: 9, .. })
        ));
    }

    #[test]
    fn distance_to_a_triangle_covers_faces_edges_and_corners() {
        let v = [Vector3::zeros(), Vector3::x(), Vector3::y()];
        let d = |x: f64, y: f64, z: f64| point_triangle_distance(Vector3::new(x, y, z), &v);
        assert!((d(0.2, 0.2, 0.5) - 0.5).abs() < 1e-15);
        assert!((d(-1.0, -1.0, 0.0) - 2f64.sqrt()).abs() < 1e-15);
        assert!((d(0.5, -0.3, 0.4) - 0.5).abs() < 1e-15);
        assert!((d(1.0, 1.0, 0.0) - 0.5f64.sqrt()).abs() < 1e-15);
    }
}
