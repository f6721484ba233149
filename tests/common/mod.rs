//! Geometric checks shared by the integration tests (each test file includes this module),
//! and a fingerprint of a world's state for checking that a refactor changes no bits.
#![allow(dead_code)] // each test file uses only some of these helpers

use smoothcontact::{BodyId, World};
use std::path::PathBuf;

/// How far the vertices `points` of body `pb` lie on the wrong side of the faces of body
/// `sb` whose outward normal has a y component of sign `facing` (+1: upward faces, points
/// must be above them; -1: downward faces, points must be below): the max over points of
/// the vertical distance to the face above/below them, found by barycentric coordinates in
/// the x-z projection (m; <= 0 when nothing penetrates). Points over no such face count 0.
pub fn interface_depth(w: &World, sb: BodyId, facing: f64, pb: BodyId, points: &[usize]) -> f64 {
    let sp = w.positions(sb).unwrap();
    let pp = w.positions(pb).unwrap();
    let mut depth = f64::NEG_INFINITY;
    for &i in points {
        let q = pp[i];
        for tri in w.surface_triangles(sb).unwrap() {
            let [a, b, c] = tri.map(|k| sp[k as usize]);
            if (b - a).cross(&(c - a)).y * facing <= 0.0 {
                continue;
            }
            let d = (b.x - a.x) * (c.z - a.z) - (c.x - a.x) * (b.z - a.z);
            let u = ((q.x - a.x) * (c.z - a.z) - (c.x - a.x) * (q.z - a.z)) / d;
            let v = ((b.x - a.x) * (q.z - a.z) - (q.x - a.x) * (b.z - a.z)) / d;
            if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
                let y = a.y + u * (b.y - a.y) + v * (c.y - a.y);
                // facing up: penetration when the point is below the face (y - q.y > 0)
                depth = depth.max(facing * (y - q.y));
            }
        }
    }
    depth
}

/// FNV-1a over the f64 bits of every live body's positions, velocities and contact
/// impulses (slot order), folded into `seed`: equal fingerprints mean bitwise-equal state
/// (up to a 64-bit collision). Seed with [`FNV_OFFSET`], or with the previous value to
/// fingerprint a whole run step by step.
pub fn fingerprint_into(seed: u64, w: &World) -> u64 {
    let mut h = seed;
    let ids: Vec<BodyId> = w.bodies().map(|(id, _)| id).collect();
    for id in ids {
        let buffers = [w.positions(id).unwrap(), w.velocities(id).unwrap(), w.contact_impulses(id).unwrap()];
        for p in buffers.iter().flat_map(|b| b.iter()) {
            for c in p.iter() {
                for byte in c.to_bits().to_le_bytes() {
                    h ^= byte as u64;
                    h = h.wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
    }
    h
}

/// The FNV-1a 64-bit offset basis: the seed of a fresh fingerprint.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// Prints `FINGERPRINT | label | hash` (visible with `--nocapture`): compare the lines
/// before and after a change that must not change results.
pub fn print_fingerprint(label: &str, hash: u64) {
    eprintln!("FINGERPRINT | {label} | {hash:016x}");
}

/// Prints the fingerprint of the world's current state.
pub fn fingerprint(label: &str, w: &World) {
    print_fingerprint(label, fingerprint_into(FNV_OFFSET, w));
}

/// The cdylib of the current profile: `cargo test` refreshes `<target>/<profile>/deps/` and
/// not always the copy in `<target>/<profile>/`, so deps/ comes first.
pub fn cdylib() -> PathBuf {
    const LIBRARY: &str = "libsmoothcontact.so";
    let exe = std::env::current_exe().expect("path of the test executable");
    let deps = exe.parent().expect("deps directory");
    let profile = deps.parent().expect("profile directory");
    for dir in [deps, profile] {
        if dir.join(LIBRARY).is_file() {
            return dir.join(LIBRARY);
        }
    }
    panic!("no {LIBRARY} in {} or {}: is crate-type cdylib set?", deps.display(), profile.display());
}

pub mod balance;
pub mod geometry;
pub mod self_scenes;
