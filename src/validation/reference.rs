//! The reference solver: **offline validation only, not the audio path.** It
//! allocates, runs thousands of times slower than real time, and exists to check the
//! run-time [`Coupled`](crate::engine::coupled::Coupled) model against an independent solution.
//!
//! What it integrates is the whole instrument as one FEM system, eq. 13 with the strings
//! included as tensioned beam elements and the ties eliminated (no substructuring, no
//! Craig-Bampton strings, no residual flexibility):
//!
//! ```text
//! M ü + C u̇ + K u = b_y f_y(t) + b_z f_z(t),      (f_y, f_z) from eqs. 1, 14-15
//! ```
//!
//! in continuous time, with the embedded Dormand-Prince 5(4) pair and an adaptive
//! (PI-controlled) step, as the paper does.
//!
//! # The spectral cut, and why the state is the full system's modal coordinates
//!
//! Integrated as it stands, the FEM is absurdly stiff for an explicit scheme: the drilling
//! and axial string stiffnesses put its top eigenfrequency far above the audio range (the
//! coarse mesh's `M⁻¹K` reaches 2e13 s⁻², 710 kHz, by power iteration), and with the
//! paper's `C = βK` a mode at ω has a real eigenvalue near `-βω²`. The explicit step would
//! be `h ≲ 3.3 / (β ω_max²)` ≈ 1.7 ns: 3e7 steps, each with sparse M-solves, for 50 ms
//! (undamped it would be 0.7 µs). So the eigen-components of
//! the full system above `max_freq_hz` are projected out: with `Φ` the M-orthonormal modes of
//! the full `(K, M)` below the cut, the state is confined to `u = Φ q`, and the projected
//! equation `M ü = Π(-C u̇ - K u + b f)` with `Π = M Φ Φᵀ` becomes, since `Φᵀ M Φ = I`,
//!
//! ```text
//! q̈ = -Φᵀ C Φ q̇ - Ω² q + Φᵀ b f.
//! ```
//!
//! Integrating `u` and `u̇` in the full DOFs with an M-solve per stage would give the same
//! numbers at `n/m` times the cost (each stage would apply `Φ Φᵀ` anyway), so the state is
//! `(q, q̇)`. For the paper's damping `Φᵀ C Φ = β Ω²` exactly; for the default (loss
//! factors, which are not a damping matrix) each full mode gets the modal-strain-energy
//! ratio `ζ = ½ Σ_p η_p E_p/E`, i.e. `C = M Φ diag(2ζω) Φᵀ M`.
//!
//! What this keeps independent of the run-time model: the strings are FEM beams of the
//! full mesh and couple to the body through its shared nodes, the modes are those of the
//! whole coupled instrument (not of a body substructure joined by a per-sample constraint
//! solve), time is continuous (no trapezoidal rule, no prewarping, no sample clock inside),
//! and the friction law is evaluated as a plain function of the bow-point velocity.
//!
//! # The friction law as an ODE right-hand side
//!
//! Eq. 1 is itself a regularised law: its stick branch is the finite slope `-μ_s/v0`, so
//! `f_N = f_B μ(v̂ - v_B)` is a continuous, piecewise smooth function of the state and the
//! equation of motion is an ordinary ODE (no set-valued stick, no events, no hysteresis
//! rule). Its stick branch is a damper of `μ_s f_B / v0` (117 N s/m for the paper's bow)
//! on the bow point's modal mass, the stiffest part of the problem; the kinks at
//! `|Δv| = v0` and the fast jumps between branches (where the slip branch's negative
//! slope makes the contact locally unstable) are resolved by the step controller, which
//! shrinks the step there. The engine's hysteresis rule ("stay on the branch while it has
//! an intersection") is the zero-mass limit of these jumps.
//!
//! # Cost (coarse mesh, dev profile)
//!
//! The dense decomposition of the 2,946-DOF system takes 10-15 s and yields 764 modes below
//! 40 kHz (542 below 24 kHz). The bow point's modal mass is then 2.4e-6 kg, so the stick
//! branch's time constant is 2e-8 s. For the paper's bow with `C = βK` the 50 ms take
//! 113,000 accepted steps (mean 4.4e-7 s, smallest 7e-9 s at the slip transitions) and
//! 5-10 s; with the default damping, whose stick-slip keeps going, the mean step is
//! 1.4e-7 s (24 kHz cut) and 50 ms take 10-15 s.

