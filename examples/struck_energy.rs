//! A struck body's radiated energy, the coupled BEM against the modes the engine runs
//! (coarse mesh): a unit impulse at the bridge (a flat force spectrum) radiates
//! `(2/π) ∫ P(ω) dω`, `P` the power a steady 1 N drive gives the air. In the coupled BEM
//! `P` is the surface's work against the air's load, `½ Re(uᴴ Z u)`; in the modes it is
//! what each mode's radiation damping takes, `Σ ζ_rad ω |q̇|²`, whose closed form is
//! `ζ_rad/ζ` of each struck mode's initial energy `½ d²`. Both integrals are the trapezoid
//! on one grid: 1% steps and seven points across each mode's resonance (the coupled peaks
//! share the modes' to 0.02%); the modes' closed form measures the grid's error. Prints
//! the energy per third-octave band, the modes that radiate the most, and the totals.
//! `cargo run --release --example struck_energy [-- real]` (two to seven minutes: a BEM
//! solve at each of ~1100 frequencies; the body in air with the air as states of its own,
//! as `erhu reduce` builds it, and beside its modes its linear system itself: every coupled
//! mode and air coordinate solved together, the damping a
//! matrix, the smooth resistance at each frequency; `real`: the real modes in air).
//!
//! Measured: the modes +15.8% (294 J against the coupled BEM's 253.8 J),
//! the linear system +1.1% (256.5 J), within 0.6% in the bands of the tube-skin pair, the skin
//! and the tube's second resonance; its undamped modes, each damped by its own diagonal of
//! the same damping at every frequency, +19.5% (303 J): what the modes leave out is the
//! damping's cross terms, not its rise with frequency. Few carry it: kept where they exceed
//! 0.1 of their diagonals' geometric mean (at most 104 pairs), +1.3%; 0.3 (24 pairs), +7.1%.
//! Held constant, as an engine could run it (each pair's term at the mean of the two modes'
//! values, each diagonal at its own mode's frequency), and kept where, weighted by how far
//! the two responses overlap in frequency, it is at least `τ` of the diagonals' geometric
//! mean: none +17.9%; τ 0.3, 4 pairs, +5.3%; 0.1, 18 pairs, +3.2%; 0.03, 37 pairs, +2.0%
//! (the kept damping positive definite in each). The whole of the air's damping as a Gram
//! matrix with each mode's own frequency on its side (`ModalDamping::gram`: the air
//! coordinates' widths exact, the smooth resistance `(ω_k x_k)ᵀR₂(ω_l x_l) + (ω_k² x_k)ᵀR₄(ω_l²
//! x_l)`; positive semi-definite by construction, every pair kept, constant): +0.74%, closer
//! than the linear system with the resistance at each frequency; kept only within blocks of
//! modes close in frequency (a block ends where neighbours are more than `g` times their
//! summed decay rates apart; each block a principal submatrix, so still definite): g 1, 80
//! pairs in blocks of up to 8, +3.6%; g 3, 174 pairs, blocks up to 12 (402 entries), +1.8%;
//! g 10, 958 pairs, +0.6%. At g 3 on the modes the engine runs (air share under
//! `PURE_AIR`, 55 of 62) +1.64%; without the structure's damping between modes (each mode
//! keeping its own, as it would if only the air's terms were run) +6.9%: the air's mixing of
//! the structure's modes brings the structure's damping between them too, and it must be
//! run beside the air's. `-- gram` runs only these and the linear system. The real modes:
//! +23.8% (314 J).

use erhu::acoustics::Air;
use erhu::modal::air::{AirGrid, AirSweep, BodyInAir, SweepCache, air_modes};
use erhu::modal::air_body::STATES_REACH;
use erhu::modal::air_states::{AirStates, PURE_AIR, air_resonances, air_states};
use erhu::modal::foster::CoupledMode;
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize};
use faer::c64;
use faer::linalg::solvers::Solve;
use std::f64::consts::{PI, TAU};

