//! Beam element against closed-form solutions.
//!
//! Tolerances: cubic Hermite bending converges as h⁴ in frequency and linear axial/torsion
//! elements as h²; with the meshes used here the discretisation error is below 1e-4 for
//! every checked mode, so 0.1% (string) and 0.5% (cantilever) leave a margin of ten or more
//! without hiding a wrong term (a missing geometric stiffness or a wrong mass term shifts
//! frequencies by whole percent).

mod common;

use common::{modes, rel};
use erhu::fem::meshgen::{NodePool, beam_line};
use erhu::fem::{BeamSection, Coupling, Mesh, Support};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The paper's outer (A4) string, table 1.
fn outer_string() -> BeamSection {
    BeamSection {
        area: PI * (0.13e-3f64).powi(2),
        i_y: 2.243e-16,
        i_z: 2.243e-16,
        i_p: 4.486e-16,
        tension: 51.50,
        youngs_modulus: 200e9,
        poisson_ratio: 0.35,
        density: 8363.0,
    }
}

const LENGTH: f64 = 0.387;

fn string_mesh(elements: usize, section: BeamSection) -> Mesh {
    let mut mesh = Mesh::default();
    let part = mesh.part("string");
    let sec = mesh.add_beam_section(section);
    let mut pool = NodePool::default();
    // Along global x so the pinned supports can hold exactly the twist (global θx); the
    // cantilever test below is oblique and exercises the element transforms.
    let dir = Vector3::x();
    let nodes = beam_line(
        &mut mesh,
        &mut pool,
        Vector3::zeros(),
        dir * LENGTH,
        elements,
        sec,
        Vector3::z(),
        part,
    );
    // Pinned ends: translations and the twist held, bending rotations free.
    for &n in [nodes[0], *nodes.last().unwrap()].iter() {
        mesh.supports.push(Support::dofs(n, &[0, 1, 2, 3]));
    }
    mesh
}

/// Classifies a mode of the oblique string by where its motion lies.
fn kind(system: &erhu::fem::System, m: &erhu::modal::analysis::Modes, i: usize) -> &'static str {
    let dir = Vector3::x();
    let mut axial = 0.0;
    let mut trans = 0.0;
    let mut twist = 0.0;
    for node in 0..system.dofs.node_count() {
        let get = |k| {
            system
                .dofs
                .equation(node, k)
                .map_or(0.0, |e| m.shapes[(e, i)])
        };
        let u = Vector3::new(get(0), get(1), get(2));
        let r = Vector3::new(get(3), get(4), get(5));
        let ua = u.dot(&dir);
        axial += ua * ua;
        trans += (u - dir * ua).norm_squared();
        twist += r.dot(&dir).powi(2) * 1e-8; // weighted so a pure twist still wins
    }
    if twist > axial + trans {
        "torsion"
    } else if axial > trans {
        "axial"
    } else {
        "transverse"
    }
}

#[test]
fn tensioned_string_with_stiffness_matches_the_closed_form() {
    let s = outer_string();
    let mesh = string_mesh(120, s);
    let (system, m) = modes(&mesh, Coupling::Eliminated, 7000.0);
    assert!(m.max_residual() < 1e-8, "residual {}", m.max_residual());

    let mu = s.linear_density();
    let f0 = (s.tension / mu).sqrt() / (2.0 * LENGTH);
    let b = PI * PI * s.youngs_modulus * s.i_z / (s.tension * LENGTH * LENGTH);
    let transverse: Vec<f64> = (0..m.len())
        .filter(|&i| kind(&system, &m, i) == "transverse")
        .map(|i| m.frequency_hz(i))
        .collect();
    // Two planes per harmonic.
    for n in 1..=10 {
        let want = n as f64 * f0 * (1.0 + b * (n * n) as f64).sqrt();
        for plane in 0..2 {
            let got = transverse[2 * (n - 1) + plane];
            assert!(rel(got, want) < 1e-3, "harmonic {n}: {got} Hz vs {want} Hz");
        }
    }
    // First harmonic is the A4 the paper tunes to.
    assert!(rel(transverse[0], 440.0) < 2e-3, "f1 = {}", transverse[0]);

    let axial: Vec<f64> = (0..m.len())
        .filter(|&i| kind(&system, &m, i) == "axial")
        .map(|i| m.frequency_hz(i))
        .collect();
    let c_axial = (s.youngs_modulus / s.density).sqrt();
    assert!(!axial.is_empty());
    assert!(
        rel(axial[0], c_axial / (2.0 * LENGTH)) < 1e-3,
        "axial {}",
        axial[0]
    );

    let torsion: Vec<f64> = (0..m.len())
        .filter(|&i| kind(&system, &m, i) == "torsion")
        .map(|i| m.frequency_hz(i))
        .collect();
    let c_torsion = (s.shear_modulus() / s.density).sqrt();
    assert!(!torsion.is_empty(), "no torsional mode below 7 kHz");
    assert!(
        rel(torsion[0], c_torsion / (2.0 * LENGTH)) < 1e-3,
        "torsion {}",
        torsion[0]
    );
}

