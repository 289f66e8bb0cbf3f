//! The bowed coupled string's steady state against the sample rate and the attack: for the
//! modal body at 48-384 kHz, the output's level in 0.5 s windows over 8 s, the sounding
//! frequency and the slips per period. Each state is steady and converged in the step, but
//! a note has more than one: the open D4 in air from an abrupt start is in Helmholtz motion
//! at every rate (-23.4 to -23.6 dB); with the bow's speed ramped over 0.05 s it settles in
//! double slip at 96 to 384 kHz (10 cents flat, -22.2 dB) and in Helmholtz motion at 48.
//! `cargo run --release --example rate_convergence -- [outer|inner] [air|vacuum] [RAMP_S]`
//! (bow 0.5 m/s, 1 N, a tenth of the string from the bridge; in air the output is the
//! pressure 1 m in front of the skin, in vacuo the bridge force.)
use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::figures::measure::{pitch, rms};
use erhu::modal::asset::{Medium, ModalAsset};
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

const SECONDS: f64 = 8.0;
const WINDOW: f64 = 0.5;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize| args.get(i).map(String::as_str);
    let (bowed, nominal) = match arg(0) {
        Some("inner") => (StringId::Inner, 293.66),
        _ => (StringId::Outer, 440.0),
    };
    let medium = match arg(1) {
        Some("vacuum") => Medium::Vacuum,
        _ => Medium::Air,
    };
    let ramp: f64 = arg(2).and_then(|a| a.parse().ok()).unwrap_or(0.0);
    let asset = ModalAsset::embedded();
    let lengths = [asset.strings[0].length, asset.strings[1].length];
    for fs in [48_000.0, 96_000.0, 192_000.0, 384_000.0] {
        let s = CoupledSettings {
            bowed,
            bow_position: 0.1 * lengths[bowed.index()],
            lengths,
            damping: DampingPreset::Default,
            sample_rate: fs,
            body_max_hz: f64::INFINITY,
            medium,
        };
        let mut model = Coupled::new(&asset, &s, FrictionLaw::default()).expect("coupled model");
        if medium == Medium::Air {
            model
                .set_microphone(0, [0.0, 0.0, 1.0])
                .expect("a microphone 1 m in front");
        }
        let total = (SECONDS * fs) as usize;
        let (mut out, mut onsets, mut was) = (Vec::with_capacity(total), Vec::new(), false);
        for i in 0..total {
            let attack = if ramp > 0.0 {
                (i as f64 / (ramp * fs)).min(1.0)
            } else {
                1.0
            };
            let sample = model.step(BowInput {
                speed: 0.5 * attack,
                force: 1.0,
                angle: 0.0,
            });
            out.push(match medium {
                Medium::Air => sample.pressure[0],
                Medium::Vacuum => sample.bridge_force[1],
            });
            let slipping = model.slipping();
            if slipping && !was && i as f64 >= 1.0 * fs {
                onsets.push(i);
            }
            was = slipping;
        }
        let windows: Vec<String> = (0..(SECONDS / WINDOW) as usize)
            .map(|k| {
                let at = |t: f64| (t * fs) as usize;
                let t0 = WINDOW * k as f64;
                format!("{:6.1}", 20.0 * rms(&out[at(t0)..at(t0 + WINDOW)]).log10())
            })
            .collect();
        let (f0, _) = pitch(&out[(6.0 * fs) as usize..], fs, nominal);
        // Onsets closer than a twentieth of a period are one slip's flicker.
        let gap = (0.05 * fs / f0) as usize;
        let slips = onsets.windows(2).filter(|w| w[1] - w[0] > gap).count() + 1;
        println!(
            "{:>3.0} kHz  f0 {f0:7.2} Hz  slips/period {:4.2}  dB per {WINDOW} s: {}",
            fs / 1000.0,
            slips as f64 / ((SECONDS - 1.0) * f0),
            windows.join("")
        );
    }
}
