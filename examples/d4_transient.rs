//! Exploration of the bowed D4's transient (figs. 17-19), coupled against uncoupled: the
//! FEM modes near its partials, how fast the bow-point velocity repeats period to period, the
//! spectral lines near each harmonic of the receiver, the bow-point velocity along and across
//! the bow and the outer string, envelopes per harmonic and their beat modulation, and the
//! strings' mode energies. `cargo run --release --example d4_transient -- DURATION_S`
use erhu::engine::segment::Axis;
use erhu::engine::voice::Model;
use erhu::modal::asset::ModalAsset;
use erhu::model::StringId;
use erhu::offline::observe::render_observed;
use erhu::offline::render::{RenderSettings, render};
use std::f64::consts::TAU;

/// Complex amplitude of `x` at `f` around each sample, Hann window of `w` samples, every
/// `hop` samples: (time of the window centre, |a|, arg a), amplitude-normalised.
fn demod(x: &[f64], fs: f64, f: f64, w: usize, hop: usize) -> Vec<(f64, f64, f64)> {
    let win: Vec<f64> = (0..w)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / w as f64).cos())
        .collect();
    let norm: f64 = win.iter().sum::<f64>() / 2.0;
    let mut out = Vec::new();
    let mut s = 0;
    while s + w <= x.len() {
        let (mut re, mut im) = (0.0, 0.0);
        for j in 0..w {
            let ph = TAU * f * (s + j) as f64 / fs;
            re += win[j] * x[s + j] * ph.cos();
            im -= win[j] * x[s + j] * ph.sin();
        }
        out.push((
            (s + w / 2) as f64 / fs,
            (re * re + im * im).sqrt() / norm,
            im.atan2(re),
        ));
        s += hop;
    }
    out
}

fn pitch(x: &[f64], fs: f64, near: f64) -> f64 {
    erhu::figures::measure::pitch(x, fs, near).0
}

/// Period-to-period RMS difference / RMS, per period.
fn period_err(x: &[f64], fs: f64, f0: f64) -> Vec<(f64, f64)> {
    let p = fs / f0;
    let lag = p.round() as usize;
    let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
    let steady = rms(&x[x.len() / 2..]);
    let at = |t: f64| {
        let i = t.floor() as usize;
        let u = t - i as f64;
        x[i] * (1.0 - u) + x[(i + 1).min(x.len() - 1)] * u
    };
    let periods = ((x.len() as f64 - 1.0) / p).floor() as usize - 1;
    (0..periods)
        .map(|k| {
            let st = k as f64 * p;
            let d: Vec<f64> = (0..lag)
                .map(|j| at(st + p + j as f64) - at(st + j as f64))
                .collect();
            (st / fs, rms(&d) / steady)
        })
        .collect()
}

