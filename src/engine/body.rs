//! The body substructure from the asset, driven one way at a point (the `uncoupled` model:
//! the author's earlier method, where the string never feels the body).

use super::mode_coupling::ModeCoupling;
use super::simd::{Isa, Simd, WithSimd};
use super::trapezoid::{self, Trapezoid, TwoPole};
use crate::modal::asset::BodyModes;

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
    /// Modes of the asset's body `b` (in vacuo or in air) representable at `sample_rate` and
    /// at most `max_hz`, with the given damping ratios, driven at body point `drive` and read
    /// at point `out` along `direction` (global).
    pub fn new(
        b: &BodyModes,
        damping: &[f64],
        sample_rate: f64,
        max_hz: f64,
        drive: usize,
        out: usize,
        direction: [f64; 3],
    ) -> Self {
        let h = 1.0 / sample_rate;
        let mut body = DrivenBody {
            poles: Vec::new(),
            q: Vec::new(),
            v: Vec::new(),
            input: Vec::new(),
            output: Vec::new(),
            last_force: [0.0; 3],
        };
        for (k, &omega) in b.omega.iter().enumerate() {
            if !trapezoid::representable(omega, sample_rate)
                || omega > std::f64::consts::TAU * max_hz
            {
                continue;
            }
            body.poles
                .push(Trapezoid::new(omega, damping[k], h).two_pole(h));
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

/// Rows of the compact sources the body radiates through (`modal::compact`): the skin's
/// front face's and the walls' outer faces' volume accelerations, then the skin's first
/// moment across it (x, y: the flat skin has none along z about its centre) and the walls'
/// (x, y, z). One acceleration-gain row each, whatever the number of microphones.
pub const SOURCES: usize = 7;

/// Padding of the body's f32 vectors: the widest vector (AVX-512, 16 × f32).
const PAD32: usize = 16;

/// Commits between two sweeps that silence modes too quiet to matter (f32 reaches its
/// subnormals, which cost a hundred cycles an operation, within a tenth of a second of a
/// 10 kHz mode's decay while the strings still ring).
const FLUSH_EVERY: u32 = 64;

/// A mode whose modal velocity and acceleration are both below these (kg^½·m/s and
/// kg^½·m/s²) at a sweep is silenced: both at once means its amplitude is below them, since
/// they are in quadrature; 10⁻²⁰ is 10⁻¹⁶ of a bowed note's modal velocities. The test is on
/// the mode, not on each value: a displacement is smaller than its velocity by ω (up to
/// 1.3·10⁵ s⁻¹), so a per-value test lets it go subnormal at its zero crossings while the
/// velocity is still 10⁻³².
const SILENT_VELOCITY: f32 = 1e-20;
const SILENT_ACCELERATION: f32 = 1e-15;

/// The body of the coupled model (`engine::coupled`): its modes in the trapezoidal
/// (average-acceleration) form, each projected on [`INTERFACE_ROWS`] interface coordinates
/// and on the receiving point. Per sample, two passes over the modes: the interface forces
/// λ projected on each mode, then the step and the prediction of the next sample's free
/// interface displacements (which depend on the state only).
///
/// Storage and arithmetic are f32: the passes are bound by loads and FMA throughput, both
/// halved against f64 (16 rows of 421 modes are 54 KB in f64, more than the 48 KB L1
/// cache). Every coefficient multiplies the state (no `1 - ε` coefficient: the update is
/// `x += h v + …`), so f32 puts each mode within 10⁻⁷ of its frequency; the rounding is
/// noise about 140 dB below the motion. Only rows that see the body are stepped (a stopped
/// string's nut rows do not), in groups of four. Vectors are padded with inert modes to 16
/// lanes.
///
/// The step of mode k, with `hh = h²/4`: the free acceleration (the trapezoidal rule with
/// no force at the sample's end) `fr = -(ω² (x + h v + hh a) + c (v + h/2 a)) / D`,
/// `a' = fr + F/D`, `x' = x + h v + hh (a + a')`, `v' = v + h/2 (a + a')`; the next sample's
/// free displacement is `x' + h v' + hh (a' + fr')`, fr' from the new state. Four
/// coefficient streams (ω²/D, c/D, 1/D, the receiver): in the coupled step the pass is bound
/// by what it reads (with the strings' data the working set exceeds L1), so fewer streams
/// beat fewer operations: folding the rule into seven per-mode coefficients is 3-4% slower.
/// With AVX2 both passes sum the rows eight at a time ([`row_group`]; the step pass keeps
/// each mode's predicted displacement in the spent force's slot for it): sixteen broadcast λ
/// or sixteen row sums beside the step's temporaries overflow AVX2's sixteen vector
/// registers, and the spilled ones cost a load and a store a multiply-add. AVX-512 sums all
/// sixteen at once (untimed here: this machine has no AVX-512).
#[derive(Clone, Debug)]
pub struct InterfaceBody {
    /// Modes kept (the vectors are longer by the padding).
    len: usize,
    h: f64,
    /// Prewarped ω² over D, and the damping 2ζω̃ over D, D = 1 + h ζω̃ + h²ω̃²/4.
    stiffness: Vec<f32>,
    damping: Vec<f32>,
    /// 1/D: acceleration per unit modal force.
    dinv: Vec<f32>,
    /// Receiving-point shape (skin normal) per mode.
    receiver: Vec<f32>,
    /// Each source's volume acceleration per unit modal acceleration, blocked like `shapes`
    /// (for each group of modes: the skin's gains, then the walls'), stepped only while
    /// `listening`.
    sources: Vec<f32>,
    /// Row-major `SOURCES × padded len` copy, to lay `sources` out again.
    sources_by_row: Vec<f32>,
    listening: bool,
    /// The leading modes whose sources are stepped (the rest move no surface), and the mode
    /// groups of the pass's width that hold them.
    heard_modes: usize,
    heard_groups: usize,
    /// The sources' volume accelerations at the last commit (m³/s²).
    source_out: [f64; SOURCES],
    /// Shapes of the live rows (in the order of `live`, then zero rows up to a multiple of
    /// four, `stored_rows`), blocked mode-major for the passes' vector width (`isa`'s f32
    /// lanes): for each group of that many modes, each row's values in turn. One pointer walks
    /// them, and a mode group's rows share cache lines.
    shapes: Vec<f32>,
    /// Row-major `INTERFACE_ROWS × padded len` copy, to lay `shapes` out again for another
    /// vector width.
    shapes_by_row: Vec<f32>,
    stored_rows: usize,
    /// Interface row of each stored row.
    live: [usize; INTERFACE_ROWS],
    /// Live rows.
    live_count: usize,
    x: Vec<f32>,
    v: Vec<f32>,
    a: Vec<f32>,
    /// Modal force of the sample being committed (between the two passes), then each mode's
    /// predicted displacement (between the step pass's update and its row sums).
    force: Vec<f32>,
    /// Free interface displacements of the sample being computed, valid when `ready`.
    u_free: [f64; INTERFACE_ROWS],
    ready: bool,
    commits: u32,
    isa: Isa,
    /// The damping between modes ([`set_cross_damping`](Self::set_cross_damping)).
    coupling: ModeCoupling,
}

/// The first pass of a commit: each mode's force `-Σ_i shape_i λ_i` under the interface
/// forces λ of the sample, into `InterfaceBody::force`.
struct ForcePass<'a, const R: usize> {
    body: &'a mut InterfaceBody,
    /// Minus λ on the stored rows.
    neg_lambda: [f32; R],
}

impl<const R: usize> WithSimd for ForcePass<'_, R> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let b = self.body;
        let np = b.x.len();
        debug_assert_eq!((b.isa.f32_lanes(), b.stored_rows), (S::F32_LANES, R));
        let (force, _) = S::as_mut_simd_f32s(&mut b.force);
        let (blocks, _) = S::as_simd_f32s(&b.shapes[..R * np]).0.as_chunks::<R>();
        let zero = simd.splat_f32s(0.0);
        // Loops, not `array::map`/`from_fn` around vector operations: the closure they take is
        // compiled inside them, without the target features, and its intrinsics become calls
        // (a closure called directly here, as `StepPass`'s `free`, inlines).
        // `row_group` rows at a time: under AVX2, sixteen broadcast λ and their partial sums
        // would overflow its sixteen registers, and the spilled ones cost a load each
        // multiply-add.
        for g0 in (0..R).step_by(row_group::<S>()) {
            let group = row_group::<S>().min(R - g0);
            let mut nl = [zero; INTERFACE_ROWS];
            for (v, &l) in nl.iter_mut().zip(&self.neg_lambda[g0..g0 + group]) {
                *v = simd.splat_f32s(l);
            }
            for (f, rows) in force.iter_mut().zip(blocks) {
                // Two partial sums: one chain of dependent FMAs is latency-bound.
                let mut part = [zero; 2];
                for i in (0..group).step_by(2) {
                    for l in 0..2 {
                        part[l] = simd.mul_add_e_f32s(rows[g0 + i + l], nl[i + l], part[l]);
                    }
                }
                let sum = simd.add_f32s(part[0], part[1]);
                *f = if g0 == 0 { sum } else { simd.add_f32s(*f, sum) };
            }
        }
    }
}

