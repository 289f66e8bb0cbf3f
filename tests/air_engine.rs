//! The body in air as the engine runs it: the real-time body kernel, driven at the inner
//! string's bridge by a known force, heard at a microphone 1 m in front of the skin through
//! the asset's compact sources, against the same law in the frequency domain; and the asset's
//! air against the physics it must hold.

use erhu::acoustics::Air;
use erhu::engine::body::InterfaceBody;
use erhu::engine::microphone::Microphones;
use erhu::engine::trapezoid::{self, Trapezoid};
use erhu::modal::air::{AirGrid, BodyInAir};
use erhu::modal::air_body::AirOptions;
use erhu::modal::asset::{AssetError, Medium, ModalAsset, ValidAsset};
use erhu::modal::preset::DampingPreset;
use erhu::modal::reduce::{ReduceOptions, reduce};
use erhu::model::{ErhuModel, MeshSize};
use faer::c64;
use std::f64::consts::TAU;
use std::sync::OnceLock;

const FS: f64 = 48_000.0;
const MIC: [f64; 3] = [0.0, 0.0, 1.0];
/// 1 m off the axis, 45° across the strings and 30° up the neck: where every component of
/// the faces' dipoles speaks.
const OFF_AXIS: [f64; 3] = [0.6124, 0.3536, std::f64::consts::FRAC_1_SQRT_2];

fn model() -> ErhuModel {
    ErhuModel::paper(MeshSize::Coarse)
}

fn asset() -> &'static ValidAsset {
    static A: OnceLock<ValidAsset> = OnceLock::new();
    A.get_or_init(|| {
        let opts = ReduceOptions {
            max_freq_hz: 20_000.0,
            validation_freq_hz: 500.0,
            air: Some(AirOptions::default()),
        };
        reduce(&model(), &opts, &mut |_, _, _| {}).expect("reduction")
    })
}

/// The engine's body in air, struck at the inner bridge by one sample of 1 N along +z: the
/// pressure at the microphones `mics`, `len` samples each.
fn engine_impulse_response(len: usize, mics: &[[f64; 3]]) -> Vec<Vec<f64>> {
    let asset = asset();
    let air = asset.air().unwrap();
    let body = &air.body;
    let h = 1.0 / FS;
    let kept: Vec<usize> = (0..body.omega.len())
        .filter(|&k| trapezoid::representable(body.omega[k], FS))
        .collect();
    let modes: Vec<Trapezoid> = kept
        .iter()
        .map(|&k| Trapezoid::new(body.omega[k], body.damping_default[k], h))
        .collect();
    let bridge = asset.point("inner_bridge").unwrap();
    let receiver = asset.receiver_point().unwrap();
    let rec: Vec<f64> = kept
        .iter()
        .map(|&k| body.points[receiver].shapes[k][2])
        .collect();
    let mut kernel = InterfaceBody::new(&modes, &rec, h);
    kernel.set_shapes(|k, i| {
        if i == 0 {
            body.points[bridge].shapes[kept[k]][2]
        } else {
            0.0
        }
    });
    let sources = &air.sources;
    kernel.set_sources(|k| sources.gains(kept[k]), kept.len());
    // The damping between modes on the kept modes, scaled by the prewarp as the modes' own.
    let cross = erhu::engine::mode_coupling::stepped_terms(
        &air.cross_damping,
        DampingPreset::Default,
        &kept,
        &body.omega,
        h,
    );
    kernel.set_cross_damping(&cross);
    let mut heard = Microphones::new(air, FS);
    for (i, &mic) in mics.iter().enumerate() {
        heard.place(i, mic).expect("microphone");
    }
    let mut out = vec![Vec::with_capacity(len); mics.len()];
    for n in 0..len {
        kernel.interface_free();
        // The body's force is −Σ shape·λ: λ = −1 N pushes it along +z.
        let mut lambda = [0.0; 16];
        lambda[0] = if n == 0 { -1.0 } else { 0.0 };
        kernel.commit(&lambda);
        let p = heard.process(&kernel.sources());
        for (o, p) in out.iter_mut().zip(p) {
            o.push(p);
        }
    }
    out
}

