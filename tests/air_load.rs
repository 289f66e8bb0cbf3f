//! The erhu's body in air (coarse mesh): the air's modal load is passive (it can only take
//! energy), every skin mode radiates, the power the surface gives the air leaves through a
//! far sphere, and the air's mass lowers the skin's resonances.

mod common;

use common::golden_max;
use erhu::acoustics::Air;
use erhu::modal::air::{AirGrid, AirModes, AirSweep, BodyInAir, air_modes};
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize, Part};
use faer::c64;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

fn body() -> &'static BodyInAir {
    static BODY: OnceLock<BodyInAir> = OnceLock::new();
    BODY.get_or_init(|| {
        let model = ErhuModel::paper(MeshSize::Coarse);
        BodyInAir::new(
            &model,
            8000.0,
            DampingPreset::Default,
            Air::default(),
            AirGrid::Structural,
        )
        .unwrap()
    })
}

fn skin_modes(body: &BodyInAir) -> Vec<usize> {
    (0..body.len())
        .filter(|&m| body.kinetic[m][Part::Skin.index()] > 0.5 && body.omega[m] < TAU * 5000.0)
        .collect()
}

#[test]
fn the_air_only_takes_energy_and_every_skin_mode_radiates() {
    let body = body();
    for f in [300.0, 1000.0, 3000.0] {
        let load = body.load(f, &[]).unwrap();
        let n = body.len();
        // For modal velocities u the air takes ½ Re(uᴴ Z u) = ½ uᴴ Re(Z) u: Re(Z) must be
        // positive semi-definite. Its eigenvalues, against the largest.
        let re = faer::Mat::<f64>::from_fn(n, n, |a, b| {
            0.5 * (load.impedance[(a, b)].re + load.impedance[(b, a)].re)
        });
        let eig = re.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        let (lo, hi) = (eig[0], eig[n - 1]);
        let scale = (0..n)
            .flat_map(|a| (0..n).map(move |b| (a, b)))
            .map(|(a, b)| load.impedance[(a, b)].norm())
            .fold(0.0, f64::max);
        println!("{f} Hz: Re Z eigenvalues {lo:.3e} .. {hi:.3e}, largest |Z| {scale:.3e}");
        // The entries carry the quadratures' error, ~1e-5 of the largest (the far pairs'
        // degree-2 rule): a negative eigenvalue below that is the quadrature, not an active
        // air. Measured: -1.7e-8 of the largest |Z|.
        assert!(
            lo > -1e-5 * scale,
            "{f} Hz: the air gives energy back: {lo} vs {scale}"
        );
        let asym = (0..n)
            .flat_map(|a| (0..n).map(move |b| (a, b)))
            .map(|(a, b)| (load.impedance[(a, b)] - load.impedance[(b, a)]).norm())
            .fold(0.0, f64::max);
        // Symmetric by construction (Bᵀ W⁻¹ B with W symmetric), up to the solve's rounding.
        assert!(asym < 1e-9 * scale, "Z not symmetric: {asym}");
    }
    let skin = skin_modes(body);
    assert!(skin.len() >= 3, "{skin:?}");
    for &m in &skin {
        let f = body.omega[m] / TAU;
        let load = body.load(f, &[]).unwrap();
        let z = load.impedance[(m, m)];
        // Mass-normalised modes: loss factor Re Z / ω, added mass Im Z / ω (of a unit mass).
        let eta = z.re / body.omega[m];
        let added = z.im / body.omega[m];
        println!(
            "skin mode {m} at {f:.0} Hz: radiation loss factor {eta:.2e}, added mass {added:.3}"
        );
        assert!(eta > 0.0, "mode {m} at {f} Hz does not radiate: {eta}");
    }
}

