//! The body in air with the air as states of its own: the air's resonances found on the
//! sweep's operator, one air coordinate for each coupled by the BEM's own residue and the
//! rest of the load fitted beside them (`modal::foster`), and the linear system's
//! modes as the body in air's modes over the band, in the form the real modes in air take
//! (`modal::air::AirModes`), so the asset is built from either the same way.
//!
//! Every sounding mode up to the sweep's top is coupled, from the lowest: the load's fit
//! reaches down to rest, where it is pure mass, and the static compliance is the
//! structure's. Above the top the modes stay in vacuo, as they do beside the real modes.

use super::air::{AirError, AirMode, AirModes, AirSweep, BodyInAir, CrossDamping, Decaying};
use super::foster::{AirCoordinate, AirPole, CoupledMode, DecayingMode, FosterLoad};
use crate::acoustics::resonance::{Contour, Resonance, resonances_in_band};
use crate::acoustics::{BandOperator, velocity_loads};
use faer::{Mat, c64};
use rayon::prelude::*;
use std::f64::consts::TAU;

/// The circles of the resonance search: radius a twentieth of the operator's top wavenumber
/// (5.3 rad/m at 5.75 kHz), centres 1.6 radii apart and 0.4 radii above the axis, so that
/// neighbours overlap over `−0.2 r ≤ Im k ≤ r`: every resonance of `Q ≥ k / 2r` (10 at the
/// top, less below) lies inside one.
const CIRCLES_PER_TOP: f64 = 20.0;
const CIRCLE_STEP: f64 = 1.6;
const CIRCLE_LIFT: f64 = 0.4;

/// `‖W μ‖ / ‖W‖ ‖μ‖` under which a contour's eigenvalue is a resonance.
const SINGULAR: f64 = 1e-8;

/// Trapezoidal nodes and probe columns on each circle (the probes at least the resonances
/// a circle holds, 3-4 on the erhu's coarse body, with room to spare).
const NODES: usize = 24;
const PROBES: usize = 12;

/// A coupled mode with more than this share of its energy in the air coordinates moves the
/// structure by so little that no output hears it, and the engine need not run it
/// ([`AirStates::for_the_engine`]): its part in any response is its structural share `1 − a` over its damping, a
/// twentieth of a structural mode's at the same damping or less, and its static part
/// (`(1 − a)/ω²` at the air's frequencies, 1.7 kHz and up on the erhu) 0.06% of the
/// structure's on the coarse body. On the paper mesh the engine then runs 430 body modes in
/// air against 421 in vacuo.
pub const PURE_AIR: f64 = 0.95;

/// `resonances` ([`air_resonances`], ascending) as poles in angular frequency for sound
/// speed `c`.
pub fn poles_of(resonances: &[Resonance], c: f64) -> Vec<AirPole> {
    resonances
        .iter()
        .map(|r| AirPole {
            omega: c * r.wavenumber.norm(),
            width: 2.0 * c * r.wavenumber.im,
        })
        .collect()
}

/// The air's own resonances from `k_lo` (rad/m) up to what the band `operator` reaches, with
/// the jumps they carry: each from the circle it lies deepest in, the decaying ones on the
/// positive side (`Re k > 0`, `Im k ≥ 0` with `e^{jωt}`; their mirror images at `−conj(k)`
/// are the same resonances), ascending.
pub fn air_resonances(operator: &BandOperator, k_lo: f64) -> Result<Vec<Resonance>, AirError> {
    let [_, top] = operator.band();
    let radius = top / CIRCLES_PER_TOP;
    let mut found: Vec<(Resonance, f64)> = Vec::new();
    let mut along = k_lo.max(0.0) + radius;
    // Circles the operator's ellipse does not hold every node of are left out (near the
    // band's ends, where it is narrow).
    while along - radius <= top {
        let contour = Contour {
            centre: c64::new(along, CIRCLE_LIFT * radius),
            radius,
            nodes: NODES,
            probes: PROBES,
        };
        along += CIRCLE_STEP * radius;
        let reached = (0..NODES).all(|j| {
            let theta = TAU * (j as f64 + 0.5) / NODES as f64;
            operator.holds_complex(contour.centre + c64::new(theta.cos(), theta.sin()) * radius)
        });
        if !reached {
            continue;
        }
        let inside = resonances_in_band(operator, &contour)
            .map_err(|e| AirError::Sweep(format!("the air's resonances: {e}")))?;
        // A circle holding no resonance still gives the moments' noise as eigenvalues: they
        // leave `W` far from singular (residuals about 2e-2, the resonances' 1e-16).
        for r in inside.into_iter().filter(|r| r.residual < SINGULAR) {
            let depth = (r.wavenumber - contour.centre).norm();
            match found.iter_mut().find(|(k, _)| {
                (k.wavenumber - r.wavenumber).norm() < 1e-3 * k.wavenumber.norm()
                    && overlap(&k.jump, &r.jump) > SAME_JUMP
            }) {
                Some(slot) if slot.1 > depth => *slot = (r, depth),
                Some(_) => {}
                None => found.push((r, depth)),
            }
        }
    }
    let mut resonances: Vec<Resonance> = found
        .into_iter()
        .map(|(r, _)| r)
        .filter(|r| r.wavenumber.re > 0.0 && r.wavenumber.im >= 0.0)
        .collect();
    resonances.sort_by(|a, b| a.wavenumber.norm().total_cmp(&b.wavenumber.norm()));
    Ok(resonances)
}

