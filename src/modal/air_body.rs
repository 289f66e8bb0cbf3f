//! The body in air, as the modal asset holds it: the real modes of the air-loaded body over a
//! band (`modal::air`), the in-vacuo modes outside it, and each mode's radiated field as
//! outgoing spherical waves (`modal::multipole`), so that the engine can run the air per
//! sample and hear any microphone outside the field's sphere.
//!
//! - Below the band the air barely moves a mode: it keeps its in-vacuo shape and frequency,
//!   with the radiation damping and the field the BEM gives at that frequency.
//! - In the band each mode is a root of the air-loaded modal equations (added mass at the
//!   mode's own frequency, radiation resistance as damping); its field comes from a BEM
//!   solve at its frequency driven by its own surface velocity, the solve's jump expanded
//!   into spherical waves (`OutgoingSeries::of_jump`) and checked against the BEM's pressure on
//!   the field's sphere.
//! - Above the band the BEM on the structure's mesh is no longer converged (skin bending
//!   waves shorter than a few elements): each mode radiates as a point source at the body's
//!   centre with the power `½ρc σ ∫ v_n² dS` of each face, `σ` the radiation efficiency the
//!   BEM measured over the band's top third-octave, and the phase of an accelerating source.
//!   It gets the level of the highest partials about right (σ only rises toward the skin's
//!   coincidence, so it errs low) and says nothing about their directivity.
//!
//! Modes that do not move the surface (the neck's, the pegs', the strings' remnants) have no
//! field and cost no BEM solve. Every BEM matrix is interpolated from the band's operator
//! (`acoustics::BandOperator`, held by the [`SweepCache`]): the sweep's forty frequencies and
//! each mode's own cost a factorisation, not an assembly.

use super::air::{
    AirError, AirGrid, AirSweep, BodyInAir, CrossDamping, SILENT_SURFACE, SweepCache, air_modes,
    air_surface, keep_passive, normal_velocity_square,
};
use super::air_states::{DEFINITE_MARGIN, air_resonances, air_states};
use super::analysis::{Modes, kinetic_shares};
use super::asset::{AirBody, BodyModes, BodyPoint};
use super::compact::{CompactSources, Faces, Shadows, faces};
use super::multipole::{MAX_DEGREE, Multipole, OutgoingSeries, sphere_points};
use super::preset::DampingPreset;
use super::shadow::{Piston, ShadowError, fit, fit_frequencies, fit_points};
use crate::acoustics::{Air, Grid, Jump, RadiationError, velocity_loads};
use crate::fem::System;
use crate::model::{ErhuModel, Part};
use faer::{Mat, c64};
use nalgebra::Vector3;
use rayon::prelude::*;

/// What the air's part of the asset is built from.
#[derive(Clone, Copy, Debug)]
pub struct AirOptions {
    /// The band the air's load is solved over (Hz).
    pub band_hz: [f64; 2],
    /// Frequencies the load is sampled at over the band (log spaced; between them it is
    /// interpolated).
    pub samples: usize,
    pub air: Air,
    pub grid: AirGrid,
    /// Radius of the sphere about the body's centre each field is kept on (m); microphones
    /// must be farther out.
    pub radius: f64,
    /// How the body in air's modes over the band are found.
    pub model: AirModel,
}

/// How the body in air's modes over the band are found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AirModel {
    /// The real modes of the air-loaded equations, each with the air's load at its own
    /// frequency (`modal::air`).
    RealModes,
    /// The air as states of its own, mass-coupled to the modes (`modal::air_states`): the
    /// load's frequency dependence across the air's resonances kept, the static compliance
    /// the structure's.
    #[default]
    States,
}

/// With the air as states, the sweep and the operator reach past the band's top by this
/// factor, so that the top third-octave band (to 2^{1/6} above the top) lies inside the fit.
pub const STATES_REACH: f64 = 1.15;

impl Default for AirOptions {
    fn default() -> Self {
        Self {
            band_hz: [80.0, 5000.0],
            samples: 40,
            air: Air::default(),
            grid: AirGrid::Structural,
            radius: 0.25,
            model: AirModel::States,
        }
    }
}

/// Stage of the build, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AirStage {
    /// The BEM's operator over the band, assembled at a few wavenumbers.
    Operator,
    /// The air's load at each sample frequency.
    Sweep,
    /// Each mode's field.
    Fields,
}

