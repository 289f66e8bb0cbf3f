//! What a microphone hears: the body's radiation as a few compact sources, the law the engine
//! runs per sample.
//!
//! Below the skin's coincidence the erhu radiates as a drum with an open-backed tube: the
//! skin's front face pushes a volume velocity `Q_s` into the room, the walls' outer faces
//! `Q_w`, and what the skin's and walls' inner faces push into the tube leaves by the open
//! back as `−T(ω)(Q_s + Q_w)`, `T` the tube's plane-wave transfer (its quarter-wave
//! resonances). Each is a monopole at its face's centre:
//!
//! `p(x) = jωρ/(4π) Σ_s Q_s e^{−jk r_s} / r_s`.
//!
//! The skin's and the walls' faces also carry their first moments `M = ∫ (y − c) v_n dS`
//! about their centres `c` as dipoles, `jωρ/(4π) (jk + 1/r_s) (r̂_s·M) e^{−jk r_s} / r_s`:
//! a mode whose volume velocity cancels (a skin mode with a nodal diameter, a wall's
//! rocking) still radiates off the axis. In time, a face is heard as
//! `ρ/(4π r) [Q̇ + r̂·(M̈/c + Ṁ/r)](t − r/c)`.
//!
//! The box hides each face from the far side. The skin and the open back each carry an
//! axial dipole along their outward normal `n̂`, `M_a = ℓ Q n̂ / (1 + sτ)` ([`FaceShadow`],
//! fitted per design to the BEM's piston drive of the skin, `modal::shadow`): at low
//! frequency a length `ℓ`, the face's acoustic centre standing that far outside it (the
//! open end's is about its end correction); from `1/τ` up, a far field `1 + β cos θ`
//! (`β = ℓ/(cτ)`), louder on the face's own side. The tube's length is the BEM's too.
//!
//! Each `Q` is linear in the modal velocities, `Q_s = Σ_k S_k v_k`, and the same for every
//! microphone: two gain rows for the engine, however many microphones. At low frequency the
//! front and back cancel to a dipole, as they must (the air in the tube moves with the skin),
//! which no per-mode law fitted at each mode's own frequency reproduces. What it misses is
//! the skin's own directivity once it is no longer small against the wavelength (`ka` near
//! 1 at 1.4 kHz for the erhu's 4 cm radius) and the tube's cross modes (from 2.5 kHz): the
//! tests against the BEM measure that.

use crate::acoustics::tube::OpenTube;
pub use crate::acoustics::tube::{Resonance, Resonances};
use crate::acoustics::{Air, Grid};
use faer::c64;
use nalgebra::Vector3;

/// Highest tube resonance kept (Hz): above every sample rate's band; the constant of
/// [`Resonances`] stands for the rest.
pub const TUBE_TOP_HZ: f64 = 24_000.0;

/// The compact sources of a body's modes.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CompactSources {
    /// Each mode's outward volume velocity through the skin's front face per unit modal
    /// velocity (m²).
    pub skin: Vec<f64>,
    /// The same through the walls' outer faces (m²).
    pub walls: Vec<f64>,
    /// Each mode's first moment of the skin's front face's outward normal velocity about
    /// the skin's centre, per unit modal velocity (m³); empty in an asset before them,
    /// heard then as monopoles alone.
    #[serde(default)]
    pub skin_moment: Vec<[f64; 3]>,
    /// The same of the walls' outer faces about the walls' centre (m³).
    #[serde(default)]
    pub walls_moment: Vec<[f64; 3]>,
    /// Where each source radiates from (m): the skin's centre, the walls' and the open back's.
    pub skin_centre: [f64; 3],
    pub walls_centre: [f64; 3],
    pub back_centre: [f64; 3],
    /// The air inside: a tube from the skin to the open back (m, m²).
    pub tube_length: f64,
    pub tube_area: f64,
    /// The tube's transfer as resonances, for the engine's filters.
    pub tube: Resonances,
    /// The skin's and the open back's shadows; none in an asset before them (its faces
    /// radiate alike to every side).
    #[serde(default)]
    pub shadows: Option<Shadows>,
}

/// How the box hides one face from the far side: an axial dipole `ℓ Q n̂ / (1 + sτ)` on
/// the face's volume velocity `Q`, along its outward normal.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaceShadow {
    /// The dipole's length at low frequency (m): how far outside the face its acoustic
    /// centre stands.
    pub length: f64,
    /// The time constant (s) above whose corner `1/(2πτ)` the face radiates as
    /// `1 + β cos θ`, `β = ℓ/(cτ)`.
    pub tau: f64,
}

