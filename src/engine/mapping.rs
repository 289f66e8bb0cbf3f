//! The player's controllers mapped to the bow and the finger. Each control the player
//! drives while playing (bow force, speed, position and angle, the vibrato's depth, the
//! pressing vibrato's) takes up to [`ROUTES`] sources (a MIDI controller, channel or
//! per-note pressure, the note's velocity, MPE's timbre, the pitch bend), each through a
//! response curve: a range and a shape. A profile is a whole mapping; the keyboard profile
//! is the fixed mapping the performer had before mappings (mod wheel to vibrato, breath and
//! expression to the bow's dynamics, pressure adding force, CC74 moving the bow).
//!
//! A mapping is plain data (`Copy`, fixed size): the plugin hands a new one to the audio
//! thread as it does a tuning. As JSON it names each control's routes; reading one checks
//! every number against its range, so a hand-edited file or a corrupt state is refused with
//! the reason.

use serde::{Deserialize, Serialize};

/// Sources a control may combine at most.
pub const ROUTES: usize = 3;

/// Controller numbers a route may take: 120-127 are MIDI's channel mode messages.
pub const CC_NUMBERS: std::ops::RangeInclusive<u8> = 0..=119;

/// Where a route's value (0 to 1) comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// A MIDI control change, 0-119.
    Cc(u8),
    /// Channel pressure, or the note's own pressure (MPE's Z).
    Pressure,
    /// The sounding note's on-velocity.
    Velocity,
    /// MPE's timbre (Y): CC74, or CLAP's per-note brightness.
    Timbre,
    /// The pitch bend's magnitude: 0 at rest, 1 at either end.
    Bend,
}

impl Source {
    /// Every source but the controllers, for menus.
    pub const OTHERS: [Source; 4] = [
        Source::Pressure,
        Source::Velocity,
        Source::Timbre,
        Source::Bend,
    ];

    /// The source's short name, for summaries.
    pub fn short(self) -> String {
        match self {
            Source::Cc(n) => format!("CC{n}"),
            Source::Pressure => "pressure".into(),
            Source::Velocity => "velocity".into(),
            Source::Timbre => "timbre".into(),
            Source::Bend => "bend".into(),
        }
    }

    /// The source's name as a player reads it.
    pub fn label(self) -> String {
        match self {
            Source::Cc(n) => match n {
                1 => "CC1 mod wheel".into(),
                2 => "CC2 breath".into(),
                4 => "CC4 foot".into(),
                7 => "CC7 volume".into(),
                11 => "CC11 expression".into(),
                64 => "CC64 sustain".into(),
                74 => "CC74 brightness".into(),
                n => format!("CC{n}"),
            },
            Source::Pressure => "Pressure".into(),
            Source::Velocity => "Velocity".into(),
            Source::Timbre => "Timbre (MPE Y)".into(),
            Source::Bend => "Pitch bend".into(),
        }
    }
}

/// How a route turns its source into its share of the control: `lo` at 0 and `hi` at 1,
/// the source raised to `shape` first (1: linear; above 1, slow at first), and in between
/// linearly or, `geometric`, by equal ratios (for factors such as the bow's distance).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    pub lo: f64,
    pub hi: f64,
    #[serde(default = "linear_shape")]
    pub shape: f64,
    #[serde(default)]
    pub geometric: bool,
}

fn linear_shape() -> f64 {
    1.0
}

/// Shapes a curve may take: flatter than a square root is not a response, steeper than
/// the fourth power leaves half the travel doing nothing.
pub const SHAPES: std::ops::RangeInclusive<f64> = 0.25..=4.0;

impl Curve {
    pub const fn linear(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            shape: 1.0,
            geometric: false,
        }
    }

    /// The curve's value at source value `x` (clamped to 0-1; a non-finite `x` is 0).
    pub fn at(&self, x: f64) -> f64 {
        let x = if x.is_finite() {
            x.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let s = x.powf(self.shape.clamp(*SHAPES.start(), *SHAPES.end()));
        if self.geometric && self.lo > 0.0 && self.hi > 0.0 {
            self.lo * (self.hi / self.lo).powf(s)
        } else {
            self.lo + (self.hi - self.lo) * s
        }
    }
}