/// Modes of the air-loaded basis above the band's top, by this factor: they carry the
/// stiffness the truncation would otherwise lose (as in `erhu radiate`, twice the top).
const BASIS_FACTOR: f64 = 2.0;

/// The skin's plane: the instrument's axes put the skin at z = 0, the box behind it.
const SKIN_Z: f64 = 0.0;

/// Where a mode of the body in air comes from.
enum Source {
    /// In-vacuo mode `i`, below the band (the BEM gives its field).
    Below(usize),
    /// The `p`-th root in the band.
    Band(usize),
    /// In-vacuo mode `i`, above the band (the high-frequency model).
    Above(usize),
}

/// How a build of the body in air runs: where it reports progress, when it gives up
/// ([`AirError::Cancelled`], asked between solves), and the BEM factorisations it may reuse
/// for the load (those `cache` holds for this surface).
pub struct Run<'a> {
    pub progress: &'a mut dyn FnMut(AirStage, usize, usize),
    pub cancelled: &'a dyn Fn() -> bool,
    pub cache: &'a mut SweepCache,
}

/// The body in air from the in-vacuo `modes` of `system` (the body without the strings'
/// playing lengths) and the asset's in-vacuo `body` built from them.
pub fn air_body(
    model: &ErhuModel,
    system: &System,
    modes: &Modes,
    body: &BodyModes,
    opts: &AirOptions,
    run: Run<'_>,
) -> Result<AirBody, AirError> {
    let [lo, hi] = opts.band_hz;
    let basis_len = modes
        .eigenvalues
        .iter()
        .filter(|&&l| l.max(0.0).sqrt() <= std::f64::consts::TAU * hi * BASIS_FACTOR)
        .count();
    let basis = first_modes(modes, basis_len);
    let default_damping = DampingPreset::Default.damping_of(&model.materials);
    let in_air =
        BodyInAir::from_modes(model, system, &basis, &default_damping, opts.air, opts.grid)?;
    let top = match opts.model {
        AirModel::RealModes => hi,
        AirModel::States => STATES_REACH * hi,
    };
    run.cache
        .prepare(&in_air.space, opts.air, top, run.cancelled, &mut |d, t| {
            (run.progress)(AirStage::Operator, d, t)
        })?;
    let sweep = AirSweep::new_unless(
        &in_air,
        lo,
        top,
        opts.samples,
        &mut |d, t| (run.progress)(AirStage::Sweep, d, t),
        run.cancelled,
        run.cache,
    )?;
    let (roots, states) = match opts.model {
        AirModel::RealModes => (air_modes(&in_air, &sweep)?, None),
        AirModel::States => {
            let operator = run
                .cache
                .band_operator()
                .ok_or_else(|| AirError::Sweep("no operator for the air's resonances".into()))?;
            let resonances = air_resonances(operator, opts.air.wavenumber(lo))?;
            let states = air_states(&in_air, &sweep, &resonances)?;
            (states.for_the_engine(), Some(states))
        }
    };
    // A mode's field is solved at its frequency, or at the operator's top for the few the
    // air's coupling lifts above it.
    let field_frequency_top = std::f64::consts::TAU * top;

    let grid = in_air.space.grid();
    let (centre, extent) = centre_and_extent(grid);
    if opts.radius <= 1.05 * extent {
        return Err(AirError::Field(format!(
            "the field sphere's radius {:.3} m does not clear the body (it reaches {:.3} m from its centre)",
            opts.radius, extent
        )));
    }
    let mut sources: Vec<Source> = (0..roots.below).map(Source::Below).collect();
    sources.extend((0..roots.modes.len()).map(Source::Band));
    sources.extend((roots.above..modes.len()).map(Source::Above));

    let rho_c = opts.air.impedance();
    let structural = air_surface(model)?;
    let receiver = body
        .points
        .iter()
        .position(|p| p.name == "receiver")
        .ok_or_else(|| AirError::Field("the body has no receiving point".into()))?;
    let n = sources.len();
    let omega: Vec<f64> = sources
        .iter()
        .map(|s| match *s {
            Source::Below(i) | Source::Above(i) => body.omega[i],
            Source::Band(p) => roots.modes[p].omega,
        })
        .collect();
    // Each mode's ∫ v_n² over one face: the BEM is not asked about modes that do not move
    // the surface (the neck's, the pegs', the strings' remnants).
    let velocities: Vec<Option<Vec<Vector3<f64>>>> = sources
        .iter()
        .map(|s| match *s {
            Source::Below(i) => Some(in_air.shapes[i].clone()),
            Source::Band(p) => Some(combine(&in_air.shapes, &roots.modes[p].coordinates)),
            Source::Above(_) => None,
        })
        .collect();
    let square: Vec<f64> = sources
        .iter()
        .zip(&velocities)
        .map(|(s, v)| match (s, v) {
            (Source::Above(i), _) => {
                normal_velocity_square(&structural, &|node| translation(system, modes, node, *i))
            }
            (_, v) => {
                let v = v
                    .as_ref()
                    .expect("modes in or below the band have a velocity");
                normal_velocity_square(grid, &|node| v[node])
            }
        })
        .collect();
    // Each mode's outward volume velocities and first moments, the skin's and the walls':
    // the compact sources.
    let face_centres =
        CompactSources::face_centres_of([0.0, 0.0, SKIN_Z], model.dimensions.box_depth);
    let volumes: Vec<Faces> = sources
        .iter()
        .zip(&velocities)
        .map(|(s, v)| match (s, v) {
            (Source::Above(i), _) => faces(&structural, SKIN_Z, face_centres, &|node| {
                translation(system, modes, node, *i)
            }),
            (_, v) => {
                let v = v
                    .as_ref()
                    .expect("modes in or below the band have a velocity");
                faces(grid, SKIN_Z, face_centres, &|node| v[node])
            }
        })
        .collect();
    let loudest = square.iter().copied().fold(0.0, f64::max);
    let still = |k: usize| square[k] <= SILENT_SURFACE * loudest;

    let mut fields: Vec<Multipole> = omega
        .iter()
        .map(|w| Multipole::silent(w / opts.air.sound_speed))
        .collect();
    let mut fit_error = vec![0.0; n];
    let mut radiation_damping = vec![0.0; n];
    let mut air_share = vec![0.0; n];
    // Radiation efficiency R/(2ρc ∫v_n²) of the modes in the band's top third-octave.
    let (mut top_resistance, mut top_square) = (0.0, 0.0);
    let asked: Vec<usize> = (0..n)
        .filter(|&k| velocities[k].is_some() && !still(k))
        .collect();
    // A few modes at a time on every core (each a factorisation and an expansion), the
    // progress told and the cancellation asked between the batches.
    let batch = 2 * rayon::current_num_threads().max(1);
    let mut done = 0;
    for chunk in asked.chunks(batch) {
        if (run.cancelled)() {
            return Err(AirError::Cancelled);
        }
        let cache: &SweepCache = run.cache;
        let fits = chunk
            .par_iter()
            .map(|&k| {
                let velocity = velocities[k]
                    .as_ref()
                    .expect("asked modes move the surface");
                let w = omega[k].min(field_frequency_top);
                // With the air as states, a band mode radiates as the decaying mode it stands
                // for moves (at its own frequency, inside the operator): its structure's
                // velocity in two parts, in phase and in quadrature, and its air coordinates.
                match (&states, &sources[k]) {
                    (Some(_), Source::Band(p)) if w == omega[k] => {
                        let decaying = roots.modes[*p]
                            .decaying
                            .as_ref()
                            .expect("the air as states' modes are decaying modes");
                        let part = |f: fn(&c64) -> f64| {
                            let x: Vec<f64> = decaying.coordinates.iter().map(f).collect();
                            combine(&in_air.shapes, &x)
                        };
                        let parts = [part(|x| x.re), part(|x| x.im)];
                        let s = Some(decaying.eigenvalue);
                        field_of(&in_air, &parts, w, (centre, extent), opts, cache, s)
                    }
                    _ => field_of(
                        &in_air,
                        std::slice::from_ref(velocity),
                        w,
                        (centre, extent),
                        opts,
                        cache,
                        None,
                    ),
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (&k, fit) in chunk.iter().zip(fits) {
            let w = omega[k];
            // Unit modal mass: ζ = R/(2ω); the added mass m_a = Im Z/ω. With the air as
            // states, a band mode's loss is its decaying mode's: its air coordinates' widths,
            // `Σ g |y|²`, and the resistance the BEM has at its frequency beside the
            // coordinates' terms (the smooth part, exact where the fit's `R₂ω² + R₄ω⁴` is a
            // compromise over the band).
            let resistance = fit.impedance.re.max(0.0);
            radiation_damping[k] = match (&states, &sources[k], fit.decaying) {
                (Some(states), Source::Band(p), true) => {
                    let decaying = roots.modes[*p]
                        .decaying
                        .as_ref()
                        .expect("the air as states' modes are decaying modes");
                    states.radiation_damping(w, decaying, fit.impedance.re)
                }
                _ => resistance / (2.0 * w),
            };
            air_share[k] = match sources[k] {
                Source::Band(p) => roots.modes[p].air_share,
                _ => {
                    let added = (fit.impedance.im / w).max(0.0);
                    added / (1.0 + added)
                }
            };
            if w >= std::f64::consts::TAU * hi / 2f64.powf(1.0 / 3.0) && w <= field_frequency_top {
                top_resistance += resistance;
                top_square += square[k];
            }
            fields[k] = fit.field;
            fit_error[k] = fit.error;
            done += 1;
            (run.progress)(AirStage::Fields, done, asked.len());
        }
    }
    // A mode the air's damping joins to others keeps its own term of that damping, in the
    // same basis as the terms between them (so the whole stays semi-definite), whether or
    // not its surface moved enough to be asked for a field.
    for (k, s) in sources.iter().enumerate() {
        if let Source::Band(p) = *s
            && let Some(own) = roots.joined.get(p).copied().flatten()
        {
            radiation_damping[k] = own / (2.0 * omega[k]);
        }
    }
    // Above the band, each mode radiates with the efficiency the band's top measured (it
    // only rises toward the skin's coincidence, so this errs low), from both faces; a
    // listener hears one.
    let efficiency = if top_square > 0.0 {
        (top_resistance / (2.0 * rho_c * top_square)).min(1.0)
    } else {
        0.0
    };
    for (k, s) in sources.iter().enumerate() {
        if let Source::Above(i) = *s {
            let w = omega[k];
            let power = efficiency * rho_c * square[k];
            let sign = if body.points[receiver].shapes[i][2] < 0.0 {
                -1.0
            } else {
                1.0
            };
            fields[k] = Multipole::monopole(
                w / opts.air.sound_speed,
                opts.radius,
                0.5 * power,
                rho_c,
                sign,
            );
            // Both faces: R = 2·(ρc σ ∫v_n²), ζ = R/(2ω).
            radiation_damping[k] = power / w;
        }
    }

    let damping = |preset: DampingPreset| -> Vec<f64> {
        let zeta = body.damping(preset);
        (0..n)
            .map(|k| {
                let structure = match sources[k] {
                    Source::Band(p) => {
                        let x = &roots.modes[p].coordinates;
                        (0..x.len())
                            .map(|a| zeta[a] * body.omega[a] * x[a] * x[a])
                            .sum::<f64>()
                            / omega[k]
                    }
                    Source::Below(i) | Source::Above(i) => zeta[i],
                };
                structure + radiation_damping[k]
            })
            .collect()
    };
    let points: Vec<BodyPoint> = body
        .points
        .iter()
        .map(|p| BodyPoint {
            name: p.name.clone(),
            position: p.position,
            shapes: (0..n)
                .map(|k| match sources[k] {
                    Source::Band(b) => {
                        let x = &roots.modes[b].coordinates;
                        std::array::from_fn(|d| {
                            (0..x.len()).map(|a| x[a] * p.shapes[a][d]).sum::<f64>()
                        })
                    }
                    Source::Below(i) | Source::Above(i) => p.shapes[i],
                })
                .collect(),
        })
        .collect();
    let dominant = (0..n)
        .map(|k| match sources[k] {
            Source::Band(p) => {
                let x = &roots.modes[p].coordinates;
                let shape = Mat::from_fn(basis.shapes.nrows(), 1, |r, _| {
                    (0..x.len())
                        .map(|a| basis.shapes[(r, a)] * x[a])
                        .sum::<f64>()
                });
                let parts = &kinetic_shares(system, shape.as_ref())[0];
                let (best, share) = (0..parts.len())
                    .map(|p| (p, parts[p] * (1.0 - air_share[k])))
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((0, 0.0));
                if air_share[k] > share {
                    "air".to_string()
                } else {
                    Part::ALL[best].name().to_string()
                }
            }
            Source::Below(i) | Source::Above(i) => body.dominant[i].clone(),
        })
        .collect();
    // The modes above 20 kHz that the residual stands for are the same in air. The roots'
    // own static part, Σ ψψᵀ/ω², is not the in-vacuo one: where the air's mass varies with
    // frequency (across the tube's resonance) the loaded equations' inverse is more than
    // the sum of its poles, and what is left is a negative compliance. Put into the
    // interface, a negative compliance makes it unstable, so it is left out: the body in air
    // is that much more compliant near the band's lowest roots (measured by the tests).
    let residual_flexibility = body.residual_flexibility.clone();
    let (damping_default, damping_paper) = (
        damping(DampingPreset::Default),
        damping(DampingPreset::Paper),
    );
    let in_air_body = BodyModes {
        omega,
        damping_default,
        damping_paper,
        dominant,
        points,
        residual_flexibility,
    };
    let dims = &model.dimensions;
    let compact = CompactSources::new(
        volumes.iter().map(|v| v.volume[0]).collect(),
        volumes.iter().map(|v| v.volume[1]).collect(),
        [0.0, 0.0, SKIN_Z],
        dims.box_depth,
        1.5 * 3f64.sqrt() * dims.hex_radius().powi(2),
        opts.air.sound_speed,
    )
    .with_moments(
        volumes.iter().map(|v| v.moment[0]).collect(),
        volumes.iter().map(|v| v.moment[1]).collect(),
    );
    if (run.cancelled)() {
        return Err(AirError::Cancelled);
    }
    let (shadows, tube_length) = fit_shadows(&in_air, &compact, opts, run.cache)?;
    let compact = compact.with_shadows(shadows, tube_length, opts.air.sound_speed);
    // The damping between the band's modes: the air's (from the air states), and the
    // structure's under each preset from the modes' mixing of the structure's, kept only
    // while the air's part and each preset's whole stay positive semi-definite beside the
    // modes' own terms (by construction they do: this guards the rounding).
    let structure_zeta: Vec<&[f64]> = DampingPreset::ALL
        .iter()
        .map(|&p| body.damping(p))
        .collect();
    let mut cross_damping: Vec<CrossDamping> = roots
        .cross
        .iter()
        .map(|c| {
            let (x, y) = (&roots.modes[c.a].coordinates, &roots.modes[c.b].coordinates);
            CrossDamping {
                a: roots.below + c.a,
                b: roots.below + c.b,
                structure: std::array::from_fn(|p| {
                    (1.0 - DEFINITE_MARGIN)
                        * (0..x.len())
                            .map(|i| 2.0 * structure_zeta[p][i] * body.omega[i] * x[i] * y[i])
                            .sum::<f64>()
                }),
                ..*c
            }
        })
        .collect();
    let own: Vec<f64> = (0..n)
        .map(|k| 2.0 * radiation_damping[k] * in_air_body.omega[k])
        .collect();
    keep_passive(&own, &mut cross_damping, |c| c.air);
    for preset in DampingPreset::ALL {
        let whole: Vec<f64> = in_air_body
            .damping(preset)
            .iter()
            .zip(&in_air_body.omega)
            .map(|(z, w)| 2.0 * z * w)
            .collect();
        keep_passive(&whole, &mut cross_damping, |c| c.under(preset));
    }
    Ok(AirBody {
        density: opts.air.density,
        sound_speed: opts.air.sound_speed,
        band_hz: opts.band_hz,
        centre: centre.into(),
        radius: opts.radius,
        body: in_air_body,
        air_share,
        radiation_damping,
        fields,
        fit_error,
        surface_velocity: square,
        sources: compact,
        cross_damping,
    })
}

/// The first `n` of `modes`.
fn first_modes(modes: &Modes, n: usize) -> Modes {
    Modes {
        eigenvalues: modes.eigenvalues[..n].to_vec(),
        shapes: modes.shapes.subcols(0, n).to_owned(),
        residuals: modes.residuals[..n].to_vec(),
        kinetic: modes.kinetic[..n].to_vec(),
        strain: modes.strain[..n].to_vec(),
    }
}

/// `Σ_m x_m shapes_m`.
fn combine(shapes: &[Vec<Vector3<f64>>], x: &[f64]) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); shapes[0].len()];
    for (shape, &xm) in shapes.iter().zip(x) {
        for (o, s) in out.iter_mut().zip(shape) {
            *o += s * xm;
        }
    }
    out
}

