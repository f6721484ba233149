//! Speed against accuracy, charted (issue 5, part 1).
//!
//! `cargo run --release --bin charts [-- --quick] [-- --out DIR]` sweeps one knob at a time
//! over a validation scene with a known answer and writes, under `out/charts/`, one CSV of
//! raw numbers and one SVG per chart. See docs/charts.md for what each chart shows.
//!
//! Scenes: a soft block (edge 0.1 m, 3x3x3 cells, E = 1e5 Pa, nu = 0.4, rho = 1000) on a
//! kinematic ground grid, the slope made by tilting gravity (as in tests/friction.rs), with
//! the known answer a = g (sin t - mu cos t); an icosphere of known radius for phi queries;
//! a block sliding over a large kinematic icosphere for the mesh-resolution chart.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use smoothcontact::contact::{ContactParams, ContactSurface, SurfaceModel};
use smoothcontact::friction::ConeKind;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid, icosphere};
use smoothcontact::{BodyId, SolidParams, World, WorldSettings};

const G: f64 = 9.81;
const THREADS: usize = 1;

fn tilted_gravity(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(G * theta.sin() * phi.cos(), -G * theta.cos(), G * theta.sin() * phi.sin())
}

fn coulomb(theta: f64, mu: f64) -> f64 {
    G * (theta.sin() - mu * theta.cos())
}

fn surface_name(s: SurfaceModel) -> &'static str {
    match s {
        SurfaceModel::Smooth => "smooth",
        SurfaceModel::Polygonal => "polygonal",
    }
}

fn cone_name(c: ConeKind) -> String {
    match c {
        ConeKind::Polar => "polar".into(),
        ConeKind::Pyramid(k) => format!("pyramid{k}"),
    }
}

fn mean_velocity(w: &World, id: BodyId) -> Vec3 {
    let m = w.masses(id).unwrap();
    let total: f64 = m.iter().sum();
    w.velocities(id).unwrap().iter().zip(m).map(|(v, m)| v * *m).sum::<Vec3>() / total
}

fn mean_position(w: &World, id: BodyId) -> Vec3 {
    let m = w.masses(id).unwrap();
    let total: f64 = m.iter().sum();
    w.positions(id).unwrap().iter().zip(m).map(|(x, m)| x * *m).sum::<Vec3>() / total
}

/// One sliding-block run on the ground plane.
struct Slide {
    settings: WorldSettings,
    contact: ContactParams,
    theta: f64,
    phi: f64,
    dt: f64,
    duration: f64,
}

struct SlideResult {
    /// Downhill acceleration measured over the second half of the run (m/s^2).
    accel: f64,
    /// Wall seconds per simulated second.
    cost: f64,
    /// Steps that failed (the run stops at the first).
    failed: bool,
}

fn run_slide(s: &Slide) -> SlideResult {
    let settings = WorldSettings { gravity: tilted_gravity(s.theta, s.phi), thread_count: THREADS, ..s.settings };
    let mut w = World::new(settings).unwrap();
    let (gp, gt) = ground_grid(0.05, 0.05, 2.0, 0.0, 40);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [3, 3, 3]);
    let block = w.add_solid(&SolidParams::default(), p, t).unwrap();
    w.add_contact(ground, block, &s.contact).unwrap();
    let downhill = Vec3::new(s.phi.cos(), 0.0, s.phi.sin());
    let n = ((s.duration / s.dt).round() as usize).max(4);
    let mid = n / 2;
    // (t, v) over the second half; the acceleration is the least-squares slope (robust to
    // the block's small elastic oscillation, which a two-point difference would alias).
    let mut samples: Vec<(f64, f64)> = vec![];
    let mut wall = 0.0;
    let mut failed = false;
    for k in 1..=n {
        let t0 = Instant::now();
        let r = w.step(s.dt);
        wall += t0.elapsed().as_secs_f64();
        if r.is_err() {
            failed = true;
            break;
        }
        if k >= mid {
            samples.push((k as f64 * s.dt, mean_velocity(&w, block).dot(&downhill)));
        }
    }
    let accel = slope(&samples);
    SlideResult { accel, cost: wall / (n as f64 * s.dt), failed }
}

