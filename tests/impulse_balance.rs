//! Reported contact impulses are the impulses that acted: body by body, they sum to the
//! momentum the contact gave it (tests/common/balance.rs), and all of them to zero.

mod common;
use common::balance;
use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, box_triangles, ground_grid};
use smoothcontact::{BodyId, RigidParams, SolidParams, World, WorldSettings};

/// The stack: soft block A (0.4 x 0.1 x 0.4 m, 4x2x4 cells) on the ground, soft block B
/// (0.3 x 0.1 x 0.3, 3x2x3) on A, rigid box C (0.2 x 0.1 x 0.2, 500 kg/m^3) on B; `layers`
/// of them (1: A, 2: A and B, 3: all), each on the one below; `two_way` declares the
/// reverse pairs between the blocks too.
fn stack(layers: usize, contact: ContactParams, two_way: bool) -> (World, Vec<BodyId>) {
    stack_in(WorldSettings { thread_count: 1, ..Default::default() }, layers, contact, two_way)
}

/// [`stack`] in a world of `settings`.
fn stack_in(settings: WorldSettings, layers: usize, contact: ContactParams, two_way: bool) -> (World, Vec<BodyId>) {
    let mut w = World::new(settings).unwrap();
    let (gp, gt) = ground_grid(0.0, 0.0, 0.5, 0.0, 4);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let mut ids = vec![ground];
    let (p, t) = box_tets(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 0.1, 0.2), [4, 2, 4]);
    ids.push(w.add_solid(&SolidParams::default(), p, t).unwrap());
    if layers >= 2 {
        let (p, t) = box_tets(Vec3::new(-0.15, 0.1, -0.15), Vec3::new(0.15, 0.2, 0.15), [3, 2, 3]);
        ids.push(w.add_solid(&SolidParams::default(), p, t).unwrap());
    }
    if layers >= 3 {
        let (p, t) = box_triangles(Vec3::new(-0.1, 0.2, -0.1), Vec3::new(0.1, 0.3, 0.1));
        ids.push(w.add_rigid(&RigidParams { density: 500.0, ..Default::default() }, p, t).unwrap());
    }
    for k in 1..ids.len() {
        w.add_contact(ids[k - 1], ids[k], &contact).unwrap();
        if two_way && k > 1 {
            w.add_contact(ids[k], ids[k - 1], &contact).unwrap();
        }
    }
    (w, ids)
}

/// Without friction every row's impulses on its two bodies are equal and opposite: the
/// impulses of all bodies cancel to rounding (measured 1e-15 of their magnitude; 1e-12
/// allowed), and every step balances body by body, over 20 steps of the stacks settling
/// (frictionless, they also slide apart: no rest to compare with).
#[test]
fn frictionless_pairs_cancel() {
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        for two_way in [false, true] {
            let label = format!("{surface:?} frictionless stack, two-way {two_way}");
            let (mut w, _) = stack(3, ContactParams { surface, ..Default::default() }, two_way);
            for _ in 0..20 {
                balance::step_balanced(&label, &mut w, 1.0 / 60.0).unwrap();
                balance::assert_pairs_cancel(&label, &w, 1e-12);
            }
        }
    }
}

/// The stack (A, then A and B, then A, B and C; either surface model; one-way and
/// two-way pairs; friction 0.5, dt 1/60 s): every step balances body by body (see
/// `common::balance`, 1e-6 relative), and after 1 s, at rest, each body's summed impulse
/// is its own weight x dt upward (what the body below pushes up less what the body above
/// pushes down), to 1e-4: the bodies still settle by about 1e-5 of their weight's
/// impulse per step (measured 1.7e-6 m/s of mean vertical velocity left on B after 60
/// steps). Before the fix these read 1.474 (A and B) and 1.698 (all three) x that weight
/// from step 18 on: the interior point declared convergence on a primal step below the
/// tolerance while the multipliers had taken only 0.9995 of a Newton change 700 x their
/// size (a warm start at `mu0 / s`), and the friction corrector's barrier response and
/// the forwarded friction went unreported.
#[test]
fn resting_stack_reports_each_bodys_weight() {
    let dt = 1.0 / 60.0;
    let g = 9.81;
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        for layers in 1..=3 {
            for two_way in [false, true] {
                let label = format!("{surface:?} stack of {layers}, two-way {two_way}");
                let (mut w, ids) =
                    stack(layers, ContactParams { surface, friction: 0.5, ..Default::default() }, two_way);
                for _ in 0..60 {
                    balance::step_balanced(&label, &mut w, dt).unwrap();
                    // friction's parallel transport (see `assert_pairs_cancel`): measured
                    // up to 1.1e-6 with the rigid box, 2e-9 without
                    balance::assert_pairs_cancel(&label, &w, 1e-5);
                }
                for &id in &ids[1..] {
                    let body = w.bodies().find(|(b, _)| *b == id).unwrap().1;
                    let mass: f64 = match body.rigid() {
                        Some(r) => r.mass,
                        None => w.masses(id).unwrap().iter().sum(),
                    };
                    let sum: Vec3 = w.contact_impulses(id).unwrap().iter().sum();
                    let weight = mass * g * dt;
                    assert!(
                        (sum - Vec3::new(0.0, weight, 0.0)).norm() <= 1e-4 * weight,
                        "{label}: body {id:?} reports {sum:?} N s, its weight x dt is {weight} N s"
                    );
                }
            }
        }
    }
}

/// A step that is split (8 Newton iterations allowed, so the first attempt of the first
/// step does not converge and is split in halves) reports the impulses of its committed
/// substeps only: it balances like any other (the three-body stack both ways, smooth,
/// friction 0.5; every step of 30 balances; at least one is split).
#[test]
fn a_split_step_balances() {
    let dt = 1.0 / 60.0;
    let settings = WorldSettings { thread_count: 1, max_iterations: 8, ..Default::default() };
    let contact = ContactParams { surface: SurfaceModel::Smooth, friction: 0.5, ..Default::default() };
    let (mut w, _) = stack_in(settings, 3, contact, true);
    let mut split = 0;
    for _ in 0..30 {
        balance::step_balanced("split stack", &mut w, dt).unwrap();
        split += (w.step_stats().substeps > 1) as usize;
    }
    assert!(split > 0, "no step was split");
}

/// A self pair's rows act on one body twice (its point and its own surface), a sheet pair's
/// edge points share their rows between an edge's two ends: each body's reported impulses
/// still add up to its momentum change beyond gravity, at every step (known answer: the
/// momentum, 1e-6 relative). The rope coiling on the ground (self pair and ground) for 60
/// steps, through the first contact with itself; the sheet lifted from behind by points
/// (two-sided, its corners animated: only its free vertices count).
#[test]
fn self_pairs_and_sheets_balance() {
    use common::self_scenes::{pinned_sheet, rope, PinnedSheet, Rope, DT, PINNED_STEPS};
    let Rope { mut world, .. } = rope(true).unwrap();
    for step in 0..60 {
        balance::step_balanced(&format!("rope, step {step}"), &mut world, DT).unwrap();
    }
    let PinnedSheet { mut world, points, .. } = pinned_sheet(true).unwrap();
    for step in 0..PINNED_STEPS / 2 {
        world.set_animated_positions(points, &PinnedSheet::points_at(step + 1)).unwrap();
        balance::step_balanced(&format!("pinned sheet, step {step}"), &mut world, DT).unwrap();
    }
}
