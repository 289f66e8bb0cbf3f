//! The run-time coupled model (Craig-Bampton strings on the reduced body) against the full
//! FEM, and bowed.

mod common;

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Body, Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::engine::instrument::CONTROL_INTERVAL;
use erhu::modal::asset::{ModalAsset, ValidAsset};
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

/// The paper's run (section 4.3): θ = 45°, f_B = 1.46 N, v_B = 0.70 m/s.
const PAPER_BOW: BowInput = BowInput {
    speed: 0.7,
    force: 1.46,
    angle: std::f64::consts::FRAC_PI_4,
};

fn open_model(asset: &ValidAsset, fs: f64) -> Coupled {
    open_model_to(asset, fs, f64::INFINITY)
}

fn open_model_to(asset: &ValidAsset, fs: f64, body_max_hz: f64) -> Coupled {
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Default,
        sample_rate: fs,
        body_max_hz,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    Coupled::new(asset, &settings, FrictionLaw::default()).expect("coupled model")
}

fn dense_eigen_hz(m: &[Vec<f64>], k: &[Vec<f64>]) -> Vec<f64> {
    common::dense_eigen(m, k).0
}

/// The check that the substructuring is right: for open strings, the run-time coupled
/// system's string-dominated eigenfrequencies below 5 kHz agree with the full FEM's (`erhu
/// modes`, stored in the asset). The worst of the 93 modes is 1e-4, so 1e-3 is asserted: ten
/// times the measured error, inside the 0.3% the model is held to, and tight enough to fail
/// if an axis goes missing (the torsional modes are 0.3% off without the twist).
#[test]
fn runtime_coupling_reproduces_the_full_fem_string_modes() {
    let asset = ModalAsset::embedded();
    string_modes_agree(&open_model(&asset, 48_000.0), &asset, 1e-3);
}

/// Stepping only the body modes below 10 kHz (221 of 421, for speed) keeps the string modes
/// below 5 kHz within 2e-4 of the full FEM (measured; 1e-3 asserted as above), although this
/// eigen-check leaves out the static compliance the time-stepper keeps for dropped modes.
#[test]
fn a_body_truncated_at_10_khz_still_matches_the_string_modes() {
    let asset = ModalAsset::embedded();
    let model = open_model_to(&asset, 48_000.0, 10_000.0);
    assert!(model.body_modes() < asset.body.omega.len() * 2 / 3);
    string_modes_agree(&model, &asset, 1e-3);
}

fn string_modes_agree(model: &Coupled, asset: &ValidAsset, tolerance: f64) {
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
            nearest < tolerance,
            "full-FEM mode {:.3} Hz: nearest run-time mode off by {:.3}%",
            fm.freq_hz,
            100.0 * nearest
        );
    }
    assert!(checked > 40, "only {checked} string modes checked");
    eprintln!("{checked} string modes, worst relative difference {worst:.2e}");
}

/// The paper's run on the coupled model settles into Helmholtz motion. Over the second
/// half of a one-second stroke (the attack's transient rings for a few tenths of a second
/// under the default damping) the contact slips once per period, and the bow-point velocity,
/// classed by the sign of its deviation from the mean (not by its distance from the bow
/// speed, see `common::levels`), sticks at the bow speed within the friction law's v0 (inside
/// which the contact sticks) and slips at Helmholtz's `-v_B (1 - β)/β` within 10%, as on
/// Kishi's string. It sticks for a little less than `1 - β` of the period: the strings'
/// bending stiffness disperses the corner, whose arrival then spreads over several samples
/// and lengthens the slip (measured 0.845 against 1 - β = 0.876). Asserted: within 0.05
/// below `1 - β` (the ideal string's ±0.025 for the band-limited corners, and as much again
/// for their dispersion), and never above it by more than the ideal string's 0.025.
#[test]
fn bowed_coupled_string_reaches_stick_slip_at_the_bow_speed() {
    let asset = ModalAsset::embedded();
    let mut model = open_model(&asset, 48_000.0);
    let bow = PAPER_BOW;
    let beta = asset.strings[1].paper_bow_distance / asset.strings[1].length;
    let (along, _) = erhu::engine::bow::directions(bow.angle);
    let n = 48_000;
    let (mut vel, mut receiver) = (Vec::new(), Vec::new());
    let (mut slips, mut was_slipping) = (0, false);
    for i in 0..n {
        let o = model.step(bow);
        assert!(o.velocity.iter().all(|v| v.is_finite()) && o.receiver_velocity.is_finite());
        if i >= n / 2 {
            vel.push(along[0] * o.velocity[0] + along[1] * o.velocity[1]);
            receiver.push(o.receiver_velocity);
            slips += usize::from(model.slipping() && !was_slipping);
        }
        was_slipping = model.slipping();
    }
    let periods = 0.5 * asset.strings[1].section.tension.sqrt()
        / asset.strings[1].section.linear_density().sqrt()
        / (2.0 * asset.strings[1].length);
    assert!(
        (slips as f64 / periods - 1.0).abs() < 0.02,
        "{slips} slips in {periods:.0} periods"
    );
    let l = common::levels(&vel);
    eprintln!("β {beta:.3}: {l:?}");
    assert!(
        (l.upper - bow.speed).abs() <= FrictionLaw::default().v0,
        "sticking at {} m/s, bow at {}",
        l.upper,
        bow.speed
    );
    let stick = 1.0 - beta;
    assert!(
        l.upper_fraction > stick - 0.05 && l.upper_fraction < stick + 0.025,
        "sticking for {} of the period, 1 - β = {stick}",
        l.upper_fraction
    );
    let theory = -bow.speed * (1.0 - beta) / beta;
    assert!(
        (l.lower / theory - 1.0).abs() < 0.1,
        "slipping at {} m/s, theory {theory}",
        l.lower
    );
    let rms = (receiver.iter().map(|v| v * v).sum::<f64>() / receiver.len() as f64).sqrt();
    assert!(rms > 1e-5 && rms < 10.0, "receiver rms {rms}");
}

