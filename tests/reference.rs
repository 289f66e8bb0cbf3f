//! The reference solver (the full coarse FEM, strings included, integrated by
//! Dormand-Prince 5(4)) against the run-time coupled engine on the same mesh, damping and
//! bow: the first 50 ms of the paper's bowed open outer string.
//!
//! Measure: the relative RMS difference `‖v_e - v_r‖₂ / ‖v_r‖₂` of the bow-point velocity
//! over the window, sample by sample. The engine's sample `i` is compared with the reference
//! at `t = (i + ½)/fs`: the trapezoidal rule starts a step force (the bow is applied at
//! t = 0) as a ramp over the first sample, `a_0 = 0`, which delays everything by half a
//! sample to first order. Without that alignment the pressing-force response differs by
//! `ω h / 2` (3% at 440 Hz, 48 kHz); with it, 0.26% (see `pressing_force_response_agrees`).
//!
//! Damping: the paper's `C = 1e-4 K`, the preset both models represent exactly (the default
//! loss factors are a modal damping, not a matrix). With it this bow (f_B 1.46 N, v_B
//! 0.7 m/s, θ 45°) gives one long stick (≈1.3 ms), then a slip oscillation that decays to
//! steady sliding within 20 ms in both models: the paper's damping, Q ≈ 3.6 at 440 Hz, is
//! too heavy for self-sustained stick-slip with these friction constants.

mod common;

use erhu::engine::bow::{BowInput, directions};
use erhu::engine::coupled::{Coupled, CoupledSample, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::fem::{Coupling, System, assemble};
use erhu::modal::analysis::Modes;
use erhu::modal::asset::ValidAsset;
use erhu::modal::dense::dense_modes_below;
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize, StringId};
use erhu::validation::reference::{Reference, ReferenceSample, ReferenceSettings};
use std::sync::OnceLock;

/// The paper's run (section 4.3): θ = 45°, f_B = 1.46 N, v_B = 0.70 m/s.
const PAPER_BOW: BowInput = BowInput {
    speed: 0.7,
    force: 1.46,
    angle: std::f64::consts::FRAC_PI_4,
};

/// The reference's spectral cut for the comparisons (Hz). Against 60 kHz the bowed 50 ms
/// differ by 0.42%; 24 kHz is 3.8% off 40 kHz (measured with `examples/reference.rs`).
const CUT_HZ: f64 = 40_000.0;

/// The reference's tolerances: 1e-8 and 1e-9 agree to 1e-4 on the bowed 50 ms (1e-6 is 1%
/// off: the slip transitions need the tighter control).
const RTOL: f64 = 1e-8;

struct Fixture {
    model: ErhuModel,
    system: System,
    modes: Modes,
    asset: ValidAsset,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let model = ErhuModel::paper(MeshSize::Coarse);
        let system = assemble(&model.mesh, Coupling::Eliminated).expect("assembly");
        let modes = dense_modes_below(&system, CUT_HZ).expect("dense modes");
        let opts = ReduceOptions {
            max_freq_hz: 20_000.0,
            validation_freq_hz: 1_000.0,
            air: None,
        };
        let asset = reduce(&model, &opts, &mut |_, _, _| {}).expect("reduction");
        Fixture {
            model,
            system,
            modes,
            asset,
        }
    })
}

fn reference(law: FrictionLaw, rtol: f64) -> Reference {
    let f = fixture();
    let settings = ReferenceSettings {
        bowed: StringId::Outer,
        damping: DampingPreset::Paper,
        max_freq_hz: CUT_HZ,
        rtol,
        atol: 0.1 * rtol,
    };
    Reference::from_modes(&f.model, &f.system, &f.modes, &settings, law).expect("reference")
}

fn engine(fs: f64, law: FrictionLaw) -> Coupled {
    let asset = &fixture().asset;
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Paper,
        sample_rate: fs,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    Coupled::new(asset, &settings, law).expect("coupled model")
}

