//! The erhu player's techniques, as the shapes the performer gives the bow and the finger:
//! each is a change of the model's inputs (bow speed and force, the finger's place, its
//! pressure, a pull on the string), never a sample or a filter. The keyswitches that choose
//! them sit an octave and more below the erhu's lowest note.

/// How the bow (or the finger) sets the string going.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// Long bow strokes; a note after a gap reverses the bow.
    Arco,
    /// Fast bow reversals at the tremolo rate.
    Tremolo,
    /// A second finger hammering the string above the held note and releasing it.
    Trill,
    /// Short strokes with the bow lifted between (bow bounce).
    Spiccato,
    /// The finger plucks the string; the bow is off.
    Pizzicato,
    /// A natural harmonic: a light finger touches the open string at a node of the partial
    /// that sounds the note (see [`crate::engine::instrument::HARMONICS`]); a note no
    /// partial of either open string reaches plays arco.
    Harmonic,
}

/// What the vibrato moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VibratoKind {
    /// The finger rolls along the string: the sounding length, and so the pitch, goes both
    /// ways about the note.
    Rolling,
    /// The finger presses the string sideways (压揉): the tension rises, the pitch only
    /// goes up from the note.
    Pressing,
}

/// How a legato slide moves in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlideKind {
    /// Evenly in pitch.
    Even,
    /// A slow start and a fast arrival.
    SlowStart,
    /// A fast start that settles into the note.
    FastStart,
}

impl SlideKind {
    /// Share of the slide's interval covered at share `x` of its time (0 to 1).
    pub fn profile(self, x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        match self {
            Self::Even => x,
            Self::SlowStart => x * x,
            Self::FastStart => 1.0 - (1.0 - x) * (1.0 - x),
        }
    }
}

/// A tremolo's strokes locked to the tempo, as note values, or free at its own rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TremoloSync {
    Free,
    Eighths,
    EighthTriplets,
    Sixteenths,
    SixteenthTriplets,
    ThirtySeconds,
}

impl TremoloSync {
    /// Strokes a beat (a quarter note), or `None` when free.
    pub fn strokes_per_beat(self) -> Option<f64> {
        match self {
            Self::Free => None,
            Self::Eighths => Some(2.0),
            Self::EighthTriplets => Some(3.0),
            Self::Sixteenths => Some(4.0),
            Self::SixteenthTriplets => Some(6.0),
            Self::ThirtySeconds => Some(8.0),
        }
    }

    /// Strokes a second at `tempo_bpm` (quarter notes a minute), or `free_rate` when free.
    pub fn rate(self, free_rate: f64, tempo_bpm: f64) -> f64 {
        match self.strokes_per_beat() {
            Some(per_beat) if tempo_bpm.is_finite() && tempo_bpm > 0.0 => {
                per_beat * tempo_bpm.min(MAX_TEMPO_BPM) / 60.0
            }
            _ => free_rate,
        }
    }
}

/// Fastest tempo a synced tremolo follows (quarter notes a minute): 32nds at 300 bpm are 40
/// strokes a second, already past a player's arm.
pub const MAX_TEMPO_BPM: f64 = 300.0;
/// The tempo a synced tremolo assumes when the host says none (MIDI's default).
pub const DEFAULT_TEMPO_BPM: f64 = 120.0;

/// What a keyswitch chooses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keyswitch {
    Technique(Technique),
    Vibrato(VibratoKind),
    Slide(SlideKind),
}

/// The keyswitches, by MIDI key: C2 to B2, more than an octave below the inner string's
/// open D4, so no played note is one.
pub const KEYSWITCHES: [(u8, Keyswitch); 11] = [
    (36, Keyswitch::Technique(Technique::Arco)),
    (37, Keyswitch::Technique(Technique::Tremolo)),
    (38, Keyswitch::Technique(Technique::Trill)),
    (39, Keyswitch::Technique(Technique::Harmonic)),
    (40, Keyswitch::Technique(Technique::Spiccato)),
    (41, Keyswitch::Technique(Technique::Pizzicato)),
    (43, Keyswitch::Vibrato(VibratoKind::Rolling)),
    (44, Keyswitch::Vibrato(VibratoKind::Pressing)),
    (45, Keyswitch::Slide(SlideKind::Even)),
    (46, Keyswitch::Slide(SlideKind::SlowStart)),
    (47, Keyswitch::Slide(SlideKind::FastStart)),
];

