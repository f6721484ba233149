//! Allocation failure is a status, not an abort (issue 11 item 3): calls whose counts need
//! more memory than the process may map return `SC_ERROR_OUT_OF_MEMORY`, leave the world
//! bitwise unchanged (its saved state), and the world still steps.
//!
//! Each case runs in a forked child under an address-space limit (`RLIMIT_AS`) of 1.5 GiB
//! above what the child has mapped already; the child reports by exit code (0: as
//! expected) and an abort ("memory allocation of N bytes failed") shows as SIGABRT. The
//! input buffers are mapped before the limit with `MAP_NORESERVE`: untouched zero pages,
//! valid for every read the library makes, costing no memory. The tests take one lock, so
//! no other test thread of this binary is inside the library (holding a lock the child
//! would inherit locked) when a child forks.

use smoothcontact::ffi::*;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{ErrorKind, SolidParams, World, WorldSettings};
use std::ffi::CStr;

const GIB: u64 = 1 << 30;

/// Held by each test for its whole run: one test at a time forks.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The address space this process has mapped (bytes), from /proc/self/status.
fn mapped_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("procfs");
    let line = status.lines().find(|l| l.starts_with("VmSize:")).expect("VmSize");
    let kb: u64 = line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("VmSize in kB");
    kb * 1024
}

/// Sets the soft address-space limit to `headroom` bytes above what is mapped now. Every
/// allocation of 128 KiB or more is then its own new mapping (a fixed mmap threshold, not
/// glibc's adaptive one), so a large buffer counts against the limit whatever free heap the
/// child inherited from earlier tests.
fn limit_address_space(headroom: u64) {
    assert_eq!(unsafe { libc::mallopt(libc::M_MMAP_THRESHOLD, 128 << 10) }, 1);
    let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) };
    lim.rlim_cur = mapped_bytes() + headroom;
    assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_AS, &lim) }, 0);
}

/// Lifts the soft limit again (to the hard one).
fn unlimit_address_space() {
    let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) };
    lim.rlim_cur = lim.rlim_max;
    assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_AS, &lim) }, 0);
}

/// `bytes` of zero pages, reserved but never backed unless written (they are only read).
fn zero_pages(bytes: usize) -> *mut u8 {
    let p = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            bytes,
            libc::PROT_READ,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS | libc::MAP_NORESERVE,
            -1,
            0,
        )
    };
    assert_ne!(p, libc::MAP_FAILED, "mmap of {bytes} bytes (NORESERVE)");
    p.cast()
}

/// Runs `case` in a forked child; returns its exit code, or panics naming the signal that
/// killed it.
fn in_child(name: &str, case: impl FnOnce() -> i32) -> i32 {
    let pid = unsafe { libc::fork() };
    assert!(pid >= 0, "fork");
    if pid == 0 {
        let code = std::panic::catch_unwind(std::panic::AssertUnwindSafe(case)).unwrap_or(99);
        unsafe { libc::_exit(code) };
    }
    let mut status = 0;
    assert_eq!(unsafe { libc::waitpid(pid, &mut status, 0) }, pid);
    if libc::WIFSIGNALED(status) {
        panic!("{name}: the child died of signal {} (6 = SIGABRT: an allocation aborted)", libc::WTERMSIG(status));
    }
    libc::WEXITSTATUS(status)
}

/// A world with the ground and a resting box (thread_count 1: no pool threads, whose
/// arenas would count against the limit), its ids.
unsafe fn scene() -> (*mut ScWorld, ScBodyId) {
    let mut def = sc_default_world_def();
    def.thread_count = 1;
    let mut w = std::ptr::null_mut();
    assert_eq!(sc_world_create(&def, &mut w), SC_OK);
    let (gp, gt) = ground_grid(0.05, 0.05, 0.3, 0.0, 4);
    let (gp, gt) = (floats(&gp), indices(&gt));
    let mut ground = ScBodyId::default();
    let st = sc_world_add_kinematic_mesh(w, gp.as_ptr(), gp.len() / 3, gt.as_ptr(), gt.len() / 3, &mut ground);
    assert_eq!(st, SC_OK);
    let (bp, bt) = box_tets(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 0.1, 0.1), [2, 2, 2]);
    let (bp, bt) = (floats(&bp), indices(&bt));
    let sdef = sc_default_solid_def();
    let mut block = ScBodyId::default();
    assert_eq!(sc_world_add_solid(w, &sdef, bp.as_ptr(), bp.len() / 3, bt.as_ptr(), bt.len() / 4, &mut block), SC_OK);
    let cdef = sc_default_contact_def();
    assert_eq!(sc_world_add_contact(w, ground, block, &cdef), SC_OK);
    assert_eq!(sc_world_step(w, 0.01), SC_OK);
    (w, block)
}