/// Each resonance's air coordinate on the modes whose normal-velocity loads are `loads`
/// (`acoustics::velocity_loads`, one column a mode), in air `air`: its pole, and the coupling
/// whose Foster term has the BEM's own residue at the resonance. Near `ω_p = c k_p` the load
/// `Z = jωρ Bᵀ W⁻¹ B` is `jωρ c (Bᵀμ)(μᵀB) / (c_p (ω − ω_p))`; the coordinate's term
/// `jω c cᵀ (w² + jgω)/(w² − ω² + jgω)` has the residue `jω_p (w² + jgω_p)/(jg − 2ω_p) c cᵀ`,
/// so `c = √σ Bᵀμ` with `σ = ρc (jg − 2ω_p) / (c_p (w² + jgω_p))`. That is real but for a
/// phase the passive form cannot hold (`‖Im c‖/‖c‖` 0.01-0.02 for the erhu's sharper
/// resonances, 0.07-0.13 for the broadest, Q 6-18): the real part is kept.
pub fn resonance_coordinates(
    resonances: &[Resonance],
    loads: &Mat<c64>,
    air: crate::acoustics::Air,
) -> Vec<AirCoordinate> {
    let c = air.sound_speed;
    resonances
        .iter()
        .map(|r| {
            let omega_p = r.wavenumber * c;
            let pole = AirPole {
                omega: omega_p.norm(),
                width: 2.0 * omega_p.im,
            };
            let (w2, jg) = (pole.omega * pole.omega, c64::new(0.0, pole.width));
            let sigma =
                (jg - omega_p * 2.0) * (air.density * c) / (r.normalisation * (jg * omega_p + w2));
            let root = sigma.sqrt();
            let coupling: Vec<f64> = (0..loads.ncols())
                .map(|m| {
                    (root
                        * (0..loads.nrows())
                            .map(|d| loads[(d, m)] * r.jump[d])
                            .sum::<c64>())
                    .re
                })
                .collect();
            AirCoordinate { pole, coupling }
        })
        .collect()
}

/// Two resonances found by neighbouring circles are one when their wavenumbers agree to a
/// thousandth and their jumps to this overlap `|μ_aᴴ μ_b|` (unit jumps): a pair split by less
/// (the hexagon's cross modes, one of each mirror class) is two resonances with orthogonal
/// jumps.
const SAME_JUMP: f64 = 0.9;

/// `|aᴴ b|`.
fn overlap(a: &[c64], b: &[c64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| a.conj() * b)
        .sum::<c64>()
        .norm()
}

/// The body in air from the air as states of its own.
#[derive(Clone, Debug)]
pub struct AirStates {
    /// The body's modes coupled through the load, ascending (the sounding ones up to the
    /// sweep's top), in the load's order.
    pub coupled: Vec<usize>,
    pub load: FosterLoad,
    /// The resonance behind each air coordinate, in the load's order
    /// ([`resonance_coordinates`]).
    pub resonances: Vec<Resonance>,
    /// The coupled modes, in [`AirModes`]' form: `below` is zero, the band from the lowest
    /// mode to the sweep's top.
    pub modes: AirModes,
}