fn main() {
    let dur: f64 = std::env::args()
        .nth(1)
        .map_or(1.0, |a| a.parse().expect("duration"));
    let asset = ModalAsset::embedded();
    for m in asset
        .full_modes
        .iter()
        .filter(|m| (250.0..1400.0).contains(&m.freq_hz))
    {
        println!(
            "FEM mode {:8.2} Hz  {:>14}  inner {:.3} outer {:.3}",
            m.freq_hz, m.dominant, m.string_share[0], m.string_share[1]
        );
    }
    let fs = 48_000.0;
    let s = RenderSettings {
        string: StringId::Inner,
        duration: dur,
        ..RenderSettings::paper(Model::Coupled)
    };
    let (mut rc, mut vc) = (Vec::new(), Vec::new());
    let (_, normal) = erhu::engine::bow::directions(s.bow_angle);
    let mut perp_c = Vec::new();
    let mut outer_v: Vec<[f64; 2]> = Vec::new();
    // Mode energies of the outer (unbowed) and inner strings, y and z summed, n = 1..4.
    let mut e_out: Vec<[f64; 5]> = Vec::new();
    let mut e_in: Vec<[f64; 5]> = Vec::new();
    render_observed(&asset, &s, None, |row, model| {
        rc.push(row.receiver_vel);
        vc.push(row.vel_bow);
        perp_c.push(normal[0] * row.vel[0] + normal[1] * row.vel[1]);
        outer_v.push(Axis::TRANSVERSE.map(|axis| {
            let seg = model.segment(StringId::Outer, axis);
            erhu::engine::segment::Segment::dot(&seg.point_shape(0.3 * seg.spec.length), &seg.v)
        }));
        for (string, store) in [(StringId::Outer, &mut e_out), (StringId::Inner, &mut e_in)] {
            let mut e = [0.0; 5];
            for axis in Axis::TRANSVERSE {
                let seg = model.segment(string, axis);
                for n in 0..seg.active_modes() {
                    let en = 0.5 * (seg.v[n].powi(2) + seg.omega[n].powi(2) * seg.x[n].powi(2));
                    if n < 4 {
                        e[n] += en;
                    }
                    e[4] += en;
                }
            }
            store.push(e);
        }
    })
    .unwrap();
    let (mut ru, mut vu) = (Vec::new(), Vec::new());
    let mut perp_u = Vec::new();
    render(
        &asset,
        &RenderSettings {
            model: Model::Uncoupled,
            ..s
        },
        |r| {
            ru.push(r.receiver_vel);
            vu.push(r.vel_bow);
            perp_u.push(normal[0] * r.vel[0] + normal[1] * r.vel[1]);
        },
    )
    .unwrap();
    let half = vc.len() / 2;
    let f0c = pitch(&vc[half..], fs, 293.66);
    let f0u = pitch(&vu[half..], fs, 293.66);
    println!(
        "pitch coupled {f0c:.3} Hz (3f0 {:.3}), uncoupled {f0u:.3} Hz (3f0 {:.3})",
        3.0 * f0c,
        3.0 * f0u
    );
    for (name, v, f0) in [("coupled", &vc, f0c), ("uncoupled", &vu, f0u)] {
        let e = period_err(v, fs, f0);
        let last_over = |tol: f64| {
            e.iter()
                .rposition(|p| p.1 >= tol)
                .map_or(0.0, |k| e[(k + 1).min(e.len() - 1)].0)
        };
        println!(
            "{name}: bow-vel periodic (period-to-period) to 20% from {:.3} s, 5% from {:.3} s, 2% from {:.3} s, 1% from {:.3} s",
            last_over(0.2),
            last_over(0.05),
            last_over(0.02),
            last_over(0.01)
        );
        let line: Vec<String> = e
            .iter()
            .step_by(((0.02 * f0) as usize).max(1))
            .map(|p| format!("{:.0}:{:.3}", 1e3 * p.0, p.1))
            .collect();
        println!("  err(t ms) {}", line.join(" "));
    }
    // Spectral lines near each harmonic over the steady part, every signal.
    let from = (0.2 * fs) as usize;
    let oy: Vec<f64> = outer_v.iter().map(|v| v[0]).collect();
    let oz: Vec<f64> = outer_v.iter().map(|v| v[1]).collect();
    for (name, x, f0) in [
        ("coupled receiver", &rc, f0c),
        ("coupled v_along", &vc, f0c),
        ("coupled v_perp", &perp_c, f0c),
        ("coupled outer y at 0.3L", &oy, f0c),
        ("coupled outer z at 0.3L", &oz, f0c),
        ("uncoupled receiver", &ru, f0u),
        ("uncoupled v_along", &vu, f0u),
        ("uncoupled v_perp", &perp_u, f0u),
    ] {
        let w = &x[from..];
        for k in 1..=4 {
            let c = k as f64 * f0;
            let freqs: Vec<f64> = (0..601).map(|i| c - 15.0 + 0.05 * i as f64).collect();
            let p = erhu::figures::measure::hann_power(w, fs, &freqs);
            let mx = p.iter().copied().fold(0.0, f64::max);
            let peaks: Vec<String> = (1..p.len() - 1)
                .filter(|&i| p[i] > p[i - 1] && p[i] >= p[i + 1] && p[i] > 1e-3 * mx)
                .map(|i| {
                    format!(
                        "{:.2}:{:.1}dB({:.2e})",
                        freqs[i],
                        10.0 * (p[i] / mx).log10(),
                        (4.0 * p[i]).sqrt()
                    )
                })
                .collect();
            println!("LINES {name} near {k} f0 = {c:.2}: {}", peaks.join(" "));
        }
    }
    // Beat modulation of each harmonic's envelope, 40 ms Hann every 5 ms.
    use erhu::figures::measure::{band_envelope, modulation};
    let (w, hop) = ((0.04 * fs) as usize, 240usize);
    for (a, b) in [(0.25, 1.0), (0.25, 2.0), (0.5, 2.0)] {
        if b > dur + 1e-9 {
            continue;
        }
        for (name, x, f0) in [
            ("coupled receiver", &rc, f0c),
            ("uncoupled receiver", &ru, f0u),
            ("coupled v_along", &vc, f0c),
            ("uncoupled v_along", &vu, f0u),
            ("coupled v_perp", &perp_c, f0c),
            ("uncoupled v_perp", &perp_u, f0u),
        ] {
            let seg = &x[(a * fs) as usize..(b * fs) as usize];
            let mut parts = Vec::new();
            for k in 1..=6 {
                let env = band_envelope(seg, fs, k as f64 * f0, w, hop);
                let m = modulation(&env, fs / hop as f64, 0.5, 20.0);
                parts.push(format!("{k}:{:.3}@{:.2}Hz", m.index, m.freq_hz));
            }
            // Whole-signal RMS per period.
            let p = (fs / f0).round() as usize;
            let env: Vec<f64> = seg
                .chunks_exact(p)
                .map(|c| (c.iter().map(|v| v * v).sum::<f64>() / p as f64).sqrt())
                .collect();
            let m = modulation(&env, f0, 0.5, 20.0);
            parts.push(format!("all:{:.3}@{:.2}Hz", m.index, m.freq_hz));
            println!("MOD {a:.2}-{b:.2} s {name}: {}", parts.join(" "));
        }
    }
    // Fine spectra of the receiver near the hybrid pair over successive windows.
    let freqs: Vec<f64> = (0..1601).map(|i| 840.0 + 0.05 * i as f64).collect();
    for (a, b) in [
        (0.0, 0.25),
        (0.05, 0.3),
        (0.1, 0.5),
        (0.25, 0.75),
        (0.5, 1.0),
    ] {
        if b > dur {
            continue;
        }
        for (name, x, f0) in [("coupled", &rc, f0c), ("uncoupled", &ru, f0u)] {
            let w = &x[(a * fs) as usize..(b * fs) as usize];
            let p = erhu::figures::measure::hann_power(w, fs, &freqs);
            // Local maxima above 1e-3 of the largest.
            let mx = p.iter().copied().fold(0.0, f64::max);
            let peaks: Vec<String> = (1..p.len() - 1)
                .filter(|&i| p[i] > p[i - 1] && p[i] >= p[i + 1] && p[i] > 1e-3 * mx)
                .map(|i| format!("{:.2}Hz:{:.1}dB", freqs[i], 10.0 * (p[i] / mx).log10()))
                .collect();
            let at3 = 3.0 * f0;
            let total: f64 = p.iter().sum();
            let off: f64 = freqs
                .iter()
                .zip(&p)
                .filter(|(f, _)| (*f - at3).abs() > 4.0)
                .map(|(_, p)| p)
                .sum();
            println!(
                "{a:.2}-{b:.2} s {name}: off-3f0 share {:.3}; peaks {}",
                off / total,
                peaks.join(" ")
            );
        }
    }
    // Demodulated envelopes at each harmonic, 40 ms Hann, every 10 ms.
    let w = (0.04 * fs) as usize;
    let hop = (0.01 * fs) as usize;
    for (name, x, f0) in [("coupled", &rc, f0c), ("uncoupled", &ru, f0u)] {
        for k in 1..=6 {
            let d = demod(x, fs, k as f64 * f0, w, hop);
            let line: Vec<String> = d.iter().map(|p| format!("{:.1}", 1e3 * p.1)).collect();
            println!(
                "{name} |v_p| at {k} f0 (mm/s, 10 ms steps): {}",
                line.join(" ")
            );
        }
        let d = demod(x, fs, 3.0 * f0, w, hop);
        let line: Vec<String> = d.iter().map(|p| format!("{:.2}", p.2)).collect();
        println!("{name} phase at 3 f0: {}", line.join(" "));
    }
    for (name, x, f0) in [("coupled", &vc, f0c), ("uncoupled", &vu, f0u)] {
        for k in 1..=4 {
            let d = demod(x, fs, k as f64 * f0, w, hop);
            let line: Vec<String> = d.iter().map(|p| format!("{:.3}", p.1)).collect();
            println!("{name} |v_bow| at {k} f0 (m/s): {}", line.join(" "));
        }
    }
    for (name, e) in [("outer", &e_out), ("inner", &e_in)] {
        let line: Vec<String> = e
            .iter()
            .step_by(hop)
            .map(|p| format!("{:.2e}/{:.2e}/{:.2e}/{:.2e}", p[0], p[1], p[2], p[4]))
            .collect();
        println!(
            "{name} string mode energies n1/n2/n3/total every 10 ms: {}",
            line.join(" ")
        );
    }
}