/// Fig. 14: on the coupled model the bow-point trajectory in the y_S-z_S plane is two-
/// dimensional (the body makes the two planes differ), where Kishi's isotropic string stays
/// on a line. Measured as the ratio of the principal axes of the (y, z) scatter after the
/// attack: a line gives 0; the paper's run here gives 0.53. Asserted above 0.1, well clear
/// of a line's rounding-level value and of the ideal string's ring-down (< 0.01).
#[test]
fn paper_run_traces_a_two_dimensional_trajectory() {
    let asset = ModalAsset::embedded();
    let mut model = open_model(&asset, 48_000.0);
    let bow = PAPER_BOW;
    let (mut ys, mut zs) = (Vec::new(), Vec::new());
    for i in 0..(0.3 * 48_000.0) as usize {
        let o = model.step(bow);
        if i > (0.1 * 48_000.0) as usize {
            ys.push(o.displacement[0]);
            zs.push(o.displacement[1]);
        }
    }
    let n = ys.len() as f64;
    let (my, mz) = (ys.iter().sum::<f64>() / n, zs.iter().sum::<f64>() / n);
    let (mut syy, mut szz, mut syz) = (0.0, 0.0, 0.0);
    for (y, z) in ys.iter().zip(&zs) {
        syy += (y - my).powi(2) / n;
        szz += (z - mz).powi(2) / n;
        syz += (y - my) * (z - mz) / n;
    }
    let tr = syy + szz;
    let det = syy * szz - syz * syz;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    let (major, minor) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(0.0));
    let ratio = (minor / major).sqrt();
    eprintln!("trajectory axis ratio {ratio:.3}");
    assert!(
        ratio > 0.1,
        "trajectory axis ratio {ratio}: a line, not fig. 14"
    );
}

