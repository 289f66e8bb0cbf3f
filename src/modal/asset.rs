//! The reduced model the real-time engine runs on, and its file format.
//!
//! File layout: one ASCII header line, then the payload as compact JSON:
//!
//! ```text
//! ERHU-MODAL-ASSET <format version> <payload bytes> <FNV-1a 64 of the payload, hex>\n
//! {...}
//! ```
//!
//! The header makes a truncated, corrupt or foreign file fail with a message that says which,
//! before any JSON is parsed; the version guards against files of another layout.

use super::air::{CrossDamping, is_passive};
use super::compact::{CompactSources, Shadows};
use super::multipole::{MAX_DEGREE, Multipole};
use super::preset::DampingPreset;
use crate::fem::BeamSection;
use crate::model::{Dimensions, Materials, MeshSize, OpenNotes};
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

/// Layout version of [`ModalAsset`]; bump on any change of its fields.
pub const FORMAT_VERSION: u32 = 7;
/// The oldest version still read: version 1 is version 3 without the air, version 2's air
/// lacks the compact sources the microphones hear, so it is read without its air, version
/// 3 is version 4 with the erhu's open notes, version 4 is version 5 without the faces'
/// first moments (its microphones hear monopoles alone), version 5 is version 6 without
/// the faces' shadows (its faces radiate alike to every side), and version 6 is version 7
/// without the air's damping between modes (its modes in air each damped alone).
const OLDEST_VERSION: u32 = 1;
/// The first version whose air the engine can hear.
const AIR_VERSION: u32 = 3;
/// The first version whose compact sources carry the faces' first moments.
const MOMENTS_VERSION: u32 = 5;
/// The first version whose air carries the damping between its modes.
const CROSS_DAMPING_VERSION: u32 = 7;
/// The first version whose compact sources carry the skin's and the back's shadows.
const SHADOWS_VERSION: u32 = 6;
const MAGIC: &str = "ERHU-MODAL-ASSET";

/// The paper-mesh asset shipped with the program.
const EMBEDDED: &[u8] = include_bytes!("../../assets/erhu-paper.asset");

/// A point of the body whose motion the engine needs: six DOFs in global axes.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyPoint {
    /// What the point is (`inner_bridge`, `outer_nut`, `receiver`, ...).
    pub name: String,
    /// Position (m).
    pub position: [f64; 3],
    /// `shapes[i]`: mode `i`'s displacement `u, v, w, θx, θy, θz` there (M-normalised).
    pub shapes: Vec<[f64; 6]>,
}

/// The body substructure: the instrument without the strings' playing segments.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyModes {
    /// Angular frequencies ω (rad/s), ascending.
    pub omega: Vec<f64>,
    /// Damping ratio of each mode under the default (loss-factor) preset.
    pub damping_default: Vec<f64>,
    /// Damping ratio of each mode under the paper's `C = 1e-4 K`.
    pub damping_paper: Vec<f64>,
    /// Part holding most of each mode's kinetic energy.
    pub dominant: Vec<String>,
    /// Interface points (each string at the bridge and at the nut) then output points.
    pub points: Vec<BodyPoint>,
    /// Residual flexibility of the truncated modes between all DOFs of `points`
    /// (`6 · points` square, row-major, m/N): the static compliance minus `Σ φφᵀ/ω²` over the
    /// kept modes. Adding it (and the `φφᵀ/ω²` of any mode an engine drops) keeps the
    /// interface's static stiffness exact despite the truncation.
    pub residual_flexibility: Vec<f64>,
}

impl BodyModes {
    /// The damping ratio of each mode under `preset`.
    pub fn damping(&self, preset: DampingPreset) -> &[f64] {
        match preset {
            DampingPreset::Default => &self.damping_default,
            DampingPreset::Paper => &self.damping_paper,
        }
    }
}

/// One string's playing segment, as the engine models it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlayingString {
    /// `inner` or `outer`.
    pub name: String,
    pub section: BeamSection,
    /// Open vibrating length, bridge to nut (m).
    pub length: f64,
    /// Rows: local axes x_S (bridge to nut), y_S, z_S in global coordinates.
    pub axes: [[f64; 3]; 3],
    /// End positions (m).
    pub bridge: [f64; 3],
    pub nut: [f64; 3],
    /// Index into `BodyModes::points` of the body point at each end.
    pub bridge_point: usize,
    pub nut_point: usize,
    /// Distance of the paper's bowing point from the bridge along the string (m).
    pub paper_bow_distance: f64,
}