impl FaceShadow {
    /// No shadow: the face radiates alike to every side.
    pub const NONE: Self = Self {
        length: 0.0,
        tau: 0.0,
    };

    /// The axial moment per unit volume velocity at `omega` (rad/s), `ℓ/(1 + jωτ)` (m).
    pub fn moment(&self, omega: f64) -> c64 {
        c64::new(self.length, 0.0) / c64::new(1.0, omega * self.tau)
    }

    /// The far field's strength `β = ℓ/(cτ)` above the corner.
    pub fn strength(&self, sound_speed: f64) -> f64 {
        if self.tau > 0.0 {
            self.length / (sound_speed * self.tau)
        } else {
            0.0
        }
    }
}

/// The skin's shadow (its outward normal +z) and the open back's (−z).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Shadows {
    pub skin: FaceShadow,
    pub back: FaceShadow,
}

impl Shadows {
    /// Neither face shadowed.
    pub const NONE: Self = Self {
        skin: FaceShadow::NONE,
        back: FaceShadow::NONE,
    };
}

/// Which faces of a surface are the skin: those in the plane `z = skin_z` facing along z.
fn is_skin(normal: &Vector3<f64>, centroid: &Vector3<f64>, skin_z: f64) -> bool {
    normal.z.abs() > 0.9 && (centroid.z - skin_z).abs() < 1e-4
}

/// The outward volume velocities (skin, walls) of one velocity field on `grid` (per node):
/// the skin's outward is +z, the walls' away from the tube's axis (x = y = 0).
pub fn volume_velocities(
    grid: &Grid,
    skin_z: f64,
    velocity: &dyn Fn(usize) -> Vector3<f64>,
) -> (f64, f64) {
    let f = faces(grid, skin_z, [Vector3::zeros(); 2], velocity);
    (f.volume[0], f.volume[1])
}

/// What one velocity field pushes out through the skin's front face and the walls' outer
/// faces: each face's volume velocity (m³/s) and its first moment about its centre (m⁴/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Faces {
    pub volume: [f64; 2],
    pub moment: [[f64; 3]; 2],
}

/// [`Faces`] of `velocity` (per node) on `grid`, the moments about `centres` (the skin's,
/// the walls'). The normal velocity is taken linear over each triangle: the flux exactly,
/// the moment by the triangle's corners (`∫ λ_i λ_j = A (1 + δ_ij)/12`).
pub fn faces(
    grid: &Grid,
    skin_z: f64,
    centres: [Vector3<f64>; 2],
    velocity: &dyn Fn(usize) -> Vector3<f64>,
) -> Faces {
    let mut out = Faces {
        volume: [0.0; 2],
        moment: [[0.0; 3]; 2],
    };
    for t in grid.triangles() {
        let vn = t.nodes.map(|n| velocity(n).dot(&t.normal));
        let (face, sign) = if is_skin(&t.normal, &t.centroid, skin_z) {
            (0, t.normal.z.signum())
        } else {
            let radial = Vector3::new(t.centroid.x, t.centroid.y, 0.0);
            (1, t.normal.dot(&radial).signum())
        };
        let sum = vn[0] + vn[1] + vn[2];
        out.volume[face] += sign * t.area * sum / 3.0;
        // ∫ y v_n over the triangle, y and v_n both linear: A/12 (Σ y_i v_i + Σ y_i Σ v_j).
        let corners: Vector3<f64> = (0..3).map(|i| t.vertices[i] * vn[i]).sum();
        let moment = (corners + t.vertices.iter().sum::<Vector3<f64>>() * sum) * (t.area / 12.0)
            - centres[face] * (t.area * sum / 3.0);
        for (m, c) in out.moment[face].iter_mut().zip(moment.iter()) {
            *m += sign * c;
        }
    }
    out
}

impl CompactSources {
    /// The sources of a soundbox whose skin lies in `z = skin_z` over an open tube of
    /// `length` and `area` along −z from the skin's centre `skin_centre`, for the modes'
    /// volume velocities `skin` and `walls`.
    pub fn new(
        skin: Vec<f64>,
        walls: Vec<f64>,
        skin_centre: [f64; 3],
        length: f64,
        area: f64,
        sound_speed: f64,
    ) -> Self {
        let [x, y, z] = skin_centre;
        let [_, walls_centre] = Self::face_centres_of(skin_centre, length);
        Self {
            skin,
            walls,
            skin_moment: Vec::new(),
            walls_moment: Vec::new(),
            skin_centre,
            walls_centre: walls_centre.into(),
            back_centre: [x, y, z - length],
            tube_area: area,
            tube_length: 0.0,
            tube: Resonances::default(),
            shadows: None,
        }
        .with_tube_length(length, sound_speed)
    }

