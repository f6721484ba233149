//! Tests of `constraints.rs`.

use super::*;
use crate::body::BodyId;
use crate::contact::{ContactParams, ContactSurface, SurfaceModel};

/// A cache holding one deforming surface of body slot 0 and the placement `at` (no
/// rigid body).
fn cache_of(surface: ContactSurface, params: &ContactParams) -> (SurfaceCache, u32) {
    let mut cache = SurfaceCache::default();
    let i = cache.insert(BodyId { index: 0, generation: 0 }, params, surface);
    (cache, i)
}

fn pen(pairs: &[ContactPair], cache: &mut SurfaceCache, at: &[Vec<Vec3>]) -> Penetration {
    penetration(pairs, cache, &Placement { positions: at, frames: &[None, None] }, 1e-6)
}

/// A closed unit cube [0, 1]^3 of 12 triangles, outward normals.
fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    crate::mesh::generate::box_triangles(Vec3::zeros(), Vec3::repeat(1.0))
}

/// The stat is not blind: points deep inside the cube (0.3 m from the nearest face, far
/// beyond the kernel radius of its local sample spacing, where phi is the background
/// potential) report exactly their distance to the mesh, with either model; a point
/// outside reports nothing. Known answer: the distance to the nearest face plane.
#[test]
fn penetration_is_measured_against_the_mesh() {
    let (sp, st) = cube();
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        let params = ContactParams { surface, ..Default::default() };
        let (mut cache, surface) = cache_of(ContactSurface::new(&sp, &st, &params).unwrap(), &params);
        let pairs = vec![ContactPair {
            surface_body: BodyId { index: 0, generation: 0 },
            point_body: BodyId { index: 1, generation: 0 },
            params,
            surface,
            points: vec![0, 1, 2],
            interior: Vec::new(),
            memory: Default::default(),
            exclusion: Default::default(),
            half_thickness: 0.0,
            edges: Vec::new(),
            edge_base: 0,
        }];
        let points = vec![Vec3::new(0.5, 0.3, 0.45), Vec3::new(0.4, 0.5, 0.5), Vec3::new(2.0, 0.5, 0.5)];
        let at = vec![sp.clone(), points];
        let pen = pen(&pairs, &mut cache, &at);
        // depths: 0.3 m (face y = 0) and 0.4 m (face x = 0); the third point is outside
        assert!((pen.depth - 0.4).abs() < 1e-12, "{surface:?}: {pen:?}");
        assert_eq!(pen.points_inside, 2, "{surface:?}");
        assert!(pen.pass_depth >= pen.depth);
    }
}

/// Interior vertices of the point body count like contact points (a body crushed
/// through its own boundary carries them through the surface): one inside the cube whose
/// nearest face (x = 0) is 0.25 m away reports that depth.
#[test]
fn interior_vertices_are_checked() {
    let (sp, st) = cube();
    let params = ContactParams { surface: SurfaceModel::Smooth, ..Default::default() };
    let (mut cache, surface) = cache_of(ContactSurface::new(&sp, &st, &params).unwrap(), &params);
    let pairs = vec![ContactPair {
        surface_body: BodyId { index: 0, generation: 0 },
        point_body: BodyId { index: 1, generation: 0 },
        params,
        surface,
        points: vec![0],
        interior: vec![1],
        memory: Default::default(),
        exclusion: Default::default(),
        half_thickness: 0.0,
        edges: Vec::new(),
        edge_base: 0,
    }];
    let at = vec![sp.clone(), vec![Vec3::new(2.0, 0.5, 0.5), Vec3::new(0.25, 0.5, 0.6)]];
    let pen = pen(&pairs, &mut cache, &at);
    assert!((pen.depth - 0.25).abs() < 1e-12, "{pen:?}");
    assert_eq!(pen.points_inside, 1);
}

/// A point below an open sheet, beside its open edge, is not through it; one under its
/// interior is.
#[test]
fn open_edges_do_not_count() {
    let sp =
        vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 1.0)];
    let st = vec![[0, 1, 2], [2, 1, 3]];
    let params = ContactParams { surface: SurfaceModel::Polygonal, ..Default::default() };
    let (mut cache, surface) = cache_of(ContactSurface::new(&sp, &st, &params).unwrap(), &params);
    let pairs = vec![ContactPair {
        surface_body: BodyId { index: 0, generation: 0 },
        point_body: BodyId { index: 1, generation: 0 },
        params,
        surface,
        points: vec![0],
        interior: Vec::new(),
        memory: Default::default(),
        exclusion: Default::default(),
        half_thickness: 0.0,
        edges: Vec::new(),
        edge_base: 0,
    }];
    // beside the edge x = 1 (closest feature: the open edge), below the plane
    let at = vec![sp.clone(), vec![Vec3::new(1.5, -0.1, 0.5)]];
    assert_eq!(pen(&pairs, &mut cache, &at).depth, 0.0);
    let at = vec![sp.clone(), vec![Vec3::new(0.5, -0.1, 0.5)]];
    assert!((pen(&pairs, &mut cache, &at).depth - 0.1).abs() < 1e-12);
}
