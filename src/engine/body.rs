//! The body substructure from the asset, driven one way at a point (the `uncoupled` model:
//! the author's earlier method, where the string never feels the body).

use super::modal_bank::TwoPole;
use super::simd::{self, Isa, Simd, WithSimd};
use crate::modal::asset::ModalAsset;

/// Body modes driven by a force at one body point, read out as a velocity at another.
pub struct DrivenBody {
    poles: Vec<TwoPole>,
    q: Vec<f64>,
    v: Vec<f64>,
    /// Translational mode shape at the driving point (global x, y, z).
    input: Vec<[f64; 3]>,
    /// Mode shape at the output point along the output direction.
    output: Vec<f64>,
    last_force: [f64; 3],
}

impl DrivenBody {
    /// Modes of `asset` representable at `sample_rate`, with the given damping ratios,
    /// driven at body point `drive` and read at point `out` along `direction` (global).
    pub fn new(
        asset: &ModalAsset,
        damping: &[f64],
        sample_rate: f64,
        drive: usize,
        out: usize,
        direction: [f64; 3],
    ) -> Self {
        let h = 1.0 / sample_rate;
        let b = &asset.body;
        let mut body = DrivenBody {
            poles: Vec::new(),
            q: Vec::new(),
            v: Vec::new(),
            input: Vec::new(),
            output: Vec::new(),
            last_force: [0.0; 3],
        };
        for (k, &omega) in b.omega.iter().enumerate() {
            if !TwoPole::representable(omega, sample_rate) {
                continue;
            }
            body.poles.push(TwoPole::new(omega, damping[k], h));
            let s = b.points[drive].shapes[k];
            body.input.push([s[0], s[1], s[2]]);
            let o = b.points[out].shapes[k];
            body.output
                .push(o[0] * direction[0] + o[1] * direction[1] + o[2] * direction[2]);
        }
        body.q = vec![0.0; body.poles.len()];
        body.v = vec![0.0; body.poles.len()];
        body
    }

    pub fn mode_count(&self) -> usize {
        self.poles.len()
    }

    /// Advances one sample under the global force `f` at the driving point; returns the
    /// output velocity.
    pub fn step(&mut self, f: [f64; 3]) -> f64 {
        let sum = [
            f[0] + self.last_force[0],
            f[1] + self.last_force[1],
            f[2] + self.last_force[2],
        ];
        let mut out = 0.0;
        for k in 0..self.poles.len() {
            let p = &self.poles[k];
            let g = &self.input[k];
            let fk = g[0] * sum[0] + g[1] * sum[1] + g[2] * sum[2];
            let (q, v) = (self.q[k], self.v[k]);
            self.q[k] = p.a11 * q + p.a12 * v + p.bq * fk;
            self.v[k] = p.a21 * q + p.a22 * v + p.bv * fk;
            out += self.output[k] * self.v[k];
        }
        self.last_force = f;
        out
    }

    pub fn reset(&mut self) {
        self.q.iter_mut().for_each(|x| *x = 0.0);
        self.v.iter_mut().for_each(|x| *x = 0.0);
        self.last_force = [0.0; 3];
    }
}

/// Interface rows the coupled body is projected on: two strings, two ends, four axes.
pub const INTERFACE_ROWS: usize = 16;

/// The body of the coupled model (`engine::coupled`): its modes in the trapezoidal
/// (average-acceleration) form, each projected on [`INTERFACE_ROWS`] interface coordinates
/// and on the receiving point. The per-sample work is one pass over the modes: applying the
/// interface forces λ of this sample, stepping, and predicting the next sample's free
/// interface displacements (which depend on the state only), so each mode's shapes are read
/// once per sample. Vectors are padded with inert modes to [`simd::PAD`] lanes.
#[derive(Clone, Debug)]
pub struct InterfaceBody {
    /// Modes kept (the vectors are longer by the padding).
    len: usize,
    h: f64,
    /// Prewarped ω², 2ζω̃ and 1/D (D = 1 + h ζω̃ + h²ω̃²/4) per mode.
    omega2: Vec<f64>,
    damp: Vec<f64>,
    dinv: Vec<f64>,
    /// Receiving-point shape (skin normal) per mode.
    receiver: Vec<f64>,
    /// Row-major `INTERFACE_ROWS × padded len` shapes: row `i` is every mode's shape on
    /// interface coordinate `i` (zero where a row does not see the body).
    shapes: Vec<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// Free acceleration (no interface force) of the sample being computed.
    free: Vec<f64>,
    /// Free interface displacements of the sample being computed, valid when `ready`.
    u_free: [f64; INTERFACE_ROWS],
    ready: bool,
    isa: Isa,
}

/// One pass of [`InterfaceBody`]: with `lambda`, commit the sample and predict the next;
/// without, only predict from the present state. Returns the receiver velocity (commit).
struct BodyPass<'a> {
    body: &'a mut InterfaceBody,
    lambda: Option<&'a [f64; INTERFACE_ROWS]>,
}

