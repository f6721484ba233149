//! The sliding block on a slope (known answer a = g (sin t - mu cos t)) and the charts
//! that sweep one knob over it: time step, friction isotropy, friction_iterations, tolerance.

use std::time::Instant;

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::friction::ConeKind;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{SolidParams, World, WorldSettings};

use crate::plot::{floor, linear, loglog, Series};
use crate::{mean_position, mean_velocity, surface_name, tilted_gravity, Ctx, G, THREADS};

pub fn coulomb(theta: f64, mu: f64) -> f64 {
    G * (theta.sin() - mu * theta.cos())
}

pub fn cone_name(c: ConeKind) -> String {
    match c {
        ConeKind::Polar => "polar".into(),
        ConeKind::Pyramid(k) => format!("pyramid{k}"),
    }
}

/// One sliding-block run on the ground plane.
pub struct Slide {
    pub settings: WorldSettings,
    pub contact: ContactParams,
    pub theta: f64,
    pub phi: f64,
    pub dt: f64,
    pub duration: f64,
}

pub struct SlideResult {
    /// Downhill acceleration measured over the second half of the run (m/s^2).
    pub accel: f64,
    /// Downhill centre-of-mass velocity at the start of the second half (m/s).
    pub v_mid: f64,
    /// Downhill displacement of the centre of mass over the second half (m).
    pub travel: f64,
    /// Steps in the second half.
    pub steps: usize,
    /// Downhill displacement of the centre of mass from release to the end (m).
    pub total_travel: f64,
    /// Wall seconds per simulated second.
    pub cost: f64,
    /// Steps that failed (the run stops at the first).
    pub failed: bool,
}

pub fn run_slide(s: &Slide) -> SlideResult {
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
    let release = mean_position(&w, block);
    let (mut start, mut v_mid) = (release, 0.0);
    for k in 1..=n {
        let t0 = Instant::now();
        let r = w.step(s.dt);
        wall += t0.elapsed().as_secs_f64();
        if r.is_err() {
            failed = true;
            break;
        }
        if k == mid {
            start = mean_position(&w, block);
            v_mid = mean_velocity(&w, block).dot(&downhill);
        }
        if k >= mid {
            samples.push((k as f64 * s.dt, mean_velocity(&w, block).dot(&downhill)));
        }
    }
    let accel = slope(&samples);
    let end = mean_position(&w, block);
    let travel = (end - start).dot(&downhill);
    let total_travel = (end - release).dot(&downhill);
    SlideResult { accel, v_mid, travel, steps: n - mid, total_travel, cost: wall / (n as f64 * s.dt), failed }
}

pub fn slope(s: &[(f64, f64)]) -> f64 {
    if s.len() < 2 {
        return f64::NAN;
    }
    let n = s.len() as f64;
    let (mt, mv) = (s.iter().map(|p| p.0).sum::<f64>() / n, s.iter().map(|p| p.1).sum::<f64>() / n);
    let num: f64 = s.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum();
    let den: f64 = s.iter().map(|p| (p.0 - mt) * (p.0 - mt)).sum();
    num / den
}

/// What a sliding-block sweep compares with its known answer.
#[derive(Clone, Copy)]
pub enum Measure {
    /// The acceleration fitted over the second half of the run vs `a = g (sin - mu cos)`.
    Accel,
    /// The distance slid over the second half (time `T`, after the block has settled from
    /// its release) vs constant-acceleration kinematics from the velocity `v0` it has at the
    /// start of that half, `v0 T + a T^2 / 2`: the whole error, time discretisation included.
    Travel,
}

impl Measure {
    /// (measured, expected) for a run.
    fn compare(self, r: &SlideResult, a: f64, dt: f64) -> (f64, f64) {
        let n = r.steps as f64;
        match self {
            Measure::Accel => (r.accel, a),
            Measure::Travel => (r.travel, r.v_mid * n * dt + 0.5 * a * (n * dt).powi(2)),
        }
    }
    fn quantity(self) -> &'static str {
        match self {
            Measure::Accel => "fitted acceleration (m/s^2)",
            Measure::Travel => "distance over the second half (m)",
        }
    }
    fn axis(self) -> &'static str {
        match self {
            Measure::Accel => "|a - a_Coulomb| / a_Coulomb",
            Measure::Travel => "relative error of the distance vs v0 T + a T^2/2",
        }
    }
}

// 1. Time step

/// One knob of a sliding-block run swept for both surface models: each setting's
/// (label, CSV value, world settings, time step), the relative error of `measure` and the
/// wall cost, as CSV rows, notes and a log-log chart `<file>.csv` / `<file>.svg`.
pub struct SlideSweep<'a> {
    pub file: &'a str,
    pub knob: &'a str,
    pub title: &'a str,
    pub theta: f64,
    pub duration: f64,
    pub measure: Measure,
    pub settings: Vec<(String, String, WorldSettings, f64)>,
}

