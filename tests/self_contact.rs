//! Self-contact and sheets with two sides (docs/API.md "Self-contact, sheets with two
//! sides, and contact groups"): the scenes of tests/common/self_scenes.rs run step by step,
//! checking where the vertices actually are at every step with the predicates of
//! tests/common/geometry.rs (no pair of a cloth's triangles that share no vertex
//! intersects; no vertex of the rope is inside a tet it is not a corner of; the two cloths
//! never cross; the points under the pinned sheet never cross it).
//!
//! The pinned sheet and the rope pass; the two cloths pass too but take 20 minutes, so they
//! are ignored. The strip and the turntable are ignored known failures
//! (KI-SELF-CONTACT-FOLDS: where a sheet folds tighter than its contact points can see,
//! with the step where each fails in its ignore reason). Beside each is a test that shows the failure the checks
//! catch without self-contact, with the numbers measured when it was written (printed with
//! `--nocapture`, with the cost of a step). Those lower bounds are loose on purpose: the
//! runs are deterministic, but any change to the solver moves the exact counts.

mod common;
use common::geometry::{intersecting_pairs, intersecting_pairs_between, vertices_in_foreign_tets};
use common::self_scenes::*;
use smoothcontact::math::Vec3;
use smoothcontact::{BodyId, World};
use std::time::Instant;

/// Steps of every scene but the pinned sheet (2 s).
const STEPS: usize = 120;

/// Runs `steps` steps of [`DT`]: `before(world, step)` sets the step's animated targets,
/// `check(world, step)` looks at the result. A step that fails panics with its number and
/// message. Prints the mean wall time of a step, without the checks.
fn run(
    label: &str,
    world: &mut World,
    steps: usize,
    mut before: impl FnMut(&mut World, usize),
    mut check: impl FnMut(&World, usize),
) {
    let mut seconds = 0.0;
    for step in 0..steps {
        before(world, step);
        let start = Instant::now();
        world.step(DT).unwrap_or_else(|e| panic!("{label}: step {step}: {}", e.message()));
        seconds += start.elapsed().as_secs_f64();
        check(world, step);
    }
    let ms = 1e3 * seconds / steps as f64;
    eprintln!("SELF-CONTACT | {label} | {ms:.1} ms per step over {steps} steps");
}

fn no_animation(_: &mut World, _: usize) {}

/// The highest and lowest y of a body's vertices.
fn height_range(w: &World, id: BodyId) -> (f64, f64) {
    let p = w.positions(id).unwrap();
    p.iter().fold((f64::NEG_INFINITY, f64::INFINITY), |(hi, lo), q| (hi.max(q.y), lo.min(q.y)))
}

/// The first few pairs, for a message.
fn some<T: std::fmt::Debug>(pairs: &[T]) -> String {
    format!("{:?}{}", &pairs[..pairs.len().min(6)], if pairs.len() > 6 { " ..." } else { "" })
}

/// The worst step of a count: (count, step).
#[derive(Default, Debug)]
struct Worst {
    count: usize,
    step: usize,
}

impl Worst {
    fn see(&mut self, count: usize, step: usize) {
        if count > self.count {
            *self = Worst { count, step };
        }
    }
}

// ---- the strip ------------------------------------------------------------------------

/// 1e-5 m: the points keep off the ground to the step's length tolerance plus the smooth
/// surface's distance from the facets (the bound the other contact tests use).
const GROUND_TOLERANCE: f64 = 1e-5;

#[test]
#[ignore = "known failure: the folded strip's edges cross at step 24-25 (KI-SELF-CONTACT-FOLDS)"]
fn the_strip_piles_up_without_passing_through_itself() {
    let Strip { mut world, strip, triangles, .. } = strip(true).expect("a shell against itself");
    run("strip, self-contact", &mut world, STEPS, no_animation, |w, step| {
        let pairs = intersecting_pairs(w.positions(strip).unwrap(), &triangles);
        assert!(
            pairs.is_empty(),
            "step {step}: {} pairs of the strip's triangles intersect: {}",
            pairs.len(),
            some(&pairs)
        );
    });
    let (top, low) = height_range(&world, strip);
    assert!(top < 0.6, "the strip ends with its top at {top} m (should have piled up below 0.6 m)");
    assert!(low > -GROUND_TOLERANCE, "a strip vertex {low} m below the ground");
}

