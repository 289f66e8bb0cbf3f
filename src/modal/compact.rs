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
    /// Where each source radiates from (m): the skin's centre, the walls' and the open back's.
    pub skin_centre: [f64; 3],
    pub walls_centre: [f64; 3],
    pub back_centre: [f64; 3],
    /// The air inside: a tube from the skin to the open back (m, m²).
    pub tube_length: f64,
    pub tube_area: f64,
    /// The tube's transfer as resonances, for the engine's filters.
    pub tube: Resonances,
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
    let (mut skin, mut walls) = (0.0, 0.0);
    for t in grid.triangles() {
        let v: Vector3<f64> = t.nodes.iter().map(|&n| velocity(n)).sum::<Vector3<f64>>() / 3.0;
        let flux = v.dot(&t.normal) * t.area;
        if is_skin(&t.normal, &t.centroid, skin_z) {
            skin += flux * t.normal.z.signum();
        } else {
            let radial = Vector3::new(t.centroid.x, t.centroid.y, 0.0);
            walls += flux * t.normal.dot(&radial).signum();
        }
    }
    (skin, walls)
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
        let tube = OpenTube {
            length,
            area,
            sound_speed,
        };
        Self {
            skin,
            walls,
            skin_centre,
            walls_centre: [x, y, z - 0.5 * length],
            back_centre: [x, y, z - length],
            tube_length: length,
            tube_area: area,
            tube: tube.resonances(std::f64::consts::TAU * TUBE_TOP_HZ),
        }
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
        let t = self.tube.at(omega);
        let (s, w) = (self.skin[k], self.walls[k]);
        c64::new(0.0, omega) * (green(rs) * s + green(rw) * w - green(rb) * t * (s + w))
    }
}

impl CompactSources {
    /// The power mode `k` radiates at `omega` (rad/s) per unit modal velocity amplitude (W):
    /// three monopoles `q_i` at distances `d_ij`, `P = ρck²/(8π) Σ_ij Re(q_i q̄_j) sinc(k d_ij)`.
    pub fn power(&self, k: usize, omega: f64, air: Air) -> f64 {
        let (s, w) = (self.skin[k], self.walls[k]);
        let t = self.tube.at(omega);
        let q = [c64::new(s, 0.0), c64::new(w, 0.0), -t * (s + w)];
        let at = [self.skin_centre, self.walls_centre, self.back_centre];
        let wavenumber = omega / air.sound_speed;
        let mut sum = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let d = ((at[i][0] - at[j][0]).powi(2)
                    + (at[i][1] - at[j][1]).powi(2)
                    + (at[i][2] - at[j][2]).powi(2))
                .sqrt();
                let x = wavenumber * d;
                let sinc = if x < 1e-12 { 1.0 } else { x.sin() / x };
                sum += (q[i] * q[j].conj()).re * sinc;
            }
        }
        air.density * air.sound_speed * wavenumber * wavenumber / (8.0 * std::f64::consts::PI) * sum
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