/// The power the modes' radiation damping takes from a body driven at the bridge,
/// `Σ ζ_rad ω |q̇|²` over the air-loaded modes (1 N; as the engine runs them, each mode
/// on its own).
fn modal_radiated(body: &BodyInAir, air: &erhu::modal::air::AirModes, f: f64) -> f64 {
    let w = TAU * f;
    air.modes
        .iter()
        .map(|m| {
            let q_dot = c64::new(0.0, w) * m.at(&body.drive)
                / c64::new(m.omega * m.omega - w * w, 2.0 * m.zeta() * m.omega * w);
            m.zeta_radiation * m.omega * q_dot.norm_sqr()
        })
        .sum()
}

/// The power the air states' linear system, driven by 1 N at the bridge, gives the air: its
/// coupled modes and air coordinates solved together, `(K − ω²M + jωC) q = f`, and
/// `½ ω² qᴴ C_air q` with `C_air` the smooth resistance and the coordinates' widths.
fn system_radiated(body: &BodyInAir, states: &AirStates, f: f64) -> f64 {
    let w = TAU * f;
    let omega: Vec<f64> = states.coupled.iter().map(|&m| body.omega[m]).collect();
    let zeta: Vec<f64> = states.coupled.iter().map(|&m| body.zeta[m]).collect();
    let (mass, stiffness) = states.load.mass_and_stiffness(&omega).unwrap();
    let damping = states.load.damping(&omega, &zeta, w);
    let n = stiffness.len();
    let operator = faer::Mat::<c64>::from_fn(n, n, |a, b| {
        let k = if a == b { stiffness[a] } else { 0.0 };
        c64::new(k - w * w * mass[(a, b)], w * damping[(a, b)])
    });
    let drive = faer::Mat::<c64>::from_fn(n, 1, |a, _| {
        c64::new(states.coupled.get(a).map_or(0.0, |&m| body.drive[m]), 0.0)
    });
    let q = operator.partial_piv_lu().solve(&drive);
    // The air's part of the damping: all of it less the structure's own diagonal.
    let structure = |a: usize| {
        if a < omega.len() {
            2.0 * zeta[a] * omega[a]
        } else {
            0.0
        }
    };
    let mut power = 0.0;
    for a in 0..n {
        for b in 0..n {
            let c = damping[(a, b)] - if a == b { structure(a) } else { 0.0 };
            power += (q[(a, 0)].conj() * q[(b, 0)]).re * c;
        }
    }
    0.5 * w * w * power
}

/// The air states' undamped modes, which every damping below is projected on.
struct Undamped {
    /// The structure's coupled modes' frequencies and damping ratios, in the load's order.
    structure_omega: Vec<f64>,
    zeta: Vec<f64>,
    modes: Vec<CoupledMode>,
    /// Each mode over the structure's modes, then the air coordinates.
    phi: Vec<Vec<f64>>,
    /// Each mode's structural drive by 1 N at the bridge.
    drive: Vec<f64>,
}

impl Undamped {
    fn new(body: &BodyInAir, states: &AirStates) -> Self {
        let structure_omega: Vec<f64> = states.coupled.iter().map(|&m| body.omega[m]).collect();
        let zeta: Vec<f64> = states.coupled.iter().map(|&m| body.zeta[m]).collect();
        let modes = states.load.modes(&structure_omega).unwrap();
        let phi: Vec<Vec<f64>> = modes
            .iter()
            .map(|m| m.structure.iter().chain(&m.air).copied().collect())
            .collect();
        let drive = modes
            .iter()
            .map(|m| {
                m.structure
                    .iter()
                    .zip(&states.coupled)
                    .map(|(x, &a)| x * body.drive[a])
                    .sum()
            })
            .collect();
        Self {
            structure_omega,
            zeta,
            modes,
            phi,
            drive,
        }
    }

