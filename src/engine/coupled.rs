//! The paper's coupled model at run time, substructured so the strings' length can follow the
//! finger: each string's playing segment
//! as Craig-Bampton subsystems (axial x_S and transverse y_S, z_S), the body as its truncated
//! modal basis from the asset, joined at the bridge and nut by Lagrange multipliers (eq. 13
//! on reduced blocks) solved every sample together with the bow's friction law.
//!
//! Both sides step by the trapezoidal (average-acceleration) rule, so each side's interface
//! displacement at the new sample is its free value plus a constant compliance times the new
//! interface forces λ. The constraint "string end = body point" is then a small linear
//! system `G λ = d - e f` (G precomputed and inverted, f the force at the bow point), and the
//! bow-point velocity is linear in f too: eq. 1 is solved in closed form as in Kishi's model.
//! The twist is a fourth axis, coupled to the body's rotation about the string; the bow,
//! acting at the string's axis (eqs. 6-7), does not drive it.

// Index loops here run over several arrays of one length at once, mirroring the matrix
// formulas; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

use super::body::{INTERFACE_ROWS, InterfaceBody};
use super::bow::{BowInput, directions};
use super::friction::{ContactForce, FrictionLaw, ThetaContact};
use super::microphone::{MICROPHONES, MicrophoneError, Microphones};
use super::mode_coupling;
use super::segment::{
    Axis, AxisSpec, BowCommit, ModeDamping, PointShape, Predicted, Segment, SegmentStep,
    advance_all,
};
use super::simd::{Isa, Simd, WithSimd};
use super::trapezoid::{self, Trapezoid};
use crate::modal::air::SILENT_SURFACE;
use crate::modal::asset::{Medium, ValidAsset};
use crate::modal::preset::{DampingPreset, PAPER_STIFFNESS_DAMPING};
use crate::model::StringId;

/// Where the segment of `string` along `axis` sits in [`Coupled`]'s segments: string-major,
/// in [`Axis::ALL`] order.
fn segment_id(string: StringId, axis: Axis) -> usize {
    Axis::ALL.len() * string.index() + axis.index()
}

/// Constraint rows at most: two strings, two ends, four axes.
const MAX_ROWS: usize = INTERFACE_ROWS;

/// One constraint row: a string segment's end coordinate equals the body point's motion
/// along the segment's axis.
#[derive(Clone, Debug)]
struct Row {
    segment: usize,
    end: usize,
    /// First of the body point's three DOFs the row projects on: 0 (the translations) for a
    /// translation axis, 3 (the rotations) for the twist.
    dof: usize,
    /// Body modal shapes projected on the axis, per kept body mode.
    body: Vec<f64>,
}

/// The coupled instrument, both strings open or stopped, one of them bowed.
pub struct Coupled {
    segments: Vec<Segment>,
    rows: Vec<Row>,
    /// S⁻¹ e for each row's end coordinate, within its segment.
    end_response: Vec<Vec<f64>>,
    /// The stepped body modes' terms in the trapezoidal rule.
    body_modes: Vec<Trapezoid>,
    /// Share of the receiver's modal participation in the modes stepped (1 when the rate
    /// keeps every body mode wanted).
    receiver_share: f64,
    /// The body's modes, their state and their per-sample pass (the vectorised kernel).
    body: InterfaceBody,
    g_inv: Vec<f64>,
    /// G⁻¹ by columns (`g_inv_cols[j][i]` = `g_inv[i nr + j]`), for the per-sample `G⁻¹ d`.
    g_inv_cols: [[f64; MAX_ROWS]; MAX_ROWS],
    /// Body side of G without masks: h²/4 Σ_k A_ik A_jk / D_k plus the residual flexibility.
    g_body: Vec<f64>,
    /// Open lengths, and whether each string is open (its nut rows couple to the body) or
    /// stopped (its far end is held).
    open_length: [f64; 2],
    open: [bool; 2],
    /// String of each row.
    row_string: Vec<usize>,
    /// Bowing point (m from the bridge).
    bow_position: f64,
    /// Whether the body moves (false: every end is held, Kishi's fixed ends).
    body_moves: bool,
    /// Bowed string's transverse segments (y_S, z_S), bow shape and S⁻¹ b for each (sized
    /// for the larger string, so the bow can move between strings without allocating).
    bow_segments: [usize; 2],
    bow_shape: [Vec<f64>; 2],
    bow_response: [Vec<f64>; 2],
    /// M⁻¹ b per bowed plane (ends held where their rows are rigid): the acceleration a
    /// unit friction force adds at fixed displacement and velocity, and the reactions it
    /// puts on the held ends. See the friction solve in `step`.
    bow_inertial: [Vec<f64>; 2],
    bow_inertial_reaction: [[f64; 2]; 2],
    /// `Segment::end_projection` of each bow shape: lets the fused step add the bow's force
    /// without a pass of its own.
    bow_p: [[f64; 2]; 2],
    /// The bow-string contact; its last force is the one the stored accelerations hold.
    contact: ThetaContact,
    /// The last bow angle and its [`directions`], kept: the angle changes at the control
    /// rate at most, and a sine and cosine every sample would be 3% of the step.
    bow_angle: f64,
    bow_directions: ([f64; 2], [f64; 2]),
    law: FrictionLaw,
    /// A finger's pull on the bowed string at the bow point, along the bowing direction (N):
    /// held until set again; its release plucks the string.
    pluck: f64,
    /// A light finger on the bowed string: where it touches (m from the bridge) and its
    /// damping on each transverse plane in the string's wave impedances (zero when no
    /// finger touches); the damping in N s/m follows the tension at each refresh.
    touch_position: Option<f64>,
    touch_damping: f64,
    /// The touched point's shape and end projection on each bowed plane, as the bow's.
    touch_shape: [Vec<f64>; 2],
    touch_response: [Vec<f64>; 2],
    touch_p: [[f64; 2]; 2],
    /// Instruction set of the string segments' passes (the body keeps its own).
    isa: Isa,
    h: f64,
    /// Each segment's free response at the next sample (no new force on it) and its free
    /// accelerations, left by the last step's pass; `predicted` is false when a change
    /// between samples (of a length, a tension, the bow, a touching finger or the state)
    /// made them stale, and the next step predicts afresh.
    pred: [Predicted; MAX_ROWS / 2],
    seg_free: Vec<Vec<f64>>,
    predicted: bool,
    // Scratch, sized at construction.
    /// Each body mode's shape on every row, mode-major and padded, so the per-sample
    /// projections run over contiguous fixed-size lanes.
    shape_by_mode: Vec<[f64; MAX_ROWS]>,
    /// G and the inversion's working copy.
    g_scratch: Vec<f64>,
    /// The bow's coupling to the interface solve, per transverse plane, refreshed by
    /// `set_length` (it depends on the lengths, not on the per-sample bow values).
    bow_coupling: BowCoupling,
    /// In air: the microphones that hear the body's compact sources.
    listener: Option<Microphones>,
}

