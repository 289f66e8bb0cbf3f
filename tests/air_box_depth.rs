//! A deeper box lowers the air-coupled modes, as two coupled oscillators say it must. In air
//! the erhu's skin and the tube of air behind it (closed by the skin, open at the back) pair:
//! below the skin's first mode sits a mode mostly of the tube's air, its quarter-wave
//! resonance `c / 4(L + δ)` (`δ` the open end's correction, 0.61 of the tube's radius),
//! above it the skin's mode with some air. Deepening the box lowers the tube's resonance;
//! the pair's two members repel each other less as it moves away from the skin's, so the
//! lower member falls, by less than the bare tube's ratio, and the upper one falls toward
//! the skin's own frequency, keeping less air. Each design is the plugin's re-reduction
//! (the coarse mesh with the air).

use erhu::modal::asset::ValidAsset;
use erhu::modal::reduce::reduce;
use erhu::model::MeshSize;
use erhu::model::family::{Adjustments, Family};
use erhu::plugin::redesign::options;

/// The end correction of an unflanged open pipe over its radius (Levine and Schwinger).
const END_CORRECTION: f64 = 0.6133;
/// A mode with at least this share of its energy in the air is the pair's tube member; the
/// skin's own modes keep under 6% (the asset's skin modes above the pair).
const TUBE_SHARE: f64 = 0.2;

struct Pair {
    tube_hz: f64,
    skin_hz: f64,
    skin_air_share: f64,
    depth: f64,
    tube_radius: f64,
}

fn pair(depth: f64) -> Pair {
    let design = Adjustments {
        box_depth: depth,
        ..Adjustments::none(Family::Erhu, false)
    }
    .design()
    .unwrap();
    let model = design.model(MeshSize::Coarse).unwrap();
    let asset: ValidAsset = reduce(&model, &options(), &mut |_, _, _| {}).unwrap();
    let air = asset.air().unwrap();
    let hz = |k: usize| air.body.omega[k] / std::f64::consts::TAU;
    let tube = (0..air.body.omega.len())
        .find(|&k| air.air_share[k] >= TUBE_SHARE)
        .unwrap_or_else(|| panic!("no mode of the tube's air at box depth x{depth}"));
    let skin = (tube + 1..air.body.omega.len())
        .find(|&k| air.body.dominant[k] == "skin")
        .expect("a skin mode above the tube's");
    let r = design.dimensions.hex_radius();
    let area = 1.5 * 3f64.sqrt() * r * r;
    let p = Pair {
        tube_hz: hz(tube),
        skin_hz: hz(skin),
        skin_air_share: air.air_share[skin],
        depth: design.dimensions.box_depth,
        tube_radius: (area / std::f64::consts::PI).sqrt(),
    };
    eprintln!(
        "box {:.3} m: tube's mode {:.1} Hz, skin's {:.1} Hz (air {:.3})",
        p.depth, p.tube_hz, p.skin_hz, p.skin_air_share
    );
    p
}

#[test]
fn a_deeper_box_lowers_the_membrane_cavity_pair() {
    let (shallow, deep) = (pair(0.9), pair(1.0));
    let length = |p: &Pair| p.depth + END_CORRECTION * p.tube_radius;
    let bare = length(&deep) / length(&shallow);
    let tube = shallow.tube_hz / deep.tube_hz;
    eprintln!("the tube's mode falls x{tube:.4}; a bare tube's would fall x{bare:.4}");
    assert!(
        tube > 1.0,
        "the tube's mode rose with the depth: x{tube:.4}"
    );
    assert!(
        tube < bare,
        "the tube's mode fell x{tube:.4}, more than a bare tube's x{bare:.4}"
    );
    assert!(
        deep.skin_hz < shallow.skin_hz,
        "the skin's mode rose with the depth: {:.1} to {:.1} Hz",
        shallow.skin_hz,
        deep.skin_hz
    );
    assert!(
        deep.skin_air_share < shallow.skin_air_share,
        "the skin's mode kept more air as the tube's moved away: {:.3} to {:.3}",
        shallow.skin_air_share,
        deep.skin_air_share
    );
}
