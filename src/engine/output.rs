//! What the instrument sounds: the pressure at a pair of microphones, the skin's velocity,
//! or the bridge force; and where the pair stands.

use super::voice::{Model, VoiceSample};

/// The instrument's output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Output {
    /// Sound pressure at a pair of microphones, one on each channel: the coupled model's
    /// body in air. The other models have no body in air and sound their own output (the
    /// skin's velocity for `uncoupled`, the bridge force for `kishi`).
    #[default]
    Microphone,
    /// Skin-normal velocity at the receiving point (the paper's fig. 16b); `kishi`, which
    /// has no body, its bridge force.
    SkinVelocity,
    /// The bowed string's force on the bridge along the skin normal.
    BridgeForce,
}

impl Output {
    pub const ALL: [Output; 3] = [
        Output::Microphone,
        Output::SkinVelocity,
        Output::BridgeForce,
    ];
}

/// Output scales, so the outputs and models play at comparable loudness: the paper's bowed
/// A4 has an RMS of 0.12-0.2 on each, in air (receiver velocity in m/s, bridge force in N,
/// pressure in Pa at 1 m, where it is 0.05 Pa, 68 dB SPL; `examples/output_levels.rs`).
const VELOCITY_GAIN: f64 = 4.0;
const FORCE_GAIN: f64 = 0.25;
pub const PRESSURE_GAIN: f64 = 4.0;

/// Output scale per model for its structural output (receiver velocity in m/s for
/// `coupled`/`uncoupled`, bridge force in N for `kishi`).
pub fn output_gain(model: Model) -> f64 {
    match model {
        Model::Kishi => FORCE_GAIN,
        Model::Uncoupled | Model::Coupled => VELOCITY_GAIN,
    }
}

/// What `output` makes of one sample of a voice (left, right), at the outputs' common
/// loudness. `axes` are the bowed string's; `hears_air` whether the voice radiates to
/// microphones 0-2, the [`MicPair`]'s centre, left and right (only the coupled model's body
/// in air does).
pub fn heard(
    output: Output,
    sample: &VoiceSample,
    axes: &[[f64; 3]; 3],
    hears_air: bool,
) -> [f64; 2] {
    match (output, sample.receiver_velocity) {
        (Output::Microphone, _) if hears_air => {
            let p = &sample.strings.pressure;
            let [mid, left, right] = [p[0], p[1], p[2]];
            let side = 0.5 * (left - right);
            [PRESSURE_GAIN * (mid + side), PRESSURE_GAIN * (mid - side)]
        }
        (Output::Microphone | Output::SkinVelocity, Some(v)) => [VELOCITY_GAIN * v; 2],
        _ => [FORCE_GAIN * sample.normal_bridge_force(axes); 2],
    }
}

/// Nearest a microphone of the pair may stand to the skin's centre (m): outside the sphere
/// around the soundbox where its compact sources hold, behind it too.
pub const MIN_MIC_DISTANCE: f64 = 0.35;
/// Farthest (m): a large hall's distance, within what the engine's delay lines hold.
pub const MAX_MIC_DISTANCE: f64 = 20.0;

/// Widest angle between the pair's two sides (degrees): 0.5 m apart at 1 m.
pub const MAX_MIC_SPREAD: f64 = 30.0;

/// A stereo pair on a circle about the skin's centre, in the horizontal plane (about the
/// neck's axis `y`): at `angle` from the skin's normal (degrees, positive toward `+x`), its
/// two sides `spread` apart. It is a mid-side pair: the mid is the pressure at the centre
/// position, the side half the difference of the pressures at the two sides (a
/// figure-of-eight across the pair), and left and right are mid plus and minus side. Their
/// sum, a host's mono fold-down, is the centre's pressure exactly: a spaced pair's sum
/// combs where its paths differ by a large share of a wavelength (two omnis 30° apart
/// beside the body lose 4 dB at the A4's fourth harmonic in mono), this one's cannot.
/// The body's sources lie on the soundbox's axis, so a pair symmetric about it hears no
/// side; turned off the axis, its sides differ by the paths from the skin and the open
/// back, which is what the pair's width is heard by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MicPair {
    /// Distance from the skin's centre (m), within
    /// [`MIN_MIC_DISTANCE`]..[`MAX_MIC_DISTANCE`].
    pub distance: f64,
    /// The pair's centre line from the skin's normal (degrees).
    pub angle: f64,
    /// Angle between the two microphones (degrees, 0-[`MAX_MIC_SPREAD`]).
    pub spread: f64,
    /// Whether the propagation delay to the pair is taken off (all but the last 0.3 m of
    /// the path), so the sound lands on the host's beat at any distance.
    pub compensated: bool,
}

impl Default for MicPair {
    /// The paper's microphone (fig. 20c), 1 m in front of the skin, as a pair 30° apart.
    fn default() -> Self {
        Self {
            distance: 1.0,
            angle: 0.0,
            spread: 30.0,
            compensated: true,
        }
    }
}

impl MicPair {
    /// The pair with every value brought into its range (non-finite ones to the default).
    pub fn sanitized(&self) -> Self {
        let d = Self::default();
        let or = |x: f64, default: f64| if x.is_finite() { x } else { default };
        Self {
            distance: or(self.distance, d.distance).clamp(MIN_MIC_DISTANCE, MAX_MIC_DISTANCE),
            angle: or(self.angle, d.angle).clamp(-180.0, 180.0),
            spread: or(self.spread, d.spread).clamp(0.0, MAX_MIC_SPREAD),
            compensated: self.compensated,
        }
    }

    /// Centre, left and right positions (m, the instrument's axes).
    pub fn positions(&self) -> [[f64; 3]; 3] {
        let p = self.sanitized();
        [p.angle, p.angle - 0.5 * p.spread, p.angle + 0.5 * p.spread].map(|a| {
            let (s, c) = a.to_radians().sin_cos();
            [p.distance * s, 0.0, p.distance * c]
        })
    }

    /// Path taken off the pair's distance when compensated (m).
    pub fn advance(&self) -> f64 {
        let p = self.sanitized();
        if p.compensated {
            (p.distance - COMPENSATION_KEPT).max(0.0)
        } else {
            0.0
        }
    }
}

/// Path left when the delay is compensated (m): the sources lie within 0.13 m of the skin's
/// centre, so every path stays longer than the advance and the pair's time differences stay.
const COMPENSATION_KEPT: f64 = 0.3;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pair_stands_on_its_circle_and_out_of_range_values_come_back() {
        let pair = MicPair::default();
        let [m, l, r] = pair.positions();
        assert_eq!(m, [0.0, 0.0, 1.0]);
        for p in [l, r] {
            let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((d - 1.0).abs() < 1e-12, "{p:?}");
        }
        assert!(l[0] < 0.0 && r[0] > 0.0 && (l[2] - r[2]).abs() < 1e-12);
        let wild = MicPair {
            distance: f64::NAN,
            angle: 1e9,
            spread: -5.0,
            compensated: false,
        }
        .sanitized();
        assert_eq!(wild.distance, 1.0);
        assert_eq!((wild.angle, wild.spread), (180.0, 0.0));
        assert_eq!(wild.advance(), 0.0);
        let near = MicPair {
            distance: 0.0,
            ..pair
        };
        assert_eq!(near.sanitized().distance, MIN_MIC_DISTANCE);
        assert!((pair.advance() - 0.7).abs() < 1e-12);
    }
}
