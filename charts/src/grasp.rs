//! The grasp (the demo's scene, `smoothcontact::scenes::grasp`): the glass's height and the
//! fingertip's height against time, for the firm (mu 1) and the slippery (mu 0.01) grasp.

use smoothcontact::scenes::grasp::{Grasp, SQUEEZE_STEPS, STEPS};

use crate::plot::{linear, Series};
use crate::{Ctx, THREADS};

/// Below this height (m) the falling glass leaves the chart (it falls 3.7 m in the run: on
/// the same axis the firm grasp's 10 cm would be a flat line).
const CHART_FLOOR: f64 = -0.12;

pub fn chart_grasp(ctx: &mut Ctx) {
    println!("[grasp] glass and fingertip heights against time, mu 1 and mu 0.01");
    let mut rows = vec![];
    let mut series = vec![];
    for mu in [1.0, 0.01] {
        let mut g = Grasp::new(mu, THREADS).unwrap();
        let (mut glass, mut tip) = (vec![(0.0, g.glass_height().unwrap())], vec![(0.0, g.fingertip_height().unwrap())]);
        let mut wall = 0.0;
        let mut lift_start = (0.0, 0.0);
        let mut off_chart = None;
        for _ in 0..STEPS {
            g.step().unwrap_or_else(|e| panic!("grasp mu {mu} step {}: {}", g.steps() + 1, e.message()));
            wall += g.world.step_stats().seconds;
            let (t, h, f) = (g.time(), g.glass_height().unwrap(), g.fingertip_height().unwrap());
            if g.steps() == SQUEEZE_STEPS {
                lift_start = (h, f);
            }
            rows.push(format!("{mu},{t:.4},{h:.9},{f:.9},{:.9e}", f - h));
            tip.push((t, f));
            if h >= CHART_FLOOR {
                glass.push((t, h));
            } else if off_chart.is_none() {
                off_chart = Some(t);
            }
        }
        let (h, f) = (g.glass_height().unwrap(), g.fingertip_height().unwrap());
        let slip = (f - lift_start.1) - (h - lift_start.0);
        ctx.note(format!(
            "mu {mu}: glass at {h:.5} m, fingertip face at {f:.5} m at t = {:.2} s; slip over the lift and hold {slip:.3e} m; \
             {:.1} ms per step",
            g.time(),
            1e3 * wall / STEPS as f64
        ));
        let glass_name = match off_chart {
            Some(t) => format!("glass, mu {mu} (below {CHART_FLOOR} m from t = {t:.2} s, {h:.2} m at the end)"),
            None => format!("glass, mu {mu}"),
        };
        series.push(Series::new(glass_name, glass, vec![]));
        series.push(Series::new(format!("fingertip face, mu {mu}"), tip, vec![]));
    }
    ctx.write_csv("grasp.csv", "mu,time,glass_height,fingertip_height,fingertip_minus_glass", &rows);
    linear(
        &ctx.out.join("grasp.svg"),
        (760, 520),
        "The grasp: squeeze 0.2 s, lift 10 cm in 0.5 s, hold 0.1 s",
        "time (s)",
        "height (m): glass centre, fingertip contact face",
        &series,
    );
}
