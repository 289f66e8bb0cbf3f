//! The body substructure from the asset, driven one way at a point (the `uncoupled` model:
//! the author's earlier method, where the string never feels the body).

use super::modal_bank::TwoPole;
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
