//! Plots with plotters: the same drawing to SVG and PNG. The PNG text uses an embedded
//! DejaVu Sans (see `assets/`), so no system fonts are needed.

use std::path::Path;
use std::sync::Once;

use anyhow::anyhow;
use neuromotor_experiments::{Figure, Style};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::write_atomic;

/// A drawing's size and type sizes: the report's figures, and the front page's thumbnails
/// (smaller, with type as large relative to them so that they stay legible at thumbnail size).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Size {
    width: u32,
    height: u32,
    caption: u32,
    label: u32,
    tick: u32,
    legend: u32,
    /// At most this many x-axis ticks.
    ticks: usize,
}

/// A report figure.
pub(crate) const FULL: Size =
    Size { width: 960, height: 560, caption: 22, label: 18, tick: 15, legend: 15, ticks: 10 };
/// A front-page thumbnail (no caption: the card says what it is).
pub(crate) const THUMB: Size =
    Size { width: 480, height: 300, caption: 0, label: 16, tick: 14, legend: 14, ticks: 5 };

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        // Registration only fails on a malformed font, which the embedded one is not.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// Twelve colours told apart at a glance (a figure with more series repeats them).
const COLORS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(0, 60, 120),
    RGBColor(120, 40, 0),
    RGBColor(0, 110, 70),
];

/// One colour per method across every figure: the first needle a series' label contains
/// (lower case, most specific first) names its colour. Other series take the palette's colours
/// left free in their figure.
const METHODS: [(&str, RGBColor); 16] = [
    ("reference", RGBColor(0, 0, 0)),
    ("target", RGBColor(0, 0, 0)),
    ("recurrent", RGBColor(44, 160, 44)),
    ("pid + nn", RGBColor(255, 127, 14)),
    ("pid", RGBColor(31, 119, 180)),
    ("pd", RGBColor(127, 127, 127)),
    ("preorganized", RGBColor(148, 103, 189)),
    ("sigmoid", RGBColor(140, 86, 75)),
    ("lwpr", RGBColor(227, 119, 194)),
    ("known-gp", RGBColor(188, 189, 34)),
    ("gp", RGBColor(23, 190, 207)),
    ("mlp", RGBColor(214, 39, 40)),
    ("rigid-body", RGBColor(0, 90, 50)),
    ("lagrangian", RGBColor(120, 60, 160)),
    ("features", RGBColor(200, 120, 0)),
    ("linear", RGBColor(90, 90, 160)),
];

/// The colour of each series of `f`: its method's, else the first palette colour no other
/// series of the figure has.
fn colours(f: &Figure) -> Vec<RGBColor> {
    let fixed: Vec<Option<RGBColor>> = f
        .series
        .iter()
        .map(|s| {
            let l = s.label.to_lowercase();
            METHODS.iter().find(|(needle, _)| contains_word(&l, needle)).map(|&(_, c)| c)
        })
        .collect();
    let mut used: Vec<RGBColor> = fixed.iter().flatten().copied().collect();
    let mut next = 0;
    fixed
        .into_iter()
        .map(|c| {
            c.unwrap_or_else(|| {
                let free = (0..COLORS.len())
                    .map(|k| COLORS[(next + k) % COLORS.len()])
                    .find(|c| !used.contains(c))
                    .unwrap_or(COLORS[next % COLORS.len()]);
                next += 1;
                used.push(free);
                free
            })
        })
        .collect()
}

/// Whether `needle` occurs in `hay` with no letter on either side ("pd" in "pd alone", not in
/// "update").
fn contains_word(hay: &str, needle: &str) -> bool {
    hay.match_indices(needle).any(|(i, _)| {
        let before = hay[..i].chars().next_back().is_none_or(|c| !c.is_alphabetic());
        let after = hay[i + needle.len()..].chars().next().is_none_or(|c| !c.is_alphabetic());
        before && after
    })
}

/// A linear axis' tick: an integer without decimals, else up to four significant digits with
/// no trailing zeros.
pub(crate) fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if (v - v.round()).abs() < 1e-9 * v.abs().max(1.0) && v.abs() < 1e15 {
        return format!("{:.0}", v.round());
    }
    let s = neuromotor_experiments::format_sig(v, 4);
    if s.contains('e') || !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A logarithmic axis' tick: a power of ten as `10ᵏ`, nothing between them.
pub(crate) fn power_of_ten(v: f64) -> String {
    let k = v.log10();
    if (k - k.round()).abs() > 1e-6 {
        return String::new();
    }
    let k = k.round() as i64;
    let sup: String = k
        .to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            d => "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().nth(d.to_digit(10).unwrap_or(0) as usize).unwrap_or(d),
        })
        .collect();
    format!("10{sup}")
}