fn slope(s: &[(f64, f64)]) -> f64 {
    if s.len() < 2 {
        return f64::NAN;
    }
    let n = s.len() as f64;
    let (mt, mv) = (s.iter().map(|p| p.0).sum::<f64>() / n, s.iter().map(|p| p.1).sum::<f64>() / n);
    let num: f64 = s.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum();
    let den: f64 = s.iter().map(|p| (p.0 - mt) * (p.0 - mt)).sum();
    num / den
}

// ----------------------------------------------------------------------------------------
// Plotting

struct Series {
    name: String,
    points: Vec<(f64, f64)>,
    /// Optional text next to each point (the knob's value).
    labels: Vec<String>,
    /// Draw as a dashed-looking reference line without markers.
    reference: bool,
}

impl Series {
    fn new(name: impl Into<String>, points: Vec<(f64, f64)>, labels: Vec<String>) -> Series {
        Series { name: name.into(), points, labels, reference: false }
    }
    fn reference(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series { name: name.into(), points, labels: vec![], reference: true }
    }
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn bounds(series: &[Series], log: bool, axis: usize) -> (f64, f64) {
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
fn draw<X, Y>(path: &Path, size: (u32, u32), title: &str, xlabel: &str, ylabel: &str, xr: X, yr: Y, series: &[Series])
where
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

fn loglog(path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, true, 0);
    let (y0, y1) = bounds(series, true, 1);
    draw(path, (760, 520), title, xlabel, ylabel, (x0..x1).log_scale(), (y0..y1).log_scale(), series);
}

fn linear(path: &Path, size: (u32, u32), title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, false, 0);
    let (y0, y1) = bounds(series, false, 1);
    draw(path, size, title, xlabel, ylabel, x0..x1, y0..y1, series);
}

fn logx(path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) {
    let (x0, x1) = bounds(series, true, 0);
    let (y0, y1) = bounds(series, false, 1);
    draw(path, (760, 520), title, xlabel, ylabel, (x0..x1).log_scale(), y0..y1, series);
}

/// Compact tick labels (plotters prints f64 in full: 3.0000000000000004e-5).
fn tick(v: &f64) -> String {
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
fn floor(e: f64) -> f64 {
    e.max(1e-7)
}

struct Ctx {
    out: PathBuf,
    quick: bool,
    summary: String,
}

impl Ctx {
    fn write_csv(&self, name: &str, header: &str, rows: &[String]) {
        let mut s = String::from(header);
        s.push('\n');
        for r in rows {
            s.push_str(r);
            s.push('\n');
        }
        std::fs::write(self.out.join(name), s).unwrap();
    }
    fn note(&mut self, line: String) {
        println!("  {line}");
        self.summary.push_str(&line);
        self.summary.push('\n');
    }
}

// ----------------------------------------------------------------------------------------
// 1. Time step

/// One knob of a sliding-block run swept for both surface models: each setting's
/// (label, CSV value, world settings, time step), the relative error of the acceleration
/// against `g (sin theta - mu cos theta)` and the wall cost, as CSV rows, notes and a
/// log-log chart `<file>.csv` / `<file>.svg`.
struct SlideSweep<'a> {
    file: &'a str,
    knob: &'a str,
    title: &'a str,
    theta: f64,
    settings: Vec<(String, String, WorldSettings, f64)>,
}

fn slide_sweep(ctx: &mut Ctx, sweep: SlideSweep) {
    let mu = 0.5;
    let expect = coulomb(sweep.theta, mu);
    let duration = if ctx.quick { 0.4 } else { 0.6 };
    let mut rows = vec![];
    let mut series = vec![];
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        let mut pts = vec![];
        let mut labels = vec![];
        for (label, value, settings, dt) in &sweep.settings {
            let r = run_slide(&Slide {
                settings: *settings,
                contact: ContactParams { friction: mu, surface, ..Default::default() },
                theta: sweep.theta,
                phi: 0.0,
                dt: *dt,
                duration,
            });
            let err = (r.accel - expect).abs() / expect;
            rows.push(format!(
                "{},{value},{:.6e},{:.6e},{:.6e},{}",
                surface_name(surface),
                r.accel,
                err,
                r.cost,
                r.failed
            ));
            ctx.note(format!(
                "{:9} {}={label:<6} a={:.5} (Coulomb {expect:.5}) err={err:.2e} cost={:.3} s/s",
                surface_name(surface),
                sweep.knob,
                r.accel,
                r.cost
            ));
            pts.push((r.cost, floor(err)));
            labels.push(label.clone());
        }
        series.push(Series::new(surface_name(surface), pts, labels));
    }
    let header = format!("surface,{},accel,rel_error,wall_per_sim_second,failed", sweep.knob);
    ctx.write_csv(&format!("{}.csv", sweep.file), &header, &rows);
    loglog(
        &ctx.out.join(format!("{}.svg", sweep.file)),
        sweep.title,
        "wall seconds per simulated second",
        "|a - a_Coulomb| / a_Coulomb",
        &series,
    );
}

