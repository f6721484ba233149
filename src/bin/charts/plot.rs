//! SVG charts with plotters: log-log, log-x and linear axes, labelled points.

use std::path::Path;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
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

#[allow(clippy::too_many_arguments)]
pub fn draw<X, Y>(
    path: &Path,
    size: (u32, u32),
    title: &str,
    xlabel: &str,
    ylabel: &str,
    xr: X,
    yr: Y,
    series: &[Series],
) where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
    Y::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
{
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)
        .unwrap();
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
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
                    labelled.into_iter().map(|(p, l)| Text::new(l, p, ("sans-serif", 10).into_font().color(&c))),
                )
                .unwrap();
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .unwrap();
    root.present().unwrap();
}

pub fn loglog(path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, true, 0);
    let (y0, y1) = bounds(series, true, 1);
    draw(path, (760, 520), title, xlabel, ylabel, (x0..x1).log_scale(), (y0..y1).log_scale(), series);
}

pub fn linear(path: &Path, size: (u32, u32), title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, false, 0);
    let (y0, y1) = bounds(series, false, 1);
    draw(path, size, title, xlabel, ylabel, x0..x1, y0..y1, series);
}

pub fn logx(path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, true, 0);
    let (y0, y1) = bounds(series, false, 1);
    draw(path, (760, 520), title, xlabel, ylabel, (x0..x1).log_scale(), y0..y1, series);
}

/// Compact tick labels (plotters prints f64 in full: 3.0000000000000004e-5).
pub fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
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
