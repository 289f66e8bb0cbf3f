//! The body in air, from the asset: the directivity of the first radiating modes and the
//! radiation efficiency of every mode in the air's band.

use super::plot::{FONT, PALETTE, png};
use super::{Figure, FigureError, Number};
use crate::modal::asset::AirBody;
use crate::modal::multipole::Scratch;
use plotters::prelude::*;
use std::f64::consts::TAU;

/// Modes drawn in the directivity figure.
const DIRECTIVITY_MODES: usize = 4;
/// A mode "radiates" when the air takes at least this damping ratio from it (a loss factor
/// of 2e-3, a tenth of the skin's own).
const RADIATING: f64 = 1e-3;
/// Dynamic range of the polar plots (dB).
const RANGE_DB: f64 = 30.0;
/// Microphone distance of the polar plots (m), from the fields' centre.
const DISTANCE: f64 = 1.0;

/// The first modes in the band that radiate.
fn radiating(air: &AirBody) -> Vec<usize> {
    let [lo, hi] = air.band_hz;
    (0..air.body.omega.len())
        .filter(|&k| {
            let f = air.body.omega[k] / TAU;
            (lo..=hi).contains(&f) && air.radiation_damping[k] >= RADIATING
        })
        .take(DIRECTIVITY_MODES)
        .collect()
}

/// `|p|` of mode `k` on a circle of `DISTANCE` about the centre in the plane spanned by the
/// skin normal (+z, angle 0) and `side` (angle 90°), every degree.
fn circle(air: &AirBody, k: usize, side: [f64; 3], scratch: &mut Scratch) -> Vec<f64> {
    (0..360)
        .map(|deg| {
            let t = (deg as f64).to_radians();
            let x: [f64; 3] = std::array::from_fn(|i| {
                DISTANCE * (t.cos() * [0.0, 0.0, 1.0][i] + t.sin() * side[i])
            });
            air.fields[k].delayed(air.radius, x, scratch).norm()
        })
        .collect()
}

/// Polar plots of the first radiating modes in the horizontal (x-z) and vertical (y-z)
/// planes, each normalised to its loudest direction.
pub fn directivity_figure(air: &AirBody) -> Result<(Vec<u8>, Figure), FigureError> {
    let modes = radiating(air);
    if modes.is_empty() {
        return Err(FigureError::NoModes {
            what: "radiating",
            max_hz: air.band_hz[1],
        });
    }
    let mut scratch = Scratch::default();
    let planes = [
        ("horizontal plane (x-z)", [1.0, 0.0, 0.0]),
        ("vertical plane (y-z, neck up)", [0.0, 1.0, 0.0]),
    ];
    let curves: Vec<Vec<Vec<f64>>> = planes
        .iter()
        .map(|(_, side)| {
            modes
                .iter()
                .map(|&k| circle(air, k, *side, &mut scratch))
                .collect()
        })
        .collect();
    let mut numbers = Vec::new();
    for (i, &k) in modes.iter().enumerate() {
        let f = air.body.omega[k] / TAU;
        let h = &curves[0][i];
        let n = i + 1;
        numbers.push(Number::new(
            &format!("air.directivity.mode{n}.freq"),
            f,
            "Hz",
            &format!("radiating mode {n} ({})", air.body.dominant[k]),
        ));
        numbers.push(Number::new(
            &format!("air.directivity.mode{n}.front_to_back"),
            20.0 * (h[0] / h[180]).log10(),
            "dB",
            "pressure 1 m in front of the skin against 1 m behind the open back",
        ));
        numbers.push(Number::new(
            &format!("air.directivity.mode{n}.front"),
            h[0],
            "Pa·s/m",
            "pressure 1 m in front per unit modal velocity",
        ));
    }
    let bytes = png(1100, 560, |area| {
        let panels = area.split_evenly((1, 2));
        for (p, panel) in panels.iter().enumerate() {
            let mut chart = ChartBuilder::on(panel)
                .caption(planes[p].0, (FONT, 18))
                .margin(16)
                .build_cartesian_2d(-1.15..1.15, -1.15..1.15)?;
            for ring in 0..=3 {
                let r = 1.0 - ring as f64 * 10.0 / RANGE_DB;
                chart.draw_series(LineSeries::new(
                    (0..=360).map(|d| {
                        let t = (d as f64).to_radians();
                        (r * t.sin(), r * t.cos())
                    }),
                    RGBColor(220, 220, 220),
                ))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!("{} dB", -10 * ring),
                    (0.02, r + 0.02),
                    (FONT, 12),
                )))?;
            }
            for (i, &k) in modes.iter().enumerate() {
                let h = &curves[p][i];
                let peak = h.iter().copied().fold(0.0, f64::max);
                let color = PALETTE[i % PALETTE.len()];
                let points: Vec<(f64, f64)> = (0..=360)
                    .map(|d| {
                        let v = h[d % 360];
                        let db = 20.0 * (v / peak).max(1e-9).log10();
                        let r = ((db + RANGE_DB) / RANGE_DB).max(0.0);
                        let t = (d as f64).to_radians();
                        (r * t.sin(), r * t.cos())
                    })
                    .collect();
                chart
                    .draw_series(LineSeries::new(points, color.stroke_width(2)))?
                    .label(format!(
                        "{:.0} Hz ({})",
                        air.body.omega[k] / TAU,
                        air.body.dominant[k]
                    ))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .label_font((FONT, 13))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
            chart.draw_series(std::iter::once(Text::new(
                "front (skin)",
                (-0.12, 1.08),
                (FONT, 13),
            )))?;
        }
        Ok(())
    })?;
    Ok((
        bytes,
        Figure {
            file: "air_directivity.png".into(),
            caption: format!(
                "Directivity of the body's first radiating modes in air at {DISTANCE} m from the \
                 soundbox's centre, each from its radiated field (spherical waves fitted to a \
                 BEM solve at the mode's frequency), in dB re its loudest direction; 0° is the \
                 skin's normal, 180° the open back."
            ),
            numbers,
        },
    ))
}