/// The discrete-time Fourier transform of `x` at `f` (per unit input of one sample).
fn dtft(x: &[f64], f: f64) -> c64 {
    let w = TAU * f / FS;
    let (c, s) = (w.cos(), w.sin());
    // e^{−jωn} by rotation, renormalised now and then against drift.
    let mut z = c64::new(1.0, 0.0);
    let mut sum = c64::new(0.0, 0.0);
    for (n, &v) in x.iter().enumerate() {
        sum += z * v;
        z *= c64::new(c, -s);
        if n % 1024 == 0 {
            z /= z.norm();
        }
    }
    sum
}

#[test]
fn an_asset_without_the_air_says_so() {
    let mut old = asset().clone().into_inner();
    old.air = None;
    old.format_version = 1;
    let bytes = old.to_bytes();
    let read = ModalAsset::from_bytes(&bytes).expect("a version-1 asset still reads");
    assert!(read.air.is_none());
    let err = read.body_in(Medium::Air).unwrap_err();
    assert!(matches!(err, AssetError::NoAir(1)), "{err}");
    assert!(err.to_string().contains("erhu reduce"), "{err}");
    // Version 2's air had no compact sources: it reads, without the air, and says so.
    let mut two = asset().clone().into_inner();
    two.format_version = 2;
    let read = ModalAsset::from_bytes(&two.to_bytes()).expect("a version-2 asset still reads");
    assert!(read.air.is_none());
    let err = read.body_in(Medium::Air).unwrap_err();
    assert!(matches!(err, AssetError::NoAir(2)), "{err}");
}

#[test]
fn the_engine_runs_its_radiation_law_in_time() {
    // The engine's microphones hear three monopoles (the skin's front face, the walls', the
    // open back through the tube's resonances) and the faces' dipoles after their delays,
    // on the axis and off it. Its struck response,
    // Fourier-transformed, against that law written in the frequency domain with the
    // continuous-time modes. The trapezoidal rule is prewarped to each mode's own frequency;
    // between the modes its tails see the bilinear map's warp, a relative error of about
    // (ωh)²/12 (0.045, 0.19 dB, at the top band's upper edge, 5.7 kHz at 48 kHz). The tube's
    // sections are prewarped to its resonances and warp the same way between them, which in
    // the dips of |T| between the resonances moves the back's strength by up to 6.7% at
    // 5 kHz (0.56 dB, the filters' own test); the cubic delay lines lose under 0.05 dB. The
    // back is one of three sources: 0.6 dB (measured 0.42 at 3.2 and 5.1 kHz). A face is
    // heard 1.5 samples behind the body, its terms at the midpoint of four samples (cubic:
    // 0.03 dB at 5.7 kHz) and the dipole's M̈ as their centred difference, whose
    // 2 sin(ωh/2)/ωh is 0.2 dB low there: 0.8 dB in all. f32 rounding is 1e-7.
    let asset = asset();
    let air = asset.air().unwrap();
    let medium = Air::new(air.density, air.sound_speed).unwrap();
    let body = &air.body;
    let bridge = asset.point("inner_bridge").unwrap();
    let kept: Vec<usize> = (0..body.omega.len())
        .filter(|&k| trapezoid::representable(body.omega[k], FS))
        .collect();
    // The modes and the air's damping between them (every mode the rate keeps: the few
    // above it move the surface too little to matter at 5 kHz).
    let force: Vec<f64> = (0..body.omega.len())
        .map(|k| {
            if kept.contains(&k) {
                body.points[bridge].shapes[k][2]
            } else {
                0.0
            }
        })
        .collect();
    let law = |f: f64, mic: [f64; 3]| -> c64 {
        let w = TAU * f;
        let v = air.velocities(w, &force);
        kept.iter()
            .map(|&k| air.sources.transfer(k, w, mic, medium) * v[k])
            .sum()
    };
    let mics = [MIC, OFF_AXIS];
    let responses = engine_impulse_response(1 << 17, &mics);
    let mut worst: f64 = 0.0;
    for (response, &mic) in responses.iter().zip(&mics) {
        assert!(response.iter().all(|p| p.is_finite()));
        for b in 0..16 {
            let centre = 160.0 * 2f64.powf(b as f64 / 3.0);
            let (mut want, mut got) = (0.0, 0.0);
            for i in 0..5 {
                let f = centre * 2f64.powf((i as f64 - 2.0) / 15.0);
                want += law(f, mic).norm_sqr();
                got += dtft(response, f).norm_sqr();
            }
            let db = 10.0 * (got / want).log10();
            println!("mic {mic:?}, band {centre:.0} Hz: engine {db:+.3} dB against its law");
            worst = worst.max(db.abs());
        }
    }
    assert!(worst < 0.8, "{worst} dB");
}

