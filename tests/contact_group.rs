//! `World::add_contact_group`: every pair among a list of bodies in one call. Against the
//! known answer of declaring the same pairs one by one (the pile, bitwise over 10 steps),
//! all or nothing on failure (a twin world that never saw the failed call steps bitwise
//! the same), repeats and the skip rules counted pair by pair.

use smoothcontact::body::{BodyId, RigidParams};
use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::{Mat3, Vec3};
use smoothcontact::mesh::generate::{box_triangles, ground_grid};
use smoothcontact::scenes::pile::{self, Pairs};
use smoothcontact::{ErrorKind, World, WorldSettings};

/// Every vertex position of every body, as bits (slot order).
fn position_bits(w: &World) -> Vec<[u64; 3]> {
    w.bodies()
        .flat_map(|(_, b)| b.state.positions.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]))
        .collect()
}

/// A ground, `boxes` rigid boxes of 0.2 m 5 cm apart in a row 1 cm above it, and no pairs.
fn row(boxes: usize) -> (World, BodyId, Vec<BodyId>) {
    let settings = WorldSettings { thread_count: 1, gravity: Vec3::new(0.0, -9.81, 0.0), ..Default::default() };
    let mut w = World::new(settings).unwrap();
    let (gp, gt) = ground_grid(0.0, 0.0, 2.0, 0.0, 1);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let ids = (0..boxes)
        .map(|i| {
            let lo = Vec3::new(0.25 * i as f64, 0.01, 0.0);
            let (p, t) = box_triangles(lo, lo + Vec3::repeat(0.2));
            w.add_rigid(&RigidParams::default(), p, t).unwrap()
        })
        .collect();
    (w, ground, ids)
}

fn pairs(w: &World) -> Vec<(BodyId, BodyId)> {
    w.contact_pairs().collect()
}

/// The declared pairs by slot (generations are unique in the process, so twins' handles
/// differ in them).
fn slot_pairs(w: &World) -> Vec<(u32, u32)> {
    w.contact_pairs().map(|(s, p)| (s.index, p.index)).collect()
}

#[test]
fn the_pile_declared_as_a_group_steps_bitwise_like_the_pile_declared_pair_by_pair() {
    let settings = WorldSettings { thread_count: 1, ..Default::default() };
    let mut by_hand = pile::build_with(pile::PILE_BOXES, SurfaceModel::Smooth, settings, Pairs::OneByOne).unwrap();
    let mut group = pile::build_with(pile::PILE_BOXES, SurfaceModel::Smooth, settings, Pairs::Group).unwrap();
    // ground and 18 boxes: 19 x 18 ordered pairs, none of two kinematic bodies, same order
    assert_eq!(pairs(&by_hand.world).len(), 342);
    assert!(slot_pairs(&group.world) == slot_pairs(&by_hand.world), "the pairs or their order differ");
    assert_eq!(pairs(&group.world)[0], (group.ground, group.boxes[0]));
    assert_eq!(pairs(&group.world)[18], (group.boxes[0], group.ground));
    for step in 0..10 {
        by_hand.world.step(pile::DT).unwrap_or_else(|e| panic!("by hand, step {step}: {}", e.message()));
        group.world.step(pile::DT).unwrap_or_else(|e| panic!("group, step {step}: {}", e.message()));
        assert_eq!(position_bits(&group.world), position_bits(&by_hand.world), "step {step}");
        let (a, b) = (group.world.step_stats(), by_hand.world.step_stats());
        assert_eq!(a.active_contacts, b.active_contacts, "step {step}");
    }
    // the boxes did fall (the comparison is not of a world at rest)
    let y0 = pile::box_center(0, pile::PILE_BOXES).y;
    let (t, _) = group.world.transform(group.boxes[0]).unwrap();
    assert!(t.y < -0.01 && t.y > -y0, "box 0 moved by {} m", t.y);
}