/// Mode `m`'s translation at `node`, zero where held.
fn translation(system: &System, modes: &Modes, node: usize, m: usize) -> Vector3<f64> {
    let eqs = system.dofs.node_equations(node);
    Vector3::from_fn(|axis, _| eqs[axis].map_or(0.0, |e| modes.shapes[(e, m)]))
}

/// The centre of the grid's bounding box and the largest distance of a node from it.
fn centre_and_extent(grid: &Grid) -> (Vector3<f64>, f64) {
    let used = grid.used_nodes();
    let nodes: Vec<Vector3<f64>> = (0..grid.node_count())
        .filter(|&n| used[n])
        .map(|n| grid.position(n))
        .collect();
    let lo = nodes
        .iter()
        .fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = nodes
        .iter()
        .fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    let centre = (lo + hi) * 0.5;
    let extent = nodes
        .iter()
        .map(|p| (p - centre).norm())
        .fold(0.0, f64::max);
    (centre, extent)
}

/// One mode's field, with its impedance.
struct Fitted {
    field: Multipole,
    /// The field's relative misfit to the BEM's pressure at the check points.
    error: f64,
    /// `uᴴ Z u` of the mode's velocity `u` (N·s/m per unit modal velocity).
    impedance: c64,
    /// Whether the field is a decaying mode's with the air as states.
    decaying: bool,
}