/// The reference at the engine's sample times, half a sample early (see the module notes).
fn render_reference(r: &mut Reference, fs: f64, n: usize) -> Vec<ReferenceSample> {
    r.reset();
    (0..n)
        .map(|i| {
            r.advance_to((i as f64 + 0.5) / fs, PAPER_BOW)
                .expect("reference step");
            r.sample(PAPER_BOW)
        })
        .collect()
}

fn render_engine(fs: f64, law: FrictionLaw, n: usize) -> Vec<CoupledSample> {
    let mut e = engine(fs, law);
    (0..n).map(|_| e.step(PAPER_BOW)).collect()
}

fn along(v: [f64; 2]) -> f64 {
    let (a, _) = directions(PAPER_BOW.angle);
    a[0] * v[0] + a[1] * v[1]
}

/// `‖a - b‖₂ / ‖b‖₂`.
fn rel_rms(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n).sqrt()
}

/// First time (s) after `after` that the velocity along the bow drops below half the bow
/// speed: the first slip.
fn slip_onset(v: &[f64], fs: f64, after: f64) -> Option<f64> {
    (0..v.len())
        .map(|i| (i as f64 + 1.0) / fs)
        .zip(v)
        .find(|(t, v)| *t > after && **v < 0.5 * PAPER_BOW.speed)
        .map(|(t, _)| t)
}

/// The dense decomposition the reference uses finds the same modes as the project's
/// Lanczos solver (the asset's full-model modes below 1 kHz) to 1e-8, and its shapes
/// satisfy the eigen-equation: residual below 1e-6 through the audio band that matters
/// here (it grows for the high string modes, whose eigenvectors carry errors along the
/// stiff axial directions: up to a few 1e-3 below 40 kHz; 1e-7 or less below 2 kHz after six steps of inverse iteration).
#[test]
fn dense_modes_match_the_eigen_solver() {
    let f = fixture();
    let lanczos = &f.asset.full_modes;
    assert!(lanczos.len() > 15, "{} modes below 1 kHz", lanczos.len());
    for (i, fm) in lanczos.iter().enumerate() {
        let dense = f.modes.frequency_hz(i);
        assert!(
            common::rel(dense, fm.freq_hz) < 1e-8,
            "mode {i}: dense {dense} Hz, Lanczos {} Hz",
            fm.freq_hz
        );
    }
    let worst_below_2k = (0..f.modes.len())
        .filter(|&i| f.modes.frequency_hz(i) < 2_000.0)
        .map(|i| f.modes.residuals[i])
        .fold(0.0, f64::max);
    eprintln!(
        "{} modes below {CUT_HZ} Hz; worst residual {:.1e} below 2 kHz, {:.1e} overall",
        f.modes.len(),
        worst_below_2k,
        f.modes.max_residual()
    );
    assert!(worst_below_2k < 1e-6, "{worst_below_2k:e}");
}

/// The reference converges in its step tolerance: through the first stick and slip (3 ms)
/// the bow-point velocity at rtol 1e-7 and 1e-8 both agree with rtol 1e-10; the error
/// shrinks with the tolerance (measured 4.1e-4 and 1.3e-5, 30x per decade; asserted to fall
/// at least 3x per decade and to be under 1e-4 at the default 1e-8).
#[test]
fn reference_converges_in_its_tolerance() {
    let fs = 48_000.0;
    let n = (0.003 * fs) as usize;
    let law = FrictionLaw::default();
    let run = |rtol: f64| -> Vec<f64> {
        let mut r = reference(law, rtol);
        render_reference(&mut r, fs, n)
            .iter()
            .map(|s| s.along)
            .collect()
    };
    let fine = run(1e-10);
    let e7 = rel_rms(&run(1e-7), &fine);
    let e8 = rel_rms(&run(1e-8), &fine);
    eprintln!("reference, 3 ms bowed: rtol 1e-7 error {e7:.2e}, 1e-8 error {e8:.2e}");
    assert!(e8 < 1e-4 && e8 < e7 / 3.0, "{e7:e} {e8:e}");
}