fn chart_timestep(ctx: &mut Ctx) {
    println!("[1] time step on the sliding block (35 deg, mu 0.5)");
    let steps: &[f64] = if ctx.quick { &[24.0, 100.0, 400.0] } else { &[24.0, 50.0, 100.0, 200.0, 500.0, 1000.0] };
    let settings =
        steps.iter().map(|hz| (format!("1/{hz}"), format!("{:e}", 1.0 / hz), WorldSettings::default(), 1.0 / hz));
    let sweep = SlideSweep {
        file: "timestep",
        knob: "dt",
        title: "Time step: sliding block 35 deg, mu 0.5",
        theta: 35f64.to_radians(),
        settings: settings.collect(),
    };
    slide_sweep(ctx, sweep);
}

// ----------------------------------------------------------------------------------------
// 2. Friction isotropy

fn chart_isotropy(ctx: &mut Ctx) {
    println!("[2] friction isotropy: acceleration against azimuth");
    let theta = 35f64.to_radians();
    let mu = 0.5;
    let expect = coulomb(theta, mu);
    let n_az = if ctx.quick { 8 } else { 16 };
    let mut rows = vec![];
    let mut line = vec![];
    let mut polar = vec![];
    for cone in [ConeKind::Polar, ConeKind::Pyramid(4), ConeKind::Pyramid(8)] {
        let mut pts = vec![];
        let mut ring = vec![];
        let mut cost = 0.0;
        for k in 0..n_az {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / n_az as f64;
            let r = run_slide(&Slide {
                settings: WorldSettings { friction_cone: cone, ..Default::default() },
                contact: ContactParams { friction: mu, ..Default::default() },
                theta,
                phi,
                dt: 0.01,
                duration: 0.4,
            });
            cost += r.cost / n_az as f64;
            rows.push(format!(
                "{},{:.3},{:.6e},{:.6e},{:.6e},{}",
                cone_name(cone),
                phi.to_degrees(),
                r.accel,
                (r.accel - expect) / expect,
                r.cost,
                r.failed
            ));
            pts.push((phi.to_degrees(), r.accel));
            ring.push((r.accel * phi.cos(), r.accel * phi.sin()));
        }
        let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.1), h.max(p.1)));
        ctx.note(format!(
            "{:9} a in [{lo:.4}, {hi:.4}] (Coulomb {expect:.4}); spread {:.2}% of a_Coulomb; cost {cost:.3} s/s",
            cone_name(cone),
            100.0 * (hi - lo) / expect
        ));
        ring.push(ring[0]);
        line.push(Series::new(cone_name(cone), pts, vec![]));
        polar.push(Series::new(cone_name(cone), ring, vec![]));
    }
    line.push(Series::reference(
        "Coulomb g(sin - mu cos)",
        vec![(0.0, expect), (360.0 * (n_az - 1) as f64 / n_az as f64, expect)],
    ));
    let circle: Vec<(f64, f64)> = (0..=96)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 96.0;
            (expect * a.cos(), expect * a.sin())
        })
        .collect();
    polar.push(Series::reference("Coulomb", circle));
    ctx.write_csv("isotropy.csv", "cone,azimuth_deg,accel,rel_error,wall_per_sim_second,failed", &rows);
    linear(
        &ctx.out.join("isotropy.svg"),
        (760, 520),
        "Friction isotropy: slide acceleration vs slope azimuth (35 deg, mu 0.5)",
        "azimuth of the downhill direction (deg)",
        "downhill acceleration (m/s^2)",
        &line,
    );
    linear(
        &ctx.out.join("isotropy_polar.svg"),
        (640, 640),
        "Friction isotropy (polar): acceleration vector by azimuth",
        "a_x (m/s^2)",
        "a_z (m/s^2)",
        &polar,
    );
}