impl WithSimd for BodyPass<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let b = self.body;
        let np = b.x.len();
        let (w2, _) = S::as_simd_f64s(&b.omega2);
        let (damp, _) = S::as_simd_f64s(&b.damp);
        let (dinv, _) = S::as_simd_f64s(&b.dinv);
        let (rec, _) = S::as_simd_f64s(&b.receiver);
        let (x, _) = S::as_mut_simd_f64s(&mut b.x);
        let (v, _) = S::as_mut_simd_f64s(&mut b.v);
        let (a, _) = S::as_mut_simd_f64s(&mut b.a);
        let (free, _) = S::as_mut_simd_f64s(&mut b.free);
        let n = x.len();
        let rows: [&[S::f64s]; INTERFACE_ROWS] = std::array::from_fn(|i| {
            let row = S::as_simd_f64s(&b.shapes[i * np..(i + 1) * np]).0;
            &row[..n]
        });
        let (w2, damp, dinv, rec) = (&w2[..n], &damp[..n], &dinv[..n], &rec[..n]);
        let (v, a, free) = (&mut v[..n], &mut a[..n], &mut free[..n]);
        let h = b.h;
        let (sh, sh2, shh4) = (
            simd.splat_f64s(h),
            simd.splat_f64s(0.5 * h),
            simd.splat_f64s(0.25 * h * h),
        );
        let neg_lambda = self
            .lambda
            .map(|l| std::array::from_fn::<_, INTERFACE_ROWS, _>(|i| simd.splat_f64s(-l[i])));
        let zero = simd.splat_f64s(0.0);
        let mut out = zero;
        let mut u = [zero; INTERFACE_ROWS];
        for j in 0..n {
            let (mut xj, mut vj, mut aj) = (x[j], v[j], a[j]);
            if let Some(nl) = &neg_lambda {
                let mut force = zero;
                for i in 0..INTERFACE_ROWS {
                    force = simd.mul_add_e_f64s(rows[i][j], nl[i], force);
                }
                let a_new = simd.mul_add_e_f64s(force, dinv[j], free[j]);
                let s = simd.add_f64s(aj, a_new);
                xj = simd.mul_add_e_f64s(shh4, s, simd.mul_add_e_f64s(sh, vj, xj));
                vj = simd.mul_add_e_f64s(sh2, s, vj);
                aj = a_new;
                x[j] = xj;
                v[j] = vj;
                a[j] = aj;
                out = simd.mul_add_e_f64s(rec[j], vj, out);
            }
            let vp = simd.mul_add_e_f64s(sh2, aj, vj);
            let x0 = simd.mul_add_e_f64s(sh, vj, xj);
            let xp = simd.mul_add_e_f64s(shh4, aj, x0);
            let fr = simd.mul_f64s(
                simd.neg_f64s(simd.mul_add_e_f64s(damp[j], vp, simd.mul_f64s(w2[j], xp))),
                dinv[j],
            );
            free[j] = fr;
            let xpred = simd.mul_add_e_f64s(shh4, simd.add_f64s(aj, fr), x0);
            for i in 0..INTERFACE_ROWS {
                u[i] = simd.mul_add_e_f64s(rows[i][j], xpred, u[i]);
            }
        }
        for (o, u) in b.u_free.iter_mut().zip(u) {
            *o = simd.reduce_sum_f64s(u);
        }
        simd.reduce_sum_f64s(out)
    }
}

impl InterfaceBody {
    /// Modes with prewarped `omega2`, damping `damp` (2ζω̃), step diagonal `d` and receiver
    /// shape `receiver`, all of one length; shapes start at zero ([`set_shapes`]).
    ///
    /// [`set_shapes`]: Self::set_shapes
    pub fn new(omega2: &[f64], damp: &[f64], d: &[f64], receiver: &[f64], h: f64) -> Self {
        let len = omega2.len();
        let np = simd::padded(len);
        let pad = |v: Vec<f64>| {
            let mut v = v;
            v.resize(np, 0.0);
            v
        };
        Self {
            len,
            h,
            omega2: pad(omega2.to_vec()),
            damp: pad(damp.to_vec()),
            dinv: pad(d.iter().map(|d| 1.0 / d).collect()),
            receiver: pad(receiver.to_vec()),
            shapes: vec![0.0; INTERFACE_ROWS * np],
            x: vec![0.0; np],
            v: vec![0.0; np],
            a: vec![0.0; np],
            free: vec![0.0; np],
            u_free: [0.0; INTERFACE_ROWS],
            ready: false,
            isa: Isa::detect(),
        }
    }

    /// Modes kept.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Runs on `isa` from now on ([`Isa::Scalar`]: the reference loop).
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// Sets every mode's shape on every row, `shape(mode, row)`, without allocating.
    pub fn set_shapes(&mut self, shape: impl Fn(usize, usize) -> f64) {
        let np = self.x.len();
        for i in 0..INTERFACE_ROWS {
            for k in 0..self.len {
                self.shapes[i * np + k] = shape(k, i);
            }
        }
        self.ready = false;
    }