/// Each mode's radiation efficiency `σ = R/(2ρc ∫v_n²)` (both faces) against frequency.
pub fn efficiency_figure(air: &AirBody) -> Result<(Vec<u8>, Figure), FigureError> {
    let rho_c = air.density * air.sound_speed;
    let [lo, hi] = air.band_hz;
    let mut by_part: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut all = Vec::new();
    for k in 0..air.body.omega.len() {
        let w = air.body.omega[k];
        let f = w / TAU;
        let s = air.surface_velocity[k];
        if !(lo..=hi).contains(&f) || s <= 0.0 || air.radiation_damping[k] <= 0.0 {
            continue;
        }
        // R = 2ω ζ_rad at unit modal mass.
        let sigma = 2.0 * w * air.radiation_damping[k] / (2.0 * rho_c * s);
        let part = air.body.dominant[k].clone();
        all.push((f, sigma, part.clone()));
        match by_part.iter_mut().find(|(p, _)| *p == part) {
            Some((_, v)) => v.push((f, sigma)),
            None => by_part.push((part, vec![(f, sigma)])),
        }
    }
    if all.is_empty() {
        return Err(FigureError::NoModes {
            what: "radiating",
            max_hz: hi,
        });
    }
    let skin: Vec<f64> = all.iter().filter(|m| m.2 == "skin").map(|m| m.1).collect();
    let mut numbers = vec![
        Number::new(
            "air.efficiency.modes",
            all.len() as f64,
            "",
            "modes in the band that move the surface",
        ),
        Number::new(
            "air.efficiency.above_0.1",
            all.iter().filter(|m| m.1 > 0.1).count() as f64,
            "",
            "modes radiating with σ > 0.1",
        ),
    ];
    if !skin.is_empty() {
        let mut sorted = skin.clone();
        sorted.sort_by(f64::total_cmp);
        numbers.push(Number::new(
            "air.efficiency.skin_median",
            sorted[sorted.len() / 2],
            "",
            "median σ of the skin-dominated modes",
        ));
    }
    if let Some(m) = all.iter().find(|m| m.2 == "air") {
        numbers.push(Number::new(
            "air.efficiency.air_mode",
            m.1,
            "",
            &format!("σ of the first air-dominated mode ({:.0} Hz)", m.0),
        ));
    }
    let y_lo = all
        .iter()
        .map(|m| m.1)
        .fold(f64::INFINITY, f64::min)
        .max(1e-8);
    let y_hi = all.iter().map(|m| m.1).fold(0.0, f64::max).max(1.0) * 1.5;
    let bytes = png(1000, 520, |area| {
        let mut chart = ChartBuilder::on(area)
            .caption(
                "radiation efficiency of each mode of the body in air",
                (FONT, 20),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(72)
            .build_cartesian_2d(
                (lo..hi)
                    .log_scale()
                    .with_key_points(super::radiation::ticks(lo, hi)),
                (y_lo / 1.5..y_hi).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("σ = R / (2ρc ∫ v_n² dS)")
            .x_label_formatter(&|f| format!("{f:.0}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (i, (part, points)) in by_part.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|&(f, s)| Circle::new((f, s), 4, color.filled())),
                )?
                .label(part.clone())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        // The band below the first mode in air is empty: the legend hides no mode there.
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })?;
    Ok((
        bytes,
        Figure {
            file: "air_efficiency.png".into(),
            caption: "Radiation efficiency of each mode of the body in air over the BEM's band: \
                      the power the air takes from the mode (its radiation damping) against what \
                      both faces of its surface would radiate as plane waves, by the part that \
                      holds most of the mode's energy."
                .into(),
            numbers,
        },
    ))
}
