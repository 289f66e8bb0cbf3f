//! Two-node 3-D beam element: cubic Hermite bending in both planes, linear axial and
//! torsion, consistent mass, and the geometric stiffness of an axial tension (paper eqs. 5-8).
//!
//! Local DOF order per node: `u, v, w, θx, θy, θz` with `x` along the beam. Bending in the
//! x-y plane uses `(v, θz)` with `θz = dv/dx`; in the x-z plane `(w, θy)` with `θy = -dw/dx`.
//! Rotary inertia of bending is left out, as in eqs. 6-7.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// 12x12 element matrix in the local or global frame.
pub type BeamMatrix = SMatrix<f64, 12, 12>;

/// Cross-section and material of a beam, in SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamSection {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν; the shear modulus is `E / (2 (1 + ν))`.
    pub poisson_ratio: f64,
    /// Volume density ρ (kg/m³).
    pub density: f64,
    /// Cross-sectional area S (m²).
    pub area: f64,
    /// Second moment of area about the local y axis, I_y (m⁴): resists bending in x-z.
    pub i_y: f64,
    /// Second moment of area about the local z axis, I_z (m⁴): resists bending in x-y.
    pub i_z: f64,
    /// Polar moment of area I_p (m⁴), used for torsional stiffness and inertia (eq. 8).
    pub i_p: f64,
    /// Axial tension T (N); zero for an ordinary beam.
    pub tension: f64,
}

impl BeamSection {
    /// Shear modulus G = E / (2 (1 + ν)).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Mass per unit length ρS (kg/m).
    pub fn linear_density(&self) -> f64 {
        self.density * self.area
    }

    /// A solid circular section of diameter `d`.
    pub fn circular(d: f64, youngs_modulus: f64, poisson_ratio: f64, density: f64) -> Self {
        let r = 0.5 * d;
        let i = std::f64::consts::PI * r.powi(4) / 4.0;
        Self {
            youngs_modulus,
            poisson_ratio,
            density,
            area: std::f64::consts::PI * r * r,
            i_y: i,
            i_z: i,
            i_p: 2.0 * i,
            tension: 0.0,
        }
    }
}

/// Bending block of the x-y plane for `(v1, θz1, v2, θz2)`; the x-z plane flips the sign of
/// the terms coupling a displacement to a rotation (`sign = -1`).
fn hermite_block(a: [[f64; 4]; 4], sign: f64) -> [[f64; 4]; 4] {
    let s = [1.0, sign, 1.0, sign];
    let mut out = a;
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] *= s[i] * s[j];
        }
    }
    out
}

fn scatter_block(m: &mut BeamMatrix, idx: [usize; 4], b: [[f64; 4]; 4], scale: f64) {
    for i in 0..4 {
        for j in 0..4 {
            m[(idx[i], idx[j])] += scale * b[i][j];
        }
    }
}

fn scatter_bar(m: &mut BeamMatrix, a: usize, b: usize, diag: f64, off: f64) {
    m[(a, a)] += diag;
    m[(b, b)] += diag;
    m[(a, b)] += off;
    m[(b, a)] += off;
}

/// DOF indices of the x-y bending plane `(v1, θz1, v2, θz2)`.
const PLANE_XY: [usize; 4] = [1, 5, 7, 11];
/// DOF indices of the x-z bending plane `(w1, θy1, w2, θy2)`.
const PLANE_XZ: [usize; 4] = [2, 4, 8, 10];

/// Local elastic stiffness plus the geometric stiffness of the section's tension.
pub fn local_stiffness(s: &BeamSection, len: f64) -> BeamMatrix {
    let l = len;
    let mut k = BeamMatrix::zeros();
    let ea = s.youngs_modulus * s.area / l;
    scatter_bar(&mut k, 0, 6, ea, -ea);
    let gj = s.shear_modulus() * s.i_p / l;
    scatter_bar(&mut k, 3, 9, gj, -gj);

    let bend = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
    ];
    let l3 = l * l * l;
    scatter_block(&mut k, PLANE_XY, bend, s.youngs_modulus * s.i_z / l3);
    scatter_block(
        &mut k,
        PLANE_XZ,
        hermite_block(bend, -1.0),
        s.youngs_modulus * s.i_y / l3,
    );

    if s.tension != 0.0 {
        // Consistent geometric stiffness ∫ T N'ᵀ N' dx of the cubic Hermite shape functions.
        let geo = [
            [36.0, 3.0 * l, -36.0, 3.0 * l],
            [3.0 * l, 4.0 * l * l, -3.0 * l, -l * l],
            [-36.0, -3.0 * l, 36.0, -3.0 * l],
            [3.0 * l, -l * l, -3.0 * l, 4.0 * l * l],
        ];
        let g = s.tension / (30.0 * l);
        scatter_block(&mut k, PLANE_XY, geo, g);
        scatter_block(&mut k, PLANE_XZ, hermite_block(geo, -1.0), g);
    }
    k
}

