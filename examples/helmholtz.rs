//! Bows Kishi's ideal A4 string and prints the Helmholtz-motion measures: period, stick and
//! slip fractions, sticking and slipping velocities.
use erhu::engine::bow::BowInput;
use erhu::engine::friction::FrictionLaw;
use erhu::engine::kishi::{IdealString, IdealStringSpec};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let force = args.first().copied().unwrap_or(0.3);
    let beta = args.get(1).copied().unwrap_or(0.122);
    let speed = args.get(2).copied().unwrap_or(0.2);
    let fs = 48_000.0;
    let mu = 8363.0 * std::f64::consts::PI * (0.13e-3f64).powi(2);
    let spec = IdealStringSpec {
        length: 0.387,
        tension: 51.5,
        linear_density: mu,
        bow_position: beta * 0.387,
    };
    let mut s = IdealString::new(spec, fs, |_| 2e-4, FrictionLaw::default());
    let n = (fs * 0.6) as usize;
    let mut v = Vec::with_capacity(n);
    let mut rel = Vec::with_capacity(n);
    for _ in 0..n {
        let o = s.step(BowInput {
            speed,
            force,
            angle: 0.0,
        });
        v.push(o.velocity[0]);
        rel.push(o.relative_velocity);
    }
    let tail = &v[n - (fs * 0.1) as usize..];
    let rtail = &rel[n - (fs * 0.1) as usize..];
    let stick: Vec<f64> = tail
        .iter()
        .zip(rtail)
        .filter(|(_, r)| r.abs() < 0.01)
        .map(|(v, _)| *v)
        .collect();
    let slip: Vec<f64> = tail
        .iter()
        .zip(rtail)
        .filter(|(_, r)| r.abs() >= 0.01)
        .map(|(v, _)| *v)
        .collect();
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
    let min = tail.iter().copied().fold(f64::INFINITY, f64::min);
    if std::env::var("DUMP").is_ok() {
        for x in &tail[..220] {
            print!("{:.2} ", x);
        }
        println!();
    }
    println!("modes {} f0 {:.2}", s.mode_count(), spec.fundamental_hz());
    println!(
        "slip fraction {:.4} (beta {beta}), stick velocity {:.4} (bow {speed}), slip mean {:.4} min {:.4} (theory {:.4})",
        slip.len() as f64 / tail.len() as f64,
        mean(&stick),
        mean(&slip),
        min,
        -speed * (1.0 - beta) / beta
    );
}
