//! Plots with plotters: the same drawing to SVG and PNG. The PNG text uses an embedded
//! DejaVu Sans (see `assets/`), so no system fonts are needed.

use std::path::Path;
use std::sync::Once;

use anyhow::anyhow;
use neuromotor_experiments::{Figure, Style};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::write_atomic;

const WIDTH: u32 = 900;
const HEIGHT: u32 = 560;
static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        // Registration only fails on a malformed font, which the embedded one is not.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn bounds(f: &Figure) -> ((f64, f64), (f64, f64)) {
    let pts = f
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (!f.log_y || *y > 0.0));
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (if f.log_y { 1e-3 } else { 0.0 }, 1.0));
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if f.log_y {
        if y1 <= y0 {
            y1 = y0 * 10.0;
        }
        return ((x0, x1), (y0 / 1.5, y1 * 1.5));
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let (mut ya, mut yb) = (y0 - pad, y1 + pad);
    let (mut xa, mut xb) = (x0, x1);
    if f.equal_axes {
        let (cx, cy) = ((xa + xb) / 2.0, (ya + yb) / 2.0);
        let aspect = (WIDTH as f64 - 120.0) / (HEIGHT as f64 - 100.0);
        let half_h = ((xb - xa) / aspect).max(yb - ya) / 2.0;
        let half_w = half_h * aspect;
        xa = cx - half_w;
        xb = cx + half_w;
        ya = cy - half_h;
        yb = cy + half_h;
    }
    ((xa, xb), (ya, yb))
}

macro_rules! draw_series {
    ($chart:expr, $f:expr) => {{
        for (i, s) in $f.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite() && (!$f.log_y || *y > 0.0))
                .collect();
            let anno =
                match s.style {
                    Style::Line => $chart.draw_series(LineSeries::new(pts, color.stroke_width(2))),
                    Style::Dashed => $chart.draw_series(DashedLineSeries::new(
                        pts,
                        6,
                        4,
                        color.stroke_width(2).into(),
                    )),
                    Style::Points => $chart
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled()))),
                    Style::Mesh => $chart
                        .draw_series(LineSeries::new(pts, RGBColor(60, 60, 90).stroke_width(1))),
                    Style::Obstacle => $chart
                        .draw_series(LineSeries::new(pts, RGBColor(200, 30, 30).stroke_width(3))),
                }
                .map_err(|e| anyhow!("plot: {e}"))?;
            if !s.label.is_empty() && !matches!(s.style, Style::Mesh | Style::Obstacle) {
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        if $f
            .series
            .iter()
            .any(|s| !s.label.is_empty() && !matches!(s.style, Style::Mesh | Style::Obstacle))
        {
            $chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| anyhow!("plot legend: {e}"))?;
        }
    }};
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
    let ((x0, x1), (y0, y1)) = bounds(f);
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(&f.caption, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80);
    if f.log_y {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(|e| anyhow!("plot: {e}"))?;
        chart
            .configure_mesh()
            .x_desc(&f.x_label)
            .y_desc(&f.y_label)
            .light_line_style(RGBColor(238, 238, 238))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| anyhow!("plot: {e}"))?;
        draw_series!(chart, f);
    } else {
        let mut chart =
            builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| anyhow!("plot: {e}"))?;
        chart
            .configure_mesh()
            .x_desc(&f.x_label)
            .y_desc(&f.y_label)
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(|e| anyhow!("plot: {e}"))?;
        draw_series!(chart, f);
    }
    root.present().map_err(|e| anyhow!("plot: {e}"))?;
    Ok(())
}

/// Writes the figure as SVG.
pub(crate) fn write_svg(path: &Path, f: &Figure) -> anyhow::Result<()> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (WIDTH, HEIGHT)).into_drawing_area();
        draw(root, f)?;
    }
    write_atomic(path, s.as_bytes())
}

/// Writes the figure as PNG (drawn in memory, encoded, then written atomically).
pub(crate) fn write_png(path: &Path, f: &Figure) -> anyhow::Result<()> {
    register_font();
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        draw(root, f)?;
    }
    let img = image::RgbImage::from_raw(WIDTH, HEIGHT, buf)
        .ok_or_else(|| anyhow!("plot buffer has the wrong size"))?;
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| anyhow!("encoding {}: {e}", path.display()))?;
    write_atomic(path, png.get_ref())
}