/// One source through one curve, and the source's value until it first sends (a
/// controller the player never touches leaves the control where this puts it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Route {
    pub source: Source,
    pub curve: Curve,
    #[serde(default)]
    pub rest: f64,
}

/// The controls a player drives while playing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A factor on the bow force parameter.
    BowForce,
    /// A factor on the bow speed parameter.
    BowSpeed,
    /// A factor on the bow's distance from the bridge.
    BowPosition,
    /// Degrees added to the bow angle parameter.
    BowAngle,
    /// A factor on the vibrato depth parameter (rolling vibrato).
    VibratoDepth,
    /// A factor on the vibrato depth parameter when the vibrato presses.
    PressingDepth,
}

/// How many controls a mapping drives.
pub const TARGETS: usize = 6;

impl Target {
    pub const ALL: [Target; TARGETS] = [
        Target::BowForce,
        Target::BowSpeed,
        Target::BowPosition,
        Target::BowAngle,
        Target::VibratoDepth,
        Target::PressingDepth,
    ];

    /// What the control is with no route: a factor of 1, or no degrees added.
    pub fn neutral(self) -> f64 {
        match self {
            Target::BowAngle => 0.0,
            _ => 1.0,
        }
    }

    /// Whether routes multiply (factors) or add (the angle's degrees).
    pub fn adds(self) -> bool {
        self == Target::BowAngle
    }

    /// The range of the control's value and of each route's curve ends. Factors up to 4
    /// take the force and speed parameters' ranges past their ends by no more than the
    /// velocity accent does; the distance stays within a quarter and four times the set one;
    /// the angle within the parameter's own ±60°; the vibrato to twice its depth.
    pub fn range(self) -> std::ops::RangeInclusive<f64> {
        match self {
            Target::BowForce | Target::BowSpeed => 0.0..=4.0,
            Target::BowPosition => 0.25..=4.0,
            Target::BowAngle => -60.0..=60.0,
            Target::VibratoDepth | Target::PressingDepth => 0.0..=2.0,
        }
    }

    /// The control's name as the editor and the errors show it.
    pub fn label(self) -> &'static str {
        match self {
            Target::BowForce => "Bow force",
            Target::BowSpeed => "Bow speed",
            Target::BowPosition => "Bow position",
            Target::BowAngle => "Bow angle",
            Target::VibratoDepth => "Vibrato depth",
            Target::PressingDepth => "Pressing depth",
        }
    }

    /// What a route's curve value means, for the editor.
    pub fn unit(self) -> &'static str {
        match self {
            Target::BowAngle => "deg added",
            Target::BowPosition => "x distance",
            _ => "x set value",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// The profiles a player starts from; `Custom` is any mapping edited from one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    #[default]
    Keyboard,
    Breath,
    Mpe,
    Custom,
}

impl Profile {
    pub const SHIPPED: [Profile; 3] = [Profile::Keyboard, Profile::Breath, Profile::Mpe];

    pub fn label(self) -> &'static str {
        match self {
            Profile::Keyboard => "Keyboard and mod wheel",
            Profile::Breath => "Breath controller",
            Profile::Mpe => "MPE",
            Profile::Custom => "Custom",
        }
    }

    /// The profile's mapping (`Custom` starts from the keyboard's).
    pub fn mapping(self) -> Mapping {
        match self {
            Profile::Keyboard => Mapping::keyboard(),
            Profile::Breath => Mapping::breath(),
            Profile::Mpe => Mapping::mpe(),
            Profile::Custom => Mapping {
                name: Profile::Custom,
                ..Mapping::keyboard()
            },
        }
    }

    /// The profile's id on the command line and in files.
    pub fn id(self) -> &'static str {
        match self {
            Profile::Keyboard => "keyboard",
            Profile::Breath => "breath",
            Profile::Mpe => "mpe",
            Profile::Custom => "custom",
        }
    }

    /// The shipped profile named `id` (`keyboard`, `breath`, `mpe`).
    pub fn find(id: &str) -> Option<Profile> {
        Self::SHIPPED.into_iter().find(|p| p.id() == id)
    }
}