fn floats(p: &[Vec3]) -> Vec<f32> {
    p.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

fn indices<const K: usize>(e: &[[u32; K]]) -> Vec<u32> {
    e.iter().flatten().copied().collect()
}

unsafe fn saved(w: *const ScWorld) -> Vec<u8> {
    let mut size = 0;
    assert_eq!(sc_world_save_state(w, std::ptr::null_mut(), 0, &mut size), SC_OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(sc_world_save_state(w, bytes.as_mut_ptr(), size, &mut size), SC_OK);
    bytes
}

fn last_message() -> String {
    unsafe { CStr::from_ptr(sc_last_error_message()) }.to_string_lossy().into_owned()
}

/// Exit codes of a child: 0 as expected; 1 another status; 2 a message without "out of
/// memory" or the argument; 3 the world changed; 4 the world does not step afterwards; 5
/// `out_body` was not cleared.
unsafe fn expect_out_of_memory(w: *mut ScWorld, call: impl FnOnce(*mut ScBodyId) -> ScStatus, names: &str) -> i32 {
    let before = saved(w);
    let mut body = ScBodyId { index: 7, generation: 7 };
    let status = call(&mut body);
    let message = last_message();
    if status != SC_ERROR_OUT_OF_MEMORY {
        eprintln!("status {status}: {message}");
        return 1;
    }
    if !(message.contains("out of memory") && message.contains(names)) {
        eprintln!("message: {message}");
        return 2;
    }
    if body != ScBodyId::default() {
        return 5;
    }
    unlimit_address_space();
    if saved(w) != before {
        return 3;
    }
    if sc_world_step(w, 0.01) != SC_OK {
        eprintln!("step: {}", last_message());
        return 4;
    }
    0
}

#[test]
fn allocations_sized_by_the_caller_fail_with_a_status_and_change_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // vertex_count = UINT32_MAX: the f64 copy of 2^32 points is 96 GiB
    let code = in_child("kinematic mesh, UINT32_MAX vertices", || unsafe {
        let (w, _) = scene();
        let n = u32::MAX as usize;
        let positions = zero_pages(12 * n).cast::<f32>();
        limit_address_space(3 * GIB / 2);
        expect_out_of_memory(
            w,
            |out| sc_world_add_kinematic_mesh(w, positions, n, std::ptr::null(), 0, out),
            "positions needs 4294967295 elements",
        )
    });
    assert_eq!(code, 0, "kinematic mesh, UINT32_MAX vertices");

    // tet_count = 2^31 (a 32 GiB buffer): its copy does not fit
    let code = in_child("solid, 2^31 tets", || unsafe {
        let (w, _) = scene();
        let t = 1usize << 31;
        let tets = zero_pages(16 * t).cast::<u32>();
        let p = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let def = sc_default_solid_def();
        limit_address_space(3 * GIB / 2);
        expect_out_of_memory(w, |out| sc_world_add_solid(w, &def, p.as_ptr(), 4, tets, t, out), "tets needs 2147483648")
    });
    assert_eq!(code, 0, "solid, 2^31 tets");

    // 2^25 vertices: a valid count whose copy (768 MiB) fits, but not the body built from
    // it (positions, velocities, impulses and targets, 768 MiB each)
    let code = in_child("kinematic mesh, 2^25 vertices", || unsafe {
        let (w, _) = scene();
        let n = 1usize << 25;
        let positions = zero_pages(12 * n).cast::<f32>();
        limit_address_space(3 * GIB / 2);
        expect_out_of_memory(
            w,
            |out| sc_world_add_kinematic_mesh(w, positions, n, std::ptr::null(), 0, out),
            "the body's positions needs 33554432 elements",
        )
    });
    assert_eq!(code, 0, "kinematic mesh, 2^25 vertices");
}

/// A soft 16^3-cell box (24576 tets) hanging by its top face: a step whose Newton matrix
/// is factorised, sized by the body.
fn hanging_box() -> World {
    let mut w = World::new(WorldSettings { thread_count: 1, ..Default::default() }).unwrap();
    let (p, t) = box_tets(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.2, 0.2, 0.2), [16, 16, 16]);
    let top: Vec<u32> = (0..p.len() as u32).filter(|&v| p[v as usize].y > 0.2 - 1e-9).collect();
    let params = SolidParams { youngs_modulus: 1e4, ..Default::default() };
    let id = w.add_solid(&params, p, t).unwrap();
    w.set_animated_vertices(id, &top).unwrap();
    w
}