#[test]
fn each_mode_radiates_through_the_sphere_what_it_loses_to_the_air() {
    // Energy: a mode's field carries Σ|c|²/(2ρc k²) through any sphere around the body per
    // unit modal velocity; the BEM's load takes ½ Re Z = ω ζ_rad from the mode. The two come
    // from different sums (the field's fit on a sphere of 0.25 m, the jump on the surface):
    // they agree to the fit's error and the BEM's discretisation (both under 1%, measured on
    // the sphere tests), so within 5%. With the air as states a mode is the decaying mode of
    // its structure and air coordinates, its field the BEM's at its complex frequency: a
    // coordinate of unit mass matched to a leaky resonance's pole and residue holds its
    // energy only to O(1/Q), and the band's broadest resonance (Q 6.1) alone, coupled by its
    // exact residue, carries 0.894 of its loss (`examples/air_led_fields.rs`). A mode's air
    // share `a` of that is allowed beside the 5%: `5% + 0.106 a`. A mode the damping between
    // modes joins to others (most of the band's) has no loss of its own: its own term is a
    // diagonal of a Gram matrix in the undamped modes, which with the terms beside it is
    // what the modes lose together (on this body its decaying mode's loss is 0.22-2.2 of
    // it). Those are held by the struck body's balance against the coupled BEM below; here
    // the modes each damped alone (7 of them on this body: the field's fit and the load's
    // own sum).
    let air = asset().air().unwrap();
    let joined = |k: usize| air.cross_damping.iter().any(|c| c.a == k || c.b == k);
    let impedance = air.density * air.sound_speed;
    let mut scratch = erhu::modal::multipole::Scratch::default();
    let [lo, hi] = air.band_hz;
    let (mut checked, mut off) = (0, Vec::new());
    for k in 0..air.body.omega.len() {
        let w = air.body.omega[k];
        let lost = w * air.radiation_damping[k];
        let f = w / TAU;
        let field = &air.fields[k];
        if !(lo..=hi).contains(&f) || field.degree == 0 || joined(k) {
            continue;
        }
        let carried = field.power(air.radius, impedance, &mut scratch);
        // Modes that barely radiate are left to rounding.
        if lost < 1e-3 * w * 1e-3 {
            continue;
        }
        checked += 1;
        let ratio = carried / lost;
        println!(
            "mode {k} at {f:.0} Hz ({}, air {:.2}): field carries {carried:.3e} W, the load takes {lost:.3e} W ({ratio:.3})",
            air.body.dominant[k], air.air_share[k]
        );
        if (ratio - 1.0).abs() >= 0.05 + 0.106 * air.air_share[k] {
            off.push(k);
        }
    }
    assert!(off.is_empty(), "modes {off:?} off by more than their bound");
    assert!(checked >= 5, "only {checked} radiating modes damped alone");
}

#[test]
fn the_skin_radiates_and_the_tube_joins_it() {
    let air = asset().air().unwrap();
    let [lo, hi] = air.band_hz;
    for k in 0..air.body.omega.len() {
        let f = air.body.omega[k] / TAU;
        if (lo..=hi).contains(&f) && air.body.dominant[k] == "skin" {
            assert!(air.radiation_damping[k] > 0.0, "skin mode at {f:.0} Hz");
        }
    }
    // The tube's first resonance pairs with the skin: a mode whose energy is largely in the
    // air, near the soundbox's quarter-wave frequency (c/4L_eff ≈ 560 Hz on the paper box).
    let tube = (0..air.body.omega.len())
        .filter(|&k| air.body.dominant[k] == "air")
        .map(|k| air.body.omega[k] / TAU)
        .next()
        .expect("an air-dominated mode");
    assert!((400.0..700.0).contains(&tube), "{tube} Hz");
}