/// The body in air: its modes with the air's load on them (added mass, radiation damping, the
/// tube's air resonating with the skin), and each mode's radiated field.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AirBody {
    /// The air (kg/m³, m/s).
    pub density: f64,
    pub sound_speed: f64,
    /// The band the air's load was solved over (Hz). Modes below it keep their in-vacuo
    /// shapes; modes above it keep theirs and radiate by the high-frequency model (each a
    /// point source of its power at unit radiation efficiency).
    pub band_hz: [f64; 2],
    /// Centre of the fields' expansion, and the radius of the sphere they are kept on (m):
    /// each field holds outside that sphere.
    pub centre: [f64; 3],
    pub radius: f64,
    /// The modes in air, at the same points as the in-vacuo body; their damping ratios include
    /// the radiation's.
    pub body: BodyModes,
    /// The air's share of each mode's energy.
    pub air_share: Vec<f64>,
    /// The radiation's part of each mode's damping ratio.
    pub radiation_damping: Vec<f64>,
    /// Each mode's pressure field per unit modal velocity.
    pub fields: Vec<Multipole>,
    /// Relative rms misfit of each field to the BEM's pressure on its sphere (0 for the
    /// high-frequency model).
    pub fit_error: Vec<f64>,
    /// `∫ v_n² dS` of each mode over one face of the skin and walls per unit modal velocity
    /// (m²): with the radiation damping, the mode's radiation efficiency.
    pub surface_velocity: Vec<f64>,
    /// The radiation as compact sources: what the engine's microphones hear. Absent (empty)
    /// in a version-2 file, whose air is not read.
    #[serde(default)]
    pub sources: CompactSources,
    /// The damping between modes that one damping ratio a mode leaves out (indices into
    /// `body`'s modes, `a < b`): the air's, and the structure's under each preset. Empty
    /// before version 7.
    #[serde(default)]
    pub cross_damping: Vec<CrossDamping>,
}

impl AirBody {
    /// Each mode's velocity under modal forces `force` held at `omega` (rad/s), the modes
    /// damped by the default preset and by the air's damping between them: the modes the
    /// cross terms join solved together, `(Ω² − ω² + jω(D + C)) q = f`, the rest alone.
    pub fn velocities(&self, omega: f64, force: &[f64]) -> Vec<c64> {
        let body = &self.body;
        let jw = c64::new(0.0, omega);
        let mut v: Vec<c64> = (0..body.omega.len())
            .map(|k| {
                let (o, z) = (body.omega[k], body.damping_default[k]);
                jw * force[k] / c64::new(o * o - omega * omega, 2.0 * z * o * omega)
            })
            .collect();
        let mut joined: Vec<usize> = self.cross_damping.iter().flat_map(|c| [c.a, c.b]).collect();
        joined.sort_unstable();
        joined.dedup();
        if joined.is_empty() {
            return v;
        }
        let at = |m: usize| joined.binary_search(&m).expect("a joined mode");
        let n = joined.len();
        let mut a = Mat::<c64>::from_fn(n, n, |r, c| {
            if r == c {
                let k = joined[r];
                let (o, z) = (body.omega[k], body.damping_default[k]);
                c64::new(o * o - omega * omega, 2.0 * z * o * omega)
            } else {
                c64::new(0.0, 0.0)
            }
        });
        for c in &self.cross_damping {
            let (i, j) = (at(c.a), at(c.b));
            let d = c.under(DampingPreset::Default);
            a[(i, j)] += jw * d;
            a[(j, i)] += jw * d;
        }
        let rhs = Mat::<c64>::from_fn(n, 1, |r, _| c64::new(force[joined[r]], 0.0));
        let q = a.partial_piv_lu().solve(&rhs);
        for (r, &k) in joined.iter().enumerate() {
            v[k] = jw * q[(r, 0)];
        }
        v
    }
}

/// A mode of the full coupled instrument (eq. 13 with the strings), for validation.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FullMode {
    pub freq_hz: f64,
    pub dominant: String,
    /// Kinetic-energy share of each string (inner, outer).
    pub string_share: [f64; 2],
}

