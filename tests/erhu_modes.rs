//! The assembled erhu: sizes, probe points, open-string pitch, skin modes, and the two
//! coupling routes of eq. 13 against each other.

mod common;

use common::rel;
use erhu::fem::Coupling;
use erhu::modal::preset::DampingPreset;
use erhu::modal::report::{solve_full, tabulate};
use erhu::model::{ErhuModel, MeshSize, Part, StringId};
use nalgebra::Vector3;

#[test]
fn paper_mesh_has_the_papers_size() {
    let m = ErhuModel::paper(MeshSize::Paper);
    // Paper: 579 beam elements / 578 nodes, 2,050 shell elements / 2,103 nodes. Within 5%.
    assert!(
        rel(m.mesh.beams.len() as f64, 579.0) < 0.05,
        "{} beams",
        m.mesh.beams.len()
    );
    assert!(rel(m.mesh.beam_node_count() as f64, 578.0) < 0.05);
    assert!(
        rel(m.mesh.shells.len() as f64, 2050.0) < 0.05,
        "{} shells",
        m.mesh.shells.len()
    );
    assert!(rel(m.mesh.shell_node_count() as f64, 2103.0) < 0.05);
}

#[test]
fn probe_points_sit_where_the_paper_puts_them() {
    for size in [MeshSize::Paper, MeshSize::Coarse] {
        let m = ErhuModel::paper(size);
        // Fig. 9: bowing point (0.00352, 0.04740, 0.00264) on the outer string. The geometry
        // is chosen to pass it; 0.2 mm is a tenth of the string spacing's uncertainty.
        let bow = m.mesh.position(m.string(StringId::Outer).bow);
        assert!(
            (bow - Vector3::new(0.00352, 0.04740, 0.00264)).norm() < 2e-4,
            "{bow:?}"
        );
        // Receiving point (0.02356, -0.00844, 0): the nearest skin node, within one skin
        // element (3.7 mm on the paper mesh, 9 mm on the coarse one).
        let rp = m.mesh.position(m.receiving_point);
        let h = if size == MeshSize::Paper {
            3.7e-3
        } else {
            9e-3
        };
        assert!(
            (rp - Vector3::new(0.02356, -0.00844, 0.0)).norm() < h,
            "{rp:?}"
        );
        for s in StringId::BOTH {
            assert!(rel(m.string(s).length, 0.387) < 1e-9);
        }
    }
}

#[test]
fn open_strings_sound_d4_and_a4() {
    let model = ErhuModel::paper(MeshSize::Paper);
    let (_, modes) = solve_full(&model, Coupling::Eliminated, 480.0, &mut |_, _| {}).unwrap();
    // The solver's default tolerance (see `EigenOptions::tolerance` for why not tighter).
    assert!(
        modes.max_residual() < 1e-7,
        "residual {:e}",
        modes.max_residual()
    );
    for (s, pitch) in [(StringId::Inner, 293.66), (StringId::Outer, 440.0)] {
        let part = s.part().index();
        let mut f: Vec<f64> = (0..modes.len())
            .filter(|&i| modes.kinetic[i][part] > 0.9)
            .map(|i| modes.frequency_hz(i))
            .filter(|&f| rel(f, pitch) < 0.05)
            .collect();
        f.sort_by(f64::total_cmp);
        assert_eq!(
            f.len(),
            2,
            "{s:?}: two planes of the fundamental, got {f:?}"
        );
        // The plane along the skin barely loads the bridge: within 0.1% (1.7 cents) of the
        // ideal string. The plane pressing the bridge into the skin is lowered by the body's
        // compliance: within 1% but measurably below.
        assert!(rel(f[1], pitch) < 1e-3, "{s:?}: {f:?}");
        assert!(f[0] < f[1] && rel(f[0], pitch) < 1e-2, "{s:?}: {f:?}");
    }
}

#[test]
fn skin_modes_are_reported_with_their_energy_shares() {
    let model = ErhuModel::paper(MeshSize::Coarse);
    let (_, modes) = solve_full(&model, Coupling::Eliminated, 3000.0, &mut |_, _| {}).unwrap();
    let rows = tabulate(&modes, &DampingPreset::Default.damping());
    for r in &rows {
        let sum: f64 = r.fractions.values().sum();
        assert!((sum - 1.0).abs() < 1e-9);
        assert_eq!(r.fractions.len(), Part::ALL.len());
    }
    let skin: Vec<f64> = rows
        .iter()
        .filter(|r| r.dominant == "skin")
        .map(|r| r.freq_hz)
        .collect();
    eprintln!("skin-dominated modes below 3 kHz (coarse): {skin:.1?}");
    assert!(!skin.is_empty());
    // A clamped hexagon of the skin under T_H alone would start near 440 Hz (the circle of
    // equal area); the strings pin the bridge through their axial stiffness, so the first
    // skin-dominated mode must lie above that and below 3 kHz.
    assert!(skin[0] > 440.0 && skin[0] < 3000.0, "{skin:?}");
    // A mode whose strain energy lies in one part gets that part's loss factor: ζ = η/2.
    for (i, r) in rows.iter().enumerate() {
        let p = Part::ALL
            .iter()
            .position(|p| p.name() == r.dominant)
            .unwrap();
        if modes.strain[i][p] > 0.99 {
            let eta = match r.dominant.as_str() {
                "inner_string" | "outer_string" => 4e-4,
                "skin" => 0.04,
                "nut" => 0.05,
                _ => 0.01,
            };
            // The other 1% of strain energy may sit in a part up to 100x lossier.
            assert!(rel(r.damping_ratio, eta / 2.0) < 1.0, "{r:?}");
            assert!(
                r.damping_ratio >= 0.99 * eta / 2.0 * modes.strain[i][p],
                "{r:?}"
            );
        }
    }
}

#[test]
fn lagrange_multipliers_and_elimination_give_the_same_modes() {
    // Eq. 13 solved both ways: Lagrange multipliers with a sparse LU, and the constraints
    // eliminated with an LDLᵀ. They are one problem, so the eigenvalues agree to the
    // solver's accuracy (residuals 1e-10); 1e-6 relative is asserted, far above that and far below any
    // difference a formulation error would make.
    let model = ErhuModel::paper(MeshSize::Coarse);
    let (sys_e, elim) = solve_full(&model, Coupling::Eliminated, 3000.0, &mut |_, _| {}).unwrap();
    let (sys_l, lagr) = solve_full(&model, Coupling::Lagrange, 3000.0, &mut |_, _| {}).unwrap();
    assert!(sys_l.dofs.n_total() > sys_e.dofs.n_total());
    assert_eq!(elim.len(), lagr.len(), "mode counts differ");
    for i in 0..elim.len() {
        let (a, b) = (elim.eigenvalues[i], lagr.eigenvalues[i]);
        assert!(rel(b, a) < 1e-6, "mode {i}: {a} vs {b}");
        // The energy shares are properties of the mode, independent of the route.
        for p in 0..Part::ALL.len() {
            assert!(
                (elim.kinetic[i][p] - lagr.kinetic[i][p]).abs() < 1e-4
                    || rel(a, elim.eigenvalues[i.saturating_sub(1)]) < 1e-4
            );
        }
    }
}
