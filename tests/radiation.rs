//! The thin-obstacle BEM (eqs. 2-4) against closed forms: a pulsating thin spherical shell
//! (the exterior monopole and the air inside it), an oscillating rigid disk (both faces, its
//! added mass and dipole radiation), an open tube's quarter-wave resonance with the unflanged
//! end correction, and the reciprocity of the discrete transfer. The shell also at a complex
//! frequency, as a decaying mode drives the air.

mod common;

use common::golden_max;
use erhu::acoustics::{Air, BandOperator, DecayingRadiation, LinearSpace, Radiation, shapes};
use faer::c64;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};

fn j() -> c64 {
    c64::new(0.0, 1.0)
}

/// The pulsating thin shell of radius `a`, velocity 1 m/s outward on both faces: the
/// potential outside (an outgoing monopole) and inside (the standing wave `j0(kr)`).
struct PulsatingShell {
    a: f64,
    k: f64,
}

impl PulsatingShell {
    fn outside(&self, r: f64) -> c64 {
        let (a, k) = (self.a, self.k);
        // φ = A e^{-jkr}/r with ∂φ/∂r = 1 at r = a.
        let amp = -(j() * (k * a)).exp() * (a * a) / (c64::new(1.0, 0.0) + j() * (k * a));
        amp * (-j() * (k * r)).exp() / r
    }

    fn inside(&self, r: f64) -> c64 {
        let (a, k) = (self.a, self.k);
        let x = k * a;
        let j0_prime = (x * x.cos() - x.sin()) / (x * x);
        let b = 1.0 / (k * j0_prime);
        let kr = k * r;
        let j0 = if kr < 1e-8 { 1.0 } else { kr.sin() / kr };
        c64::new(b * j0, 0.0)
    }
}

struct SphereRun {
    h: f64,
    outside: f64,
    inside: f64,
    impedance: f64,
    resistance: f64,
}

fn sphere_run(level: usize, shell: &PulsatingShell, air: Air, f: f64) -> SphereRun {
    let space = LinearSpace::new(shapes::sphere(shell.a, level).unwrap());
    let bem = Radiation::new(&space, air, f).unwrap();
    let jump = bem
        .jump_for_normal_velocity(|_, _| c64::new(1.0, 0.0))
        .unwrap();
    let far = Vector3::new(0.3, 0.5, 0.8).normalize();
    let omega = 2.0 * PI * f;
    let p = |phi: c64| phi * c64::new(0.0, -omega * air.density);
    let rel = |got: c64, want: c64| (got - want).norm() / want.norm();
    let outside = rel(bem.pressure(&jump, far).unwrap(), p(shell.outside(1.0)));
    let inside = rel(
        bem.pressure(&jump, far * 0.3 * shell.a).unwrap(),
        p(shell.inside(0.3 * shell.a)),
    );
    // The load on the shell per unit velocity: Z = −F/v, F = jωρ ∫ μ dS.
    let z = -bem.integrate(&jump, |_, _| 1.0) * c64::new(0.0, omega * air.density);
    let mu = shell.outside(shell.a) - shell.inside(shell.a);
    let z_exact = -(mu * (4.0 * PI * shell.a * shell.a)) * c64::new(0.0, omega * air.density);
    let ka = shell.k * shell.a;
    let r_exact = air.impedance() * 4.0 * PI * shell.a * shell.a * ka * ka / (1.0 + ka * ka);
    SphereRun {
        h: space.grid().mesh_size(),
        outside,
        inside,
        impedance: rel(z, z_exact),
        resistance: (z.re - r_exact).abs() / r_exact,
    }
}

#[test]
fn a_pulsating_shell_radiates_a_monopole_and_rings_its_air_inside_converging() {
    let air = Air::default();
    let a = 0.1;
    // ka = 1: well clear of the air inside's first resonance (ka = 4.49).
    let k = 1.0 / a;
    let f = k * air.sound_speed / (2.0 * PI);
    let shell = PulsatingShell { a, k };
    let runs: Vec<SphereRun> = (2..=4).map(|l| sphere_run(l, &shell, air, f)).collect();
    for r in &runs {
        println!(
            "h = {:.4} m: outside {:.2e}, inside {:.2e}, load {:.2e}, resistance {:.2e}",
            r.h, r.outside, r.inside, r.impedance, r.resistance
        );
    }
    let finest = runs.last().unwrap();
    // The facets cut the sphere short by O(h²): 0.13% of its area at level 4, and the
    // solution's error is of that order (measured 0.04-0.17%).
    for e in [
        finest.outside,
        finest.inside,
        finest.impedance,
        finest.resistance,
    ] {
        assert!(e < 3e-3, "{e}");
    }
    // Second order: each halving of h cuts the error by about four.
    for w in runs.windows(2) {
        let rate = (w[0].outside / w[1].outside).log2() / (w[0].h / w[1].h).log2();
        println!("rate {rate:.2}");
        assert!(rate > 1.5, "convergence rate {rate}");
    }
}

