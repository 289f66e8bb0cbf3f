//! Materials and sections of the erhu, exactly as tables 1 and 2 of the paper.

use crate::fem::{BeamSection, ShellSection};
use std::f64::consts::PI;

/// Every material and section the model uses.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Materials {
    pub neck: BeamSection,
    pub pegs: BeamSection,
    pub inner_string: BeamSection,
    pub outer_string: BeamSection,
    pub nut: BeamSection,
    pub soundbox: ShellSection,
    pub bridge: ShellSection,
    pub skin: ShellSection,
    /// The noise suppressor; the paper's model has none.
    #[serde(default)]
    pub suppressor: Suppressor,
}

/// The noise suppressor (a felt or sponge pad wedged between the strings and the skin just
/// below the bridge, which players fit against the wolf). The default damping takes its
/// loss factor for the part `suppressor`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suppressor {
    pub on: bool,
    /// Where it presses, along the strings from the bridge toward their anchor (m).
    pub distance_below_bridge: f64,
    /// The whole pad's mass (kg), shared by the two strings' contacts.
    pub mass: f64,
    /// Its stiffness under each string, pressed normal to the skin (N/m).
    pub stiffness: f64,
    /// Its loss factor η: the share of its strain energy it turns to heat each radian.
    pub loss_factor: f64,
}

impl Default for Suppressor {
    /// Off; when on, a sponge block of about 2 x 1 x 1 cm (polyurethane foam, 30-50 kg/m3,
    /// Young's modulus about 0.1 MPa, compressed to 5 mm under each string over 1 cm2: k =
    /// E A / h = 2,000 N/m) 1.5 cm below the bridge, with foam's loss factor 0.3 (foams and
    /// felts 0.1-0.5). Estimates: no measured erhu suppressor was found.
    fn default() -> Self {
        Self {
            on: false,
            distance_below_bridge: 0.015,
            mass: 0.3e-3,
            stiffness: 2_000.0,
            loss_factor: 0.3,
        }
    }
}

/// Area of an ellipse with semi-axes `a`, `b`.
fn ellipse_area(a: f64, b: f64) -> f64 {
    PI * a * b
}

/// Area of a circle of diameter `d`.
fn disc_area(d: f64) -> f64 {
    PI * d * d / 4.0
}

impl Materials {
    /// Tables 1 and 2. Areas follow from the stated section shapes; the moments of area are
    /// the table's own values (they match the shapes to four digits).
    pub fn paper() -> Self {
        let wood = |i_y, i_z, i_p, area| BeamSection {
            youngs_modulus: 12.4e9,
            poisson_ratio: 0.35,
            density: 1050.0,
            area,
            i_y,
            i_z,
            i_p,
            tension: 0.0,
        };
        Self {
            // Ellipse 10.5 x 7.50 mm: I_y (6.819e-9) is about the local y axis, so the
            // semi-major axis lies along local z.
            neck: wood(6.819e-9, 3.479e-9, 9.741e-9, ellipse_area(10.5e-3, 7.50e-3)),
            pegs: wood(4.909e-10, 4.909e-10, 9.818e-10, disc_area(10.0e-3)),
            inner_string: BeamSection {
                youngs_modulus: 200e9,
                poisson_ratio: 0.35,
                density: 6577.0,
                area: disc_area(0.440e-3),
                i_y: 1.840e-15,
                i_z: 1.840e-15,
                i_p: 3.680e-15,
                tension: 51.68,
            },
            outer_string: BeamSection {
                youngs_modulus: 200e9,
                poisson_ratio: 0.35,
                density: 8363.0,
                area: disc_area(0.260e-3),
                i_y: 2.243e-16,
                i_z: 2.243e-16,
                i_p: 4.486e-16,
                tension: 51.50,
            },
            nut: BeamSection {
                youngs_modulus: 20.0e9,
                poisson_ratio: 0.35,
                density: 7074.0,
                area: ellipse_area(7.50e-3, 6.00e-3),
                i_y: 1.988e-9,
                i_z: 1.272e-9,
                i_p: 3.181e-9,
                tension: 9.786,
            },
            soundbox: ShellSection {
                youngs_modulus: 12.4e9,
                poisson_ratio: 0.35,
                density: 1050.0,
                thickness: 8e-3,
                tension: 0.0,
            },
            bridge: ShellSection {
                youngs_modulus: 11.8e9,
                poisson_ratio: 0.35,
                density: 600.0,
                thickness: 6e-3,
                tension: 0.0,
            },
            skin: ShellSection {
                youngs_modulus: 2.00e9,
                poisson_ratio: 0.35,
                density: 700.0,
                thickness: 0.8e-3,
                tension: 1176.0,
            },
            suppressor: Suppressor::default(),
        }
    }
}