/// Figs. 17-19: bowing D4, the coupled model shows beats the uncoupled one does not.
///
/// What the coupled D4 contains (`examples/d4_transient.rs`): the bow locks the motion along
/// the bowing direction into Helmholtz motion at 290.6 Hz, 2.7 Hz below the string's free
/// frequency, while the plane perpendicular to the bow (which friction does not hold; the
/// bow force steps on in that plane at the attack) rings at that free frequency, 293.4 Hz.
/// The body carries both to the receiver, whose fundamental is then two lines 2.7 Hz apart
/// (the weaker at -11 dB), and beats: the fundamental's envelope swells and fades every
/// 0.36 s. The detuning comes from the string-body interaction (`examples/d4_pitch_causes.rs`,
/// 0.2-2 s): the same stiff string on a rigid body is about 0.8 Hz flat of its free plane, on
/// the real body with the outer string shortened (its 2nd partial moved off D4's 3rd)
/// 1.9 Hz, on the real body without bending stiffness 0.04 Hz. In the uncoupled model the
/// string is Kishi's ideal string on fixed ends: its perpendicular plane rings at the bowed
/// pitch itself, and nothing beats.
///
/// Measured: the receiver's fundamental-band envelope (40 ms window) over 0.25-1.5 s, its
/// strongest periodic modulation up to 20 Hz (at least two cycles in the window) after its
/// linear trend is removed; the index m of `A_0 (1 + m cos 2π f t)` is the weaker line's
/// amplitude over the stronger's. Coupled 0.294 at 2.75 Hz (lines at 290.61 and 293.34 Hz),
/// uncoupled 0.003 (lines at 293.35 and 293.65 Hz, the bowed pitch still settling).
/// Asserted: coupled above 0.1 (a ±10% swell, clear on a waveform plot and above the 2-4%
/// just-noticeable amplitude modulation at 2-8 Hz), at the two lines' difference frequency
/// (within 0.25 Hz, a third of the window's resolution); uncoupled below 0.03 (below that
/// just-noticeable depth).
#[test]
fn coupled_d4_beats_where_uncoupled_does_not() {
    use erhu::engine::voice::Model;
    use erhu::figures::measure::{beat_at, pitch, strongest_line};
    use erhu::offline::render::{RenderSettings, render};
    let asset = ModalAsset::embedded();
    let fs = 48_000.0;
    let (from, to) = (0.25, 1.5);
    let (_, normal) = erhu::engine::bow::directions(PAPER_BOW.angle);
    let mut found = Vec::new();
    for model in [Model::Coupled, Model::Uncoupled] {
        let s = RenderSettings {
            model,
            string: StringId::Inner,
            duration: to,
            ..RenderSettings::paper(model)
        };
        let (mut rec, mut along, mut perp) = (Vec::new(), Vec::new(), Vec::new());
        render(&asset, &s, |r| {
            if r.t >= from {
                rec.push(r.receiver_vel);
                along.push(r.vel_bow);
                perp.push(normal[0] * r.vel[0] + normal[1] * r.vel[1]);
            }
        })
        .unwrap();
        let f0 = pitch(&along, fs, 293.66).0;
        let free = strongest_line(&perp, fs, 0.97 * f0, 1.03 * f0, 0.05);
        let beat = beat_at(&rec, fs, f0);
        eprintln!(
            "{model:?}: bowed {f0:.2} Hz, perpendicular plane {free:.2} Hz; receiver fundamental \
             beats with index {:.3} at {:.2} Hz",
            beat.index, beat.freq_hz
        );
        found.push((f0, free, beat));
    }
    let (f0, free, coupled) = found[0];
    assert!(
        coupled.index > 0.1,
        "coupled: no beats of the fundamental ({coupled:?})"
    );
    assert!(
        (coupled.freq_hz - (free - f0).abs()).abs() < 0.25,
        "coupled beats at {} Hz, not at the lines' difference {} Hz",
        coupled.freq_hz,
        (free - f0).abs()
    );
    let uncoupled = found[1].2;
    assert!(
        uncoupled.index < 0.03,
        "uncoupled: the fundamental beats ({uncoupled:?})"
    );
}

/// On a body held still (interface shapes and residual flexibility zeroed) and without
/// bending stiffness, the coupled model must be Kishi's (`Body::RigidIdeal`, what the plugin
/// and the CLI play as `kishi`): same modes, same trapezoidal rule, same friction solve,
/// though the coupled model reaches its held ends through the body's (zero) compliance and
/// Kishi's holds them outright. Both under the paper's damping, which they share. Half a
/// second of bowing agrees to 1e-9 m/s, far below the 0.2 m/s bow: what is left is rounding
/// accumulated over 24,000 samples.
#[test]
fn on_a_body_held_still_the_coupled_string_is_kishis() {
    let mut asset = ModalAsset::embedded().into_inner();
    asset.hold_body_still();
    for s in &mut asset.strings {
        s.section.i_y = 1e-30;
        s.section.i_z = 1e-30;
    }
    let asset = asset.validated().expect("a held body is a valid asset");
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths: [asset.strings[0].length, asset.strings[1].length],
        damping: DampingPreset::Paper,
        sample_rate: 48_000.0,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    let law = FrictionLaw::default();
    let mut coupled = Coupled::new(&asset, &settings, law).expect("coupled model");
    let mut kishi =
        Coupled::with_body(&asset, &settings, law, Body::RigidIdeal).expect("kishi model");
    let mut worst = 0.0f64;
    for angle in [0.0f64, 45.0, 90.0] {
        coupled.reset();
        kishi.reset();
        let bow = BowInput {
            speed: 0.2,
            force: 0.3,
            angle: angle.to_radians(),
        };
        for i in 0..24_000 {
            let (a, b) = (coupled.step(bow), kishi.step(bow));
            for p in 0..2 {
                let d = (a.velocity[p] - b.velocity[p]).abs();
                worst = worst.max(d);
                assert!(
                    d < 1e-9,
                    "θ {angle}, sample {i}: {:?} vs {:?}",
                    a.velocity,
                    b.velocity
                );
            }
        }
    }
    eprintln!("largest difference {worst:.1e} m/s");
}