    /// `φᵀC(w)φ` of the linear system's damping at `w` (rad/s), and its air's part (the
    /// structure's own `2ζΩ` taken out).
    fn projected(&self, states: &AirStates, w: f64) -> (faer::Mat<f64>, faer::Mat<f64>) {
        let (omega, zeta, phi) = (&self.structure_omega, &self.zeta, &self.phi);
        let n = omega.len();
        let damping = states.load.damping(omega, zeta, w);
        let size = damping.nrows();
        let m = phi.len();
        let project = |air_only: bool| {
            faer::Mat::<f64>::from_fn(m, m, |k, l| {
                let mut sum = 0.0;
                for a in 0..size {
                    if phi[k][a] == 0.0 {
                        continue;
                    }
                    for b in 0..size {
                        let own = if air_only && a == b && a < n {
                            2.0 * zeta[a] * omega[a]
                        } else {
                            0.0
                        };
                        sum += phi[k][a] * (damping[(a, b)] - own) * phi[l][b];
                    }
                }
                sum
            })
        };
        (project(false), project(true))
    }
}

/// `½ Re(uᴴ Z u)`: the power a body driven by 1 N at the bridge gives the air in the coupled
/// BEM, its surface velocity `u` working against the air's load.
fn coupled_radiated(body: &BodyInAir, f: f64) -> f64 {
    let load = body.load(f, &[]).unwrap();
    load.power(&body.velocities(f, Some(&load)))
}

/// The air states' undamped modes under a damping matrix: all of it, the air's part of it
/// (zero where a pair is not kept), and how many pairs are kept.
struct ModalDamping {
    omega: Vec<f64>,
    all: faer::Mat<f64>,
    air: faer::Mat<f64>,
    drive: Vec<f64>,
    pairs: usize,
}

impl ModalDamping {
    /// `all` and `air` with only the pairs `keep` keeps.
    fn kept(
        modes: &Undamped,
        all: &faer::Mat<f64>,
        air: &faer::Mat<f64>,
        keep: impl Fn(usize, usize) -> bool,
    ) -> Self {
        let m = modes.modes.len();
        let keep = |k: usize, l: usize| k == l || keep(k, l);
        let mask = |d: &faer::Mat<f64>| {
            faer::Mat::<f64>::from_fn(m, m, |k, l| if keep(k, l) { d[(k, l)] } else { 0.0 })
        };
        Self {
            omega: modes.modes.iter().map(|c| c.omega).collect(),
            all: mask(all),
            air: mask(air),
            drive: modes.drive.clone(),
            pairs: (0..m)
                .flat_map(|k| (k + 1..m).map(move |l| (k, l)))
                .filter(|&(k, l)| keep(k, l))
                .count(),
        }
    }

    /// The damping of the linear system at `f`, each cross term kept where it is at least
    /// `tau` of the geometric mean of its diagonals (none for an infinite `tau`).
    fn at(modes: &Undamped, states: &AirStates, f: f64, tau: f64) -> Self {
        let (all, air) = modes.projected(states, TAU * f);
        let big = |k: usize, l: usize| {
            all[(k, l)].abs() >= tau * (all[(k, k)] * all[(l, l)]).abs().sqrt()
        };
        Self::kept(modes, &all, &air, big)
    }