/// Rows a pass sums at a time (see [`ForcePass`] and [`StepPass`]): eight with AVX2's
/// sixteen vector registers, all sixteen with AVX-512's thirty-two.
const fn row_group<S: Simd>() -> usize {
    if S::F32_LANES >= 16 {
        INTERFACE_ROWS
    } else {
        8
    }
}

/// The second pass: with `commit`, step every mode under `InterfaceBody::force`; then
/// predict the next sample's free interface displacements on the `R` stored rows. Returns
/// the receiver velocity and (with `MICS`) the sources' volume accelerations when committing,
/// and the displacements.
struct StepPass<'a, const R: usize, const MICS: bool> {
    body: &'a mut InterfaceBody,
    commit: bool,
}

type StepOutput<const R: usize> = (f32, [f32; SOURCES], [f32; R]);

impl<const R: usize, const MICS: bool> WithSimd for StepPass<'_, R, MICS> {
    type Output = StepOutput<R>;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> StepOutput<R> {
        let b = self.body;
        let np = b.x.len();
        debug_assert_eq!((b.isa.f32_lanes(), b.stored_rows), (S::F32_LANES, R));
        let (stiffness, _) = S::as_simd_f32s(&b.stiffness);
        let (damping, _) = S::as_simd_f32s(&b.damping);
        let (dinv, _) = S::as_simd_f32s(&b.dinv);
        let (rec, _) = S::as_simd_f32s(&b.receiver);
        let (force, _) = S::as_mut_simd_f32s(&mut b.force);
        let (x, _) = S::as_mut_simd_f32s(&mut b.x);
        let (v, _) = S::as_mut_simd_f32s(&mut b.v);
        let (a, _) = S::as_mut_simd_f32s(&mut b.a);
        let n = x.len();
        let (blocks, _) = S::as_simd_f32s(&b.shapes[..R * np]).0.as_chunks::<R>();
        let blocks = &blocks[..n];
        let (source_blocks, _) = S::as_simd_f32s(&b.sources).0.as_chunks::<SOURCES>();
        let (stiffness, damping, dinv) = (&stiffness[..n], &damping[..n], &dinv[..n]);
        let (rec, force) = (&rec[..n], &mut force[..n]);
        let (v, a) = (&mut v[..n], &mut a[..n]);
        let heard_groups = b.heard_groups;
        let h = b.h as f32;
        let (sh, sh2, shh4) = (
            simd.splat_f32s(h),
            simd.splat_f32s(0.5 * h),
            simd.splat_f32s(0.25 * h * h),
        );
        let zero = simd.splat_f32s(0.0);
        let mut out = zero;
        let mut heard = [zero; SOURCES];
        // Minus the free acceleration and the free displacement after a sample from (x, v, a).
        let free = |xj, vj, aj, j: usize| {
            let vp = simd.mul_add_e_f32s(sh2, aj, vj);
            let x0 = simd.mul_add_e_f32s(sh, vj, xj);
            let xp = simd.mul_add_e_f32s(shh4, aj, x0);
            let neg_fr = simd.mul_add_e_f32s(stiffness[j], xp, simd.mul_f32s(damping[j], vp));
            (neg_fr, x0)
        };
        for j in 0..n {
            let (mut xj, mut vj, mut aj) = (x[j], v[j], a[j]);
            if self.commit {
                let (neg_fr, _) = free(xj, vj, aj, j);
                let a_new = simd.mul_add_e_f32s(force[j], dinv[j], simd.neg_f32s(neg_fr));
                let s = simd.add_f32s(aj, a_new);
                xj = simd.mul_add_e_f32s(shh4, s, simd.mul_add_e_f32s(sh, vj, xj));
                vj = simd.mul_add_e_f32s(sh2, s, vj);
                aj = a_new;
                x[j] = xj;
                v[j] = vj;
                a[j] = aj;
                out = simd.mul_add_e_f32s(rec[j], vj, out);
            }
            let (neg_fr, x0) = free(xj, vj, aj, j);
            // The force is spent: its slot keeps the predicted displacement.
            force[j] = simd.mul_add_e_f32s(shh4, simd.sub_f32s(aj, neg_fr), x0);
        }
        // The sources over the modes that move the surface (the first), in a loop of their
        // own: their seven sums beside the step's temporaries would overflow the registers.
        if MICS && self.commit {
            let (blocks, a) = (&source_blocks[..heard_groups], &a[..heard_groups]);
            for j in 0..heard_groups {
                for i in 0..SOURCES {
                    heard[i] = simd.mul_add_e_f32s(blocks[j][i], a[j], heard[i]);
                }
            }
        }
        // The prediction on the rows, `row_group` at a time (as `ForcePass`: under AVX2,
        // sixteen accumulators beside the step's temporaries overflow its registers).
        let mut sums = [0.0f32; R];
        for g0 in (0..R).step_by(row_group::<S>()) {
            let group = row_group::<S>().min(R - g0);
            let mut u = [zero; INTERFACE_ROWS];
            for (rows, &xpred) in blocks.iter().zip(force.iter()) {
                for i in 0..group {
                    u[i] = simd.mul_add_e_f32s(rows[g0 + i], xpred, u[i]);
                }
            }
            for i in 0..group {
                sums[g0 + i] = simd.reduce_sum_f32s(u[i]);
            }
        }
        let mut sources = [0.0f32; SOURCES];
        for (s, q) in sources.iter_mut().zip(heard) {
            *s = simd.reduce_sum_f32s(q);
        }
        (simd.reduce_sum_f32s(out), sources, sums)
    }
}

