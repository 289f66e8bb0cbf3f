//! The bow-friction law of eq. 1 and its per-sample solve.
//!
//! With `Δv = v_S - v_B` (string velocity along the bow minus bow velocity), eq. 1 gives the
//! friction force on the string `f_N = f_B μ(Δv)`:
//!
//! ```text
//! μ(Δv) =  μ_d - (μ_s - μ_d) v0 / Δv     Δv < -v0      (slipping, string slower than bow)
//!         -μ_s Δv / v0                   |Δv| < v0     (sticking: a steep linear branch)
//!         -μ_d - (μ_s - μ_d) v0 / Δv     Δv ≥ +v0      (slipping, string faster than bow)
//! ```
//!
//! The string's velocity at the bow answers the force instantly: `Δv = Δv_free + Y f_N` with
//! admittance `Y > 0` (the modal update gives both). So each sample intersects a line with
//! the curve: linear on the stick branch, a quadratic on each slip branch; no iteration. Where
//! the line meets the curve three times the previous state decides (stick stays stick while
//! it can, slip stays slip): the hysteresis of Friedlander's construction.

/// Friction constants of eq. 1. The paper gives no values; defaults are mid-range rosin
/// values from bowed-string measurements (Smith & Woodhouse 2000; Galluzzo 2003: μ_s
/// 0.6-0.8, μ_d 0.2-0.35).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrictionLaw {
    /// Static (maximum) coefficient μ_s.
    pub mu_s: f64,
    /// Dynamic (limiting) coefficient μ_d, below μ_s.
    pub mu_d: f64,
    /// Velocity scale v0 (m/s) of the stick branch and of the slip curves' decay.
    pub v0: f64,
}

impl Default for FrictionLaw {
    fn default() -> Self {
        Self {
            mu_s: 0.8,
            mu_d: 0.3,
            v0: 0.01,
        }
    }
}

/// Which branch the contact is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Contact {
    #[default]
    Stick,
    /// String slower than the bow (`Δv < -v0`).
    SlipBehind,
    /// String faster than the bow (`Δv > v0`).
    SlipAhead,
}

impl FrictionLaw {
    /// Clamps the constants into the physical range (`0 ≤ μ_d < μ_s`, `v0 > 0`), so any
    /// parameter value gives a well-posed law.
    pub fn sanitized(self) -> Self {
        let finite = |x: f64, d: f64| if x.is_finite() { x } else { d };
        let mu_s = finite(self.mu_s, 0.8).clamp(1e-3, 10.0);
        let mu_d = finite(self.mu_d, 0.3).clamp(0.0, mu_s * 0.999);
        let v0 = finite(self.v0, 0.01).clamp(1e-6, 10.0);
        Self { mu_s, mu_d, v0 }
    }

    /// μ(Δv) of eq. 1.
    pub fn coefficient(&self, dv: f64) -> f64 {
        let (ms, md, v0) = (self.mu_s, self.mu_d, self.v0);
        if dv < -v0 {
            md - (ms - md) * v0 / dv
        } else if dv < v0 {
            -ms * dv / v0
        } else {
            -md - (ms - md) * v0 / dv
        }
    }

    /// Solves `f = f_B μ(dv_free + y f)` for the friction force `f`, given the previous
    /// contact state. `y` is the admittance (m/s per N, > 0), `f_b ≥ 0` the bow force.
    pub fn solve(&self, dv_free: f64, y: f64, f_b: f64, previous: Contact) -> (f64, Contact) {
        // Lifted bow, or a value no physical state produces: no friction.
        if !(f_b > 0.0 && f_b.is_finite() && dv_free.is_finite() && y.is_finite()) {
            return (0.0, Contact::Stick);
        }
        let y = y.max(0.0);
        let stick = self.stick_solution(dv_free, y, f_b);
        let behind = self.slip_solution(dv_free, y, f_b, Contact::SlipBehind);
        let ahead = self.slip_solution(dv_free, y, f_b, Contact::SlipAhead);
        let order: [Contact; 3] = match previous {
            Contact::Stick => [Contact::Stick, Contact::SlipBehind, Contact::SlipAhead],
            Contact::SlipBehind => [Contact::SlipBehind, Contact::Stick, Contact::SlipAhead],
            Contact::SlipAhead => [Contact::SlipAhead, Contact::Stick, Contact::SlipBehind],
        };
        for c in order {
            let f = match c {
                Contact::Stick => stick,
                Contact::SlipBehind => behind,
                Contact::SlipAhead => ahead,
            };
            // |μ| ≤ μ_s bounds the force; the clamp only acts when extreme inputs overflow
            // the quadratic.
            if let Some(f) = f.filter(|f| f.is_finite()) {
                let limit = self.mu_s * f_b;
                return (f.clamp(-limit, limit), c);
            }
        }
        // The curve is continuous and the line has positive slope in Δv, so some branch
        // always intersects; this is only reached through rounding at a branch edge.
        let f = f_b * self.coefficient(dv_free).clamp(-self.mu_s, self.mu_s);
        (f, Contact::Stick)
    }