    /// A constant damping, as an engine could run it: each pair's term held at the pair's
    /// frequencies (the mean of the two modes' values), each diagonal at its own mode's,
    /// kept where, weighted by how far the two responses overlap in frequency
    /// (`2√(σ_k σ_l)/|σ_k + σ_l − jΔω|`, `σ = D_kk/2`), it is at least `tau` of the geometric
    /// mean of the diagonals; none for an infinite `tau`.
    fn held(modes: &Undamped, states: &AirStates, tau: f64) -> Self {
        let omega: Vec<f64> = modes.modes.iter().map(|c| c.omega).collect();
        let at_modes: Vec<_> = omega.iter().map(|&w| modes.projected(states, w)).collect();
        let m = omega.len();
        // Which of the two projections (0: all, 1: the air's), held.
        let hold = |which: usize| {
            let pick = |i: usize| {
                if which == 0 {
                    &at_modes[i].0
                } else {
                    &at_modes[i].1
                }
            };
            faer::Mat::<f64>::from_fn(m, m, |k, l| {
                if k == l {
                    pick(k)[(k, k)]
                } else {
                    0.5 * (pick(k)[(k, l)] + pick(l)[(k, l)])
                }
            })
        };
        let (all, air) = (hold(0), hold(1));
        let big = |k: usize, l: usize| {
            let (dk, dl) = (all[(k, k)], all[(l, l)]);
            let (sk, sl) = (0.5 * dk, 0.5 * dl);
            let weight =
                2.0 * (sk * sl).abs().sqrt() / c64::new(sk + sl, omega[k] - omega[l]).norm();
            all[(k, l)].abs() * weight >= tau * (dk * dl).abs().sqrt()
        };
        Self::kept(modes, &all, &air, big)
    }

    /// The whole of the air's damping as a Gram matrix, each mode's own frequency on its
    /// side: `D_kl = Σ_j g_j y_kj y_lj + (ω_k x_k)ᵀ R₂ (ω_l x_l) + (ω_k² x_k)ᵀ R₄ (ω_l² x_l)`
    /// (the coordinates' widths exact, the smooth resistance at each mode's frequency on its
    /// diagonal), positive semi-definite by construction, every pair kept; the structure's
    /// damping projected exactly.
    fn gram(modes: &Undamped, states: &AirStates) -> Self {
        let (coupled, omega_s, zeta) = (&modes.modes, &modes.structure_omega, &modes.zeta);
        let n = omega_s.len();
        let m = coupled.len();
        let [r2, r4] = &states.load.resistance;
        let quad = |r: &faer::Mat<f64>, k: usize, l: usize, p: i32| {
            let (xk, xl) = (&coupled[k].structure, &coupled[l].structure);
            let mut sum = 0.0;
            for a in 0..n {
                for b in 0..n {
                    sum += xk[a] * r[(a, b)] * xl[b];
                }
            }
            sum * (coupled[k].omega * coupled[l].omega).powi(p)
        };
        let air = faer::Mat::<f64>::from_fn(m, m, |k, l| {
            let widths: f64 = states
                .load
                .coordinates
                .iter()
                .enumerate()
                .map(|(j, c)| c.pole.width * coupled[k].air[j] * coupled[l].air[j])
                .sum();
            widths + quad(r2, k, l, 1) + quad(r4, k, l, 2)
        });
        let all = faer::Mat::<f64>::from_fn(m, m, |k, l| {
            let structure: f64 = (0..n)
                .map(|a| {
                    coupled[k].structure[a] * 2.0 * zeta[a] * omega_s[a] * coupled[l].structure[a]
                })
                .sum();
            air[(k, l)] + structure
        });
        Self::kept(modes, &all, &air, |_, _| true)
    }

    /// [`gram`](Self::gram) kept only within blocks of modes close in frequency: a new
    /// block starts where two neighbours are more than `gap` times their summed decay rates
    /// apart, `|ω_{k+1} − ω_k| > gap (σ_k + σ_{k+1})`. Each block is a principal submatrix
    /// of a positive semi-definite matrix, so the whole stays so. With the blocks' sizes.
    fn gram_blocks(modes: &Undamped, states: &AirStates, gap: f64) -> (Self, Vec<usize>) {
        let g = Self::gram(modes, states);
        let m = g.omega.len();
        let sigma: Vec<f64> = (0..m).map(|k| 0.5 * g.all[(k, k)]).collect();
        let mut block = vec![0usize; m];
        for k in 1..m {
            let apart = (g.omega[k] - g.omega[k - 1]).abs() > gap * (sigma[k] + sigma[k - 1]);
            block[k] = block[k - 1] + usize::from(apart);
        }
        let mut sizes = vec![0usize; block[m - 1] + 1];
        for &b in &block {
            sizes[b] += 1;
        }
        sizes.retain(|&s| s > 1);
        let kept = Self::kept(modes, &g.all, &g.air, |k, l| block[k] == block[l]);
        (kept, sizes)
    }