#[test]
fn a_failed_group_adds_nothing_and_the_world_steps_as_if_it_was_never_called() {
    let (mut failed, ground, boxes) = row(4);
    let (mut twin, twin_ground, twin_boxes) = row(4);
    let mut list = vec![ground];
    list.extend(&boxes);
    let mut twin_list = vec![twin_ground];
    twin_list.extend(&twin_boxes);
    let c = ContactParams { friction: 0.3, ..Default::default() };

    // an invalid handle at the end: a removed body
    let gone = failed.add_kinematic_points(vec![Vec3::zeros()]).unwrap();
    failed.remove_body(gone).unwrap();
    let e = failed.add_contact_group(&[list.clone(), vec![gone]].concat(), &c, false).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidHandle);
    assert!(e.message().starts_with("bodies[5] = {index 5, generation"), "{}", e.message());
    // a handle of another world
    let e = failed.add_contact_group(&[ground, BodyId { index: 0, generation: 0 }], &c, false).unwrap_err();
    assert!(e.message().starts_with("bodies[1] = {index 0, generation 0}"), "{}", e.message());
    // bad parameters
    let bad = ContactParams { friction: -1.0, ..c };
    let e = failed.add_contact_group(&list, &bad, false).unwrap_err();
    assert!(e.message().contains("ContactParams.friction = -1"), "{}", e.message());
    // a surface that cannot be built, last: the pairs and surfaces before it are dropped
    let flat = vec![Vec3::zeros(), Vec3::x(), Vec3::x() * 2.0];
    let degenerate = failed.add_kinematic_mesh(flat.clone(), vec![[0, 1, 2]]).unwrap();
    let twin_degenerate = twin.add_kinematic_mesh(flat, vec![[0, 1, 2]]).unwrap();
    let e = failed.add_contact_group(&[list.clone(), vec![degenerate]].concat(), &c, false).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidMesh, "{}", e.message());
    assert!(pairs(&failed).is_empty(), "{:?}", pairs(&failed));

    // both declare the group now, and step the same
    assert_eq!(failed.add_contact_group(&list, &c, false).unwrap(), 20);
    assert_eq!(twin.add_contact_group(&twin_list, &c, false).unwrap(), 20);
    assert_eq!(slot_pairs(&failed), slot_pairs(&twin));
    assert_eq!(degenerate.index, twin_degenerate.index);
    for step in 0..5 {
        failed.step(0.01).unwrap();
        twin.step(0.01).unwrap();
        assert_eq!(position_bits(&failed), position_bits(&twin), "step {step}");
    }
    assert!(failed.step_stats().active_contacts > 0, "the boxes reached the ground");
}

#[test]
fn a_second_call_and_a_repeated_body_add_each_pair_once() {
    let (mut w, ground, b) = row(3);
    let c = ContactParams::default();
    // declared before the call: skipped, and stays first
    w.add_contact(b[0], ground, &c).unwrap();
    assert_eq!(w.add_contact_group(&[ground, b[0], b[1], b[0], ground], &c, false).unwrap(), 5);
    let want = vec![(b[0], ground), (ground, b[0]), (ground, b[1]), (b[0], b[1]), (b[1], ground), (b[1], b[0])];
    assert_eq!(pairs(&w), want);
    assert_eq!(w.add_contact_group(&[ground, b[0], b[1]], &c, false).unwrap(), 0);
    assert_eq!(w.add_contact_group(&[b[1], b[0]], &c, false).unwrap(), 0);
    assert_eq!(pairs(&w), want);
    // a new body joins: only its pairs, in list order
    assert_eq!(w.add_contact_group(&[b[2], ground, b[0]], &c, false).unwrap(), 4);
    assert_eq!(pairs(&w)[6..], [(b[2], ground), (b[2], b[0]), (ground, b[2]), (b[0], b[2])]);
    assert_eq!(w.add_contact_group(&[], &c, false).unwrap(), 0);
    assert_eq!(w.add_contact_group(&[b[2]], &c, false).unwrap(), 0);
    // what add_contact says of the pairs the group declared: already declared
    let e = w.add_contact(ground, b[2], &c).unwrap_err();
    assert!(e.message().contains("already declared"), "{}", e.message());
}

