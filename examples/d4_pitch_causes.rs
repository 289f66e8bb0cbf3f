//! Exploration: why the coupled D4's bowed pitch sits below its free (perpendicular) one.
//! Four variants: real body / rigid body, stiff / flexible (no bending) strings.
use erhu::engine::bow::{BowInput, directions};
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::modal::asset::ModalAsset;
use erhu::modal::preset::DampingPreset;
use erhu::model::StringId;

fn main() {
    let fs = 48_000.0;
    for (rigid, flexible, detune) in [
        (false, false, 1.0),
        (false, false, 0.9),
        (true, false, 1.0),
        (false, true, 1.0),
        (true, true, 1.0),
    ] {
        let mut asset = ModalAsset::embedded().into_inner();
        if rigid {
            asset.hold_body_still();
        }
        if flexible {
            for s in &mut asset.strings {
                s.section.i_y = 1e-30;
                s.section.i_z = 1e-30;
            }
        }
        let asset = asset.validated().expect("asset");
        let settings = CoupledSettings {
            bowed: StringId::Inner,
            bow_position: asset.strings[0].paper_bow_distance,
            lengths: [asset.strings[0].length, detune * asset.strings[1].length],
            damping: DampingPreset::Default,
            sample_rate: fs,
            body_max_hz: f64::INFINITY,
            medium: erhu::modal::asset::Medium::Vacuum,
        };
        let mut model =
            Coupled::new(&asset, &settings, FrictionLaw::default()).expect("coupled model");
        let bow = BowInput {
            speed: 0.7,
            force: 1.46,
            angle: 45f64.to_radians(),
        };
        let (along, normal) = directions(bow.angle);
        let (mut va, mut vp) = (Vec::new(), Vec::new());
        for _ in 0..(2.0 * fs) as usize {
            let o = model.step(bow);
            va.push(along[0] * o.velocity[0] + along[1] * o.velocity[1]);
            vp.push(normal[0] * o.velocity[0] + normal[1] * o.velocity[1]);
        }
        let w = &va[(0.2 * fs) as usize..];
        let f0 = erhu::figures::measure::pitch(w, fs, 293.66).0;
        let wp = &vp[(0.2 * fs) as usize..];
        // Strongest line of v_perp within 285-300 Hz.
        let best = erhu::figures::measure::strongest_line(wp, fs, 285.0, 300.0, 0.005);
        println!(
            "rigid body {rigid}, no bending {flexible}, outer length x{detune}: bowed pitch {f0:.3} Hz, v_perp strongest line {best:.3} Hz, beat {:.3} Hz",
            (best - f0).abs()
        );
    }
}
