//! The plugin's `process()` for the default patch at 48 kHz, through the CLAP ABI as a DAW
//! calls it (the entry linked in, the project's own host from `examples/clap_host/host.rs`):
//! blocks of 64 and 512 samples while a note is bowed, and while the voice is idle. Each
//! case also prints its real-time factor and share of one core. Then the worst case: the
//! distribution of per-block cost over a phrase of note-ons, legato slides, string changes,
//! model and damping switches (each a 20 ms crossfade that runs two models), where a block
//! that overruns is a dropout a musician hears.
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

/// The worst-case phrase at block 512: 24 s of playing in which every 0.5 s something
/// happens (a new stroke, a legato slide, a change of string) and every 2 s the model or the
/// damping preset switches. Timeline as (sample, event).
fn busy_phrase() -> Vec<(usize, Note)> {
    let s = |t: f64| (t * FS) as usize;
    let mut events = Vec::new();
    let keys = [69u8, 76, 62, 74, 81, 64, 71, 86];
    let settings: [(&str, f64); 6] = [
        ("model", 1.0),
        ("damping", 1.0),
        ("model", 2.0),
        ("damping", 0.0),
        ("model", 0.0),
        ("string", 0.0),
    ];
    for i in 0..48 {
        let t = 0.5 * i as f64;
        let key = keys[i % keys.len()];
        let next = keys[(i + 1) % keys.len()];
        if i % 3 == 2 {
            // A legato slide: the next note starts before this one ends.
            events.push((s(t), Note::On { key, velocity: 0.7 }));
            events.push((
                s(t + 0.25),
                Note::On {
                    key: next,
                    velocity: 0.7,
                },
            ));
            events.push((s(t + 0.3), Note::Off { key }));
            events.push((s(t + 0.45), Note::Off { key: next }));
        } else {
            events.push((s(t), Note::On { key, velocity: 0.9 }));
            events.push((s(t + 0.45), Note::Off { key }));
        }
        if i % 4 == 1 {
            let (id, value) = settings[(i / 4) % settings.len()];
            events.push((s(t + 0.2), Note::Param { id, value }));
        }
    }
    events.sort_by_key(|e| e.0);
    events
}

/// Per-block cost of the busy phrase: each block's minimum over several runs (its own
/// cost, with the shared machine's interruptions taken out), then their median, 99.9th
/// percentile and maximum; and the largest single block of any run, interruptions and all.
fn worst_case(_c: &mut Criterion) {
    let block = 512;
    let phrase = busy_phrase();
    let total = (24.5 * FS) as usize;
    let blocks = total.div_ceil(block);
    let runs = 5;
    let mut least = vec![f64::INFINITY; blocks];
    let mut raw_max = 0.0f64;
    for _ in 0..runs {
        let mut p = instance(block);
        let mut out = vec![0.0f32; block];
        let mut next = 0;
        let mut events = Vec::new();
        for (b, least) in least.iter_mut().enumerate() {
            let start = b * block;
            events.clear();
            while next < phrase.len() && phrase[next].0 < start + block {
                events.push(((phrase[next].0 - start) as u32, phrase[next].1));
                next += 1;
            }
            let t = Instant::now();
            p.process(&events, &mut out);
            let dt = t.elapsed().as_secs_f64();
            *least = least.min(dt);
            raw_max = raw_max.max(dt);
        }
    }
    let mut sorted = least.clone();
    sorted.sort_by(f64::total_cmp);
    let q = |f: f64| sorted[((sorted.len() - 1) as f64 * f).round() as usize];
    let (median, p999, max) = (q(0.5), q(0.999), sorted[sorted.len() - 1]);
    let budget = block as f64 / FS;
    let worst_block = least.iter().position(|&v| v == max).unwrap_or(0);
    eprintln!(
        "worst case, block {block}, {blocks} blocks, least of {runs} runs: median {:.0} µs, \
         99.9th percentile {:.0} µs, max {:.0} µs ({:.2}x the median, block {worst_block} at \
         {:.2} s); the budget is {:.0} µs, so the worst block uses {:.0}% of it; largest block \
         of any run {:.0} µs",
        median * 1e6,
        p999 * 1e6,
        max * 1e6,
        max / median,
        (worst_block * block) as f64 / FS,
        budget * 1e6,
        100.0 * max / budget,
        raw_max * 1e6,
    );
}

criterion_group!(benches, process, worst_case);
criterion_main!(benches);
