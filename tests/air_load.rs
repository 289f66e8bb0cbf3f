//! The erhu's body in air (coarse mesh): the air's modal load is passive (it can only take
//! energy), every skin mode radiates, the power the surface gives the air leaves through a
//! far sphere, and the air's mass lowers the skin's resonances.

use erhu::acoustics::Air;
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize, Part};
use erhu::offline::radiate::BodyInAir;
use faer::c64;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

fn body() -> &'static BodyInAir {
    static BODY: OnceLock<BodyInAir> = OnceLock::new();
    BODY.get_or_init(|| {
        let model = ErhuModel::paper(MeshSize::Coarse);
        BodyInAir::new(&model, 8000.0, DampingPreset::Default, Air::default()).unwrap()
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
        let mut surface = c64::new(0.0, 0.0);
        for a in 0..n {
            for b in 0..n {
                surface += u[a].conj() * load.impedance[(a, b)] * u[b];
            }
        }
        let surface = 0.5 * surface.re;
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
    u.iter()
        .zip(&body.receiver)
        .map(|(u, r)| u * r)
        .sum::<c64>()
        .norm()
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