pub fn slide_sweep(ctx: &mut Ctx, sweep: SlideSweep) {
    let mu = 0.5;
    let a = coulomb(sweep.theta, mu);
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
                duration: sweep.duration,
            });
            let (got, expect) = sweep.measure.compare(&r, a, *dt);
            let err = (got - expect).abs() / expect;
            rows.push(format!(
                "{},{value},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                surface_name(surface),
                r.accel,
                r.travel,
                err,
                r.cost,
                r.failed
            ));
            ctx.note(format!(
                "{:9} {}={label:<6} a={:.5} (Coulomb {a:.5}); {} {got:.6} (expected {expect:.6}) err={err:.2e} cost={:.3} s/s",
                surface_name(surface),
                sweep.knob,
                r.accel,
                sweep.measure.quantity(),
                r.cost
            ));
            pts.push((r.cost, floor(err)));
            labels.push(label.clone());
        }
        series.push(Series::new(surface_name(surface), pts, labels));
    }
    let header = format!("surface,{},accel,distance,rel_error,wall_per_sim_second,failed", sweep.knob);
    ctx.write_csv(&format!("{}.csv", sweep.file), &header, &rows);
    loglog(
        &ctx.out.join(format!("{}.svg", sweep.file)),
        sweep.title,
        "wall seconds per simulated second",
        sweep.measure.axis(),
        &series,
    );
}

pub fn chart_timestep(ctx: &mut Ctx) {
    println!("[1] time step on the sliding block (35 deg, mu 0.5)");
    let steps: &[f64] = if ctx.quick { &[24.0, 100.0, 400.0] } else { &[24.0, 50.0, 100.0, 200.0, 500.0, 1000.0] };
    let settings =
        steps.iter().map(|hz| (format!("1/{hz}"), format!("{:e}", 1.0 / hz), WorldSettings::default(), 1.0 / hz));
    let sweep = SlideSweep {
        file: "timestep",
        knob: "dt",
        title: "Time step: sliding block 35 deg, mu 0.5",
        theta: 35f64.to_radians(),
        duration: 1.0,
        measure: Measure::Travel,
        settings: settings.collect(),
    };
    slide_sweep(ctx, sweep);
}

// ----------------------------------------------------------------------------------------
// 2. Friction isotropy

pub fn chart_isotropy(ctx: &mut Ctx) {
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

/// The forwarded scheme against fully coupled friction: a block released at rest on slopes
/// just below (26 deg, sticks) and just above (27 deg, slides) the stick/slip threshold
/// atan(0.5) = 26.57 deg. The release is where the friction of a step and its normal load
/// change most (the soft block settles while it starts to shear), so that is where the
/// rounds matter. Error: the distance slid from release over the run against the same run
/// with 16 rounds (the reference: more rounds change it by < 1e-6 m).
pub fn chart_friction_iterations(ctx: &mut Ctx) {
    println!("[3] friction_iterations near the stick/slip threshold (26 and 27 deg, mu 0.5)");
    let mu = 0.5;
    let duration = if ctx.quick { 0.4 } else { 0.6 };
    let rounds: &[u32] = if ctx.quick { &[1, 2, 4] } else { &[1, 2, 3, 4, 8] };
    let reference_rounds = 16;
    let mut rows = vec![];
    let mut series = vec![];
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        for degrees in [26.0f64, 27.0] {
            let run = |fi: u32| {
                run_slide(&Slide {
                    settings: WorldSettings { friction_iterations: fi, ..Default::default() },
                    contact: ContactParams { friction: mu, surface, ..Default::default() },
                    theta: degrees.to_radians(),
                    phi: 0.0,
                    dt: 0.01,
                    duration,
                })
            };
            let reference = run(reference_rounds);
            let mut pts = vec![];
            let mut labels = vec![];
            for &fi in rounds {
                let r = run(fi);
                let err = (r.total_travel - reference.total_travel).abs() / reference.total_travel.abs();
                rows.push(format!(
                    "{},{degrees},{fi},{:.9e},{:.9e},{:.6e},{:.6e},{}",
                    surface_name(surface),
                    r.total_travel,
                    reference.total_travel,
                    err,
                    r.cost,
                    r.failed
                ));
                ctx.note(format!(
                    "{:9} {degrees} deg friction_iterations={fi}: slid {:.6} m (16 rounds: {:.6} m) err={err:.2e} cost={:.3} s/s",
                    surface_name(surface),
                    r.total_travel,
                    reference.total_travel,
                    r.cost
                ));
                pts.push((r.cost, floor(err)));
                labels.push(format!("{fi}"));
            }
            series.push(Series::new(format!("{} {degrees} deg", surface_name(surface)), pts, labels));
        }
    }
    ctx.write_csv(
        "friction_iterations.csv",
        "surface,slope_deg,friction_iterations,distance,distance_16_rounds,rel_error,wall_per_sim_second,failed",
        &rows,
    );
    loglog(
        &ctx.out.join("friction_iterations.svg"),
        "friction_iterations (labels): block released on 26 / 27 deg slopes, mu 0.5, dt 0.01",
        "wall seconds per simulated second",
        "|distance - distance with 16 rounds| / distance with 16 rounds",
        &series,
    );
}

// ----------------------------------------------------------------------------------------
// 4. Newton / KKT tolerance

pub fn chart_tolerance(ctx: &mut Ctx) {
    println!("[4] Newton/KKT tolerance on the sliding block (35 deg, mu 0.5)");
    let tols: &[f64] =
        if ctx.quick { &[1e-3, 1e-5, 1e-8] } else { &[1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] };
    let settings = tols
        .iter()
        .map(|&t| (format!("{t:e}"), format!("{t:e}"), WorldSettings { tolerance: t, ..Default::default() }, 0.01));
    let sweep = SlideSweep {
        file: "tolerance",
        knob: "tolerance",
        title: "Newton/KKT tolerance (labels): sliding block 35 deg, mu 0.5, dt 0.01",
        theta: 35f64.to_radians(),
        duration: if ctx.quick { 0.4 } else { 0.6 },
        measure: Measure::Accel,
        settings: settings.collect(),
    };
    slide_sweep(ctx, sweep);
}