use crate::engine::bow::{BowInput, directions};
use crate::engine::friction::FrictionLaw;
use crate::fem::{AssemblyError, Coupling, System, assemble};
use crate::modal::analysis::Modes;
use crate::modal::dense::{DenseEigenError, dense_modes_below};
use crate::modal::preset::DampingPreset;
use crate::model::{ErhuModel, StringId};

/// What the reference integrates and how accurately.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSettings {
    pub bowed: StringId,
    pub damping: DampingPreset,
    /// Spectral cut (Hz): eigen-components of the full system above it are projected out.
    /// On the coarse mesh the bowed 50 ms change by 3.8% from 24 to 40 kHz and by 0.42% from
    /// 40 to 60 kHz: the default is 40 kHz.
    pub max_freq_hz: f64,
    /// Relative tolerance of the step controller. 1e-8 (the default) and 1e-9 agree to 1e-4
    /// on the bowed 50 ms; 1e-6 is 1% off, the slip transitions need the tighter control.
    pub rtol: f64,
    /// Absolute tolerance (m/s) on each mode's contribution to the bow-point velocity;
    /// displacements get `atol / ω` per mode.
    pub atol: f64,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        Self {
            bowed: StringId::Outer,
            damping: DampingPreset::Paper,
            max_freq_hz: 40_000.0,
            rtol: 1e-8,
            atol: 1e-9,
        }
    }
}

/// Why the reference could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    #[error(transparent)]
    Eigen(#[from] DenseEigenError),
    #[error("bad reference settings: {0}")]
    Settings(String),
    #[error("step size underflow at t = {t:e} s (h = {h:e} s)")]
    StepUnderflow { t: f64, h: f64 },
}

/// One output sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceSample {
    /// Time (s).
    pub time: f64,
    /// Bow-point velocity along y_S and z_S (m/s).
    pub velocity: [f64; 2],
    /// Bow-point velocity along the bowing direction ŷ (m/s).
    pub along: f64,
    /// Friction force f_N (N).
    pub friction: f64,
    /// Velocity at the receiving point along the global z axis (m/s), as the engine's.
    pub receiver_velocity: f64,
}

/// What the step controller did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    pub accepted: usize,
    pub rejected: usize,
    pub rhs_evaluations: usize,
    /// Smallest and largest accepted step (s), excluding steps cut short to land on an
    /// output sample.
    pub h_min: f64,
    pub h_max: f64,
}

impl StepStats {
    /// Mean accepted step over a run of `duration` seconds.
    pub fn mean_step(&self, duration: f64) -> f64 {
        duration / self.accepted.max(1) as f64
    }
}

// Dormand-Prince 5(4) (Hairer, Nørsett & Wanner, "Solving ODEs I", table 5.2). The
// system is autonomous (the bow is constant between calls), so the nodes c_i are not needed.
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus the embedded fourth-order ones (the error estimate).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// The full instrument, bowed, in the modal coordinates of its own eigenmodes below the cut.
pub struct Reference {
    settings: ReferenceSettings,
    law: FrictionLaw,
    /// ω² and the modal damping coefficient (Φᵀ C Φ, diagonal) of each kept mode.
    omega2: Vec<f64>,
    damp: Vec<f64>,
    /// Mode shapes at the bow node projected on y_S and z_S.
    bow_y: Vec<f64>,
    bow_z: Vec<f64>,
    /// Mode shapes at the receiving point, global z.
    receiver: Vec<f64>,
    /// Error weights: 1 / absolute tolerance per state component.
    atol: Vec<f64>,
    /// State `(q, q̇)`, time, the controller's next step and its previous error.
    y: Vec<f64>,
    t: f64,
    h_next: f64,
    err_old: f64,
    /// Stage derivatives (FSAL: `k[6]` of a step is `k[0]` of the next) and scratch.
    k: [Vec<f64>; 7],
    stage: Vec<f64>,
    y_new: Vec<f64>,
    /// Whether `k[0]` holds f(t, y) for the current bow.
    fresh: bool,
    pub stats: StepStats,
    max_residual: f64,
}