/// Local consistent mass matrix.
pub fn local_mass(s: &BeamSection, len: f64) -> BeamMatrix {
    let l = len;
    let mut m = BeamMatrix::zeros();
    let rho_a_l = s.linear_density() * l;
    scatter_bar(&mut m, 0, 6, rho_a_l / 3.0, rho_a_l / 6.0);
    let rho_ip_l = s.density * s.i_p * l;
    scatter_bar(&mut m, 3, 9, rho_ip_l / 3.0, rho_ip_l / 6.0);
    let bend = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
    ];
    scatter_block(&mut m, PLANE_XY, bend, rho_a_l / 420.0);
    scatter_block(&mut m, PLANE_XZ, hermite_block(bend, -1.0), rho_a_l / 420.0);
    m
}

/// Rotation whose rows are the local axes (x along `p1 - p0`, y as close to `up` as the
/// beam allows), so `local = R · global`.
pub fn local_frame(p0: Vector3<f64>, p1: Vector3<f64>, up: Vector3<f64>) -> Matrix3<f64> {
    let ex = (p1 - p0).normalize();
    let mut ey = up - ex * ex.dot(&up);
    if ey.norm() < 1e-9 * up.norm().max(1.0) {
        // `up` is parallel to the beam: any perpendicular will do.
        let trial = if ex.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        ey = trial - ex * ex.dot(&trial);
    }
    let ey = ey.normalize();
    let ez = ex.cross(&ey);
    Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()])
}

/// `Tᵀ A T` with `T = diag(R, R, R, R)`: a local 12x12 matrix in global axes.
pub fn to_global(local: &BeamMatrix, r: &Matrix3<f64>) -> BeamMatrix {
    let mut t = BeamMatrix::zeros();
    for b in 0..4 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(r);
    }
    t.transpose() * local * t
}

/// Global stiffness and mass of one beam element.
pub fn element_matrices(
    s: &BeamSection,
    p0: Vector3<f64>,
    p1: Vector3<f64>,
    up: Vector3<f64>,
) -> (BeamMatrix, BeamMatrix) {
    element_matrices_released(s, p0, p1, up, [false, false])
}

/// As [`element_matrices`], with the bending moment released (a hinge) at the ends marked
/// `true`: the element's end rotations about its local y and z axes become internal and are
/// condensed out, statically for K and by the same (Guyan) transform for M. The twist stays
/// attached. This is how a string resting on a bridge crest or held by the nut can pivot
/// there instead of being clamped by its own bending stiffness.
pub fn element_matrices_released(
    s: &BeamSection,
    p0: Vector3<f64>,
    p1: Vector3<f64>,
    up: Vector3<f64>,
    released: [bool; 2],
) -> (BeamMatrix, BeamMatrix) {
    let len = (p1 - p0).norm();
    let r = local_frame(p0, p1, up);
    let (mut k, mut m) = (local_stiffness(s, len), local_mass(s, len));
    let internal: Vec<usize> = [(0, [4, 5]), (1, [10, 11])]
        .iter()
        .filter(|(end, _)| released[*end])
        .flat_map(|(_, dofs)| *dofs)
        .collect();
    if !internal.is_empty() {
        (k, m) = condense(&k, &m, &internal);
    }
    (to_global(&k, &r), to_global(&m, &r))
}