    /// The same with the tube `length` long as the air hears it (the open back stays where
    /// it is): its resonances made again.
    pub fn with_tube_length(mut self, length: f64, sound_speed: f64) -> Self {
        let tube = OpenTube {
            length,
            area: self.tube_area,
            sound_speed,
        };
        self.tube = tube.resonances(std::f64::consts::TAU * TUBE_TOP_HZ);
        self.tube_length = length;
        self
    }

    /// The same with the faces' `shadows` and the tube `tube_length` long as the air hears
    /// it (the open back stays where the box ends).
    pub fn with_shadows(self, shadows: Shadows, tube_length: f64, sound_speed: f64) -> Self {
        Self {
            shadows: Some(shadows),
            ..self.with_tube_length(tube_length, sound_speed)
        }
    }

    /// The shadows, none when the asset has none.
    pub fn shadows(&self) -> Shadows {
        self.shadows.unwrap_or(Shadows::NONE)
    }

    /// The same with the faces' first moments (`skin`, `walls`: one a mode, about
    /// [`CompactSources::face_centres`]) as dipoles.
    pub fn with_moments(mut self, skin: Vec<[f64; 3]>, walls: Vec<[f64; 3]>) -> Self {
        self.skin_moment = skin;
        self.walls_moment = walls;
        self
    }

    /// The centres the skin's and the walls' moments are taken about (m).
    pub fn face_centres(&self) -> [Vector3<f64>; 2] {
        [self.skin_centre.into(), self.walls_centre.into()]
    }

    /// [`CompactSources::face_centres`] of the sources [`CompactSources::new`] makes for a
    /// skin centred at `skin_centre` over a tube of `length`: the skin's centre, and the
    /// walls' halfway down the tube.
    pub fn face_centres_of(skin_centre: [f64; 3], length: f64) -> [Vector3<f64>; 2] {
        let [x, y, z] = skin_centre;
        [skin_centre.into(), Vector3::new(x, y, z - 0.5 * length)]
    }

    /// Mode `k`'s first moments of the skin's and the walls' faces (m³ per unit modal
    /// velocity); zero in an asset without them.
    pub fn moments(&self, k: usize) -> [[f64; 3]; 2] {
        let at = |m: &[[f64; 3]]| m.get(k).copied().unwrap_or([0.0; 3]);
        [at(&self.skin_moment), at(&self.walls_moment)]
    }

    /// Mode `k`'s gains as the engine's body rows take them: the skin's and the walls'
    /// volume velocities, then the skin's moment across it (x, y) and the walls' (x, y, z),
    /// per unit modal velocity. The skin is flat, so its moment about its centre has no z.
    pub fn gains(&self, k: usize) -> [f64; 7] {
        let [ms, mw] = self.moments(k);
        [
            self.skin[k],
            self.walls[k],
            ms[0],
            ms[1],
            mw[0],
            mw[1],
            mw[2],
        ]
    }

    /// Distances from `x` to the skin's, the walls' and the back's centres (m).
    pub fn distances(&self, x: [f64; 3]) -> [f64; 3] {
        let d = |c: [f64; 3]| {
            ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt()
        };
        [
            d(self.skin_centre),
            d(self.walls_centre),
            d(self.back_centre),
        ]
    }

    /// The pressure at `x` per unit modal velocity of mode `k` at `omega` (rad/s), the
    /// propagation included, with the tube's transfer as the engine runs it.
    pub fn transfer(&self, k: usize, omega: f64, x: [f64; 3], air: Air) -> c64 {
        let [rs, rw, rb] = self.distances(x);
        let wavenumber = omega / air.sound_speed;
        let green = |r: f64| {
            c64::new((wavenumber * r).cos(), -(wavenumber * r).sin())
                * (air.density / (4.0 * std::f64::consts::PI * r))
        };
        let [skin, walls, back] = self.sources_of(k, omega);
        // Each face's dipole: (jk + 1/r)(r̂·M) beside its volume velocity.
        let face = |(q, m): (c64, [c64; 3]), centre: [f64; 3], r: f64| {
            let along: c64 = (0..3).map(|i| m[i] * (x[i] - centre[i])).sum::<c64>() / r;
            q + c64::new(1.0 / r, wavenumber) * along
        };
        c64::new(0.0, omega)
            * (green(rs) * face(skin, self.skin_centre, rs)
                + green(rw) * face(walls, self.walls_centre, rw)
                + green(rb) * face(back, self.back_centre, rb))
    }

