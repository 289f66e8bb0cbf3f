//! The reduced asset: the embedded one is current and sound; files round-trip; damaged or
//! foreign files fail with an error that says what is wrong; and the reduced body reproduces
//! the full body's dynamic compliance at its interface.

mod common;

use common::rel;
use erhu::fem::{Coupling, assemble};
use erhu::modal::air_body::AirOptions;
use erhu::modal::asset::{AssetError, FORMAT_VERSION, ModalAsset, ValidAsset};
use erhu::modal::reduce::{ReduceOptions, body_mesh, reduce};
use erhu::modal::shift_invert::{LdltShiftInvert, ShiftInvert};
use erhu::model::{Dimensions, ErhuModel, Materials, MeshSize, StringId};
use faer::{Mat, Par};
use std::sync::OnceLock;

fn coarse_asset() -> &'static ValidAsset {
    static ASSET: OnceLock<ValidAsset> = OnceLock::new();
    ASSET.get_or_init(|| {
        let model = ErhuModel::paper(MeshSize::Coarse);
        let opts = ReduceOptions {
            max_freq_hz: 20_000.0,
            validation_freq_hz: 3_000.0,
            air: Some(AirOptions::default()),
        };
        reduce(&model, &opts, &mut |_, _, _| {}).expect("reduction")
    })
}

#[test]
fn embedded_asset_is_current() {
    let a = ModalAsset::embedded();
    assert_eq!(a.format_version, FORMAT_VERSION);
    assert_eq!(a.mesh, MeshSize::Paper);
    assert!(a.air.is_some(), "the shipped asset holds the body in air");
    // A change of the default instrument must come with a regenerated asset
    // (`erhu reduce --mesh paper --out assets/erhu-paper.asset`).
    assert_eq!(
        a.dimensions,
        Dimensions::default(),
        "assets/erhu-paper.asset is stale"
    );
    assert_eq!(
        a.materials,
        Materials::paper(),
        "assets/erhu-paper.asset is stale"
    );
    assert_eq!(a.max_freq_hz, 20_000.0);
    assert!(
        a.body.omega.len() > 300,
        "{} body modes",
        a.body.omega.len()
    );
    for s in &a.strings {
        assert!(rel(s.length, 0.387) < 1e-9);
    }
    // The validation modes hold both open strings' fundamentals.
    for (i, pitch) in [(0, 293.66), (1, 440.0)] {
        assert!(
            a.full_modes
                .iter()
                .any(|m| m.string_share[i] > 0.9 && rel(m.freq_hz, pitch) < 0.01),
            "no open-string mode near {pitch} Hz"
        );
    }
}

#[test]
fn round_trip_is_exact() {
    let a = coarse_asset();
    let b = ModalAsset::from_bytes(&a.to_bytes()).unwrap();
    assert!(*a == b, "the asset changed in a write/read round trip");
}

#[test]
fn damaged_files_are_rejected_with_the_reason() {
    let bytes = coarse_asset().to_bytes();
    let header_end = bytes.iter().position(|&b| b == b'\n').unwrap();

    let mut flipped = bytes.clone();
    let mid = header_end + (bytes.len() - header_end) / 2;
    flipped[mid] ^= 0x20;
    assert!(matches!(
        ModalAsset::from_bytes(&flipped),
        Err(AssetError::Checksum { .. })
    ));

    let truncated = &bytes[..bytes.len() - 100];
    assert!(matches!(
        ModalAsset::from_bytes(truncated),
        Err(AssetError::Truncated { .. })
    ));

    assert!(matches!(
        ModalAsset::from_bytes(b"RIFF....WAVEfmt "),
        Err(AssetError::NotAnAsset)
    ));
    assert!(matches!(
        ModalAsset::from_bytes(b""),
        Err(AssetError::NotAnAsset)
    ));

    let text = String::from_utf8(bytes.clone()).unwrap();
    let future = text.replacen(
        &format!("ERHU-MODAL-ASSET {FORMAT_VERSION} "),
        "ERHU-MODAL-ASSET 99 ",
        1,
    );
    let err = ModalAsset::from_bytes(future.as_bytes()).unwrap_err();
    assert!(matches!(err, AssetError::Version { found: 99 }));
    assert!(err.to_string().contains("version 99"));
}