/// Per bowed plane b (y_S, z_S), with a unit bowing direction along it: `c[b]` maps λ to the
/// bow velocity, `w[b] = G⁻¹ e_b` is λ's response to a unit force at the bow point (the
/// friction's, the pressing force's or a finger's pull), and `y[b][b']`
/// the bow point's velocity on plane b per newton on plane b' (its own admittance less what
/// the interface takes back, and less what a touching finger takes).
///
/// A light finger's damping force on each plane, `F_t = -c v_t`, is linear in the velocity
/// it meets, so it is solved with the step and eliminated: with `v_t = v_t,free + Y_tb f +
/// Y_tt F_t`, `F_t = -K (v_t,free + Y_tb f)`, `K = c (I + c Y_tt)⁻¹`, and the bow meets
/// `v_b,free - Y_bt K v_t,free` and the admittance `Y_bb - Y_bt K Y_tb`. Taken explicitly
/// instead, the damper's loop gain `c Y_tt` is about 1 at `c = 2 Z₀` and the step
/// diverges.
#[derive(Clone, Debug, Default)]
struct BowCoupling {
    c: [[f64; MAX_ROWS]; 2],
    w: [[f64; MAX_ROWS]; 2],
    y: [[f64; 2]; 2],
    /// The bow's admittance without the finger, `Y_bb`.
    y_free: [[f64; 2]; 2],
    /// The touched point's `c` and `w`, and its admittances `Y_tt`, `Y_bt`, `Y_tb`.
    touch_c: [[f64; MAX_ROWS]; 2],
    touch_w: [[f64; MAX_ROWS]; 2],
    y_tt: [[f64; 2]; 2],
    y_bt: [[f64; 2]; 2],
    touch_from_bow: [[f64; 2]; 2],
    /// `K` and `Y_bt K` at the finger's present damping.
    touch_gain: [[f64; 2]; 2],
    bow_from_touch_gain: [[f64; 2]; 2],
}

/// Where the pegs, the fingers and the bow are: what [`Coupled::place`] sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Each string's tension (N), indexed by [`StringId::index`].
    pub tension: [f64; 2],
    /// Each string's sounding length, from the bridge to the finger or the nut (m).
    pub length: [f64; 2],
    pub bowed: StringId,
    /// Bowing point, from the bridge (m).
    pub bow_position: f64,
    /// Where a light finger touches the bowed string, from the bridge (m): a point damper
    /// of [`Coupled::set_touch_damping`]'s strength. `None`: no finger touches.
    pub touch: Option<f64>,
}

/// What one sample produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CoupledSample {
    pub displacement: [f64; 2],
    pub velocity: [f64; 2],
    pub relative_velocity: f64,
    pub friction: f64,
    /// Force of the bowed string on the bridge (y_S, z_S), N.
    pub bridge_force: [f64; 2],
    /// Skin-normal velocity at the receiving point (m/s).
    pub receiver_velocity: f64,
    /// Sound pressure at each microphone (Pa); zero in vacuo or before a microphone is
    /// placed.
    pub pressure: [f64; MICROPHONES],
}

/// What the strings are joined to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Body {
    /// The reduced FEM body of the asset (the paper's coupled model).
    #[default]
    Modal,
    /// Immovable ends and flexible strings without bending stiffness: Kishi's ideal string
    /// (section 2.1), whose bridge force drives the body one way in the `uncoupled` model.
    RigidIdeal,
}

/// Which string is bowed where, and how long each string sounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledSettings {
    pub bowed: StringId,
    /// Bowing point, from the bridge (m).
    pub bow_position: f64,
    /// Stopped length of each string (m); the open length couples at the nut.
    pub lengths: [f64; 2],
    pub damping: DampingPreset,
    pub sample_rate: f64,
    /// Body modes above this frequency (Hz) are not stepped; their static compliance stays
    /// at the interface. `f64::INFINITY` keeps every mode the sample rate allows.
    pub body_max_hz: f64,
    /// The body in vacuo (the paper's) or in air (with microphones).
    pub medium: Medium,
}

/// Sample rates the engine runs at (Hz): any a host may choose, fractional ones included.
/// Modes above [`trapezoid::MAX_FREQ_FRACTION`] of the rate are not stepped, so below
/// about 4 kHz the top notes and below about 3 kHz the whole body fall silent
/// (`Instrument::rate_limits` says what a rate holds).
pub const SAMPLE_RATES: std::ops::RangeInclusive<f64> = 1_000.0..=768_000.0;

/// Strongest damping a touching finger gives, in the string's wave impedances: there the
/// touch has become a stop.
pub const MAX_TOUCH_DAMPING: f64 = 50.0;

impl CoupledSettings {
    fn check(&self) -> Result<(), CoupledError> {
        if !SAMPLE_RATES.contains(&self.sample_rate) {
            return Err(CoupledError::SampleRate(self.sample_rate));
        }
        let setting = |name, value: f64, ok: bool, range| {
            if ok {
                Ok(())
            } else {
                Err(CoupledError::Setting { name, value, range })
            }
        };
        let p = self.bow_position;
        setting("bow position", p, p.is_finite() && p > 0.0, "positive")?;
        for l in self.lengths {
            setting("string length", l, l.is_finite() && l > 0.0, "positive")?;
        }
        let m = self.body_max_hz;
        setting("body_max_hz", m, m > 0.0, "positive")
    }
}

/// Inverts the `n × n` row-major `a` into `inv` (Gauss-Jordan with partial pivoting) without
/// allocating: `work` holds a copy of `a`.
fn invert_into(a: &[f64], n: usize, work: &mut [f64], inv: &mut [f64]) {
    work[..n * n].copy_from_slice(&a[..n * n]);
    inv[..n * n].iter_mut().for_each(|x| *x = 0.0);
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    for c in 0..n {
        let mut p = c;
        for r in c + 1..n {
            if work[r * n + c].abs() > work[p * n + c].abs() {
                p = r;
            }
        }
        for k in 0..n {
            work.swap(c * n + k, p * n + k);
            inv.swap(c * n + k, p * n + k);
        }
        let d = work[c * n + c];
        for k in 0..n {
            work[c * n + k] /= d;
            inv[c * n + k] /= d;
        }
        for r in 0..n {
            if r != c {
                let f = work[r * n + c];
                if f != 0.0 {
                    for k in 0..n {
                        work[r * n + k] -= f * work[c * n + k];
                        inv[r * n + k] -= f * inv[c * n + k];
                    }
                }
            }
        }
    }
}

/// `G⁻¹ d` by columns over the first `rows` rows: each λ_i sums its terms in the order
/// j = 0, 1, … on every instruction set.
struct InterfaceSolve<'a> {
    g_inv_cols: &'a [[f64; MAX_ROWS]; MAX_ROWS],
    d: &'a [f64; MAX_ROWS],
    rows: usize,
}