/// The load `Z = −F/U` on a rigid disk of radius `a` moving broadside at `U` in free air.
#[test]
fn a_decaying_pulsating_shell_radiates_the_monopole_continued_to_its_complex_frequency() {
    // A shell breathing as `e^{st}`, `s = jω − σ`: the field is the monopole's with `k`
    // complex, `φ = −e^{jka} a² e^{−jkr} / ((1 + jka) r)`, growing outward as `e^{Im k r}`.
    // On the same mesh the real frequency's error is the facets' (level 3: 0.37%, measured);
    // the complex one adds the band's interpolation of an entire function, far smaller
    // (measured 0.35% in all), so it is held to twice the real one and to 1%.
    let air = Air::default();
    let a = 0.1;
    let k = c64::new(1.0 / a, 0.4);
    let space = LinearSpace::new(shapes::sphere(a, 3).unwrap());
    let operator = BandOperator::new(&space, [0.0, 1.4 / a], &|| false, &mut |_, _| {}).unwrap();
    let bem = DecayingRadiation::new(&space, air, k, &operator, None).unwrap();
    let jump = bem
        .jump_for_normal_velocity(|_, _| c64::new(1.0, 0.0))
        .unwrap();
    let outside = |r: f64| -> c64 {
        let amp = -(j() * k * a).exp() * (a * a) / (c64::new(1.0, 0.0) + j() * k * a);
        amp * (-j() * k * r).exp() / r
    };
    let omega = k * air.sound_speed;
    let far = Vector3::new(0.3, 0.5, 0.8).normalize();
    let real = sphere_run(
        3,
        &PulsatingShell { a, k: k.re },
        air,
        k.re * air.sound_speed / TAU,
    );
    for r in [0.2, 1.0, 3.0] {
        let want = outside(r) * (-j() * omega * air.density);
        let got = bem.pressure(&jump, far * r).unwrap();
        let error = (got - want).norm() / want.norm();
        println!(
            "r = {r} m: {error:.2e} (real frequency: {:.2e})",
            real.outside
        );
        assert!(
            error < 1e-2 && error < 2.0 * real.outside.max(1e-3),
            "r = {r}: {got} against {want} ({error:e})"
        );
    }
    // The field grows outward: at 3 m it is `e^{2 Im k}` above the field at 1 m times 1/3.
    let growth =
        (bem.pressure(&jump, far * 3.0).unwrap() / bem.pressure(&jump, far).unwrap()).norm();
    assert!(
        (growth * 3.0 / (2.0 * k.im).exp() - 1.0).abs() < 1e-2,
        "{growth}"
    );
    // A growing mode, a wavenumber far outside the operator's band, no number: refused.
    for k in [
        c64::new(1.0 / a, -0.1),
        c64::new(10.0 / a, 0.0),
        c64::new(f64::NAN, 0.0),
    ] {
        assert!(
            DecayingRadiation::new(&space, air, k, &operator, None).is_err(),
            "{k}"
        );
    }
}

fn disk_load(a: f64, rings: usize, air: Air, f: f64) -> c64 {
    let space = LinearSpace::new(shapes::disk(a, rings).unwrap());
    let bem = Radiation::new(&space, air, f).unwrap();
    let jump = bem
        .jump_for_normal_velocity(|_, _| c64::new(1.0, 0.0))
        .unwrap();
    -bem.force_along(&jump, Vector3::z())
}

