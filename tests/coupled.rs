//! The run-time coupled model (Craig-Bampton strings on the reduced body) against the full
//! FEM, and bowed.

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::modal::asset::ModalAsset;
use erhu::modal::report::DampingPreset;
use erhu::model::StringId;
use faer::{Mat, Side};

fn open_model(asset: &ModalAsset, fs: f64) -> Coupled {
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Default,
        sample_rate: fs,
    };
    Coupled::new(asset, &settings, FrictionLaw::default())
}

fn dense_eigen_hz(m: &[Vec<f64>], k: &[Vec<f64>]) -> Vec<f64> {
    let n = m.len();
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m[i][j]);
    let km = Mat::<f64>::from_fn(n, n, |i, j| k[i][j]);
    let l = mm.llt(Side::Lower).expect("mass positive definite");
    let mut li = Mat::<f64>::zeros(n, n);
    faer::linalg::triangular_inverse::invert_lower_triangular(li.as_mut(), l.L(), faer::Par::Seq);
    let c = &li * &km * li.transpose();
    let mut ev = c.self_adjoint_eigenvalues(Side::Lower).unwrap();
    ev.sort_by(f64::total_cmp);
    ev.into_iter()
        .map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU)
        .collect()
}

/// DESIGN.md's check that the substructuring is right: for open strings, the run-time
/// coupled system's string-dominated eigenfrequencies below 5 kHz agree with the full FEM's
/// (`erhu modes`, stored in the asset). The issue asks for 0.3%; the worst of the 93 modes
/// is 1e-4, so 1e-3 is asserted: ten times the measured error, and still tight enough to
/// fail if an axis goes missing (without the twist the torsional modes were 0.3% off).
#[test]
fn runtime_coupling_reproduces_the_full_fem_string_modes() {
    let asset = ModalAsset::embedded();
    let model = open_model(&asset, 48_000.0);
    let (m, k) = model.dense_system();
    let runtime = dense_eigen_hz(&m, &k);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for fm in asset
        .full_modes
        .iter()
        .filter(|f| f.string_share[0] + f.string_share[1] > 0.9)
    {
        let nearest = runtime
            .iter()
            .map(|f| (f / fm.freq_hz - 1.0).abs())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(nearest);
        checked += 1;
        assert!(
            nearest < 1e-3,
            "full-FEM mode {:.3} Hz: nearest run-time mode off by {:.3}%",
            fm.freq_hz,
            100.0 * nearest
        );
    }
    assert!(checked > 40, "only {checked} string modes checked");
    eprintln!("{checked} string modes, worst relative difference {worst:.2e}");
}

#[test]
fn bowed_coupled_string_reaches_stick_slip_at_the_bow_speed() {
    let asset = ModalAsset::embedded();
    let mut model = open_model(&asset, 48_000.0);
    let bow = BowInput {
        speed: 0.7,
        force: 1.46,
        angle: 45f64.to_radians(),
    };
    let n = 48_000 / 5;
    let mut stick_vel = Vec::new();
    let mut receiver = Vec::new();
    for i in 0..n {
        let o = model.step(bow);
        assert!(o.velocity.iter().all(|v| v.is_finite()) && o.receiver_velocity.is_finite());
        if i > n / 2 {
            if o.relative_velocity.abs() < 0.01 {
                let (along, _) = erhu::engine::bow::directions(bow.angle);
                stick_vel.push(along[0] * o.velocity[0] + along[1] * o.velocity[1]);
            }
            receiver.push(o.receiver_velocity);
        }
    }
    assert!(
        stick_vel.len() > n / 4,
        "too little sticking: {}",
        stick_vel.len()
    );
    for v in &stick_vel {
        assert!((v - 0.7).abs() <= 0.01, "sticking at {v}");
    }
    let rms = (receiver.iter().map(|v| v * v).sum::<f64>() / receiver.len() as f64).sqrt();
    assert!(rms > 1e-5 && rms < 10.0, "receiver rms {rms}");
}