impl WithSimd for InterfaceSolve<'_> {
    type Output = [f64; MAX_ROWS];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> [f64; MAX_ROWS] {
        let mut lam = [0.0f64; MAX_ROWS];
        {
            let (acc, _) = S::as_mut_simd_f64s(&mut lam);
            for (col, &dj) in self.g_inv_cols.iter().zip(self.d).take(self.rows) {
                let (col, _) = S::as_simd_f64s(col);
                let dj = simd.splat_f64s(dj);
                for (l, g) in acc.iter_mut().zip(col) {
                    *l = simd.mul_add_e_f64s(*g, dj, *l);
                }
            }
        }
        lam
    }
}

impl InterfaceSolve<'_> {
    fn scalar(self) -> [f64; MAX_ROWS] {
        let mut lam = [0.0f64; MAX_ROWS];
        for (col, dj) in self.g_inv_cols.iter().zip(self.d).take(self.rows) {
            for (l, g) in lam.iter_mut().zip(col) {
                *l += g * dj;
            }
        }
        lam
    }
}

/// Why a coupled model cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CoupledError {
    #[error("sample rate {0} Hz is outside {min} to {max} Hz", min = SAMPLE_RATES.start(), max = SAMPLE_RATES.end())]
    SampleRate(f64),
    #[error("the modal asset is inconsistent: {0}")]
    Asset(String),
    #[error(transparent)]
    Microphone(#[from] MicrophoneError),
    #[error("microphones need the body in air")]
    NoMicrophones,
    #[error("{name} must be {range}, got {value}")]
    Setting {
        name: &'static str,
        value: f64,
        range: &'static str,
    },
}

impl Coupled {
    /// The paper's coupled model: the strings joined to the asset's modal body.
    pub fn new(
        asset: &ValidAsset,
        s: &CoupledSettings,
        law: FrictionLaw,
    ) -> Result<Self, CoupledError> {
        Self::with_body(asset, s, law, Body::Modal)
    }