impl Reference {
    /// Assembles the model's full mesh, solves its modes below the cut and sets up the
    /// integrator at rest. Seconds to a minute on the coarse mesh.
    pub fn new(
        model: &ErhuModel,
        settings: &ReferenceSettings,
        law: FrictionLaw,
    ) -> Result<Self, ReferenceError> {
        if !(settings.max_freq_hz.is_finite() && settings.max_freq_hz > 0.0) {
            return Err(ReferenceError::Settings(format!(
                "max_freq_hz must be a positive frequency, got {}",
                settings.max_freq_hz
            )));
        }
        let system = assemble(&model.mesh, Coupling::Eliminated)?;
        let modes = dense_modes_below(&system, settings.max_freq_hz)?;
        Self::from_modes(model, &system, &modes, settings, law)
    }

    /// As [`new`](Self::new), from modes already solved (those above the cut are ignored).
    pub fn from_modes(
        model: &ErhuModel,
        system: &System,
        modes: &Modes,
        settings: &ReferenceSettings,
        law: FrictionLaw,
    ) -> Result<Self, ReferenceError> {
        let s = *settings;
        if !(s.rtol > 0.0 && s.atol > 0.0 && s.rtol < 1.0) {
            return Err(ReferenceError::Settings(format!(
                "tolerances must be positive (rtol {}, atol {})",
                s.rtol, s.atol
            )));
        }
        let upper = (std::f64::consts::TAU * s.max_freq_hz).powi(2);
        let kept: Vec<usize> = (0..modes.len())
            .filter(|&i| modes.eigenvalues[i] > 0.0 && modes.eigenvalues[i] <= upper)
            .collect();
        if kept.is_empty() {
            return Err(ReferenceError::Settings("no modes below the cut".into()));
        }
        let sp = model.string(s.bowed);
        let bow_eq = system.dofs.node_equations(sp.bow);
        let rec_eq = system.dofs.node_equations(model.receiving_point);
        let at = |eq: Option<usize>, i: usize| eq.map_or(0.0, |e| modes.shapes[(e, i)]);
        let project =
            |dir: [f64; 3], i: usize| -> f64 { (0..3).map(|a| dir[a] * at(bow_eq[a], i)).sum() };
        let bow_y: Vec<f64> = kept.iter().map(|&i| project(sp.axes[1], i)).collect();
        let bow_z: Vec<f64> = kept.iter().map(|&i| project(sp.axes[2], i)).collect();
        let receiver: Vec<f64> = kept.iter().map(|&i| at(rec_eq[2], i)).collect();
        let omega2: Vec<f64> = kept.iter().map(|&i| modes.eigenvalues[i]).collect();
        let damping = s.damping.damping();
        let damp: Vec<f64> = kept
            .iter()
            .map(|&i| {
                let w = modes.eigenvalues[i].sqrt();
                2.0 * damping.ratio(w, &modes.strain[i]) * w
            })
            .collect();
        let m = kept.len();
        // A mode's velocity error reaches the bow as |φ_b| times itself; modes hardly seen
        // at the bow still get a tolerance no looser than 100x the best-seen mode's.
        let weight: Vec<f64> = (0..m).map(|i| bow_y[i].hypot(bow_z[i])).collect();
        let floor = 1e-2 * weight.iter().copied().fold(0.0, f64::max);
        let mut atol = vec![0.0; 2 * m];
        for i in 0..m {
            let tol_v = s.atol / weight[i].max(floor);
            atol[m + i] = tol_v;
            atol[i] = tol_v / omega2[i].sqrt();
        }
        Ok(Self {
            settings: s,
            law: law.sanitized(),
            omega2,
            damp,
            bow_y,
            bow_z,
            receiver,
            atol,
            y: vec![0.0; 2 * m],
            t: 0.0,
            h_next: 1e-8,
            err_old: 1e-4,
            k: std::array::from_fn(|_| vec![0.0; 2 * m]),
            stage: vec![0.0; 2 * m],
            y_new: vec![0.0; 2 * m],
            fresh: false,
            stats: StepStats {
                h_min: f64::INFINITY,
                ..Default::default()
            },
            max_residual: kept.iter().map(|&i| modes.residuals[i]).fold(0.0, f64::max),
        })
    }