/// Why a mapping was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MappingError {
    #[error("{0}: at most {ROUTES} sources, {1} given")]
    TooManyRoutes(&'static str, usize),
    #[error("{0}: controller number {1} is not 0-119 (120-127 are channel mode messages)")]
    ControllerNumber(&'static str, u8),
    #[error("{target}: {what} {value} is outside {lo}..{hi}")]
    OutOfRange {
        target: &'static str,
        what: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("{0}: a curve by equal ratios needs both ends above zero")]
    GeometricThroughZero(&'static str),
}

/// Each control's routes (`None`: unused).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MappingFile", into = "MappingFile")]
pub struct Mapping {
    pub name: Profile,
    pub routes: [[Option<Route>; ROUTES]; TARGETS],
}

/// The raw sources, as last sent (0 to 1), and whether each has sent since the reset.
#[derive(Clone, Copy, Debug)]
pub struct Sources {
    cc: [Option<f64>; 128],
    pressure: Option<f64>,
    velocity: Option<f64>,
    timbre: Option<f64>,
    bend: Option<f64>,
}

impl Default for Sources {
    fn default() -> Self {
        Self {
            cc: [None; 128],
            pressure: None,
            velocity: None,
            timbre: None,
            bend: None,
        }
    }
}

impl Sources {
    /// Records `source` at `value` (clamped to 0-1; a non-finite value is 0).
    pub fn set(&mut self, source: Source, value: f64) {
        let v = if value.is_finite() {
            value.clamp(0.0, 1.0)
        } else {
            0.0
        };
        match source {
            Source::Cc(n) => self.cc[usize::from(n & 127)] = Some(v),
            Source::Pressure => self.pressure = Some(v),
            Source::Velocity => self.velocity = Some(v),
            Source::Timbre => self.timbre = Some(v),
            Source::Bend => self.bend = Some(v),
        }
    }

    pub fn get(&self, source: Source) -> Option<f64> {
        match source {
            Source::Cc(n) => self.cc[usize::from(n & 127)],
            Source::Pressure => self.pressure,
            Source::Velocity => self.velocity,
            Source::Timbre => self.timbre,
            Source::Bend => self.bend,
        }
    }
}

impl Mapping {
    /// The control's value from the sources: the routes' factors multiplied (or, for the
    /// angle, their degrees summed), within the control's range.
    pub fn value(&self, target: Target, sources: &Sources) -> f64 {
        let mut v = target.neutral();
        for r in self.routes[target.index()].iter().flatten() {
            let y = r.curve.at(sources.get(r.source).unwrap_or(r.rest));
            if target.adds() {
                v += y;
            } else {
                v *= y;
            }
        }
        let range = target.range();
        if v.is_finite() {
            v.clamp(*range.start(), *range.end())
        } else {
            target.neutral()
        }
    }

    /// Every control's value, in [`Target::ALL`]'s order.
    pub fn values(&self, sources: &Sources) -> [f64; TARGETS] {
        Target::ALL.map(|t| self.value(t, sources))
    }

    pub fn routes(&self, target: Target) -> &[Option<Route>; ROUTES] {
        &self.routes[target.index()]
    }

    pub fn set(&mut self, target: Target, routes: [Option<Route>; ROUTES]) {
        self.routes[target.index()] = routes;
    }

    /// Whether every route is within its ranges, or the first that is not.
    pub fn validate(&self) -> Result<(), MappingError> {
        for target in Target::ALL {
            let name = target.label();
            for r in self.routes(target).iter().flatten() {
                if let Source::Cc(n) = r.source
                    && !CC_NUMBERS.contains(&n)
                {
                    return Err(MappingError::ControllerNumber(name, n));
                }
                let range = target.range();
                let within = |what, value: f64, range: std::ops::RangeInclusive<f64>| {
                    if range.contains(&value) {
                        Ok(())
                    } else {
                        Err(MappingError::OutOfRange {
                            target: name,
                            what,
                            value,
                            lo: *range.start(),
                            hi: *range.end(),
                        })
                    }
                };
                within("the curve's low end", r.curve.lo, range.clone())?;
                within("the curve's high end", r.curve.hi, range)?;
                within("the shape", r.curve.shape, SHAPES)?;
                within("the resting value", r.rest, 0.0..=1.0)?;
                if r.curve.geometric && (r.curve.lo <= 0.0 || r.curve.hi <= 0.0) {
                    return Err(MappingError::GeometricThroughZero(name));
                }
            }
        }
        Ok(())
    }

    /// A summary of a control's sources for the editor, e.g. "CC2 x CC11 x pressure".
    pub fn describe(&self, target: Target) -> String {
        let names: Vec<String> = self
            .routes(target)
            .iter()
            .flatten()
            .map(|r| r.source.short())
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(if target.adds() { " + " } else { " x " })
        }
    }

    /// The mapping the performer had before mappings: the mod wheel (CC1) deepens either
    /// vibrato from none; breath (CC2) and expression (CC11) scale the force and, by half,
    /// the speed, full until sent; pressure adds up to the force again; CC74 moves the bow
    /// from twice its distance (0) to half (1), the set distance at its centre.
    pub fn keyboard() -> Self {
        let mut m = Self::empty(Profile::Keyboard);
        let full = |cc| Route {
            source: Source::Cc(cc),
            curve: Curve::linear(0.0, 1.0),
            rest: 1.0,
        };
        let half = |cc| Route {
            source: Source::Cc(cc),
            curve: Curve::linear(0.5, 1.0),
            rest: 1.0,
        };
        m.set(
            Target::BowForce,
            [Some(full(2)), Some(full(11)), Some(pressure_adds())],
        );
        m.set(Target::BowSpeed, [Some(half(2)), Some(half(11)), None]);
        m.set(Target::BowPosition, [Some(timbre_moves()), None, None]);
        m.set(Target::VibratoDepth, [Some(mod_wheel()), None, None]);
        m.set(Target::PressingDepth, [Some(mod_wheel()), None, None]);
        m
    }

    /// A breath controller (CC2) bows: it scales the force and the speed together, from
    /// nothing, silent until the player blows. Schelleng's limits on the force both grow
    /// with the bow speed, so the bow keeps its place between them and the tone only grows
    /// louder (its amplitude is the speed's, Raman's law). The response is eased (shape 1.5,
    /// as wind controllers are set); pressure adds force, the mod wheel and CC74 as on the
    /// keyboard.
    pub fn breath() -> Self {
        let mut m = Self::keyboard();
        m.name = Profile::Breath;
        let breath = Route {
            source: Source::Cc(2),
            curve: Curve {
                lo: 0.0,
                hi: 1.0,
                shape: 1.5,
                geometric: false,
            },
            rest: 0.0,
        };
        m.set(
            Target::BowForce,
            [Some(breath), Some(pressure_adds()), None],
        );
        m.set(Target::BowSpeed, [Some(breath), None, None]);
        m
    }

    /// MPE: each note's pressure (Z) is the bow force, from a quarter to four times the set
    /// one by equal ratios, the set force at half pressure and until the first; its timbre
    /// (Y) moves the bow; the mod wheel still sets the vibrato (the bend, X, bends the pitch
    /// as always).
    pub fn mpe() -> Self {
        let mut m = Self::keyboard();
        m.name = Profile::Mpe;
        let z = Route {
            source: Source::Pressure,
            curve: Curve {
                lo: 0.25,
                hi: 4.0,
                shape: 1.0,
                geometric: true,
            },
            rest: 0.5,
        };
        m.set(Target::BowForce, [Some(z), None, None]);
        m.set(Target::BowSpeed, [None, None, None]);
        m
    }

    fn empty(name: Profile) -> Self {
        Self {
            name,
            routes: [[None; ROUTES]; TARGETS],
        }
    }
}

fn pressure_adds() -> Route {
    Route {
        source: Source::Pressure,
        curve: Curve::linear(1.0, 2.0),
        rest: 0.0,
    }
}

fn timbre_moves() -> Route {
    Route {
        source: Source::Timbre,
        curve: Curve {
            lo: 2.0,
            hi: 0.5,
            shape: 1.0,
            geometric: true,
        },
        rest: 0.5,
    }
}

fn mod_wheel() -> Route {
    Route {
        source: Source::Cc(1),
        curve: Curve::linear(0.0, 1.0),
        rest: 0.0,
    }
}

impl Default for Mapping {
    fn default() -> Self {
        Self::keyboard()
    }
}

/// A mapping as a file holds it: each control by name with its list of routes (a control
/// left out has none).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MappingFile {
    #[serde(default)]
    name: Profile,
    #[serde(default)]
    bow_force: Vec<Route>,
    #[serde(default)]
    bow_speed: Vec<Route>,
    #[serde(default)]
    bow_position: Vec<Route>,
    #[serde(default)]
    bow_angle: Vec<Route>,
    #[serde(default)]
    vibrato_depth: Vec<Route>,
    #[serde(default)]
    pressing_depth: Vec<Route>,
}