/// Everything the engine loads.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModalAsset {
    pub format_version: u32,
    /// The program version that wrote it.
    pub generator: String,
    pub mesh: MeshSize,
    pub dimensions: Dimensions,
    pub materials: Materials,
    /// Highest body frequency kept (Hz).
    pub max_freq_hz: f64,
    pub strings: Vec<PlayingString>,
    pub body: BodyModes,
    /// Open-string modes of the full coupled model below `validation_freq_hz`.
    pub validation_freq_hz: f64,
    pub full_modes: Vec<FullMode>,
    /// The body in air; `None` in a version-1 file.
    #[serde(default)]
    pub air: Option<AirBody>,
    /// What the open strings are tuned to; files before version 4 are all the erhu's D4-A4.
    #[serde(default)]
    pub open_notes: OpenNotes,
}

/// Which body the strings and the listener meet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Medium {
    /// The body alone, as the paper models it.
    #[default]
    Vacuum,
    /// The body loaded by the air around and inside it.
    Air,
}

/// A [`ModalAsset`] that has passed [`ModalAsset::validate`]: what the engine runs on. It is
/// made only by validation ([`ModalAsset::validated`], [`ModalAsset::from_bytes`]), so the
/// engine can index it without checking again; to change one, take it apart with
/// [`into_inner`](Self::into_inner) and validate the result.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidAsset(ModalAsset);

impl std::ops::Deref for ValidAsset {
    type Target = ModalAsset;

    fn deref(&self) -> &ModalAsset {
        &self.0
    }
}

impl ValidAsset {
    /// The asset itself, to change it (then [`ModalAsset::validated`] again).
    pub fn into_inner(self) -> ModalAsset {
        self.0
    }
}

/// Why an asset could not be read.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    #[error("not an erhu modal asset (no `{MAGIC}` header)")]
    NotAnAsset,
    #[error("malformed asset header: {0}")]
    Header(String),
    #[error(
        "asset format version {found} is not supported (this program reads version {FORMAT_VERSION})"
    )]
    Version { found: u32 },
    #[error("asset is truncated: header promises {expected} payload bytes, file has {found}")]
    Truncated { expected: usize, found: usize },
    #[error("asset is corrupt: checksum {found:016x} does not match the header's {expected:016x}")]
    Checksum { expected: u64, found: u64 },
    #[error("asset payload is invalid: {0}")]
    Payload(String),
    #[error("asset is inconsistent: {0}")]
    Inconsistent(String),
    #[error(
        "this asset has no air the microphones can hear (format version {0}, or reduced without it): re-run `erhu reduce` to add it"
    )]
    NoAir(u32),
    #[error("cannot read or write the asset: {0}")]
    Io(#[from] std::io::Error),
}

fn inconsistent<T>(message: String) -> Result<T, AssetError> {
    Err(AssetError::Inconsistent(message))
}

/// `value` within `lo..=hi` (and so finite), or an error naming it.
fn in_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<(), AssetError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        inconsistent(format!("{name} is {value:e}, outside {lo:e} to {hi:e}"))
    }
}

/// FNV-1a, 64 bit: a dependency-free checksum, ample for catching damage.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

