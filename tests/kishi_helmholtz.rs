//! Kishi's ideal string under the bow against the textbook Helmholtz motion.
//!
//! For a bow at relative position β, Helmholtz motion sticks for (1 - β) of each period at
//! the bow's velocity and slips for β of it at `-v_B (1 - β) / β`, with the string's own
//! period. The model keeps the 49 modes below 0.45 fs; a corner of the band-limited wave
//! spreads over about one sample at each end, and the friction curve's stick branch
//! (v0 = 0.01 m/s) rounds it a little more, so the slip fraction is held to ±0.025 (±3 of the
//! 109 samples of a period) and the median slipping velocity to 10%.

use erhu::engine::bow::BowInput;
use erhu::engine::friction::FrictionLaw;
use erhu::engine::kishi::{IdealString, IdealStringSpec};

const FS: f64 = 48_000.0;

fn a4_spec(beta: f64) -> IdealStringSpec {
    let mu = 8363.0 * std::f64::consts::PI * (0.13e-3f64).powi(2);
    IdealStringSpec {
        length: 0.387,
        tension: 51.5,
        linear_density: mu,
        bow_position: beta * 0.387,
    }
}

/// Renders `seconds` and returns (velocity along the bow, relative velocity) per sample.
fn bow(beta: f64, speed: f64, force: f64, angle: f64, seconds: f64) -> (Vec<f64>, Vec<f64>) {
    let mut s = IdealString::new(a4_spec(beta), FS, |_| 2e-4, FrictionLaw::default());
    let (along, _) = erhu::engine::bow::directions(angle);
    let n = (FS * seconds) as usize;
    let mut v = Vec::with_capacity(n);
    let mut rel = Vec::with_capacity(n);
    for _ in 0..n {
        let o = s.step(BowInput {
            speed,
            force,
            angle,
        });
        v.push(along[0] * o.velocity[0] + along[1] * o.velocity[1]);
        rel.push(o.relative_velocity);
    }
    (v, rel)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

#[test]
fn helmholtz_motion_sticks_at_bow_speed_and_slips_for_beta_of_the_period() {
    let (beta, speed, force) = (0.2, 0.2, 0.3);
    let (v, rel) = bow(beta, speed, force, 0.0, 0.6);
    let tail = v.len() - (FS * 0.1) as usize;
    let (v, rel) = (&v[tail..], &rel[tail..]);
    let sticking: Vec<f64> = v
        .iter()
        .zip(rel)
        .filter(|(_, r)| r.abs() < 0.01)
        .map(|(v, _)| *v)
        .collect();
    let slipping: Vec<f64> = v
        .iter()
        .zip(rel)
        .filter(|(_, r)| r.abs() >= 0.01)
        .map(|(v, _)| *v)
        .collect();
    let slip_fraction = slipping.len() as f64 / v.len() as f64;
    assert!(
        (slip_fraction - beta).abs() < 0.025,
        "slip fraction {slip_fraction} for β = {beta}"
    );
    for s in &sticking {
        assert!(
            (s - speed).abs() < 0.01,
            "sticking at {s} m/s, bow at {speed}"
        );
    }
    let slip = median(slipping);
    let theory = -speed * (1.0 - beta) / beta;
    assert!(
        (slip / theory - 1.0).abs() < 0.1,
        "slipping at {slip} m/s, theory {theory}"
    );
}

#[test]
fn bowed_pitch_is_the_strings_own() {
    let (v, _) = bow(0.2, 0.2, 0.3, 0.0, 0.6);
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
    let f0 = a4_spec(0.2).fundamental_hz();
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
    let (along, normal) = erhu::engine::bow::directions(angle);
    let mut s = IdealString::new(a4_spec(0.122), FS, |_| 2e-4, FrictionLaw::default());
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