#[test]
fn a_microphone_on_the_body_is_refused() {
    let asset = asset();
    let air = asset.air().unwrap();
    let mut mics = Microphones::new(air, FS);
    let centre = air.centre;
    for bad in [
        centre,
        [centre[0], centre[1], centre[2] + 0.1],
        [f64::NAN, 0.0, 1.0],
        [0.0, 0.0, 100.0],
    ] {
        let err = mics.place(0, bad).unwrap_err();
        println!("{err}");
        assert!(!err.to_string().is_empty());
    }
    assert!(mics.place(0, MIC).is_ok());
}

#[test]
fn the_compact_sources_hear_the_bem_below_the_tube_resonance() {
    // The microphone law against the coupled BEM (the body's modes with the air's load,
    // eq. 2 at the microphone) per third-octave band, 1 m in front of the skin and 1 m behind
    // the open back, in the bands below the tube's first resonance (160-403 Hz). There the box
    // is compact (its depth is under a sixth of the wavelength, the skin's ka ≤ 0.3): the skin
    // and the back are a dipole, which a law fitted at each mode's own frequency misses by
    // 13-41 dB. The law's own error on the skin driven as a piston is under 0.6 dB here with
    // the faces' shadows (the test below); the body in air (the air as states) reproduces the
    // coupled transfer to the receiver within 0.01 dB in these bands (examples/air_foster),
    // its static compliance the structure's: 1 dB. (With the real modes in air, whose static
    // compliance is 25% too large at the bridge, the law measured 2.8-3.5 dB loud here.)
    // Above, where the faces are no longer small, the law errs by up to 7.8 dB (5 kHz
    // beside): measured by examples/air_mic_vs_bem and documented, not asserted.
    use erhu::modal::air::AirGrid;
    use erhu::modal::preset::DampingPreset;
    use erhu::offline::radiate::{RadiateOptions, radiate, realtime_transfer};
    let mics = [MIC, [0.0, 0.0, -1.0]];
    let bands: Vec<f64> = (0..5).map(|b| 160.0 * 2f64.powf(b as f64 / 3.0)).collect();
    let frequencies: Vec<f64> = bands
        .iter()
        .flat_map(|c| (0..5).map(move |i| c * 2f64.powf((i as f64 - 2.0) / 15.0)))
        .collect();
    let rows = radiate(
        &model(),
        &RadiateOptions {
            frequencies,
            microphones: mics.to_vec(),
            max_mode_hz: 10_000.0,
            damping: DampingPreset::Default,
            air: Air::default(),
            grid: AirGrid::Structural,
        },
        &mut |_, _| {},
    )
    .expect("radiate");
    for (m, &mic) in mics.iter().enumerate() {
        for (b, centre) in bands.iter().enumerate() {
            let (mut exact, mut modal) = (0.0, 0.0);
            for row in &rows[5 * b..5 * b + 5] {
                exact += row.coupled[m].norm_sqr();
                modal += realtime_transfer(asset(), row.frequency, &mics).unwrap()[m].norm_sqr();
            }
            let db = 10.0 * (modal / exact).log10();
            println!("mic {mic:?}, band {centre:.0} Hz: law {db:+.2} dB against the BEM");
            assert!(
                db.abs() < 1.0,
                "mic {mic:?}, band {centre:.0} Hz: {db:+.2} dB"
            );
        }
    }
}