impl ModalAsset {
    /// Serialises to the file format.
    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = serde_json::to_vec(self).expect("asset serialises");
        let mut out = format!(
            "{MAGIC} {} {} {:016x}\n",
            self.format_version,
            payload.len(),
            fnv1a(&payload)
        )
        .into_bytes();
        out.extend_from_slice(&payload);
        out
    }

    /// Parses and checks a file's bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<ValidAsset, AssetError> {
        if !bytes.starts_with(MAGIC.as_bytes()) {
            return Err(AssetError::NotAnAsset);
        }
        let end = bytes
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| AssetError::Header("no end of header line".into()))?;
        let header = std::str::from_utf8(&bytes[..end])
            .map_err(|_| AssetError::Header("not text".into()))?;
        let fields: Vec<&str> = header.split_ascii_whitespace().collect();
        if fields.len() != 4 {
            return Err(AssetError::Header(format!(
                "expected 4 fields, found {}",
                fields.len()
            )));
        }
        let version: u32 = fields[1]
            .parse()
            .map_err(|_| AssetError::Header(format!("bad version `{}`", fields[1])))?;
        if !(OLDEST_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(AssetError::Version { found: version });
        }
        let len: usize = fields[2]
            .parse()
            .map_err(|_| AssetError::Header(format!("bad length `{}`", fields[2])))?;
        let sum = u64::from_str_radix(fields[3], 16)
            .map_err(|_| AssetError::Header(format!("bad checksum `{}`", fields[3])))?;
        let payload = &bytes[end + 1..];
        if payload.len() != len {
            return Err(AssetError::Truncated {
                expected: len,
                found: payload.len(),
            });
        }
        let found = fnv1a(payload);
        if found != sum {
            return Err(AssetError::Checksum {
                expected: sum,
                found,
            });
        }
        let mut asset: ModalAsset =
            serde_json::from_slice(payload).map_err(|e| AssetError::Payload(e.to_string()))?;
        if version < AIR_VERSION {
            asset.air = None;
        }
        if asset.format_version != version {
            return Err(AssetError::Header(format!(
                "header says version {version}, payload {}",
                asset.format_version
            )));
        }
        asset.validated()
    }

    /// Reads and checks a file.
    pub fn load(path: &std::path::Path) -> Result<ValidAsset, AssetError> {
        Self::from_bytes(&std::fs::read(path)?)
    }

    /// Writes atomically: to a temporary file beside `path`, then renamed into place.
    pub fn save(&self, path: &std::path::Path) -> Result<(), AssetError> {
        let tmp = path.with_extension("partial");
        std::fs::write(&tmp, self.to_bytes())?;
        std::fs::rename(&tmp, path).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })?;
        Ok(())
    }

    /// The paper-mesh asset built into the program.
    pub fn embedded() -> ValidAsset {
        Self::from_bytes(EMBEDDED).expect("the embedded asset is valid (checked by tests)")
    }

    /// The asset, checked: the only way to the [`ValidAsset`] the engine runs on.
    pub fn validated(self) -> Result<ValidAsset, AssetError> {
        self.validate()?;
        Ok(ValidAsset(self))
    }

    /// Internal consistency and physical ranges: the engine indexes these without further
    /// checks, and builds its state from their values. The ranges are wide (any bowed
    /// string instrument's body and strings lie well inside them) and keep every quantity the
    /// engine derives finite.
    pub fn validate(&self) -> Result<(), AssetError> {
        if !(OLDEST_VERSION..=FORMAT_VERSION).contains(&self.format_version) {
            return Err(AssetError::Version {
                found: self.format_version,
            });
        }
        if self.format_version < AIR_VERSION && self.air.is_some() {
            return inconsistent(format!(
                "a version-{} asset's air is not read",
                self.format_version
            ));
        }
        in_range("max_freq_hz", self.max_freq_hz, 1.0, 1e6)?;
        in_range("validation_freq_hz", self.validation_freq_hz, 1.0, 1e6)?;
        self.open_notes.check().map_err(AssetError::Inconsistent)?;
        if self
            .full_modes
            .iter()
            .any(|m| !(m.freq_hz.is_finite() && m.string_share.iter().all(|s| s.is_finite())))
        {
            return inconsistent("full-model modes must be finite".into());
        }
        validate_modes(&self.body, self.max_freq_hz)?;
        if let Some(air) = &self.air {
            self.validate_air(air)?;
        }
        self.validate_strings()
    }

    fn validate_air(&self, air: &AirBody) -> Result<(), AssetError> {
        in_range("air density (kg/m³)", air.density, 0.01, 2000.0)?;
        in_range("speed of sound (m/s)", air.sound_speed, 50.0, 2000.0)?;
        let [lo, hi] = air.band_hz;
        in_range("air band's lower end (Hz)", lo, 1.0, 1e6)?;
        in_range("air band's upper end (Hz)", hi, lo, 1e6)?;
        for &c in &air.centre {
            in_range("field centre (m)", c.abs(), 0.0, 10.0)?;
        }
        in_range("field sphere's radius (m)", air.radius, 1e-3, 10.0)?;
        // The air's modes also stretch the band's top by a little: allow the body's top.
        validate_modes(&air.body, self.max_freq_hz)?;
        let n = air.body.omega.len();
        if air.air_share.len() != n
            || air.radiation_damping.len() != n
            || air.fields.len() != n
            || air.fit_error.len() != n
            || air.surface_velocity.len() != n
        {
            return inconsistent(format!(
                "{n} modes in air but air-share, radiation or field lists of other lengths"
            ));
        }
        validate_sources(&air.sources, n, self.format_version >= MOMENTS_VERSION)?;
        match (&air.sources.shadows, self.format_version >= SHADOWS_VERSION) {
            (Some(shadows), true) => validate_shadows(shadows)?,
            (None, false) => {}
            (Some(_), false) => {
                return inconsistent(format!(
                    "a version-{} asset's sources carry shadows",
                    self.format_version
                ));
            }
            (None, true) => return inconsistent("the faces' shadows are missing".into()),
        }
        let same_points = air.body.points.len() == self.body.points.len()
            && air
                .body
                .points
                .iter()
                .zip(&self.body.points)
                .all(|(a, b)| a.name == b.name && a.position == b.position);
        if !same_points {
            return inconsistent("the body in air has other points than the body".into());
        }
        if self.format_version < CROSS_DAMPING_VERSION && !air.cross_damping.is_empty() {
            return inconsistent(format!(
                "a version-{} asset's air carries damping between modes",
                self.format_version
            ));
        }
        if air.cross_damping.iter().any(|c| {
            c.a >= c.b
                || c.b >= n
                || !c.air.is_finite()
                || c.structure.iter().any(|s| !s.is_finite())
        }) {
            return inconsistent("a damping term between modes names no pair of modes".into());
        }
        let own: Vec<f64> = (0..n)
            .map(|k| 2.0 * air.radiation_damping[k] * air.body.omega[k])
            .collect();
        let passive = is_passive(&own, &air.cross_damping, |c| c.air)
            && DampingPreset::ALL.into_iter().all(|preset| {
                let whole: Vec<f64> = air
                    .body
                    .damping(preset)
                    .iter()
                    .zip(&air.body.omega)
                    .map(|(z, w)| 2.0 * z * w)
                    .collect();
                is_passive(&whole, &air.cross_damping, |c| c.under(preset))
            });
        if !passive {
            return inconsistent(
                "the damping between the air's modes would feed them energy (not positive semi-definite)"
                    .into(),
            );
        }
        for k in 0..n {
            in_range("air share", air.air_share[k], 0.0, 1.0)?;
            in_range(
                "radiation damping ratio",
                air.radiation_damping[k],
                0.0,
                1e3,
            )?;
            in_range("field fit error", air.fit_error[k], 0.0, 1e3)?;
            in_range(
                "surface velocity integral (m²)",
                air.surface_velocity[k],
                0.0,
                1e6,
            )?;
            let f = &air.fields[k];
            if f.degree > MAX_DEGREE || f.coefficients.len() != (f.degree + 1).pow(2) {
                return inconsistent(format!("mode {k}'s field has a bad degree or length"));
            }
            let k_mode = air.body.omega[k] / air.sound_speed;
            let off = (f.wavenumber - k_mode).abs();
            if off.is_nan() || off > 1e-9 * k_mode {
                return inconsistent(format!("mode {k}'s field is not at its frequency"));
            }
            // Pa per m/s of modal velocity (kg^½·m/s): far above any body's radiation.
            for c in f.coefficients.iter().flatten() {
                in_range("field coefficient", c.abs(), 0.0, 1e9)?;
            }
        }
        Ok(())
    }

    /// The body the strings meet in `medium`.
    pub fn body_in(&self, medium: Medium) -> Result<&BodyModes, AssetError> {
        match (medium, &self.air) {
            (Medium::Vacuum, _) => Ok(&self.body),
            (Medium::Air, Some(air)) => Ok(&air.body),
            (Medium::Air, None) => Err(AssetError::NoAir(self.format_version)),
        }
    }

    /// The medium the engine plays this asset in: air when the asset has it.
    pub fn medium(&self) -> Medium {
        if self.air().is_ok() {
            Medium::Air
        } else {
            Medium::Vacuum
        }
    }

    /// The body in air, or why there is none.
    pub fn air(&self) -> Result<&AirBody, AssetError> {
        self.air
            .as_ref()
            .ok_or(AssetError::NoAir(self.format_version))
    }
}

