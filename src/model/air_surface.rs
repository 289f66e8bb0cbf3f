//! The skin and soundbox walls meshed for the air alone, at a size the BEM needs rather than
//! the one the shells need: the structure's mesh is finer than sound at 5 kHz asks for
//! (λ/6 = 11 mm), and the BEM's cost goes as the square of its triangles.

use super::dimensions::Dimensions;
use crate::acoustics::{Grid, GridError};
use crate::fem::Mesh;
use crate::fem::meshgen::{NodePool, quad_patch};

/// The skin (part 0) and the six walls (part 1), no element longer than about `h` (m), on the
/// same surfaces as the structural mesh: the hexagon of [`Dimensions::hex_radius`] at z = 0,
/// open at z = −`box_depth`. The skin's normal points to the listener (+z).
pub fn air_surface(dims: &Dimensions, h: f64) -> Result<Grid, GridError> {
    let r = dims.hex_radius();
    // At least two elements a side; `h` is clamped to keep the count finite.
    let h = h.clamp(1e-4 * r, r);
    let across = ((2.0 * r / h).ceil() as usize).max(2);
    let side = ((r / h).ceil() as usize).max(2);
    let depth = ((dims.box_depth / h).ceil() as usize).max(2);
    let vertex = |k: usize, z: f64| dims.hex_vertex(k, z);
    let mut mesh = Mesh::default();
    let mut pool = NodePool::default();
    // Two trapezoids meeting on y = 0, counter-clockwise about +z; the flats at top (1-2)
    // and bottom (4-5) carry the `across` divisions, as the structural mesh's do.
    quad_patch(
        &mut mesh,
        &mut pool,
        [
            vertex(3, 0.0),
            vertex(0, 0.0),
            vertex(1, 0.0),
            vertex(2, 0.0),
        ],
        across,
        side,
        0,
        0,
    );
    quad_patch(
        &mut mesh,
        &mut pool,
        [
            vertex(3, 0.0),
            vertex(4, 0.0),
            vertex(5, 0.0),
            vertex(0, 0.0),
        ],
        side,
        across,
        0,
        0,
    );
    for k in 0..6 {
        let (a, b) = (k, (k + 1) % 6);
        let along = if k == 1 || k == 4 { across } else { side };
        quad_patch(
            &mut mesh,
            &mut pool,
            [
                vertex(a, 0.0),
                vertex(b, 0.0),
                vertex(b, -dims.box_depth),
                vertex(a, -dims.box_depth),
            ],
            along,
            depth,
            0,
            1,
        );
    }
    // The first skin triangle is counter-clockwise about +z; the rest are turned to agree.
    Grid::from_shells(&mesh, &[0, 1])
}
