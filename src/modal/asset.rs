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

use super::preset::DampingPreset;
use crate::fem::BeamSection;
use crate::model::{Dimensions, Materials, MeshSize};

/// Layout version of [`ModalAsset`]; bump on any change of its fields.
pub const FORMAT_VERSION: u32 = 1;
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
    #[error("cannot read or write the asset: {0}")]
    Io(#[from] std::io::Error),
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
            "{MAGIC} {FORMAT_VERSION} {} {:016x}\n",
            payload.len(),
            fnv1a(&payload)
        )
        .into_bytes();
        out.extend_from_slice(&payload);
        out
    }

    /// Parses and checks a file's bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, AssetError> {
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
        if version != FORMAT_VERSION {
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
        let asset: ModalAsset =
            serde_json::from_slice(payload).map_err(|e| AssetError::Payload(e.to_string()))?;
        asset.validate()?;
        Ok(asset)
    }

    /// Reads and checks a file.
    pub fn load(path: &std::path::Path) -> Result<Self, AssetError> {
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
    pub fn embedded() -> Self {
        Self::from_bytes(EMBEDDED).expect("the embedded asset is valid (checked by tests)")
    }

    /// Internal consistency: the engine indexes these without further checks.
    pub fn validate(&self) -> Result<(), AssetError> {
        let bad = |m: String| Err(AssetError::Inconsistent(m));
        if self.format_version != FORMAT_VERSION {
            return Err(AssetError::Version {
                found: self.format_version,
            });
        }
        let b = &self.body;
        let n = b.omega.len();
        if b.damping_default.len() != n || b.damping_paper.len() != n || b.dominant.len() != n {
            return bad(format!(
                "{n} body modes but damping/dominant lists of other lengths"
            ));
        }
        if b.omega.iter().any(|w| !(w.is_finite() && *w > 0.0))
            || b.omega.windows(2).any(|w| w[1] < w[0])
        {
            return bad("body frequencies must be positive, finite and ascending".into());
        }
        if b.damping_default
            .iter()
            .chain(&b.damping_paper)
            .any(|z| !(z.is_finite() && *z >= 0.0))
        {
            return bad("damping ratios must be finite and non-negative".into());
        }
        for p in &b.points {
            if p.shapes.len() != n {
                return bad(format!(
                    "point {} has {} shapes for {n} modes",
                    p.name,
                    p.shapes.len()
                ));
            }
            if p.shapes.iter().flatten().any(|v| !v.is_finite()) {
                return bad(format!("point {} has non-finite shapes", p.name));
            }
        }
        let d = 6 * b.points.len();
        if b.residual_flexibility.len() != d * d {
            return bad(format!(
                "residual flexibility has {} entries, expected {}",
                b.residual_flexibility.len(),
                d * d
            ));
        }
        if b.residual_flexibility.iter().any(|v| !v.is_finite()) {
            return bad("residual flexibility has non-finite entries".into());
        }
        if !b.points.iter().any(|p| p.name == "receiver") {
            return bad("no `receiver` point".into());
        }
        if self.strings.len() != 2 {
            return bad(format!("expected 2 strings, found {}", self.strings.len()));
        }
        for s in &self.strings {
            if s.bridge_point >= b.points.len() || s.nut_point >= b.points.len() {
                return bad(format!("string {} refers to a missing body point", s.name));
            }
            if !(s.length > 0.0 && s.section.tension > 0.0 && s.section.linear_density() > 0.0) {
                return bad(format!(
                    "string {} has a non-physical section or length",
                    s.name
                ));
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
        match preset {
            DampingPreset::Default => &self.body.damping_default,
            DampingPreset::Paper => &self.body.damping_paper,
        }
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
