//! Per-sample cost of the engine: one sample of the coupled model with its full FEM body, as
//! a real-time factor at 48 kHz, beside this machine's multiply-add peak.
//! Run with `cargo bench --bench engine`. Each is measured twice: the plain scalar
//! reference loop and the kernel on the widest instruction set the CPU has (runtime
//! dispatch, `engine::simd`).
//!
//! What it measures on this project's machine, and what limits it, is in
//! `docs/benchmarks.md`. The scalar runs take the plain loops for the body and the string
//! segments alike.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings, Placement};
use erhu::engine::friction::FrictionLaw;
use erhu::engine::simd::{Isa, Simd, WithSimd};
use erhu::modal::asset::{Medium, ModalAsset, ValidAsset};
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;
use std::hint::black_box;

/// The paper's bow (section 4.3).
const PAPER_BOW: BowInput = BowInput {
    speed: 0.7,
    force: 1.46,
    angle: std::f64::consts::FRAC_PI_4,
};

/// The coupled model bowed on the outer string at the paper's bow past its attack, into
/// periodic stick-slip (the paper's 60 ms), with microphones at `mics` in air.
fn bowed(
    asset: &ValidAsset,
    lengths: [f64; 2],
    body_max_hz: f64,
    medium: Medium,
    mics: &[[f64; 3]],
) -> Coupled {
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: asset.strings[1].paper_bow_distance,
        lengths,
        damping: DampingPreset::Default,
        sample_rate: 48_000.0,
        body_max_hz,
        medium,
    };
    let mut model = Coupled::new(asset, &settings, FrictionLaw::default()).expect("coupled model");
    for (i, &at) in mics.iter().enumerate() {
        model.set_microphone(i, at).expect("microphone");
    }
    for _ in 0..4_800 {
        model.step(PAPER_BOW);
    }
    model
}

fn coupled(c: &mut Criterion) {
    let asset = ModalAsset::embedded();
    let mut g = c.benchmark_group("coupled");
    // One element = one sample: the real-time factor at 48 kHz is 20.8 µs over the time.
    g.throughput(Throughput::Elements(1));
    // Every body mode the sample rate allows and only those below 10 kHz, on open strings;
    // then every mode with the bowed string stopped a whole tone up (B4), as most notes
    // are: its nut rows leave the body pass (12 rows of 16).
    let open = [asset.strings[0].length, asset.strings[1].length];
    let stopped = [open[0], open[1] * 2f64.powf(-2.0 / 12.0)];
    // An octave up: the stopped string steps half its modes. Last, the harmonic A5: the open
    // string with a light finger at its middle (the touched point's extra sums).
    let octave = [open[0], open[1] * 0.5];
    for (body_max_hz, lengths, note) in [
        (f64::INFINITY, open, "open A4"),
        (10_000.0, open, "open A4"),
        (f64::INFINITY, stopped, "stopped B4"),
        (f64::INFINITY, octave, "stopped A5"),
        (f64::INFINITY, open, "harmonic A5"),
    ] {
        let mut model = bowed(&asset, lengths, body_max_hz, Medium::Vacuum, &[]);
        if note.starts_with("harmonic") {
            model.place(&Placement {
                touch: Some(0.5 * open[1]),
                ..model.placement()
            });
            model.set_touch_damping(2.0);
        }
        for isa in [Isa::Scalar, Isa::detect()] {
            model.set_isa(isa);
            g.bench_function(
                format!(
                    "one sample {}, {note}, paper body ({} modes to {body_max_hz} Hz)",
                    isa.name(),
                    model.body_modes()
                ),
                |b| b.iter(|| black_box(model.step(black_box(PAPER_BOW)))),
            );
        }
    }
    g.finish();
}

/// The body in air with its microphones beside the body in vacuo, in one run: open A4, every
/// body mode, the widest instruction set; two microphones (the measure: at most 15%
/// more) and the plugin's mid-side pair (three).
fn air(c: &mut Criterion) {
    let asset = ModalAsset::embedded();
    let mut g = c.benchmark_group("air");
    g.throughput(Throughput::Elements(1));
    let pair = erhu::engine::output::MicPair::default().positions();
    let two = [[-0.25, 0.0, 1.0], [0.25, 0.0, 1.0]];
    let runs: [(&str, Medium, &[[f64; 3]]); 3] = [
        ("in vacuo", Medium::Vacuum, &[]),
        ("in air, two microphones", Medium::Air, &two),
        (
            "in air, the plugin's pair (three microphones)",
            Medium::Air,
            &pair,
        ),
    ];
    let open = [asset.strings[0].length, asset.strings[1].length];
    for (what, medium, mics) in runs {
        let mut model = bowed(&asset, open, f64::INFINITY, medium, mics);
        g.bench_function(format!("one sample, open A4, {what}"), |b| {
            b.iter(|| black_box(model.step(black_box(PAPER_BOW))))
        });
    }
    g.finish();
}