/// Measured: 1653 intersecting pairs of triangles at the worst step (32), the top at 0.05 m
/// at the end (fallen through itself into one crumpled layer); 57 ms per step.
#[test]
fn without_self_contact_the_strip_passes_through_itself() {
    let Strip { mut world, strip, triangles, .. } = strip(false).unwrap();
    let mut worst = Worst::default();
    run("strip, no self-contact", &mut world, STEPS, no_animation, |w, step| {
        worst.see(intersecting_pairs(w.positions(strip).unwrap(), &triangles).len(), step);
    });
    eprintln!(
        "SELF-CONTACT | strip, no self-contact | {} intersecting triangle pairs at step {}",
        worst.count, worst.step
    );
    assert!(worst.count >= 100, "the strip was expected to collapse through itself: {worst:?}");
}

// ---- the rope -------------------------------------------------------------------------

/// What the rope's checks find after a step.
struct RopeOverlaps {
    /// (vertex, tet) pairs of vertices inside tets they are not a corner of.
    inside: Vec<(u32, u32)>,
    /// Pairs of its boundary triangles that intersect (two bars of one tet across can cross
    /// like an X with no vertex inside the other: the surface test sees that).
    crossing: Vec<(u32, u32)>,
}

fn rope_overlaps(w: &World, rope: BodyId, tets: &[[u32; 4]]) -> RopeOverlaps {
    let p = w.positions(rope).unwrap();
    RopeOverlaps {
        inside: vertices_in_foreign_tets(p, tets),
        crossing: intersecting_pairs(p, w.surface_triangles(rope).unwrap()),
    }
}

#[test]
fn the_rope_coils_with_no_vertex_inside_its_own_tets() {
    let Rope { mut world, rope, tets, .. } = rope(true).expect("a solid against itself");
    run("rope, self-contact", &mut world, STEPS, no_animation, |w, step| {
        let RopeOverlaps { inside, crossing } = rope_overlaps(w, rope, &tets);
        assert!(inside.is_empty(), "step {step}: (vertex, tet) {}", some(&inside));
        assert!(
            crossing.is_empty(),
            "step {step}: {} surface triangle pairs intersect: {}",
            crossing.len(),
            some(&crossing)
        );
    });
    let (top, low) = height_range(&world, rope);
    // it has come down (an 0.8 m rope standing on its end at the start)
    assert!(top < 0.4, "the rope's top ends at {top} m");
    assert!(low > -GROUND_TOLERANCE, "a rope vertex {low} m below the ground");
}

/// Measured: at the worst step (31) 10 vertices inside foreign tets, 70 pairs of surface
/// triangles crossing (steps 27-32, while the coil falls through itself; it ends flat on the
/// ground in one layer with none); 12 ms per step.
#[test]
fn without_self_contact_the_rope_passes_through_itself() {
    let Rope { mut world, rope, tets, .. } = rope(false).unwrap();
    let (mut vertices, mut pairs) = (Worst::default(), Worst::default());
    run("rope, no self-contact", &mut world, STEPS, no_animation, |w, step| {
        let RopeOverlaps { inside, crossing } = rope_overlaps(w, rope, &tets);
        let mut v: Vec<u32> = inside.iter().map(|&(v, _)| v).collect();
        v.dedup();
        vertices.see(v.len(), step);
        pairs.see(crossing.len(), step);
    });
    eprintln!(
        "SELF-CONTACT | rope, no self-contact | {} vertices inside foreign tets at step {}, {} surface pairs at step {}",
        vertices.count, vertices.step, pairs.count, pairs.step
    );
    assert!(vertices.count >= 1, "a rope vertex was expected inside a foreign tet: {vertices:?}");
    assert!(pairs.count >= 10, "the rope's surface was expected to cross itself: {pairs:?}");
}

// ---- two cloths onto a sphere ---------------------------------------------------------

/// Pairs of triangles crossing between the two cloths, and within each.
fn cloth_crossings(w: &World, [lower, upper]: [BodyId; 2], triangles: &[[u32; 3]]) -> [usize; 3] {
    let (a, b) = (w.positions(lower).unwrap(), w.positions(upper).unwrap());
    [
        intersecting_pairs_between(a, triangles, b, triangles).len(),
        intersecting_pairs(a, triangles).len(),
        intersecting_pairs(b, triangles).len(),
    ]
}