    /// Only the modes `keep` keeps, and, if `structure_between` is false, the structure's
    /// damping between modes left out (the engine's modes each keep their own).
    fn only(&self, keep: impl Fn(usize) -> bool, structure_between: bool) -> Self {
        let kept: Vec<usize> = (0..self.omega.len()).filter(|&k| keep(k)).collect();
        let m = kept.len();
        let pick =
            |d: &faer::Mat<f64>| faer::Mat::<f64>::from_fn(m, m, |i, j| d[(kept[i], kept[j])]);
        let (air, mut all) = (pick(&self.air), pick(&self.all));
        if !structure_between {
            for i in 0..m {
                for j in 0..m {
                    if i != j {
                        all[(i, j)] = air[(i, j)];
                    }
                }
            }
        }
        Self {
            omega: kept.iter().map(|&k| self.omega[k]).collect(),
            all,
            air,
            drive: kept.iter().map(|&k| self.drive[k]).collect(),
            pairs: self.pairs,
        }
    }

    /// The least eigenvalue of the damping over its largest diagonal entry: negative if
    /// keeping only some pairs left it indefinite.
    fn least(&self) -> f64 {
        let eig = self
            .all
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .unwrap();
        let largest = (0..self.all.nrows())
            .map(|k| self.all[(k, k)])
            .fold(0.0, f64::max);
        eig.iter().copied().fold(f64::INFINITY, f64::min) / largest
    }

    /// The power the air takes at `f` from the modes driven by 1 N at the bridge.
    fn radiated(&self, f: f64) -> f64 {
        let w = TAU * f;
        let m = self.omega.len();
        let operator = faer::Mat::<c64>::from_fn(m, m, |k, l| {
            let stiff = if k == l {
                self.omega[k].powi(2) - w * w
            } else {
                0.0
            };
            c64::new(stiff, w * self.all[(k, l)])
        });
        let drive = faer::Mat::<c64>::from_fn(m, 1, |k, _| c64::new(self.drive[k], 0.0));
        let eta = operator.partial_piv_lu().solve(&drive);
        let mut power = 0.0;
        for k in 0..m {
            for l in 0..m {
                power += (eta[(k, 0)].conj() * eta[(l, 0)]).re * self.air[(k, l)];
            }
        }
        0.5 * w * w * power
    }
}