#[test]
fn kinematic_pairs_and_surfaces_without_triangles_are_skipped() {
    let (mut w, ground, b) = row(1);
    let c = ContactParams::default();
    let (pp, pt) = ground_grid(0.0, 0.0, 1.0, 1.0, 1);
    let plate = w.add_kinematic_mesh(pp, pt).unwrap();
    let cloud = w.add_kinematic_points(vec![Vec3::new(0.1, 0.5, 0.1)]).unwrap();
    let sampled = {
        let center_of_mass = Vec3::new(1.03, 0.33, 1.0);
        let given = RigidParams { mass: 1.0, inertia: Mat3::identity() * 0.1, center_of_mass, ..Default::default() };
        let pts = vec![Vec3::new(1.0, 0.3, 1.0), Vec3::new(1.1, 0.3, 1.0), Vec3::new(1.0, 0.4, 1.0)];
        w.add_rigid(&given, pts, Vec::new()).unwrap()
    };
    // two kinematic meshes and a point set: every pair has two kinematic bodies or no surface
    assert_eq!(w.add_contact_group(&[ground, plate, cloud], &c, false).unwrap(), 0);
    assert!(pairs(&w).is_empty());
    // a point set and a point-sampled body are points to the box and the ground, never surfaces
    let n = w.add_contact_group(&[cloud, sampled, b[0], ground], &c, false).unwrap();
    let want = vec![(b[0], cloud), (b[0], sampled), (b[0], ground), (ground, sampled), (ground, b[0])];
    assert_eq!(pairs(&w), want);
    assert_eq!(n, want.len());
    // a kinematic mesh given without triangles is a point set too
    let bare = w.add_kinematic_mesh(vec![Vec3::new(0.1, 0.6, 0.1)], Vec::new()).unwrap();
    assert_eq!(w.add_contact_group(&[bare, b[0]], &c, false).unwrap(), 1);
    assert_eq!(pairs(&w).last(), Some(&(b[0], bare)));
    // add_contact refuses each skipped pair
    for (s, p) in [(cloud, b[0]), (sampled, b[0]), (ground, plate), (ground, cloud), (bare, b[0])] {
        let e = w.add_contact(s, p, &c).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message().contains("kinematic") || e.message().contains("point-sampled"), "{}", e.message());
    }
    let e = w.add_contact(bare, b[0], &c).unwrap_err();
    assert!(e.message().contains("is a kinematic mesh without triangles"), "{}", e.message());
    w.step(0.01).unwrap();
}

/// With `self_contact` the group also pairs each solid and shell with itself, at its place
/// in the double loop; a kinematic or rigid body never (the ground and the box here).
#[test]
fn self_contact_adds_each_deformable_body_against_itself_in_list_order() {
    let (mut w, ground, b) = row(1);
    let (p, t) =
        smoothcontact::mesh::generate::box_tets(Vec3::new(1.0, 0.01, 0.0), Vec3::new(1.2, 0.21, 0.2), [1, 1, 1]);
    let solid = w.add_solid(&smoothcontact::body::SolidParams::default(), p, t).unwrap();
    let c = ContactParams::default();
    w.add_contact(ground, b[0], &c).unwrap();
    assert_eq!(w.add_contact_group(&[ground, b[0], solid], &c, true).unwrap(), 6);
    let want = vec![
        (ground, b[0]),
        (ground, solid),
        (b[0], ground),
        (b[0], solid),
        (solid, ground),
        (solid, b[0]),
        (solid, solid),
    ];
    assert_eq!(pairs(&w), want);
    let e = w.add_contact(ground, ground, &c).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message().contains("kinematic: it cannot meet itself"), "{}", e.message());
}