#[test]
fn cantilever_bending_matches_euler_bernoulli() {
    // The erhu's neck section (table 1), 0.6 m, clamped at one end, no tension.
    let s = BeamSection {
        area: PI * 10.5e-3 * 7.5e-3,
        i_y: 6.819e-9,
        i_z: 3.479e-9,
        i_p: 9.741e-9,
        tension: 0.0,
        youngs_modulus: 12.4e9,
        poisson_ratio: 0.35,
        density: 1050.0,
    };
    let len = 0.6;
    let mut mesh = Mesh::default();
    let part = mesh.part("neck");
    let sec = mesh.add_beam_section(s);
    let mut pool = NodePool::default();
    // Oblique axis; `up` ⟂ axis fixes the local y axis.
    let axis = Vector3::new(0.3, 1.0, 0.2).normalize();
    let up = Vector3::z().cross(&axis).normalize();
    let nodes = beam_line(
        &mut mesh,
        &mut pool,
        Vector3::zeros(),
        axis * len,
        40,
        sec,
        up,
        part,
    );
    mesh.supports.push(Support::clamped(nodes[0]));
    let (_system, m) = modes(&mesh, Coupling::Eliminated, 2000.0);
    let beta_l = [1.875_104_068_7, 4.694_091_132_9, 7.854_757_438_2];
    for (inertia, label) in [(s.i_z, "soft plane"), (s.i_y, "stiff plane")] {
        for bl in beta_l {
            let want = bl * bl / (2.0 * PI * len * len)
                * (s.youngs_modulus * inertia / (s.density * s.area)).sqrt();
            let best = m
                .frequencies_hz()
                .into_iter()
                .map(|f| rel(f, want))
                .fold(f64::INFINITY, f64::min);
            assert!(best < 5e-3, "{label} mode βL={bl}: nearest error {best}");
        }
    }
}

/// A pad (the noise suppressor's element) from the string at 0.3 of its length to a
/// clamped point, against first-order perturbation theory: a spring k and a mass m at a
/// point x of a mode φ (mass-normalised: φ(x)² = 2 sin²(nπx/L) / (μL)) change ω² by
/// (k - ω² m) φ(x)². Its spring acts along z only, so the y plane's modes do not move (its
/// mass moves both planes alike). The
/// spring and the mass are chosen to move ω² by about 1%, where the theory's neglected
/// second-order term is about 1% of the shift: within 3% of the predicted shift.
#[test]
fn a_pad_on_a_string_moves_its_modes_by_perturbation_theory() {
    let s = outer_string();
    let mu = s.linear_density();
    let at = 0.3;
    let elements = 120;
    for (k, mass) in [(5.0, 0.0), (0.0, 1e-6)] {
        let mut mesh = string_mesh(elements, s);
        let part = mesh.part("pad");
        let node = (at * elements as f64).round() as usize;
        let ground = mesh.add_node(Vector3::new(at * LENGTH, 0.0, -0.005));
        mesh.supports.push(Support::clamped(ground));
        mesh.pads.push(erhu::fem::PadElement {
            nodes: [node, ground],
            stiffness: [0.0, 0.0, k],
            // Half on each node: twice the mass wanted at the string.
            mass: 2.0 * mass,
            part,
        });
        let (system, m) = modes(&mesh, Coupling::Eliminated, 2500.0);
        let (_, bare) = modes(&string_mesh(elements, s), Coupling::Eliminated, 2500.0);
        let transverse = |sys: &erhu::fem::System, m: &erhu::modal::analysis::Modes| {
            (0..m.len())
                .filter(|&i| kind(sys, m, i) == "transverse")
                .map(|i| m.frequency_hz(i))
                .collect::<Vec<f64>>()
        };
        let padded = transverse(&system, &m);
        let bare_system =
            erhu::fem::assemble(&string_mesh(elements, s), Coupling::Eliminated).unwrap();
        let plain = transverse(&bare_system, &bare);
        for n in 1..=4 {
            let f0 = plain[2 * (n - 1)];
            let w0 = std::f64::consts::TAU * f0;
            let phi2 = 2.0 * (n as f64 * PI * at).sin().powi(2) / (mu * LENGTH);
            let want = (w0 * w0 + (k - w0 * w0 * mass) * phi2).sqrt() / std::f64::consts::TAU;
            // The spring moves the z plane and leaves the y plane; the mass moves both.
            let pair = [padded[2 * (n - 1)], padded[2 * (n - 1) + 1]];
            let (still, moved) = if (pair[0] - f0).abs() < (pair[1] - f0).abs() {
                (pair[0], pair[1])
            } else {
                (pair[1], pair[0])
            };
            eprintln!("k {k}, m {mass}: harmonic {n} {f0:.3} -> {moved:.3} Hz (theory {want:.3})");
            let close = |f: f64| ((f - f0) / (want - f0) - 1.0).abs() < 0.03;
            if mass == 0.0 {
                assert!(rel(still, f0) < 1e-9, "the y plane moved: {still} vs {f0}");
            } else {
                assert!(
                    close(still),
                    "harmonic {n}, y plane: {still} Hz, theory {want} Hz"
                );
            }
            assert!(
                close(moved),
                "harmonic {n}: shift {} Hz, theory {} Hz",
                moved - f0,
                want - f0
            );
        }
    }
}