impl MappingFile {
    fn lists(&mut self) -> [(Target, &mut Vec<Route>); TARGETS] {
        [
            (Target::BowForce, &mut self.bow_force),
            (Target::BowSpeed, &mut self.bow_speed),
            (Target::BowPosition, &mut self.bow_position),
            (Target::BowAngle, &mut self.bow_angle),
            (Target::VibratoDepth, &mut self.vibrato_depth),
            (Target::PressingDepth, &mut self.pressing_depth),
        ]
    }
}

impl TryFrom<MappingFile> for Mapping {
    type Error = MappingError;

    fn try_from(mut file: MappingFile) -> Result<Self, MappingError> {
        let mut m = Mapping::empty(file.name);
        for (target, list) in file.lists() {
            if list.len() > ROUTES {
                return Err(MappingError::TooManyRoutes(target.label(), list.len()));
            }
            for (slot, r) in m.routes[target.index()].iter_mut().zip(list.iter()) {
                *slot = Some(*r);
            }
        }
        m.validate()?;
        Ok(m)
    }
}

impl From<Mapping> for MappingFile {
    fn from(m: Mapping) -> Self {
        let mut file = MappingFile {
            name: m.name,
            bow_force: vec![],
            bow_speed: vec![],
            bow_position: vec![],
            bow_angle: vec![],
            vibrato_depth: vec![],
            pressing_depth: vec![],
        };
        for (target, list) in file.lists() {
            list.extend(m.routes(target).iter().flatten());
        }
        file
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The keyboard profile is the fixed mapping it replaces, value for value.
    #[test]
    fn the_keyboard_profile_is_the_old_fixed_mapping() {
        let m = Mapping::keyboard();
        for (b, e, p, t, w) in [
            (1.0, 1.0, 0.0, 0.5, 0.0),
            (0.3, 0.8, 0.4, 0.1, 0.7),
            (0.0, 1.0, 1.0, 1.0, 1.0),
        ] {
            let mut s = Sources::default();
            s.set(Source::Cc(2), b);
            s.set(Source::Cc(11), e);
            s.set(Source::Pressure, p);
            s.set(Source::Timbre, t);
            s.set(Source::Cc(1), w);
            let dynamics: f64 = b * e;
            let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
            assert!(close(m.value(Target::BowForce, &s), dynamics * (1.0 + p)));
            // The old speed was 0.5 + 0.5 b e; the routes give (0.5 + 0.5 b)(0.5 + 0.5 e),
            // the same with either at full.
            let speed = (0.5 + 0.5 * b) * (0.5 + 0.5 * e);
            assert!(close(m.value(Target::BowSpeed, &s), speed));
            assert!(close(
                m.value(Target::BowPosition, &s),
                (2.0 * (0.5 - t)).exp2()
            ));
            assert!(close(m.value(Target::VibratoDepth, &s), w));
            assert_eq!(m.value(Target::BowAngle, &s), 0.0);
        }
        // Nothing sent: full dynamics, the bow where it is set, no vibrato.
        let rest = Sources::default();
        assert_eq!(m.value(Target::BowForce, &rest), 1.0);
        assert_eq!(m.value(Target::BowPosition, &rest), 1.0);
        assert_eq!(m.value(Target::VibratoDepth, &rest), 0.0);
    }

    #[test]
    fn curves_meet_their_ends_and_shape_between() {
        let c = Curve {
            lo: 0.2,
            hi: 1.0,
            shape: 2.0,
            geometric: false,
        };
        assert_eq!(c.at(0.0), 0.2);
        assert_eq!(c.at(1.0), 1.0);
        assert!((c.at(0.5) - (0.2 + 0.8 * 0.25)).abs() < 1e-12);
        assert_eq!(c.at(f64::NAN), 0.2);
        assert_eq!(c.at(7.0), 1.0);
        let g = Curve {
            lo: 2.0,
            hi: 0.5,
            shape: 1.0,
            geometric: true,
        };
        assert!((g.at(0.5) - 1.0).abs() < 1e-12);
    }

    /// The MPE profile's pressure bows at the set force at half pressure and until the first
    /// pressure, by equal ratios from a quarter to four times.
    #[test]
    fn mpe_pressure_is_the_bow_force_by_equal_ratios() {
        let m = Mapping::mpe();
        let mut s = Sources::default();
        assert!((m.value(Target::BowForce, &s) - 1.0).abs() < 1e-12);
        for (z, f) in [(0.0, 0.25), (0.25, 0.5), (0.5, 1.0), (1.0, 4.0)] {
            s.set(Source::Pressure, z);
            assert!((m.value(Target::BowForce, &s) - f).abs() < 1e-12, "{z}");
        }
        assert_eq!(m.value(Target::BowSpeed, &s), 1.0);
    }

    #[test]
    fn a_control_stays_within_its_range() {
        let mut m = Mapping::keyboard();
        let big = Route {
            source: Source::Cc(20),
            curve: Curve::linear(4.0, 4.0),
            rest: 1.0,
        };
        m.set(Target::BowForce, [Some(big); ROUTES]);
        assert_eq!(m.value(Target::BowForce, &Sources::default()), 4.0);
    }

    #[test]
    fn a_mapping_round_trips_as_json() {
        for m in [Mapping::keyboard(), Mapping::breath(), Mapping::mpe()] {
            m.validate().unwrap();
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(serde_json::from_str::<Mapping>(&json).unwrap(), m);
        }
    }

    #[test]
    fn a_file_names_its_controls_and_bad_values_are_refused_with_the_reason() {
        let m: Mapping = serde_json::from_str(
            r#"{"name": "custom",
                "bow_position": [{"source": {"cc": 21}, "curve": {"lo": 0.5, "hi": 2.0}}]}"#,
        )
        .unwrap();
        assert_eq!(m.describe(Target::BowPosition), "CC21");
        assert_eq!(m.describe(Target::BowForce), "none");
        let refused = |json: &str| {
            serde_json::from_str::<Mapping>(json)
                .unwrap_err()
                .to_string()
        };
        let e = refused(r#"{"bow_force": [{"source": {"cc": 123}, "curve": {"lo": 0, "hi": 1}}]}"#);
        assert!(e.contains("controller number 123"), "{e}");
        let e = refused(r#"{"bow_angle": [{"source": "bend", "curve": {"lo": 0, "hi": 90}}]}"#);
        assert!(e.contains("Bow angle") && e.contains("90"), "{e}");
        let e = refused(
            r#"{"bow_speed": [{"source": "velocity", "curve": {"lo": 0, "hi": 1, "shape": 9}}]}"#,
        );
        assert!(e.contains("shape"), "{e}");
        let e = refused(
            r#"{"bow_position": [{"source": "timbre", "curve": {"lo": 0, "hi": 1, "geometric": true}}]}"#,
        );
        assert!(e.contains("outside") || e.contains("equal ratios"), "{e}");
        let r = r#"{"source": "velocity", "curve": {"lo": 0, "hi": 1}}"#;
        let e = refused(&format!(r#"{{"bow_force": [{r}, {r}, {r}, {r}]}}"#));
        assert!(e.contains("at most 3"), "{e}");
        let e = refused(r#"{"bow_forse": []}"#);
        assert!(e.contains("bow_forse"), "{e}");
    }

    #[test]
    fn the_shipped_profiles_are_found_by_their_ids() {
        assert_eq!(Profile::find("breath"), Some(Profile::Breath));
        assert_eq!(Profile::find("mpe"), Some(Profile::Mpe));
        assert_eq!(Profile::find("custom"), None);
        for p in Profile::SHIPPED {
            assert_eq!(p.mapping().name, p);
        }
    }
}