    /// Mode `k`'s three sources at `omega` per unit modal velocity, each a volume velocity
    /// and a moment: the skin's (its shadow along +z), the walls', the open back's (what
    /// the tube passes, its shadow along −z).
    fn sources_of(&self, k: usize, omega: f64) -> [(c64, [c64; 3]); 3] {
        let (s, w) = (self.skin[k], self.walls[k]);
        let [ms, mw] = self.moments(k).map(|m| m.map(|v| c64::new(v, 0.0)));
        let shadows = self.shadows();
        let back = -self.tube.at(omega) * (s + w);
        let zero = c64::new(0.0, 0.0);
        [
            (
                c64::new(s, 0.0),
                [ms[0], ms[1], shadows.skin.moment(omega) * s],
            ),
            (c64::new(w, 0.0), mw),
            (back, [zero, zero, -shadows.back.moment(omega) * back]),
        ]
    }
}

/// Directions over which [`CompactSources::power`] integrates the far field: enough for
/// its angular detail (degree up to about `2 k d`, d the sources' spread, 20 at 5 kHz).
const POWER_DIRECTIONS: usize = 2048;

impl CompactSources {
    /// The power mode `k` radiates at `omega` (rad/s) per unit modal velocity amplitude (W):
    /// the far field's intensity over the sphere, `P = ρck²/(32π²) ∫ |D|² dΩ` for the
    /// directivity `D(r̂) = Σ_s e^{jk r̂·c_s} (q_s + jk r̂·M_s)` (three monopoles and their
    /// dipoles), by an equal-area set of directions.
    pub fn power(&self, k: usize, omega: f64, air: Air) -> f64 {
        let [skin, walls, back] = self.sources_of(k, omega);
        let sources = [
            (skin.0, skin.1, self.skin_centre),
            (walls.0, walls.1, self.walls_centre),
            (back.0, back.1, self.back_centre),
        ];
        let wavenumber = omega / air.sound_speed;
        let directions = super::multipole::sphere_points(POWER_DIRECTIONS, 1.0);
        let mean: f64 = directions
            .iter()
            .map(|u| {
                sources
                    .iter()
                    .map(|(q, m, c)| {
                        let phase = wavenumber * (u[0] * c[0] + u[1] * c[1] + u[2] * c[2]);
                        let along = m[0] * u[0] + m[1] * u[1] + m[2] * u[2];
                        c64::new(phase.cos(), phase.sin()) * (q + c64::new(0.0, wavenumber) * along)
                    })
                    .sum::<c64>()
                    .norm_sqr()
            })
            .sum::<f64>()
            / POWER_DIRECTIONS as f64;
        air.density * air.sound_speed * wavenumber * wavenumber / (8.0 * std::f64::consts::PI)
            * mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square of skin at z = 0 and one wall panel at x = 1.
    fn grid() -> Grid {
        Grid::new(
            vec![
                [-0.5, -0.5, 0.0],
                [0.5, -0.5, 0.0],
                [0.5, 0.5, 0.0],
                [-0.5, 0.5, 0.0],
                [1.0, -0.5, -0.5],
                [1.0, 0.5, -0.5],
                [1.0, 0.5, -1.0],
                [1.0, -0.5, -1.0],
            ],
            vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
        )
        .unwrap()
    }

    #[test]
    fn a_piston_pushes_its_area_and_a_wall_its_own() {
        let g = grid();
        let (skin, walls) = volume_velocities(&g, 0.0, &|n| {
            if n < 4 {
                Vector3::new(0.0, 0.0, 2.0)
            } else {
                Vector3::new(-3.0, 0.0, 0.0)
            }
        });
        // 1 m² moving out at 2 m/s; a 0.5 m² wall moving in (toward the axis) at 3 m/s.
        assert!((skin - 2.0).abs() < 1e-12, "{skin}");
        assert!((walls + 1.5).abs() < 1e-12, "{walls}");
    }

    #[test]
    fn a_rocking_skin_pushes_no_volume_and_its_moment() {
        // The square skin turning about the y axis at 1 rad/s: v_z = x, no net flux, a
        // moment ∫ x² dA = 1/12 along x (exact: x and v_n are both linear on each triangle).
        let g = grid();
        let f = faces(&g, 0.0, [Vector3::zeros(); 2], &|n| {
            if n < 4 {
                Vector3::new(0.0, 0.0, g.position(n).x)
            } else {
                Vector3::zeros()
            }
        });
        assert!(f.volume[0].abs() < 1e-15, "{:?}", f.volume);
        let [mx, my, mz] = f.moment[0];
        assert!((mx - 1.0 / 12.0).abs() < 1e-15, "{mx}");
        assert!(my.abs() < 1e-15 && mz.abs() < 1e-15, "{my} {mz}");
        // A piston's moment about a centre off its own is its flux times the offset.
        let off = Vector3::new(0.2, -0.1, 0.0);
        let piston = faces(&g, 0.0, [off, Vector3::zeros()], &|n| {
            if n < 4 {
                Vector3::new(0.0, 0.0, 2.0)
            } else {
                Vector3::zeros()
            }
        });
        for (m, want) in piston.moment[0].iter().zip([-0.4, 0.2, 0.0]) {
            assert!((m - want).abs() < 1e-15, "{m} against {want}");
        }
    }

    #[test]
    fn the_far_field_power_is_the_monopoles_closed_form_and_the_dipole_s() {
        let air = Air::default();
        let monopoles = CompactSources::new(
            vec![1e-3],
            vec![4e-4],
            [0.0; 3],
            0.13,
            5e-3,
            air.sound_speed,
        );
        for f in [200.0, 1500.0, 4000.0] {
            let w = std::f64::consts::TAU * f;
            // Three monopoles q_i at distances d_ij: ρck²/(8π) Σ Re(q_i q̄_j) sinc(k d_ij).
            let k = w / air.sound_speed;
            let t = monopoles.tube.at(w);
            let q = [c64::new(1e-3, 0.0), c64::new(4e-4, 0.0), -t * 1.4e-3];
            let at: [f64; 3] = [0.0, -0.065, -0.13];
            let mut sum = 0.0;
            for i in 0..3 {
                for j in 0..3 {
                    let x = k * (at[i] - at[j]).abs();
                    let sinc = if x < 1e-12 { 1.0 } else { x.sin() / x };
                    sum += (q[i] * q[j].conj()).re * sinc;
                }
            }
            let exact = air.density * air.sound_speed * k * k / (8.0 * std::f64::consts::PI) * sum;
            let got = monopoles.power(0, w, air);
            // The equal-area directions' rule on a field of angular degree 2kd ≤ 10.
            assert!(
                (got / exact - 1.0).abs() < 1e-3,
                "{f} Hz: {got} against {exact}"
            );
        }
        // A lone dipole radiates ρck⁴|M|²/(24π) (on the walls: the flat skin's moment has no
        // z, its axis being its shadow's).
        let dipole = CompactSources::new(vec![0.0], vec![0.0], [0.0; 3], 0.13, 5e-3, 343.2)
            .with_moments(vec![[0.0; 3]], vec![[3e-5, -1e-5, 2e-5]]);
        let w = std::f64::consts::TAU * 2000.0;
        let k = w / air.sound_speed;
        let m2 = 9e-10 + 1e-10 + 4e-10;
        let exact = air.density * air.sound_speed * k.powi(4) * m2 / (24.0 * std::f64::consts::PI);
        let got = dipole.power(0, w, air);
        assert!((got / exact - 1.0).abs() < 1e-3, "{got} against {exact}");
    }

    #[test]
    fn at_low_frequency_the_skin_and_the_back_make_a_dipole() {
        let air = Air::default();
        let sources =
            CompactSources::new(vec![1.0], vec![0.0], [0.0; 3], 0.13, 5e-3, air.sound_speed);
        // On the axis, in front: the back is d = 0.13 m farther; at 50 Hz, kd = 0.12, so the
        // pressure is the monopole's times kd·√(1 + 1/(kr)²) (with the near-field term), to
        // second order in d/r (2%) and with the tube's plug not quite rigid (T − 1 = 1%,
        // 6% of the dipole): 15%.
        let (r, w) = (1.0, std::f64::consts::TAU * 50.0);
        let p = sources.transfer(0, w, [0.0, 0.0, r], air).norm();
        let monopole = w * air.density / (4.0 * std::f64::consts::PI * r);
        let kd = w / air.sound_speed * 0.13;
        let kr = w / air.sound_speed * r;
        let dipole = monopole * kd * (1.0 + 1.0 / (kr * kr)).sqrt();
        assert!((p / dipole - 1.0).abs() < 0.15, "{p} against {dipole}");
        // Beside the box, where both are as far, the dipole's null: what is left is the
        // plug's compliance, |1 − T|.
        let side = sources.transfer(0, w, [1.0, 0.0, -0.065], air).norm();
        let far = (1.0f64 + 0.065 * 0.065).sqrt();
        let left = monopole / far * (c64::new(1.0, 0.0) - sources.tube.at(w)).norm();
        assert!((side / left - 1.0).abs() < 1e-6, "{side} against {left}");
        assert!(side < 0.1 * p, "{side} against {p}");
    }
}