/// The compact sources of `n` modes (their faces' moments too, when `moments`): the engine
/// runs the tube's resonances as filters, so each must be a damped oscillator.
fn validate_sources(s: &CompactSources, n: usize, moments: bool) -> Result<(), AssetError> {
    if s.skin.len() != n || s.walls.len() != n {
        return inconsistent(format!(
            "{n} modes in air but {} skin and {} wall volume velocities",
            s.skin.len(),
            s.walls.len()
        ));
    }
    let want = if moments { n } else { 0 };
    if s.skin_moment.len() != want || s.walls_moment.len() != want {
        return inconsistent(format!(
            "{n} modes in air but {} skin and {} wall moments",
            s.skin_moment.len(),
            s.walls_moment.len()
        ));
    }
    // m³ per unit modal velocity: the volume velocities' range times a metre.
    for &m in s.skin_moment.iter().chain(&s.walls_moment).flatten() {
        in_range("source moment", m.abs(), 0.0, 1e3)?;
    }
    // m² per unit modal velocity (kg^-½): a square metre of skin at a gram of modal mass.
    for &q in s.skin.iter().chain(&s.walls) {
        in_range("source volume velocity", q.abs(), 0.0, 1e3)?;
    }
    for c in [s.skin_centre, s.walls_centre, s.back_centre]
        .iter()
        .flatten()
    {
        in_range("source position (m)", c.abs(), 0.0, 10.0)?;
    }
    in_range("tube length (m)", s.tube_length, 1e-3, 10.0)?;
    in_range("tube area (m²)", s.tube_area, 1e-6, 10.0)?;
    in_range("tube constant", s.tube.constant.abs(), 0.0, 10.0)?;
    for r in &s.tube.resonances {
        let [re, im] = r.pole;
        if !(re < 0.0 && re > -1e6 && im.abs() < 1e6) {
            return inconsistent(format!(
                "a tube resonance's pole {re:e}{im:+e}j is not damped"
            ));
        }
        in_range("tube residue", r.residue[0].hypot(r.residue[1]), 0.0, 1e7)?;
    }
    Ok(())
}

