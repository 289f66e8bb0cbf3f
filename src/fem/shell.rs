//! Four-node flat shell element: membrane + Mindlin plate bending + drilling rotation, with
//! the geometric stiffness of an isotropic membrane tension (paper eq. 9).
//!
//! Formulation, and why:
//! - Membrane: bilinear Q4 enriched with Wilson-Taylor incompatible modes (QM6), condensed
//!   at element level. Plain Q4 locks in in-plane bending, which the soundbox walls do at
//!   their folds; QM6 passes the patch test and bends exactly on rectangles.
//! - Bending: MITC4 (Bathe-Dvorkin): Mindlin plate with assumed covariant transverse shear
//!   tied at edge midpoints. It does not shear-lock for the thin skin (span/thickness ≈ 100)
//!   yet stays exact for the thick bridge, and it needs no reduced-integration hourglass fix.
//! - Drilling: the Hughes-Brezzi penalty `γ h ∫ (θz - ω)² dA`, `ω = (v,x - u,y)/2`, with
//!   `γ = G`. It ties the nodal drilling rotation to the membrane's own rotation, which is what
//!   makes a fold (hexagonal box corner, bridge on skin) transmit moment correctly.
//! - Mass: consistent, with rotary inertia `ρh³/12` on all three rotations so `M` stays
//!   positive definite; the rotational modes it adds lie in the MHz range.
//!
//! Local DOF order per node: `u, v, w, θx, θy, θz`; nodes counter-clockwise about the normal.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// 24x24 element matrix.
pub type ShellMatrix = SMatrix<f64, 24, 24>;

/// Material, thickness and prestress of a shell, in SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShellSection {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Volume density ρ (kg/m³).
    pub density: f64,
    /// Thickness h (m).
    pub thickness: f64,
    /// Isotropic membrane tension T_H (N/m); zero for an ordinary shell.
    pub tension: f64,
}

impl ShellSection {
    /// Flexural rigidity D = E h³ / (12 (1 - ν²)).
    pub fn flexural_rigidity(&self) -> f64 {
        self.youngs_modulus * self.thickness.powi(3) / (12.0 * (1.0 - self.poisson_ratio.powi(2)))
    }

    /// Shear modulus G = E / (2 (1 + ν)).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Mass per unit area ρh (kg/m²).
    pub fn areal_density(&self) -> f64 {
        self.density * self.thickness
    }
}

/// Mindlin shear correction factor.
const SHEAR_CORRECTION: f64 = 5.0 / 6.0;
/// Drilling penalty as a multiple of G (Hughes & Brezzi 1989 recommend γ = G).
const DRILLING_PENALTY: f64 = 1.0;

const NODE_XI: [f64; 4] = [-1.0, 1.0, 1.0, -1.0];
const NODE_ETA: [f64; 4] = [-1.0, -1.0, 1.0, 1.0];
const GAUSS: f64 = 0.577_350_269_189_625_8; // 1/√3

fn gauss_points() -> [(f64, f64); 4] {
    [
        (-GAUSS, -GAUSS),
        (GAUSS, -GAUSS),
        (GAUSS, GAUSS),
        (-GAUSS, GAUSS),
    ]
}

/// Bilinear shape functions and their natural derivatives at (ξ, η).
struct Shape {
    n: [f64; 4],
    dxi: [f64; 4],
    deta: [f64; 4],
}

fn shape(xi: f64, eta: f64) -> Shape {
    let mut s = Shape {
        n: [0.0; 4],
        dxi: [0.0; 4],
        deta: [0.0; 4],
    };
    for i in 0..4 {
        let (a, b) = (NODE_XI[i], NODE_ETA[i]);
        s.n[i] = 0.25 * (1.0 + a * xi) * (1.0 + b * eta);
        s.dxi[i] = 0.25 * a * (1.0 + b * eta);
        s.deta[i] = 0.25 * b * (1.0 + a * xi);
    }
    s
}

/// Jacobian `[[x_ξ, y_ξ], [x_η, y_η]]`.
fn jacobian(s: &Shape, x: &[f64; 4], y: &[f64; 4]) -> nalgebra::Matrix2<f64> {
    let mut j = nalgebra::Matrix2::zeros();
    for i in 0..4 {
        j[(0, 0)] += s.dxi[i] * x[i];
        j[(0, 1)] += s.dxi[i] * y[i];
        j[(1, 0)] += s.deta[i] * x[i];
        j[(1, 1)] += s.deta[i] * y[i];
    }
    j
}