/// `rows` row-major rows of `np` values into `out`, blocked mode-major for `lanes`: for each
/// group of `lanes` modes, each row's values in turn.
fn block(by_row: &[f32], np: usize, rows: usize, lanes: usize, out: &mut [f32]) {
    for k in 0..np {
        let (group, lane) = (k / lanes, k % lanes);
        for r in 0..rows {
            out[(group * rows + r) * lanes + lane] = by_row[r * np + k];
        }
    }
}

impl InterfaceBody {
    /// `modes` with receiver shape `receiver`, of one length, stepped at `h`; shapes start at
    /// zero ([`set_shapes`]).
    ///
    /// [`set_shapes`]: Self::set_shapes
    pub fn new(modes: &[Trapezoid], receiver: &[f64], h: f64) -> Self {
        let len = modes.len();
        let np = len.div_ceil(PAD32) * PAD32;
        let per_mode = |f: &dyn Fn(usize) -> f64| {
            let mut v: Vec<f32> = (0..len).map(|k| f(k) as f32).collect();
            v.resize(np, 0.0);
            v
        };
        Self {
            len,
            h,
            stiffness: per_mode(&|k| modes[k].stiffness / modes[k].d),
            damping: per_mode(&|k| modes[k].damping / modes[k].d),
            dinv: per_mode(&|k| 1.0 / modes[k].d),
            receiver: per_mode(&|k| receiver[k]),
            sources: vec![0.0; SOURCES * np],
            sources_by_row: vec![0.0; SOURCES * np],
            listening: false,
            heard_modes: 0,
            heard_groups: 0,
            source_out: [0.0; SOURCES],
            shapes: vec![0.0; INTERFACE_ROWS * np],
            shapes_by_row: vec![0.0; INTERFACE_ROWS * np],
            stored_rows: 4,
            live: [0; INTERFACE_ROWS],
            live_count: 0,
            x: vec![0.0; np],
            v: vec![0.0; np],
            a: vec![0.0; np],
            force: vec![0.0; np],
            u_free: [0.0; INTERFACE_ROWS],
            ready: false,
            commits: 0,
            isa: Isa::detect(),
            coupling: ModeCoupling::default(),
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
        self.lay_out();
    }

    /// Damps the modes together as well as each alone ([`ModeCoupling`]): term `(a, b, c)`
    /// pushes mode `a` with `−c v_b` and mode `b` with `−c v_a` (`c` in 1/s, as a mode's own
    /// `2ζω̃`, at the prewarped frequencies; the modes' indices as [`new`](Self::new) took
    /// them). The forces join the interface's at each commit; the free displacements the
    /// interface is solved against leave them out, so the rows end a sample `h²/4 φ f/D`
    /// from where the solve put them, and the next solve starts from where they are.
    /// Allocates; call it once, before stepping.
    pub fn set_cross_damping(&mut self, terms: &[(usize, usize, f64)]) {
        // Each mode's prewarped ω̃h from its coefficients: ω̃²/D over 1/D.
        let omega_h: Vec<f64> = (0..self.len)
            .map(|k| (f64::from(self.stiffness[k]) / f64::from(self.dinv[k])).sqrt() * self.h)
            .collect();
        self.coupling = ModeCoupling::new(terms, self.len, self.h, &omega_h);
    }

    /// How many modes the damping between modes joins, and how many terms it runs a sample.
    pub fn cross_damping_size(&self) -> (usize, usize) {
        self.coupling.size()
    }

    /// The value a shape is stored as (f32): what the pass sees, for building matrices
    /// consistent with it.
    pub fn stored(shape: f64) -> f64 {
        shape as f32 as f64
    }

    /// Sets every mode's shape on every row, `shape(mode, row)`, without allocating. A row
    /// whose shapes are all zero does not see the body and is not stepped.
    pub fn set_shapes(&mut self, shape: impl Fn(usize, usize) -> f64) {
        let np = self.x.len();
        self.shapes_by_row.iter_mut().for_each(|s| *s = 0.0);
        self.live_count = 0;
        for i in 0..INTERFACE_ROWS {
            if (0..self.len).all(|k| shape(k, i) as f32 == 0.0) {
                continue;
            }
            let r = self.live_count;
            for k in 0..self.len {
                self.shapes_by_row[r * np + k] = shape(k, i) as f32;
            }
            self.live[r] = i;
            self.live_count += 1;
        }
        self.stored_rows = self.live_count.div_ceil(4).max(1) * 4;
        self.lay_out();
        self.ready = false;
    }

    /// Blocks `shapes_by_row` and `sources_by_row` for the pass's vector width.
    fn lay_out(&mut self) {
        let (np, rows, lanes) = (self.x.len(), self.stored_rows, self.isa.f32_lanes());
        self.heard_groups = self.heard_modes.div_ceil(lanes);
        block(&self.shapes_by_row, np, rows, lanes, &mut self.shapes);
        block(&self.sources_by_row, np, SOURCES, lanes, &mut self.sources);
    }

    /// Each source row's gain per unit modal velocity of each mode `k` (`gains(k)`: the
    /// skin's and the walls' volume velocities, m², then their first moments, m³), for the
    /// first `heard` modes (the caller puts the modes that move the surface first; the
    /// rest are not summed); from now on the sources are stepped. Allocates nothing.
    pub fn set_sources(&mut self, gains: impl Fn(usize) -> [f64; SOURCES], heard: usize) {
        let np = self.x.len();
        self.heard_modes = heard.min(self.len);
        self.sources_by_row.iter_mut().for_each(|g| *g = 0.0);
        for k in 0..self.heard_modes {
            for (row, g) in gains(k).into_iter().enumerate() {
                self.sources_by_row[row * np + k] = g as f32;
            }
        }
        self.listening = true;
        self.lay_out();
    }

    /// The sources at the last commit: the skin's and the walls' volume accelerations
    /// (m³/s²), then the rates of their moments (m⁴/s², each row's gain times the modal
    /// accelerations); zero until [`set_sources`](Self::set_sources).
    pub fn sources(&self) -> [f64; SOURCES] {
        self.source_out
    }

    /// Mode `k`'s shape on row `i`, as stored.
    pub fn shape(&self, k: usize, i: usize) -> f64 {
        let np = self.x.len();
        (0..self.live_count)
            .find(|&r| self.live[r] == i)
            .map_or(0.0, |r| self.shapes_by_row[r * np + k] as f64)
    }

    /// Free interface displacements of this sample (no interface force at its end).
    pub fn interface_free(&mut self) -> [f64; INTERFACE_ROWS] {
        if !self.ready {
            self.pass(None);
            self.ready = true;
        }
        self.u_free
    }

    /// Ends the sample with interface forces `lambda` on the body (the string's end pulls
    /// with `-lambda`) and predicts the next; returns the receiver's velocity.
    pub fn commit(&mut self, lambda: &[f64; INTERFACE_ROWS]) -> f64 {
        let out = self.pass(Some(lambda));
        self.ready = true;
        self.commits += 1;
        if self.commits >= FLUSH_EVERY {
            self.commits = 0;
            self.silence_quiet_modes();
        }
        out
    }

    /// One pass over the stored rows, rounded up to four.
    fn pass(&mut self, lambda: Option<&[f64; INTERFACE_ROWS]>) -> f64 {
        match self.stored_rows {
            4 => self.pass_rows::<4>(lambda),
            8 => self.pass_rows::<8>(lambda),
            12 => self.pass_rows::<12>(lambda),
            _ => self.pass_rows::<16>(lambda),
        }
    }

    fn pass_rows<const R: usize>(&mut self, lambda: Option<&[f64; INTERFACE_ROWS]>) -> f64 {
        let (live, count) = (self.live, self.live_count);
        if let Some(l) = lambda {
            let neg_lambda =
                std::array::from_fn(|r| if r < count { -l[live[r]] as f32 } else { 0.0 });
            self.isa.dispatch(
                ForcePass::<R> {
                    body: self,
                    neg_lambda,
                },
                ForcePass::scalar,
            );
            if !self.coupling.is_empty() {
                self.coupling.add_forces(
                    self.isa,
                    &self.v,
                    &self.a,
                    self.h as f32,
                    &mut self.force,
                );
            }
        }
        let commit = lambda.is_some();
        let (out, sources, u) = if self.listening {
            self.isa
                .dispatch(StepPass::<R, true> { body: self, commit }, StepPass::scalar)
        } else {
            self.isa.dispatch(
                StepPass::<R, false> { body: self, commit },
                StepPass::scalar,
            )
        };
        if commit {
            self.source_out = sources.map(f64::from);
        }
        self.u_free = [0.0; INTERFACE_ROWS];
        for r in 0..count {
            self.u_free[live[r]] = u[r] as f64;
        }
        out as f64
    }

    /// Silences modes too quiet to matter before f32 arithmetic crawls into subnormals.
    fn silence_quiet_modes(&mut self) {
        for k in 0..self.len {
            if self.v[k].abs() < SILENT_VELOCITY && self.a[k].abs() < SILENT_ACCELERATION {
                (self.x[k], self.v[k], self.a[k]) = (0.0, 0.0, 0.0);
            }
        }
    }

    pub fn reset(&mut self) {
        for s in [&mut self.x, &mut self.v, &mut self.a] {
            s.iter_mut().for_each(|x| *x = 0.0);
        }
        self.ready = false;
        self.commits = 0;
        self.source_out = [0.0; SOURCES];
    }
}

impl<const R: usize> ForcePass<'_, R> {
    /// [`ForcePass`] as a plain scalar loop: the reference and the baseline-x86-64 path.
    fn scalar(self) {
        let b = self.body;
        debug_assert_eq!((b.isa.f32_lanes(), b.stored_rows), (1, R));
        for (f, rows) in b.force.iter_mut().zip(b.shapes.chunks_exact(R)) {
            *f = rows.iter().zip(&self.neg_lambda).map(|(s, l)| s * l).sum();
        }
    }
}

