//! Surfaces with closed-form acoustics, for checking the BEM: a sphere, a disk, and a tube
//! closed at one end by a disk and open at the other.

use super::grid::{Grid, GridError};
use std::collections::HashMap;
use std::f64::consts::PI;

/// A sphere of radius `radius` about the origin: an icosahedron split `level` times, normals
/// outward. `20 * 4^level` triangles.
pub fn sphere(radius: f64, level: usize) -> Result<Grid, GridError> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut nodes: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .to_vec();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(usize, usize), usize> = HashMap::new();
        let mut mid = |a: usize, b: usize, nodes: &mut Vec<[f64; 3]>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (nodes[a], nodes[b]);
                nodes.push([0, 1, 2].map(|i| 0.5 * (p[i] + q[i])));
                nodes.len() - 1
            })
        };
        let mut next = Vec::with_capacity(4 * faces.len());
        for [a, b, c] in faces {
            let (ab, bc, ca) = (
                mid(a, b, &mut nodes),
                mid(b, c, &mut nodes),
                mid(c, a, &mut nodes),
            );
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    for p in &mut nodes {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        *p = p.map(|c| c * radius / r);
    }
    Grid::new(nodes, faces)
}

/// Joins two rings of nodes (each listed by increasing angle, closing on itself) with
/// triangles, counter-clockwise about +z when `inner` is nearer the axis or nearer z = 0.
fn zip_rings(
    inner: &[usize],
    inner_angle: &dyn Fn(usize) -> f64,
    outer: &[usize],
    outer_angle: &dyn Fn(usize) -> f64,
    out: &mut Vec<[usize; 3]>,
) {
    let (m, n) = (inner.len(), outer.len());
    let (mut i, mut j) = (0, 0);
    while i < m || j < n {
        // Advance on the ring whose next node comes first around the circle.
        let next_inner = inner_angle(i + 1);
        let next_outer = outer_angle(j + 1);
        if j < n && (i >= m || next_outer <= next_inner) {
            out.push([inner[i % m], outer[j % n], outer[(j + 1) % n]]);
            j += 1;
        } else {
            out.push([inner[i % m], outer[j % n], inner[(i + 1) % m]]);
            i += 1;
        }
    }
}

/// `count` nodes evenly around the circle of radius `r` at height `z`; returns their ids.
fn circle(nodes: &mut Vec<[f64; 3]>, r: f64, count: usize, z: f64) -> Vec<usize> {
    (0..count)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / count as f64;
            nodes.push([r * a.cos(), r * a.sin(), z]);
            nodes.len() - 1
        })
        .collect()
}

/// A flat disk of radius `radius` in the plane z = `z`, normal +z: `rings` rings of 6, 12, 18…
/// nodes about a centre node. Returns the nodes and triangles, and the outer ring's nodes.
fn disk_patch(
    radius: f64,
    rings: usize,
    z: f64,
    nodes: &mut Vec<[f64; 3]>,
    faces: &mut Vec<[usize; 3]>,
) -> Vec<usize> {
    let centre = nodes.len();
    nodes.push([0.0, 0.0, z]);
    let mut previous = vec![centre];
    for ring in 1..=rings {
        let count = 6 * ring;
        let r = radius * ring as f64 / rings as f64;
        let ids = circle(nodes, r, count, z);
        let prev_count = previous.len();
        let inner_angle = move |i: usize| 2.0 * PI * i as f64 / prev_count as f64;
        let outer_angle = move |j: usize| 2.0 * PI * j as f64 / count as f64;
        if ring == 1 {
            for k in 0..count {
                faces.push([centre, ids[k], ids[(k + 1) % count]]);
            }
        } else {
            zip_rings(&previous, &inner_angle, &ids, &outer_angle, faces);
        }
        previous = ids;
    }
    previous
}

/// A disk of radius `radius` in the plane z = 0, normal +z, with `rings` rings.
pub fn disk(radius: f64, rings: usize) -> Result<Grid, GridError> {
    let (mut nodes, mut faces) = (Vec::new(), Vec::new());
    disk_patch(radius, rings, 0.0, &mut nodes, &mut faces);
    Grid::new(nodes, faces)
}

/// A thin-walled circular tube of radius `radius` along z from 0 down to `-length`, closed at
/// z = 0 by a disk of `rings` rings (normal +z) and open at the bottom, with `along` rings of
/// wall elements. The closed end's triangles come first in the grid.
pub fn closed_tube(
    radius: f64,
    length: f64,
    rings: usize,
    along: usize,
) -> Result<Grid, GridError> {
    let (mut nodes, mut faces) = (Vec::new(), Vec::new());
    let rim = disk_patch(radius, rings, 0.0, &mut nodes, &mut faces);
    let around = rim.len();
    let mut previous = rim;
    for ring in 1..=along {
        let z = -length * ring as f64 / along as f64;
        let ids = circle(&mut nodes, radius, around, z);
        for k in 0..around {
            let (a, b) = (previous[k], previous[(k + 1) % around]);
            let (c, d) = (ids[k], ids[(k + 1) % around]);
            faces.push([a, c, d]);
            faces.push([a, d, b]);
        }
        previous = ids;
    }
    Grid::new(nodes, faces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_have_their_areas_and_rims() {
        let s = sphere(0.5, 3).unwrap();
        assert_eq!(s.triangles().len(), 1280);
        // Flat facets inscribed in the sphere: area short by O(h²), 0.5% at this level.
        let exact = 4.0 * PI * 0.25;
        assert!(
            (s.area() / exact - 1.0).abs() < 6e-3,
            "{}",
            s.area() / exact
        );
        assert!((0..s.node_count()).all(|n| !s.on_rim(n)));
        assert!(
            s.triangles()
                .iter()
                .all(|t| t.normal.dot(&t.centroid) > 0.0)
        );

        let d = disk(0.1, 8).unwrap();
        assert_eq!(d.triangles().len(), 6 * 64);
        let rim = (0..d.node_count()).filter(|&n| d.on_rim(n)).count();
        assert_eq!(rim, 48);
        assert!(d.triangles().iter().all(|t| t.normal.z > 0.999));
        assert!((d.area() / (PI * 0.01) - 1.0).abs() < 0.01);

        let t = closed_tube(0.04, 0.13, 4, 10).unwrap();
        assert!(t.triangles()[0].normal.z > 0.999);
        // The wall normals point out of the tube, agreeing with the end's +z.
        for tri in &t.triangles()[6 * 16..] {
            let radial = nalgebra::Vector3::new(tri.centroid.x, tri.centroid.y, 0.0).normalize();
            assert!(tri.normal.dot(&radial) > 0.99);
        }
        let open = (0..t.node_count()).filter(|&n| t.on_rim(n)).count();
        assert_eq!(open, 24);
    }
}