    /// Mode `k`'s shape on row `i`.
    pub fn shape(&self, k: usize, i: usize) -> f64 {
        self.shapes[i * self.x.len() + k]
    }

    /// Free interface displacements of this sample (no interface force at its end).
    pub fn interface_free(&mut self) -> [f64; INTERFACE_ROWS] {
        if !self.ready {
            self.isa.dispatch(
                BodyPass {
                    body: self,
                    lambda: None,
                },
                |p| p.body.pass_scalar(None),
            );
            self.ready = true;
        }
        self.u_free
    }

    /// Ends the sample with interface forces `lambda` on the body (the string's end pulls
    /// with `-lambda`) and predicts the next; returns the receiver's velocity.
    pub fn commit(&mut self, lambda: &[f64; INTERFACE_ROWS]) -> f64 {
        self.interface_free();
        let out = self.isa.dispatch(
            BodyPass {
                body: self,
                lambda: Some(lambda),
            },
            |p| p.body.pass_scalar(Some(lambda)),
        );
        self.ready = true;
        out
    }

    /// [`BodyPass`] as plain scalar loops: the reference and the baseline-x86-64 path.
    fn pass_scalar(&mut self, lambda: Option<&[f64; INTERFACE_ROWS]>) -> f64 {
        let (h, np) = (self.h, self.x.len());
        let mut out = 0.0;
        let mut u = [0.0; INTERFACE_ROWS];
        for k in 0..self.len {
            if let Some(l) = lambda {
                let mut force = 0.0;
                for (i, l) in l.iter().enumerate() {
                    force -= self.shapes[i * np + k] * l;
                }
                let a_new = self.free[k] + force * self.dinv[k];
                self.x[k] += h * self.v[k] + 0.25 * h * h * (self.a[k] + a_new);
                self.v[k] += 0.5 * h * (self.a[k] + a_new);
                self.a[k] = a_new;
                out += self.receiver[k] * self.v[k];
            }
            let vp = self.v[k] + 0.5 * h * self.a[k];
            let xp = self.x[k] + h * self.v[k] + 0.25 * h * h * self.a[k];
            let fr = (-self.damp[k] * vp - self.omega2[k] * xp) * self.dinv[k];
            self.free[k] = fr;
            let xpred = self.x[k] + h * self.v[k] + 0.25 * h * h * (self.a[k] + fr);
            for (i, u) in u.iter_mut().enumerate() {
                *u += self.shapes[i * np + k] * xpred;
            }
        }
        self.u_free = u;
        out
    }

    pub fn reset(&mut self) {
        for s in [&mut self.x, &mut self.v, &mut self.a, &mut self.free] {
            s.iter_mut().for_each(|x| *x = 0.0);
        }
        self.ready = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vectorised pass is the scalar reference's to rounding: a 37-mode body (not a lane
    /// multiple) under interface forces fed back from its own displacements, 5,000 samples.
    #[test]
    fn the_simd_body_pass_equals_the_scalar_reference() {
        let h = 1.0 / 48_000.0;
        let n = 37;
        let w2: Vec<f64> = (0..n)
            .map(|k| (std::f64::consts::TAU * (120.0 + 150.0 * k as f64)).powi(2))
            .collect();
        let damp: Vec<f64> = w2.iter().map(|w2| 2.0 * 0.01 * w2.sqrt()).collect();
        let d: Vec<f64> = w2
            .iter()
            .zip(&damp)
            .map(|(w2, c)| 1.0 + 0.5 * h * c + 0.25 * h * h * w2)
            .collect();
        let rec: Vec<f64> = (0..n).map(|k| (k as f64 * 0.3).cos()).collect();
        let mut fast = InterfaceBody::new(&w2, &damp, &d, &rec, h);
        fast.set_shapes(|k, i| ((k * 7 + i * 3) % 11) as f64 * 0.1 - 0.5);
        let mut reference = fast.clone();
        reference.set_isa(Isa::Scalar);
        for s in 0..5_000 {
            let (uf, ur) = (fast.interface_free(), reference.interface_free());
            let scale = ur.iter().fold(1e-300f64, |m, u| m.max(u.abs()));
            for i in 0..INTERFACE_ROWS {
                assert!((uf[i] - ur[i]).abs() <= 1e-10 * scale, "sample {s} row {i}");
            }
            let kick = if s % 700 == 0 { 1.0 } else { 0.0 };
            let lambda: [f64; INTERFACE_ROWS] =
                std::array::from_fn(|i| kick * (i as f64 - 7.5) - 1e3 * ur[i]);
            let (of, or) = (fast.commit(&lambda), reference.commit(&lambda));
            assert!(
                (of - or).abs() <= 1e-10 * or.abs().max(1e-30),
                "{of} vs {or}"
            );
        }
    }
}