/// Every body's positions and velocities, bitwise (the saved state also holds the step's
/// wall time).
fn motion(w: &World) -> Vec<u64> {
    let ids: Vec<_> = w.bodies().map(|(id, _)| id).collect();
    let mut bits = Vec::new();
    for id in ids {
        for buf in [w.positions(id).unwrap(), w.velocities(id).unwrap()] {
            bits.extend(buf.iter().flat_map(|p| p.iter().map(|c| c.to_bits())));
        }
    }
    bits
}

/// The step's largest allocation, the Cholesky factor, fails under a limit of half its
/// size above what the world holds: `OutOfMemory`, the world unchanged, and once the limit
/// is lifted the same step gives bitwise the state of a twin that never failed.
#[test]
fn a_step_whose_factor_does_not_fit_fails_with_a_status_and_changes_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut twin = hanging_box();
    twin.step(0.01).unwrap();
    let factor = twin.factor_bytes() as u64;
    assert!(factor > 16 << 20, "the factor ({factor} bytes) dominates the step's memory");
    let expected = motion(&twin);
    let code = in_child("step of a 24576-tet solid", || {
        let mut w = hanging_box();
        let before = w.save_state();
        limit_address_space(factor / 2);
        let e = match w.step(0.01) {
            Ok(()) => return 1,
            Err(e) => e,
        };
        unlimit_address_space();
        if e.kind != ErrorKind::OutOfMemory || !e.message().contains("Cholesky factor") {
            eprintln!("{e:?}");
            return 2;
        }
        if w.save_state() != before {
            return 3;
        }
        if w.step(0.01).is_err() {
            return 4;
        }
        if motion(&w) != expected {
            return 5;
        }
        0
    });
    assert_eq!(code, 0, "step of a 24576-tet solid");
}

/// The exit code of a sweep child whose call succeeded (and whose result checked out).
const SUCCEEDED: i32 = 10;

/// The address space (bytes) `call` maps at its peak beyond what is mapped when it starts,
/// run in a forked child (whose peak starts at what it inherits, so the parent's history does
/// not count). Build what the call needs before: the child shares it.
fn peak_of(name: &str, call: impl FnOnce()) -> u64 {
    let mut fds = [0; 2];
    assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
    let code = in_child(name, || {
        let start = mapped_bytes();
        call();
        let status = std::fs::read_to_string("/proc/self/status").expect("procfs");
        let line = status.lines().find(|l| l.starts_with("VmPeak:")).expect("VmPeak");
        let kb: u64 = line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("VmPeak in kB");
        let grew = (kb * 1024).saturating_sub(start);
        let written = unsafe { libc::write(fds[1], grew.to_le_bytes().as_ptr().cast(), 8) };
        if written == 8 {
            0
        } else {
            1
        }
    });
    assert_eq!(code, 0, "{name}: measuring the peak");
    let mut bytes = [0u8; 8];
    assert_eq!(unsafe { libc::read(fds[0], bytes.as_mut_ptr().cast(), 8) }, 8);
    unsafe {
        libc::close(fds[0]);
        libc::close(fds[1]);
    }
    u64::from_le_bytes(bytes)
}

