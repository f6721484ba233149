//! Charts with plotters, each written as SVG and PNG: log-log, log-x and linear axes,
//! labelled points. Text is laid out with a TrueType font found on the system
//! ([`load_font`]), which the PNGs rasterise and the SVGs name.

use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

// Plotting

pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Optional text next to each point (the knob's value).
    pub labels: Vec<String>,
    /// Draw as a dashed-looking reference line without markers.
    pub reference: bool,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, labels: Vec<String>) -> Series {
        Series { name: name.into(), points, labels, reference: false }
    }
    pub fn reference(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series { name: name.into(), points, labels: vec![], reference: true }
    }
}

pub const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

pub fn bounds(series: &[Series], log: bool, axis: usize) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in series {
        for p in &s.points {
            let v = if axis == 0 { p.0 } else { p.1 };
            if v.is_finite() && (!log || v > 0.0) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        return if log { (1e-3, 1.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let pad = ((b - a) * 0.08).max(0.15);
        (10f64.powf(a - pad), 10f64.powf(b + pad))
    } else {
        let pad = ((hi - lo) * 0.08).max(1e-9 + hi.abs() * 0.02);
        (lo - pad, hi + pad)
    }
}

/// A chart's title and axis labels.
#[derive(Clone, Copy)]
pub struct Labels<'a> {
    pub title: &'a str,
    pub x: &'a str,
    pub y: &'a str,
}

/// Writes the chart twice: `path` (SVG) and the same name with `.png`.
pub fn draw<X, Y>(
    path: &Path,
    size: (u32, u32),
    labels: Labels,
    xr: X,
    yr: Y,
    series: &[Series],
    legend: SeriesLabelPosition,
) where
    X: AsRangedCoord<Value = f64> + Clone,
    Y: AsRangedCoord<Value = f64> + Clone,
    X::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
    Y::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
{
    let svg = SVGBackend::new(path, size).into_drawing_area();
    draw_on(svg, labels, xr.clone(), yr.clone(), series, legend.clone());
    let png = path.with_extension("png");
    draw_on(BitMapBackend::new(&png, size).into_drawing_area(), labels, xr, yr, series, legend);
}

fn draw_on<DB, X, Y>(
    root: DrawingArea<DB, Shift>,
    labels: Labels,
    xr: X,
    yr: Y,
    series: &[Series],
    legend: SeriesLabelPosition,
) where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
    Y::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
{
    root.fill(&WHITE).unwrap();
    let mut chart = ChartBuilder::on(&root)
        .caption(labels.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)
        .unwrap();
    chart
        .configure_mesh()
        .x_desc(labels.x)
        .y_desc(labels.y)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 12))
        .draw()
        .unwrap();
    for (i, s) in series.iter().enumerate() {
        let c = if s.reference { RGBColor(120, 120, 120) } else { COLOURS[i % COLOURS.len()] };
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        let width = if s.reference { 1 } else { 2 };
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(width)))
            .unwrap()
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if !s.reference {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled()))).unwrap();
            let labelled: Vec<((f64, f64), String)> = s
                .points
                .iter()
                .copied()
                .zip(s.labels.iter().cloned())
                .filter(|(p, _)| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(
                    // the label a few pixels up and right of its marker
                    labelled.into_iter().map(|(p, l)| {
                        EmptyElement::at(p) + Text::new(l, (5, -13), ("sans-serif", 11).into_font().color(&c))
                    }),
                )
                .unwrap();
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(legend)
        .draw()
        .unwrap();
    root.present().unwrap();
}

pub fn loglog(path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, true, 0);
    let (y0, y1) = bounds(series, true, 1);
    let legend = legend_corner(series, (x0, x1, true), (y0, y1, true));
    draw(
        path,
        (760, 520),
        Labels { title, x: xlabel, y: ylabel },
        (x0..x1).log_scale(),
        (y0..y1).log_scale(),
        series,
        legend,
    );
}

pub fn linear(path: &Path, size: (u32, u32), title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, false, 0);
    let (y0, y1) = bounds(series, false, 1);
    let legend = legend_corner(series, (x0, x1, false), (y0, y1, false));
    draw(path, size, Labels { title, x: xlabel, y: ylabel }, x0..x1, y0..y1, series, legend);
}

pub fn logx(path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, true, 0);
    let (y0, y1) = bounds(series, false, 1);
    let legend = legend_corner(series, (x0, x1, true), (y0, y1, false));
    draw(path, (760, 520), Labels { title, x: xlabel, y: ylabel }, (x0..x1).log_scale(), y0..y1, series, legend);
}

/// The corner of the plot with the fewest data points near it (axes as (lo, hi, log)),
/// so the legend covers as little as it can.
fn legend_corner(series: &[Series], x: (f64, f64, bool), y: (f64, f64, bool)) -> SeriesLabelPosition {
    let unit = |v: f64, (lo, hi, log): (f64, f64, bool)| {
        if log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    let corners = [
        (SeriesLabelPosition::UpperRight, 1.0, 1.0),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0),
        (SeriesLabelPosition::LowerRight, 1.0, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
    ];
    let crowding = |cx: f64, cy: f64| {
        let points = series.iter().flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
        points.filter(|p| (unit(p.0, x) - cx).abs() < 0.45 && (unit(p.1, y) - cy).abs() < 0.35).count()
    };
    // ties keep the first (upper right)
    corners.into_iter().min_by_key(|&(_, cx, cy)| crowding(cx, cy)).map(|c| c.0).unwrap()
}

/// Compact tick labels (plotters prints f64 in full: 3.0000000000000004e-5).
pub fn tick(v: &f64) -> String {
    let a = v.abs();
    // a linear axis's tick at zero comes out as round-off (-1.4e-17)
    if a < 1e-12 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.1e}")
    }
}

/// Errors are plotted on a log axis: an exact zero is shown at this floor.
pub fn floor(e: f64) -> f64 {
    e.max(1e-7)
}

/// Places a sans-serif TrueType font is found on common systems; `SC_CHART_FONT` overrides.
const FONT_CANDIDATES: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Registers the font every chart's text uses (plotters' rasteriser has none built in).
/// Returns the file used, or what was tried.
pub fn load_font() -> Result<PathBuf, String> {
    let mut tried: Vec<PathBuf> = std::env::var_os("SC_CHART_FONT").map(PathBuf::from).into_iter().collect();
    tried.extend(FONT_CANDIDATES.iter().map(PathBuf::from));
    for path in &tried {
        if let Ok(bytes) = std::fs::read(path) {
            // plotters keeps the font for the life of the process
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return Ok(path.clone());
            }
        }
    }
    Err(format!(
        "no TrueType font found (tried {}); install one (Debian/Ubuntu: apt-get install fonts-dejavu-core) or set SC_CHART_FONT=/path/to/font.ttf",
        tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    ))
}