/// Eliminates the DOFs `internal` (static condensation; Guyan for the mass). The returned
/// matrices have zero rows and columns there.
fn condense(k: &BeamMatrix, m: &BeamMatrix, internal: &[usize]) -> (BeamMatrix, BeamMatrix) {
    use nalgebra::DMatrix;
    let kept: Vec<usize> = (0..12).filter(|i| !internal.contains(i)).collect();
    let sub = |a: &BeamMatrix, rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
    };
    let kcc = sub(k, internal, internal);
    let kck = sub(k, internal, &kept);
    let kcc_inv = kcc
        .try_inverse()
        .expect("released rotations have bending stiffness");
    // Full DOFs as a function of the kept ones: x = T x_kept.
    let mut t = DMatrix::<f64>::zeros(12, kept.len());
    for (j, &i) in kept.iter().enumerate() {
        t[(i, j)] = 1.0;
    }
    let slave = -(&kcc_inv * &kck);
    for (r, &i) in internal.iter().enumerate() {
        for j in 0..kept.len() {
            t[(i, j)] = slave[(r, j)];
        }
    }
    let to_dense = |a: &BeamMatrix| DMatrix::from_fn(12, 12, |i, j| a[(i, j)]);
    let kr = t.transpose() * to_dense(k) * &t;
    let mr = t.transpose() * to_dense(m) * &t;
    let mut k_out = BeamMatrix::zeros();
    let mut m_out = BeamMatrix::zeros();
    for (a, &i) in kept.iter().enumerate() {
        for (b, &j) in kept.iter().enumerate() {
            k_out[(i, j)] = kr[(a, b)];
            m_out[(i, j)] = mr[(a, b)];
        }
    }
    (k_out, m_out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> BeamSection {
        BeamSection {
            tension: 50.0,
            ..BeamSection::circular(0.3e-3, 200e9, 0.3, 7800.0)
        }
    }

    #[test]
    fn rigid_translation_has_no_strain_energy_and_full_mass() {
        let s = section();
        let (k, m) = element_matrices(
            &s,
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(0.4, -0.1, 0.5),
            Vector3::z(),
        );
        let mut u = SMatrix::<f64, 12, 1>::zeros();
        for node in 0..2 {
            u[6 * node] = 0.3;
            u[6 * node + 1] = -0.7;
            u[6 * node + 2] = 0.2;
        }
        let len = (Vector3::new(0.4, -0.1, 0.5) - Vector3::new(0.1, 0.2, 0.3)).norm();
        assert!((k * u).norm() < 1e-9 * k.norm());
        let kinetic: f64 = (u.transpose() * m * u)[0];
        let expected: f64 = s.linear_density() * len * (0.09 + 0.49 + 0.04);
        assert!((kinetic - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn rigid_rotation_has_no_elastic_energy() {
        // Without tension, a small rigid rotation about any axis is strain-free.
        let s = BeamSection {
            tension: 0.0,
            ..section()
        };
        let p0 = Vector3::new(0.0, 0.0, 0.0);
        let p1 = Vector3::new(0.2, 0.1, -0.05);
        let (k, _) = element_matrices(&s, p0, p1, Vector3::y());
        let omega = Vector3::new(0.3, -0.2, 0.5);
        let mut u = SMatrix::<f64, 12, 1>::zeros();
        for (node, p) in [p0, p1].iter().enumerate() {
            let d = omega.cross(p);
            for a in 0..3 {
                u[6 * node + a] = d[a];
                u[6 * node + 3 + a] = omega[a];
            }
        }
        assert!((k * u).norm() < 1e-9 * k.norm() * u.norm());
    }

    #[test]
    fn released_end_carries_no_moment() {
        // A cantilever element with a hinge at its tip: turning the tip costs nothing.
        let s = BeamSection {
            tension: 0.0,
            ..section()
        };
        let (k, _) = element_matrices_released(
            &s,
            Vector3::zeros(),
            Vector3::x() * 0.1,
            Vector3::y(),
            [false, true],
        );
        for i in [10, 11] {
            assert_eq!(k.row(i).norm(), 0.0);
        }
        // Tip deflection of a propped (hinged-end) element: stiffness 3EI/L³, not 12EI/L³.
        let l: f64 = 0.1;
        let ei = s.youngs_modulus * s.i_z;
        let k_tip = k[(7, 7)]; // node 0 clamped
        assert!(
            (k_tip / (3.0 * ei / l.powi(3)) - 1.0).abs() < 1e-9,
            "{k_tip}"
        );
    }

    #[test]
    fn matrices_are_symmetric() {
        let (k, m) = element_matrices(
            &section(),
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, 0.1),
            Vector3::x(),
        );
        assert!((k - k.transpose()).norm() < 1e-12 * k.norm());
        assert!((m - m.transpose()).norm() < 1e-12 * m.norm());
    }
}
