//! `erhu play`'s speed: a one-minute piece (the demo piece, `assets/jasmine.mid`, three times
//! over) played through the plugin's player with the microphone pair, the samples handed to a
//! sink that keeps only their peak, on one core; then two such pieces on two threads at once
//! (as `erhu play --out-dir` renders two files) beside the two one after the other. Prints
//! each case's real-time factor; the goal is 10x real time on one core, and two files on two
//! cores in close to half the time of one after the other.
//! Run with `cargo bench --bench play`.

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use erhu::engine::performer::Controls;
use erhu::engine::tuning::Tuning;
use erhu::modal::asset::{ModalAsset, ValidAsset};
use erhu::offline::midi::{self, Timed, Timeline};
use erhu::offline::play::{PlaySettings, play};

const FS: f64 = 48_000.0;
/// Times the demo piece is played in a row.
const REPEATS: u64 = 3;

/// The demo piece `REPEATS` times over, each a second after the last ends.
fn piece() -> Timeline {
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/jasmine.mid"))
        .expect("the demo piece");
    let once = midi::read(&bytes, FS, None).expect("it reads");
    let gap = once.end + FS as u64;
    let mut t = Timeline {
        tracks: once.tracks,
        tempi: once.tempi.clone(),
        ..Timeline::default()
    };
    for r in 0..REPEATS {
        t.messages.extend(once.messages.iter().map(|m| Timed {
            sample: m.sample + r * gap,
            bytes: m.bytes,
        }));
        t.end = once.end + r * gap;
        t.notes += once.notes;
    }
    t
}

fn settings() -> PlaySettings {
    PlaySettings {
        sample_rate: FS,
        controls: Controls::default(),
        level: 0.5,
        tail: 1.0,
        tuning: Tuning::equal(440.0),
        mapping: erhu::engine::mapping::Mapping::default(),
    }
}

/// Plays the piece, returning the samples played.
fn play_once(asset: &ValidAsset, t: &Timeline) -> u64 {
    let mut peak = 0.0f32;
    let played = play(
        asset,
        t,
        &settings(),
        |y| {
            peak = peak.max(y[0].abs()).max(y[1].abs());
            Ok(())
        },
        |_, _| {},
    )
    .expect("it plays");
    assert!(peak.is_finite());
    played.samples
}

fn bench(c: &mut Criterion) {
    let asset = ModalAsset::embedded();
    let t = piece();
    let seconds = play_once(&asset, &t) as f64 / FS;
    let mut g = c.benchmark_group("play");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(30));
    let one = || {
        play_once(&asset, &t);
    };
    let cases: [(&str, f64, &dyn Fn()); 3] = [
        ("one piece, one core", 1.0, &one),
        ("two pieces, one after the other", 2.0, &|| {
            one();
            one();
        }),
        ("two pieces, two threads", 2.0, &|| {
            std::thread::scope(|s| {
                s.spawn(one);
                s.spawn(one);
            })
        }),
    ];
    for (name, pieces, run) in cases {
        g.bench_function(name, |b| {
            b.iter_custom(|runs| {
                let start = Instant::now();
                for _ in 0..runs {
                    run();
                }
                let e = start.elapsed();
                let per = e.as_secs_f64() / runs as f64;
                println!(
                    "{name}: {per:.2} s for {pieces} x {seconds:.1} s of music, {:.1}x real time",
                    pieces * seconds / per
                );
                e
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