#[test]
fn an_oscillating_disk_carries_its_added_mass_and_radiates_as_a_dipole() {
    // A thin obstacle in the paper's sense: both faces, the potential jumping across it and
    // vanishing at its rim like √(a − r). At low ka its load is the potential-flow added
    // mass 8ρa³/3 (Lamb) plus the dipole's radiation resistance (16/27π) ρc k⁴a⁶.
    let air = Air::default();
    let a = 0.05;
    let ka = 0.1;
    let f = ka / a * air.sound_speed / (2.0 * PI);
    let omega = 2.0 * PI * f;
    let mass = 8.0 / 3.0 * air.density * a.powi(3);
    let k = ka / a;
    let resistance = 16.0 / (27.0 * PI) * air.impedance() * k.powi(4) * a.powi(6);
    let mut masses = Vec::new();
    let mut errors = Vec::new();
    for rings in [6, 12, 24] {
        let z = disk_load(a, rings, air, f);
        let m_err = (z.im / omega - mass).abs() / mass;
        let r_err = (z.re - resistance).abs() / resistance;
        println!("{rings} rings: added mass {m_err:.2e}, resistance {r_err:.2e}");
        masses.push(z.im / omega);
        errors.push((m_err, r_err));
    }
    // The jump's √ edge is what linear elements miss: the error is first order in h, halving
    // with each halving of h (measured 6.2%, 2.9%, 1.3%), and twice as large in the resistance,
    // which goes as the square of the dipole moment.
    for w in errors.windows(2) {
        assert!(w[1].0 < 0.6 * w[0].0 && w[1].1 < 0.6 * w[0].1, "{errors:?}");
    }
    let (m_err, r_err) = *errors.last().unwrap();
    assert!(m_err < 0.015, "added mass off by {m_err}");
    assert!(r_err < 0.03, "resistance off by {r_err}");
    // Richardson's extrapolation at first order removes the edge's error; what is left is the
    // next order of the edge (h^{3/2}) and the closed forms' own (ka)² terms: measured 0.27%.
    let extrapolated = 2.0 * masses[2] - masses[1];
    let x_err = (extrapolated - mass).abs() / mass;
    println!("extrapolated added mass {x_err:.2e}");
    assert!(x_err < 5e-3, "extrapolated added mass off by {x_err}");
}

/// `|Z|` seen by a piston closing a thin tube at one end, the other end open.
fn tube_load(space: &LinearSpace, air: Air, f: f64) -> f64 {
    let bem = Radiation::new(space, air, f).unwrap();
    // Only the closed end moves (its normal is +z, the walls' is radial).
    let piston =
        |_: Vector3<f64>, n: Vector3<f64>| c64::new(if n.z > 0.5 { 1.0 } else { 0.0 }, 0.0);
    let jump = bem.jump_for_normal_velocity(piston).unwrap();
    let force = bem.integrate(&jump, |_, n| if n.z > 0.5 { n.z } else { 0.0 });
    (force * (2.0 * PI * f * air.density)).norm()
}

#[test]
fn a_tube_closed_by_a_piston_resonates_a_quarter_wave_with_the_unflanged_end_correction() {
    // The erhu's air in its simplest form: 13 cm of 4 cm radius, closed at one end, open at
    // the other. Levine & Schwinger (1948): an unflanged thin-walled pipe's end correction is
    // δ = 0.6133a at low ka, falling as 0.6133 − 0.1168 (ka)² below ka = 0.5 (Davies et al.'s
    // fit), so f₁ = c / 4(L + δ) with δ at f₁'s own ka.
    let air = Air::default();
    let (a, length) = (0.04, 0.13);
    let mut f = air.sound_speed / (4.0 * (length + 0.6133 * a));
    for _ in 0..4 {
        let ka = air.wavenumber(f) * a;
        f = air.sound_speed / (4.0 * (length + (0.6133 - 0.1168 * ka * ka) * a));
    }
    let mut errors = Vec::new();
    for (rings, along) in [(3, 10), (5, 16)] {
        let space = LinearSpace::new(shapes::closed_tube(a, length, rings, along).unwrap());
        // The frequency of the largest |Z|, to 0.2 Hz.
        let found = golden_max(&|g| tube_load(&space, air, g), 0.8 * f, 1.2 * f, 0.2);
        let err = found / f - 1.0;
        println!(
            "{rings} rings, {along} along (h = {:.1} mm): peak at {found:.1} Hz, expected {f:.1} Hz ({:+.2}%)",
            space.grid().mesh_size() * 1e3,
            err * 100.0
        );
        errors.push(err.abs());
    }
    // Measured +1.0% at h = 23 mm and +0.6% at 14 mm: converging on the closed form, which is
    // itself a fit good to a few tenths of a percent, and the peak of |Z| sits slightly off
    // the resonance by the radiation resistance.
    assert!(errors[1] < errors[0], "{errors:?}");
    assert!(errors[1] < 0.01, "{errors:?}");
}