    /// Largest relative eigen-residual `‖Kφ - λMφ‖ / (‖Kφ‖ + λ‖Mφ‖)` of the kept modes.
    pub fn max_residual(&self) -> f64 {
        self.max_residual
    }

    /// Number of modes of the full system below the cut.
    pub fn modes(&self) -> usize {
        self.omega2.len()
    }

    pub fn settings(&self) -> &ReferenceSettings {
        &self.settings
    }

    /// Effective mass (kg) of the bow point along the bowing direction at `angle`: the
    /// inverse of `Σ (φ·ŷ)²`. With the stick branch's damping `μ_s f_B / v0` it sets the
    /// stiffest time constant of the problem.
    pub fn bow_mass(&self, angle: f64) -> f64 {
        let (along, _) = directions(angle);
        let s: f64 = (0..self.modes())
            .map(|i| (along[0] * self.bow_y[i] + along[1] * self.bow_z[i]).powi(2))
            .sum();
        1.0 / s
    }

    /// Back to rest at t = 0.
    pub fn reset(&mut self) {
        self.y.iter_mut().for_each(|x| *x = 0.0);
        self.t = 0.0;
        self.h_next = 1e-8;
        self.err_old = 1e-4;
        self.fresh = false;
        self.stats = StepStats {
            h_min: f64::INFINITY,
            ..Default::default()
        };
    }

    /// Bow-point velocities (y_S, z_S) of a state.
    fn bow_velocity(&self, y: &[f64]) -> [f64; 2] {
        let m = self.modes();
        let v = &y[m..];
        let vy: f64 = self.bow_y.iter().zip(v).map(|(a, b)| a * b).sum();
        let vz: f64 = self.bow_z.iter().zip(v).map(|(a, b)| a * b).sum();
        [vy, vz]
    }

    /// Friction force and the string forces (f_y, f_z) of eqs. 1 and 15 at a state.
    fn forces(&self, bow: &Bow, y: &[f64]) -> (f64, [f64; 2]) {
        let v = self.bow_velocity(y);
        let v_along = bow.along[0] * v[0] + bow.along[1] * v[1];
        let f_n = if bow.force > 0.0 {
            bow.force * self.law.coefficient(v_along - bow.speed)
        } else {
            0.0
        };
        let f = [
            bow.along[0] * f_n + bow.normal[0] * bow.force,
            bow.along[1] * f_n + bow.normal[1] * bow.force,
        ];
        (f_n, f)
    }

    /// `dy = f(y)`.
    fn rhs(
        omega2: &[f64],
        damp: &[f64],
        by: &[f64],
        bz: &[f64],
        f: [f64; 2],
        y: &[f64],
        dy: &mut [f64],
    ) {
        let m = omega2.len();
        let (q, v) = y.split_at(m);
        let (dq, dv) = dy.split_at_mut(m);
        dq.copy_from_slice(v);
        for i in 0..m {
            dv[i] = -damp[i] * v[i] - omega2[i] * q[i] + by[i] * f[0] + bz[i] * f[1];
        }
    }

    fn eval(&mut self, bow: &Bow, which: Option<usize>) {
        let (_, f) = match which {
            None => self.forces(bow, &self.y),
            Some(_) => self.forces(bow, &self.stage),
        };
        let (src, dst) = match which {
            None => (&self.y, 0),
            Some(s) => (&self.stage, s),
        };
        let mut out = std::mem::take(&mut self.k[dst]);
        Self::rhs(
            &self.omega2,
            &self.damp,
            &self.bow_y,
            &self.bow_z,
            f,
            src,
            &mut out,
        );
        self.k[dst] = out;
        self.stats.rhs_evaluations += 1;
    }