impl AirStates {
    /// The modes the engine runs: those with an air share under [`PURE_AIR`].
    pub fn for_the_engine(&self) -> AirModes {
        let all = &self.modes;
        let kept: Vec<Option<usize>> = all
            .modes
            .iter()
            .scan(0, |next, m| {
                Some((m.air_share < PURE_AIR).then(|| {
                    *next += 1;
                    *next - 1
                }))
            })
            .collect();
        AirModes {
            below: all.below,
            modes: all
                .modes
                .iter()
                .filter(|m| m.air_share < PURE_AIR)
                .cloned()
                .collect(),
            above: all.above,
            cross: all
                .cross
                .iter()
                .filter_map(|c| {
                    Some(CrossDamping {
                        a: kept[c.a]?,
                        b: kept[c.b]?,
                        ..*c
                    })
                })
                .collect(),
            joined: all
                .joined
                .iter()
                .zip(&kept)
                .filter_map(|(j, k)| k.map(|_| *j))
                .collect(),
        }
    }

    /// `Σ_p Re Z_p(ω)`: the resistance the air coordinates' terms give a mode of structural
    /// part `x` (over [`AirStates::coupled`]) at `omega`, as a steady drive there sees it.
    pub fn resonant_resistance(&self, omega: f64, x: &[c64]) -> f64 {
        self.load.coordinates_impedance(omega, x).re
    }

    /// A decaying mode's radiation damping ratio at `omega` with the smooth resistance the
    /// BEM has there: its coordinates' widths `Σ g |y|²` and what of `resistance`, the BEM's
    /// `Re uᴴ Z u` for the mode's structure, the coordinates' own terms leave.
    pub fn radiation_damping(&self, omega: f64, mode: &Decaying, resistance: f64) -> f64 {
        let x: Vec<c64> = self.coupled.iter().map(|&a| mode.coordinates[a]).collect();
        let smooth = (resistance - self.resonant_resistance(omega, &x)).max(0.0);
        (widths(&self.load, &mode.air) + smooth) / (2.0 * omega)
    }
}

/// The load of `sweep` over the body's sounding modes up to its top, with an air coordinate
/// for each of the air's `resonances` ([`air_resonances`]) coupled by its own residue
/// ([`resonance_coordinates`]) and the rest fitted as added mass and smooth resistance, and
/// the coupled system's modes, damped by the structure, by the air coordinates' own widths
/// and by the smooth resistance.
pub fn air_states(
    body: &BodyInAir,
    sweep: &AirSweep,
    resonances: &[Resonance],
) -> Result<AirStates, AirError> {
    let top = TAU
        * sweep
            .frequencies
            .last()
            .copied()
            .ok_or_else(|| AirError::Sweep("an empty sweep".into()))?;
    let above = body.omega.partition_point(|&w| w <= top);
    let coupled: Vec<usize> = body
        .sounding
        .iter()
        .copied()
        .filter(|&m| m < above)
        .collect();
    let block = |z: &Mat<c64>| {
        Mat::<c64>::from_fn(coupled.len(), coupled.len(), |a, b| {
            z[(coupled[a], coupled[b])]
        })
    };
    let samples: Vec<Mat<c64>> = sweep.impedance.iter().map(block).collect();
    let shapes: Vec<Vec<_>> = coupled.iter().map(|&m| body.shapes[m].clone()).collect();
    let loads = velocity_loads(&body.space, &shapes)
        .map_err(|e| AirError::Sweep(format!("the modes' loads: {e}")))?;
    let coordinates = resonance_coordinates(resonances, &loads, body.air);
    let load = FosterLoad::with_coordinates(&sweep.frequencies, &samples, coordinates)
        .map_err(|e| AirError::Sweep(format!("the air's load: {e}")))?;
    let omega: Vec<f64> = coupled.iter().map(|&m| body.omega[m]).collect();
    let found = load
        .modes(&omega)
        .map_err(|e| AirError::Sweep(format!("the air states' modes: {e}")))?;
    let zeta: Vec<f64> = coupled.iter().map(|&m| body.zeta[m]).collect();
    let mut modes: Vec<AirMode> = found
        .par_iter()
        .map(|m| -> Result<AirMode, AirError> {
            let decaying = load
                .decaying_mode(&omega, &zeta, m)
                .map_err(|e| AirError::Sweep(format!("the air states' decaying modes: {e}")))?;
            Ok(air_mode(body, &load, &coupled, m, decaying))
        })
        .collect::<Result<_, _>>()?;
    let (cross, own) = gram_damping(&load, &omega, &zeta, &found);
    // A silent mode is its own mode in air.
    modes.extend(
        (0..above)
            .filter(|m| body.sounding.binary_search(m).is_err())
            .map(|m| AirMode::in_vacuo(body, m)),
    );
    let mut order: Vec<usize> = (0..modes.len()).collect();
    order.sort_by(|&a, &b| modes[a].omega.total_cmp(&modes[b].omega));
    let mut position = vec![0; order.len()];
    for (at, &i) in order.iter().enumerate() {
        position[i] = at;
    }
    let mut joined = vec![None; order.len()];
    for c in &cross {
        for m in [c.a, c.b] {
            joined[position[m]] = Some(own[m]);
        }
    }
    let cross = cross
        .into_iter()
        .map(|c| {
            let (a, b) = (position[c.a], position[c.b]);
            CrossDamping {
                a: a.min(b),
                b: a.max(b),
                ..c
            }
        })
        .collect();
    Ok(AirStates {
        coupled,
        load,
        resonances: resonances.to_vec(),
        modes: AirModes {
            below: 0,
            modes: order.iter().map(|&i| modes[i].clone()).collect(),
            above,
            cross,
            joined,
        },
    })
}