#[test]
#[ignore = "slow: passes in 20 min (10 s per step, 120 steps) on the 2-core machine (KI-SELF-CONTACT-FOLDS)"]
fn two_cloths_dropped_onto_a_sphere_stay_two_layers() {
    let TwoCloths { mut world, lower, upper, triangles, .. } = two_cloths(true).expect("shells against themselves");
    run("two cloths, self-contact", &mut world, STEPS, no_animation, |w, step| {
        let [between, lower, upper] = cloth_crossings(w, [lower, upper], &triangles);
        assert_eq!([between, lower, upper], [0, 0, 0], "step {step}: crossing pairs (between, lower, upper)");
    });
    let (a, b) = (world.positions(lower).unwrap()[CLOTH_CENTRE], world.positions(upper).unwrap()[CLOTH_CENTRE]);
    // on top of the sphere: the lower cloth on it, the upper over the lower
    assert!((a.y - SPHERE_RADIUS).abs() < 0.01, "the lower cloth's middle at {} m", a.y);
    assert!(b.y > a.y, "the upper cloth's middle at {} m, the lower's at {} m", b.y, a.y);
}

/// The control of the two-cloth test: without the cloth-cloth pairs the checks see the cloths
/// pass through each other (measured: 1420 crossing pairs at the worst step, 23, and up to
/// 106 and 112 within each cloth, over the first 30 steps).
#[test]
fn without_cloth_pairs_the_two_cloths_pass_through_each_other() {
    // the control: no cloth-cloth pairs; the checks see the cloths pass through each other
    let TwoCloths { mut world, lower, upper, triangles, .. } = two_cloths_with(false, false).unwrap();
    let mut worst = [Worst::default(), Worst::default(), Worst::default()];
    run("two cloths, no cloth-cloth pairs", &mut world, 30, no_animation, |w, step| {
        for (worst, count) in worst.iter_mut().zip(cloth_crossings(w, [lower, upper], &triangles)) {
            worst.see(count, step);
        }
    });
    eprintln!("SELF-CONTACT | two cloths, no cloth-cloth pairs | worst (between, lower, upper) {worst:?}");
    assert!(worst[0].count >= 100, "the cloths were expected to pass through each other: {worst:?}");
}

// ---- the pinned sheet -----------------------------------------------------------------

/// The height of the sheet over `q` in x-z: where the vertical through `q` meets the
/// sheet's triangles (barycentric coordinates in the x-z projection), the lowest if it
/// meets several; `None` if none.
fn sheet_height_at(p: &[Vec3], triangles: &[[u32; 3]], q: Vec3) -> Option<f64> {
    let mut lowest: Option<f64> = None;
    for tri in triangles {
        let [a, b, c] = tri.map(|k| p[k as usize]);
        let d = (b.x - a.x) * (c.z - a.z) - (c.x - a.x) * (b.z - a.z);
        if d == 0.0 {
            continue; // vertical in projection
        }
        let u = ((q.x - a.x) * (c.z - a.z) - (c.x - a.x) * (q.z - a.z)) / d;
        let v = ((b.x - a.x) * (q.z - a.z) - (q.x - a.x) * (b.z - a.z)) / d;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
            let y = a.y + u * (b.y - a.y) + v * (c.y - a.y);
            lowest = Some(lowest.map_or(y, |l| l.min(y)));
        }
    }
    lowest
}

/// For each of the pinned sheet's points, how far it is above the sheet over it (m; > 0:
/// it has crossed the sheet).
fn points_above_sheet(w: &World, sheet: BodyId, points: BodyId, triangles: &[[u32; 3]]) -> Vec<f64> {
    let sheet = w.positions(sheet).unwrap();
    let heights = w.positions(points).unwrap().iter().map(|&q| {
        let y = sheet_height_at(sheet, triangles, q).expect("every point is under the sheet");
        q.y - y
    });
    heights.collect()
}

fn raise_points(w: &mut World, points: BodyId, step: usize) {
    w.set_animated_positions(points, &PinnedSheet::points_at(step + 1)).unwrap();
}