/// Whether every x of `f` is an integer (trials, iterations, moves): its axis then ticks at
/// integers only.
fn integer_x(f: &Figure) -> bool {
    let mut any = false;
    for (x, _) in f.series.iter().flat_map(|s| &s.points) {
        if x.is_finite() {
            any = true;
            if x.fract() != 0.0 {
                return false;
            }
        }
    }
    any
}

/// The series that get a legend entry.
fn legend_entries(f: &Figure) -> Vec<usize> {
    (0..f.series.len())
        .filter(|&i| {
            let s = &f.series[i];
            !s.label.is_empty() && !matches!(s.style, Style::Mesh | Style::Obstacle)
        })
        .collect()
}

fn bounds(f: &Figure, plot_w: f64, plot_h: f64) -> ((f64, f64), (f64, f64)) {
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
        let aspect = (plot_w - 120.0) / (plot_h - 100.0);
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
    ($chart:expr, $f:expr, $colours:expr) => {{
        for (i, s) in $f.series.iter().enumerate() {
            let color = $colours[i];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite() && (!$f.log_y || *y > 0.0))
                .collect();
            match s.style {
                Style::Line => $chart.draw_series(LineSeries::new(pts, color.stroke_width(2))),
                Style::Dashed => $chart.draw_series(DashedLineSeries::new(
                    pts,
                    6,
                    4,
                    color.stroke_width(2).into(),
                )),
                Style::Points => {
                    $chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                }
                Style::Mesh => {
                    $chart.draw_series(LineSeries::new(pts, RGBColor(60, 60, 90).stroke_width(1)))
                }
                Style::Obstacle => {
                    $chart.draw_series(LineSeries::new(pts, RGBColor(200, 30, 30).stroke_width(3)))
                }
            }
            .map_err(|e| anyhow!("plot: {e}"))?;
        }
    }};
}

/// The legend, beside the plot (never over the data): a sample of each series' line and its
/// label, cut to the area's width.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &Figure,
    colours: &[RGBColor],
    size: Size,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let font = ("sans-serif", size.legend).into_font();
    let max_chars = ((w as f64 - 40.0) / (0.55 * size.legend as f64)).max(4.0) as usize;
    let top = 20;
    for (row, &i) in legend_entries(f).iter().enumerate() {
        let s = &f.series[i];
        let y = top + row as i32 * (size.legend as i32 + 8);
        let style = colours[i].stroke_width(2);
        let sample = match s.style {
            Style::Points => vec![(8, y), (9, y)],
            _ => vec![(4, y), (26, y)],
        };
        area.draw(&PathElement::new(sample, style)).map_err(|e| anyhow!("plot legend: {e}"))?;
        let mut text: String = s.label.chars().take(max_chars).collect();
        if s.label.chars().count() > max_chars {
            text.pop();
            text.push('…');
        }
        area.draw(&Text::new(text, (32, y - size.legend as i32 / 2), font.clone()))
            .map_err(|e| anyhow!("plot legend: {e}"))?;
    }
    Ok(())
}

/// The width the legend takes beside the plot: its longest label's, within a third of the
/// drawing; none without entries.
fn legend_width(f: &Figure, size: Size) -> u32 {
    let longest = legend_entries(f).iter().map(|&i| f.series[i].label.chars().count()).max();
    longest.map_or(0, |n| {
        let px = 44.0 + n as f64 * 0.55 * size.legend as f64;
        (px as u32).min(size.width / 3)
    })
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    f: &Figure,
    size: Size,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
    let colours = colours(f);
    let lw = legend_width(f, size);
    // The caption over the whole width (a long one is not cut by the legend's column).
    let area = if size.caption > 0 {
        root.titled(&f.caption, ("sans-serif", size.caption)).map_err(|e| anyhow!("plot: {e}"))?
    } else {
        root.clone()
    };
    let (plot, legend) = area.split_horizontally(size.width - lw);
    let ((x0, x1), (y0, y1)) = bounds(f, (size.width - lw) as f64, size.height as f64);
    let mut builder = ChartBuilder::on(&plot);
    builder.margin(12).x_label_area_size(size.label * 3).y_label_area_size(size.label * 4 + 10);
    let int_x = integer_x(f);
    let x_ticks =
        if int_x { ((x1 - x0).round() as usize + 1).clamp(2, size.ticks) } else { size.ticks };
    let x_fmt = |v: &f64| tick(*v);
    let label_font = ("sans-serif", size.label);
    let tick_font = ("sans-serif", size.tick);
    if f.log_y {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(|e| anyhow!("plot: {e}"))?;
        chart
            .configure_mesh()
            .x_desc(&f.x_label)
            .y_desc(&f.y_label)
            .axis_desc_style(label_font)
            .label_style(tick_font)
            .x_labels(x_ticks)
            .x_label_formatter(&x_fmt)
            .light_line_style(RGBColor(238, 238, 238))
            .y_label_formatter(&|v| power_of_ten(*v))
            .draw()
            .map_err(|e| anyhow!("plot: {e}"))?;
        draw_series!(chart, f, colours);
    } else {
        let mut chart =
            builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| anyhow!("plot: {e}"))?;
        chart
            .configure_mesh()
            .x_desc(&f.x_label)
            .y_desc(&f.y_label)
            .axis_desc_style(label_font)
            .label_style(tick_font)
            .x_labels(x_ticks)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&|v| tick(*v))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(|e| anyhow!("plot: {e}"))?;
        draw_series!(chart, f, colours);
    }
    if lw > 0 {
        draw_legend(&legend, f, &colours, size)?;
    }
    root.present().map_err(|e| anyhow!("plot: {e}"))?;
    Ok(())
}