/// The linear part on its own: friction made negligible (μ_s = 1e-3), the bow's pressing
/// force steps on at t = 0. Both bow-point velocity components over 2-50 ms (the first
/// 2 ms hold the step's broadband start, which no 48 kHz scheme resolves).
///
/// Measured: 0.26% at 48 kHz (y_S alone: 0.34% at 48, 0.26% at 96, 0.25% at 192 kHz). The
/// floor the engine tends to as its step shrinks, 0.25%, is the model difference (coarse FEM string vs the engine's
/// exact string modes, the body's 20 kHz truncation vs the reference's 40 kHz cut); the
/// 48 kHz trapezoidal step adds 0.1%. Tolerance: 0.5%, that budget rounded up.
#[test]
fn pressing_force_response_agrees() {
    let law = FrictionLaw {
        mu_s: 1e-3,
        mu_d: 0.0,
        v0: 0.01,
    };
    let fs = 48_000.0;
    let n = (0.05 * fs) as usize;
    let mut r = reference(law, RTOL);
    let rs = render_reference(&mut r, fs, n);
    let es = render_engine(fs, law, n);
    let skip = (0.002 * fs) as usize;
    let mut got = Vec::new();
    let mut want = Vec::new();
    for (e, r) in es.iter().zip(&rs).skip(skip) {
        got.extend(e.velocity);
        want.extend(r.velocity);
    }
    let d = rel_rms(&got, &want);
    eprintln!("pressing force only, 48 kHz, 2-50 ms: relative RMS difference {d:.4}");
    assert!(d < 5e-3, "{d}");
}

/// The 50 ms comparison, bowed, with the engine at 192 kHz.
///
/// Error budget (each measured separately, `examples/reference.rs`): the engine's own
/// discretisation at 192 kHz, taken as its difference from a 384 kHz run, 1.5% (the
/// stick/slip decisions make its convergence irregular, so no Richardson factor); the
/// reference's 40 kHz cut, its difference from a 60 kHz cut, 0.42%; its step tolerance,
/// 1e-4; the model floor of the linear comparison above, 0.25%. Sum 2.2%: tolerance 2.5%.
/// Measured: 1.9%.
#[test]
fn bowed_open_string_first_50_ms_agree_at_192_khz() {
    let fs = 192_000.0;
    let n = (0.05 * fs) as usize;
    let law = FrictionLaw::default();
    let mut r = reference(law, RTOL);
    let rs = render_reference(&mut r, fs, n);
    let st = r.stats;
    eprintln!(
        "reference: {} modes, {} steps ({} rejected), h {:.1e}..{:.1e} s, mean {:.1e} s",
        r.modes(),
        st.accepted,
        st.rejected,
        st.h_min,
        st.h_max,
        st.mean_step(0.05)
    );
    let es = render_engine(fs, law, n);
    let want: Vec<f64> = rs.iter().map(|s| s.along).collect();
    let got: Vec<f64> = es.iter().map(|s| along(s.velocity)).collect();
    let d = rel_rms(&got, &want);
    let onset = (slip_onset(&got, fs, 3e-4), slip_onset(&want, fs, 3e-4));
    eprintln!("bowed, 192 kHz, 50 ms: relative RMS difference {d:.4}; first slip {onset:?} s");
    assert!(d < 0.025, "{d}");
    let (e, r) = (onset.0.unwrap(), onset.1.unwrap());
    assert!((e - r).abs() <= 2.0 / fs, "first slip {e} s vs {r} s");
}

