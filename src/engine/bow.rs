//! The bow as eqs. 14-15 describe it: moving at `v_B` along a direction inclined by θ + π to
//! the string's y_S axis, pressing with `f_B` normal to that direction.

/// What the player does with the bow, per sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BowInput {
    /// Bow speed v_B (m/s); its sign is the stroke direction.
    pub speed: f64,
    /// Bow force f_B (N), ≥ 0; zero lifts the bow.
    pub force: f64,
    /// Inclination θ (rad) of the bowing direction from y_S (eq. 14 uses θ + π).
    pub angle: f64,
}

impl BowInput {
    /// The bow as the contact sees it: a non-finite value (a broken automation lane) lifts
    /// the bow or stops it instead of poisoning the state. Returns (speed, force, angle).
    pub fn sanitized(self) -> (f64, f64, f64) {
        let speed = if self.speed.is_finite() {
            self.speed
        } else {
            0.0
        };
        let force = if self.force.is_finite() {
            self.force.max(0.0)
        } else {
            0.0
        };
        let angle = if self.angle.is_finite() {
            self.angle
        } else {
            0.0
        };
        (speed, force, angle)
    }
}

/// Unit vectors of eqs. 14-15 in the string's (y_S, z_S) plane: `along` is the bowing
/// direction ŷ, `normal` the pressing direction ẑ.
pub fn directions(angle: f64) -> ([f64; 2], [f64; 2]) {
    let a = angle + std::f64::consts::PI;
    let (s, c) = a.sin_cos();
    ([c, s], [-s, c])
}
