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

/// Sets the soft address-space limit to `headroom` bytes above what is mapped now.
fn limit_address_space(headroom: u64) {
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