#[test]
fn the_faces_shadows_hear_the_skin_as_a_piston_in_the_box_as_the_bem_does() {
    // The skin driven as a piston (the walls still) through the real box, by the BEM, against
    // the asset's compact law for that drive (the skin's monopole and the tube's back) with
    // and without the faces' shadows the reduction fitted, on a half circle 1 m from the box's
    // middle, every 15° from the skin's axis to the back's. Without them the law's front and
    // back cancel on the axis near the tube's half wave (1.3 kHz) where the real box shadows
    // each face from the far side: 14 and 19 dB low there (measured), 2.5 dB low on the axis at
    // 160 Hz (the faces' acoustic centres stand outside them). With them: within 2.5 dB at
    // every point and frequency of the fit to 1.6 kHz (measured worst 2.1 dB, at the tube's
    // resonance, 538 Hz, where its plane-wave model's peak is off), and within 1 dB on the
    // axis at 1.3 kHz (measured 0.3).
    use erhu::acoustics::{LinearSpace, Radiation};
    use erhu::modal::air::{AirGrid, air_grid};
    use erhu::modal::compact::{CompactSources, faces};
    use erhu::modal::shadow::fit_frequencies;
    use nalgebra::Vector3;
    let model = model();
    let air = Air::default();
    let sources = &asset().air().unwrap().sources;
    let grid = air_grid(&model, AirGrid::Structural).unwrap();
    let volume = faces(&grid, 0.0, sources.face_centres(), &|_| {
        Vector3::new(0.0, 0.0, 1.0)
    })
    .volume[0];
    let shadowed = CompactSources {
        skin: vec![volume],
        walls: vec![0.0],
        skin_moment: vec![],
        walls_moment: vec![],
        ..sources.clone()
    };
    let depth = model.dimensions.box_depth;
    let plain = CompactSources::new(
        vec![volume],
        vec![0.0],
        sources.skin_centre,
        depth,
        sources.tube_area,
        air.sound_speed,
    );
    assert!(shadowed.shadows.is_some() && plain.shadows.is_none());
    let points: Vec<[f64; 3]> = (0..=12)
        .map(|i| {
            let t = (15.0 * i as f64).to_radians();
            [t.sin(), 0.0, -0.5 * depth + t.cos()]
        })
        .collect();
    let space = LinearSpace::new(grid);
    let db = |law: &CompactSources, f: f64, x: [f64; 3], bem: c64| {
        20.0 * (law.transfer(0, TAU * f, x, air).norm() / bem.norm()).log10()
    };
    let mut worst: f64 = 0.0;
    let mut frequencies = fit_frequencies(1600.0);
    frequencies.push(1280.0);
    for &f in &frequencies {
        let bem = Radiation::new(&space, air, f).unwrap();
        let jump = bem
            .jump_for_normal_velocity(|_, n| c64::new(n.z, 0.0))
            .unwrap();
        for (i, x) in points.iter().enumerate() {
            let p = bem.pressure(&jump, Vector3::from(*x)).unwrap();
            let (with, without) = (db(&shadowed, f, *x, p), db(&plain, f, *x, p));
            println!(
                "{f:6.0} Hz, {:3}°: {with:+5.2} dB with the shadows, {without:+6.2} without",
                15 * i
            );
            worst = worst.max(with.abs());
            if f == 1280.0 && (i == 0 || i == 12) {
                assert!(with.abs() < 1.0, "{f} Hz at {}°: {with:+.2} dB", 15 * i);
                assert!(without < -10.0, "{f} Hz at {}°: {without:+.2} dB", 15 * i);
            }
        }
    }
    assert!(worst < 2.5, "worst {worst:.2} dB");
}

