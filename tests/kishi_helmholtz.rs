//! Kishi's ideal string under the bow against the textbook Helmholtz motion.
//!
//! Kishi's model is the run-time string on immovable ends without bending stiffness
//! (`Body::RigidIdeal`), the model the plugin and the CLI both play as `kishi`. For a bow at
//! relative position β, Helmholtz motion sticks for (1 - β) of each period at the bow's
//! velocity and slips for β of it at `-v_B (1 - β) / β`, with the string's own period. The
//! string keeps the 49 modes below 0.45 fs; a corner of the band-limited wave spreads over
//! about one sample at each end, and the friction curve's stick branch (v0 = 0.01 m/s) rounds
//! it a little more, so the sticking fraction is held to ±0.025 (±3 of the 109 samples of a
//! period). The sticking level is within v0 of the bow speed wherever the contact sticks; the
//! samples are classed by the sign of their deviation from the mean (see
//! `common::levels`), not by their distance from the bow speed, so the level is measured, not
//! selected. The slipping level is held to 10%: the band-limited corners and the stick
//! branch's rounding spread the slip's short plateau.

mod common;

use erhu::engine::bow::{BowInput, directions};
use erhu::engine::coupled::{Body, Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::modal::asset::{ModalAsset, ValidAsset};
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

const FS: f64 = 48_000.0;

/// Kishi's model of the outer string (A4), bowed `beta` of its length from the bridge.
fn kishi(asset: &ValidAsset, beta: f64) -> Coupled {
    let length = asset.strings[1].length;
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: beta * length,
        lengths: [asset.strings[0].length, length],
        damping: DampingPreset::Default,
        sample_rate: FS,
        body_max_hz: f64::INFINITY,
        medium: erhu::modal::asset::Medium::Vacuum,
    };
    Coupled::with_body(asset, &settings, FrictionLaw::default(), Body::RigidIdeal)
        .expect("kishi model")
}

/// The outer string's fundamental `c / 2L`.
fn fundamental(asset: &ValidAsset) -> f64 {
    let s = &asset.strings[1];
    (s.section.tension / s.section.linear_density()).sqrt() / (2.0 * s.length)
}

/// Renders `seconds` and returns the velocity along the bow per sample.
fn bow(beta: f64, speed: f64, force: f64, angle: f64, seconds: f64) -> Vec<f64> {
    let asset = ModalAsset::embedded();
    let mut s = kishi(&asset, beta);
    let (along, _) = directions(angle);
    (0..(FS * seconds) as usize)
        .map(|_| {
            let o = s.step(BowInput {
                speed,
                force,
                angle,
            });
            along[0] * o.velocity[0] + along[1] * o.velocity[1]
        })
        .collect()
}

#[test]
fn helmholtz_motion_sticks_at_bow_speed_and_slips_for_beta_of_the_period() {
    let (beta, speed, force) = (0.2, 0.2, 0.3);
    let v = bow(beta, speed, force, 0.0, 0.6);
    let l = common::levels(&v[v.len() - (FS * 0.1) as usize..]);
    assert!(
        (l.upper_fraction - (1.0 - beta)).abs() < 0.025,
        "sticking for {} of the period at β = {beta}",
        l.upper_fraction
    );
    let v0 = FrictionLaw::default().v0;
    assert!(
        (l.upper - speed).abs() <= v0,
        "sticking at {} m/s, bow at {speed}",
        l.upper
    );
    let theory = -speed * (1.0 - beta) / beta;
    assert!(
        (l.lower / theory - 1.0).abs() < 0.1,
        "slipping at {} m/s, theory {theory}",
        l.lower
    );
}

#[test]
fn bowed_pitch_is_the_strings_own() {
    let v = bow(0.2, 0.2, 0.3, 0.0, 0.6);
    // Period from the upward crossings of the mean over the last 0.2 s.
    let tail = &v[v.len() - (FS * 0.2) as usize..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let mut crossings = Vec::new();
    for i in 1..tail.len() {
        let (a, b) = (tail[i - 1] - mean, tail[i] - mean);
        if a < 0.0 && b >= 0.0 {
            crossings.push(i as f64 - 1.0 + a / (a - b));
        }
    }
    let f = FS * (crossings.len() - 1) as f64 / (crossings.last().unwrap() - crossings[0]);
    let f0 = fundamental(&ModalAsset::embedded());
    let cents = 1200.0 * (f / f0).log2();
    assert!(cents.abs() < 3.0, "{f} Hz vs {f0} Hz ({cents} cents)");
}

#[test]
fn an_isotropic_string_oscillates_along_the_bowing_direction() {
    // θ = 45° (the paper's run) drives y_S and z_S alike. Kishi's string has identical
    // planes, so its oscillation stays on the bowing direction ŷ; the pressing force only
    // offsets it along ẑ, once its onset (ramped over 50 ms, as a player would) has passed.
    // The paper's two-dimensional trajectory (fig. 14) needs the coupled model, whose planes
    // differ.
    let angle = 45f64.to_radians();
    let (along, normal) = directions(angle);
    let asset = ModalAsset::embedded();
    let mut s = kishi(&asset, 0.122);
    let (mut on, mut off) = (Vec::new(), Vec::new());
    for i in 0..(FS * 0.3) as usize {
        let ramp = (i as f64 / (0.05 * FS)).min(1.0);
        let force = 1.46 * 0.5 * (1.0 - (std::f64::consts::PI * ramp).cos());
        let o = s.step(BowInput {
            speed: 0.7,
            force,
            angle,
        });
        if i > (FS * 0.2) as usize {
            let [y, z] = o.displacement;
            on.push(along[0] * y + along[1] * z);
            off.push(normal[0] * y + normal[1] * z);
        }
    }
    let span = |x: &[f64]| {
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - x.iter().copied().fold(f64::INFINITY, f64::min)
    };
    assert!(span(&on) > 1e-4, "no oscillation: span {}", span(&on));
    // What is left across the bow is the slowly decaying ring of the force's onset.
    assert!(
        span(&off) < 0.01 * span(&on),
        "off-axis {} vs along {}",
        span(&off),
        span(&on)
    );
    for x in on.iter().chain(&off) {
        assert!(x.is_finite() && x.abs() < 0.01);
    }
}