impl<const R: usize, const MICS: bool> StepPass<'_, R, MICS> {
    /// [`StepPass`] as a plain scalar loop: the reference and the baseline-x86-64 path.
    fn scalar(self) -> StepOutput<R> {
        let b = self.body;
        debug_assert_eq!((b.isa.f32_lanes(), b.stored_rows), (1, R));
        let h = b.h as f32;
        let (mut out, mut u) = (0.0, [0.0f32; R]);
        let mut heard = [0.0f32; SOURCES];
        for k in 0..b.len {
            let (mut x, mut v, mut a) = (b.x[k], b.v[k], b.a[k]);
            let free = |x: f32, v: f32, a: f32| {
                let fr = -(b.stiffness[k] * (x + h * v + 0.25 * h * h * a)
                    + b.damping[k] * (v + 0.5 * h * a));
                (fr, x + h * v)
            };
            if self.commit {
                let a_new = free(x, v, a).0 + b.force[k] * b.dinv[k];
                x += h * v + 0.25 * h * h * (a + a_new);
                v += 0.5 * h * (a + a_new);
                a = a_new;
                (b.x[k], b.v[k], b.a[k]) = (x, v, a);
                out += b.receiver[k] * v;
                if MICS && k < b.heard_modes {
                    let g = &b.sources[k * SOURCES..(k + 1) * SOURCES];
                    for (q, g) in heard.iter_mut().zip(g) {
                        *q += g * a;
                    }
                }
            }
            let (fr, x0) = free(x, v, a);
            let xpred = x0 + 0.25 * h * h * (a + fr);
            for (u, s) in u.iter_mut().zip(&b.shapes[k * R..(k + 1) * R]) {
                *u += s * xpred;
            }
        }
        (out, heard, u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same body in f64 throughout, the update written out plainly: what the f32 pass is
    /// measured against.
    struct Reference {
        w2: Vec<f64>,
        damp: Vec<f64>,
        dinv: Vec<f64>,
        rec: Vec<f64>,
        shape: Vec<[f64; INTERFACE_ROWS]>,
        x: Vec<f64>,
        v: Vec<f64>,
        a: Vec<f64>,
        h: f64,
    }

    impl Reference {
        /// Free interface displacements after this sample with no force at its end.
        fn predict(&self) -> [f64; INTERFACE_ROWS] {
            let h = self.h;
            let mut u = [0.0; INTERFACE_ROWS];
            for k in 0..self.w2.len() {
                let (x, v, a) = (self.x[k], self.v[k], self.a[k]);
                let fr = self.free(k);
                let xpred = x + h * v + 0.25 * h * h * (a + fr);
                for (u, s) in u.iter_mut().zip(&self.shape[k]) {
                    *u += s * xpred;
                }
            }
            u
        }

        fn free(&self, k: usize) -> f64 {
            let h = self.h;
            let (x, v, a) = (self.x[k], self.v[k], self.a[k]);
            let vp = v + 0.5 * h * a;
            let xp = x + h * v + 0.25 * h * h * a;
            (-self.damp[k] * vp - self.w2[k] * xp) * self.dinv[k]
        }

        fn commit(&mut self, lambda: &[f64; INTERFACE_ROWS]) -> f64 {
            let h = self.h;
            let mut out = 0.0;
            for k in 0..self.w2.len() {
                let force: f64 = (0..INTERFACE_ROWS)
                    .map(|i| -self.shape[k][i] * lambda[i])
                    .sum();
                let a_new = self.free(k) + force * self.dinv[k];
                self.x[k] += h * self.v[k] + 0.25 * h * h * (self.a[k] + a_new);
                self.v[k] += 0.5 * h * (self.a[k] + a_new);
                self.a[k] = a_new;
                out += self.rec[k] * self.v[k];
            }
            out
        }
    }

    /// A 37-mode body (not a lane multiple) with shapes `shape`, as the f32 kernel and as
    /// the f64 reference.
    fn bodies(shape: impl Fn(usize, usize) -> f64) -> (InterfaceBody, Reference) {
        let h = 1.0 / 48_000.0;
        let n = 37;
        let modes: Vec<Trapezoid> = (0..n)
            .map(|k| Trapezoid::new(std::f64::consts::TAU * (120.0 + 150.0 * k as f64), 0.01, h))
            .collect();
        let w2: Vec<f64> = modes.iter().map(|m| m.stiffness).collect();
        let damp: Vec<f64> = modes.iter().map(|m| m.damping).collect();
        let d: Vec<f64> = modes.iter().map(|m| m.d).collect();
        let rec: Vec<f64> = (0..n).map(|k| (k as f64 * 0.3).cos()).collect();
        let mut body = InterfaceBody::new(&modes, &rec, h);
        body.set_shapes(&shape);
        let reference = Reference {
            shape: (0..n)
                .map(|k| std::array::from_fn(|i| InterfaceBody::stored(shape(k, i))))
                .collect(),
            w2,
            damp,
            dinv: d.iter().map(|d| 1.0 / d).collect(),
            rec,
            x: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            h,
        };
        (body, reference)
    }

    /// Runs `body` against `reference` for 5,000 samples under interface forces fed back
    /// from the displacements plus a kick every 700 samples; returns the largest deviation of
    /// the interface displacements and the receiver velocity, each relative to its peak.
    fn deviation(body: &mut InterfaceBody, reference: &mut Reference) -> (f64, f64) {
        let (mut du, mut dout, mut peak_u, mut peak_out) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for s in 0..5_000 {
            let (uf, ur) = (body.interface_free(), reference.predict());
            for i in 0..INTERFACE_ROWS {
                du = du.max((uf[i] - ur[i]).abs());
                peak_u = peak_u.max(ur[i].abs());
            }
            let kick = if s % 700 == 0 { 1.0 } else { 0.0 };
            let lambda: [f64; INTERFACE_ROWS] =
                std::array::from_fn(|i| kick * (i as f64 - 7.5) - 1e3 * ur[i]);
            let (of, or) = (body.commit(&lambda), reference.commit(&lambda));
            dout = dout.max((of - or).abs());
            peak_out = peak_out.max(or.abs());
        }
        (du / peak_u, dout / peak_out)
    }

    fn mixed_shapes(k: usize, i: usize) -> f64 {
        ((k * 7 + i * 3) % 11) as f64 * 0.1 - 0.45
    }

    /// The f32 pass, on every instruction set the CPU has, follows the f64 update within
    /// 2·10⁻⁵ of the peaks. f32 rounds each operation to 6·10⁻⁸; the slowest mode (120 Hz,
    /// ζ = 1 %) remembers ~6,000 samples, so its errors add to ~5·10⁻⁶ as a random walk
    /// (4·10⁻⁴ only if every one had the same sign). 2·10⁻⁵ is four random walks; measured
    /// ~10⁻⁶.
    #[test]
    fn the_f32_body_pass_follows_the_f64_update() {
        for isa in Isa::all() {
            let (mut body, mut reference) = bodies(mixed_shapes);
            body.set_isa(isa);
            let (du, dout) = deviation(&mut body, &mut reference);
            eprintln!("{}: interface {du:.1e}, receiver {dout:.1e}", isa.name());
            assert!(du < 2e-5 && dout < 2e-5, "{}: {du:e} {dout:e}", isa.name());
        }
    }

    /// Rows without body shapes are not stepped, and the rest behave as with them stored: a
    /// body whose rows 3, 8-11 and 15 are zero follows the reference as closely.
    #[test]
    fn rows_that_do_not_see_the_body_are_skipped() {
        let masked = |k: usize, i: usize| match i {
            3 | 8..=11 | 15 => 0.0,
            _ => mixed_shapes(k, i),
        };
        let (mut body, mut reference) = bodies(masked);
        assert_eq!(body.live_count, 10);
        assert_eq!(body.shape(5, 9), 0.0);
        assert_eq!(body.shape(5, 12), InterfaceBody::stored(masked(5, 12)));
        let (du, dout) = deviation(&mut body, &mut reference);
        assert!(du < 2e-5 && dout < 2e-5, "{du:e} {dout:e}");
        assert!(body.interface_free()[9] == 0.0);
    }

    /// A kicked body left to decay never holds subnormal f32 states (which cost a hundred
    /// cycles an operation): over 3 s of free decay of the 37-mode body (ζ = 1%: the fastest
    /// mode, 5.5 kHz, falls by 10⁻³⁰ in 0.2 s) every state is zero or normal at every sample,
    /// and the slowest (120 Hz, down by 10⁻¹⁰) still rings. A per-value threshold would let
    /// the displacements go subnormal at their zero crossings.
    #[test]
    fn a_decayed_body_is_flushed_not_subnormal() {
        let (mut body, _) = bodies(mixed_shapes);
        let kick: [f64; INTERFACE_ROWS] = std::array::from_fn(|i| 1e-3 * (i as f64 - 7.5));
        body.commit(&kick);
        let zero = [0.0; INTERFACE_ROWS];
        for n in 0..(3 * 48_000) {
            body.commit(&zero);
            for k in 0..body.x.len() {
                let (x, v, a) = (body.x[k], body.v[k], body.a[k]);
                assert!(
                    !(x.is_subnormal() || v.is_subnormal() || a.is_subnormal()),
                    "sample {n}, mode {k}: subnormal state x {x:e}, v {v:e}, a {a:e}"
                );
            }
        }
        assert!(
            body.x.iter().any(|&x| x != 0.0),
            "the slowest mode still rings"
        );
    }
}