impl Default for Materials {
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's moments of area agree with the stated shapes (to the table's 4 digits).
    #[test]
    fn table_moments_match_the_section_shapes() {
        let m = Materials::paper();
        let ell = |a: f64, b: f64| (PI * a * b.powi(3) / 4.0, PI * a.powi(3) * b / 4.0);
        let (iz, iy) = ell(10.5e-3, 7.5e-3);
        assert!((m.neck.i_z - iz).abs() / iz < 1e-3 && (m.neck.i_y - iy).abs() / iy < 1e-3);
        for (s, d) in [
            (m.inner_string, 0.44e-3f64),
            (m.outer_string, 0.26e-3),
            (m.pegs, 10e-3),
        ] {
            let i = PI * d.powi(4) / 64.0;
            assert!((s.i_y - i).abs() / i < 2e-3, "{d}: {} vs {i}", s.i_y);
        }
    }

    /// Open-string pitch at the design's vibrating length, from tension and mass alone.
    #[test]
    fn tensions_tune_d4_and_a4_at_0_387_m() {
        let m = Materials::paper();
        let f = |s: &BeamSection| (s.tension / s.linear_density()).sqrt() / (2.0 * 0.387);
        assert!(
            (f(&m.inner_string) / 293.66 - 1.0).abs() < 5e-3,
            "{}",
            f(&m.inner_string)
        );
        assert!(
            (f(&m.outer_string) / 440.0 - 1.0).abs() < 5e-3,
            "{}",
            f(&m.outer_string)
        );
    }
}

/// Loss factors η of the parts for the instrument's default damping (modal strain energy).
///
/// Sources and reasoning:
/// - steel strings: Q of 1,000-3,000 for the low partials of plain steel strings (internal
///   friction plus air; Valette & Cuesta, "Mécanique de la corde vibrante", 1993), so
///   η = 4e-4 (Q = 2,500);
/// - hardwood neck, pegs, soundbox and bridge: η of 0.006-0.012 along and across the grain
///   for dense hardwoods (Bucur, "Acoustics of Wood", 2nd ed., 2006), so η = 0.01;
/// - python skin: a collagen membrane; leather and drum skins show η of a few percent, and
///   the erhu's skin is known as strongly damped, so η = 0.04 (an estimate: no published
///   measurement of erhu skin damping was found);
/// - nut (qianjin): a cord wound many times round neck and strings, η = 0.05 (estimate);
/// - noise suppressor: foam or felt, η = 0.3 (foams 0.1-0.5; an estimate).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LossFactors {
    pub strings: f64,
    pub wood: f64,
    pub skin: f64,
    pub nut: f64,
    #[serde(default = "foam_loss_factor")]
    pub suppressor: f64,
}

/// Polyurethane foam and felt: loss factors of 0.1-0.5 (a felt's about 0.2-0.3).
fn foam_loss_factor() -> f64 {
    0.3
}

impl Default for LossFactors {
    fn default() -> Self {
        Self {
            strings: 4e-4,
            wood: 0.01,
            skin: 0.04,
            nut: 0.05,
            suppressor: foam_loss_factor(),
        }
    }
}

impl LossFactors {
    /// η per part, in [`super::Part::ALL`] order.
    pub fn per_part(&self) -> Vec<f64> {
        use super::Part;
        Part::ALL
            .iter()
            .map(|p| match p {
                Part::InnerString | Part::OuterString => self.strings,
                Part::Nut => self.nut,
                Part::Skin => self.skin,
                Part::Neck | Part::Pegs | Part::Soundbox | Part::Bridge => self.wood,
                Part::Suppressor => self.suppressor,
            })
            .collect()
    }
}
