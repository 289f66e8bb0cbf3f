//! The faces' shadows ([`FaceShadow`]), fitted to the BEM: the skin driven as a piston (the
//! walls still) radiates through the real box, and the compact sources with a shadow on
//! the skin and on the open back, and the tube's length, are fitted to that field on a
//! circle of directions around the box.
//!
//! For a given pair of corners `1/τ` and a tube length the law is linear in the two
//! lengths `ℓ`, so they come from a 2×2 least-squares problem (the error relative to the
//! BEM's pressure at each point), each length kept in `[0, cτ]`: `β` in `[0, 1]`, so the
//! face's far field `1 + β cos θ` is a shadow that never turns over into a lobe behind it
//! (unbounded, the fit leans on `β` above 1 to follow the band's top, and the law then
//! over-shoots where the fit does not look, from 3 kHz). The corners and the tube's length
//! are searched on a grid, then on a finer one about the best.

use super::compact::{FaceShadow, Shadows};
use crate::acoustics::{Air, OpenTube};
use faer::c64;
use rayon::prelude::*;

/// The fit's band (Hz): from where the shadow is negligible to where the skin's own
/// directivity and the tube's cross modes (from 2.5 kHz) leave the compact law behind.
pub const FIT_BAND_HZ: [f64; 2] = [160.0, 2200.0];
/// Frequencies of the fit, a quarter octave apart over [`FIT_BAND_HZ`], those up to `top`
/// (the air's band, over which the BEM's operator is prepared).
pub fn fit_frequencies(top: f64) -> Vec<f64> {
    let [lo, hi] = FIT_BAND_HZ;
    let steps = (4.0 * (hi / lo).log2()).floor() as usize;
    (0..=steps)
        .map(|i| lo * 2f64.powf(i as f64 / 4.0))
        .filter(|&f| f <= top)
        .collect()
}

/// The points the BEM's field is taken at: 1 m from the box's middle, every 15° from the
/// skin's axis to the back's, in the planes x-z and y-z.
pub fn fit_points(box_middle: [f64; 3]) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for plane in 0..2 {
        for i in 0..=12 {
            let t = (15.0 * i as f64).to_radians();
            let mut p = box_middle;
            p[plane] += t.sin();
            p[2] += t.cos();
            out.push(p);
        }
    }
    out
}

/// The geometry the fit needs: the piston's volume velocity (m³/s per m/s), where the skin
/// and the back radiate from, and the tube.
#[derive(Clone, Copy, Debug)]
pub struct Piston {
    pub volume: f64,
    pub skin_centre: [f64; 3],
    pub back_centre: [f64; 3],
    pub tube_length: f64,
    pub tube_area: f64,
}

/// What the fit found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFit {
    pub shadows: Shadows,
    /// The tube's length as the air hears it (m).
    pub tube_length: f64,
    /// The fitted law against the BEM over the points and frequencies, in dB: the root
    /// mean square and the worst.
    pub rms_db: f64,
    pub worst_db: f64,
    /// The same of the law without shadows, at the geometric tube length.
    pub unshadowed_rms_db: f64,
}

/// Why the fit cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ShadowError {
    #[error(
        "the shadows' fit needs the field at {points} points for each of {frequencies} frequencies; found {found}"
    )]
    Shape {
        points: usize,
        frequencies: usize,
        found: usize,
    },
    #[error("the BEM's piston field is zero or not finite at {0} Hz")]
    Field(f64),
    #[error("no frequency of the shadows' fit ({} to {} Hz) lies in the air's band", FIT_BAND_HZ[0], FIT_BAND_HZ[1])]
    NoBand,
}

/// The tube's length is searched this far either side of the geometric one (m).
const LENGTH_SPAN: f64 = 0.015;
/// Corners searched (Hz): from below the band to well above it.
const CORNERS_HZ: [f64; 2] = [300.0, 12_000.0];

/// Per point and frequency, the pieces of the law linear in the two shadows' lengths.
struct Terms {
    /// The BEM's pressure.
    bem: c64,
    /// The skin's monopole and the back's.
    skin: c64,
    back_green: c64,
    /// The skin's and the back's dipole factors `(jk + 1/r) cos θ` (for unit length, before
    /// the low-pass).
    skin_dipole: c64,
    back_dipole: c64,
    /// `1/|bem|`: the errors are relative.
    scale: f64,
}

