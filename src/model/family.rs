//! The huqin family as the instrument ships it, and a player's adjustments to one of its
//! members: what the plugin's "Instrument" controls turn into a design.
//!
//! The family's designs are the files in `assets/designs/`, compiled in. An adjustment is a
//! ratio to the member's own value, so the same setting means the same change on the erhu,
//! the zhonghu and the gaohu:
//!
//! - the skin's tension and thickness, the box's depth: the design's values times the ratio;
//! - the qianjin: the sounding length times the ratio, the strings retuned to their notes at
//!   the new length as pegs would retune them (their tension goes as the length squared);
//! - the strings' tension at the same open notes: a heavier or lighter gauge, the section's
//!   area times the ratio (a round string's moments times its square), the tension with it,
//!   so `sqrt(T/μ)` and the pitch stay;
//! - the suppressor on or off, and how hard it is pressed: its stiffness times the ratio.

use super::design::{Design, DesignError};
use super::tuning::{bench_retune, ideal_string_hz};

/// A member of the huqin family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Family {
    /// D4-A4, the paper's erhu with a suppressor.
    Erhu,
    /// G3-D4, a larger box.
    Zhonghu,
    /// G4-D5, a smaller box.
    Gaohu,
}

impl Family {
    pub const ALL: [Family; 3] = [Family::Erhu, Family::Zhonghu, Family::Gaohu];

    pub fn name(self) -> &'static str {
        match self {
            Family::Erhu => "erhu",
            Family::Zhonghu => "zhonghu",
            Family::Gaohu => "gaohu",
        }
    }

    /// The design file, as shipped in `assets/designs/`.
    pub fn file(self) -> &'static str {
        match self {
            Family::Erhu => include_str!("../../assets/designs/erhu.json"),
            Family::Zhonghu => include_str!("../../assets/designs/zhonghu.json"),
            Family::Gaohu => include_str!("../../assets/designs/gaohu.json"),
        }
    }

    /// The design, parsed and checked.
    pub fn design(self) -> Result<Design, DesignError> {
        Design::parse(self.file())
    }
}

/// A player's changes to a family member, each a ratio to the member's own value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adjustments {
    pub family: Family,
    pub skin_tension: f64,
    pub skin_thickness: f64,
    /// The strings' tension at the same open notes (a heavier gauge above 1).
    pub string_tension: f64,
    pub box_depth: f64,
    /// The sounding length the qianjin leaves.
    pub qianjin: f64,
    pub suppressor: bool,
    /// How hard the suppressor is pressed: its stiffness.
    pub suppressor_pressure: f64,
}

impl Adjustments {
    /// `family` as it ships: every ratio 1, the suppressor as its design has it.
    pub fn none(family: Family, suppressor: bool) -> Self {
        Self {
            family,
            skin_tension: 1.0,
            skin_thickness: 1.0,
            string_tension: 1.0,
            box_depth: 1.0,
            qianjin: 1.0,
            suppressor,
            suppressor_pressure: 1.0,
        }
    }

    /// The adjusted design, checked as a design file is: a ratio that takes a value out of
    /// its physical range is refused, naming the design's key.
    pub fn design(&self) -> Result<Design, DesignError> {
        for (key, ratio) in [
            ("skin tension", self.skin_tension),
            ("skin thickness", self.skin_thickness),
            ("string tension", self.string_tension),
            ("box depth", self.box_depth),
            ("qianjin", self.qianjin),
            ("suppressor pressure", self.suppressor_pressure),
        ] {
            if !(ratio.is_finite() && ratio > 0.0) {
                return Err(DesignError::OutOfRange {
                    key: key.into(),
                    value: ratio,
                    lo: f64::MIN_POSITIVE,
                    hi: f64::INFINITY,
                    unit: "",
                    why: "a positive ratio to the design's value",
                });
            }
        }
        let mut design = self.family.design()?;
        let unchanged = *self == Adjustments::none(self.family, design.materials.suppressor.on);
        if unchanged {
            return Ok(design);
        }
        design.name = format!("{} (adjusted)", design.name);
        let (d, m) = (&mut design.dimensions, &mut design.materials);
        m.skin.tension *= self.skin_tension;
        m.skin.thickness *= self.skin_thickness;
        d.box_depth *= self.box_depth;
        d.vibrating_length *= self.qianjin;
        for (section, hz) in [
            (&mut m.inner_string, design.open_notes.inner_hz),
            (&mut m.outer_string, design.open_notes.outer_hz),
        ] {
            // The pegs retune the string to its note at the new length first.
            if let Some(ratio) = bench_retune(ideal_string_hz(section, d.vibrating_length), hz) {
                section.tension *= ratio * ratio;
            }
            let x = self.string_tension;
            section.tension *= x;
            section.area *= x;
            section.i_y *= x * x;
            section.i_z *= x * x;
            section.i_p *= x * x;
        }
        m.suppressor.on = self.suppressor;
        // A pad that is not fitted presses on nothing.
        if self.suppressor {
            m.suppressor.stiffness *= self.suppressor_pressure;
        }
        design.validate()?;
        Ok(design)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_member_parses_and_none_is_its_file() {
        for f in Family::ALL {
            let d = f.design().unwrap();
            let none = Adjustments::none(f, d.materials.suppressor.on);
            assert_eq!(none.design().unwrap(), d, "{}", f.name());
        }
    }

    #[test]
    fn a_heavier_gauge_keeps_the_note_and_a_shorter_length_retunes() {
        let base = Family::Erhu.design().unwrap();
        let heavy = Adjustments {
            string_tension: 1.3,
            ..Adjustments::none(Family::Erhu, true)
        }
        .design()
        .unwrap();
        let s0 = &base.materials.inner_string;
        let s1 = &heavy.materials.inner_string;
        let l = base.dimensions.vibrating_length;
        assert!((s1.tension / s0.tension - 1.3).abs() < 1e-12);
        // The same pitch to rounding.
        let f0 = ideal_string_hz(s0, l);
        let f1 = ideal_string_hz(s1, l);
        assert!((f1 / f0 - 1.0).abs() < 1e-12, "{f0} {f1}");

        let short = Adjustments {
            qianjin: 0.9,
            ..Adjustments::none(Family::Erhu, true)
        }
        .design()
        .unwrap();
        let s = &short.materials.outer_string;
        let hz = ideal_string_hz(s, short.dimensions.vibrating_length);
        let cents = 1200.0 * (hz / short.open_notes.outer_hz).log2();
        assert!(
            cents.abs() < 1e-6,
            "{cents} cents off after the qianjin moved"
        );
    }

    #[test]
    fn out_of_range_adjustments_name_the_design_key() {
        let thin = Adjustments {
            skin_thickness: 0.01,
            ..Adjustments::none(Family::Erhu, true)
        };
        let e = thin.design().unwrap_err().to_string();
        assert!(e.contains("materials.skin"), "{e}");
        let long = Adjustments {
            qianjin: 1.8,
            ..Adjustments::none(Family::Erhu, true)
        };
        let e = long.design().unwrap_err().to_string();
        assert!(e.contains("dimensions.vibrating_length"), "{e}");
        let nan = Adjustments {
            box_depth: f64::NAN,
            ..Adjustments::none(Family::Gaohu, true)
        };
        assert!(nan.design().unwrap_err().to_string().contains("box depth"));
    }
}