/// At 48 kHz a trapezoidal contact (θ = ½) chatters while sticking: with the stick branch's
/// stiff damper (`μ_s f_B / v0`, 117 N s/m, on a bow point of admittance ~1 m/s per N per
/// sample) it has an undamped `(-1)ⁿ` mode, so its friction force alternates ±0.26 N about
/// the right value (the reference's force is smooth); the θ-method contact leaves ±0.02 N.
/// What must agree is the force's two-sample mean, asserted here to 0.05 N (4% of the 1.17 N
/// limit μ_s f_B; measured 0.02 N) over the stick's first millisecond.
#[test]
fn engine_stick_force_agrees_on_average_at_48_khz() {
    let fs = 48_000.0;
    let n = (0.001 * fs) as usize;
    let law = FrictionLaw::default();
    let mut r = reference(law, RTOL);
    // The reference on the engine's own sample times here: the force is compared with
    // the engine's force at its sample, not delayed.
    r.reset();
    let rs: Vec<f64> = (0..n)
        .map(|i| {
            r.advance_to((i as f64 + 1.0) / fs, PAPER_BOW).unwrap();
            r.sample(PAPER_BOW).friction
        })
        .collect();
    let es: Vec<f64> = render_engine(fs, law, n)
        .iter()
        .map(|s| s.friction)
        .collect();
    let start = (2e-4 * fs) as usize;
    let mut worst_mean: f64 = 0.0;
    let mut chatter: f64 = 0.0;
    for i in start..n - 1 {
        let mean_e = 0.5 * (es[i] + es[i + 1]);
        let mean_r = 0.5 * (rs[i] + rs[i + 1]);
        worst_mean = worst_mean.max((mean_e - mean_r).abs());
        chatter = chatter.max((es[i] - es[i + 1]).abs() * 0.5);
    }
    eprintln!(
        "48 kHz stick: two-sample-mean force off by {worst_mean:.3} N at worst; engine alternation ±{chatter:.3} N"
    );
    assert!(worst_mean < 0.05, "{worst_mean}");
}

/// The chatter is seeded by the bow's abrupt onset: the first sample takes the bow point
/// from rest to the bow speed, an acceleration of ~2 v_B / h that the stuck contact then
/// keeps alternating. With the bow speed ramped from 0 over 0.5 ms (the same per-sample
/// input to both models) the engine's stick force is smooth, and its first slip at 48 kHz
/// comes 0.041 ms (two samples) before the reference's, against 0.23 ms for a trapezoidal
/// contact after an abrupt onset.
///
/// Budget: one sample for the engine's quantisation of the slip instant, and the remaining
/// stick-force excess (0.02 N at the release, measured) over the force's growth rate there
/// (0.75 N/ms): 0.027 ms, 1.3 samples. Tolerance 2.5 samples. (The 50 ms relative RMS
/// difference, 0.22, follows from the shifted release and is printed, not asserted.)
#[test]
fn with_a_smooth_bow_onset_the_first_slip_agrees_at_48_khz() {
    let fs = 48_000.0;
    let n = (0.05 * fs) as usize;
    let ramp = 5e-4;
    let bow_at = |i: usize| BowInput {
        speed: PAPER_BOW.speed * ((i as f64 + 1.0) / (ramp * fs)).min(1.0),
        ..PAPER_BOW
    };
    let law = FrictionLaw::default();
    let mut r = reference(law, RTOL);
    r.reset();
    let want: Vec<f64> = (0..n)
        .map(|i| {
            r.advance_to((i as f64 + 0.5) / fs, bow_at(i)).unwrap();
            r.sample(bow_at(i)).along
        })
        .collect();
    let mut e = engine(fs, law);
    let got: Vec<f64> = (0..n).map(|i| along(e.step(bow_at(i)).velocity)).collect();
    let (te, tr) = (
        slip_onset(&got, fs, ramp + 1e-4).unwrap(),
        slip_onset(&want, fs, ramp + 1e-4).unwrap(),
    );
    eprintln!(
        "48 kHz, 0.5 ms bow ramp: first slip {te} s vs reference {tr} s; 50 ms relative RMS difference {:.3}",
        rel_rms(&got, &want)
    );
    assert!((te - tr).abs() <= 2.5 / fs, "first slip {te} s vs {tr} s");
}