/// The keyswitch on `key`, if it is one.
pub fn keyswitch(key: u8) -> Option<Keyswitch> {
    KEYSWITCHES.iter().find(|(k, _)| *k == key).map(|&(_, s)| s)
}

/// Keys from here down to C2 are keyswitches or silent: below the erhu's range.
pub const HIGHEST_KEYSWITCH: u8 = 47;

/// The bow's speed over one tremolo stroke, as a share of the set speed, at share `x` of the
/// stroke (0 to 1): zero at each reversal, so the direction changes without a jump, and
/// flattened at the top as a player's wrist keeps the bow moving (`s(2 - s)`, `s = sin πx`).
pub fn tremolo_speed(x: f64) -> f64 {
    let s = (std::f64::consts::PI * x.clamp(0.0, 1.0)).sin();
    s * (2.0 - s)
}

/// Share of each spiccato stroke the bow is on the string.
pub const SPICCATO_CONTACT: f64 = 0.6;

/// The bow's force over one spiccato stroke, as a share of the set force, at share `x` of
/// the stroke: it lands and leaves smoothly (`sin²` over the contact), and is off between.
pub fn spiccato_force(x: f64) -> f64 {
    if (0.0..SPICCATO_CONTACT).contains(&x) {
        (std::f64::consts::PI * x / SPICCATO_CONTACT).sin().powi(2)
    } else {
        0.0
    }
}

/// A pluck: the finger pulls the string over [`PLUCK_PULL`] and lets it go over
/// [`PLUCK_RELEASE`], as the string slips off the fingertip.
pub const PLUCK_PULL: f64 = 0.012;
pub const PLUCK_RELEASE: f64 = 0.0004;

/// The finger's pull `t` seconds into a pluck whose largest pull is `peak` (N); `None`
/// once the string is free.
pub fn pluck_force(t: f64, peak: f64) -> Option<f64> {
    if t < PLUCK_PULL {
        Some(peak * 0.5 * (1.0 - (std::f64::consts::PI * t / PLUCK_PULL).cos()))
    } else if t < PLUCK_PULL + PLUCK_RELEASE {
        Some(peak * (1.0 - (t - PLUCK_PULL) / PLUCK_RELEASE))
    } else {
        None
    }
}

/// Pressing vibrato's pitch rise (cents) at `phase` (cycles) for a depth of `depth` cents:
/// from the note up to the depth and back, `depth (1 - cos 2π phase)/2`, so it begins at the
/// note whenever the mod wheel brings it in.
pub fn pressing_cents(depth: f64, phase: f64) -> f64 {
    depth * 0.5 * (1.0 - (std::f64::consts::TAU * phase).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_are_continuous_and_within_their_ranges() {
        for kind in [SlideKind::Even, SlideKind::SlowStart, SlideKind::FastStart] {
            assert_eq!(kind.profile(0.0), 0.0);
            assert_eq!(kind.profile(1.0), 1.0);
        }
        assert!(SlideKind::SlowStart.profile(0.25) < 0.25);
        assert!(SlideKind::FastStart.profile(0.25) > 0.25);
        assert!(tremolo_speed(0.0).abs() < 1e-12 && tremolo_speed(1.0).abs() < 1e-12);
        assert!((tremolo_speed(0.5) - 1.0).abs() < 1e-12);
        assert_eq!(spiccato_force(0.0), 0.0);
        assert!(spiccato_force(SPICCATO_CONTACT - 1e-9) < 1e-12);
        assert_eq!(pluck_force(0.0, 2.0), Some(0.0));
        assert!((pluck_force(PLUCK_PULL, 2.0).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(pluck_force(PLUCK_PULL + PLUCK_RELEASE, 2.0), None);
        assert_eq!(TremoloSync::Free.rate(12.0, 90.0), 12.0);
        assert_eq!(TremoloSync::Sixteenths.rate(12.0, 90.0), 6.0);
        assert_eq!(TremoloSync::ThirtySeconds.rate(12.0, f64::NAN), 12.0);
        assert_eq!(pressing_cents(30.0, 0.0), 0.0);
        assert!((pressing_cents(30.0, 0.5) - 30.0).abs() < 1e-12);
        // Every keyswitch is below the erhu's range, and no key is two.
        for (i, (k, _)) in KEYSWITCHES.iter().enumerate() {
            assert!(*k <= HIGHEST_KEYSWITCH);
            assert!(KEYSWITCHES[i + 1..].iter().all(|(other, _)| other != k));
        }
    }
}
