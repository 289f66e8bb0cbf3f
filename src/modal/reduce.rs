//! The offline reduction: the body substructure (the instrument without
//! the strings' playing segments) to a truncated modal basis at its interface and output
//! points, plus the full coupled instrument's open-string modes for validation.

use super::air::{AirError, SweepCache, air_grid};
use super::air_body::{AirOptions, AirStage, Run, air_body};
use super::analysis::{Modes, modes_below};
use super::asset::{
    AssetError, BodyModes, BodyPoint, FORMAT_VERSION, FullMode, ModalAsset, PlayingString,
    ValidAsset,
};
use super::lanczos::{EigenError, EigenOptions};
use super::preset::DampingPreset;
use super::report::{AnalysisError, solve_full};
use super::shift_invert::{FactorError, LdltShiftInvert, ShiftInvert};
use crate::acoustics::LinearSpace;
use crate::fem::{AssemblyError, Coupling, Mesh, NodeId, System, assemble};
use crate::model::{ErhuModel, Part, StringId};
use faer::{Mat, Par};
use std::sync::atomic::{AtomicBool, Ordering};

/// What the reduction keeps.
#[derive(Clone, Copy, Debug)]
pub struct ReduceOptions {
    /// Body modes up to this frequency (Hz).
    pub max_freq_hz: f64,
    /// Full-model modes up to this frequency (Hz), for validating the run-time coupling.
    pub validation_freq_hz: f64,
    /// The body in air, if wanted.
    pub air: Option<AirOptions>,
}

impl Default for ReduceOptions {
    fn default() -> Self {
        Self {
            max_freq_hz: 20_000.0,
            validation_freq_hz: 5_000.0,
            air: Some(AirOptions::default()),
        }
    }
}

/// Stage of the reduction, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    BodyModes,
    FullModes,
    /// The BEM's operator over the air's band, from a few assemblies.
    AirOperator,
    /// The air's load over its band.
    AirSweep,
    /// Each mode's radiated field.
    AirFields,
}