// ----------------------------------------------------------------------------------------
// 3. friction_iterations near the stick/slip threshold

fn chart_friction_iterations(ctx: &mut Ctx) {
    println!("[3] friction_iterations near the stick/slip threshold (27 deg, mu 0.5)");
    let settings = [1u32, 2, 4, 8].iter().map(|&fi| {
        (format!("{fi}"), format!("{fi}"), WorldSettings { friction_iterations: fi, ..Default::default() }, 0.01)
    });
    let sweep = SlideSweep {
        file: "friction_iterations",
        knob: "friction_iterations",
        title: "friction_iterations (labels) near stick/slip: 27 deg, mu 0.5, dt 0.01",
        theta: 27f64.to_radians(),
        settings: settings.collect(),
    };
    slide_sweep(ctx, sweep);
}

// ----------------------------------------------------------------------------------------
// 4. Newton / KKT tolerance

fn chart_tolerance(ctx: &mut Ctx) {
    println!("[4] Newton/KKT tolerance on the sliding block (35 deg, mu 0.5)");
    let tols: &[f64] = if ctx.quick { &[1e-3, 1e-5, 1e-8] } else { &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] };
    let settings = tols
        .iter()
        .map(|&t| (format!("{t:e}"), format!("{t:e}"), WorldSettings { tolerance: t, ..Default::default() }, 0.01));
    let sweep = SlideSweep {
        file: "tolerance",
        knob: "tolerance",
        title: "Newton/KKT tolerance (labels): sliding block 35 deg, mu 0.5, dt 0.01",
        theta: 35f64.to_radians(),
        settings: settings.collect(),
    };
    slide_sweep(ctx, sweep);
}

// ----------------------------------------------------------------------------------------
// 5. Kernel radius multiplier and kernel tolerance: phi accuracy vs query cost

/// Deterministic query points near the sphere: directions from a Fibonacci lattice,
/// signed distances spread over [-band, band].
fn sphere_queries(center: Vec3, r: f64, band: f64, n: usize) -> Vec<(Vec3, f64)> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let rad = (1.0 - y * y).sqrt();
            let a = golden * i as f64;
            let dir = Vec3::new(rad * a.cos(), y, rad * a.sin());
            let d = band * (2.0 * ((i * 7919) % n) as f64 / (n - 1) as f64 - 1.0);
            (center + dir * (r + d), d)
        })
        .collect()
}

/// Accuracy of phi and of its gradient against the sphere, and query throughput (best of 3
/// timed passes, the machine being shared).
struct PhiStats {
    max_err: f64,
    rms_err: f64,
    /// Largest angle (deg) between grad phi and the true outward normal.
    max_normal_deg: f64,
    qps: f64,
}

fn phi_accuracy(surface: &ContactSurface, center: Vec3, queries: &[(Vec3, f64)]) -> PhiStats {
    let mut max_err: f64 = 0.0;
    let mut sq = 0.0;
    let mut max_ang: f64 = 0.0;
    for (q, d) in queries {
        let (phi, g) = surface.potential_gradient(q);
        let e = (phi - d).abs();
        max_err = max_err.max(e);
        sq += e * e;
        let n = (q - center).normalize();
        let c = (g.dot(&n) / g.norm().max(1e-300)).clamp(-1.0, 1.0);
        max_ang = max_ang.max(c.acos().to_degrees());
    }
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        let mut sink = 0.0;
        for (q, _) in queries {
            let (phi, g) = surface.potential_gradient(q);
            sink += phi + g.x;
        }
        std::hint::black_box(sink);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    PhiStats {
        max_err,
        rms_err: (sq / queries.len() as f64).sqrt(),
        max_normal_deg: max_ang,
        qps: queries.len() as f64 / best,
    }
}