/// Cartesian derivatives `(N,x, N,y)` from the inverse Jacobian.
fn cartesian(s: &Shape, jinv: &nalgebra::Matrix2<f64>) -> ([f64; 4], [f64; 4]) {
    let mut dx = [0.0; 4];
    let mut dy = [0.0; 4];
    for i in 0..4 {
        dx[i] = jinv[(0, 0)] * s.dxi[i] + jinv[(0, 1)] * s.deta[i];
        dy[i] = jinv[(1, 0)] * s.dxi[i] + jinv[(1, 1)] * s.deta[i];
    }
    (dx, dy)
}

fn dof(node: usize, k: usize) -> usize {
    6 * node + k
}

/// Adds `scale · bᵀ D b` for rows of `b` over the 24 local DOFs.
fn add_btdb<const R: usize>(
    k: &mut ShellMatrix,
    b: &SMatrix<f64, R, 24>,
    d: &SMatrix<f64, R, R>,
    scale: f64,
) {
    *k += b.transpose() * d * b * scale;
}

/// Local membrane stiffness with incompatible modes condensed out.
fn membrane(sec: &ShellSection, x: &[f64; 4], y: &[f64; 4], k: &mut ShellMatrix) -> Option<()> {
    let nu = sec.poisson_ratio;
    let c = sec.youngs_modulus * sec.thickness / (1.0 - nu * nu);
    let d = Matrix3::new(
        c,
        c * nu,
        0.0,
        c * nu,
        c,
        0.0,
        0.0,
        0.0,
        c * 0.5 * (1.0 - nu),
    );
    // Taylor's fix: incompatible-mode gradients use the centre Jacobian, scaled by det J0 /
    // det J, so the element passes the patch test on distorted shapes.
    let j0 = jacobian(&shape(0.0, 0.0), x, y);
    let j0inv = j0.try_inverse()?;
    let det0 = j0.determinant();
    let mut kcc = SMatrix::<f64, 8, 8>::zeros();
    let mut kci = SMatrix::<f64, 8, 4>::zeros();
    let mut kii = SMatrix::<f64, 4, 4>::zeros();
    for (xi, eta) in gauss_points() {
        let s = shape(xi, eta);
        let j = jacobian(&s, x, y);
        let det = j.determinant();
        let jinv = j.try_inverse()?;
        let (dx, dy) = cartesian(&s, &jinv);
        let mut bc = SMatrix::<f64, 3, 8>::zeros();
        for i in 0..4 {
            bc[(0, 2 * i)] = dx[i];
            bc[(1, 2 * i + 1)] = dy[i];
            bc[(2, 2 * i)] = dy[i];
            bc[(2, 2 * i + 1)] = dx[i];
        }
        // Bubble modes (1 - ξ²), (1 - η²) for u and v.
        let nat = [(-2.0 * xi, 0.0), (0.0, -2.0 * eta)];
        let mut bi = SMatrix::<f64, 3, 4>::zeros();
        for (m, (dxi, deta)) in nat.iter().enumerate() {
            let gx = (j0inv[(0, 0)] * dxi + j0inv[(0, 1)] * deta) * det0 / det;
            let gy = (j0inv[(1, 0)] * dxi + j0inv[(1, 1)] * deta) * det0 / det;
            bi[(0, 2 * m)] = gx;
            bi[(1, 2 * m + 1)] = gy;
            bi[(2, 2 * m)] = gy;
            bi[(2, 2 * m + 1)] = gx;
        }
        kcc += bc.transpose() * d * bc * det;
        kci += bc.transpose() * d * bi * det;
        kii += bi.transpose() * d * bi * det;
    }
    let kii_inv = kii.try_inverse()?;
    let kc = kcc - kci * kii_inv * kci.transpose();
    for a in 0..4 {
        for b in 0..4 {
            for p in 0..2 {
                for q in 0..2 {
                    k[(dof(a, p), dof(b, q))] += kc[(2 * a + p, 2 * b + q)];
                }
            }
        }
    }
    Some(())
}

/// Rows of the covariant transverse shear strains `(γ_ξ, γ_η)` at (ξ, η), over all DOFs.
fn covariant_shear(x: &[f64; 4], y: &[f64; 4], xi: f64, eta: f64) -> SMatrix<f64, 2, 24> {
    let s = shape(xi, eta);
    let j = jacobian(&s, x, y);
    let mut b = SMatrix::<f64, 2, 24>::zeros();
    // γ_ξ = w,ξ + θy x,ξ - θx y,ξ (from u = z θy, v = -z θx); likewise for η.
    for i in 0..4 {
        b[(0, dof(i, 2))] = s.dxi[i];
        b[(0, dof(i, 4))] = s.n[i] * j[(0, 0)];
        b[(0, dof(i, 3))] = -s.n[i] * j[(0, 1)];
        b[(1, dof(i, 2))] = s.deta[i];
        b[(1, dof(i, 4))] = s.n[i] * j[(1, 0)];
        b[(1, dof(i, 3))] = -s.n[i] * j[(1, 1)];
    }
    b
}

