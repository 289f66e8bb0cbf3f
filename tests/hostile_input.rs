//! Hostile input. The asset loader and the plugin's state loader each take 10,000 mutated
//! inputs (truncations, flipped bytes, huge and malformed length fields, values replaced by
//! huge or non-finite numbers and by the wrong JSON types) from a fixed seed: never a panic,
//! always a clear error or a valid result, and the instrument plays on whatever it accepted.
//! The asset loader, ours, never allocates more than the input could hold; the plugin's
//! state framing is nice-plug's (see `the_plugin_survives_hostile_states`).

#[path = "../examples/clap_host/host.rs"]
#[allow(dead_code)]
mod host;

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::modal::asset::{AssetError, ModalAsset};
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use serde_json::Value;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::sync::OnceLock;

/// The system allocator, noting the largest single request this thread makes while armed.
struct Largest;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            LARGEST.with(|m| m.set(m.get().max(size)));
        }
    });
}

// SAFETY: every call is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Largest = Largest;

/// Runs `f`, returning its result and the largest single allocation it made on this thread.
fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.with(|m| m.set(0));
    ARMED.with(|a| a.set(true));
    let out = f();
    ARMED.with(|a| a.set(false));
    (out, LARGEST.with(Cell::get))
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        // CI runs the same cases every time; change the seed to explore new ones.
        rng_seed: RngSeed::Fixed(0x05ee_da11),
        failure_persistence: None,
        ..Config::default()
    })
}

/// What replaces a JSON value: the wrong types, and numbers no physical quantity has.
fn hostile_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        Just(Value::Bool(true)),
        Just(Value::String("x".into())),
        Just(Value::String("NaN".into())),
        Just(Value::Array(vec![])),
        Just(Value::Object(Default::default())),
        Just(serde_json::json!(1e308)),
        Just(serde_json::json!(-1e308)),
        Just(serde_json::json!(0.0)),
        Just(serde_json::json!(-1.0)),
        Just(serde_json::json!(u64::MAX)),
        Just(serde_json::json!(i64::MIN)),
        Just(serde_json::json!(1e-320)),
    ]
}

/// Paths to every leaf of `v` (object keys and array indices), in document order.
fn leaves(v: &Value, path: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                path.push(Step::Key(k.clone()));
                leaves(x, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Step::Index(i));
                leaves(x, path, out);
                path.pop();
            }
        }
        _ => out.push(path.clone()),
    }
}

#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match s {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Index(i) => &mut v[*i],
    })
}

/// A payload in a correct header, so the payload checks themselves are reached.
fn rewrap(payload: &[u8]) -> Vec<u8> {
    let fnv = payload.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    });
    let mut out = format!(
        "ERHU-MODAL-ASSET {} {} {fnv:016x}\n",
        erhu::modal::asset::FORMAT_VERSION,
        payload.len()
    )
    .into_bytes();
    out.extend_from_slice(payload);
    out
}

struct AssetFile {
    bytes: Vec<u8>,
    payload: Value,
    leaves: Vec<Vec<Step>>,
}

fn asset_file() -> &'static AssetFile {
    static F: OnceLock<AssetFile> = OnceLock::new();
    F.get_or_init(|| {
        let bytes = ModalAsset::embedded().to_bytes();
        let start = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
        let payload: Value = serde_json::from_slice(&bytes[start..]).unwrap();
        let mut paths = Vec::new();
        leaves(&payload, &mut Vec::new(), &mut paths);
        AssetFile {
            bytes,
            payload,
            leaves: paths,
        }
    })
}

/// Loads `bytes` as an asset: an error that names its reason, or an asset the engine runs
/// on (finite for 256 samples of bowing); and the loader's largest allocation within what
/// the input could hold (twice its length, for a vector's growth by doubling, and 64 KiB of
/// parser state).
fn check_asset(bytes: &[u8]) -> Result<(), TestCaseError> {
    let (loaded, largest) = largest_allocation(|| ModalAsset::from_bytes(bytes));
    prop_assert!(
        largest <= 2 * bytes.len() + 65_536,
        "a {}-byte input allocated {largest} bytes at once",
        bytes.len()
    );
    match loaded {
        Err(e) => {
            let message = e.to_string();
            prop_assert!(!message.is_empty());
            if let AssetError::Io(_) = e {
                prop_assert!(false, "a byte slice cannot fail to read: {message}");
            }
        }
        Ok(asset) => {
            let settings = CoupledSettings {
                bowed: StringId::Outer,
                bow_position: asset.strings[1].paper_bow_distance,
                lengths: [asset.strings[0].length, asset.strings[1].length],
                damping: DampingPreset::Default,
                sample_rate: 48_000.0,
                body_max_hz: 10_000.0,
                medium: erhu::modal::asset::Medium::Vacuum,
            };
            let mut model = Coupled::new(&asset, &settings, Default::default())
                .map_err(|e| TestCaseError::fail(format!("valid asset, no model: {e}")))?;
            for _ in 0..256 {
                let o = model.step(BowInput {
                    speed: 0.3,
                    force: 0.5,
                    angle: 0.0,
                });
                prop_assert!(o.receiver_velocity.is_finite(), "{o:?}");
            }
        }
    }
    Ok(())
}

