//! The bow as eqs. 14-15 describe it: moving at `v_B` along a direction inclined by θ + π to
//! the string's y_S axis, pressing with `f_B` normal to that direction.

use super::friction::{Contact, FrictionLaw};
use super::modal_bank::ModalBank;

/// What the player does with the bow, per sample.
#[derive(Clone, Copy, Debug, PartialEq)]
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

/// One sample of the bow-string contact on a string with two transverse mode banks (y_S and
/// z_S) collocated at the bowing point.
#[derive(Clone, Debug)]
pub struct BowContact {
    pub state: Contact,
    /// Friction force f_N along ŷ in the last sample (N).
    pub friction: f64,
    /// Relative velocity along ŷ in the last sample (m/s).
    pub relative_velocity: f64,
    /// The last friction force on (y_S, z_S) (N), the one the banks hold.
    held: [f64; 2],
    /// θ of the impulse at this sample rate (`coupled::contact_theta`).
    theta: f64,
}

impl BowContact {
    /// A contact at rest (sticking) for banks stepped at `sample_rate`.
    pub fn new(sample_rate: f64) -> Self {
        Self {
            state: Contact::Stick,
            friction: 0.0,
            relative_velocity: 0.0,
            held: [0.0; 2],
            theta: super::coupled::contact_theta(sample_rate),
        }
    }

    /// Back to rest, at the same sample rate.
    pub fn reset(&mut self) {
        *self = Self {
            theta: self.theta,
            ..Self::new(48_000.0)
        };
    }

    /// Advances both banks one sample under the bow. Returns the string forces (f_y, f_z).
    pub fn step(
        &mut self,
        law: &FrictionLaw,
        bow: BowInput,
        y: &mut ModalBank,
        z: &mut ModalBank,
    ) -> [f64; 2] {
        let (speed, force, angle) = bow.sanitized();
        let (along, normal) = directions(angle);
        let vy = y.predict();
        let vz = z.predict();
        let (yy, yz) = (y.admittance(), z.admittance());
        // The pressing force is known: its share of the next velocity joins the free part.
        let vy_free = vy + yy * normal[0] * force;
        let vz_free = vz + yz * normal[1] * force;
        // The friction force by the θ-method, as in `coupled::Coupled::step` (which says
        // why): the banks' trapezoidal sum (held + applied) is twice the new force.
        let held = self.held;
        let th = self.theta;
        let v_along = along[0] * vy_free
            + along[1] * vz_free
            + (1.0 - 2.0 * th) * (along[0] * yy * held[0] + along[1] * yz * held[1]);
        let y_along = along[0] * along[0] * yy + along[1] * along[1] * yz;
        let (f_n, state) = law.solve(v_along - speed, 2.0 * th * y_along, force, self.state);
        // Eq. 15: back to the string axes.
        let fy = along[0] * f_n + normal[0] * force;
        let fz = along[1] * f_n + normal[1] * force;
        y.commit(2.0 * th * along[0] * f_n + (1.0 - 2.0 * th) * held[0] + normal[0] * force);
        z.commit(2.0 * th * along[1] * f_n + (1.0 - 2.0 * th) * held[1] + normal[1] * force);
        y.hold_force(fy);
        z.hold_force(fz);
        self.held = [along[0] * f_n, along[1] * f_n];
        self.state = if force > 0.0 { state } else { Contact::Stick };
        self.friction = f_n;
        self.relative_velocity = v_along + 2.0 * th * y_along * f_n - speed;
        [fy, fz]
    }
}