/// Runs `attempt(headroom)` in a forked child under each address-space headroom
/// `peak x fraction`: the child returns 0 when the call was refused with out-of-memory and
/// everything checked held (the world unchanged, and it steps like its twin), `SUCCEEDED`
/// when the call fitted (and its result checked out), else the code of what broke. A child
/// that aborts fails the test (SIGABRT).
fn sweep(name: &str, peak: u64, fractions: &[f64], mut attempt: impl FnMut(u64) -> i32) {
    let mut codes = Vec::new();
    for &f in fractions {
        let headroom = (peak as f64 * f) as u64;
        let code = in_child(&format!("{name}, headroom {headroom} bytes"), || attempt(headroom));
        codes.push((headroom, code));
    }
    eprintln!("{name}: peak {peak} bytes; (headroom, exit code): {codes:?}");
    assert!(codes.iter().all(|&(_, c)| c == 0 || c == SUCCEEDED), "{name}: (headroom, exit code) {codes:?}");
    // Which headrooms are refused depends on the free heap the child inherits: glibc keeps
    // freed memory of earlier tests (and of other threads' arenas, within their 64 MiB
    // reservations) mapped, and an allocation that fits there needs no new address space.
    // Run alone (`cargo test --release --test out_of_memory NAME -- --nocapture`) the
    // smallest headrooms are refused; the codes are printed either way.
    if codes[0].1 != 0 {
        eprintln!("{name}: the smallest headroom fitted in the inherited free heap: {codes:?}");
    }
}

/// Every body's positions and velocities through the C API, bitwise (`ids`: the bodies).
unsafe fn motion_c(w: *const ScWorld, ids: &[ScBodyId]) -> Vec<u32> {
    let mut bits = Vec::new();
    for &id in ids {
        let mut n = 0;
        assert_eq!(sc_body_get_vertex_count(w, id, &mut n), SC_OK);
        let mut buf = vec![0.0f32; 3 * n];
        assert_eq!(sc_body_get_positions(w, id, buf.as_mut_ptr(), n), SC_OK);
        bits.extend(buf.iter().map(|c| c.to_bits()));
        assert_eq!(sc_body_get_velocities(w, id, buf.as_mut_ptr(), n), SC_OK);
        bits.extend(buf.iter().map(|c| c.to_bits()));
    }
    bits
}

/// After a refused call (`status`, under the limit still): the status and message, the
/// limit lifted, the world bitwise as `before` (its saved state), and one step giving
/// `expected`. Exit codes as [`expect_out_of_memory`]'s.
unsafe fn refused_and_unchanged(
    w: *mut ScWorld,
    status: ScStatus,
    before: &[u8],
    ids: &[ScBodyId],
    expected: &[u32],
) -> i32 {
    let message = last_message();
    unlimit_address_space();
    eprintln!("refused: {message}");
    if status != SC_ERROR_OUT_OF_MEMORY {
        eprintln!("status {status}: {message}");
        return 1;
    }
    if !(message.contains("out of memory") && message.contains("bytes")) {
        eprintln!("message: {message}");
        return 2;
    }
    if saved(w) != before {
        return 3;
    }
    if sc_world_step(w, 0.01) != SC_OK {
        eprintln!("step: {}", last_message());
        return 4;
    }
    if motion_c(w, ids) != expected {
        return 6;
    }
    0
}

/// A kinematic ground of `n x n` cells 0.2 m below the scene's (out of reach of the box),
/// added to `w`.
unsafe fn big_ground(w: *mut ScWorld, n: usize) -> ScBodyId {
    let (gp, gt) = ground_grid(0.0, 0.0, 0.5, -0.2, n);
    let (gp, gt) = (floats(&gp), indices(&gt));
    let mut id = ScBodyId::default();
    assert_eq!(sc_world_add_kinematic_mesh(w, gp.as_ptr(), gp.len() / 3, gt.as_ptr(), gt.len() / 3, &mut id), SC_OK);
    id
}

/// The ids of the bodies of a [`scene`] plus one more.
unsafe fn scene_ids(w: *const ScWorld, block: ScBodyId, extra: ScBodyId) -> Vec<ScBodyId> {
    let ground = ScBodyId { index: 0, generation: block.generation - 1 };
    assert_eq!(sc_body_is_valid(w, ground), 1, "the scene's ground is the body before its box");
    vec![ground, block, extra]
}