    /// Intersection with the linear branch, if it lies on it.
    fn stick_solution(&self, dv_free: f64, y: f64, f_b: f64) -> Option<f64> {
        let k = self.mu_s * f_b / self.v0;
        let f = -k * dv_free / (1.0 + k * y);
        let dv = dv_free + y * f;
        (dv.abs() <= self.v0).then_some(f)
    }

    /// Intersection with a slip branch: `f Δv = f_B (±μ_d Δv - (μ_s - μ_d) v0)` (+ behind,
    /// - ahead) with `Δv = dv_free + y f`, a quadratic in `f`.
    fn slip_solution(&self, dv_free: f64, y: f64, f_b: f64, branch: Contact) -> Option<f64> {
        let (ms, md, v0) = (self.mu_s, self.mu_d, self.v0);
        let sign = if branch == Contact::SlipBehind {
            1.0
        } else {
            -1.0
        };
        let on_branch = |dv: f64| if sign > 0.0 { dv < -v0 } else { dv >= v0 };
        if y == 0.0 {
            return on_branch(dv_free).then(|| f_b * self.coefficient(dv_free));
        }
        // y f² + (dv_free - sign μ_d f_B y) f - f_B (sign μ_d dv_free - (μ_s - μ_d) v0) = 0
        let a = y;
        let b = dv_free - sign * md * f_b * y;
        let c = -f_b * (sign * md * dv_free - (ms - md) * v0);
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        // Numerically stable roots.
        let q = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
        let roots = [q / a, if q != 0.0 { c / q } else { -b / a }];
        // Of the admissible roots, the one nearest the free state (smallest |f|) is the one
        // the contact reaches first.
        roots
            .into_iter()
            .filter(|f| f.is_finite() && on_branch(dv_free + y * f))
            .filter(|f| sign * f >= 0.0)
            .min_by(|p, q| p.abs().total_cmp(&q.abs()))
    }
}

/// Schelleng's (1973) largest bow force for Helmholtz motion, in the form Woodhouse and
/// Galluzzo (2004) give it: `2 Z v_B / ((μ_s - μ_d) β)`, with `Z = sqrt(T μ)` the string's
/// wave impedance (kg/s), `v_B` the bow's speed, `β` its distance from the bridge over the
/// sounding length. Above it the string is pressed past Helmholtz motion (it flattens, then
/// goes raucous).
pub fn schelleng_max_force(impedance: f64, bow_speed: f64, dmu: f64, beta: f64) -> f64 {
    2.0 * impedance * bow_speed / (dmu * beta)
}

/// Schelleng's least bow force for Helmholtz motion, as Woodhouse and Galluzzo give it:
/// `Z² v_B / (2 R (μ_s - μ_d) β²)`, with `R` the resistance terminating the string into
/// which all its losses are lumped (kg/s). Below it the bow cannot hold the string through
/// the stick (two or more slips a period).
pub fn schelleng_min_force(
    impedance: f64,
    bow_speed: f64,
    dmu: f64,
    beta: f64,
    resistance: f64,
) -> f64 {
    impedance * impedance * bow_speed / (2.0 * resistance * dmu * beta * beta)
}

/// A string's resistance `R` from the free decay of its fundamental: a string of wave
/// impedance `Z` reflected at `R ≫ Z` loses `2 Z / R` of its wave amplitude a round trip,
/// so a decay rate `σ` (1/s) at `f0` means `R = 2 Z f0 / σ`.
pub fn termination_resistance(impedance: f64, f0: f64, sigma: f64) -> f64 {
    2.0 * impedance * f0 / sigma
}