/// The faces' shadows and the tube's length (`modal::shadow`), fitted to the BEM's field
/// of the skin driven as a piston, the walls still (the band's operator in `cache`
/// interpolated at each frequency of the fit): the shadows and the tube's length.
fn fit_shadows(
    in_air: &BodyInAir,
    sources: &CompactSources,
    opts: &AirOptions,
    cache: &SweepCache,
) -> Result<(Shadows, f64), AirError> {
    let grid = in_air.space.grid();
    let centres = sources.face_centres();
    let volume = faces(grid, SKIN_Z, centres, &|_| Vector3::new(0.0, 0.0, 1.0)).volume[0];
    let piston = Piston {
        volume,
        skin_centre: sources.skin_centre,
        back_centre: sources.back_centre,
        tube_length: sources.tube_length,
        tube_area: sources.tube_area,
    };
    let middle = (Vector3::from(sources.skin_centre) + Vector3::from(sources.back_centre)) / 2.0;
    let points = fit_points(middle.into());
    let frequencies = fit_frequencies(opts.band_hz[1]);
    let field = frequencies
        .par_iter()
        .map(|&f| -> Result<Vec<c64>, AirError> {
            let bem = cache.nearby(&in_air.space, opts.air, f)?;
            // The piston's outward velocity is the skin's normal's z; the walls' is zero.
            let jump = bem.jump_for_normal_velocity(|_, n| c64::new(n.z, 0.0))?;
            points
                .iter()
                .map(|x| Ok(bem.pressure(&jump, Vector3::from(*x))?))
                .collect()
        })
        .collect::<Result<Vec<_>, _>>()?;
    match fit(&piston, &frequencies, &points, &field, opts.air) {
        Ok(found) => Ok((found.shadows, found.tube_length)),
        // A band below the fit's: the faces radiate unshadowed, the tube as built.
        Err(ShadowError::NoBand) => Ok((Shadows::NONE, sources.tube_length)),
        Err(e) => Err(AirError::Field(format!("the faces' shadows: {e}"))),
    }
}