/// Two neighbours in frequency among the modes the engine runs share a block of the air's
/// damping while they lie within this many times their summed decay rates of each other,
/// `|ω_{k+1} − ω_k| ≤ BLOCK_GAP (σ_k + σ_{k+1})`. A struck body's radiated energy against the
/// coupled BEM (coarse body): each mode damped alone, +17.9%; the whole Gram damping, +0.74%;
/// in blocks at 1, +3.6% (80 pairs); at 3, +1.8% (174 pairs, blocks of up to 12 modes); at
/// 10, +0.6% (958 pairs). Beyond a few decay rates apart two modes' responses barely overlap,
/// so what passes between them is paid for in pairs the engine would run for nothing.
pub const BLOCK_GAP: f64 = 3.0;

/// The terms between modes are kept at `1 − DEFINITE_MARGIN` of the Gram matrix's, so that
/// each block's damping is positive definite with this share of its diagonal to spare. The
/// air's part alone is only semi-definite (a tube-skin pair's block is nearly of rank one:
/// one combination of the two modes undamped by the air), and the engine's explicit rule
/// for the terms errs by a small share of them: with no margin a light combination can be
/// fed (a re-reduced gaohu's body, bowed, locked onto its body at 564 Hz); a tenth holds
/// it.
pub const DEFINITE_MARGIN: f64 = 0.1;