/// Schelleng's limits for one string and bow speed, as functions of β.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchellengLimits {
    pub impedance: f64,
    pub bow_speed: f64,
    pub dmu: f64,
    pub resistance: f64,
}

impl SchellengLimits {
    pub fn max_force(&self, beta: f64) -> f64 {
        schelleng_max_force(self.impedance, self.bow_speed, self.dmu, beta)
    }

    pub fn min_force(&self, beta: f64) -> f64 {
        schelleng_min_force(
            self.impedance,
            self.bow_speed,
            self.dmu,
            beta,
            self.resistance,
        )
    }
}

/// Weight θ of the new friction force in the contact's impulse over a sample,
/// `h (θ f_new + (1 - θ) f_old)` (see [`ThetaContact`]). ½ is the
/// trapezoidal rule, whose stick alternates undamped; 1 is backward Euler, which damps it at
/// once but shifts the friction half a sample and moves the bowed pitch by a cent. At
/// 48 kHz θ = 0.6 damps the stick's alternation by 0.67 a sample and keeps the pitch within
/// 0.2 cent of the trapezoidal rule's (`tests/instrument.rs`, `tests/reference.rs`). θ - ½
/// falls as the step, so the alternation dies at the same rate in time at every sample rate
/// (about 2·10⁴ per second, a 50 µs time constant) while the rule's first-order error,
/// (θ - ½) h, shrinks as h²: the scheme stays second order.
pub fn contact_theta(sample_rate: f64) -> f64 {
    0.5 + 0.1 * (48_000.0 / sample_rate).min(2.0)
}

/// The bow-string contact over one sample, its force integrated by the θ-method of
/// [`contact_theta`] while the string's modes keep the trapezoidal rule.
///
/// The bowed string has two transverse planes (y_S, z_S); the friction force `f_N` acts along
/// the bowing direction `along` and so on both. Over a sample the string receives the impulse
/// `h (θ f_N + (1 - θ) f_prev)` on each plane, which the modes' trapezoidal sum takes as the
/// pair `(f_prev + applied)/2` with `applied = 2θ f_N + (1 - 2θ) f_prev`. Under the
/// trapezoidal rule (θ = ½) the stick branch, a damper `k = μ_s f_B / v0` on a bow point of
/// admittance `Y` (about 1 m/s per N per sample), has the amplification
/// `(1 - kY)/(1 + kY) ≈ -1`: the stick force alternates sample to sample and its peaks reach
/// `μ_s f_B` early. With θ > ½ it is `-(1 - θ)/θ` in the stiff limit, damped; only the contact
/// force is treated so, and the free string keeps its trapezoidal (prewarped) pitch.
#[derive(Clone, Debug)]
pub struct ThetaContact {
    theta: f64,
    state: Contact,
    /// The friction force of the last sample on each plane (N), the one the string's stored
    /// accelerations hold.
    held: [f64; 2],
}

/// What [`ThetaContact::solve`] decided for one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// The friction force `f_N` along the bowing direction (N).
    pub friction: f64,
    /// What each plane's trapezoidal sum takes as this sample's force (N).
    pub applied: [f64; 2],
    /// `applied - f_N along`: alternating from sample to sample, it moves neither
    /// displacement nor velocity (the trapezoidal rule's response at the Nyquist rate is
    /// nil), only the stored accelerations, from which the string takes it back out.
    pub excess: [f64; 2],
}

impl ThetaContact {
    /// A contact at rest (sticking, no force) for a string stepped at `sample_rate`.
    pub fn new(sample_rate: f64) -> Self {
        Self {
            theta: contact_theta(sample_rate),
            state: Contact::Stick,
            held: [0.0; 2],
        }
    }

    /// Solves eq. 1 for this sample. `v_free` is the bow point's velocity along the bowing
    /// direction with no new friction force (m/s), `admittance[b]` that velocity's response
    /// to a newton on plane `b` (m/s per N), `along` the bowing direction in (y_S, z_S),
    /// `speed` the bow's and `force` the bow force `f_B` (N).
    pub fn solve(
        &mut self,
        law: &FrictionLaw,
        v_free: f64,
        admittance: [f64; 2],
        along: [f64; 2],
        speed: f64,
        force: f64,
    ) -> ContactForce {
        let (th, held) = (self.theta, self.held);
        let y_eff = along[0] * admittance[0] + along[1] * admittance[1];
        let dv_free =
            v_free + (1.0 - 2.0 * th) * (admittance[0] * held[0] + admittance[1] * held[1]) - speed;
        let (f_n, state) = law.solve(dv_free, 2.0 * th * y_eff, force, self.state);
        self.state = if force > 0.0 { state } else { Contact::Stick };
        let applied = [0, 1].map(|b| 2.0 * th * f_n * along[b] + (1.0 - 2.0 * th) * held[b]);
        let excess = [0, 1].map(|b| applied[b] - f_n * along[b]);
        self.held = [f_n * along[0], f_n * along[1]];
        ContactForce {
            friction: f_n,
            applied,
            excess,
        }
    }