#[test]
fn the_transfer_from_a_source_to_a_receiver_past_an_obstacle_is_reciprocal() {
    // A rigid open tube scatters a point source's field; swapping source and receiver gives
    // the same scattered potential. The Galerkin matrix is symmetric by construction, and the
    // source's normal derivative and the receiver's row use one quadrature, so the discrete
    // transfer is reciprocal to rounding, not just to the discretisation error.
    let air = Air::default();
    let space = LinearSpace::new(shapes::closed_tube(0.04, 0.13, 3, 10).unwrap());
    let bem = Radiation::new(&space, air, 900.0).unwrap();
    let s = Vector3::new(0.1, 0.05, 0.3);
    let r = Vector3::new(-0.02, 0.01, -0.06);
    let forward = bem
        .potential(&bem.jump_scattering_point_source(s).unwrap(), r)
        .unwrap();
    let backward = bem
        .potential(&bem.jump_scattering_point_source(r).unwrap(), s)
        .unwrap();
    let rel = (forward - backward).norm() / forward.norm();
    println!("scattered {forward} vs {backward}: {rel:.1e}");
    assert!(forward.norm() > 1e-3, "the tube must scatter: {forward}");
    assert!(rel < 1e-10, "{rel}");
}

#[test]
fn the_air_inside_a_closed_shell_resonates_at_its_neumann_modes() {
    // A closed thin shell traps the air inside: W(k) is singular where the inside has a mode
    // with no normal velocity at the wall, for a sphere where j_l'(ka) = 0. The first is
    // l = 1 (three-fold) at ka = 2.081576; the faceted sphere splits and shifts it by O(h²).
    use erhu::acoustics::resonance::{Contour, resonances};
    let a = 0.1;
    let exact = 2.081_576 / a;
    let mut errors = Vec::new();
    for level in [2, 3] {
        let space = LinearSpace::new(shapes::sphere(a, level).unwrap());
        let contour = Contour {
            centre: c64::new(exact, 0.0),
            radius: 3.0,
            nodes: 16,
            probes: 8,
        };
        let found = resonances(&space, &contour).unwrap();
        for r in &found {
            println!(
                "level {level}: ka = {:.5} {:+.2e}j (residual {:.1e})",
                r.wavenumber.re * a,
                r.wavenumber.im * a,
                r.residual
            );
        }
        assert_eq!(found.len(), 3, "{found:?}");
        let worst = found
            .iter()
            .map(|r| (r.wavenumber.re / exact - 1.0).abs())
            .fold(0.0, f64::max);
        // The inside radiates nothing through a closed shell: the resonances are real, but for
        // the discretisation's own loss (measured 1.4e-6 of Re k at level 2; the open tube's
        // radiation damping below is 0.024).
        assert!(
            found.iter().all(|r| r.wavenumber.im.abs() < 1e-4 * exact),
            "{found:?}"
        );
        assert!(found.iter().all(|r| r.residual < 1e-8), "{found:?}");
        errors.push(worst);
    }
    println!("errors {errors:?}");
    // Second order: a halving of h cuts the error by about four.
    assert!(
        errors[1] < 0.01 && errors[1] < 0.35 * errors[0],
        "{errors:?}"
    );
}

#[test]
fn a_band_s_operator_finds_the_open_tube_s_resonance_as_the_assembly_does() {
    // The same contour, `W` interpolated from a band's operator at each node instead of
    // assembled there: the resonance and its normalisation within the interpolant's error
    // off the axis (COMPLEX_REACH's bound, 1e-6 of W), which a simple pole moves by about
    // as much relative to its distance from the nodes.
    use erhu::acoustics::BandOperator;
    use erhu::acoustics::resonance::{Contour, resonances, resonances_in_band};
    let air = Air::default();
    let space = LinearSpace::new(shapes::closed_tube(0.04, 0.13, 5, 16).unwrap());
    let k = air.wavenumber(558.0);
    let contour = Contour {
        centre: c64::new(k, 0.3),
        radius: 2.0,
        nodes: 16,
        probes: 4,
    };
    let direct = resonances(&space, &contour).unwrap();
    let op = BandOperator::new(&space, [0.0, 2.0 * k], &|| false, &mut |_, _| {}).unwrap();
    let band = resonances_in_band(&op, &contour).unwrap();
    assert_eq!((direct.len(), band.len()), (1, 1), "{direct:?} {band:?}");
    let (d, b) = (&direct[0], &band[0]);
    let moved = (d.wavenumber - b.wavenumber).norm() / d.wavenumber.norm();
    let normalised = (d.normalisation - b.normalisation).norm() / d.normalisation.norm();
    println!(
        "the band's resonance off the assembly's by {moved:.1e}, its normalisation by {normalised:.1e}"
    );
    assert!(
        moved < 1e-6 && normalised < 1e-4,
        "{moved:e} {normalised:e}"
    );
    // A contour the operator does not reach is refused, not extrapolated.
    let far = Contour {
        centre: c64::new(k, 0.0),
        radius: 0.9 * k,
        ..contour
    };
    assert!(resonances_in_band(&op, &far).is_err());
}

