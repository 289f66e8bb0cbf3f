//! One axis (transverse y_S or z_S, or axial x_S) of a string's playing segment as a
//! Craig-Bampton subsystem: fixed-interface modes `sin(nπx/L)` plus one static constraint
//! mode per coupled end (`1 - x/L` at the bridge, `x/L` at the nut). DESIGN.md "Pitch":
//! this basis matches a fine FEM reference to 0.001 cent with ten modes, where free-
//! interface modes are cents off with hundreds.
//!
//! Coordinates: `p_1..p_N` (unit modal mass), then `w_0` (bridge end) and, for an open
//! string, `w_L` (nut end). The mass matrix is an arrowhead (the constraint modes couple to
//! every sine mode by mass only), so the trapezoidal step solves it in O(N).

// Index loops here run over several arrays of one length at once, mirroring the matrix
// formulas; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

use super::modal_bank::TwoPole;

/// Physical constants of one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisSpec {
    /// Mass per length μ (kg/m).
    pub linear_density: f64,
    /// Wave stiffness: the tension T for a transverse axis, E·A for the axial one (N).
    pub stiffness: f64,
    /// Bending stiffness E·I (N m²); zero for the axial axis.
    pub bending: f64,
    /// Length L (m).
    pub length: f64,
    /// Whether the far end is coupled (open string at the nut) or held (a stopping finger).
    pub far_end_coupled: bool,
}

/// The subsystem, its trapezoidal (average-acceleration) step and its state.
#[derive(Clone, Debug)]
pub struct Segment {
    pub spec: AxisSpec,
    /// Angular frequencies of the fixed-interface modes (unwarped).
    pub omega: Vec<f64>,
    /// Prewarped ω² used by the step.
    omega2: Vec<f64>,
    /// Mass coupling of sine mode n to each end coordinate.
    m_end: Vec<[f64; 2]>,
    /// Constraint-mode mass and stiffness (2x2, or 1x1 in entry [0][0]).
    m_cc: [[f64; 2]; 2],
    k_cc: [[f64; 2]; 2],
    /// Reciprocal of the diagonal of S = M + h/2 C + h²/4 K over the sine modes.
    s_inv: Vec<f64>,
    /// 2ζω̃ per sine mode.
    damp: Vec<f64>,
    /// Schur complement of S on the end coordinates, inverted.
    head_inv: [[f64; 2]; 2],
    h: f64,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
}