    /// The last sample's friction force on each plane (N).
    pub fn held(&self) -> [f64; 2] {
        self.held
    }

    /// Whether the bow slipped in the last sample.
    pub fn slipping(&self) -> bool {
        self.state != Contact::Stick
    }

    /// Back to rest, at the same sample rate.
    pub fn reset(&mut self) {
        self.state = Contact::Stick;
        self.held = [0.0; 2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn coefficient_is_continuous_and_bounded_by_mu_s() {
        let law = FrictionLaw::default();
        for dv in [-law.v0, law.v0] {
            let below = law.coefficient(dv - 1e-12);
            let above = law.coefficient(dv + 1e-12);
            assert!(
                (below - above).abs() < 1e-6,
                "jump at {dv}: {below} vs {above}"
            );
        }
        assert!((law.coefficient(-law.v0) - law.mu_s).abs() < 1e-12);
        for i in -1000..1000 {
            let c = law.coefficient(i as f64 * 1e-3);
            assert!(c.abs() <= law.mu_s + 1e-12);
        }
        // Far from sticking it tends to ±μ_d, opposing the relative motion.
        assert!((law.coefficient(-100.0) - law.mu_d).abs() < 1e-3);
        assert!((law.coefficient(100.0) + law.mu_d).abs() < 1e-3);
    }

    proptest! {
        #[test]
        fn solution_satisfies_the_law(
            dv_free in -5.0f64..5.0,
            y in 0.0f64..20.0,
            f_b in 0.01f64..5.0,
            prev in 0usize..3,
        ) {
            let law = FrictionLaw::default();
            let previous = [Contact::Stick, Contact::SlipBehind, Contact::SlipAhead][prev];
            let (f, _) = law.solve(dv_free, y, f_b, previous);
            prop_assert!(f.is_finite());
            prop_assert!(f.abs() <= law.mu_s * f_b * (1.0 + 1e-9));
            let dv = dv_free + y * f;
            let want = f_b * law.coefficient(dv);
            prop_assert!((f - want).abs() <= 1e-9 * f_b.max(1.0), "f {f} vs law {want} at dv {dv}");
        }

        #[test]
        fn any_input_gives_a_finite_bounded_force(
            dv_free in proptest::num::f64::ANY,
            y in proptest::num::f64::ANY,
            f_b in proptest::num::f64::ANY,
        ) {
            let law = FrictionLaw::default();
            let (f, _) = law.solve(dv_free, y, f_b, Contact::Stick);
            prop_assert!(f.is_finite());
            if f_b.is_finite() {
                prop_assert!(f.abs() <= law.mu_s * f_b.abs() * (1.0 + 1e-9) + 1e-300);
            }
        }
    }

    #[test]
    fn hysteresis_keeps_the_previous_branch_when_both_exist() {
        // Small admittance (steep line): the line crosses stick and one slip branch.
        let law = FrictionLaw {
            mu_s: 0.8,
            mu_d: 0.3,
            v0: 0.001,
        };
        let (f_b, y) = (1.0, 5e-4);
        // Find a dv_free with both a stick and a slip-behind solution.
        let mut both = None;
        for i in 0..20000 {
            let dv = -i as f64 * 1e-5;
            if law.stick_solution(dv, y, f_b).is_some()
                && law.slip_solution(dv, y, f_b, Contact::SlipBehind).is_some()
            {
                both = Some(dv);
                break;
            }
        }
        let dv = both.expect("a bistable point");
        assert_eq!(law.solve(dv, y, f_b, Contact::Stick).1, Contact::Stick);
        assert_eq!(
            law.solve(dv, y, f_b, Contact::SlipBehind).1,
            Contact::SlipBehind
        );
    }
}