/// The first slip at 48 kHz within two samples of the reference: with the θ-method contact
/// (`friction::contact_theta`) it comes at 1.29 ms vs the reference's 1.33 ms, two samples
/// early, and the 50 ms relative RMS difference is 0.25. A trapezoidal contact slips at
/// 1.10 ms (11 samples early), because its stick-force chatter crosses μ_s f_B before the
/// force itself does, and its 50 ms relative RMS difference is 0.77.
#[test]
fn bowed_open_string_first_slip_agrees_at_48_khz() {
    let fs = 48_000.0;
    let n = (0.05 * fs) as usize;
    let law = FrictionLaw::default();
    let mut r = reference(law, RTOL);
    let rs = render_reference(&mut r, fs, n);
    let es = render_engine(fs, law, n);
    let want: Vec<f64> = rs.iter().map(|s| s.along).collect();
    let got: Vec<f64> = es.iter().map(|s| along(s.velocity)).collect();
    let d = rel_rms(&got, &want);
    let (e, r) = (
        slip_onset(&got, fs, 3e-4).unwrap(),
        slip_onset(&want, fs, 3e-4).unwrap(),
    );
    eprintln!("48 kHz: relative RMS difference {d:.4}; first slip {e} s vs {r} s");
    assert!((e - r).abs() <= 2.0 / fs, "first slip {e} s vs {r} s");
}

/// The chatter recurs at every capture, not only at the bow's onset: with the default
/// (light) damping the string keeps stick-slipping, and at 48 kHz, bow ramped in over
/// 0.5 ms, a trapezoidal contact's force carries a coherent Nyquist-rate component of up to
/// 0.21 N in the sticks after the first, median 0.047 N; the θ-method contact's stays below
/// 0.005 N. The reference's, sampled alike over its first twelve sticks: median 0.01 N (one
/// stick 0.12 N: the Helmholtz corners' genuine fast ripple). This checks the engine alone,
/// so it is cheap; it asserts the median below 0.03 N, three times the reference's.
#[test]
fn engine_stick_force_has_no_nyquist_chatter() {
    let fs = 48_000.0;
    let n = (0.05 * fs) as usize;
    let ramp = 5e-4;
    let asset = &fixture().asset;
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Default,
        sample_rate: fs,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    let mut e = Coupled::new(asset, &settings, FrictionLaw::default()).expect("coupled model");
    let out: Vec<CoupledSample> = (0..n)
        .map(|i| {
            e.step(BowInput {
                speed: PAPER_BOW.speed * ((i as f64 + 1.0) / (ramp * fs)).min(1.0),
                ..PAPER_BOW
            })
        })
        .collect();
    // Sticks: runs of samples with the bow-point velocity within 2 cm/s of the bow's.
    let mut sticks: Vec<Vec<f64>> = Vec::new();
    let mut run = Vec::new();
    for (i, s) in out.iter().enumerate() {
        if (i as f64) > ramp * fs && (along(s.velocity) - PAPER_BOW.speed).abs() < 0.02 {
            run.push(s.friction);
        } else if !run.is_empty() {
            sticks.push(std::mem::take(&mut run));
        }
    }
    // Coherent Nyquist-rate component of each stick's force (second differences, so a
    // slow trend does not count).
    let nyquist = |f: &[f64]| -> f64 {
        let d: Vec<f64> = (1..f.len() - 1)
            .map(|i| (f[i - 1] - 2.0 * f[i] + f[i + 1]) / 4.0 * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        (d.iter().sum::<f64>() / d.len() as f64).abs()
    };
    let amps: Vec<f64> = sticks
        .iter()
        .filter(|s| s.len() > 8)
        .skip(1)
        .map(|s| nyquist(&s[1..s.len() - 1]))
        .collect();
    eprintln!("Nyquist-rate stick force per stick (N): {amps:.3?}");
    assert!(amps.len() > 10, "{} sticks", amps.len());
    let mut sorted = amps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    assert!(
        median < 0.03,
        "median Nyquist-rate stick force {median:.3} N"
    );
}
