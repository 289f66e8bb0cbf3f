//! Plotting helpers shared by the figures: the embedded font, PNG encoding, line charts,
//! the oblique 3-D projection and the colour scales.

use super::FigureError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

/// The drawing area every figure draws on: an RGB buffer in memory.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// What a drawing closure returns; plotters' errors are boxed on the way out.
pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The font family every text uses (registered from the `dejavu` crate's bytes).
pub const FONT: &str = "sans-serif";

/// Registers DejaVu Sans (regular and bold) under [`FONT`], once; the font ships inside the
/// `dejavu` crate, so figures need no system fonts.
fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("DejaVu Sans regular is a valid font"));
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .unwrap_or_else(|_| panic!("DejaVu Sans bold is a valid font"));
    });
}

/// Draws a `width × height` figure with `draw` on a white background and returns it as PNG
/// bytes.
pub fn png(
    width: u32,
    height: u32,
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<Vec<u8>, FigureError> {
    register_fonts();
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| FigureError::Draw(e.to_string()))?;
        draw(&root).map_err(|e| FigureError::Draw(e.to_string()))?;
        root.present()
            .map_err(|e| FigureError::Draw(e.to_string()))?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| FigureError::Draw(e.to_string()))?;
        w.write_image_data(&rgb)
            .map_err(|e| FigureError::Draw(e.to_string()))?;
    }
    Ok(out)
}

/// Line colours, in order of use.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// One curve of a line chart.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Drawn dashed (reference lines such as the bow speed).
    pub dashed: bool,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            dashed: false,
        }
    }

    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// Axis range of the finite values of `v`, widened by 5% (and made non-empty).
pub fn range(v: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.into_iter().filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12 * (lo.abs() + hi.abs()).max(1e-30));
    (lo - pad, hi + pad)
}

/// A linear line chart with a caption, labelled axes and a legend.
pub fn line_chart(
    area: &Area<'_>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    x_range: (f64, f64),
    y_range: (f64, f64),
    series: &[Series],
) -> DrawResult {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 20))
        .margin(12)
        // Room for the last x label, centred on the axis's end.
        .margin_right(30)
        .x_label_area_size(42)
        .y_label_area_size(72)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for s in series {
        let color = s.color;
        let style = ShapeStyle::from(&color).stroke_width(if s.dashed { 2 } else { 1 });
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))?
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))?
        };
        if !s.label.is_empty() {
            drawn.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    if series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// Writes text at a pixel position.
pub fn text(area: &Area<'_>, s: &str, at: (i32, i32), size: u32, color: RGBColor) -> DrawResult {
    area.draw(&Text::new(
        s.to_string(),
        at,
        (FONT, size).into_font().color(&color),
    ))?;
    Ok(())
}

/// An orthographic view: the model rotated by `azimuth` about the vertical y axis, then
/// tilted by `elevation` about the screen's horizontal axis; screen right, screen up and
/// the depth toward the viewer.
#[derive(Clone, Copy, Debug)]
pub struct View {
    rot: [[f64; 3]; 3],
}

impl View {
    pub fn new(azimuth_deg: f64, elevation_deg: f64) -> Self {
        let (sa, ca) = azimuth_deg.to_radians().sin_cos();
        let (se, ce) = elevation_deg.to_radians().sin_cos();
        // R = Rx(elevation) · Ry(azimuth).
        let ry = [[ca, 0.0, sa], [0.0, 1.0, 0.0], [-sa, 0.0, ca]];
        let rx = [[1.0, 0.0, 0.0], [0.0, ce, -se], [0.0, se, ce]];
        let mut rot = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                rot[i][j] = (0..3).map(|k| rx[i][k] * ry[k][j]).sum();
            }
        }
        Self { rot }
    }

    /// (screen x, screen y, depth toward the viewer), in metres.
    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rot;
        [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2])
    }
}

/// Maps projected metres to the pixels of a panel, keeping the aspect ratio.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    scale: f64,
    origin: (f64, f64),
    offset: (i32, i32),
}

impl Frame {
    /// Fits the screen-space box `(x0, y0)-(x1, y1)` (m) into `size` pixels with a margin.
    pub fn fit(bounds: [f64; 4], size: (u32, u32), margin: u32) -> Self {
        let [x0, y0, x1, y1] = bounds;
        let w = (size.0 - 2 * margin) as f64;
        let h = (size.1 - 2 * margin) as f64;
        let scale = (w / (x1 - x0).max(1e-9)).min(h / (y1 - y0).max(1e-9));
        // Centre the box.
        let cx = 0.5 * (x0 + x1);
        let cy = 0.5 * (y0 + y1);
        Self {
            scale,
            origin: (cx, cy),
            offset: ((size.0 / 2) as i32, (size.1 / 2) as i32),
        }
    }