/// Fits the shadows to `bem[f][i]`, the piston's pressure at `points[i]` at
/// `frequencies[f]` (Hz).
pub fn fit(
    piston: &Piston,
    frequencies: &[f64],
    points: &[[f64; 3]],
    bem: &[Vec<c64>],
    air: Air,
) -> Result<ShadowFit, ShadowError> {
    if frequencies.is_empty() {
        return Err(ShadowError::NoBand);
    }
    if bem.len() != frequencies.len() || bem.iter().any(|row| row.len() != points.len()) {
        return Err(ShadowError::Shape {
            points: points.len(),
            frequencies: frequencies.len(),
            found: bem.iter().map(Vec::len).sum(),
        });
    }
    let terms: Vec<Vec<Terms>> = frequencies
        .iter()
        .zip(bem)
        .map(|(&f, row)| {
            if row
                .iter()
                .any(|p| !p.re.is_finite() || !p.im.is_finite() || p.norm() == 0.0)
            {
                return Err(ShadowError::Field(f));
            }
            let w = std::f64::consts::TAU * f;
            let k = w / air.sound_speed;
            Ok(points
                .iter()
                .zip(row)
                .map(|(x, &p)| {
                    let from = |c: [f64; 3]| {
                        let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
                        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        let green = c64::new((k * r).cos(), -(k * r).sin())
                            * (c64::new(0.0, w) * air.density / (4.0 * std::f64::consts::PI * r));
                        (green, c64::new(1.0 / r, k) * (d[2] / r))
                    };
                    let (gs, ds) = from(piston.skin_centre);
                    let (gb, db) = from(piston.back_centre);
                    Terms {
                        bem: p,
                        skin: gs * piston.volume,
                        back_green: gb * piston.volume,
                        skin_dipole: ds,
                        back_dipole: db,
                        scale: 1.0 / p.norm(),
                    }
                })
                .collect())
        })
        .collect::<Result<_, _>>()?;
    let sound_speed = air.sound_speed;
    let omegas: Vec<f64> = frequencies
        .iter()
        .map(|f| std::f64::consts::TAU * f)
        .collect();
    let tube_at = |length: f64| -> Vec<c64> {
        let tube = OpenTube {
            length,
            area: piston.tube_area,
            sound_speed: air.sound_speed,
        };
        omegas.iter().map(|&w| tube.transfer(w)).collect()
    };
    // The best lengths for corners (τ_s, τ_b) and a tube: the cost and the lengths.
    let solve = |taus: [f64; 2], transfer: &[c64]| -> (f64, [f64; 2]) {
        // Columns a (skin), b (back) and the residual y, each divided by |bem|.
        let mut normal = [[0.0; 2]; 2];
        let mut rhs = [0.0; 2];
        let mut yy = 0.0;
        for (fi, row) in terms.iter().enumerate() {
            // Each face's low-pass for unit length: the law's own moment.
            let lp = |tau: f64| FaceShadow { length: 1.0, tau }.moment(omegas[fi]);
            let (lp_skin, lp_back) = (lp(taus[0]), lp(taus[1]));
            for t in row {
                let back = -transfer[fi] * t.back_green;
                let base = t.skin + back;
                let a = t.skin * t.skin_dipole * lp_skin * t.scale;
                // The back's outward normal is −z.
                let b = -back * t.back_dipole * lp_back * t.scale;
                let y = (t.bem - base) * t.scale;
                normal[0][0] += a.norm_sqr();
                normal[1][1] += b.norm_sqr();
                normal[0][1] += (a.conj() * b).re;
                rhs[0] += (a.conj() * y).re;
                rhs[1] += (b.conj() * y).re;
                yy += y.norm_sqr();
            }
        }
        normal[1][0] = normal[0][1];
        let cost = |l: [f64; 2]| {
            yy - 2.0 * (l[0] * rhs[0] + l[1] * rhs[1])
                + l[0] * l[0] * normal[0][0]
                + 2.0 * l[0] * l[1] * normal[0][1]
                + l[1] * l[1] * normal[1][1]
        };
        let det = normal[0][0] * normal[1][1] - normal[0][1] * normal[1][0];
        let both = [
            (rhs[0] * normal[1][1] - normal[0][1] * rhs[1]) / det,
            (normal[0][0] * rhs[1] - normal[1][0] * rhs[0]) / det,
        ];
        // Each length in [0, cτ] (β in [0, 1]: a shadow, its far side never reversed): the
        // unconstrained optimum, or each length at a bound and the other at its best there.
        let top = [sound_speed * taus[0], sound_speed * taus[1]];
        let best_given = |i: usize, other: f64| {
            let j = 1 - i;
            ((rhs[i] - normal[i][j] * other) / normal[i][i]).clamp(0.0, top[i])
        };
        let mut candidates = vec![both];
        for bound in [0.0, top[0]] {
            candidates.push([bound, best_given(1, bound)]);
        }
        for bound in [0.0, top[1]] {
            candidates.push([best_given(0, bound), bound]);
        }
        candidates
            .into_iter()
            .filter(|l| (0..2).all(|i| l[i].is_finite() && (0.0..=top[i]).contains(&l[i])))
            .map(|l| (cost(l), l))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("the lengths at their bounds are always candidates")
    };
    let tau_of = |hz: f64| 1.0 / (std::f64::consts::TAU * hz);
    let (lo, hi) = (CORNERS_HZ[0].ln(), CORNERS_HZ[1].ln());
    let corners = 24;
    let coarse = |i: usize| (lo + (hi - lo) * i as f64 / corners as f64).exp();
    type Best = (f64, [f64; 2], [f64; 2], f64);
    let mut best: Best = (f64::INFINITY, [0.0; 2], [0.0; 2], piston.tube_length);
    let consider = |best: &mut Best, taus: [f64; 2], length: f64, transfer: &[c64]| {
        let (cost, lengths) = solve(taus, transfer);
        if cost < best.0 {
            *best = (cost, lengths, taus, length);
        }
    };
    let steps = 30;
    // The coarse grid, one tube length a task.
    best = (0..=steps)
        .into_par_iter()
        .map(|j| {
            let length = piston.tube_length + LENGTH_SPAN * (2.0 * j as f64 / steps as f64 - 1.0);
            let transfer = tube_at(length);
            let mut best: Best = (f64::INFINITY, [0.0; 2], [0.0; 2], length);
            for a in 0..=corners {
                for b in 0..=corners {
                    consider(
                        &mut best,
                        [tau_of(coarse(a)), tau_of(coarse(b))],
                        length,
                        &transfer,
                    );
                }
            }
            best
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .unwrap_or(best);
    // A finer grid about the best: a coarse step either side.
    let (coarse_step, length_step) = ((hi - lo) / corners as f64, 2.0 * LENGTH_SPAN / steps as f64);
    let (_, _, taus, length) = best;
    let fine = 8;
    for j in 0..=fine {
        let l = length + length_step * (2.0 * j as f64 / fine as f64 - 1.0);
        let transfer = tube_at(l);
        for a in 0..=fine {
            for b in 0..=fine {
                let shift = |tau: f64, i: usize| {
                    tau * (coarse_step * (2.0 * i as f64 / fine as f64 - 1.0)).exp()
                };
                consider(
                    &mut best,
                    [shift(taus[0], a), shift(taus[1], b)],
                    l,
                    &transfer,
                );
            }
        }
    }
    let (_, lengths, taus, tube_length) = best;
    let shadows = Shadows {
        skin: FaceShadow {
            length: lengths[0],
            tau: taus[0],
        },
        back: FaceShadow {
            length: lengths[1],
            tau: taus[1],
        },
    };
    let errors = |shadows: Shadows, length: f64| -> Vec<f64> {
        let transfer = tube_at(length);
        terms
            .iter()
            .enumerate()
            .flat_map(|(fi, row)| {
                let w = omegas[fi];
                let transfer = transfer[fi];
                row.iter().map(move |t| {
                    let back = -transfer * t.back_green;
                    let law = t.skin * (1.0 + t.skin_dipole * shadows.skin.moment(w))
                        + back * (1.0 - t.back_dipole * shadows.back.moment(w));
                    20.0 * (law.norm() / t.bem.norm()).log10()
                })
            })
            .collect()
    };
    let rms = |e: &[f64]| (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
    let fitted = errors(shadows, tube_length);
    Ok(ShadowFit {
        shadows,
        tube_length,
        rms_db: rms(&fitted),
        worst_db: fitted.iter().fold(0.0, |a: f64, v| a.max(v.abs())),
        unshadowed_rms_db: rms(&errors(Shadows::NONE, piston.tube_length)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piston() -> Piston {
        Piston {
            volume: 5.03e-3,
            skin_centre: [0.0; 3],
            back_centre: [0.0, 0.0, -0.13],
            tube_length: 0.13,
            tube_area: 5.03e-3,
        }
    }

    /// The law itself, with known shadows and tube, as the "BEM".
    fn field(
        p: &Piston,
        shadows: Shadows,
        length: f64,
        air: Air,
    ) -> (Vec<f64>, Vec<[f64; 3]>, Vec<Vec<c64>>) {
        let frequencies = fit_frequencies(f64::INFINITY);
        let points = fit_points([0.0, 0.0, -0.065]);
        let tube = OpenTube {
            length,
            area: p.tube_area,
            sound_speed: air.sound_speed,
        };
        let bem = frequencies
            .iter()
            .map(|f| {
                let w = std::f64::consts::TAU * f;
                let k = w / air.sound_speed;
                points
                    .iter()
                    .map(|x| {
                        let part = |c: [f64; 3], q: c64, m: c64| {
                            let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
                            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                            c64::new((k * r).cos(), -(k * r).sin())
                                * (c64::new(0.0, w) * air.density
                                    / (4.0 * std::f64::consts::PI * r))
                                * (q + c64::new(1.0 / r, k) * (d[2] / r) * m)
                        };
                        let q = c64::new(p.volume, 0.0);
                        let back = -tube.transfer(w) * p.volume;
                        part(p.skin_centre, q, shadows.skin.moment(w) * q)
                            + part(p.back_centre, back, -shadows.back.moment(w) * back)
                    })
                    .collect()
            })
            .collect();
        (frequencies, points, bem)
    }

    #[test]
    fn the_fit_finds_the_shadows_a_law_was_made_with() {
        let air = Air::default();
        let p = piston();
        let truth = Shadows {
            skin: FaceShadow {
                length: 0.024,
                tau: 1.0 / (std::f64::consts::TAU * 1800.0),
            },
            back: FaceShadow {
                length: 0.027,
                tau: 1.0 / (std::f64::consts::TAU * 1500.0),
            },
        };
        let (f, x, bem) = field(&p, truth, 0.1263, air);
        let got = fit(&p, &f, &x, &bem, air).unwrap();
        // The grid's finest steps: a corner within 2% (the fine grid's 1/8 of a 17% step
        // is 2%; the lengths then follow to a few per cent), the tube to 0.1 mm.
        for (g, t) in [
            (got.shadows.skin, truth.skin),
            (got.shadows.back, truth.back),
        ] {
            assert!((g.tau / t.tau - 1.0).abs() < 0.03, "{g:?} against {t:?}");
            assert!(
                (g.length / t.length - 1.0).abs() < 0.05,
                "{g:?} against {t:?}"
            );
        }
        assert!(
            (got.tube_length - 0.1263).abs() < 1e-4,
            "{}",
            got.tube_length
        );
        assert!(got.rms_db < 0.05 && got.worst_db < 0.3, "{got:?}");
        assert!(got.unshadowed_rms_db > 1.0, "{got:?}");
    }

    #[test]
    fn a_field_without_shadows_fits_none() {
        let air = Air::default();
        let p = piston();
        let (f, x, bem) = field(&p, Shadows::NONE, 0.13, air);
        let got = fit(&p, &f, &x, &bem, air).unwrap();
        assert!(
            got.shadows.skin.length < 1e-4 && got.shadows.back.length < 1e-4,
            "{got:?}"
        );
        assert!((got.tube_length - 0.13).abs() < 1e-4, "{got:?}");
        assert!(got.worst_db < 0.05, "{got:?}");
    }

    #[test]
    fn a_field_of_the_wrong_shape_or_zero_is_an_error() {
        let air = Air::default();
        let p = piston();
        let (f, x, mut bem) = field(&p, Shadows::NONE, 0.13, air);
        assert!(matches!(
            fit(&p, &f, &x[1..], &bem, air),
            Err(ShadowError::Shape { .. })
        ));
        assert_eq!(fit(&p, &[], &x, &[], air), Err(ShadowError::NoBand));
        assert!(fit_frequencies(150.0).is_empty());
        assert_eq!(fit_frequencies(2000.0).len(), 15);
        bem[3][5] = c64::new(0.0, 0.0);
        assert_eq!(fit(&p, &f, &x, &bem, air), Err(ShadowError::Field(f[3])));
    }
}