impl Segment {
    /// Sine modes representable at `sample_rate`, each with damping ratio `zeta(ω)`.
    pub fn new(spec: AxisSpec, sample_rate: f64, zeta: impl Fn(f64) -> f64) -> Self {
        let (mu, l) = (spec.linear_density, spec.length);
        let h = 1.0 / sample_rate;
        let mut omega = Vec::new();
        for n in 1.. {
            let k = n as f64 * std::f64::consts::PI / l;
            let w = ((spec.stiffness * k * k + spec.bending * k.powi(4)) / mu).sqrt();
            if !TwoPole::representable(w, sample_rate) {
                break;
            }
            omega.push(w);
        }
        let ends = if spec.far_end_coupled { 2 } else { 1 };
        let norm = (2.0 * mu * l).sqrt();
        let m_end: Vec<[f64; 2]> = (1..=omega.len())
            .map(|n| {
                let nf = n as f64 * std::f64::consts::PI;
                let far = if ends == 2 {
                    norm * if n % 2 == 1 { 1.0 } else { -1.0 } / nf
                } else {
                    0.0
                };
                [norm / nf, far]
            })
            .collect();
        let kl = spec.stiffness / l;
        let (m_cc, k_cc) = if ends == 2 {
            (
                [[mu * l / 3.0, mu * l / 6.0], [mu * l / 6.0, mu * l / 3.0]],
                [[kl, -kl], [-kl, kl]],
            )
        } else {
            ([[mu * l / 3.0, 0.0], [0.0, 1.0]], [[kl, 0.0], [0.0, 0.0]])
        };
        let zeta: Vec<f64> = omega.iter().map(|&w| zeta(w).max(0.0)).collect();
        let omega2: Vec<f64> = omega
            .iter()
            .map(|&w| (2.0 / h * (0.5 * w * h).tan()).powi(2))
            .collect();
        let s_diag: Vec<f64> = omega2
            .iter()
            .zip(&zeta)
            .map(|(&w2, &z)| 1.0 + h * z * w2.sqrt() + 0.25 * h * h * w2)
            .collect();
        let s_inv: Vec<f64> = s_diag.iter().map(|d| 1.0 / d).collect();
        let damp: Vec<f64> = omega2
            .iter()
            .zip(&zeta)
            .map(|(w2, z)| 2.0 * z * w2.sqrt())
            .collect();
        let mut head = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                head[i][j] = m_cc[i][j] + 0.25 * h * h * k_cc[i][j];
                for n in 0..omega.len() {
                    head[i][j] -= m_end[n][i] * m_end[n][j] / s_diag[n];
                }
            }
        }
        if ends == 1 {
            head[0][1] = 0.0;
            head[1][0] = 0.0;
            head[1][1] = 1.0;
        }
        let det = head[0][0] * head[1][1] - head[0][1] * head[1][0];
        let head_inv = [
            [head[1][1] / det, -head[0][1] / det],
            [-head[1][0] / det, head[0][0] / det],
        ];
        let dim = omega.len() + 2;
        Self {
            spec,
            omega,
            omega2,
            m_end,
            m_cc,
            k_cc,
            s_inv,
            damp,
            head_inv,
            h,
            x: vec![0.0; dim],
            v: vec![0.0; dim],
            a: vec![0.0; dim],
        }
    }

    /// Number of sine modes.
    pub fn modes(&self) -> usize {
        self.omega.len()
    }

    /// Number of coupled end coordinates (1 or 2).
    pub fn ends(&self) -> usize {
        if self.spec.far_end_coupled { 2 } else { 1 }
    }

    /// Generalised force vector of a point force at `x_b` from the bridge.
    pub fn point_shape(&self, x_b: f64) -> Vec<f64> {
        let (mu, l) = (self.spec.linear_density, self.spec.length);
        let norm = (2.0 / (mu * l)).sqrt();
        let mut g: Vec<f64> = (1..=self.modes())
            .map(|n| norm * (n as f64 * std::f64::consts::PI * x_b / l).sin())
            .collect();
        g.push(1.0 - x_b / l);
        g.push(if self.spec.far_end_coupled {
            x_b / l
        } else {
            0.0
        });
        g
    }

    /// Solves `S y = r` in place (arrowhead: sine modes diagonal, two end coordinates).
    pub fn solve(&self, r: &mut [f64]) {
        let n = self.modes();
        let mut rc = [r[n], r[n + 1]];
        for i in 0..n {
            let t = r[i] * self.s_inv[i];
            rc[0] -= self.m_end[i][0] * t;
            rc[1] -= self.m_end[i][1] * t;
        }
        let ac = [
            self.head_inv[0][0] * rc[0] + self.head_inv[0][1] * rc[1],
            self.head_inv[1][0] * rc[0] + self.head_inv[1][1] * rc[1],
        ];
        let ac = if self.ends() == 2 { ac } else { [ac[0], 0.0] };
        for i in 0..n {
            r[i] = (r[i] - self.m_end[i][0] * ac[0] - self.m_end[i][1] * ac[1]) * self.s_inv[i];
        }
        r[n] = ac[0];
        r[n + 1] = ac[1];
    }

    /// `r = -C(v + h/2 a) - K(x + h v + h²/4 a)`: the right-hand side without new forces.
    pub fn free_rhs(&self, r: &mut [f64]) {
        let (n, h) = (self.modes(), self.h);
        for i in 0..n {
            let vp = self.v[i] + 0.5 * h * self.a[i];
            let xp = self.x[i] + h * self.v[i] + 0.25 * h * h * self.a[i];
            r[i] = -self.damp[i] * vp - self.omega2[i] * xp;
        }
        let xp = |j: usize| self.x[n + j] + h * self.v[n + j] + 0.25 * h * h * self.a[n + j];
        let (x0, x1) = (xp(0), if self.ends() == 2 { xp(1) } else { 0.0 });
        r[n] = -(self.k_cc[0][0] * x0 + self.k_cc[0][1] * x1);
        r[n + 1] = if self.ends() == 2 {
            -(self.k_cc[1][0] * x0 + self.k_cc[1][1] * x1)
        } else {
            0.0
        };
    }

    /// Advances the state with the new accelerations `a_new`.
    pub fn commit(&mut self, a_new: &[f64]) {
        let h = self.h;
        for i in 0..self.x.len() {
            self.x[i] += h * self.v[i] + 0.25 * h * h * (self.a[i] + a_new[i]);
            self.v[i] += 0.5 * h * (self.a[i] + a_new[i]);
        }
        self.a.copy_from_slice(a_new);
    }

    /// `Σ g_i y_i`.
    pub fn dot(g: &[f64], y: &[f64]) -> f64 {
        g.iter().zip(y).map(|(a, b)| a * b).sum()
    }

    /// Dense mass and stiffness (continuous time, unwarped), for eigen-checks.
    pub fn dense(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let n = self.modes();
        let d = n + self.ends();
        let mut m = vec![vec![0.0; d]; d];
        let mut k = vec![vec![0.0; d]; d];
        for i in 0..n {
            m[i][i] = 1.0;
            k[i][i] = self.omega[i] * self.omega[i];
            for e in 0..self.ends() {
                m[i][n + e] = self.m_end[i][e];
                m[n + e][i] = self.m_end[i][e];
            }
        }
        for a in 0..self.ends() {
            for b in 0..self.ends() {
                m[n + a][n + b] = self.m_cc[a][b];
                k[n + a][n + b] = self.k_cc[a][b];
            }
        }
        (m, k)
    }

    pub fn reset(&mut self) {
        for s in [&mut self.x, &mut self.v, &mut self.a] {
            s.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arrowhead solve inverts S = M + h/2 C + h²/4 K exactly.
    #[test]
    fn arrowhead_solve_inverts_the_step_matrix() {
        let spec = AxisSpec {
            linear_density: 4.4e-4,
            stiffness: 51.5,
            bending: 4.5e-5,
            length: 0.387,
            far_end_coupled: true,
        };
        let s = Segment::new(spec, 48_000.0, |_| 2e-4);
        let (m, _) = s.dense();
        let d = m.len();
        let h = 1.0 / 48_000.0;
        // Build S densely.
        let mut sm = m.clone();
        for i in 0..s.modes() {
            sm[i][i] = 1.0 / s.s_inv[i];
        }
        for a in 0..2 {
            for b in 0..2 {
                sm[s.modes() + a][s.modes() + b] = s.m_cc[a][b] + 0.25 * h * h * s.k_cc[a][b];
            }
        }
        let r: Vec<f64> = (0..d).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let mut y = r.clone();
        s.solve(&mut y);
        for i in 0..d {
            let back: f64 = (0..d).map(|j| sm[i][j] * y[j]).sum();
            assert!(
                (back - r[i]).abs() < 1e-9 * r.iter().map(|x| x.abs()).fold(0.0, f64::max),
                "row {i}: {back} vs {}",
                r[i]
            );
        }
    }
}
