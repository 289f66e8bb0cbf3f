//! Steps the coupled model for a fixed number of samples on one note, for counting
//! instructions under `valgrind --tool=callgrind` (repeatable on a shared machine, where
//! timings are not): `cargo build --release --example step_instructions`, then
//! `valgrind --tool=callgrind target/release/examples/step_instructions [semitones] [samples]`.
//! The bowed outer string is stopped `semitones` above A4 (default 12, A5). A third argument
//! `air` steps the body in air with two microphones (1 m in front, 0.5 m apart), so the two
//! counts give the microphones' cost; `pair`, with the plugin's mid-side pair (three);
//! `alone`, in air with two microphones but each mode damped alone (the asset's damping
//! between modes cleared), so `air` beside it gives that damping's cost.
//! `ERHU_ASSET=FILE` steps that asset instead of the embedded one.

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::modal::asset::ModalAsset;
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

fn main() {
    let mut args = std::env::args().skip(1);
    let semitones: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(12.0);
    let samples: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(20_000);
    let medium_arg = args.next();
    let pair = medium_arg.as_deref() == Some("pair");
    let alone = medium_arg.as_deref() == Some("alone");
    let in_air = pair || alone || medium_arg.as_deref() == Some("air");
    let mut asset = match std::env::var_os("ERHU_ASSET") {
        Some(path) => ModalAsset::load(std::path::Path::new(&path)).expect("the asset"),
        None => ModalAsset::embedded(),
    };
    if alone {
        let mut bare = asset.into_inner();
        if let Some(air) = bare.air.as_mut() {
            air.cross_damping.clear();
        }
        asset = bare
            .validated()
            .expect("the asset without its damping between modes");
    }
    let open = [asset.strings[0].length, asset.strings[1].length];
    let settings = CoupledSettings {
        bowed: StringId::Outer,
        bow_position: 0.2 * open[1] * (-semitones / 12.0).exp2(),
        lengths: [open[0], open[1] * (-semitones / 12.0).exp2()],
        damping: DampingPreset::Default,
        sample_rate: 48_000.0,
        body_max_hz: f64::INFINITY,
        medium: if in_air {
            erhu::modal::asset::Medium::Air
        } else {
            erhu::modal::asset::Medium::Vacuum
        },
    };
    let mut model = Coupled::new(&asset, &settings, Default::default()).expect("coupled model");
    if pair {
        let mics = erhu::engine::output::MicPair::default();
        for (i, at) in mics.positions().into_iter().enumerate() {
            model.set_microphone(i, at).expect("microphone");
        }
    } else if in_air {
        for (i, x) in [-0.25, 0.25].into_iter().enumerate() {
            model.set_microphone(i, [x, 0.0, 1.0]).expect("microphone");
        }
    }
    let bow = BowInput {
        speed: 0.3,
        force: 0.3,
        angle: 0.0,
    };
    let mut sum = 0.0;
    for _ in 0..samples {
        let out = model.step(bow);
        sum += out.receiver_velocity + out.pressure[0] + out.pressure[1];
    }
    let body_modes = match (in_air, asset.air.as_ref()) {
        (true, Some(air)) => air.body.omega.len(),
        _ => asset.body.omega.len(),
    };
    println!(
        "{samples} samples, {semitones} semitones up, {body_modes} body modes: receiver sum {sum:e}"
    );
}