/// The air's damping between the coupled modes `found` that one damping ratio a mode leaves
/// out, as a Gram matrix with each mode's own frequency on its side:
/// `D_kl = Σ_j g_j y_kj y_lj + (ω_k x_k)ᵀ R₂ (ω_l x_l) + (ω_k² x_k)ᵀ R₄ (ω_l² x_l)` (the air
/// coordinates' widths exact, the smooth resistance `R₂ω² + R₄ω⁴` at each mode's frequency on
/// its diagonal): positive semi-definite by construction, since each side is the same map of
/// its mode. Kept only between the modes the engine runs (air share under [`PURE_AIR`]) in
/// blocks of neighbours in frequency ([`BLOCK_GAP`], the decay rates from the air's
/// diagonal and the structure's `Σ 2ζ_a ω_a x_a²`): each block a principal submatrix, so the
/// whole stays semi-definite. Returns the terms between modes (indices in `found`'s order)
/// and each mode's own air damping `D_kk` (1/s).
fn gram_damping(
    load: &FosterLoad,
    omega: &[f64],
    zeta: &[f64],
    found: &[CoupledMode],
) -> (Vec<CrossDamping>, Vec<f64>) {
    let n = omega.len();
    let [r2, r4] = &load.resistance;
    // Each mode's structure seen by the two orders of the smooth resistance: `ω x` and
    // `ω² x`, and `R` applied to each.
    let sides: Vec<[Vec<f64>; 4]> = found
        .par_iter()
        .map(|m| {
            let once: Vec<f64> = m.structure.iter().map(|x| m.omega * x).collect();
            let twice: Vec<f64> = once.iter().map(|x| m.omega * x).collect();
            let apply = |r: &Mat<f64>, x: &[f64]| -> Vec<f64> {
                (0..n)
                    .map(|a| (0..n).map(|b| r[(a, b)] * x[b]).sum())
                    .collect()
            };
            let (r_once, r_twice) = (apply(r2, &once), apply(r4, &twice));
            [once, twice, r_once, r_twice]
        })
        .collect();
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(a, b)| a * b).sum() };
    let air = |k: usize, l: usize| -> f64 {
        let widths: f64 = load
            .coordinates
            .iter()
            .enumerate()
            .map(|(j, c)| c.pole.width * found[k].air[j] * found[l].air[j])
            .sum();
        widths + dot(&sides[k][0], &sides[l][2]) + dot(&sides[k][1], &sides[l][3])
    };
    let own: Vec<f64> = (0..found.len()).map(|k| air(k, k)).collect();
    let structure = |k: usize| -> f64 {
        (0..n)
            .map(|a| 2.0 * zeta[a] * omega[a] * found[k].structure[a].powi(2))
            .sum()
    };
    let mut run: Vec<usize> = (0..found.len())
        .filter(|&k| found[k].air_share() < PURE_AIR)
        .collect();
    run.sort_by(|&a, &b| found[a].omega.total_cmp(&found[b].omega));
    let sigma: Vec<f64> = (0..found.len())
        .map(|k| 0.5 * (own[k] + structure(k)))
        .collect();
    let mut cross = Vec::new();
    let mut block: Vec<usize> = Vec::new();
    for (i, &k) in run.iter().enumerate() {
        let apart = i > 0 && {
            let j = run[i - 1];
            (found[k].omega - found[j].omega).abs() > BLOCK_GAP * (sigma[k] + sigma[j])
        };
        if apart {
            block.clear();
        }
        for &j in &block {
            let d = (1.0 - DEFINITE_MARGIN) * air(j, k);
            if d.is_finite() && d != 0.0 {
                cross.push(CrossDamping {
                    a: j.min(k),
                    b: j.max(k),
                    air: d,
                    structure: [0.0; 2],
                });
            }
        }
        block.push(k);
    }
    (cross, own)
}

/// `Σ g_j |y_j|²`: what the air coordinates' widths take from a mode moving them at `air`.
fn widths(load: &FosterLoad, air: &[c64]) -> f64 {
    air.iter()
        .zip(&load.coordinates)
        .map(|(y, c)| c.pole.width * y.norm_sqr())
        .sum()
}

/// One coupled mode as a mode of the body in air: its structural part over every body mode,
/// the decaying mode it stands for, and its damping as that mode's losses,
/// `2ζω = Σ 2ζ_a ω_a |x_a|² + Σ g_j |y_j|² + xᴴ R(ω) x` (the structure's, the air
/// coordinates' widths, and the fit's smooth radiation resistance at the mode's frequency;
/// the mode of unit norm).
fn air_mode(
    body: &BodyInAir,
    load: &FosterLoad,
    coupled: &[usize],
    mode: &CoupledMode,
    decaying: DecayingMode,
) -> AirMode {
    let w = mode.omega;
    let x = &decaying.structure;
    let structure: f64 = x
        .iter()
        .zip(coupled)
        .map(|(x, &m)| 2.0 * body.zeta[m] * body.omega[m] * x.norm_sqr())
        .sum();
    let widths = widths(load, &decaying.air);
    let r = load.resistance_at(w);
    let n = coupled.len();
    let smooth: f64 = (0..n)
        .map(|a| (x[a].conj() * (0..n).map(|b| x[b] * r[(a, b)]).sum::<c64>()).re)
        .sum();
    let mut coordinates = vec![0.0; body.len()];
    let mut decaying_coordinates = vec![c64::new(0.0, 0.0); body.len()];
    for ((&m, &v), &d) in coupled.iter().zip(&mode.structure).zip(x) {
        coordinates[m] = v;
        decaying_coordinates[m] = d;
    }
    AirMode {
        omega: w,
        zeta_structure: structure / (2.0 * w),
        zeta_radiation: (widths + smooth) / (2.0 * w),
        air_share: mode.air_share(),
        coordinates,
        decaying: Some(Decaying {
            eigenvalue: decaying.eigenvalue,
            coordinates: decaying_coordinates,
            air: decaying.air,
        }),
    }
}