/// The faces' shadows: a length up to the box's size and a corner from a few hertz to far
/// above any sample rate, so the engine's low-pass stays a stable filter (no corner for a
/// face without a shadow).
fn validate_shadows(s: &Shadows) -> Result<(), AssetError> {
    for face in [s.skin, s.back] {
        in_range("shadow length (m)", face.length, 0.0, 1.0)?;
        if face.length > 0.0 {
            in_range("shadow time constant (s)", face.tau, 1e-7, 0.1)?;
        } else {
            in_range("shadow time constant (s)", face.tau, 0.0, 0.1)?;
        }
    }
    Ok(())
}

/// The checks of one body's modes (in vacuo or in air).
fn validate_modes(b: &BodyModes, max_freq_hz: f64) -> Result<(), AssetError> {
    let n = b.omega.len();
    if b.damping_default.len() != n || b.damping_paper.len() != n || b.dominant.len() != n {
        return inconsistent(format!(
            "{n} body modes but damping/dominant lists of other lengths"
        ));
    }
    let top = std::f64::consts::TAU * max_freq_hz * 1.01;
    for &w in &b.omega {
        in_range("body mode ω (rad/s)", w, f64::MIN_POSITIVE, top)?;
    }
    if b.omega.windows(2).any(|w| w[1] < w[0]) {
        return inconsistent("body frequencies must be ascending".into());
    }
    // A thousand times critical is no vibration at all; beyond, 1/D loses its digits.
    for &z in b.damping_default.iter().chain(&b.damping_paper) {
        in_range("body damping ratio", z, 0.0, 1e3)?;
    }
    for p in &b.points {
        if p.shapes.len() != n {
            return inconsistent(format!(
                "point {} has {} shapes for {n} modes",
                p.name,
                p.shapes.len()
            ));
        }
        // Mass-normalised shapes are at most 1/√m at a point of effective mass m: no
        // point of an instrument carries less than a milligram, or less rotary inertia
        // than a 1 mm steel ball (4e-13 kg m²).
        for s in &p.shapes {
            for &v in &s[..3] {
                in_range("translational mode shape (1/√kg)", v.abs(), 0.0, 1e3)?;
            }
            for &v in &s[3..] {
                in_range("rotational mode shape (1/√(kg m²))", v.abs(), 0.0, 2e6)?;
            }
        }
        for &x in &p.position {
            in_range("body point position (m)", x.abs(), 0.0, 10.0)?;
        }
    }
    let d = 6 * b.points.len();
    let r = &b.residual_flexibility;
    if r.len() != d * d {
        return inconsistent(format!(
            "residual flexibility has {} entries, expected {}",
            r.len(),
            d * d
        ));
    }
    // A compliance: no interface point yields a kilometre per newton.
    for &v in r {
        in_range("residual flexibility", v.abs(), 0.0, 1e3)?;
    }
    let r_max = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..d {
        if r[i * d + i] < -1e-9 * r_max {
            return inconsistent(format!(
                "residual flexibility has a negative diagonal at {i}"
            ));
        }
        for j in 0..i {
            if (r[i * d + j] - r[j * d + i]).abs() > 1e-9 * r_max {
                return inconsistent(format!(
                    "residual flexibility is not symmetric at ({i}, {j})"
                ));
            }
        }
    }
    if !b.points.iter().any(|p| p.name == "receiver") {
        return inconsistent("no `receiver` point".into());
    }
    Ok(())
}