#[test]
fn the_power_the_surface_gives_the_air_leaves_through_a_far_sphere() {
    let body = body();
    let air = body.air;
    let radius = 3.0;
    // Gauss-Legendre in cos θ (16 points) times 32 even steps in φ: exact for the far field's
    // spherical harmonics well past the degree this small radiator (ka < 1.2) excites.
    let (nodes, weights) = gauss_legendre(16);
    let steps = 32;
    let mut mics = Vec::new();
    let mut areas = Vec::new();
    for (x, w) in nodes.iter().zip(&weights) {
        let s = (1.0 - x * x).sqrt();
        for k in 0..steps {
            let phi = TAU * k as f64 / steps as f64;
            mics.push(Vector3::new(s * phi.cos(), s * phi.sin(), *x) * radius);
            areas.push(w * TAU / steps as f64 * radius * radius);
        }
    }
    for f in [700.0, 1500.0, 3000.0] {
        let load = body.load(f, &mics).unwrap();
        let u = body.velocities(f, Some(&load));
        let n = body.len();
        let surface = load.power(&u);
        let far: f64 = (0..mics.len())
            .map(|r| {
                let p: c64 = (0..n).map(|m| load.pressure[(r, m)] * u[m]).sum();
                p.norm_sqr() / (2.0 * air.impedance()) * areas[r]
            })
            .sum();
        let rel = (far - surface).abs() / surface;
        let kr = air.wavenumber(f) * radius;
        println!(
            "{f} Hz: surface {surface:.4e} W, far sphere {far:.4e} W ({rel:.2e}), kr = {kr:.0}"
        );
        // |p|²/2ρc is the intensity only in the far field: off by O(1/(kr)²) < 1e-3 here; the
        // rest is the BEM's own error between the jump's two uses.
        assert!(rel < 0.05, "{f} Hz: {surface} vs {far}");
    }
}

fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = Vec::with_capacity(n);
    let mut weights = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                let w = 2.0 / ((1.0 - x * x) * dp * dp);
                nodes.push(x);
                weights.push(w);
                break;
            }
        }
    }
    (nodes, weights)
}

/// The skin-normal velocity at the receiving point per newton at the bridge.
fn receiver(body: &BodyInAir, f: f64, in_air: bool) -> f64 {
    let load = in_air.then(|| body.load(f, &[]).unwrap());
    let u = body.velocities(f, load.as_ref());
    body.at_receiver(&u).norm()
}

/// Frequency of the largest of `values` over `freqs`.
fn argmax(freqs: &[f64], values: &[f64]) -> f64 {
    let i = (0..values.len())
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap();
    freqs[i]
}

#[test]
fn the_tube_s_air_pairs_with_the_skin_as_a_quarter_wave_resonator_would() {
    // The soundbox is a tube closed by the skin and open at the back. Its air resonates near
    // f_t = c / 4(L + 0.6133 a) (the equal-area radius, the unflanged end correction), and,
    // seen from the skin, the air column's reactance j ρc tan k(L+δ) is a stiffness between
    // f_t and 2 f_t and a mass between 2 f_t and 3 f_t. So the air adds a resonance near f_t
    // that the body in vacuo lacks (the membrane-cavity pair of measured erhus), pushes the
    // skin mode just above f_t up, and pulls those between 2 f_t and 3 f_t down.
    let body = body();
    let model = ErhuModel::paper(MeshSize::Coarse);
    let d = model.dimensions;
    let a_eq = (1.5 * 3f64.sqrt() * d.hex_radius().powi(2) / PI).sqrt();
    let c = body.air.sound_speed;
    let f_t = c / (4.0 * (d.box_depth + 0.6133 * a_eq));
    let freqs: Vec<f64> = (0..=24)
        .map(|i| f_t * (0.85 + 0.25 * i as f64 / 24.0))
        .collect();
    let in_air: Vec<f64> = freqs.iter().map(|&f| receiver(body, f, true)).collect();
    let vacuo: Vec<f64> = freqs.iter().map(|&f| receiver(body, f, false)).collect();
    let peak = argmax(&freqs, &in_air);
    let i = freqs.iter().position(|&f| f == peak).unwrap();
    let gain = 20.0 * (in_air[i] / vacuo[i]).log10();
    println!(
        "f_t = {f_t:.0} Hz: the air's peak at {peak:.0} Hz, {gain:.1} dB above the body in vacuo"
    );
    // The compliant skin closing the tube lowers its resonance below the rigid-end value.
    assert!((peak / f_t - 1.0).abs() < 0.1, "{peak} vs {f_t}");
    assert!(gain > 6.0, "{gain} dB");

    let skin = skin_modes(body);
    for &m in &skin {
        let f0 = body.omega[m] / TAU;
        let band = f0 / f_t;
        if !(1.1..1.9).contains(&band) && !(2.1..2.9).contains(&band) {
            continue;
        }
        let freqs: Vec<f64> = (0..=24)
            .map(|i| f0 * (0.94 + 0.12 * i as f64 / 24.0))
            .collect();
        let f_air = argmax(
            &freqs,
            &freqs
                .iter()
                .map(|&f| receiver(body, f, true))
                .collect::<Vec<_>>(),
        );
        let f_vac = argmax(
            &freqs,
            &freqs
                .iter()
                .map(|&f| receiver(body, f, false))
                .collect::<Vec<_>>(),
        );
        println!(
            "skin mode {m} ({band:.2} f_t): receiver peak {f_vac:.0} Hz in vacuo, {f_air:.0} Hz in air"
        );
        if band < 2.0 {
            assert!(f_air > f_vac, "mode {m} should rise: {f_vac} -> {f_air}");
        } else {
            assert!(f_air < f_vac, "mode {m} should fall: {f_vac} -> {f_air}");
        }
    }
}