/// Why the reduction failed.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    #[error(transparent)]
    Eigen(#[from] EigenError),
    #[error(transparent)]
    Factor(#[from] FactorError),
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    #[error("bad reduction options: {0}")]
    Options(String),
    #[error(transparent)]
    Air(#[from] AirError),
    #[error("the reduction produced an invalid asset: {0}")]
    Invalid(AssetError),
    #[error("the reduction was cancelled")]
    Cancelled,
}

/// The instrument without the strings' playing segments.
pub fn body_mesh(model: &ErhuModel) -> Mesh {
    let mut mesh = model.mesh.clone();
    let mut playing = vec![None; mesh.nodes.len()];
    for s in StringId::BOTH {
        for &n in &model.string(s).playing {
            playing[n] = Some(s.part().index());
        }
    }
    mesh.beams
        .retain(|e| !(playing[e.nodes[0]] == Some(e.part) && playing[e.nodes[1]] == Some(e.part)));
    mesh
}

/// Mode shapes of every mode at the six DOFs of `node` (zero where held).
fn shapes_at(system: &System, modes: &Modes, node: NodeId) -> Vec<[f64; 6]> {
    let eqs = system.dofs.node_equations(node);
    (0..modes.len())
        .map(|i| eqs.map(|e| e.map_or(0.0, |e| modes.shapes[(e, i)])))
        .collect()
}

/// Static compliance between the DOFs of `nodes`, minus what the kept modes carry.
fn residual_flexibility(
    system: &System,
    modes: &Modes,
    nodes: &[NodeId],
) -> Result<Vec<f64>, ReduceError> {
    let eqs: Vec<Option<usize>> = nodes
        .iter()
        .flat_map(|&n| system.dofs.node_equations(n))
        .collect();
    let d = eqs.len();
    let n = system.dofs.n_total();
    let mut op = LdltShiftInvert::new(&system.stiffness, &system.mass, Par::Seq)?;
    op.factor(0.0)?;
    let mut rhs = Mat::<f64>::zeros(n, d);
    for (j, e) in eqs.iter().enumerate() {
        if let Some(e) = e {
            rhs[(*e, j)] = 1.0;
        }
    }
    op.solve_in_place(rhs.as_mut());
    let mut g = vec![0.0; d * d];
    for (i, ei) in eqs.iter().enumerate() {
        for (j, ej) in eqs.iter().enumerate() {
            let (Some(ei), Some(ej)) = (ei, ej) else {
                continue;
            };
            let modal: f64 = (0..modes.len())
                .map(|m| modes.shapes[(*ei, m)] * modes.shapes[(*ej, m)] / modes.eigenvalues[m])
                .sum();
            g[i * d + j] = rhs[(*ei, j)] - modal;
        }
    }
    // Symmetrise: the factorisation's rounding makes G very slightly unsymmetric.
    for i in 0..d {
        for j in 0..i {
            let v = 0.5 * (g[i * d + j] + g[j * d + i]);
            g[i * d + j] = v;
            g[j * d + i] = v;
        }
    }
    Ok(g)
}

/// Runs the reduction.
pub fn reduce(
    model: &ErhuModel,
    opts: &ReduceOptions,
    progress: &mut dyn FnMut(Stage, usize, Option<usize>),
) -> Result<ValidAsset, ReduceError> {
    reduce_unless(model, opts, progress, &|| false, &mut SweepCache::default())
}

/// [`reduce`], given up with [`ReduceError::Cancelled`] as soon as `cancelled()` says so:
/// it is asked between stages and between the air's solves (each well under a second on
/// the coarse mesh), so a newer request need not wait for an old reduction to finish. The
/// air's load reuses the BEM factorisations `cache` holds for the same surface (a design
/// that keeps the box's shape), and leaves this surface's there.
pub fn reduce_unless(
    model: &ErhuModel,
    opts: &ReduceOptions,
    progress: &mut dyn FnMut(Stage, usize, Option<usize>),
    cancelled: &dyn Fn() -> bool,
    cache: &mut SweepCache,
) -> Result<ValidAsset, ReduceError> {
    let check = || {
        if cancelled() {
            Err(ReduceError::Cancelled)
        } else {
            Ok(())
        }
    };
    for (name, f) in [
        ("max_freq_hz", opts.max_freq_hz),
        ("validation_freq_hz", opts.validation_freq_hz),
    ] {
        if !(f.is_finite() && f > 0.0) {
            return Err(ReduceError::Options(format!(
                "{name} must be a positive frequency, got {f}"
            )));
        }
    }
    let body = body_mesh(model);
    let system = assemble(&body, Coupling::Eliminated)?;
    let eig = EigenOptions {
        par: Par::rayon(0),
        ..Default::default()
    };
    // The air's operator depends only on the box's surface, and the body's modes take one
    // core: it is assembled beside them (silently; a failure there is met again, and
    // reported, where the air is built).
    let stop = AtomicBool::new(false);
    let modes = std::thread::scope(|s| {
        let operator = opts.air.as_ref().map(|a| {
            let top = a.band_hz[1].min(opts.max_freq_hz);
            let grid = air_grid(model, a.grid);
            let (stop, cache) = (&stop, &mut *cache);
            s.spawn(move || {
                if let Ok(grid) = grid {
                    let space = LinearSpace::new(grid);
                    let stopped = || stop.load(Ordering::Relaxed);
                    let _ = cache.prepare(&space, a.air, top, &stopped, &mut |_, _| {});
                }
            })
        });
        let modes = modes_below(&system, opts.max_freq_hz, &eig, &mut |k, t| {
            progress(Stage::BodyModes, k, t);
            if cancelled() {
                stop.store(true, Ordering::Relaxed);
            }
        });
        if modes.is_err() || cancelled() {
            stop.store(true, Ordering::Relaxed);
        }
        if let Some(Err(panic)) = operator.map(|h| h.join()) {
            std::panic::resume_unwind(panic);
        }
        modes
    })?;
    check()?;

    let mut nodes = Vec::new();
    let mut points = Vec::new();
    let mut strings = Vec::new();
    for s in StringId::BOTH {
        let sp = model.string(s);
        let name = match s {
            StringId::Inner => "inner",
            StringId::Outer => "outer",
        };
        let bridge_point = points.len();
        for (suffix, node) in [("bridge", sp.bridge), ("nut", sp.nut)] {
            nodes.push(node);
            points.push(BodyPoint {
                name: format!("{name}_{suffix}"),
                position: model.mesh.nodes[node],
                shapes: shapes_at(&system, &modes, node),
            });
        }
        let section = match s {
            StringId::Inner => model.materials.inner_string,
            StringId::Outer => model.materials.outer_string,
        };
        let bow = model.mesh.position(sp.bow);
        strings.push(PlayingString {
            name: name.into(),
            section,
            length: sp.length,
            axes: sp.axes,
            bridge: model.mesh.nodes[sp.bridge],
            nut: model.mesh.nodes[sp.nut],
            bridge_point,
            nut_point: bridge_point + 1,
            paper_bow_distance: (bow - model.mesh.position(sp.bridge)).norm(),
        });
    }
    nodes.push(model.receiving_point);
    points.push(BodyPoint {
        name: "receiver".into(),
        position: model.mesh.nodes[model.receiving_point],
        shapes: shapes_at(&system, &modes, model.receiving_point),
    });
    let residual_flexibility = residual_flexibility(&system, &modes, &nodes)?;

    let ratios = |preset: DampingPreset| {
        let d = preset.damping_of(&model.materials);
        (0..modes.len())
            .map(|i| d.ratio(modes.eigenvalues[i].sqrt(), &modes.strain[i]))
            .collect::<Vec<f64>>()
    };
    let body = BodyModes {
        omega: modes.eigenvalues.iter().map(|l| l.sqrt()).collect(),
        damping_default: ratios(DampingPreset::Default),
        damping_paper: ratios(DampingPreset::Paper),
        dominant: (0..modes.len())
            .map(|i| Part::ALL[modes.dominant_part(i)].name().to_string())
            .collect(),
        points,
        residual_flexibility,
    };

    let air = match &opts.air {
        Some(air_opts) => Some(
            air_body(
                model,
                &system,
                &modes,
                &body,
                // The air's band ends where the kept modes do.
                &AirOptions {
                    band_hz: [
                        air_opts.band_hz[0],
                        air_opts.band_hz[1].min(opts.max_freq_hz),
                    ],
                    ..*air_opts
                },
                Run {
                    progress: &mut |stage, done, total| {
                        let stage = match stage {
                            AirStage::Operator => Stage::AirOperator,
                            AirStage::Sweep => Stage::AirSweep,
                            AirStage::Fields => Stage::AirFields,
                        };
                        progress(stage, done, Some(total))
                    },
                    cancelled,
                    cache,
                },
            )
            .map_err(|e| match e {
                AirError::Cancelled => ReduceError::Cancelled,
                e => e.into(),
            })?,
        ),
        None => None,
    };
    check()?;

    let (_, full) = solve_full(
        model,
        Coupling::Eliminated,
        opts.validation_freq_hz,
        &mut |k, t| progress(Stage::FullModes, k, t),
    )?;
    let full_modes = (0..full.len())
        .map(|i| FullMode {
            freq_hz: full.frequency_hz(i),
            dominant: Part::ALL[full.dominant_part(i)].name().to_string(),
            string_share: [
                full.kinetic[i][Part::InnerString.index()],
                full.kinetic[i][Part::OuterString.index()],
            ],
        })
        .collect();

    let asset = ModalAsset {
        format_version: FORMAT_VERSION,
        generator: format!("erhu {}", env!("CARGO_PKG_VERSION")),
        mesh: model.size,
        dimensions: model.dimensions,
        materials: model.materials,
        max_freq_hz: opts.max_freq_hz,
        strings,
        body,
        validation_freq_hz: opts.validation_freq_hz,
        full_modes,
        air,
        open_notes: model.open_notes,
    };
    asset.validated().map_err(ReduceError::Invalid)
}