/// Writes the figure as SVG.
pub(crate) fn write_svg(path: &Path, f: &Figure) -> anyhow::Result<()> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (FULL.width, FULL.height)).into_drawing_area();
        draw(root, f, FULL)?;
    }
    write_atomic(path, s.as_bytes())
}

/// Writes the figure as PNG at `size` (drawn in memory, encoded, then written atomically).
pub(crate) fn write_png(path: &Path, f: &Figure, size: Size) -> anyhow::Result<()> {
    register_font();
    let (w, h) = (size.width, size.height);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(root, f, size)?;
    }
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| anyhow!("plot buffer has the wrong size"))?;
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| anyhow!("encoding {}: {e}", path.display()))?;
    write_atomic(path, png.get_ref())
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuromotor_experiments::Series;

    fn fig(labels: &[&str]) -> Figure {
        Figure {
            series: labels.iter().map(|l| Series::line(*l, vec![(0.0, 1.0), (3.0, 2.0)])).collect(),
            ..Figure::default()
        }
    }

    #[test]
    fn ticks_read_as_integers_and_powers_of_ten() {
        assert_eq!(tick(500.0), "500");
        assert_eq!(tick(-2.0), "-2");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(1.5), "1.5");
        assert_eq!(tick(0.0), "0");
        assert_eq!(power_of_ten(1e2), "10²");
        assert_eq!(power_of_ten(1.0), "10⁰");
        assert_eq!(power_of_ten(1e-3), "10⁻³");
        assert_eq!(power_of_ten(2e-3), "");
        assert!(integer_x(&fig(&["a"])));
        let mut f = fig(&["a"]);
        f.series[0].points.push((0.5, 1.0));
        assert!(!integer_x(&f));
    }

    /// A method keeps its colour from figure to figure whatever else is drawn, PID and
    /// PID + NN differ, and the other series of a figure never share a colour.
    #[test]
    fn one_colour_per_method_across_figures_and_none_shared_in_a_figure() {
        let a = colours(&fig(&["PID", "PID + NN (Experiment I)", "x"]));
        let b = colours(&fig(&["y", "PID + NN", "PD alone", "PID"]));
        assert_eq!(a[0], b[3]);
        assert_eq!(a[1], b[1]);
        assert_ne!(a[0], a[1]);
        assert!(!contains_word("update", "pd") && contains_word("pd alone", "pd"));
        let many: Vec<String> = (0..12).map(|k| format!("row {k}")).collect();
        let c = colours(&fig(&many.iter().map(String::as_str).collect::<Vec<_>>()));
        for i in 0..c.len() {
            for j in 0..i {
                assert_ne!(c[i], c[j], "series {i} and {j}");
            }
        }
    }

    /// The legend takes its own column beside the plot (none without labelled series), never
    /// more than a third of the width.
    #[test]
    fn the_legend_sits_beside_the_data() {
        assert_eq!(legend_width(&fig(&[""]), FULL), 0);
        let w = legend_width(&fig(&["PID"]), FULL);
        assert!(w > 0 && w < FULL.width / 3);
        let long = "a label far longer than any column beside a plot should be allowed to take";
        assert_eq!(legend_width(&fig(&[long]), THUMB), THUMB.width / 3);
    }
}
