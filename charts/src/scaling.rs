//! Scaling: step time against tet count (1k to 100k) and against contact count, with the
//! fitted exponents, and heap bytes per tet.
//!
//! Tets: a soft cube (edge 0.1 m, n^3 cells x 6 tets) clamped by animated bottom vertices
//! and sagging under gravity, the scene of `benches/step.rs`. Contacts: slabs of n x 1 x n
//! cells resting on a rough slope (20 deg, mu 0.5: they stick), one contact per bottom
//! vertex, the scene of `benches/contact.rs`. Both on 2 threads (the machine's cores); the
//! first step (symbolic analysis, settling) is not timed.

use std::time::Instant;

use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{SolidParams, World, WorldSettings};

use crate::memory;
use crate::plot::{loglog, logx, Series};
use crate::{tilted_gravity, Ctx};

const SCALING_THREADS: usize = 2;

/// Least-squares slope of log y against log x: the exponent p of y ~ x^p.
fn fitted_exponent(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    crate::slide::slope(&logs)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Median wall time of `steps` steps after `warmup` untimed ones, with the mean Newton
/// iterations of the timed steps; `None` if a step fails.
fn time_steps(w: &mut World, warmup: usize, steps: usize) -> Option<(f64, f64, f64)> {
    for _ in 0..warmup {
        w.step(0.01).ok()?;
    }
    let mut times = vec![];
    let mut friction = vec![];
    let mut iterations = 0.0;
    for _ in 0..steps {
        let t0 = Instant::now();
        w.step(0.01).ok()?;
        times.push(t0.elapsed().as_secs_f64());
        friction.push(w.step_stats().friction_seconds);
        iterations += w.step_stats().newton_iterations as f64 / steps as f64;
    }
    Some((median(times), median(friction), iterations))
}

pub fn chart_scaling(ctx: &mut Ctx) {
    println!("[7] scaling: step time vs tets and vs contacts; memory per tet");
    scaling_tets(ctx);
    scaling_contacts(ctx);
}

fn scaling_tets(ctx: &mut Ctx) {
    let cells: &[usize] = if ctx.quick { &[6, 9, 12] } else { &[6, 9, 12, 16, 20, 26] };
    let mut rows = vec![];
    let (mut step_pts, mut iter_pts, mut labels) = (vec![], vec![], vec![]);
    let (mut held_pts, mut factor_pts, mut peak_pts) = (vec![], vec![], vec![]);
    // One-time allocations (thread pools, statics) land in a throwaway world first.
    let mut warm = World::new(WorldSettings { thread_count: SCALING_THREADS, ..Default::default() }).unwrap();
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [2, 2, 2]);
    warm.add_solid(&SolidParams::default(), p, t).unwrap();
    warm.step(0.01).unwrap();
    drop(warm);
    for &n in cells {
        // a dropped world's worker threads free their memory as they exit: let them
        std::thread::sleep(std::time::Duration::from_millis(200));
        let before = memory::reset_peak();
        let mut w = World::new(WorldSettings { thread_count: SCALING_THREADS, ..Default::default() }).unwrap();
        let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [n, n, n]);
        let tets = t.len();
        let id = w.add_solid(&SolidParams::default(), p.clone(), t).unwrap();
        let bottom: Vec<u32> = (0..p.len() as u32).filter(|&i| p[i as usize].y == 0.0).collect();
        w.set_animated_vertices(id, &bottom).unwrap();
        drop(p);
        w.step(0.01).unwrap();
        // held between steps: the world and its step cache; the factor counted apart
        let held = (memory::live() - before) as f64;
        let factor = w.factor_bytes() as f64;
        let peak = (memory::peak() - before) as f64;
        let timed = if tets > 50_000 { 2 } else { 3 };
        let Some((step, _, iterations)) = time_steps(&mut w, 0, timed) else {
            ctx.note(format!("{tets} tets: a step FAILED"));
            continue;
        };
        let per_iteration = step / iterations.max(1.0);
        let t = tets as f64;
        rows.push(format!(
            "{tets},{:.6e},{iterations:.2},{:.6e},{:.1},{:.1},{:.1}",
            step,
            per_iteration,
            (held - factor) / t,
            factor / t,
            peak / t
        ));
        ctx.note(format!(
            "{tets:6} tets: step {:.4} s ({iterations:.1} Newton iterations, {:.4} s each); heap {:.0} B/tet besides the factor, factor {:.0} B/tet, peak during the first step {:.0} B/tet",
            step,
            per_iteration,
            (held - factor) / t,
            factor / t,
            peak / t
        ));
        step_pts.push((t, step));
        iter_pts.push((t, per_iteration));
        held_pts.push((t, (held - factor) / t));
        factor_pts.push((t, factor / t));
        peak_pts.push((t, peak / t));
        labels.push(format!("{tets}"));
    }
    let (ps, pi) = (fitted_exponent(&step_pts), fitted_exponent(&iter_pts));
    ctx.note(format!("fitted exponent: step time ~ tets^{ps:.2}, time per Newton iteration ~ tets^{pi:.2}"));
    // held bytes = fixed + per_tet x tets, least squares: the slope is the marginal cost
    let totals: Vec<(f64, f64)> = held_pts.iter().map(|&(t, b)| (t, b * t)).collect();
    let per_tet = crate::slide::slope(&totals);
    let n = totals.len() as f64;
    let fixed = totals.iter().map(|p| p.1 - per_tet * p.0).sum::<f64>() / n;
    ctx.note(format!("heap besides the factor, fitted: {:.1} MB fixed per world + {per_tet:.0} B/tet", fixed / 1e6));
    ctx.write_csv(
        "scaling_tets.csv",
        "tets,step_seconds,newton_iterations,seconds_per_iteration,heap_bytes_per_tet_besides_factor,factor_bytes_per_tet,peak_bytes_per_tet",
        &rows,
    );
    loglog(
        &ctx.out.join("scaling_tets.svg"),
        "Step time vs tets: clamped soft cube sagging, 2 threads (median)",
        "tets",
        "wall seconds",
        &[
            Series::new(format!("one step (fit: tets^{ps:.2})"), step_pts, labels.clone()),
            Series::new(format!("per Newton iteration (fit: tets^{pi:.2})"), iter_pts, vec![]),
        ],
    );
    logx(
        &ctx.out.join("scaling_memory.svg"),
        "Heap bytes per tet (clamped cube, after one step)",
        "tets",
        "bytes per tet",
        &[
            Series::new("world + step cache, besides the factor", held_pts, labels),
            Series::new("numeric Cholesky factor", factor_pts, vec![]),
            Series::new("peak during the first step (all)", peak_pts, vec![]),
        ],
    );
}