/// Before shells had two sides, the points crossed the sheet in 531 of the 540 point-steps
/// and never lifted it (the one-sided sheet pushed them through to its front).
#[test]
fn points_from_behind_lift_the_pinned_sheet_and_never_cross_it() {
    let PinnedSheet { mut world, sheet, points, triangles } = pinned_sheet(false).unwrap();
    let before = |w: &mut World, step| raise_points(w, points, step);
    run("pinned sheet, two-sided", &mut world, PINNED_STEPS, before, |w, step| {
        let above = points_above_sheet(w, sheet, points, &triangles);
        // a crossing is a point above the sheet's mid-surface, beyond the step's length
        // tolerance (the sheet keeps it half its thickness, 0.5 mm, below)
        assert!(above.iter().all(|&d| d <= 1e-5), "step {step}: points above the sheet by {above:?} m");
    });
    // the points end 7.5 cm above where the sheet started (y = 0): the sheet was lifted
    let centre = world.positions(sheet).unwrap()[CLOTH_CENTRE].y;
    let top = PinnedSheet::points_at(PINNED_STEPS)[4].y;
    assert!(centre > top - 0.01, "the sheet's middle ends at {centre} m, the points at {top} m");
}

// ---- a cloth on a turntable -----------------------------------------------------------

/// The direction (rad, about +y) of the cloth from its middle to the vertex 2 cells from it
/// (10 cm, on the turntable's top).
fn cloth_heading(p: &[Vec3]) -> f64 {
    let d = p[CLOTH_CENTRE + 2] - p[CLOTH_CENTRE];
    d.z.atan2(d.x)
}

#[test]
#[ignore = "known failure: the cloth's folds cross at step 14-26 (KI-SELF-CONTACT-FOLDS)"]
fn a_cloth_on_a_turntable_folds_without_passing_through_itself() {
    let s = turntable(true).expect("a shell against itself");
    let targets: Vec<Vec<Vec3>> = (1..=STEPS).map(|k| s.table_at(k)).collect();
    let Turntable { mut world, table, cloth, triangles, .. } = s;
    let start = cloth_heading(world.positions(cloth).unwrap());
    let before = |w: &mut World, step: usize| w.set_animated_positions(table, &targets[step]).unwrap();
    run("turntable, self-contact", &mut world, STEPS, before, |w, step| {
        let pairs = intersecting_pairs(w.positions(cloth).unwrap(), &triangles);
        assert!(
            pairs.is_empty(),
            "step {step}: {} pairs of the cloth's triangles intersect: {}",
            pairs.len(),
            some(&pairs)
        );
    });
    // the table turned 1 rad; friction (mu 0.5) carries the middle of the cloth round with it
    let turned = start - cloth_heading(world.positions(cloth).unwrap());
    assert!(turned > 0.5, "the cloth's middle turned {turned} rad with a table that turned 1 rad");
    let (_, low) = height_range(&world, cloth);
    assert!(low > -GROUND_TOLERANCE, "a cloth vertex {low} m below the ground");
}

/// The first 40 steps (the cloth lands at step 6, its skirt reaches the ground at 14 and
/// folds). Measured: 85 intersecting pairs of the cloth's triangles at the worst step (25),
/// where the skirt folds at the corners (over all 120 steps the same worst; the middle turned
/// 0.92 rad with the table's 1 rad); 171 ms per step over 120 steps, run alone.
#[test]
fn without_self_contact_a_cloth_on_a_turntable_passes_through_itself() {
    const STEPS: usize = 40;
    let s = turntable(false).unwrap();
    let targets: Vec<Vec<Vec3>> = (1..=STEPS).map(|k| s.table_at(k)).collect();
    let Turntable { mut world, table, cloth, triangles, .. } = s;
    let before = |w: &mut World, step: usize| w.set_animated_positions(table, &targets[step]).unwrap();
    let mut worst = Worst::default();
    run("turntable, no self-contact", &mut world, STEPS, before, |w, step| {
        worst.see(intersecting_pairs(w.positions(cloth).unwrap(), &triangles).len(), step);
    });
    eprintln!(
        "SELF-CONTACT | turntable, no self-contact | {} intersecting triangle pairs at step {}",
        worst.count, worst.step
    );
    assert!(worst.count >= 10, "the cloth's folds were expected to pass through each other: {worst:?}");
}