/// `Σ (d·x)(r·x) jω / (ω_m² − ω² + 2jζω_m ω)` over the air-loaded modes and the in-vacuo
/// modes outside the band: the receiver velocity per newton at the bridge, as the engine
/// runs it.
fn modal_sum(body: &BodyInAir, air: &AirModes, f: f64) -> c64 {
    let w = TAU * f;
    let jw = c64::new(0.0, w);
    let term = |omega: f64, zeta: f64, d: f64, r: f64| {
        jw * (d * r) / c64::new(omega * omega - w * w, 2.0 * zeta * omega * w)
    };
    let mut h = c64::new(0.0, 0.0);
    for m in (0..air.below).chain(air.above..body.len()) {
        h += term(body.omega[m], body.zeta[m], body.drive[m], body.receiver[m]);
    }
    for m in &air.modes {
        h += term(m.omega, m.zeta(), m.at(&body.drive), m.at(&body.receiver));
    }
    h
}

/// [`modal_sum`] with what the band's modes in air hold of the static compliance, against
/// the same modes in vacuo, put back as a residual (the air does not act statically).
fn modal_receiver(body: &BodyInAir, air: &AirModes, f: f64) -> c64 {
    let mut residual: f64 = (air.below..air.above)
        .map(|m| body.drive[m] * body.receiver[m] / (body.omega[m] * body.omega[m]))
        .sum();
    for m in &air.modes {
        residual -= m.at(&body.drive) * m.at(&body.receiver) / (m.omega * m.omega);
    }
    modal_sum(body, air, f) + c64::new(0.0, TAU * f) * residual
}

/// The modal transfer `modal` against the exact one per third-octave band from 160 Hz to
/// 5 kHz, five frequencies a band, each band printed: the worst band's |dB|.
fn worst_band(exact: &dyn Fn(f64) -> f64, modal: &dyn Fn(f64) -> f64) -> f64 {
    let mut worst: f64 = 0.0;
    for band in 0..16 {
        let centre = 160.0 * 2f64.powf(band as f64 / 3.0);
        let (mut e, mut m) = (0.0, 0.0);
        for i in 0..5 {
            let f = centre * 2f64.powf((i as f64 - 2.0) / 15.0);
            e += exact(f).powi(2);
            m += modal(f).powi(2);
        }
        let db = 10.0 * (m / e).log10();
        println!("band {centre:.0} Hz: {db:+.2} dB");
        worst = worst.max(db.abs());
    }
    worst
}