#[test]
fn the_asset_loader_survives_hostile_files() {
    let file = asset_file();
    let n = file.bytes.len();
    // Truncations anywhere.
    runner(2500)
        .run(&(0..n), |cut| check_asset(&file.bytes[..cut]))
        .unwrap();
    // Flipped bytes, header and payload alike.
    let flips = prop::collection::vec((0..n, 1u8..=255), 1..8);
    runner(2500)
        .run(&flips, |flips| {
            let mut b = file.bytes.clone();
            for (i, x) in flips {
                b[i] ^= x;
            }
            check_asset(&b)
        })
        .unwrap();
    // Header fields: huge, negative, fractional or garbage lengths and versions.
    let field = prop_oneof![
        Just("18446744073709551615".to_string()),
        Just("99999999999999999999999".to_string()),
        Just("-1".to_string()),
        Just("1e30".to_string()),
        Just(String::new()),
        "[0-9a-f]{1,20}",
    ];
    runner(2500)
        .run(&(0..3usize, field), |(which, value)| {
            let end = file.bytes.iter().position(|&b| b == b'\n').unwrap();
            let header = std::str::from_utf8(&file.bytes[..end]).unwrap();
            let mut fields: Vec<String> = header.split(' ').map(str::to_string).collect();
            fields[1 + which] = value;
            let mut b = fields.join(" ").into_bytes();
            b.extend_from_slice(&file.bytes[end..]);
            check_asset(&b)
        })
        .unwrap();
    // Payload values replaced, under a correct header: the payload's own checks.
    runner(2500)
        .run(&(0..file.leaves.len(), hostile_value()), |(leaf, value)| {
            let mut payload = file.payload.clone();
            *at(&mut payload, &file.leaves[leaf]) = value.clone();
            check_asset(&rewrap(&serde_json::to_vec(&payload).unwrap()))
                .map_err(|e| TestCaseError::fail(format!("{:?} = {value}: {e}", file.leaves[leaf])))
        })
        .unwrap();
}

fn instance() -> host::Instance {
    // SAFETY: the entry is a static of the linked plugin crate.
    unsafe { host::Instance::new(&erhu::plugin::clap_entry, c"erhu (linked)", 48_000.0, 512) }
        .expect("the plugin activates")
}

/// A hostile state handed to the plugin: it is accepted or refused without a panic (a panic
/// inside the CLAP call would abort this test binary), and the plugin then plays a note with
/// finite output under its limit, and saves a state it accepts back.
fn check_state(inst: &RefCell<host::Instance>, bytes: &[u8]) -> Result<(), TestCaseError> {
    let mut inst = inst.borrow_mut();
    inst.load_state(bytes);
    let mut out = vec![0.0f32; 512];
    inst.process(
        &[(
            0,
            host::Note::On {
                key: 69,
                velocity: 0.8,
            },
        )],
        &mut out,
    );
    inst.process(&[(0, host::Note::Off { key: 69 })], &mut out);
    prop_assert!(out.iter().all(|y| y.is_finite() && y.abs() <= 8.0));
    let saved = inst.save_state();
    prop_assert!(saved.is_some(), "the plugin cannot save its state");
    prop_assert!(inst.load_state(&saved.unwrap()), "its own state is refused");
    Ok(())
}

/// The plugin's state, as nice-plug frames it for CLAP: a little-endian u64 length, then
/// the JSON of the parameters. 10,000 mutations of a saved state: never a panic, and the
/// plugin plays on. The framing is nice-plug's: it reserves the length its header claims
/// before reading (up to 256 MiB, its guard against worse), which this project's code cannot
/// change; the largest allocation for a 64 MiB claim on a short stream is measured and
/// printed, not asserted.
#[test]
fn the_plugin_survives_hostile_states() {
    let inst = RefCell::new(instance());
    let saved = inst.borrow().save_state().expect("a state");
    assert!(inst.borrow().load_state(&saved), "its own state is refused");
    let n = saved.len();
    let json: Value = serde_json::from_slice(&saved[8..]).expect("the state is JSON");
    let mut paths = Vec::new();
    leaves(&json, &mut Vec::new(), &mut paths);
    let frame = |body: &[u8]| {
        let mut b = (body.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(body);
        b
    };
    runner(2500)
        .run(&(0..n), |cut| check_state(&inst, &saved[..cut]))
        .unwrap();
    let flips = prop::collection::vec((0..n, 1u8..=255), 1..8);
    runner(2500)
        .run(&flips, |flips| {
            let mut b = saved.clone();
            for (i, x) in flips {
                b[i] ^= x;
            }
            check_state(&inst, &b)
        })
        .unwrap();
    runner(2500)
        .run(&any::<u64>(), |length| {
            let mut b = saved.clone();
            b[..8].copy_from_slice(&length.to_le_bytes());
            check_state(&inst, &b)
        })
        .unwrap();
    runner(2500)
        .run(&(0..paths.len(), hostile_value()), |(leaf, value)| {
            let mut j = json.clone();
            *at(&mut j, &paths[leaf]) = value;
            check_state(&inst, &frame(&serde_json::to_vec(&j).unwrap()))
        })
        .unwrap();
    let mut claim = (64u64 << 20).to_le_bytes().to_vec();
    claim.extend_from_slice(b"{}");
    let (_, largest) = largest_allocation(|| inst.borrow().load_state(&claim));
    eprintln!(
        "nice-plug's state loader: a 10-byte stream claiming 64 MiB allocated {largest} bytes at once"
    );
}