/// Re-wraps a payload with a correct header, so the payload checks themselves are reached.
fn rewrap(payload: &str) -> Vec<u8> {
    let fnv = payload.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    });
    let mut out = format!(
        "ERHU-MODAL-ASSET {FORMAT_VERSION} {} {fnv:016x}\n",
        payload.len()
    )
    .into_bytes();
    out.extend_from_slice(payload.as_bytes());
    out
}

#[test]
fn well_formed_but_wrong_payloads_are_rejected() {
    assert!(matches!(
        ModalAsset::from_bytes(&rewrap("{\"not\": \"an asset\"}")),
        Err(AssetError::Payload(_))
    ));
    let mut a = coarse_asset().clone().into_inner();
    a.body.points[0].shapes.pop();
    let payload = serde_json::to_string(&a).unwrap();
    let err = ModalAsset::from_bytes(&rewrap(&payload)).unwrap_err();
    assert!(matches!(err, AssetError::Inconsistent(_)), "{err}");
    let mut a = coarse_asset().clone().into_inner();
    a.body.omega[3] = -1.0;
    let err = ModalAsset::from_bytes(&rewrap(&serde_json::to_string(&a).unwrap())).unwrap_err();
    assert!(matches!(err, AssetError::Inconsistent(_)), "{err}");
    // JSON has no NaN: a non-finite value written by another tool arrives as `null`.
    a.body.omega[3] = f64::NAN;
    let err = ModalAsset::from_bytes(&rewrap(&serde_json::to_string(&a).unwrap())).unwrap_err();
    assert!(matches!(err, AssetError::Payload(_)), "{err}");
}

#[test]
fn save_is_atomic_and_load_reads_it_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("coarse.asset");
    coarse_asset().save(&path).unwrap();
    assert!(!path.with_extension("partial").exists());
    assert!(ModalAsset::load(&path).unwrap() == *coarse_asset());
    let missing = dir.path().join("missing.asset");
    assert!(matches!(ModalAsset::load(&missing), Err(AssetError::Io(_))));
}

/// The reduction's purpose: at the bridge, the modal sum `Σ φφᵀ / (ω_i² - ω²)` plus the
/// residual flexibility must equal the full body's receptance `(K - ω² M)⁻¹`. At 650 Hz,
/// with modes kept to 20 kHz and the static residual added, the truncation error is of order
/// (0.65/20)² of the residual part: 0.1% is a generous bound that still catches a wrong
/// normalisation, a missing point or a sign slip.
#[test]
fn reduced_body_reproduces_the_full_receptance_at_the_bridge() {
    let model = ErhuModel::paper(MeshSize::Coarse);
    let asset = coarse_asset();
    let system = assemble(&body_mesh(&model), Coupling::Eliminated).unwrap();
    let omega = std::f64::consts::TAU * 650.0;
    let nearest = asset
        .body
        .omega
        .iter()
        .map(|w| (w / omega - 1.0).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest > 0.02,
        "650 Hz is too close to a body resonance for a clean check"
    );

    let mut op = LdltShiftInvert::new(&system.stiffness, &system.mass, Par::Seq).unwrap();
    op.factor(omega * omega).unwrap();
    let node = model.string(StringId::Outer).bridge;
    let p = asset.point("outer_bridge").unwrap();
    let d = 6 * asset.body.points.len();
    for k in 0..3 {
        let eq = system.dofs.equation(node, k).unwrap();
        let mut x = Mat::<f64>::zeros(system.dofs.n_total(), 1);
        x[(eq, 0)] = 1.0;
        op.solve_in_place(x.as_mut());
        let direct = x[(eq, 0)];
        let modal: f64 = (0..asset.body.omega.len())
            .map(|i| {
                asset.body.points[p].shapes[i][k].powi(2)
                    / (asset.body.omega[i].powi(2) - omega * omega)
            })
            .sum::<f64>()
            + asset.body.residual_flexibility[(6 * p + k) * d + 6 * p + k];
        assert!(
            rel(modal, direct) < 1e-3,
            "DOF {k}: modal {modal:e} vs direct {direct:e}"
        );
    }
}