/// The four strongest resonances of `air`'s modes at the receiver from 300 Hz to 3 kHz, each
/// peak found the same way (golden section, to 0.02% of its frequency) in the exact transfer
/// and in the modal one: `(exact peak, modal peak)` (Hz), printed.
fn strongest_peaks(
    body: &BodyInAir,
    air: &AirModes,
    exact: &dyn Fn(f64) -> f64,
    modal: &dyn Fn(f64) -> f64,
) -> Vec<(f64, f64)> {
    let mut strongest: Vec<(f64, f64)> = air
        .modes
        .iter()
        .filter(|m| (TAU * 300.0..TAU * 3000.0).contains(&m.omega))
        .map(|m| {
            let (d, r) = (m.at(&body.drive), m.at(&body.receiver));
            (m.omega / TAU, (d * r).abs() / (2.0 * m.zeta() * m.omega))
        })
        .collect();
    strongest.sort_by(|a, b| b.1.total_cmp(&a.1));
    strongest
        .iter()
        .take(4)
        .map(|&(f, _)| {
            let found = golden_max(exact, 0.96 * f, 1.04 * f, 2e-4 * f);
            let peak = golden_max(modal, 0.96 * f, 1.04 * f, 2e-4 * f);
            println!(
                "peak near {f:.0} Hz: coupled BEM {found:.1} Hz, modes {peak:.1} Hz ({:+.2}%)",
                100.0 * (peak / found - 1.0)
            );
            (found, peak)
        })
        .collect()
}

#[test]
fn real_modes_in_air_reproduce_the_coupled_transfer() {
    let body = body();
    let sweep = AirSweep::new(body, 120.0, 5600.0, 200, &mut |_, _| {}).unwrap();
    let air = air_modes(body, &sweep).unwrap();
    println!(
        "{} below, {} in the band (in vacuo {}), from {} above",
        air.below,
        air.modes.len(),
        air.above - air.below,
        air.above
    );
    for m in &air.modes {
        if m.air_share > 0.2 || m.omega < TAU * 1500.0 {
            println!(
                "  {:.1} Hz  ζ {:.4} + {:.4} radiation, air share {:.2}",
                m.omega / TAU,
                m.zeta_structure,
                m.zeta_radiation,
                m.air_share
            );
        }
    }
    // Third-octave bands from 160 Hz to 5 kHz, five frequencies each.
    let exact = |f: f64| receiver(body, f, true);
    let modal = |f: f64| modal_receiver(body, &air, f).norm();
    let worst = worst_band(&exact, &modal);
    // Measured within 0.9 dB, the worst at the tube's first two resonances, where the air's
    // load changes fastest with frequency and a real mode holds it at one frequency.
    assert!(worst < 2.0, "{worst} dB");

    // The strongest resonances at the receiver: the same peak, found the same way, in the
    // exact coupled transfer and in the modes.
    for (found, modal) in strongest_peaks(body, &air, &exact, &modal) {
        let err = modal / found - 1.0;
        assert!(err.abs() < 0.02, "{found} vs {modal}");
    }
}

#[test]
fn an_air_mesh_of_its_own_converges_on_the_same_transfer() {
    // The air on meshes of 10 mm and 6.7 mm, the structure's motion carried onto each: the
    // BEM's error is second order in h, so the 10 mm mesh's own error is about 1.8 times
    // their difference. Up to 2.5 kHz they agree within 0.41 dB (measured); above, the
    // skin's bending waves are short enough that the level near its resonances moves with
    // the mesh by several dB (and a 3.3 mm mesh moves again), so the structure's own, finer
    // grid stays the default of `erhu radiate`.
    let model = ErhuModel::paper(MeshSize::Coarse);
    let build = |size: f64| {
        BodyInAir::new(
            &model,
            8000.0,
            DampingPreset::Default,
            Air::default(),
            AirGrid::Own { size },
        )
        .unwrap()
    };
    let (coarse, fine) = (build(0.010), build(0.0067));
    println!("{} and {} unknowns", coarse.space.dofs(), fine.space.dofs());
    let mut worst: f64 = 0.0;
    for band in 0..13 {
        let centre = 160.0 * 2f64.powf(band as f64 / 3.0);
        // A band's energy from three frequencies across it: a single frequency at a sharp
        // dip would weigh a shift of the dip as a level error.
        let level = |b: &BodyInAir| {
            let energy: f64 = (-1..=1)
                .map(|i| {
                    let f = centre * 2f64.powf(i as f64 / 9.0);
                    let load = b.load(f, &[Vector3::new(0.0, 0.0, 1.0)]).unwrap();
                    let u = b.velocities(f, Some(&load));
                    let p: c64 = u
                        .iter()
                        .enumerate()
                        .map(|(m, u)| load.pressure[(0, m)] * u)
                        .sum();
                    p.norm_sqr()
                })
                .sum();
            10.0 * energy.log10()
        };
        let d = level(&coarse) - level(&fine);
        println!("band {centre:.0} Hz: 10 mm {d:+.2} dB against 6.7 mm");
        worst = worst.max(d.abs());
    }
    assert!(worst < 0.5, "{worst} dB");
}