/// Local MITC4 plate stiffness (bending + assumed transverse shear).
fn plate(sec: &ShellSection, x: &[f64; 4], y: &[f64; 4], k: &mut ShellMatrix) -> Option<()> {
    let nu = sec.poisson_ratio;
    let dflex = sec.flexural_rigidity();
    let db = Matrix3::new(1.0, nu, 0.0, nu, 1.0, 0.0, 0.0, 0.0, 0.5 * (1.0 - nu)) * dflex;
    let gs = SHEAR_CORRECTION * sec.shear_modulus() * sec.thickness;
    let ds = nalgebra::Matrix2::identity() * gs;
    // Tying points A (0, 1), B (-1, 0), C (0, -1), D (1, 0).
    let tie_a = covariant_shear(x, y, 0.0, 1.0);
    let tie_b = covariant_shear(x, y, -1.0, 0.0);
    let tie_c = covariant_shear(x, y, 0.0, -1.0);
    let tie_d = covariant_shear(x, y, 1.0, 0.0);
    for (xi, eta) in gauss_points() {
        let s = shape(xi, eta);
        let j = jacobian(&s, x, y);
        let det = j.determinant();
        let jinv = j.try_inverse()?;
        let (dx, dy) = cartesian(&s, &jinv);
        let mut bb = SMatrix::<f64, 3, 24>::zeros();
        for i in 0..4 {
            // κx = θy,x ; κy = -θx,y ; κxy = θy,y - θx,x
            bb[(0, dof(i, 4))] = dx[i];
            bb[(1, dof(i, 3))] = -dy[i];
            bb[(2, dof(i, 4))] = dy[i];
            bb[(2, dof(i, 3))] = -dx[i];
        }
        add_btdb(k, &bb, &db, det);

        let mut cov = SMatrix::<f64, 2, 24>::zeros();
        cov.set_row(
            0,
            &(tie_a.row(0) * (0.5 * (1.0 + eta)) + tie_c.row(0) * (0.5 * (1.0 - eta))),
        );
        cov.set_row(
            1,
            &(tie_d.row(1) * (0.5 * (1.0 + xi)) + tie_b.row(1) * (0.5 * (1.0 - xi))),
        );
        let bs = jinv * cov;
        add_btdb(k, &bs, &ds, det);
    }
    Some(())
}

/// Drilling penalty tying θz to the membrane rotation ω.
fn drilling(sec: &ShellSection, x: &[f64; 4], y: &[f64; 4], k: &mut ShellMatrix) -> Option<()> {
    let gamma = DRILLING_PENALTY * sec.shear_modulus() * sec.thickness;
    let d = SMatrix::<f64, 1, 1>::new(gamma);
    for (xi, eta) in gauss_points() {
        let s = shape(xi, eta);
        let j = jacobian(&s, x, y);
        let det = j.determinant();
        let jinv = j.try_inverse()?;
        let (dx, dy) = cartesian(&s, &jinv);
        let mut b = SMatrix::<f64, 1, 24>::zeros();
        for i in 0..4 {
            b[(0, dof(i, 0))] = 0.5 * dy[i];
            b[(0, dof(i, 1))] = -0.5 * dx[i];
            b[(0, dof(i, 5))] = s.n[i];
        }
        add_btdb(k, &b, &d, det);
    }
    Some(())
}

/// Geometric stiffness `T_H ∫ ∇N·∇N dA` of the out-of-plane displacement.
fn tension(sec: &ShellSection, x: &[f64; 4], y: &[f64; 4], k: &mut ShellMatrix) -> Option<()> {
    if sec.tension == 0.0 {
        return Some(());
    }
    for (xi, eta) in gauss_points() {
        let s = shape(xi, eta);
        let j = jacobian(&s, x, y);
        let det = j.determinant();
        let jinv = j.try_inverse()?;
        let (dx, dy) = cartesian(&s, &jinv);
        for a in 0..4 {
            for b in 0..4 {
                k[(dof(a, 2), dof(b, 2))] += sec.tension * (dx[a] * dx[b] + dy[a] * dy[b]) * det;
            }
        }
    }
    Some(())
}