/// Twelve independent chains of f32 multiply-adds, `ROUNDS` deep: the most multiply-adds a
/// core of this machine does per nanosecond on the instruction set, the floor any mode
/// update built of them stands on (`docs/benchmarks.md`, "What limits the speed").
struct FmaPeak {
    seed: f32,
}

const CHAINS: usize = 12;
const ROUNDS: usize = 1_000;

impl WithSimd for FmaPeak {
    type Output = f32;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f32 {
        let (m, c) = (simd.splat_f32s(0.999_9), simd.splat_f32s(self.seed));
        // Distinct starts: identical chains would be merged into one by the compiler.
        let mut acc = [simd.splat_f32s(0.0); CHAINS];
        for (i, a) in acc.iter_mut().enumerate() {
            *a = simd.splat_f32s(i as f32 * self.seed);
        }
        for _ in 0..ROUNDS {
            for a in acc.iter_mut() {
                *a = simd.mul_add_e_f32s(*a, m, c);
            }
        }
        let mut sum = simd.splat_f32s(0.0);
        for a in acc {
            sum = simd.add_f32s(sum, a);
        }
        simd.reduce_sum_f32s(sum)
    }
}

fn fma_peak(c: &mut Criterion) {
    let isa = Isa::detect();
    let mut g = c.benchmark_group("peak");
    g.throughput(Throughput::Elements(
        (CHAINS * ROUNDS * isa.f32_lanes()) as u64,
    ));
    g.bench_function(
        format!("f32 multiply-adds {} (per element: one lane)", isa.name()),
        |b| {
            b.iter(|| {
                isa.dispatch(
                    FmaPeak {
                        seed: black_box(1e-4),
                    },
                    |p| {
                        let mut acc: [f32; CHAINS] = std::array::from_fn(|i| i as f32 * p.seed);
                        for _ in 0..ROUNDS {
                            for a in acc.iter_mut() {
                                *a = a.mul_add(0.999_9, p.seed);
                            }
                        }
                        acc.iter().sum()
                    },
                )
            })
        },
    );
    g.finish();
}

/// Sums of a buffer (eight independent vector sums, so the reads, not the additions, bound
/// it): the bytes per nanosecond a core streams from L1 (16 KiB) and from L2 (128 KiB: four
/// times this machine's 32 KiB L1, a quarter of its 512 KiB L2), the floor of a pass whose
/// data do not stay in L1 (`docs/benchmarks.md`).
struct Stream<'a> {
    data: &'a [f32],
}

impl WithSimd for Stream<'_> {
    type Output = f32;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f32 {
        let (v, _) = S::as_simd_f32s(self.data);
        let mut acc = [simd.splat_f32s(0.0); 8];
        for chunk in v.chunks_exact(8) {
            for (a, x) in acc.iter_mut().zip(chunk) {
                *a = simd.add_f32s(*a, *x);
            }
        }
        let mut sum = simd.splat_f32s(0.0);
        for a in acc {
            sum = simd.add_f32s(sum, a);
        }
        simd.reduce_sum_f32s(sum)
    }
}

fn stream(c: &mut Criterion) {
    let isa = Isa::detect();
    let mut g = c.benchmark_group("peak");
    for (kib, level) in [(16, "L1"), (128, "L2")] {
        let bytes = kib * 1024;
        let data: Vec<f32> = (0..bytes / 4).map(|i| i as f32 * 1e-9).collect();
        g.throughput(Throughput::Bytes(bytes as u64));
        g.bench_function(format!("{level} reads {} ({kib} KiB)", isa.name()), |b| {
            b.iter(|| {
                isa.dispatch(
                    Stream {
                        data: black_box(&data),
                    },
                    |p| p.data.iter().sum(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, coupled, air, fma_peak, stream);
criterion_main!(benches);