fn scaling_contacts(ctx: &mut Ctx) {
    let sides: &[usize] = if ctx.quick { &[8, 16, 32] } else { &[8, 16, 32, 64, 100] };
    let mut rows = vec![];
    let (mut step_pts, mut friction_pts, mut labels) = (vec![], vec![], vec![]);
    for &n in sides {
        let mut w = World::new(WorldSettings {
            thread_count: SCALING_THREADS,
            gravity: tilted_gravity(20f64.to_radians(), 0.0),
            ..Default::default()
        })
        .unwrap();
        let side = 0.01 * n as f64;
        let (p, t) = box_tets(Vec3::zeros(), Vec3::new(side, 0.01, side), [n, 1, n]);
        let tets = t.len();
        let slab = w.add_solid(&SolidParams::default(), p, t).unwrap();
        let (gp, gt) = ground_grid(0.0, 0.0, side, 0.0, 16);
        let ground = w.add_kinematic_mesh(gp, gt).unwrap();
        w.add_contact(ground, slab, &ContactParams { friction: 0.5, ..Default::default() }).unwrap();
        let Some((step, friction, iterations)) = time_steps(&mut w, 5, 3) else {
            ctx.note(format!("slab {n}x{n}: a step FAILED"));
            continue;
        };
        let contacts = ((n + 1) * (n + 1)) as f64;
        let active = w.step_stats().active_contacts;
        rows.push(format!("{n},{tets},{contacts},{active},{step:.6e},{friction:.6e},{iterations:.2}"));
        ctx.note(format!(
            "slab {n:3}x{n:<3} ({tets:5} tets, {contacts:5} contact points, {active} active): step {step:.4} s, friction stage {friction:.4} s ({:.0}%), {iterations:.1} Newton iterations",
            100.0 * friction / step
        ));
        step_pts.push((contacts, step));
        friction_pts.push((contacts, friction));
        labels.push(format!("{n}x{n}"));
    }
    let (ps, pf) = (fitted_exponent(&step_pts), fitted_exponent(&friction_pts));
    ctx.note(format!("fitted exponent: step time ~ contacts^{ps:.2}, friction stage ~ contacts^{pf:.2}"));
    ctx.write_csv(
        "scaling_contacts.csv",
        "cells_per_side,tets,contact_points,active_contacts,step_seconds,friction_seconds,newton_iterations",
        &rows,
    );
    loglog(
        &ctx.out.join("scaling_contacts.svg"),
        "Step time vs contacts: slabs sticking on a 20 deg slope, mu 0.5, 2 threads",
        "contact points (bottom vertices)",
        "wall seconds (median of 3 steps)",
        &[
            Series::new(format!("one step (fit: contacts^{ps:.2})"), step_pts, labels),
            Series::new(format!("friction stage (fit: contacts^{pf:.2})"), friction_pts, vec![]),
        ],
    );
}