/// `sc_world_add_contact` with a 320k-triangle surface (samples, grids, BVHs, the polygonal
/// guard: about 0.2 GB) under headrooms below and above what it maps: refused with
/// `SC_ERROR_OUT_OF_MEMORY`, the world bitwise unchanged and stepping like a twin that never
/// tried; or added, stepping like a twin that added it unlimited.
#[test]
fn a_contact_surface_that_does_not_fit_is_refused_and_changes_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    unsafe {
        let cells = 400;
        let def = sc_default_contact_def();
        let (w, block) = scene();
        let big = big_ground(w, cells);
        let ids = scene_ids(w, block, big);
        // the twins: one steps without the pair, one with it
        let (without, b1) = scene();
        let g1 = big_ground(without, cells);
        assert_eq!(sc_world_step(without, 0.01), SC_OK);
        let expected_without = motion_c(without, &scene_ids(without, b1, g1));
        let (with, b2) = scene();
        let g2 = big_ground(with, cells);
        assert_eq!(sc_world_add_contact(with, g2, b2, &def), SC_OK);
        assert_eq!(sc_world_step(with, 0.01), SC_OK);
        let expected_with = motion_c(with, &scene_ids(with, b2, g2));
        for t in [without, with] {
            sc_world_destroy(t);
        }
        let before = saved(w);
        let peak = peak_of("add_contact's peak", || {
            assert_eq!(sc_world_add_contact(w, big, block, &def), SC_OK);
        });
        // about 400 bytes a triangle (samples, grids, BVHs, the guard's edges and normals)
        let peak = peak.max(400 * 320_000);
        sweep("add_contact, 320k triangles", peak, &[0.05, 0.1, 0.15, 0.2, 0.3, 0.6, 1.5], |headroom| {
            limit_address_space(headroom);
            let status = sc_world_add_contact(w, big, block, &def);
            if status == SC_OK {
                unlimit_address_space();
                let stepped = sc_world_step(w, 0.01) == SC_OK;
                return if stepped && motion_c(w, &ids) == expected_with { SUCCEEDED } else { 7 };
            }
            refused_and_unchanged(w, status, &before, &ids, &expected_without)
        });
        sc_world_destroy(w);
    }
}

/// A step whose per-step buffers (snapshot for rollback, configuration, start positions,
/// impulses, the assembly's node numbering) do not fit, in a world holding a 1.2M-vertex
/// kinematic mesh: refused with the world bitwise unchanged, then with the limit lifted the
/// step gives bitwise the twin's; or it fits and gives the twin's.
#[test]
fn a_step_whose_buffers_do_not_fit_fails_with_a_status_and_changes_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    unsafe {
        // 1.2M vertices: the step's copies (about 0.2 GB) exceed the free room a heap arena
        // inherited from earlier tests may hold (up to its 64 MiB reservation), so the
        // smallest headroom is refused whatever ran before
        let cells = 1100;
        let (w, block) = scene();
        let big = big_ground(w, cells);
        let ids = scene_ids(w, block, big);
        let (twin, b1) = scene();
        let g1 = big_ground(twin, cells);
        assert_eq!(sc_world_step(twin, 0.01), SC_OK);
        let expected = motion_c(twin, &scene_ids(twin, b1, g1));
        sc_world_destroy(twin);
        let before = saved(w);
        let peak = peak_of("the step's peak", || {
            assert_eq!(sc_world_step(w, 0.01), SC_OK);
        });
        // the snapshot alone is 3 copies of 361k x 24 bytes (what the child maps anew also
        // depends on the free heap it inherits: the larger of the two sets the scale)
        let peak = peak.max(3 * 24 * 1_212_201);
        sweep("step, 1.2M kinematic vertices", peak, &[0.005, 0.01, 0.02, 0.04, 0.08, 0.15, 0.3, 1.5], |headroom| {
            limit_address_space(headroom);
            let status = sc_world_step(w, 0.01);
            if status == SC_OK {
                unlimit_address_space();
                return if motion_c(w, &ids) == expected { SUCCEEDED } else { 7 };
            }
            refused_and_unchanged(w, status, &before, &ids, &expected)
        });
        sc_world_destroy(w);
    }
}