/// Points on the field's sphere where its series is checked against the BEM's pressure.
const CHECK_POINTS: usize = 32;

/// The BEM at `omega` driven by the surface velocity `parts[0] + j parts[1]` (one part or
/// two; the band's operator in `cache` interpolated there): the load on it and its field,
/// expanded from the jump on the sphere of `opts.radius` about `centre` (the surface reaching
/// `extent` from it).
///
/// With `decaying`, a decaying mode's eigenvalue `s` (the air as states), the load is still
/// the steady one at `omega`, but the field is the mode's own as it decays: the BEM at the
/// complex wavenumber `s/(jc)` driven by the same velocity, heard at `omega`
/// ([`OutgoingSeries::heard_at`]), and checked against its own pressure.
fn field_of(
    in_air: &BodyInAir,
    parts: &[Vec<Vector3<f64>>],
    omega: f64,
    (centre, extent): (Vector3<f64>, f64),
    opts: &AirOptions,
    cache: &SweepCache,
    decaying: Option<c64>,
) -> Result<Fitted, AirError> {
    let frequency = omega / std::f64::consts::TAU;
    let k = omega / opts.air.sound_speed;
    // The series' terms past k·a fall off faster than geometrically; four more reach a
    // thousandth of the field on its sphere.
    let degree = ((k * extent).ceil() as usize + 4).clamp(2, MAX_DEGREE);
    let relative = sphere_points(CHECK_POINTS, opts.radius);
    let receivers: Vec<Vector3<f64>> = relative
        .iter()
        .map(|p| centre + Vector3::from(*p))
        .collect();
    let bem = cache.nearby(&in_air.space, opts.air, frequency)?;
    let loads = velocity_loads(&in_air.space, parts)?;
    // The drive of `u = parts[0] + j parts[1]` is `B w` with the parts' weights `w`.
    let weights = [c64::new(1.0, 0.0), c64::new(0.0, 1.0)];
    let drive = Mat::<c64>::from_fn(loads.nrows(), 1, |r, _| {
        weights
            .iter()
            .take(parts.len())
            .enumerate()
            .map(|(i, w)| loads[(r, i)] * w)
            .sum()
    });
    // The steady jump at `omega`, and with it the load `uᴴ Z u = jωρ (B w)ᴴ W⁻¹ (B w)`.
    let steady = Jump(bem.solve_columns(&drive).col(0).iter().copied().collect());
    if !steady
        .0
        .iter()
        .all(|v| v.re.is_finite() && v.im.is_finite())
    {
        return Err(RadiationError::Singular(frequency).into());
    }
    let impedance = c64::new(0.0, omega * opts.air.density)
        * (0..drive.nrows())
            .map(|d| drive[(d, 0)].conj() * steady.0[d])
            .sum::<c64>();
    // The jump and its pressure at the check points: at `k`, or at the decaying mode's
    // complex wavenumber `s/(jc)`.
    let (wavenumber, jump, pressure) = match decaying {
        None => {
            let pressure: Vec<c64> = receivers
                .iter()
                .map(|x| bem.pressure(&steady, *x))
                .collect::<Result<_, _>>()?;
            (c64::new(k, 0.0), steady, pressure)
        }
        Some(s) => {
            let ks = s / c64::new(0.0, opts.air.sound_speed);
            let bem = cache.decaying(&in_air.space, opts.air, ks)?;
            let jump = Jump(bem.solve_columns(&drive)?.col(0).iter().copied().collect());
            let pressure: Vec<c64> = receivers
                .iter()
                .map(|x| bem.pressure(&jump, *x))
                .collect::<Result<_, _>>()?;
            (ks, jump, pressure)
        }
    };
    // `−jωρ`, at the complex `ω = ck` of a decaying mode too.
    let scale = c64::new(0.0, -opts.air.density * opts.air.sound_speed) * wavenumber;
    let series = OutgoingSeries::of_jump(
        wavenumber,
        degree,
        opts.radius,
        [centre.x, centre.y, centre.z],
        &in_air.space,
        &jump.0,
        scale,
    );
    let series = series.map_err(|e| AirError::Field(e.to_string()))?;
    let (mut miss, mut total) = (0.0f64, 0.0);
    for (r, p) in relative.iter().enumerate() {
        let v = pressure[r];
        miss += (series.pressure(*p) - v).norm_sqr();
        total += v.norm_sqr();
    }
    Ok(Fitted {
        field: series.heard_at(k, opts.radius),
        error: if total > 0.0 {
            (miss / total).sqrt()
        } else {
            0.0
        },
        impedance,
        decaying: decaying.is_some(),
    })
}