/// A slide (the erhu's portamento): the finger moves from the open A4 to E5 over 0.2 s while
/// bowing, the length updated every control interval (32 samples). The pitch must arrive at E5 (within 10
/// cents: the stopped string still loads the bridge, and the bowed pitch carries the
/// friction's flattening), and the length updates must not click: the largest
/// sample-to-sample jump of the receiver signal on an update's samples may not exceed the
/// largest one between updates. (The bowed motion itself makes sharper slips while the
/// string shortens than in a steady note, 2.1 times the A4's at this bow, between updates
/// as much as at them: those are the string's, not a discontinuity of the model.)
#[test]
fn a_slide_is_continuous_and_lands_in_tune() {
    let asset = ModalAsset::embedded();
    let fs = 48_000.0;
    let mut model = open_model(&asset, fs);
    let bow = BowInput {
        speed: 0.3,
        force: 0.5,
        angle: 45f64.to_radians(),
    };
    let open = asset.strings[1].length;
    let e5 = 440.0 * 2f64.powf(7.0 / 12.0);
    let (t0, t1, t2) = (
        (0.3 * fs) as usize,
        (0.5 * fs) as usize,
        (1.0 * fs) as usize,
    );
    let (mut rec, mut vel) = (Vec::new(), Vec::new());
    for i in 0..t2 {
        if i >= t0 && i <= t1 && (i - t0) % CONTROL_INTERVAL == 0 {
            let x = (i - t0) as f64 / (t1 - t0) as f64;
            // Equal steps in pitch: the length falls geometrically.
            model.set_length(StringId::Outer, open * (440.0 / e5).powf(x));
        }
        let o = model.step(bow);
        assert!(o.receiver_velocity.is_finite() && o.velocity.iter().all(|v| v.is_finite()));
        let (along, _) = erhu::engine::bow::directions(bow.angle);
        rec.push(o.receiver_velocity);
        vel.push(along[0] * o.velocity[0] + along[1] * o.velocity[1]);
    }
    // Jumps into sample i of the slide, on the update's sample and the one after, or not.
    let jump = |on_update: bool| {
        (t0 + 1..t1)
            .filter(|i| ((i - t0) % CONTROL_INTERVAL <= 1) == on_update)
            .map(|i| (rec[i] - rec[i - 1]).abs())
            .fold(0.0, f64::max)
    };
    let steady = ((0.15 * fs) as usize + 1..t0)
        .map(|i| (rec[i] - rec[i - 1]).abs())
        .fold(0.0, f64::max);
    let (at_updates, between) = (jump(true), jump(false));
    eprintln!(
        "largest jump: {at_updates:.3e} at length updates, {between:.3e} between, {steady:.3e} in the steady A4"
    );
    assert!(
        at_updates <= between,
        "the length updates click: {at_updates:e} at them, {between:e} between"
    );
    let f = common::pitch(&vel[(0.7 * fs) as usize..], fs, e5);
    let cents = 1200.0 * (f / e5).log2();
    eprintln!("after the slide: {f:.2} Hz ({cents:+.1} cents from E5)");
    assert!(
        cents.abs() < 10.0,
        "landed at {f} Hz, {cents} cents from E5"
    );
}

/// `reset` brings the model back to exactly its initial state: after a stroke that moved
/// the finger and the bow to the other string and back, a reset model renders the note bit
/// for bit as a freshly built one. (Block sizes are the plugin's business: its tests render
/// blocks of 1 to 8192 through the CLAP and VST3 hosts.)
#[test]
fn reset_restores_the_initial_state() {
    let asset = ModalAsset::embedded();
    let bow = |i: usize| BowInput {
        speed: 0.5 + 0.2 * (i as f64 * 1e-3).sin(),
        force: 1.0,
        angle: 0.6,
    };
    let render = |model: &mut Coupled| -> Vec<f64> {
        (0..12_288)
            .map(|i| model.step(bow(i)).receiver_velocity)
            .collect()
    };
    let mut fresh = open_model(&asset, 48_000.0);
    let reference = render(&mut fresh);
    assert!(reference.iter().any(|v| v.abs() > 1e-4));
    let mut model = open_model(&asset, 48_000.0);
    let placed = model.placement();
    model.set_length(StringId::Outer, 0.8 * asset.strings[1].length);
    model.set_bow(StringId::Inner, 0.04);
    render(&mut model);
    model.place(&placed);
    model.reset();
    assert_eq!(render(&mut model), reference);
}