/// Local consistent mass.
fn mass(sec: &ShellSection, x: &[f64; 4], y: &[f64; 4]) -> ShellMatrix {
    let rho_h = sec.areal_density();
    let rotary = sec.density * sec.thickness.powi(3) / 12.0;
    let mut m = ShellMatrix::zeros();
    for (xi, eta) in gauss_points() {
        let s = shape(xi, eta);
        let det = jacobian(&s, x, y).determinant();
        for a in 0..4 {
            for b in 0..4 {
                let nn = s.n[a] * s.n[b] * det;
                for c in 0..3 {
                    m[(dof(a, c), dof(b, c))] += rho_h * nn;
                    m[(dof(a, 3 + c), dof(b, 3 + c))] += rotary * nn;
                }
            }
        }
    }
    m
}

/// Local frame of a (nearly) flat quad: rows are `e_x`, `e_y`, normal; plus the nodes'
/// in-plane coordinates about the centroid.
pub fn local_frame(p: &[Vector3<f64>; 4]) -> (Matrix3<f64>, [f64; 4], [f64; 4]) {
    let normal = (p[2] - p[0]).cross(&(p[3] - p[1])).normalize();
    let ex = (p[1] - p[0]) + (p[2] - p[3]);
    let ex = (ex - normal * normal.dot(&ex)).normalize();
    let ey = normal.cross(&ex);
    let c = (p[0] + p[1] + p[2] + p[3]) / 4.0;
    let mut x = [0.0; 4];
    let mut y = [0.0; 4];
    for i in 0..4 {
        x[i] = (p[i] - c).dot(&ex);
        y[i] = (p[i] - c).dot(&ey);
    }
    (
        Matrix3::from_rows(&[ex.transpose(), ey.transpose(), normal.transpose()]),
        x,
        y,
    )
}

/// Stiffness split in its parts, each in the local frame.
pub struct LocalShell {
    /// Elastic stiffness: membrane, bending, shear, drilling.
    pub elastic: ShellMatrix,
    /// Geometric stiffness of the membrane tension.
    pub geometric: ShellMatrix,
    /// Consistent mass.
    pub mass: ShellMatrix,
}

/// Local matrices of a quad with in-plane node coordinates `x`, `y`; `None` for a
/// degenerate quad (collapsed, inverted or crossing itself, or an incompatible-mode block
/// that cannot be inverted).
pub fn local_matrices(sec: &ShellSection, x: &[f64; 4], y: &[f64; 4]) -> Option<LocalShell> {
    // A collapsed, inverted or self-crossing quad has a Jacobian that vanishes, turns
    // negative or is not a number somewhere inside it.
    let sound = |(xi, eta): (f64, f64)| {
        let det = jacobian(&shape(xi, eta), x, y).determinant();
        det.is_finite() && det > 0.0
    };
    if !(sound((0.0, 0.0)) && gauss_points().into_iter().all(sound)) {
        return None;
    }
    let mut elastic = ShellMatrix::zeros();
    membrane(sec, x, y, &mut elastic)?;
    plate(sec, x, y, &mut elastic)?;
    drilling(sec, x, y, &mut elastic)?;
    let mut geometric = ShellMatrix::zeros();
    tension(sec, x, y, &mut geometric)?;
    Some(LocalShell {
        elastic,
        geometric,
        mass: mass(sec, x, y),
    })
}

/// `Tᵀ A T` with `T = diag(R, ..., R)` (8 blocks).
pub fn to_global(local: &ShellMatrix, r: &Matrix3<f64>) -> ShellMatrix {
    let mut t = ShellMatrix::zeros();
    for b in 0..8 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(r);
    }
    t.transpose() * local * t
}

/// Global stiffness (elastic + tension) and mass of a quad with corner positions `p`;
/// `None` for a degenerate quad.
pub fn element_matrices(
    sec: &ShellSection,
    p: &[Vector3<f64>; 4],
) -> Option<(ShellMatrix, ShellMatrix)> {
    let (r, x, y) = local_frame(p);
    let l = local_matrices(sec, &x, &y)?;
    Some((
        to_global(&(l.elastic + l.geometric), &r),
        to_global(&l.mass, &r),
    ))
}

/// Area of the quad (exact for a flat quad: two triangles).
pub fn area(p: &[Vector3<f64>; 4]) -> f64 {
    0.5 * ((p[1] - p[0]).cross(&(p[2] - p[0])).norm() + (p[2] - p[0]).cross(&(p[3] - p[0])).norm())
}

/// A 24-vector of nodal DOFs, for tests and probes.
pub type ShellVector = SVector<f64, 24>;

#[cfg(test)]
mod tests {
    use super::*;