#[test]
fn the_soundbox_s_air_resonates_as_an_open_hexagonal_tube() {
    // The skin and walls held still: the air's own first resonance is the tube's quarter
    // wave, c / 4(L + δ), δ = (0.6133 − 0.1168 (ka)²) a (Levine and Schwinger, the equal-area
    // radius for the hexagon), damped by the open back (Q near the plane-wave estimate π/(ka)²).
    use erhu::acoustics::resonance::{Contour, resonances};
    let model = ErhuModel::paper(MeshSize::Coarse);
    let d = model.dimensions;
    let air = Air::default();
    let a_eq = (1.5 * 3f64.sqrt() * d.hex_radius().powi(2) / PI).sqrt();
    let mut f_t = air.sound_speed / (4.0 * (d.box_depth + 0.6133 * a_eq));
    for _ in 0..4 {
        let ka = air.wavenumber(f_t) * a_eq;
        f_t = air.sound_speed / (4.0 * (d.box_depth + (0.6133 - 0.1168 * ka * ka) * a_eq));
    }
    let grid = erhu::model::air_surface::air_surface(&d, 0.008).unwrap();
    let space = erhu::acoustics::LinearSpace::new(grid);
    let contour = Contour {
        centre: c64::new(air.wavenumber(f_t), 0.3),
        radius: 2.0,
        nodes: 16,
        probes: 4,
    };
    let found = resonances(&space, &contour).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    let k = found[0].wavenumber;
    let f = k.re * air.sound_speed / TAU;
    let q = k.re / (2.0 * k.im);
    let estimate = PI / (k.re * a_eq).powi(2);
    println!(
        "the soundbox's air: {f:.1} Hz (tube formula {f_t:.1} Hz), Q = {q:.1} (estimate {estimate:.1})"
    );
    // Measured +0.6%, as the circular tube of the same area and length on a 14 mm mesh
    // (tests/radiation.rs); the hexagon's end correction differs from the circle's by a
    // few percent of δ, a few tenths of a percent of f.
    assert!((f / f_t - 1.0).abs() < 0.015, "{f} vs {f_t}");
    assert!(
        (q / estimate - 1.0).abs() < 0.25,
        "Q = {q} against {estimate}"
    );
}

/// The BEM's factorisations kept from one design to the next give the same load as fresh
/// ones, to the last bit (the same matrices, factorised once): a tighter skin on the same
/// box sweeps the air with the first design's factorisations, and a deeper box does not
/// take them.
#[test]
fn a_sweep_cache_is_reused_on_the_same_box_and_only_there() {
    use erhu::modal::air::SweepCache;
    use erhu::model::family::{Adjustments, Family};
    let body_of = |adj: Adjustments| {
        let model = adj.design().unwrap().model(MeshSize::Coarse).unwrap();
        BodyInAir::new(
            &model,
            3000.0,
            DampingPreset::Default,
            Air::default(),
            AirGrid::Structural,
        )
        .unwrap()
    };
    let erhu = Adjustments::none(Family::Erhu, false);
    let tight = body_of(Adjustments {
        skin_tension: 1.2,
        ..erhu
    });
    let sweep = |body: &BodyInAir, cache: &mut SweepCache| {
        AirSweep::new_unless(body, 200.0, 2000.0, 4, &mut |_, _| {}, &|| false, cache).unwrap()
    };
    let mut cache = SweepCache::default();
    sweep(&body_of(erhu), &mut cache);
    assert_eq!(cache.len(), 4, "the first design's factorisations are kept");
    let reused = sweep(&tight, &mut cache);
    assert_eq!(cache.len(), 4, "the same box needed new factorisations");
    assert_eq!(
        cache.hits(),
        4,
        "the same box's sweep did not take every kept one"
    );
    let fresh = sweep(&tight, &mut SweepCache::default());
    for (a, b) in reused.impedance.iter().zip(&fresh.impedance) {
        assert!(
            (0..a.nrows()).all(|r| (0..a.ncols()).all(|c| a[(r, c)] == b[(r, c)])),
            "the kept factorisations give another load"
        );
    }
    let deep = body_of(Adjustments {
        box_depth: 1.2,
        ..erhu
    });
    let deeper = sweep(&deep, &mut cache);
    let own = sweep(&deep, &mut SweepCache::default());
    assert_eq!(
        cache.len(),
        4,
        "the deeper box's factorisations replace the first box's"
    );
    assert_eq!(cache.hits(), 4, "the deeper box took a kept factorisation");
    let same = deeper
        .impedance
        .iter()
        .zip(&own.impedance)
        .all(|(a, b)| (0..a.nrows()).all(|r| (0..a.ncols()).all(|c| a[(r, c)] == b[(r, c)])));
    assert!(same, "a deeper box was swept with the first box's matrices");
}