impl ModalAsset {
    fn validate_strings(&self) -> Result<(), AssetError> {
        let points = self.body.points.len();
        if self.strings.len() != 2 {
            return inconsistent(format!("expected 2 strings, found {}", self.strings.len()));
        }
        for (s, expected) in self.strings.iter().zip(["inner", "outer"]) {
            if s.name != expected {
                return inconsistent(format!("string `{}` where `{expected}` belongs", s.name));
            }
            if s.bridge_point >= points || s.nut_point >= points {
                return inconsistent(format!("string {} refers to a missing body point", s.name));
            }
            // Strings of metal, gut or polymer, from a fine violin E to a double bass C.
            let c = &s.section;
            in_range("string Young's modulus (Pa)", c.youngs_modulus, 1e8, 1e13)?;
            in_range("string Poisson's ratio", c.poisson_ratio, -0.99, 0.5)?;
            in_range("string density (kg/m³)", c.density, 100.0, 3e4)?;
            in_range("string section area (m²)", c.area, 1e-10, 1e-4)?;
            in_range("string I_y (m⁴)", c.i_y, 0.0, 1e-8)?;
            in_range("string I_z (m⁴)", c.i_z, 0.0, 1e-8)?;
            in_range("string I_p (m⁴)", c.i_p, 1e-30, 1e-8)?;
            in_range("string tension (N)", c.tension, 0.1, 1e4)?;
            in_range("string length (m)", s.length, 0.01, 3.0)?;
            let fundamental = (c.tension / c.linear_density()).sqrt() / (2.0 * s.length);
            in_range("open string's fundamental (Hz)", fundamental, 10.0, 5e3)?;
            in_range("bowing point (m)", s.paper_bow_distance, 1e-4, s.length)?;
            for &x in s.bridge.iter().chain(&s.nut) {
                in_range("string end position (m)", x.abs(), 0.0, 10.0)?;
            }
            for (i, a) in s.axes.iter().enumerate() {
                for (j, b) in s.axes.iter().enumerate() {
                    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    if (dot - want).abs().is_nan() || (dot - want).abs() >= 1e-6 {
                        return inconsistent(format!(
                            "string {}'s axes are not orthonormal",
                            s.name
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Body point by name.
    pub fn point(&self, name: &str) -> Option<usize> {
        self.body.points.iter().position(|p| p.name == name)
    }

    /// The receiving point on the skin, whose velocity is the paper's audio (figs. 15, 18);
    /// `None` only in an asset that fails [`validate`](Self::validate).
    pub fn receiver_point(&self) -> Option<usize> {
        self.point("receiver")
    }

    /// The body's damping ratio of each mode under `preset`.
    pub fn body_damping(&self, preset: DampingPreset) -> &[f64] {
        self.body.damping(preset)
    }

    /// Holds the body still: every mode shape at the body points and the residual
    /// flexibility zeroed, so the strings' ends see an immovable body (for comparisons with
    /// Kishi's fixed-end string and for isolating the body's effects).
    pub fn hold_body_still(&mut self) {
        for p in &mut self.body.points {
            p.shapes.iter_mut().for_each(|s| *s = [0.0; 6]);
        }
        self.body
            .residual_flexibility
            .iter_mut()
            .for_each(|x| *x = 0.0);
    }
}