    /// Advances to time `t_end` under a constant bow, adapting the step.
    pub fn advance_to(&mut self, t_end: f64, bow: BowInput) -> Result<(), ReferenceError> {
        let (speed, force, angle) = bow.sanitized();
        let (along, normal) = directions(angle);
        let bow = Bow {
            speed,
            force,
            along,
            normal,
        };
        if !self.fresh {
            self.eval(&bow, None);
            self.fresh = true;
        }
        let n = self.y.len();
        let rtol = self.settings.rtol;
        // PI step control (Hairer's DOPRI5 defaults).
        let (safe, fac_min, fac_max, beta) = (0.9, 0.2, 10.0, 0.04);
        let expo = 0.2 - 0.75 * beta;
        while self.t < t_end * (1.0 - 1e-15) {
            let remaining = t_end - self.t;
            let clipped = self.h_next >= remaining;
            let h = if clipped { remaining } else { self.h_next };
            if h < 1e-16 * self.t.max(1e-3) {
                return Err(ReferenceError::StepUnderflow { t: self.t, h });
            }
            for (s, row) in A.iter().enumerate().skip(1) {
                for j in 0..n {
                    let mut acc = 0.0;
                    for (r, a) in row.iter().enumerate().take(s) {
                        acc += a * self.k[r][j];
                    }
                    self.stage[j] = self.y[j] + h * acc;
                }
                self.eval(&bow, Some(s));
            }
            // Stage 7's argument is the fifth-order solution (FSAL): it is `stage` now.
            let mut err = 0.0;
            for j in 0..n {
                let mut e = 0.0;
                for (r, ej) in E.iter().enumerate() {
                    e += ej * self.k[r][j];
                }
                let scale = self.atol[j] + rtol * self.y[j].abs().max(self.stage[j].abs());
                err += (h * e / scale).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if err <= 1.0 {
                self.t = if clipped { t_end } else { self.t + h };
                self.y_new.copy_from_slice(&self.stage);
                std::mem::swap(&mut self.y, &mut self.y_new);
                self.k.swap(0, 6);
                self.stats.accepted += 1;
                if !clipped {
                    self.stats.h_min = self.stats.h_min.min(h);
                    self.stats.h_max = self.stats.h_max.max(h);
                }
                let fac = (err.max(1e-10).powf(expo) / self.err_old.powf(beta) / safe)
                    .clamp(1.0 / fac_max, 1.0 / fac_min);
                self.err_old = err.max(1e-4);
                if !clipped {
                    self.h_next = h / fac;
                }
            } else {
                self.stats.rejected += 1;
                let fac = (err.powf(expo) / safe).min(1.0 / fac_min);
                self.h_next = h / fac;
            }
        }
        Ok(())
    }

    /// The current output sample.
    pub fn sample(&self, bow: BowInput) -> ReferenceSample {
        let (speed, force, angle) = bow.sanitized();
        let (along, normal) = directions(angle);
        let b = Bow {
            speed,
            force,
            along,
            normal,
        };
        let (f_n, _) = self.forces(&b, &self.y);
        let v = self.bow_velocity(&self.y);
        let m = self.modes();
        ReferenceSample {
            time: self.t,
            velocity: v,
            along: along[0] * v[0] + along[1] * v[1],
            friction: f_n,
            receiver_velocity: self
                .receiver
                .iter()
                .zip(&self.y[m..])
                .map(|(a, b)| a * b)
                .sum(),
        }
    }

    /// Renders `samples` output samples at `sample_rate` under a constant bow applied from
    /// t = 0, from rest: sample `i` is the state at `t = (i + 1) / sample_rate`, the time
    /// the engine's `i`-th step ends at.
    pub fn render(
        &mut self,
        bow: BowInput,
        sample_rate: f64,
        samples: usize,
    ) -> Result<Vec<ReferenceSample>, ReferenceError> {
        self.reset();
        let mut out = Vec::with_capacity(samples);
        for i in 0..samples {
            self.advance_to((i + 1) as f64 / sample_rate, bow)?;
            out.push(self.sample(bow));
        }
        Ok(out)
    }
}

/// The bow with its directions resolved.
struct Bow {
    speed: f64,
    force: f64,
    along: [f64; 2],
    normal: [f64; 2],
}