/// The band's operator gives the air's load a direct assembly gives, between its points and
/// across the tube's resonance, with microphones. Its samples' tail holds the interpolant to
/// 1e-10 of `W` or less (measured 6e-12 at these frequencies), and a solve multiplies that
/// by the system's condition, up to 1e3 near a resonance of the air: 1e-7 (measured 2.3e-9
/// at the tube's 561 Hz, 7e-11 or less elsewhere), three decades under the BEM's own error.
#[test]
fn the_band_operator_gives_the_load_a_direct_assembly_gives() {
    use erhu::modal::air::SweepCache;
    let body = body();
    let mut cache = SweepCache::default();
    assert!(
        cache
            .prepare(&body.space, body.air, 5000.0, &|| false, &mut |_, _| {})
            .unwrap()
    );
    assert!(
        !cache
            .prepare(&body.space, body.air, 5000.0, &|| false, &mut |_, _| {})
            .unwrap(),
        "the held operator was assembled again"
    );
    let assemblies = cache.assemblies();
    assert!((8..=30).contains(&assemblies), "{assemblies} assemblies");
    let mics = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.7, 0.1, -0.7)];
    for f in [97.3, 561.0, 3210.0, 5000.0] {
        let direct = body.load(f, &mics).unwrap();
        let interpolated = body.load_from(&cache, f, &mics).unwrap();
        let relative = |a: &faer::Mat<c64>, b: &faer::Mat<c64>| (a - b).norm_l2() / a.norm_l2();
        let z = relative(&direct.impedance, &interpolated.impedance);
        let p = relative(&direct.pressure, &interpolated.pressure);
        println!("{f} Hz: load {z:.1e}, pressure {p:.1e}");
        assert!(z < 1e-7 && p < 1e-7, "{f} Hz: load {z:e}, pressure {p:e}");
    }
    assert!(body.load_from(&cache, 5100.0, &mics).is_err());
}

/// A reduction cancelled while the body's modes are found (the air's operator assembling
/// beside them) stops with `Cancelled` and leaves the cache whole: the next reduction on it
/// builds, and holds the operator of its box.
#[test]
fn a_reduction_cancelled_beside_its_operator_stops_and_leaves_the_cache_whole() {
    use erhu::modal::air::SweepCache;
    use erhu::modal::reduce::{ReduceError, ReduceOptions, reduce_unless};
    use std::cell::Cell;
    let model = ErhuModel::paper(MeshSize::Coarse);
    let opts = ReduceOptions {
        max_freq_hz: 6000.0,
        validation_freq_hz: 1000.0,
        ..Default::default()
    };
    let mut cache = SweepCache::default();
    let asked = Cell::new(0);
    let cancelled = || {
        asked.set(asked.get() + 1);
        asked.get() > 2
    };
    let result = reduce_unless(&model, &opts, &mut |_, _, _| {}, &cancelled, &mut cache);
    assert!(
        matches!(result, Err(ReduceError::Cancelled)),
        "{:?}",
        result.err()
    );
    // The operator's pass stops between its steps: none is held, or a whole one.
    let held = cache.assemblies();
    assert!(held == 0 || held >= 4, "{held} points held");
    let asset = reduce_unless(&model, &opts, &mut |_, _, _| {}, &|| false, &mut cache).unwrap();
    assert!(asset.air.is_some());
    assert!(cache.assemblies() >= 4);
}

