//! The air seen by a structure's modes at one frequency. For modal velocity amplitudes `u`
//! (the structure's velocity `Σ_m u_m φ_m`), the BEM gives the jump `μ = W⁻¹ B u`, where
//! column `m` of `B` is mode `m`'s normal-velocity load `−(ψ_i, φ_m·n)`. Then
//!
//! - the air's force on mode `n` is `−(Z u)_n` with `Z = jωρ Bᵀ W⁻¹ B`, complex symmetric:
//!   its imaginary part is the added mass (×ω), its real part the radiation resistance;
//! - the pressure at a receiver `x` is `p = −jωρ e(x)ᵀ W⁻¹ B u`.
//!
//! This is the paper's "fully coupled vibro-acoustic system" in the structure's modal basis.

use super::double_layer;
use super::radiation::{Radiation, RadiationError};
use super::space::LinearSpace;
use faer::{Mat, c64};
use nalgebra::Vector3;

/// Modal velocity shapes on a grid: `shapes[m][node]`, the velocity of each grid node per
/// unit modal velocity of mode `m` (m/s per m/s). Nodes off the structure are zero.
pub type NodalShapes = [Vec<Vector3<f64>>];

/// `B`: column `m` is mode `m`'s normal-velocity load `−(ψ_i, φ_m·n)` on the free nodes.
pub fn velocity_loads(
    space: &LinearSpace,
    shapes: &NodalShapes,
) -> Result<Mat<c64>, RadiationError> {
    let grid = space.grid();
    let mut b = Mat::<c64>::zeros(space.dofs(), shapes.len());
    for (m, shape) in shapes.iter().enumerate() {
        if shape.len() != grid.node_count() {
            return Err(RadiationError::VelocityCount {
                got: shape.len(),
                nodes: grid.node_count(),
            });
        }
        for (t, tri) in grid.triangles().iter().enumerate() {
            let vn = tri.nodes.map(|n| shape[n].dot(&tri.normal));
            for (i, d) in space.triangle_dofs(t).iter().enumerate() {
                if let Some(d) = d {
                    // ∫ λ_i λ_m = A (1 + δ_im) / 12.
                    let sum = vn[0] + vn[1] + vn[2] + vn[i];
                    b[(*d, m)].re -= sum * tri.area / 12.0;
                }
            }
        }
    }
    Ok(b)
}

/// The air's load on the modes and their pressure at receivers, at one frequency.
#[derive(Clone, Debug)]
pub struct ModalLoad {
    pub frequency: f64,
    /// `Z[(n, m)]`: force on mode `n` per unit velocity of mode `m` (N·s/m), opposing.
    pub impedance: Mat<c64>,
    /// `pressure[(r, m)]`: pressure at receiver `r` per unit velocity of mode `m` (Pa·s/m).
    pub pressure: Mat<c64>,
}

impl ModalLoad {
    /// `½ Re(uᴴ Z u)`: the time-averaged power (W) the modes moving at the complex
    /// velocities `u` (one a mode, m/s) give the air.
    pub fn power(&self, u: &[c64]) -> f64 {
        let n = u.len();
        let mut work = c64::new(0.0, 0.0);
        for a in 0..n {
            for b in 0..n {
                work += u[a].conj() * self.impedance[(a, b)] * u[b];
            }
        }
        0.5 * work.re
    }

    /// Solves the BEM for every mode at once and projects back onto the modes.
    pub fn new(
        bem: &Radiation<'_>,
        shapes: &NodalShapes,
        receivers: &[Vector3<f64>],
        density: f64,
    ) -> Result<Self, RadiationError> {
        Ok(Self::with_jumps(bem, shapes, receivers, density)?.0)
    }

    /// [`ModalLoad::new`], and the jump of each mode (column `m`, one row a free node).
    pub fn with_jumps(
        bem: &Radiation<'_>,
        shapes: &NodalShapes,
        receivers: &[Vector3<f64>],
        density: f64,
    ) -> Result<(Self, Mat<c64>), RadiationError> {
        Self::of_loads(
            bem,
            &velocity_loads(bem.space(), shapes)?,
            receivers,
            density,
        )
    }

    /// [`ModalLoad::with_jumps`] for modes given by their loads `B` ([`velocity_loads`]),
    /// which a sweep builds once for all its frequencies.
    pub fn of_loads(
        bem: &Radiation<'_>,
        b: &Mat<c64>,
        receivers: &[Vector3<f64>],
        density: f64,
    ) -> Result<(Self, Mat<c64>), RadiationError> {
        let space = bem.space();
        let modes = b.ncols();
        let x = bem.solve_columns(b);
        if !x
            .col_iter()
            .all(|c| c.iter().all(|v| v.re.is_finite() && v.im.is_finite()))
        {
            return Err(RadiationError::Singular(bem.frequency()));
        }
        let jwr = c64::new(0.0, std::f64::consts::TAU * bem.frequency() * density);
        let impedance = (b.transpose() * &x) * faer::Scale(jwr);
        let mut pressure = Mat::<c64>::zeros(receivers.len(), modes);
        for (r, &at) in receivers.iter().enumerate() {
            bem.check_receiver(at)?;
            let e = double_layer::row(space, bem.wavenumber(), at);
            for m in 0..modes {
                let phi: c64 = e.iter().enumerate().map(|(d, v)| v * x[(d, m)]).sum();
                pressure[(r, m)] = -jwr * phi;
            }
        }
        let load = Self {
            frequency: bem.frequency(),
            impedance,
            pressure,
        };
        Ok((load, x))
    }
}