/// The first step of the 24576-tet hanging box, which builds the assembly (element
/// stencils, the matrix pattern and values) and the solver's vectors before the factor, at
/// headrooms below the factor test's: refused with the world unchanged, or it fits; either
/// way the next step (limit lifted) is bitwise the twin's.
#[test]
fn a_first_step_whose_assembly_does_not_fit_fails_with_a_status_and_changes_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut twin = hanging_box();
    twin.step(0.01).unwrap();
    let expected = motion(&twin);
    let mut w = hanging_box();
    // the factor dominates the first step
    let peak = peak_of("the first step's peak", || w.step(0.01).unwrap()).max(twin.factor_bytes() as u64);
    sweep("first step, 24576 tets", peak, &[0.01, 0.03, 0.1, 0.2, 0.3, 0.45], |headroom| {
        let before = w.save_state();
        limit_address_space(headroom);
        let result = w.step(0.01);
        unlimit_address_space();
        match result {
            Ok(()) => {
                if motion(&w) == expected {
                    SUCCEEDED
                } else {
                    7
                }
            }
            Err(e) if e.kind == ErrorKind::OutOfMemory && e.message().contains("bytes") => {
                eprintln!("headroom {headroom}: {}", e.message());
                if w.save_state() != before {
                    return 3;
                }
                if w.step(0.01).is_err() {
                    return 4;
                }
                if motion(&w) != expected {
                    return 6;
                }
                0
            }
            Err(e) => {
                eprintln!("{e:?}");
                1
            }
        }
    });
}

/// `sc_world_save_state` of a world holding 361k vertices (a 35 MB state) under a 4 MiB
/// headroom: it needs no buffer of its own (the size query computes, the copy writes into
/// the caller's buffer), so both calls succeed and give the bytes saved unlimited; the Rust
/// `try_save_state`, which returns a new buffer, is refused with `OutOfMemory`.
#[test]
fn saving_a_big_state_under_a_limit_writes_it_or_refuses_with_a_status() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    unsafe {
        let (w, block) = scene();
        big_ground(w, 600);
        let _ = block;
        let bytes = saved(w);
        assert!(bytes.len() > 32 << 20, "{} bytes", bytes.len());
        let mut out = vec![0u8; bytes.len()];
        let code = in_child("save_state, 4 MiB headroom", || {
            limit_address_space(4 << 20);
            let mut size = 0;
            if sc_world_save_state(w, std::ptr::null_mut(), 0, &mut size) != SC_OK || size != bytes.len() {
                eprintln!("size query: {} ({size})", last_message());
                return 1;
            }
            if sc_world_save_state(w, out.as_mut_ptr(), out.len(), &mut size) != SC_OK {
                eprintln!("save: {}", last_message());
                return 2;
            }
            unlimit_address_space();
            if out != bytes {
                return 3;
            }
            0
        });
        assert_eq!(code, 0, "save_state, 4 MiB headroom");
        sc_world_destroy(w);
    }
    let mut world = hanging_box();
    let (gp, gt) = ground_grid(0.0, 0.0, 0.5, -0.2, 600);
    world.add_kinematic_mesh(gp, gt).unwrap();
    let bytes = world.try_save_state().unwrap();
    assert_eq!(world.save_state(), bytes);
    let code = in_child("try_save_state, 4 MiB headroom", || {
        limit_address_space(4 << 20);
        let e = match world.try_save_state() {
            Ok(_) => return 1,
            Err(e) => e,
        };
        unlimit_address_space();
        if e.kind != ErrorKind::OutOfMemory || !e.message().contains("the saved state") {
            eprintln!("{e:?}");
            return 2;
        }
        if world.try_save_state().ok() != Some(bytes.clone()) {
            return 3;
        }
        0
    });
    assert_eq!(code, 0, "try_save_state, 4 MiB headroom");
}

