use crate::math::Vec3;
use crate::mesh::generate::box_tets;
use crate::{SolidParams, World, WorldSettings};

/// The symbolic analysis is computed once while the unknowns do not change, and again
/// when the animated set changes the pattern.
#[test]
fn symbolic_factorisation_is_reused_while_the_pattern_holds() {
    let mut w = World::new(WorldSettings::default()).unwrap();
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [2, 2, 2]);
    let id = w.add_solid(&SolidParams::default(), p, t).unwrap();
    for _ in 0..5 {
        w.step(0.01).unwrap();
    }
    assert_eq!(w.stepper.symbolic_count(), 1);
    w.set_animated_vertices(id, &[0]).unwrap();
    for _ in 0..3 {
        w.step(0.01).unwrap();
    }
    assert_eq!(w.stepper.symbolic_count(), 2);
}