    /// As [`new`](Self::new), joined to `body`. Allocates: call off the audio thread.
    pub fn with_body(
        asset: &ValidAsset,
        s: &CoupledSettings,
        law: FrictionLaw,
        body: Body,
    ) -> Result<Self, CoupledError> {
        s.check()?;
        let h = 1.0 / s.sample_rate;
        let body_moves = body == Body::Modal;
        let damping = match s.damping {
            // The rise of the strings' losses with frequency tames their bending stiffness's
            // inharmonic partials; Kishi's ideal strings have none and keep table 1's ζ.
            DampingPreset::Default if body_moves => ModeDamping::string_default(),
            DampingPreset::Default => {
                ModeDamping::Constant(0.5 * crate::model::LossFactors::default().strings)
            }
            DampingPreset::Paper => ModeDamping::Proportional(0.5 * PAPER_STIFFNESS_DAMPING),
        };
        let modal_body = asset
            .body_in(s.medium)
            .map_err(|e| CoupledError::Asset(e.to_string()))?;
        let body_damping = modal_body.damping(s.damping);
        let keeps = |k: usize| {
            let w = modal_body.omega[k];
            body_moves
                && trapezoid::representable(w, s.sample_rate)
                && w <= std::f64::consts::TAU * s.body_max_hz
        };
        let mut kept: Vec<usize> = (0..modal_body.omega.len()).filter(|&k| keeps(k)).collect();
        // In air the modes that move the surface come first, so that the body's pass sums
        // the sources over them alone (about half the modes: the strings' remnants and the
        // neck's move none); ahead of them the modes damped together, block by block, so
        // that their forces are read and written as slices.
        let heard = match (s.medium, asset.air()) {
            (Medium::Air, Ok(air)) => {
                let loudest = air.surface_velocity.iter().copied().fold(0.0, f64::max);
                let moves = |k: usize| air.surface_velocity[k] > SILENT_SURFACE * loudest;
                let terms: Vec<(usize, usize, f64)> = air
                    .cross_damping
                    .iter()
                    .map(|c| (c.a, c.b, c.air))
                    .collect();
                let block = mode_coupling::blocks(&terms, modal_body.omega.len());
                kept.sort_by_key(|&k| (block[k].unwrap_or(usize::MAX), !moves(k), k));
                kept.iter()
                    .rposition(|&k| moves(k))
                    .map_or(0, |last| last + 1)
            }
            _ => 0,
        };
        let mut segments = Vec::new();
        let mut axes: Vec<[f64; 3]> = Vec::new();
        let mut rows = Vec::new();
        let mut points = Vec::new();
        let mut row_string = Vec::new();
        let bow_segments = Axis::TRANSVERSE.map(|axis| segment_id(s.bowed, axis));
        for st in StringId::BOTH {
            let ps = &asset.strings[st.index()];
            let sec = &ps.section;
            for axis in Axis::ALL {
                debug_assert_eq!(segments.len(), segment_id(st, axis));
                let (density, stiffness, bending) = match axis {
                    Axis::Axial => (sec.linear_density(), sec.youngs_modulus * sec.area, 0.0),
                    Axis::Twist => (sec.density * sec.i_p, sec.shear_modulus() * sec.i_p, 0.0),
                    Axis::Y | Axis::Z => (
                        sec.linear_density(),
                        sec.tension,
                        if body_moves {
                            sec.youngs_modulus * sec.i_z
                        } else {
                            0.0
                        },
                    ),
                };
                let spec = AxisSpec {
                    linear_density: density,
                    stiffness,
                    bending,
                    length: ps.length,
                };
                let seg = segments.len();
                segments.push(Segment::new(spec, ps.length, s.sample_rate, damping));
                let dir = ps.axes[axis.direction()];
                let dof = if axis.is_rotation() { 3 } else { 0 };
                axes.push(dir);
                for (end, point) in [(0, ps.bridge_point), (1, ps.nut_point)] {
                    let body = kept
                        .iter()
                        .map(|&k| {
                            let sh = modal_body.points[point].shapes[k];
                            // As the body's pass stores it, so G matches the stepped body.
                            InterfaceBody::stored(
                                sh[dof] * dir[0] + sh[dof + 1] * dir[1] + sh[dof + 2] * dir[2],
                            )
                        })
                        .collect();
                    rows.push(Row {
                        segment: seg,
                        end,
                        dof,
                        body,
                    });
                    points.push(point);
                    row_string.push(st.index());
                }
            }
        }
        let nr = rows.len();
        debug_assert_eq!(nr, MAX_ROWS, "a validated asset has two strings");
        let body_modes: Vec<Trapezoid> = kept
            .iter()
            .map(|&k| Trapezoid::new(modal_body.omega[k], body_damping[k], h))
            .collect();
        let receiver_point = asset
            .receiver_point()
            .ok_or_else(|| CoupledError::Asset("no receiver point".into()))?;
        let receiver: Vec<f64> = kept
            .iter()
            .map(|&k| modal_body.points[receiver_point].shapes[k][2])
            .collect();
        // The receiver's participation Σφ² in the modes this rate steps, against every mode
        // up to `body_max_hz`: how much of the skin's response the rate holds.
        let participation = |k: usize| modal_body.points[receiver_point].shapes[k][2].powi(2);
        let wanted: f64 = (0..modal_body.omega.len())
            .filter(|&k| body_moves && modal_body.omega[k] <= std::f64::consts::TAU * s.body_max_hz)
            .map(participation)
            .sum();
        let receiver_share = if wanted > 0.0 {
            kept.iter().map(|&k| participation(k)).sum::<f64>() / wanted
        } else {
            1.0
        };
        let dpts = 6 * modal_body.points.len();
        let mut g_body = vec![0.0; nr * nr];
        for i in 0..nr {
            for j in 0..nr {
                let (ri, rj) = (&rows[i], &rows[j]);
                let modal: f64 = (0..ri.body.len())
                    .map(|k| ri.body[k] * rj.body[k] / body_modes[k].d)
                    .sum();
                let (ai, aj) = (axes[ri.segment], axes[rj.segment]);
                let mut residual = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        let idx = (6 * points[i] + ri.dof + a) * dpts + 6 * points[j] + rj.dof + b;
                        residual += ai[a] * modal_body.residual_flexibility[idx] * aj[b];
                    }
                }
                // Modes not stepped (above the sample rate's limit or `body_max_hz`) still
                // count statically: their φφᵀ/ω²
                // joins the residual flexibility, so the interface's static stiffness stays
                // that of the asset.
                let dropped: f64 = (0..modal_body.omega.len())
                    .filter(|&k| !keeps(k))
                    .map(|k| {
                        let proj = |p: usize, dof: usize, dir: [f64; 3]| {
                            let sh = modal_body.points[p].shapes[k];
                            sh[dof] * dir[0] + sh[dof + 1] * dir[1] + sh[dof + 2] * dir[2]
                        };
                        proj(points[i], ri.dof, ai) * proj(points[j], rj.dof, aj)
                            / modal_body.omega[k].powi(2)
                    })
                    .sum();
                g_body[i * nr + j] = if body_moves {
                    0.25 * h * h * modal + residual + dropped
                } else {
                    0.0
                };
            }
        }
        let nb = body_modes.len();
        let mut body_kernel = InterfaceBody::new(&body_modes, &receiver, h);
        let listener = match (s.medium, body_moves) {
            (Medium::Air, true) => {
                let air = asset
                    .air()
                    .map_err(|e| CoupledError::Asset(e.to_string()))?;
                let sources = &air.sources;
                body_kernel.set_sources(|k| sources.gains(kept[k]), heard);
                body_kernel.set_cross_damping(&mode_coupling::stepped_terms(
                    &air.cross_damping,
                    s.damping,
                    &kept,
                    &modal_body.omega,
                    h,
                ));
                Some(Microphones::new(air, s.sample_rate))
            }
            _ => None,
        };
        let seg_free: Vec<Vec<f64>> = segments
            .iter()
            .map(|sg| vec![0.0; sg.modes() + 2])
            .collect();
        let end_response: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| vec![0.0; segments[r.segment].modes() + 2])
            .collect();
        let widest = StringId::BOTH
            .into_iter()
            .flat_map(|st| Axis::TRANSVERSE.map(|axis| segment_id(st, axis)))
            .map(|i| segments[i].modes() + 2)
            .max()
            .unwrap_or(2);
        let bow_shape = [vec![0.0; widest], vec![0.0; widest]];
        let bow_response = bow_shape.clone();
        let bow_inertial = bow_shape.clone();
        let touch_shape = bow_shape.clone();
        let touch_response = bow_shape.clone();
        let mut model = Self {
            segments,
            end_response,
            rows,
            body_modes,
            receiver_share,
            body: body_kernel,
            g_inv: vec![0.0; nr * nr],
            g_inv_cols: [[0.0; MAX_ROWS]; MAX_ROWS],
            g_body,
            open_length: [asset.strings[0].length, asset.strings[1].length],
            open: [true; 2],
            row_string,
            bow_position: s.bow_position,
            body_moves,
            bow_segments,
            bow_shape,
            bow_response,
            bow_inertial,
            bow_inertial_reaction: [[0.0; 2]; 2],
            bow_p: [[0.0; 2]; 2],
            contact: ThetaContact::new(s.sample_rate),
            bow_angle: 0.0,
            bow_directions: directions(0.0),
            law: law.sanitized(),
            pluck: 0.0,
            touch_position: None,
            touch_damping: 0.0,
            touch_shape,
            touch_response,
            touch_p: [[0.0; 2]; 2],
            isa: Isa::detect(),
            h,
            pred: [Predicted::default(); MAX_ROWS / 2],
            seg_free,
            predicted: false,
            shape_by_mode: vec![[0.0; MAX_ROWS]; nb],
            g_scratch: vec![0.0; 2 * nr * nr],
            bow_coupling: BowCoupling::default(),
            listener,
        };
        for st in StringId::BOTH {
            let open_len = model.open_length[st.index()];
            model.open[st.index()] = s.lengths[st.index()] >= open_len * (1.0 - 1e-9);
        }
        model.refresh_masks();
        let placement = Placement {
            length: s.lengths,
            ..model.placement()
        };
        model.place(&placement);
        Ok(model)
    }

    /// Places microphone `index` (`0..MICROPHONES`) at `position` (m, the instrument's axes:
    /// z out of the skin): its distance to each compact source. Allocates nothing; a jump in
    /// position is a jump in the sound (move it smoothly).
    pub fn set_microphone(&mut self, index: usize, position: [f64; 3]) -> Result<(), CoupledError> {
        let listener = self.listener.as_mut().ok_or(CoupledError::NoMicrophones)?;
        listener.place(index, position)?;
        Ok(())
    }

    /// Takes `metres` off the path to every microphone placed from now on (see
    /// [`Microphones::set_advance`]); nothing in vacuo.
    pub fn set_microphone_advance(&mut self, metres: f64) {
        if let Some(listener) = &mut self.listener {
            listener.set_advance(metres);
        }
    }

    /// Whether the body radiates to microphones (the modal body in air).
    pub fn hears_air(&self) -> bool {
        self.listener.is_some()
    }

    /// Writes the body shapes each row sees: a stopped string's far end sees no body.
    fn refresh_masks(&mut self) {
        let mut seen = [false; MAX_ROWS];
        for (i, s) in seen.iter_mut().enumerate().take(self.rows.len()) {
            *s = self.sees_body(i);
        }
        for (k, lanes) in self.shape_by_mode.iter_mut().enumerate() {
            for (i, row) in self.rows.iter().enumerate() {
                lanes[i] = if seen[i] { row.body[k] } else { 0.0 };
            }
        }
        let shapes = &self.shape_by_mode;
        self.body.set_shapes(|k, i| shapes[k][i]);
    }

    /// Whether constraint row `i` couples to the body: bridge rows always, nut rows only
    /// while their string is open.
    fn sees_body(&self, i: usize) -> bool {
        self.body_moves && (self.rows[i].end == 0 || self.open[self.row_string[i]])
    }

    /// Where the pegs, the fingers and the bow are now.
    pub fn placement(&self) -> Placement {
        Placement {
            tension: StringId::BOTH.map(|st| self.tension(st)),
            length: StringId::BOTH.map(|st| self.length(st)),
            bowed: self.bowed(),
            bow_position: self.bow_position,
            touch: self.touch_position,
        }
    }

    /// Sets the pegs (tensions), the fingers (sounding lengths) and the bow at once, in place
    /// and without allocating, with one refresh of the interface solve (a 16 × 16 inversion)
    /// however many of them changed. Strings whose tension or length changed retune keeping
    /// each mode's action (E/ω). At the open length the nut couples to the body; shorter,
    /// the far end is held by the finger. A tension that is not finite and positive keeps
    /// the string's; a length that is not finite is the open length, and any length is kept
    /// within 2% to 100% of it; the bow stays between 1 mm from the bridge and the nut, and
    /// a touching finger 1 mm inside the sounding length.
    pub fn place(&mut self, p: &Placement) {
        self.shift_friction(-1.0);
        for st in StringId::BOTH {
            let si = st.index();
            let open_len = self.open_length[si];
            let length = if p.length[si].is_finite() {
                p.length[si].clamp(0.02 * open_len, open_len)
            } else {
                open_len
            };
            let tension = p.tension[si];
            let retension = tension.is_finite() && tension > 0.0 && tension != self.tension(st);
            if retension {
                for axis in Axis::TRANSVERSE {
                    self.segments[segment_id(st, axis)].spec.stiffness = tension;
                }
            }
            if retension || length != self.length(st) {
                for axis in Axis::ALL {
                    self.segments[segment_id(st, axis)].retune(length);
                }
            }
            let open = length >= open_len * (1.0 - 1e-9);
            if self.open[si] != open {
                if !open {
                    self.stop_far_ends(si);
                }
                self.open[si] = open;
                self.refresh_masks();
            }
        }
        self.bow_segments = Axis::TRANSVERSE.map(|axis| segment_id(p.bowed, axis));
        if p.bow_position.is_finite() {
            self.bow_position = p
                .bow_position
                .clamp(1e-3, self.open_length[p.bowed.index()]);
        }
        self.touch_position = p.touch.filter(|x| x.is_finite());
        self.refresh_interface();
        self.shift_friction(1.0);
        self.predicted = false;
    }

    /// Sets the sounding length of a string (the finger's distance from the bridge): a
    /// [`place`](Self::place) that moves one finger.
    pub fn set_length(&mut self, string: StringId, length: f64) {
        let mut p = self.placement();
        p.length[string.index()] = length;
        self.place(&p);
    }

    /// The interface solve for the segments as they are now: each row's end response, the
    /// bow's shapes, G = h²/4 (string compliance) + the body's compliance on the rows that
    /// see it, its inverse, and the bow's coupling through it.
    fn refresh_interface(&mut self) {
        for (i, row) in self.rows.iter().enumerate() {
            let seg = &self.segments[row.segment];
            let e = &mut self.end_response[i];
            e.iter_mut().for_each(|x| *x = 0.0);
            e[seg.modes() + row.end] = 1.0;
            seg.solve(e);
        }
        self.refresh_bow_shapes();
        let nr = self.rows.len();
        let h = self.h;
        let mut seen = [false; MAX_ROWS];
        for (i, s) in seen.iter_mut().enumerate().take(nr) {
            *s = self.sees_body(i);
        }
        let (g, work) = self.g_scratch.split_at_mut(nr * nr);
        for i in 0..nr {
            for j in 0..nr {
                let (ri, rj) = (&self.rows[i], &self.rows[j]);
                let mut v = if seen[i] && seen[j] {
                    self.g_body[i * nr + j]
                } else {
                    0.0
                };
                if ri.segment == rj.segment {
                    v += 0.25
                        * h
                        * h
                        * self.end_response[j][self.segments[ri.segment].modes() + ri.end];
                }
                g[i * nr + j] = v;
            }
        }
        invert_into(g, nr, work, &mut self.g_inv);
        for j in 0..nr {
            for i in 0..nr {
                self.g_inv_cols[j][i] = self.g_inv[i * nr + j];
            }
        }
        self.refresh_bow_coupling();
    }

    /// The finger comes down on a ringing open string: it stops the string where it is, so
    /// the far ends (moving with the nut until now) come to rest. Left moving, a held end's
    /// displacement constraint pulls it back to rest in one sample and the trapezoidal rule
    /// leaves it a velocity alternating at the Nyquist rate, undamped, that the bow feels: the
    /// stopped note after an open one goes raucous, and the string later unstable.
    fn stop_far_ends(&mut self, si: usize) {
        for r in 0..self.rows.len() {
            if self.row_string[r] == si && self.rows[r].end == 1 {
                let sg = &mut self.segments[self.rows[r].segment];
                let c = sg.modes() + 1;
                (sg.x[c], sg.v[c], sg.a[c]) = (0.0, 0.0, 0.0);
            }
        }
    }

    /// Adds `sign` times the last friction force's share to the bowed segments' stored
    /// accelerations. A change of length or bow placement changes that share (M⁻¹ b);
    /// taking it out before and putting it back after keeps the accelerations consistent
    /// with the force the contact holds, so the next step's friction solve stays exact.
    fn shift_friction(&mut self, sign: f64) {
        for b in 0..2 {
            let f = sign * self.contact.held()[b];
            let sg = &mut self.segments[self.bow_segments[b]];
            for (a, r) in sg.a.iter_mut().zip(&self.bow_inertial[b]) {
                *a += f * r;
            }
        }
    }

    /// The bow's generalised force on its two transverse segments and their response to it,
    /// written into the prefix of the (wider) scratch vectors; the rest stays zero.
    fn refresh_bow_shapes(&mut self) {
        for b in 0..2 {
            let seg = &self.segments[self.bow_segments[b]];
            let n = seg.modes() + 2;
            self.bow_shape[b].iter_mut().for_each(|x| *x = 0.0);
            self.bow_response[b].iter_mut().for_each(|x| *x = 0.0);
            seg.point_shape_into(
                self.bow_position.min(0.95 * seg.spec.length),
                &mut self.bow_shape[b][..n],
            );
            self.bow_response[b][..n].copy_from_slice(&self.bow_shape[b][..n]);
            seg.solve(&mut self.bow_response[b][..n]);
            self.bow_p[b] = seg.end_projection(&self.bow_shape[b][..n]);
            // Rigid rows (held by the finger, or no moving body) hold their end at the
            // acceleration level; rows on the body meet it through its residual
            // flexibility, a spring, which adds no force at fixed displacement.
            let mut held = [false; 2];
            for (i, row) in self.rows.iter().enumerate() {
                if row.segment == self.bow_segments[b] {
                    held[row.end] = !self.sees_body(i);
                }
            }
            self.bow_inertial[b].iter_mut().for_each(|x| *x = 0.0);
            self.bow_inertial[b][..n].copy_from_slice(&self.bow_shape[b][..n]);
            self.bow_inertial_reaction[b] = seg.mass_solve(&mut self.bow_inertial[b][..n], held);
            self.touch_shape[b].iter_mut().for_each(|x| *x = 0.0);
            self.touch_response[b].iter_mut().for_each(|x| *x = 0.0);
            self.touch_p[b] = [0.0; 2];
            if let Some(x) = self.touch_position {
                let l = seg.spec.length;
                let x = x.clamp(1e-3, (l - 1e-3).max(1e-3));
                seg.point_shape_into(x, &mut self.touch_shape[b][..n]);
                self.touch_response[b][..n].copy_from_slice(&self.touch_shape[b][..n]);
                seg.solve(&mut self.touch_response[b][..n]);
                self.touch_p[b] = seg.end_projection(&self.touch_shape[b][..n]);
            }
        }
    }

    /// Sets the touching finger's damping on each transverse plane, in the bowed string's
    /// wave impedances `√(T μ)` (kept within zero and [`MAX_TOUCH_DAMPING`]), from the next
    /// sample on. Per sample if need be, no allocation: an unchanged value costs a compare,
    /// a new one only the 2 × 2 gains of the finger's elimination.
    pub fn set_touch_damping(&mut self, impedances: f64) {
        let c = if impedances.is_finite() {
            impedances.clamp(0.0, MAX_TOUCH_DAMPING)
        } else {
            0.0
        };
        if c != self.touch_damping {
            self.touch_damping = c;
            self.refresh_touch_gain();
        }
    }

    /// Whether a finger touches the bowed string (placed, with some damping).
    pub fn touching(&self) -> bool {
        self.touch_position.is_some() && self.touch_damping > 0.0
    }

    /// The bowed string's wave impedance `√(T μ)` (kg/s): a touching finger's damping is
    /// given in it.
    pub fn bowed_impedance(&self) -> f64 {
        let spec = &self.segments[self.bow_segments[0]].spec;
        (spec.stiffness * spec.linear_density).sqrt()
    }

    /// Moves the bow to `string`, `position` from the bridge (m): a [`place`](Self::place)
    /// that moves the bow. The position is kept within the string's open length.
    pub fn set_bow(&mut self, string: StringId, position: f64) {
        let mut p = self.placement();
        p.bowed = string;
        p.bow_position = position;
        self.place(&p);
    }

    /// Pulls the bowed string at the bow point along the bowing direction with `force` (N)
    /// from the next sample on, until set again: a finger's pull, whose release plucks it.
    /// Per sample, no allocation; a non-finite force is no force.
    pub fn set_pluck(&mut self, force: f64) {
        self.pluck = if force.is_finite() { force } else { 0.0 };
    }

    /// Sets the tension of `string` (N), as its peg does: a [`place`](Self::place) that turns
    /// one peg. The transverse segments retune keeping each mode's action; axial and
    /// torsional stiffness do not depend on the tension.
    pub fn set_tension(&mut self, string: StringId, tension: f64) {
        let mut p = self.placement();
        p.tension[string.index()] = tension;
        self.place(&p);
    }

    /// Tension of `string` (N).
    pub fn tension(&self, string: StringId) -> f64 {
        self.segment(string, Axis::Y).spec.stiffness
    }

    /// The bowed string.
    pub fn bowed(&self) -> StringId {
        StringId::BOTH[self.bow_segments[0] / Axis::ALL.len()]
    }

    /// Sounding length of `string` (m).
    pub fn length(&self, string: StringId) -> f64 {
        self.segment(string, Axis::Y).spec.length
    }

    /// Whether the bow slipped in the last sample.
    pub fn slipping(&self) -> bool {
        self.contact.slipping()
    }

    fn refresh_bow_coupling(&mut self) {
        let (h, nr) = (self.h, self.rows.len());
        let mut bc = BowCoupling::default();
        let mut e = [[0.0f64; MAX_ROWS]; 2];
        let mut e_touch = [[0.0f64; MAX_ROWS]; 2];
        for (i, row) in self.rows.iter().enumerate() {
            for b in 0..2 {
                if row.segment == self.bow_segments[b] {
                    let n = self.segments[row.segment].modes();
                    e[b][i] = 0.25 * h * h * self.bow_response[b][n + row.end];
                    bc.c[b][i] = 0.5 * h * Segment::dot(&self.bow_shape[b], &self.end_response[i]);
                    e_touch[b][i] = 0.25 * h * h * self.touch_response[b][n + row.end];
                    bc.touch_c[b][i] =
                        0.5 * h * Segment::dot(&self.touch_shape[b], &self.end_response[i]);
                }
            }
        }
        for b in 0..2 {
            for i in 0..nr {
                bc.w[b][i] = (0..nr).map(|j| self.g_inv[i * nr + j] * e[b][j]).sum();
                bc.touch_w[b][i] = (0..nr)
                    .map(|j| self.g_inv[i * nr + j] * e_touch[b][j])
                    .sum();
            }
        }
        let dot = |a: &[f64; MAX_ROWS], w: &[f64; MAX_ROWS]| -> f64 {
            (0..nr).map(|i| a[i] * w[i]).sum()
        };
        for b in 0..2 {
            let (g, g_t) = (&self.bow_shape[b], &self.touch_shape[b]);
            let (resp, resp_t) = (&self.bow_response[b], &self.touch_response[b]);
            let own = [
                0.5 * h * Segment::dot(g, resp),
                0.5 * h * Segment::dot(g_t, resp_t),
                0.5 * h * Segment::dot(g, resp_t),
                0.5 * h * Segment::dot(g_t, resp),
            ];
            for b2 in 0..2 {
                let same = |k: usize| if b == b2 { own[k] } else { 0.0 };
                bc.y_free[b][b2] = same(0) - dot(&bc.c[b], &bc.w[b2]);
                bc.y_tt[b][b2] = same(1) - dot(&bc.touch_c[b], &bc.touch_w[b2]);
                bc.y_bt[b][b2] = same(2) - dot(&bc.c[b], &bc.touch_w[b2]);
                bc.touch_from_bow[b][b2] = same(3) - dot(&bc.touch_c[b], &bc.w[b2]);
            }
        }
        self.bow_coupling = bc;
        self.refresh_touch_gain();
    }

    /// The touching finger's elimination (see [`BowCoupling`]) at its present damping: `K`,
    /// `Y_bt K`, and the bow's admittance with the finger on.
    fn refresh_touch_gain(&mut self) {
        let c = if self.touch_position.is_some() {
            self.touch_damping * self.bowed_impedance()
        } else {
            0.0
        };
        let bc = &mut self.bow_coupling;
        let y_tt = bc.y_tt;
        // K = c (I + c Y_tt)⁻¹.
        let m = [
            [1.0 + c * y_tt[0][0], c * y_tt[0][1]],
            [c * y_tt[1][0], 1.0 + c * y_tt[1][1]],
        ];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let k = [
            [c * m[1][1] / det, -c * m[0][1] / det],
            [-c * m[1][0] / det, c * m[0][0] / det],
        ];
        let mul = |a: [[f64; 2]; 2], b: [[f64; 2]; 2]| {
            [0, 1].map(|i| [0, 1].map(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j]))
        };
        let bt_k = mul(bc.y_bt, k);
        let through = mul(bt_k, bc.touch_from_bow);
        bc.touch_gain = k;
        bc.bow_from_touch_gain = bt_k;
        bc.y = [0, 1].map(|i| [0, 1].map(|j| bc.y_free[i][j] - through[i][j]));
    }

    /// Replaces the friction constants (clamped to a physical range).
    pub fn set_law(&mut self, law: FrictionLaw) {
        self.law = law.sanitized();
    }

    /// Runs the body's and the string segments' per-sample passes on `isa` (the default is
    /// the widest the CPU has; [`Isa::Scalar`] is the reference loop, for benchmarks).
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
        self.body.set_isa(isa);
        if let Some(listener) = &mut self.listener {
            listener.set_isa(isa);
        }
    }

    /// Body modes kept at this sample rate.
    pub fn body_modes(&self) -> usize {
        self.body_modes.len()
    }

    /// Share of the skin receiver's modal participation (Σφ² over the modes) that this
    /// rate steps, of all the body modes asked for: below about 4 kHz the skin's own modes
    /// fall above what the rate holds.
    pub fn receiver_share(&self) -> f64 {
        self.receiver_share
    }

    /// The playing segment of `string` along `axis`, read-only: its modal state gives the
    /// string's shape (`offline::observe`).
    pub fn segment(&self, string: StringId, axis: Axis) -> &Segment {
        &self.segments[segment_id(string, axis)]
    }

    /// Each segment's free response at the next sample, from the state as it is (after a
    /// change between samples made the last step's stale).
    fn predict_all(&mut self) {
        let placed = self.touch_position.is_some();
        for (s, (sg, t)) in self
            .segments
            .iter()
            .zip(self.seg_free.iter_mut())
            .enumerate()
        {
            let b = (0..2).find(|&b| self.bow_segments[b] == s);
            let bow = b.map(|b| PointShape {
                shape: &self.bow_shape[b],
                p: self.bow_p[b],
            });
            let touch = b.filter(|_| placed).map(|b| PointShape {
                shape: &self.touch_shape[b],
                p: self.touch_p[b],
            });
            self.pred[s] = sg.predict(bow, touch, t, self.isa);
        }
        self.predicted = true;
    }

    /// One sample under the bow.
    ///
    /// One pass over each string segment ([`Segment::advance`], which also predicts the
    /// next sample) and one over the body: the interface forces λ and the bow's force reach
    /// a segment's modes through its two end coordinates and the bow's precomputed
    /// projection, so no per-row pass over the segments is needed. The predictions are
    /// force-free; the bow's pressing force and a finger's pull, known before the friction
    /// solve, enter it as the friction force does, through the bow point's admittance.
    pub fn step(&mut self, bow: BowInput) -> CoupledSample {
        let h = self.h;
        let (speed, f_b, angle) = bow.sanitized();
        if angle != self.bow_angle {
            self.bow_angle = angle;
            self.bow_directions = directions(angle);
        }
        let (along, normal) = self.bow_directions;
        if !self.predicted {
            self.predict_all();
        }
        let touching = self.touching();
        let pred = &self.pred;
        // The known force on each bowed plane: the pressing force and a finger's pull.
        let known = [0, 1].map(|b| normal[b] * f_b + along[b] * self.pluck);
        // Free constraint violation d = u_free - w_free, and the bow's coupling e.
        let nr = self.rows.len();
        // The body's free interface displacements (predicted by the last sample's pass).
        let u_free = self.body.interface_free();
        let mut d = [0.0f64; MAX_ROWS];
        for (i, row) in self.rows.iter().enumerate() {
            let sg = &self.segments[row.segment];
            let c = sg.modes() + row.end;
            let w_free =
                sg.x[c] + h * sg.v[c] + 0.25 * h * h * (sg.a[c] + pred[row.segment].ac[row.end]);
            d[i] = u_free[i] - w_free;
        }
        // Bow velocity along ŷ: v0 + cᵀλ + y_bb f; constraint G λ = d - e f.
        let v0 = along[0] * pred[self.bow_segments[0]].bow_velocity
            + along[1] * pred[self.bow_segments[1]].bow_velocity;
        // λ = G⁻¹ d - (G⁻¹ e) f, with G⁻¹ e = Σ_b along_b Ŵ_b from `set_length`.
        // By columns: each λ_i still sums its terms in the order j = 0, 1, ...
        let lam_d = self.isa.dispatch(
            InterfaceSolve {
                g_inv_cols: &self.g_inv_cols,
                d: &d,
                rows: nr,
            },
            InterfaceSolve::scalar,
        );
        let bc = &self.bow_coupling;
        let c_lam_d: f64 = (0..2)
            .map(|b| along[b] * (0..nr).map(|i| bc.c[b][i] * lam_d[i]).sum::<f64>())
            .sum();
        let mut v_free = v0 + c_lam_d;
        // The touched point's free velocity on each plane, and what the finger's damping of
        // it takes from the bow's.
        let mut touch_free = [0.0f64; 2];
        if touching {
            for (b, v) in touch_free.iter_mut().enumerate() {
                let from_lambda: f64 = (0..nr).map(|i| bc.touch_c[b][i] * lam_d[i]).sum();
                *v = pred[self.bow_segments[b]].touch_velocity + from_lambda;
            }
            for b in 0..2 {
                let gk = bc.bow_from_touch_gain[b];
                v_free -= along[b] * (gk[0] * touch_free[0] + gk[1] * touch_free[1]);
            }
        }
        // Bow-point velocity along ŷ per newton on each plane: the segment's own
        // admittance less what the interface and a touching finger take back.
        let mut y_along = [0.0; 2];
        for b in 0..2 {
            for b2 in 0..2 {
                y_along[b2] += along[b] * bc.y[b][b2];
            }
        }
        v_free += y_along[0] * known[0] + y_along[1] * known[1];
        let ContactForce {
            friction: f_n,
            applied,
            excess,
        } = self
            .contact
            .solve(&self.law, v_free, y_along, along, speed, f_b);
        // Everything the bow point takes on each plane.
        let force = [0, 1].map(|b| known[b] + applied[b]);
        // The finger's force on each plane, F_t = -K (v_t,free + Y_tb f).
        let mut touch_force = [0.0f64; 2];
        if touching {
            let (k, y_tb) = (bc.touch_gain, bc.touch_from_bow);
            let v_t = [0, 1].map(|t| touch_free[t] + y_tb[t][0] * force[0] + y_tb[t][1] * force[1]);
            touch_force = [0, 1].map(|t| -(k[t][0] * v_t[0] + k[t][1] * v_t[1]));
        }
        let mut lambda = [0.0f64; MAX_ROWS];
        for i in 0..nr {
            lambda[i] = lam_d[i] - bc.w[0][i] * force[0] - bc.w[1][i] * force[1];
        }
        if touching {
            for i in 0..nr {
                lambda[i] -= bc.touch_w[0][i] * touch_force[0] + bc.touch_w[1][i] * touch_force[1];
            }
        }
        // The accelerations will hold `applied`, not the force f_N: the excess moves only
        // them, by M⁻¹ b, and the rigid rows' reactions. Taking it out leaves the state that
        // f_N itself gives, so the excess cannot accumulate.
        // New accelerations: free + responses to λ (on the ends) and to the bow's force,
        // the new state, and the next sample's prediction.
        let mut ends = [[0.0f64; 2]; MAX_ROWS / 2];
        for (row, l) in self.rows.iter().zip(lambda) {
            ends[row.segment][row.end] = l;
        }
        let placed = self.touch_position.is_some();
        let mut steps = [SegmentStep::default(); MAX_ROWS / 2];
        for (s, step) in steps.iter_mut().enumerate().take(self.segments.len()) {
            step.ends = ends[s];
            if let Some(b) = (0..2).find(|&b| self.bow_segments[b] == s) {
                step.bow = Some(BowCommit {
                    shape: &self.bow_shape[b],
                    force: force[b],
                    p: self.bow_p[b],
                    inertial: &self.bow_inertial[b],
                    excess: excess[b],
                });
                // A placed finger's point is predicted whether or not it damps yet.
                if placed {
                    let shape = PointShape {
                        shape: &self.touch_shape[b],
                        p: self.touch_p[b],
                    };
                    step.touch = Some((shape, touch_force[b]));
                }
            }
        }
        let mut out = [[0.0f64; 2]; MAX_ROWS / 2];
        let n = self.segments.len();
        advance_all(
            &mut self.segments,
            &mut self.pred[..n],
            &mut self.seg_free,
            &steps[..n],
            &mut out[..n],
            self.isa,
        );
        let at_bow = self.bow_segments.map(|s| out[s]);
        let receiver = self.body.commit(&lambda);
        let pressure = match &mut self.listener {
            Some(listener) => listener.process(&self.body.sources()),
            None => [0.0; MICROPHONES],
        };
        let disp = [at_bow[0][0], at_bow[1][0]];
        let vel = [at_bow[0][1], at_bow[1][1]];
        // The string's force on the bridge is minus the body's force on the string end.
        let mut bridge = [0.0; 2];
        for (i, row) in self.rows.iter().enumerate() {
            for b in 0..2 {
                if row.segment == self.bow_segments[b] && row.end == 0 {
                    bridge[b] = -(lambda[i] - excess[b] * self.bow_inertial_reaction[b][0]);
                }
            }
        }
        CoupledSample {
            displacement: disp,
            velocity: vel,
            relative_velocity: along[0] * vel[0] + along[1] * vel[1] - speed,
            friction: f_n,
            bridge_force: bridge,
            receiver_velocity: receiver,
            pressure,
        }
    }

    /// Where the sine modes of `string`'s segment along `axis` sit among the coordinates of
    /// [`dense_system`](Self::dense_system).
    pub fn dense_range(&self, string: StringId, axis: Axis) -> std::ops::Range<usize> {
        let id = segment_id(string, axis);
        let start: usize = self.segments[..id].iter().map(|s| s.modes()).sum();
        start..start + self.segments[id].modes()
    }

    /// Continuous-time mass and stiffness of the coupled system in coordinates (every
    /// segment's sine modes, then the body modes), the string ends slaved to the body: the
    /// run-time model's eigenproblem without the residual flexibility, for checking against
    /// the full FEM. Allocates; not for the audio thread.
    pub fn dense_system(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let nb = self.body_modes.len();
        let offsets: Vec<usize> = self
            .segments
            .iter()
            .scan(0, |o, sg| {
                let at = *o;
                *o += sg.modes();
                Some(at)
            })
            .collect();
        let np: usize = self.segments.iter().map(|s| s.modes()).sum();
        let d = np + nb;
        let mut m = vec![vec![0.0; d]; d];
        let mut k = vec![vec![0.0; d]; d];
        for (b, row) in m.iter_mut().enumerate().skip(np) {
            row[b] = 1.0;
        }
        for (b, row) in k.iter_mut().enumerate().skip(np) {
            // Unwarped: ω² from the prewarped value.
            let w = trapezoid::unwarp(self.body_modes[b - np].stiffness.sqrt(), self.h);
            row[b] = w * w;
        }
        for (s, sg) in self.segments.iter().enumerate() {
            let (ms, ks) = sg.dense();
            let n = sg.modes();
            let rows: Vec<(usize, &Row)> = self
                .rows
                .iter()
                .enumerate()
                .filter(|(_, r)| r.segment == s)
                .collect();
            for i in 0..n {
                m[offsets[s] + i][offsets[s] + i] = ms[i][i];
                k[offsets[s] + i][offsets[s] + i] = ks[i][i];
                for &(ri, r) in &rows {
                    for q in 0..nb {
                        let v = ms[i][n + r.end] * self.shape_by_mode[q][ri];
                        m[offsets[s] + i][np + q] += v;
                        m[np + q][offsets[s] + i] += v;
                    }
                }
            }
            for &(ia, ra) in &rows {
                for &(ib, rb) in &rows {
                    let (mm, kk) = (ms[n + ra.end][n + rb.end], ks[n + ra.end][n + rb.end]);
                    for p in 0..nb {
                        for q in 0..nb {
                            let (sa, sb) = (self.shape_by_mode[p][ia], self.shape_by_mode[q][ib]);
                            m[np + p][np + q] += sa * mm * sb;
                            k[np + p][np + q] += sa * kk * sb;
                        }
                    }
                }
            }
        }
        (m, k)
    }

    pub fn reset(&mut self) {
        self.segments.iter_mut().for_each(|s| s.reset());
        self.predicted = false;
        self.body.reset();
        self.contact.reset();
        self.pluck = 0.0;
        if let Some(listener) = &mut self.listener {
            listener.reset();
        }
    }
}