    fn skin() -> ShellSection {
        ShellSection {
            youngs_modulus: 2e9,
            poisson_ratio: 0.35,
            density: 700.0,
            thickness: 0.8e-3,
            tension: 1176.0,
        }
    }

    fn distorted() -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.012, 0.001, 0.0),
            Vector3::new(0.013, 0.011, 0.0),
            Vector3::new(-0.001, 0.009, 0.0),
        ]
    }

    /// Rank of the elastic stiffness: 24 DOFs minus the 6 rigid-body modes.
    #[test]
    fn elastic_stiffness_has_exactly_six_rigid_body_modes() {
        let (r, x, y) = local_frame(&distorted());
        let l = local_matrices(
            &ShellSection {
                tension: 0.0,
                ..skin()
            },
            &x,
            &y,
        )
        .expect("a sound quad");
        let k = to_global(&l.elastic, &r);
        let eig = k.symmetric_eigen();
        let mut ev: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        ev.sort_by(f64::total_cmp);
        let scale = ev[23];
        assert!(ev[5].abs() < 1e-10 * scale, "rigid modes: {:?}", &ev[..7]);
        assert!(
            ev[6] > 1e-8 * scale,
            "spurious zero-energy mode: {:?}",
            &ev[..8]
        );
    }

    #[test]
    fn rigid_rotation_is_strain_free() {
        let p = distorted();
        let (k, _) = element_matrices(
            &ShellSection {
                tension: 0.0,
                ..skin()
            },
            &p,
        )
        .expect("a sound quad");
        let omega = Vector3::new(0.2, -0.4, 0.3);
        let mut u = ShellVector::zeros();
        for (i, pi) in p.iter().enumerate() {
            let d = omega.cross(pi);
            for a in 0..3 {
                u[6 * i + a] = d[a];
                u[6 * i + 3 + a] = omega[a];
            }
        }
        assert!((k * u).norm() < 1e-9 * k.norm() * u.norm());
    }

    #[test]
    fn membrane_patch_constant_strain_is_exact() {
        // A linear in-plane field u = a x + b y, v = c x + d y stores (area · εᵀ C ε / 2).
        let p = distorted();
        let sec = ShellSection {
            tension: 0.0,
            ..skin()
        };
        let (_, x, y) = local_frame(&p);
        let l = local_matrices(&sec, &x, &y).expect("a sound quad");
        let (a, b, c, d) = (1e-3, 2e-4, -3e-4, 5e-4);
        let mut u = ShellVector::zeros();
        for i in 0..4 {
            u[6 * i] = a * x[i] + b * y[i];
            u[6 * i + 1] = c * x[i] + d * y[i];
            u[6 * i + 5] = 0.5 * (c - b); // the rigid rotation of the field
        }
        let energy: f64 = 0.5 * (u.transpose() * l.elastic * u)[0];
        let nu = sec.poisson_ratio;
        let cm = sec.youngs_modulus * sec.thickness / (1.0 - nu * nu);
        let (ex, ey, gxy) = (a, d, b + c);
        let density =
            0.5 * cm * (ex * ex + ey * ey + 2.0 * nu * ex * ey + 0.5 * (1.0 - nu) * gxy * gxy);
        let expected = density * area(&p);
        assert!(
            (energy - expected).abs() < 1e-9 * expected,
            "{energy} vs {expected}"
        );
    }

    #[test]
    fn mass_sums_to_element_mass() {
        let p = distorted();
        let sec = skin();
        let (_, m) = element_matrices(&sec, &p).expect("a sound quad");
        let mut u = ShellVector::zeros();
        for i in 0..4 {
            u[6 * i + 2] = 1.0;
        }
        let total: f64 = (u.transpose() * m * u)[0];
        let expected = sec.areal_density() * area(&p);
        assert!((total - expected).abs() < 1e-12 * expected);
    }

    /// A quad whose corners fall on a line, or one that crosses itself (a bow tie, whose
    /// two triangles still have an area), has no sound Jacobian: the element says so (and
    /// assembly reports it as degenerate) instead of panicking or returning NaN.
    #[test]
    fn collapsed_and_crossed_quads_are_refused() {
        let v = |x: f64, y: f64| Vector3::new(x, y, 0.0);
        let line = [v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0), v(3.0, 0.0)];
        let bow_tie = [v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)];
        assert!(area(&bow_tie) > 0.0);
        for p in [line, bow_tie] {
            assert!(element_matrices(&skin(), &p).is_none(), "{p:?}");
        }
        assert!(
            element_matrices(
                &skin(),
                &[v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)]
            )
            .is_some()
        );
    }
}