    pub fn px(&self, s: [f64; 3]) -> (i32, i32) {
        (
            self.offset.0 + ((s[0] - self.origin.0) * self.scale).round() as i32,
            self.offset.1 - ((s[1] - self.origin.1) * self.scale).round() as i32,
        )
    }

    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

/// White to dark red as `t` goes 0 to 1 (displacement magnitude).
pub fn heat(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| (a + (b - a) * u).round() as u8;
    if t < 0.5 {
        let u = t / 0.5;
        RGBColor(
            lerp(245.0, 253.0, u),
            lerp(245.0, 174.0, u),
            lerp(240.0, 97.0, u),
        )
    } else {
        let u = (t - 0.5) / 0.5;
        RGBColor(
            lerp(253.0, 165.0, u),
            lerp(174.0, 0.0, u),
            lerp(97.0, 38.0, u),
        )
    }
}

/// Blends `c` toward white by `amount` (0: `c`, 1: white).
pub fn lighten(c: RGBColor, amount: f64) -> RGBColor {
    let f = |x: u8| (x as f64 + (255.0 - x as f64) * amount.clamp(0.0, 1.0)).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// Power spectrum in dB re its own maximum, of the Hann-windowed `x` (the largest power-of-two
/// tail of it), at frequencies up to `max_hz`: `(Hz, dB)` pairs.
pub fn spectrum_db(x: &[f64], fs: f64, max_hz: f64) -> Vec<(f64, f64)> {
    let n = if x.len() < 2 {
        return Vec::new();
    } else {
        1usize << (usize::BITS - 1 - x.len().leading_zeros())
    };
    let tail = &x[x.len() - n..];
    let mean = tail.iter().sum::<f64>() / n as f64;
    let mut re: Vec<f64> = tail
        .iter()
        .enumerate()
        .map(|(i, v)| {
            (v - mean) * (0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        })
        .collect();
    let mut im = vec![0.0; n];
    fft(&mut re, &mut im);
    let power: Vec<f64> = (0..=n / 2).map(|k| re[k] * re[k] + im[k] * im[k]).collect();
    let peak = power.iter().copied().fold(0.0, f64::max).max(1e-300);
    (0..=n / 2)
        .map(|k| {
            (
                k as f64 * fs / n as f64,
                10.0 * (power[k] / peak).max(1e-30).log10(),
            )
        })
        .take_while(|&(f, _)| f <= max_hz)
        .collect()
}

/// In-place iterative radix-2 FFT (forward, no scaling); `re.len()` must be a power of two.
pub fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    assert!(
        n.is_power_of_two() && im.len() == n,
        "FFT length must be a power of two"
    );
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -std::f64::consts::TAU / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_matches_a_direct_dft() {
        let n = 64;
        let x: Vec<f64> = (0..n).map(|i| ((i * i) % 7) as f64 - 3.0).collect();
        let (mut re, mut im) = (x.clone(), vec![0.0; n]);
        fft(&mut re, &mut im);
        for k in 0..n {
            let (mut r, mut i) = (0.0, 0.0);
            for (t, v) in x.iter().enumerate() {
                let a = -std::f64::consts::TAU * (k * t) as f64 / n as f64;
                r += v * a.cos();
                i += v * a.sin();
            }
            assert!(
                (re[k] - r).abs() < 1e-9 && (im[k] - i).abs() < 1e-9,
                "bin {k}"
            );
        }
    }

    #[test]
    fn spectrum_peaks_at_the_tone() {
        let fs = 48_000.0;
        let x: Vec<f64> = (0..10_000)
            .map(|i| (std::f64::consts::TAU * 1000.0 * i as f64 / fs).sin())
            .collect();
        let s = spectrum_db(&x, fs, 5000.0);
        let best = s.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        // 8192-point FFT: bins 5.86 Hz apart.
        assert!((best.0 - 1000.0).abs() < 6.0, "{best:?}");
        assert_eq!(best.1, 0.0);
    }

    #[test]
    fn a_view_from_the_front_keeps_x_and_y() {
        let v = View::new(0.0, 0.0);
        let p = v.project([0.1, 0.2, 0.3]);
        assert!((p[0] - 0.1).abs() < 1e-12 && (p[1] - 0.2).abs() < 1e-12);
        assert!((p[2] - 0.3).abs() < 1e-12);
    }
}