/// The far field of each radiating band mode per unit modal velocity, `r p e^{jkr}` over
/// `directions`: from the mode's BEM field (its limit, `Multipole::far_field`) and from the
/// compact sources the microphones hear (1 km out, a far field to 1e-3).
#[test]
fn a_struck_body_loses_to_the_air_what_the_coupled_bem_radiates() {
    // An impulse at the inner bridge along +z (a flat force spectrum) rings the body: the
    // energy its modes lose to the air, `(2/π) ∫ P dω` with `P = ½ Σ_kl D_kl Re[q̇_k q̇_l*]`
    // under a steady 1 N (the asset's modes solved with the air's damping between them,
    // `AirBody::velocities`; `D` the air's part, each mode's `2ζ_rad ω` and the terms between
    // modes), against what the coupled BEM radiates, `P = ½ Re(uᴴ Z u)` with the surface
    // moving as the body in the BEM's load moves it: the frequency-domain solution the
    // reduction approximates. From 150 Hz to 5 kHz, 1% steps and seven points across each
    // mode's resonance, the same grid for both (the peaks share the modes' frequencies to
    // 0.02%). Each mode damped alone, the modes' interference through the air goes unpaid:
    // the same modes without the terms between them lose +17.5% (printed), damped as before
    // by each decaying mode's loss +15.8% (`examples/struck_energy.rs`), and with the air's
    // terms but not the structure's +6.6%. The air states' linear system itself, every mode
    // and coordinate solved with the resistance at each frequency, is +1.1%; its Gram
    // damping in blocks +1.5%, and kept at nine tenths of it as the asset carries it (a
    // margin for the engine's explicit rule) +4.1%; the coarse mesh's BEM is
    // converged to about 1% in power. Within 5%.
    let asset = asset();
    let air = asset.air().unwrap();
    let body = &air.body;
    let in_air = BodyInAir::new(
        &model(),
        8000.0,
        DampingPreset::Default,
        Air::new(air.density, air.sound_speed).unwrap(),
        AirGrid::Structural,
    )
    .expect("the body in air");
    let bridge = asset.point("inner_bridge").unwrap();
    let force: Vec<f64> = (0..body.omega.len())
        .map(|k| body.points[bridge].shapes[k][2])
        .collect();
    let (lo, hi) = (150.0, 5000.0);
    let mut grid: Vec<f64> = (0..)
        .map(|i| lo * 1.01f64.powi(i))
        .take_while(|&f| f < hi)
        .chain([hi])
        .collect();
    for k in 0..body.omega.len() {
        let (f, z) = (body.omega[k] / TAU, body.damping_default[k]);
        grid.extend(
            [-3.0, -1.0, -0.3, 0.0, 0.3, 1.0, 3.0]
                .map(|x| f * (1.0 + x * z))
                .into_iter()
                .filter(|f| (lo..=hi).contains(f)),
        );
    }
    grid.sort_by(f64::total_cmp);
    let energy = |p: &[f64]| -> f64 {
        (1..grid.len())
            .map(|i| 0.5 * (p[i] + p[i - 1]) * TAU * (grid[i] - grid[i - 1]))
            .sum::<f64>()
            * 2.0
            / std::f64::consts::PI
    };
    let radiated: Vec<f64> = grid
        .iter()
        .map(|&f| {
            let load = in_air.load(f, &[]).expect("the BEM's load");
            load.power(&in_air.velocities(f, Some(&load)))
        })
        .collect();
    let lost_by = |air: &erhu::modal::asset::AirBody| -> Vec<f64> {
        grid.iter()
            .map(|&f| {
                let w = TAU * f;
                let v = air.velocities(w, &force);
                let own: f64 = (0..v.len())
                    .map(|k| 2.0 * air.radiation_damping[k] * body.omega[k] * v[k].norm_sqr())
                    .sum();
                let between: f64 = air
                    .cross_damping
                    .iter()
                    .map(|c| 2.0 * c.air * (v[c.a] * v[c.b].conj()).re)
                    .sum();
                0.5 * (own + between)
            })
            .collect()
    };
    let mut alone = air.clone();
    alone.cross_damping.clear();
    let (lost_with, lost_alone) = (lost_by(air), lost_by(&alone));
    let exact = energy(&radiated);
    let (with, without) = (energy(&lost_with), energy(&lost_alone));
    // Band by band (third octaves from 150 Hz), where the energy goes.
    for band in 0..15 {
        let (b0, b1) = (
            lo * 2f64.powf(band as f64 / 3.0),
            lo * 2f64.powf((band + 1) as f64 / 3.0),
        );
        let part = |p: &[f64]| -> f64 {
            (1..grid.len())
                .filter(|&i| grid[i - 1] >= b0 && grid[i] <= b1)
                .map(|i| 0.5 * (p[i] + p[i - 1]) * TAU * (grid[i] - grid[i - 1]))
                .sum()
        };
        let e = part(&radiated);
        println!(
            "band {b0:.0}-{b1:.0} Hz: the modes lose {:+.1}% with the terms, {:+.1}% each alone",
            100.0 * (part(&lost_with) / e - 1.0),
            100.0 * (part(&lost_alone) / e - 1.0)
        );
    }
    println!(
        "{} frequencies: the coupled BEM radiates {exact:.4e} J; the modes lose {with:.4e} J \
         to the air ({:+.2}%) with the air's damping between them ({} terms), {without:.4e} J \
         ({:+.2}%) each alone",
        grid.len(),
        100.0 * (with / exact - 1.0),
        air.cross_damping.len(),
        100.0 * (without / exact - 1.0)
    );
    assert!(
        (with / exact - 1.0).abs() < 0.05,
        "{with} J against {exact} J"
    );
}