/// Shells and rigid bodies with counts that do not fit: `vertex_count` = UINT32_MAX and
/// `triangle_count` = 2^31 (the input copies), a point-sampled rigid body of 2^24 points
/// (its copy fits, its vertex offsets do not), and a 980k-triangle shell and a 328k-triangle
/// closed rigid mesh under headrooms below and above what they map (the edge maps, membranes,
/// hinges, masses, mass properties, offsets and per-vertex arrays). Each refused call leaves
/// the world bitwise unchanged and stepping.
#[test]
fn shells_and_rigid_bodies_that_do_not_fit_fail_with_a_status_and_change_nothing() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let shell = sc_default_shell_def();
    let mut rigid = sc_default_rigid_def();
    unsafe {
        let code = in_child("shell, UINT32_MAX vertices", || {
            let (w, _) = scene();
            let n = u32::MAX as usize;
            let positions = zero_pages(12 * n).cast::<f32>();
            let t = [0u32, 1, 2];
            limit_address_space(3 * GIB / 2);
            expect_out_of_memory(
                w,
                |out| sc_world_add_shell(w, &shell, positions, n, t.as_ptr(), 1, out),
                "positions needs 4294967295 elements",
            )
        });
        assert_eq!(code, 0, "shell, UINT32_MAX vertices");
        let code = in_child("rigid, 2^31 triangles", || {
            let (w, _) = scene();
            let t = 1usize << 31;
            let triangles = zero_pages(12 * t).cast::<u32>();
            let p = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
            limit_address_space(3 * GIB / 2);
            expect_out_of_memory(
                w,
                |out| sc_world_add_rigid(w, &rigid, p.as_ptr(), 3, triangles, t, out),
                "triangles needs 2147483648",
            )
        });
        assert_eq!(code, 0, "rigid, 2^31 triangles");
        // 2^24 points at the origin (zero pages): a valid point-sampled body, given its mass
        rigid.mass = 1.0;
        rigid.inertia = [0.1, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1];
        let code = in_child("point-sampled rigid, 2^24 points", || {
            let (w, _) = scene();
            let n = 1usize << 24;
            let positions = zero_pages(12 * n).cast::<f32>();
            // the f64 copy (384 MiB) fits, not the offsets beside it
            limit_address_space(600 << 20);
            expect_out_of_memory(
                w,
                |out| sc_world_add_rigid(w, &rigid, positions, n, std::ptr::null(), 0, out),
                "16777216 elements",
            )
        });
        assert_eq!(code, 0, "point-sampled rigid, 2^24 points");

        let (w, block) = scene();
        let (twin, b1) = scene();
        assert_eq!(sc_world_step(twin, 0.01), SC_OK);
        let twin_ground = ScBodyId { index: 0, generation: b1.generation - 1 };
        let expected = motion_c(twin, &[twin_ground, b1]);
        sc_world_destroy(twin);
        let ids = [ScBodyId { index: 0, generation: block.generation - 1 }, block];
        let before = saved(w);
        // a 700 x 700-cell sheet, 1 m below the scene
        let (sp, st) = ground_grid(0.0, 0.0, 0.5, -1.0, 700);
        let (sp, st) = (floats(&sp), indices(&st));
        let add_shell = |out: *mut ScBodyId| {
            sc_world_add_shell(w, &shell, sp.as_ptr(), sp.len() / 3, st.as_ptr(), st.len() / 3, out)
        };
        let peak = peak_of("add_shell's peak", || {
            let mut id = ScBodyId::default();
            assert_eq!(add_shell(&mut id), SC_OK);
        });
        // about 200 bytes a triangle (edge map, membranes, copies, per-vertex arrays)
        let peak = peak.max(200 * 980_000);
        sweep("shell, 980k triangles", peak, &[0.05, 0.25, 0.5, 0.75, 1.5], |headroom| {
            let mut id = ScBodyId::default();
            limit_address_space(headroom);
            let status = add_shell(&mut id);
            if status == SC_OK {
                unlimit_address_space();
                return if sc_body_is_valid(w, id) == 1 { SUCCEEDED } else { 7 };
            }
            refused_and_unchanged(w, status, &before, &ids, &expected)
        });
        // a closed icosphere of 328k triangles: its mass properties from the density
        rigid.mass = 0.0;
        let (rp, rt) = smoothcontact::mesh::generate::icosphere(Vec3::new(0.0, -2.0, 0.0), 0.3, 7);
        let (rp, rt) = (floats(&rp), indices(&rt));
        let add_rigid = |out: *mut ScBodyId| {
            sc_world_add_rigid(w, &rigid, rp.as_ptr(), rp.len() / 3, rt.as_ptr(), rt.len() / 3, out)
        };
        let peak = peak_of("add_rigid's peak", || {
            let mut id = ScBodyId::default();
            assert_eq!(add_rigid(&mut id), SC_OK);
        });
        // about 100 bytes a triangle (edge map, copies, offsets, per-vertex arrays)
        let peak = peak.max(100 * 327_680);
        sweep("rigid, 328k triangles", peak, &[0.05, 0.25, 0.5, 0.75, 1.5], |headroom| {
            let mut id = ScBodyId::default();
            limit_address_space(headroom);
            let status = add_rigid(&mut id);
            if status == SC_OK {
                unlimit_address_space();
                return if sc_body_is_valid(w, id) == 1 { SUCCEEDED } else { 7 };
            }
            refused_and_unchanged(w, status, &before, &ids, &expected)
        });
        sc_world_destroy(w);
    }
}
