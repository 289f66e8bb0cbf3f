//! The medium: air at rest.

/// Density and speed of sound; both checked to be physical.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Air {
    /// kg/m³.
    pub density: f64,
    /// m/s.
    pub sound_speed: f64,
}

impl Default for Air {
    /// Dry air at 20 °C and 101.325 kPa.
    fn default() -> Self {
        Self {
            density: 1.204,
            sound_speed: 343.2,
        }
    }
}

impl Air {
    /// A medium, or why it is not one (ranges span every gas and liquid an instrument meets).
    pub fn new(density: f64, sound_speed: f64) -> Result<Self, String> {
        if !(0.01..=2000.0).contains(&density) {
            return Err(format!("air density {density} kg/m³ is outside 0.01..2000"));
        }
        if !(50.0..=2000.0).contains(&sound_speed) {
            return Err(format!(
                "speed of sound {sound_speed} m/s is outside 50..2000"
            ));
        }
        Ok(Self {
            density,
            sound_speed,
        })
    }

    /// `k = ω / c`.
    pub fn wavenumber(&self, frequency: f64) -> f64 {
        2.0 * std::f64::consts::PI * frequency / self.sound_speed
    }

    /// `ρc`, the plane-wave impedance (Pa·s/m).
    pub fn impedance(&self) -> f64 {
        self.density * self.sound_speed
    }
}