#[test]
fn an_open_tube_s_first_resonance_is_damped_by_what_its_open_end_radiates() {
    // The rigid tube closed at one end: its quarter-wave mode at c / 4(L + δ), with
    // Im k > 0 (e^{jωt}: the mode decays) from the open end's radiation.
    use erhu::acoustics::resonance::{Contour, resonances};
    let air = Air::default();
    let (a, length) = (0.04, 0.13);
    let space = LinearSpace::new(shapes::closed_tube(a, length, 5, 16).unwrap());
    let k_expected = air.wavenumber(558.0);
    let contour = Contour {
        centre: c64::new(k_expected, 0.3),
        radius: 2.0,
        nodes: 16,
        probes: 4,
    };
    let found = resonances(&space, &contour).unwrap();
    for r in &found {
        let f = r.wavenumber.re * air.sound_speed / TAU;
        println!(
            "tube: {f:.1} Hz, Q = {:.1} (residual {:.1e})",
            r.wavenumber.re / (2.0 * r.wavenumber.im),
            r.residual
        );
    }
    assert_eq!(found.len(), 1, "{found:?}");
    let r = &found[0];
    let f = r.wavenumber.re * air.sound_speed / TAU;
    // The driven piston's impedance peaks at 561.3 Hz on this mesh (the test above).
    assert!((f / 558.0 - 1.0).abs() < 0.01, "{f} Hz");
    // The plane-wave estimate: an unflanged end's radiation resistance is ρc S (ka)²/4, and a
    // quarter-wave pipe's Q is π / (4 Re z) = π / (ka)², 18.6 at ka = 0.41 (measured 20.7).
    // Within 25%: the estimate leaves out what the end's near field stores and the walls'
    // outer faces.
    assert!(r.wavenumber.im > 0.0, "{r:?}");
    let q = r.wavenumber.re / (2.0 * r.wavenumber.im);
    let ka = r.wavenumber.re * a;
    let estimate = PI / (ka * ka);
    assert!(
        (q / estimate - 1.0).abs() < 0.25,
        "Q = {q} against {estimate}"
    );

    // Near the resonance the piston's jump is the pole's part plus a smooth rest: the pole
    // carries most of it at the peak (measured 98%), and what is left changes little across
    // three half-widths (2.3%) while the whole changes by 314%. A wrong normalisation of the
    // pole would leave its error in the rest, changing as fast as the whole.
    let piston =
        |_: Vector3<f64>, n: Vector3<f64>| c64::new(if n.z > 0.5 { 1.0 } else { 0.0 }, 0.0);
    let norm = |v: &[c64]| v.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
    let solve = |k: f64| {
        let bem = Radiation::new(&space, air, k * air.sound_speed / TAU).unwrap();
        let jump = bem.jump_for_normal_velocity(piston).unwrap().0;
        // The right-hand side the jump answers: b = W μ.
        let w = erhu::acoustics::hypersingular::assemble(&space, k);
        let mu = faer::Mat::<c64>::from_fn(jump.len(), 1, |i, _| jump[i]);
        let wm = &w * &mu;
        let b: Vec<c64> = (0..jump.len()).map(|i| wm[(i, 0)]).collect();
        let pole = r.pole_part(c64::new(k, 0.0), &b);
        let rest: Vec<c64> = jump.iter().zip(&pole).map(|(j, p)| j - p).collect();
        (jump, rest)
    };
    let (k0, half_width) = (r.wavenumber.re, r.wavenumber.im);
    let (j0, rest0) = solve(k0);
    let (j1, rest1) = solve(k0 + 3.0 * half_width);
    let diff = |a: &[c64], b: &[c64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).norm_sqr())
            .sum::<f64>()
            .sqrt()
    };
    let share = norm(&rest0) / norm(&j0);
    let rest_change = diff(&rest0, &rest1) / norm(&rest0);
    let whole_change = diff(&j0, &j1) / norm(&j1);
    println!(
        "at the peak the rest is {share:.3} of the jump; across 3 half-widths the rest changes {rest_change:.3}, the whole {whole_change:.3}"
    );
    assert!(share < 0.1, "{share}");
    assert!(
        rest_change < 0.05 * whole_change,
        "{rest_change} vs {whole_change}"
    );
}