fn chart_kernel(ctx: &mut Ctx) {
    println!("[5] kernel radius multiplier and kernel tolerance: phi accuracy vs query cost");
    let center = Vec3::zeros();
    let r = 0.5;
    let (sp, st) = icosphere(center, r, 3);
    // band: +-5% of the radius (2.5 cm), about 0.35 of the default kernel radius (0.071 m)
    let band = 0.05 * r;
    let nq = if ctx.quick { 20_000 } else { 200_000 };
    let queries = sphere_queries(center, r, band, nq);
    let mut rows = vec![];
    let mults: &[f64] = &[1.0, 1.25, 1.5, 1.75, 2.0];
    let tols: &[f64] = &[1e-5, 1e-4, 1e-3, 1e-2];
    let mut run = |label: &str, p: ContactParams, knob: String, rows: &mut Vec<String>| -> ((f64, f64), (f64, f64)) {
        let s = ContactSurface::new(&sp, &st, &p);
        let a = phi_accuracy(&s, center, &queries);
        rows.push(format!(
            "{label},{},{:e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
            p.radius_multiplier,
            p.kernel_tolerance,
            a.max_err,
            a.rms_err,
            a.max_normal_deg,
            a.qps,
            1e6 / a.qps
        ));
        ctx.note(format!(
            "{label:26} {knob:10} rms|phi-d| = {:.3e} m, max {:.3e} m, max normal error {:.3} deg, {:.2} us/query",
            a.rms_err,
            a.max_err,
            a.max_normal_deg,
            1e6 / a.qps
        ));
        ((1e6 / a.qps, a.rms_err), (1e6 / a.qps, a.max_normal_deg))
    };
    let mut phi_series = vec![];
    let mut normal_series = vec![];
    let mut sweep = |name: &str, params: Vec<(ContactParams, String)>, rows: &mut Vec<String>| {
        let mut pp = vec![];
        let mut nn = vec![];
        let mut labels = vec![];
        for (p, l) in params {
            let (a, b) = run(&name.replace(", ", ":"), p, l.clone(), rows);
            pp.push(a);
            nn.push(b);
            labels.push(l);
        }
        phi_series.push(Series::new(name, pp, labels.clone()));
        normal_series.push(Series::new(name, nn, labels));
    };
    sweep(
        "smooth, radius multiplier (tol 1e-3)",
        mults
            .iter()
            .map(|&m| (ContactParams { radius_multiplier: m, ..Default::default() }, format!("x{m}")))
            .collect(),
        &mut rows,
    );
    sweep(
        "smooth, kernel tolerance (mult 1.5)",
        tols.iter().map(|&t| (ContactParams { kernel_tolerance: t, ..Default::default() }, format!("{t:e}"))).collect(),
        &mut rows,
    );
    sweep(
        "polygonal (signed distance to the mesh)",
        vec![(ContactParams { surface: SurfaceModel::Polygonal, ..Default::default() }, "".into())],
        &mut rows,
    );
    ctx.write_csv(
        "kernel.csv",
        "sweep,radius_multiplier,kernel_tolerance,max_abs_phi_error_m,rms_phi_error_m,max_normal_error_deg,queries_per_second,us_per_query",
        &rows,
    );
    loglog(
        &ctx.out.join("kernel.svg"),
        "phi near an icosphere (r 0.5 m, 1280 tris, |d| <= 2.5 cm) vs query cost",
        "microseconds per phi + gradient query",
        "rms |phi - true signed distance| (m)",
        &phi_series,
    );
    loglog(
        &ctx.out.join("kernel_normal.svg"),
        "grad phi vs the sphere's normal (same queries) vs query cost",
        "microseconds per phi + gradient query",
        "max angle between grad phi and the true normal (deg)",
        &normal_series,
    );
}

// ----------------------------------------------------------------------------------------
// 6. Mesh resolution on a curved surface

