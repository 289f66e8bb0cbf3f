//! The plugin's `process()` for the default patch at 48 kHz, through the CLAP ABI as a DAW
//! calls it (the entry linked in, the project's own host from `examples/clap_host/host.rs`):
//! blocks of 64 and 512 samples while a note is bowed, and while the voice is idle. Each
//! case also prints its real-time factor and share of one core.
//! Run with `cargo bench --bench process`.

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use std::time::Instant;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use host::{Instance, Note};

const FS: f64 = 48_000.0;

/// An instance bowing A4 (open outer string) at the default patch, past the attack.
fn bowing(block: usize) -> Instance {
    let mut p = instance(block);
    let mut out = vec![0.0f32; block];
    p.process(
        &[(
            0,
            Note::On {
                key: 69,
                velocity: 0.8,
            },
        )],
        &mut out,
    );
    for _ in 0..(FS as usize / block) {
        p.process(&[], &mut out);
    }
    p
}

fn instance(block: usize) -> Instance {
    // SAFETY: the entry is a static of the linked plugin crate.
    unsafe { Instance::new(&erhu::plugin::clap_entry, c"erhu (linked)", FS, block) }
        .expect("the plugin activates")
}

/// Real-time factor of `blocks` calls on `p`, measured directly (criterion's estimate is
/// the per-call time; this states it the way a DAW user reads it).
fn real_time_factor(p: &mut Instance, block: usize, blocks: usize) -> f64 {
    let mut out = vec![0.0f32; block];
    let t = Instant::now();
    for _ in 0..blocks {
        p.process(&[], &mut out);
    }
    (blocks * block) as f64 / FS / t.elapsed().as_secs_f64()
}

fn process(c: &mut Criterion) {
    let mut g = c.benchmark_group("process");
    for block in [64, 512] {
        // One element = one sample; the real-time factor is (elements/s) / 48,000.
        g.throughput(Throughput::Elements(block as u64));
        let mut p = bowing(block);
        let mut out = vec![0.0f32; block];
        g.bench_function(format!("bowing A4, block {block}"), |b| {
            b.iter(|| p.process(&[], &mut out))
        });
        let rt = real_time_factor(&mut p, block, (2.0 * FS) as usize / block);
        eprintln!(
            "bowing, block {block}: {rt:.1}x real time, {:.1}% of one core",
            100.0 / rt
        );
        let mut idle = instance(block);
        g.bench_function(format!("idle, block {block}"), |b| {
            b.iter(|| idle.process(&[], &mut out))
        });
    }
    g.finish();
}

criterion_group!(benches, process);
criterion_main!(benches);