#[test]
fn the_air_as_states_reproduces_the_coupled_transfer_and_the_static_compliance() {
    // The load fitted with the air's own resonances and run as states coupled to the modes
    // (`AirModel::States`, as the asset builds it: the sweep to 1.15 times the band's top):
    // no residual is put back, the structure's static compliance is the system's own.
    use erhu::modal::air::SweepCache;
    use erhu::modal::air_body::STATES_REACH;
    use erhu::modal::air_states::{air_resonances, air_states, poles_of};
    let body = body();
    let air = Air::default();
    let top = STATES_REACH * 5000.0;
    let mut cache = SweepCache::default();
    let sweep =
        AirSweep::new_unless(body, 80.0, top, 40, &mut |_, _| {}, &|| false, &mut cache).unwrap();
    let operator = cache.band_operator().unwrap();
    let resonances = air_resonances(operator, air.wavenumber(80.0)).unwrap();
    let states = air_states(body, &sweep, &resonances).unwrap();
    let poles = poles_of(&resonances, air.sound_speed);
    // The modes the asset keeps for the engine.
    let engine = states.for_the_engine();
    let modes = &engine;
    println!(
        "{} resonances, {} air coordinates on {} modes: {} modes to {:.0} Hz",
        poles.len(),
        states.load.coordinates.len(),
        states.coupled.len(),
        modes.modes.len(),
        top
    );
    assert_eq!(modes.below, 0);
    let modal = |f: f64| modal_sum(body, modes, f).norm();
    let exact = |f: f64| {
        let load = body.load_from(&cache, f, &[]).unwrap();
        body.at_receiver(&body.velocities(f, Some(&load))).norm()
    };

    // The static compliance, bridge to receiver: the structure's but for the static part of
    // the nearly pure air modes left out (`PURE_AIR`; measured 0.06%). Within 1%, 0.04 dB at
    // rest, far inside the bands' 2 dB; the fit's couplings enter the mass alone, so with
    // every mode kept it is the structure's to rounding, as `modal::foster`'s unit test
    // asserts.
    let statics: f64 = modes
        .modes
        .iter()
        .map(|m| m.at(&body.drive) * m.at(&body.receiver) / m.omega.powi(2))
        .sum();
    let structure: f64 = (0..modes.above)
        .map(|m| body.drive[m] * body.receiver[m] / body.omega[m].powi(2))
        .sum();
    println!(
        "static compliance against the structure's: {:.6}",
        statics / structure
    );
    assert!(
        (statics / structure - 1.0).abs() < 1e-2,
        "{statics} vs {structure}"
    );

    // The tube's first resonance pairs with the skin: its air-led partner is a mode of its
    // own, below the tube's resonance (measured 532 Hz, air share 0.75).
    let tube = poles[0].omega;
    let partner = modes
        .modes
        .iter()
        .filter(|m| m.omega < tube && m.omega > 0.8 * tube)
        .max_by(|a, b| a.air_share.total_cmp(&b.air_share))
        .unwrap();
    println!(
        "the tube at {:.1} Hz, its partner at {:.1} Hz with air share {:.2}",
        tube / TAU,
        partner.omega / TAU,
        partner.air_share
    );
    assert!(partner.air_share > 0.5, "{partner:?}");

    // Third-octave bands from 160 Hz to 5 kHz, five frequencies each, as the real modes'
    // test, within 2 dB (measured 0.35 dB at most, in the 1.28 kHz band; the tube-skin
    // pair's band 0.32 dB).
    let worst = worst_band(&exact, &modal);
    assert!(worst < 2.0, "{worst} dB");

    // The strongest resonances at the receiver: the same peak in the coupled transfer and
    // in the states, within 2% (measured 0.04% at most).
    for (found, states) in strongest_peaks(body, modes, &exact, &modal) {
        let err = states / found - 1.0;
        assert!(err.abs() < 0.02, "{found} vs {states}");
    }
}