fn chart_resolution(ctx: &mut Ctx) {
    println!("[6] mesh resolution: a block sliding over a large kinematic icosphere");
    // Sphere of radius 1 m with its top at y = 0; block (edge 0.1 m) 1 mm above the top,
    // gravity tilted 20 deg toward +x, mu 0.2; 0.6 s at dt 0.01.
    let big_r = 1.0;
    let center = Vec3::new(0.0, -big_r, 0.0);
    let theta = 20f64.to_radians();
    let mu = 0.2;
    let dt = 0.01;
    let n = 60;
    let subdivs: &[usize] = if ctx.quick { &[2, 3, 4] } else { &[2, 3, 4, 5] };
    let mut rows = vec![];
    let mut pos_series = vec![];
    let mut vel_series = vec![];
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        let mut pp = vec![];
        let mut vv = vec![];
        let mut labels = vec![];
        for &s in subdivs {
            let mut w = World::new(WorldSettings {
                gravity: tilted_gravity(theta, 0.0),
                thread_count: THREADS,
                ..Default::default()
            })
            .unwrap();
            let (sp, st) = icosphere(center, big_r, s);
            let tris = st.len();
            let dome = w.add_kinematic_mesh(sp, st).unwrap();
            let (p, t) = box_tets(Vec3::new(-0.05, 0.001, -0.05), Vec3::new(0.05, 0.101, 0.05), [3, 3, 3]);
            let block = w.add_solid(&SolidParams::default(), p, t).unwrap();
            w.add_contact(dome, block, &ContactParams { friction: mu, surface, ..Default::default() }).unwrap();
            let mut wall = 0.0;
            let mut failed = false;
            for _ in 0..n {
                let t0 = Instant::now();
                let r = w.step(dt);
                wall += t0.elapsed().as_secs_f64();
                if r.is_err() {
                    failed = true;
                    break;
                }
            }
            let x = mean_position(&w, block);
            let v = mean_velocity(&w, block);
            // arc angle of the centre of mass about the sphere centre, from the top
            let rel = x - center;
            let angle = rel.x.atan2(rel.y);
            let cost = wall / (n as f64 * dt);
            rows.push(format!(
                "{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                surface_name(surface),
                s,
                tris,
                x.x,
                x.y,
                x.z,
                angle.to_degrees(),
                v.norm(),
                v.x,
                cost,
                failed
            ));
            ctx.note(format!(
                "{:9} {tris:6} tris: x = {:.4} m, arc angle {:.3} deg, |v| = {:.4} m/s, cost {cost:.3} s/s{}",
                surface_name(surface),
                x.x,
                angle.to_degrees(),
                v.norm(),
                if failed { " (FAILED)" } else { "" }
            ));
            pp.push((tris as f64, x.x));
            vv.push((tris as f64, v.norm()));
            labels.push(format!("{tris}"));
        }
        pos_series.push(Series::new(surface_name(surface), pp, labels.clone()));
        vel_series.push(Series::new(surface_name(surface), vv, labels));
    }
    ctx.write_csv(
        "resolution.csv",
        "surface,subdivisions,triangles,com_x,com_y,com_z,arc_angle_deg,speed,vx,wall_per_sim_second,failed",
        &rows,
    );
    logx(
        &ctx.out.join("resolution_position.svg"),
        "Block over an icosphere (R 1 m), 0.6 s: final position vs tessellation",
        "triangles in the sphere",
        "final centre-of-mass x (m)",
        &pos_series,
    );
    logx(
        &ctx.out.join("resolution_velocity.svg"),
        "Block over an icosphere (R 1 m), 0.6 s: final speed vs tessellation",
        "triangles in the sphere",
        "final centre-of-mass speed (m/s)",
        &vel_series,
    );
}

fn main() {
    let mut quick = false;
    let mut out = PathBuf::from("out/charts");
    let mut only: Vec<String> = vec![];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--out" => out = PathBuf::from(args.next().expect("--out DIR")),
            "--only" => only.push(args.next().expect("--only NAME")),
            "-h" | "--help" => {
                println!("charts [--quick] [--out DIR] [--only timestep|isotropy|friction_iterations|tolerance|kernel|resolution]...");
                return;
            }
            other => panic!("unknown argument {other}"),
        }
    }
    std::fs::create_dir_all(&out).unwrap();
    let mut ctx = Ctx { out: out.clone(), quick, summary: String::new() };
    let start = Instant::now();
    let charts: [(&str, fn(&mut Ctx)); 6] = [
        ("timestep", chart_timestep),
        ("isotropy", chart_isotropy),
        ("friction_iterations", chart_friction_iterations),
        ("tolerance", chart_tolerance),
        ("kernel", chart_kernel),
        ("resolution", chart_resolution),
    ];
    for (name, f) in charts {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let t0 = Instant::now();
        ctx.summary.push_str(&format!("[{name}]\n"));
        f(&mut ctx);
        let line = format!("{name}: {:.1} s", t0.elapsed().as_secs_f64());
        println!("  ({line})");
        let _ = writeln!(ctx.summary, "({line})");
    }
    let total = start.elapsed().as_secs_f64();
    let _ = writeln!(ctx.summary, "total {total:.1} s{}", if quick { " (--quick)" } else { "" });
    std::fs::write(out.join("summary.txt"), &ctx.summary).unwrap();
    println!("wrote {} in {total:.1} s", out.display());
}
