//! The radiated sound's transfer, bridge force to microphone pressure, against frequency on
//! a log axis: the air-coupled solution beside the paper's one-way (in vacuo) one.

use super::FigureError;
use super::plot::{FONT, PALETTE, png, range};
use crate::offline::radiate::TransferRow;
use plotters::prelude::*;

/// `20 log10 |h|`, floored so a zero does not make the axis infinite.
pub fn db(h: faer::c64) -> f64 {
    20.0 * h.norm().max(1e-12).log10()
}

/// 1-2-5 ticks inside `lo..=hi`.
pub(crate) fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for m in [1.0, 2.0, 5.0] {
            let t = m * decade;
            // The sweep's ends are computed by exp: let a tick at either end stand.
            if (lo * (1.0 - 1e-9)..=hi * (1.0 + 1e-9)).contains(&t) {
                out.push(t.clamp(lo, hi));
            }
        }
        decade *= 10.0;
    }
    out
}

/// The transfer at microphone `mic` (dB re 1 Pa/N) against frequency, as PNG bytes.
pub fn transfer_png(
    rows: &[TransferRow],
    mic: usize,
    caption: &str,
) -> Result<Vec<u8>, FigureError> {
    if rows.len() < 2 {
        return Err(FigureError::Options(
            "a transfer plot needs two frequencies or more".into(),
        ));
    }
    let coupled: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.frequency, db(r.coupled[mic])))
        .collect();
    let vacuo: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.frequency, db(r.in_vacuo[mic])))
        .collect();
    let realtime: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.realtime.get(mic).map(|p| (r.frequency, db(*p))))
        .collect();
    let (lo, hi) = (rows[0].frequency, rows[rows.len() - 1].frequency);
    let y = range(coupled.iter().chain(&vacuo).chain(&realtime).map(|p| p.1));
    png(1000, 520, |area| {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(72)
            .build_cartesian_2d(
                (lo..hi).log_scale().with_key_points(ticks(lo, hi)),
                y.0..y.1,
            )?;
        chart
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .x_label_formatter(&|f| format!("{f:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .y_desc("pressure per bridge force (dB re 1 Pa/N)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (points, label, color) in [
            (&coupled, "air loading the body (coupled)", PALETTE[0]),
            (
                &vacuo,
                "body in vacuo, air driven one way (the paper)",
                PALETTE[1],
            ),
            (
                &realtime,
                "real-time model (modes in air, compact sources)",
                PALETTE[2],
            ),
        ] {
            if points.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    color.stroke_width(2),
                ))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()?;
        Ok(())
    })
}