fn main() {
    let model = ErhuModel::paper(MeshSize::Coarse);
    let body = &BodyInAir::new(
        &model,
        8000.0,
        DampingPreset::Default,
        Air::default(),
        AirGrid::Structural,
    )
    .expect("the coarse body in air");
    let (air, states) = if !std::env::args().any(|a| a == "real") {
        let top = STATES_REACH * 5000.0;
        let mut cache = SweepCache::default();
        let sweep =
            AirSweep::new_unless(body, 80.0, top, 40, &mut |_, _| {}, &|| false, &mut cache)
                .unwrap();
        let operator = cache.band_operator().expect("the sweep's operator");
        let resonances = air_resonances(operator, body.air.wavenumber(80.0)).unwrap();
        let states = air_states(body, &sweep, &resonances).unwrap();
        (states.for_the_engine(), Some(states))
    } else {
        let sweep = AirSweep::new(body, 120.0, 5600.0, 200, &mut |_, _| {}).unwrap();
        (air_modes(body, &sweep).unwrap(), None)
    };
    let (lo, hi) = (150.0, 5000.0);
    let mut grid: Vec<f64> = (0..)
        .map(|i| lo * 1.01f64.powi(i))
        .take_while(|&f| f < hi)
        .chain([hi])
        .collect();
    for m in &air.modes {
        let (f, zeta) = (m.omega / TAU, m.zeta());
        for x in [-3.0, -1.0, -0.3, 0.0, 0.3, 1.0, 3.0] {
            let g = f * (1.0 + x * zeta);
            if (lo..=hi).contains(&g) {
                grid.push(g);
            }
        }
    }
    grid.sort_by(f64::total_cmp);
    let trapezoid = |p: &[f64]| -> f64 {
        (1..grid.len())
            .map(|i| 0.5 * (p[i] + p[i - 1]) * TAU * (grid[i] - grid[i - 1]))
            .sum::<f64>()
            * 2.0
            / PI
    };
    let exact: Vec<f64> = grid.iter().map(|&f| coupled_radiated(body, f)).collect();
    let modal: Vec<f64> = grid
        .iter()
        .map(|&f| modal_radiated(body, &air, f))
        .collect();
    let (e_exact, e_modal) = (trapezoid(&exact), trapezoid(&modal));
    // With the air as states, the linear system itself (every coupled mode and air
    // coordinate, its damping a matrix): what a damping of one number per mode leaves out.
    let system: Option<Vec<f64>> = states.as_ref().map(|states| {
        grid.iter()
            .map(|&f| system_radiated(body, states, f))
            .collect()
    });
    if let Some(system) = &system {
        println!(
            "the air states' linear system, its damping a matrix: {:.4e} J ({:+.2}% against the coupled BEM)",
            trapezoid(system),
            100.0 * (trapezoid(system) / e_exact - 1.0)
        );
    }
    // Its undamped modes, each damped by its own diagonal of the damping at every
    // frequency: the cross terms alone left out.
    let undamped = states.as_ref().map(|states| Undamped::new(body, states));
    let diagonal: Option<Vec<f64>> =
        states
            .as_ref()
            .zip(undamped.as_ref())
            .map(|(states, modes)| {
                grid.iter()
                    .map(|&f| ModalDamping::at(modes, states, f, f64::INFINITY).radiated(f))
                    .collect()
            });
    let only_gram = std::env::args().any(|a| a == "gram");
    if let (Some(states), Some(modes), false) = (states.as_ref(), undamped.as_ref(), only_gram) {
        for tau in [0.3, 0.1, 0.03, 0.01] {
            let mut pairs = 0;
            let sparse: Vec<f64> = grid
                .iter()
                .map(|&f| {
                    let d = ModalDamping::at(modes, states, f, tau);
                    let (p, n) = (d.radiated(f), d.pairs);
                    pairs = pairs.max(n);
                    p
                })
                .collect();
            println!(
                "its modes with the cross terms above {tau} of their diagonals' mean ({pairs} pairs at most): {:.4e} J ({:+.2}%)",
                trapezoid(&sparse),
                100.0 * (trapezoid(&sparse) / e_exact - 1.0)
            );
        }
    }
    if let (Some(states), Some(modes)) = (states.as_ref(), undamped.as_ref()) {
        for tau in [f64::INFINITY, 0.3, 0.1, 0.03] {
            let constant = ModalDamping::held(modes, states, tau);
            let p: Vec<f64> = grid.iter().map(|&f| constant.radiated(f)).collect();
            println!(
                "its modes with a constant damping, the pairs above {tau} (weighted) held at their frequencies ({} pairs, least eigenvalue {:+.2e} of the largest diagonal): {:.4e} J ({:+.2}%)",
                constant.pairs,
                constant.least(),
                trapezoid(&p),
                100.0 * (trapezoid(&p) / e_exact - 1.0)
            );
        }
    }
    if let (Some(states), Some(modes)) = (states.as_ref(), undamped.as_ref()) {
        for gap in [1.0, 3.0, 10.0] {
            let (blocks, sizes) = ModalDamping::gram_blocks(modes, states, gap);
            let p: Vec<f64> = grid.iter().map(|&f| blocks.radiated(f)).collect();
            println!(
                "its modes with the Gram damping in blocks of modes within {gap} summed decay rates of their neighbours (sizes {sizes:?}, {} pairs, least eigenvalue {:+.2e}): {:.4e} J ({:+.2}%)",
                blocks.pairs,
                blocks.least(),
                trapezoid(&p),
                100.0 * (trapezoid(&p) / e_exact - 1.0)
            );
        }
        let (blocks, _) = ModalDamping::gram_blocks(modes, states, 3.0);
        let engine = |k: usize| modes.modes[k].air_share() < PURE_AIR;
        for (what, keep, structure) in [
            ("the engine's modes", true, true),
            ("without the structure's terms between modes", false, false),
            (
                "the engine's modes without the structure's terms",
                true,
                false,
            ),
        ] {
            let d = blocks.only(|k| !keep || engine(k), structure);
            let p: Vec<f64> = grid.iter().map(|&f| d.radiated(f)).collect();
            println!(
                "  blocks at 3, {what}: {} modes, {:.4e} J ({:+.2}%)",
                d.omega.len(),
                trapezoid(&p),
                100.0 * (trapezoid(&p) / e_exact - 1.0)
            );
        }
        let gram = ModalDamping::gram(modes, states);
        let p: Vec<f64> = grid.iter().map(|&f| gram.radiated(f)).collect();
        println!(
            "its modes with the air's damping as a Gram matrix, each mode's frequency on its side ({} pairs, least eigenvalue {:+.2e} of the largest diagonal): {:.4e} J ({:+.2}%)",
            gram.pairs,
            gram.least(),
            trapezoid(&p),
            100.0 * (trapezoid(&p) / e_exact - 1.0)
        );
    }
    if let Some(diagonal) = &diagonal {
        println!(
            "its modes, each damped by its diagonal at every frequency: {:.4e} J ({:+.2}%)",
            trapezoid(diagonal),
            100.0 * (trapezoid(diagonal) / e_exact - 1.0)
        );
    }
    for band in 0..15 {
        let (b0, b1) = (
            lo * 2f64.powf(band as f64 / 3.0),
            lo * 2f64.powf((band + 1) as f64 / 3.0),
        );
        let part = |p: &[f64]| -> f64 {
            (1..grid.len())
                .filter(|&i| grid[i - 1] >= b0 && grid[i] <= b1)
                .map(|i| 0.5 * (p[i] + p[i - 1]) * TAU * (grid[i] - grid[i - 1]))
                .sum::<f64>()
                * 2.0
                / PI
        };
        let whole = system
            .as_ref()
            .map(|p| {
                format!(
                    ", the linear system {:+.1}%",
                    100.0 * (part(p) / part(&exact) - 1.0)
                )
            })
            .unwrap_or_default();
        println!(
            "band {b0:.0}-{b1:.0}: exact {:.3e} modes {:.3e} ({:+.1}%){whole}",
            part(&exact),
            part(&modal),
            100.0 * (part(&modal) / part(&exact) - 1.0)
        );
    }
    for m in &air.modes {
        let e = 0.5 * m.at(&body.drive).powi(2) * m.zeta_radiation / m.zeta();
        if e > 1.0 {
            println!(
                "mode {:7.1} Hz  ζ {:.4} (radiation {:.4})  air share {:.2}  radiates {e:6.2} J",
                m.omega / TAU,
                m.zeta(),
                m.zeta_radiation,
                m.air_share
            );
        }
    }
    // The modes' closed form over all frequencies, for the modes inside the band.
    let closed: f64 = air
        .modes
        .iter()
        .filter(|m| (TAU * lo..=TAU * hi).contains(&m.omega))
        .map(|m| 0.5 * m.at(&body.drive).powi(2) * m.zeta_radiation / m.zeta())
        .sum();
    println!(
        "{} frequencies: coupled BEM {e_exact:.4e} J, modes {e_modal:.4e} J ({:+.2}%), modes' \
         closed form {closed:.4e} J",
        grid.len(),
        100.0 * (e_modal / e_exact - 1.0)
    );
}
