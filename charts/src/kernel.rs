//! Kernel radius multiplier and kernel tolerance: phi accuracy vs query cost.

use std::time::Instant;

use smoothcontact::contact::{ContactParams, ContactSurface, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::icosphere;

use crate::plot::{loglog, Series};
use crate::Ctx;

// 5. Kernel radius multiplier and kernel tolerance: phi accuracy vs query cost

/// Deterministic query points near the sphere: directions from a Fibonacci lattice,
/// signed distances spread over [-band, band].
pub fn sphere_queries(center: Vec3, r: f64, band: f64, n: usize) -> Vec<(Vec3, f64)> {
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
pub struct PhiStats {
    pub max_err: f64,
    pub rms_err: f64,
    /// Largest angle (deg) between grad phi and the true outward normal.
    pub max_normal_deg: f64,
    pub qps: f64,
}

pub fn phi_accuracy(surface: &ContactSurface, center: Vec3, queries: &[(Vec3, f64)]) -> PhiStats {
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

pub fn chart_kernel(ctx: &mut Ctx) {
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
        let s = ContactSurface::new(&sp, &st, &p).expect("a valid sphere surface");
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
