/* A random-operation fuzzer over the whole C API.
 *
 *   fuzz_api [--seed N] [--calls M] [--verbose]
 *
 * Each call is drawn at random (seeded, reproducible): create/destroy worlds, add solids,
 * shells, rigid boxes (and their transforms and velocities), kinematic meshes and kinematic
 * point sets (valid, degenerate, NaN/inf/huge
 * coordinates, bad indices, bad defs), ask a body's kind, remove bodies,
 * declare/remove contact pairs (one by one and in groups), step with dt from 5e-324 s to
 * 1e9 s (and NaN, inf, <= 0),
 * set/get positions, velocities, forces, animated sets and targets, gravity, save/restore
 * state (valid, truncated, corrupted, stale), standalone implicit surfaces. Bodies are named
 * by live, stale (removed), foreign (another world's) and forged ids; pointers may be NULL
 * and counts wrong.
 *
 * Three oracles, checked after every call:
 *  1. Status precedence: the generator knows which faults it put into a call (at most a few)
 *     and expects the status of the first in the contract's order (docs/API.md): NULL
 *     pointers, handles, def cookies, argument values, mesh contents. A call without faults
 *     must succeed (a step may also fail to converge). Never SC_ERROR_INTERNAL; a failure
 *     has a message, a success an empty one; failed calls clear their out-parameters.
 *  2. Nothing changed on failure: the world's saved state (every position, velocity,
 *     impulse, animated target, contact memory and the step stats, in f64) is byte-equal
 *     before and after a failed call.
 *  3. A twin world receives only the calls that succeeded (with its own ids); they must
 *     succeed there too, and the two worlds' positions, velocities and impulses must stay
 *     bitwise equal, and finite as floats.
 *
 * On the first violation it prints the seed, the call number and what was wrong, and exits
 * 1. A summary of the statuses seen goes to stdout. ctest runs a fixed budget; long runs:
 *   for s in 1 2 3 4; do ./fuzz_api --seed $s --calls 250000; done
 */
#include "smoothcontact.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "box_mesh.h"

/* ---- random numbers (splitmix64) ---- */
static uint64_t rng_state;
static uint64_t next_u64(void) {
  uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static uint32_t below(uint32_t n) { return (uint32_t)(next_u64() % n); }
static int chance(uint32_t percent) { return below(100) < percent; }
static double uniform(double lo, double hi) {
  return lo + (hi - lo) * ((double)(next_u64() >> 11) / 9007199254740992.0);
}

/* ---- run bookkeeping ---- */
static uint64_t seed = 1, call_number = 0;
static int verbose = 0;
static unsigned long status_counts[16];
static char what[512]; /* the current call, in words */

static void violation(const char *fmt, const char *detail) {
  printf("FUZZ FAILURE seed %llu call %llu: %s\n  ", (unsigned long long)seed,
         (unsigned long long)call_number, what);
  printf(fmt, detail);
  printf("\n  last error message: \"%s\"\n", sc_last_error_message());
  exit(1);
}

/* Fault categories, in the contract's order of precedence; the expected status of a call is
 * that of its first fault. */
enum { F_NULL = 1, F_HANDLE = 2, F_COOKIE = 4, F_VALUE = 8, F_MESH = 16 };
/* What a call without faults may return besides SC_OK. */
enum { MAY_NOTHING = 0, MAY_NOT_CONVERGE = 1, MAY_REFUSE = 2 };

static ScStatus expected_status(unsigned faults) {
  if (faults & F_NULL) return SC_ERROR_NULL_ARGUMENT;
  if (faults & F_HANDLE) return SC_ERROR_INVALID_HANDLE;
  if (faults & F_COOKIE) return SC_ERROR_UNINITIALIZED_DEF;
  if (faults & F_VALUE) return SC_ERROR_INVALID_ARGUMENT;
  if (faults & F_MESH) return SC_ERROR_INVALID_MESH;
  return SC_OK;
}

/* Checks the status of a call against its faults; returns whether it succeeded. */
static int check_status(ScStatus got, unsigned faults, int may) {
  const char *msg = sc_last_error_message();
  if (got < 16) ++status_counts[got];
  if (msg == NULL) violation("%ssc_last_error_message() is NULL", "");
  if (got == SC_ERROR_INTERNAL) violation("SC_ERROR_INTERNAL%s", "");
  ScStatus want = expected_status(faults);
  int allowed = got == want;
  if (!allowed && want == SC_OK) {
    allowed = ((may & MAY_NOT_CONVERGE) && got == SC_ERROR_SOLVER_FAILED) ||
              ((may & MAY_REFUSE) && got == SC_ERROR_INVALID_ARGUMENT);
  }
  if (!allowed) {
    static char buf[160];
    snprintf(buf, sizeof buf, "returned %u (%s), expected %u (%s)", (unsigned)got,
             sc_status_string(got), (unsigned)want, sc_status_string(want));
    violation("%s", buf);
  }
  if (got != SC_OK && msg[0] == '\0') violation("%sa failure without a message", "");
  if (got == SC_OK && msg[0] != '\0') violation("a success with the message \"%s\"", msg);
  if (verbose) printf("%llu %s -> %s\n", (unsigned long long)call_number, what, sc_status_string(got));
  return got == SC_OK;
}

/* ---- the model of a world pair ---- */
#define MAX_BODIES 6
#define MAX_STALE 64

typedef struct Body {
  int live;
  int kinematic;
  int degenerate; /* a kinematic mesh without a triangle of positive area */
  int points_only; /* a kinematic point set: never a contact surface */
  int shell;
  int rigid; /* a rigid box: per-vertex setters and animated lists refused */
  size_t vertex_count;
  size_t animated; /* animated count (a kinematic mesh: every vertex) */
  ScBodyId a, b;   /* its id in world A and in the twin B */
} Body;

typedef struct Pair {
  int declared;
} Pair;

typedef struct Model {
  ScWorld *a, *b;
  Body bodies[MAX_BODIES];
  Pair pairs[MAX_BODIES][MAX_BODIES];
  ScBodyId stale[MAX_STALE]; /* ids of removed bodies and of destroyed worlds (world A side) */
  int stale_count;
  /* the last saved state of each world, and the animated counts when it was taken */
  uint8_t *saved_a, *saved_b;
  size_t saved_size_a, saved_size_b;
  size_t saved_animated[MAX_BODIES];
} Model;

static Model m;

static void remember_stale(ScBodyId id) {
  if (m.stale_count < MAX_STALE) m.stale[m.stale_count++] = id;
  else m.stale[below(MAX_STALE)] = id;
}

/* The saved state of world `w` (malloc'd). */
static uint8_t *save(const ScWorld *w, size_t *size) {
  if (sc_world_save_state(w, NULL, 0, size) != SC_OK) violation("%ssave_state (size) failed", "");
  uint8_t *bytes = malloc(*size ? *size : 1);
  if (!bytes) violation("%sout of memory in the fuzzer", "");
  if (sc_world_save_state(w, bytes, *size, size) != SC_OK) violation("%ssave_state failed", "");
  return bytes;
}

static void new_worlds(void) {
  ScWorldDef def = sc_default_world_def();
  def.thread_count = 1 + below(2);
  if (sc_world_create(&def, &m.a) != SC_OK) violation("%sworld A not created", "");
  def.thread_count = 1 + below(2); /* results do not depend on it */
  if (sc_world_create(&def, &m.b) != SC_OK) violation("%sworld B not created", "");
}

static void destroy_worlds(void) {
  for (int k = 0; k < MAX_BODIES; ++k)
    if (m.bodies[k].live) remember_stale(m.bodies[k].a);
  sc_world_destroy(m.a);
  sc_world_destroy(m.b);
  m.a = m.b = NULL;
  memset(m.bodies, 0, sizeof m.bodies);
  memset(m.pairs, 0, sizeof m.pairs);
  free(m.saved_a);
  free(m.saved_b);
  m.saved_a = m.saved_b = NULL;
}

/* Oracle 3: the twin's bodies are bitwise the same as A's. */
static void compare_twins(void) {
  static float fa[3 * 4096], fb[3 * 4096];
  for (int k = 0; k < MAX_BODIES; ++k) {
    Body *b = &m.bodies[k];
    if (!b->live) continue;
    size_t n = b->vertex_count;
    if (sc_body_is_valid(m.a, b->a) != 1 || sc_body_is_valid(m.b, b->b) != 1)
      violation("%sa live body is not valid", "");
    if (sc_body_is_valid(m.a, b->b) != 0) violation("%sthe twin's id is valid in world A", "");
    ScStatus (*get[3])(const ScWorld *, ScBodyId, float *, size_t) = {
        sc_body_get_positions, sc_body_get_velocities, sc_body_get_contact_impulses};
    for (int g = 0; g < 3; ++g) {
      if (get[g](m.a, b->a, fa, n) != SC_OK || get[g](m.b, b->b, fb, n) != SC_OK)
        violation("%sa getter failed on a live body", "");
      if (memcmp(fa, fb, 3 * n * sizeof(float)) != 0)
        violation("the twin worlds differ (%s)", g == 0 ? "positions" : g == 1 ? "velocities" : "impulses");
      for (size_t i = 0; i < 3 * n; ++i) /* no call leaves state a float cannot hold */
        if (!isfinite(fa[i])) violation("a body holds a non-finite value (%s)", g == 0 ? "position" : "velocity or impulse");
    }
  }
}

/* ---- ids ---- */
typedef struct Target {
  ScBodyId a, b; /* the ids to pass to world A and (if it succeeds) to world B */
  int slot;      /* the live slot, or -1 */
  unsigned fault;
} Target;

static int random_live_slot(void) {
  int live[MAX_BODIES], n = 0;
  for (int k = 0; k < MAX_BODIES; ++k)
    if (m.bodies[k].live) live[n++] = k;
  return n ? live[below((uint32_t)n)] : -1;
}

/* A body id: mostly a live one, else stale, foreign (the twin's) or forged. */
static Target random_target(void) {
  Target t = {{0, 0}, {0, 0}, -1, 0};
  int slot = random_live_slot();
  uint32_t kind = below(100);
  if (slot >= 0 && kind < 80) {
    t.a = m.bodies[slot].a;
    t.b = m.bodies[slot].b;
    t.slot = slot;
    return t;
  }
  t.fault = F_HANDLE;
  if (kind < 88 && m.stale_count > 0) {
    t.a = m.stale[below((uint32_t)m.stale_count)];
  } else if (kind < 94 && slot >= 0) {
    t.a = m.bodies[slot].b; /* world B's id in world A */
  } else {
    t.a.index = below(2) ? below(MAX_BODIES + 2) : (uint32_t)next_u64();
    t.a.generation = below(4) == 0 ? 0 : (uint32_t)next_u64();
    if (sc_body_is_valid(m.a, t.a)) { /* forged onto a live body by chance: not a fault */
      for (int k = 0; k < MAX_BODIES; ++k)
        if (m.bodies[k].live && m.bodies[k].a.index == t.a.index &&
            m.bodies[k].a.generation == t.a.generation) {
          t.b = m.bodies[k].b;
          t.slot = k;
        }
      t.fault = 0;
    }
  }
  return t;
}

/* ---- values ---- */
static float nasty_float(void) {
  switch (below(4)) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    default: return -NAN;
  }
}

/* A finite value of any size: tiny, ordinary, huge, subnormal. */
static float any_finite(void) {
  switch (below(6)) {
    case 0: return 0.0f;
    case 1: return (float)uniform(-1e-30, 1e-30);
    case 2: return 1e-45f;
    case 3: return (float)uniform(-3e38, 3e38);
    default: return (float)uniform(-2.0, 2.0);
  }
}

/* Fills `n` points; with `bad` one coordinate is NaN or inf (then returns F_VALUE). */
static unsigned fill_points(float *p, size_t n, int bad, int wild) {
  for (size_t i = 0; i < 3 * n; ++i) p[i] = wild ? any_finite() : (float)uniform(-0.5, 0.5);
  if (bad && n > 0) {
    p[below((uint32_t)(3 * n))] = nasty_float();
    return F_VALUE;
  }
  return 0;
}

/* ---- the calls ---- */
static float buf_a[3 * 4096], buf_b[3 * 4096];
static uint32_t idx[4 * 4096];

static int free_slot(void) {
  for (int k = 0; k < MAX_BODIES; ++k)
    if (!m.bodies[k].live) return k;
  return -1;
}

static uint8_t *before;
static size_t before_size;

static void snapshot_a(void) {
  free(before);
  before = save(m.a, &before_size);
}

/* After a call on A with status `st`: the oracles 1 and 2. */
static int after_a(ScStatus st, unsigned faults, int may) {
  int ok = check_status(st, faults, may);
  if (!ok) {
    size_t size;
    uint8_t *now = save(m.a, &size);
    if (size != before_size || memcmp(now, before, size) != 0)
      violation("%sa failed call changed the world's saved state", "");
    free(now);
  }
  return ok;
}

static void twin_must_succeed(ScStatus st) {
  if (st != SC_OK) {
    static char buf[160];
    snprintf(buf, sizeof buf, "succeeded in world A, returned %s in the twin", sc_status_string(st));
    violation("%s", buf);
  }
}

static void op_add_solid(void) {
  int slot = free_slot();
  int cells = 1 + below(2);
  double lo[3] = {uniform(-0.3, 0.3), uniform(0.0, 0.3), uniform(-0.3, 0.3)};
  double hi[3] = {lo[0] + 0.1, lo[1] + 0.1, lo[2] + 0.1};
  BoxMesh box;
  if (box_mesh_make(&box, lo, hi, cells, cells, cells) != 0) violation("%sfuzzer out of memory", "");
  unsigned faults = 0;
  ScSolidDef def = sc_default_solid_def();
  def.youngs_modulus = chance(20) ? uniform(1.0, 1e9) : 1e5;
  const float *positions = box.positions;
  const uint32_t *tets = box.tets;
  size_t vcount = box.vertex_count, tcount = box.tet_count;
  ScBodyId out = {0, 0}, *outp = &out;
  const ScSolidDef *defp = &def;
  ScWorld *world = m.a;
  /* faults: none, or one or two at random */
  int nf = chance(60) ? 0 : 1 + below(2);
  for (int f = 0; f < nf; ++f) {
    switch (below(9)) {
      case 0: world = NULL; faults |= F_NULL; break;
      case 1: defp = NULL; faults |= F_NULL; break;
      case 2: positions = NULL; faults |= F_NULL; break;
      case 3: outp = NULL; faults |= F_NULL; break;
      case 4: def.internal_cookie = 0; faults |= F_COOKIE; break;
      case 5: def.density = chance(50) ? -1.0 : NAN; faults |= F_VALUE; break;
      case 6: box.positions[below((uint32_t)(3 * vcount))] = nasty_float(); faults |= F_VALUE; break;
      case 7: box.tets[below((uint32_t)(4 * tcount))] = (uint32_t)vcount + below(5); faults |= F_MESH; break;
      default: { /* a flat tet: its fourth corner onto the first */
        uint32_t t = below((uint32_t)tcount);
        box.tets[4 * t + 3] = box.tets[4 * t];
        faults |= F_MESH;
      }
    }
  }
  if (slot < 0 && faults == 0) { /* the model is full: refuse it ourselves, without a fault */
    box_mesh_free(&box);
    return;
  }
  snprintf(what, sizeof what, "sc_world_add_solid(%s, def%s, %zu vertices, %zu tets, out%s) faults %u",
           world ? "A" : "NULL", defp ? "" : "=NULL", vcount, tcount, outp ? "" : "=NULL", faults);
  ScStatus st = sc_world_add_solid(world, defp, positions, vcount, tets, tcount, outp);
  if (outp && st != SC_OK && (out.index != 0 || out.generation != 0))
    violation("%sout_body not cleared on failure", "");
  if (after_a(st, faults, MAY_NOTHING)) {
    ScBodyId out_b;
    twin_must_succeed(sc_world_add_solid(m.b, defp, positions, vcount, tets, tcount, &out_b));
    Body *b = &m.bodies[slot];
    memset(b, 0, sizeof *b);
    b->live = 1;
    b->vertex_count = vcount;
    b->a = out;
    b->b = out_b;
    for (int k = 0; k < MAX_BODIES; ++k) m.pairs[slot][k].declared = m.pairs[k][slot].declared = 0;
  }
  box_mesh_free(&box);
}

/* A kinematic mesh or (shell = 1) a shell: a grid of cells x cells squares. */
static void op_add_sheet(int shell) {
  int slot = free_slot();
  int cells = 1 + below(3);
  size_t vcount = (size_t)(cells + 1) * (size_t)(cells + 1), tcount = 2 * (size_t)cells * (size_t)cells;
  float *p = buf_a;
  double h = uniform(-0.1, 0.1), half = uniform(0.2, 1.0);
  int degenerate = chance(10);
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) {
      float *q = p + 3 * (j * (cells + 1) + i);
      q[0] = degenerate ? 0.0f : (float)(-half + 2 * half * i / cells);
      q[1] = (float)h;
      q[2] = degenerate ? 0.0f : (float)(-half + 2 * half * j / cells);
    }
  uint32_t *t = idx;
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      uint32_t v00 = (uint32_t)(j * (cells + 1) + i), v10 = v00 + 1, v01 = v00 + (uint32_t)cells + 1,
               v11 = v01 + 1;
      uint32_t tri[6] = {v00, v01, v10, v10, v01, v11}; /* facing +y */
      memcpy(t, tri, sizeof tri);
      t += 6;
    }
  unsigned faults = 0;
  ScShellDef def = sc_default_shell_def();
  const ScShellDef *defp = &def;
  if (shell && degenerate) faults |= F_MESH; /* a shell triangle needs an area */
  if (shell && chance(10)) { def.internal_cookie = 0; faults |= F_COOKIE; }
  if (shell && chance(10)) { def.thickness = chance(50) ? 0.0 : (double)NAN; faults |= F_VALUE; }
  if (shell && chance(5)) { defp = NULL; faults |= F_NULL; }
  if (shell && chance(20)) def.bending_stiffness = chance(50) ? 0.0 : 1e-2;
  ScWorld *world = m.a;
  const float *positions = p;
  const uint32_t *triangles = idx;
  ScBodyId out = {0, 0}, *outp = &out;
  int nf = chance(60) ? 0 : 1 + below(2);
  for (int f = 0; f < nf; ++f) {
    switch (below(7)) {
      case 0: world = NULL; faults |= F_NULL; break;
      case 1: positions = NULL; faults |= F_NULL; break;
      case 2: triangles = NULL; faults |= F_NULL; break;
      case 3: outp = NULL; faults |= F_NULL; break;
      case 4: p[below((uint32_t)(3 * vcount))] = nasty_float(); faults |= F_VALUE; break;
      case 5: idx[below((uint32_t)(3 * tcount))] = (uint32_t)vcount + below(3); faults |= F_MESH; break;
      default: { /* a repeated corner */
        uint32_t k = below((uint32_t)tcount);
        idx[3 * k + 1] = idx[3 * k];
        faults |= F_MESH;
      }
    }
  }
  if (slot < 0 && faults == 0) return;
  snprintf(what, sizeof what, "%s(%s, %zu vertices, %zu triangles%s) faults %u",
           shell ? "sc_world_add_shell" : "sc_world_add_kinematic_mesh", world ? "A" : "NULL", vcount, tcount,
           degenerate ? ", all at one point" : "", faults);
  ScStatus st = shell ? sc_world_add_shell(world, defp, positions, vcount, triangles, tcount, outp)
                      : sc_world_add_kinematic_mesh(world, positions, vcount, triangles, tcount, outp);
  if (outp && st != SC_OK && (out.index != 0 || out.generation != 0))
    violation("%sout_body not cleared on failure", "");
  if (after_a(st, faults, MAY_NOTHING)) {
    ScBodyId out_b;
    twin_must_succeed(shell ? sc_world_add_shell(m.b, defp, positions, vcount, triangles, tcount, &out_b)
                            : sc_world_add_kinematic_mesh(m.b, positions, vcount, triangles, tcount, &out_b));
    Body *b = &m.bodies[slot];
    memset(b, 0, sizeof *b);
    b->live = 1;
    b->kinematic = !shell;
    b->shell = shell;
    b->degenerate = degenerate;
    b->vertex_count = vcount;
    b->animated = shell ? 0 : vcount;
    b->a = out;
    b->b = out_b;
    for (int k = 0; k < MAX_BODIES; ++k) m.pairs[slot][k].declared = m.pairs[k][slot].declared = 0;
  }
}

/* A kinematic point set of 1..64 points. */
static void op_add_points(void) {
  int slot = free_slot();
  size_t n = 1 + below(64);
  unsigned faults = 0;
  for (size_t i = 0; i < 3 * n; ++i) buf_a[i] = (float)uniform(-0.5, 0.5);
  ScWorld *world = m.a;
  const float *positions = buf_a;
  size_t count = n;
  ScBodyId out = {0, 0}, *outp = &out;
  if (chance(5)) { world = NULL; faults |= F_NULL; }
  if (chance(5)) { positions = NULL; faults |= F_NULL; }
  if (chance(5)) { outp = NULL; faults |= F_NULL; }
  if (chance(5)) { count = 0; faults |= F_VALUE; if (!positions) faults &= ~F_NULL; }
  if (chance(8)) { buf_a[below((uint32_t)(3 * n))] = nasty_float(); faults |= F_VALUE; }
  if (!world) faults |= F_NULL;
  if (!outp) faults |= F_NULL;
  if (slot < 0 && faults == 0) return;
  snprintf(what, sizeof what, "sc_world_add_kinematic_points(%s, %zu points) faults %u", world ? "A" : "NULL",
           count, faults);
  ScStatus st = sc_world_add_kinematic_points(world, positions, count, outp);
  if (outp && st != SC_OK && (out.index != 0 || out.generation != 0))
    violation("%sout_body not cleared on failure", "");
  if (after_a(st, faults, MAY_NOTHING)) {
    ScBodyId out_b;
    twin_must_succeed(sc_world_add_kinematic_points(m.b, positions, count, &out_b));
    Body *b = &m.bodies[slot];
    memset(b, 0, sizeof *b);
    b->live = 1;
    b->kinematic = 1;
    b->points_only = 1;
    b->vertex_count = count;
    b->animated = count;
    b->a = out;
    b->b = out_b;
    for (int k = 0; k < MAX_BODIES; ++k) m.pairs[slot][k].declared = m.pairs[k][slot].declared = 0;
  }
}

/* A rigid box of 8 corners and 12 outward triangles (density 1000, or given mass
 * properties), with faults: NULLs, cookie, bad values, NaN corners, bad indices, a missing
 * triangle (open: the density needs a closed mesh). */
static void op_add_rigid(void) {
  static const uint32_t cube[36] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                    2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  int slot = free_slot();
  double lo[3] = {uniform(-0.3, 0.3), uniform(0.0, 0.3), uniform(-0.3, 0.3)}, e = uniform(0.05, 0.15);
  for (int k = 0; k < 8; ++k)
    for (int r = 0; r < 3; ++r) buf_a[3 * k + r] = (float)(lo[r] + ((k >> r) & 1) * e);
  memcpy(idx, cube, sizeof cube);
  size_t tcount = 12;
  unsigned faults = 0;
  ScRigidDef def = sc_default_rigid_def();
  if (chance(20)) { /* given mass properties */
    def.mass = 1.0;
    for (int r = 0; r < 3; ++r) def.center_of_mass[r] = lo[r] + e / 2, def.inertia[4 * r] = e * e / 6;
  }
  const ScRigidDef *defp = &def;
  ScWorld *world = m.a;
  const float *positions = buf_a;
  const uint32_t *triangles = idx;
  ScBodyId out = {0, 0}, *outp = &out;
  int nf = chance(60) ? 0 : 1 + below(2);
  for (int f = 0; f < nf; ++f) {
    switch (below(9)) {
      case 0: world = NULL; faults |= F_NULL; break;
      case 1: defp = NULL; faults |= F_NULL; break;
      case 2: positions = NULL; faults |= F_NULL; break;
      case 3: outp = NULL; faults |= F_NULL; break;
      case 4: def.internal_cookie = 0; faults |= F_COOKIE; break;
      case 5: def.damping = chance(50) ? -1.0 : NAN; faults |= F_VALUE; break;
      case 6: buf_a[below(24)] = nasty_float(); faults |= F_VALUE; break;
      case 7: idx[below(36)] = 8 + below(3); break; /* a fault if the call sees it: below */
      default:
        tcount = 11;
        if (def.mass == 0.0) faults |= F_MESH; /* open: given mass properties do not mind */
    }
  }
  /* a bad index is a fault only in the triangles passed: with 11, one in the 12th is not */
  for (size_t k = 0; k < 3 * tcount; ++k)
    if (idx[k] >= 8) faults |= F_MESH;
  if (slot < 0 && faults == 0) return;
  snprintf(what, sizeof what, "sc_world_add_rigid(%s, def%s, 8 vertices, %zu triangles) faults %u",
           world ? "A" : "NULL", defp ? "" : "=NULL", tcount, faults);
  ScStatus st = sc_world_add_rigid(world, defp, positions, 8, triangles, tcount, outp);
  if (outp && st != SC_OK && (out.index != 0 || out.generation != 0))
    violation("%sout_body not cleared on failure", "");
  if (after_a(st, faults, MAY_NOTHING)) {
    ScBodyId out_b;
    twin_must_succeed(sc_world_add_rigid(m.b, defp, positions, 8, triangles, tcount, &out_b));
    Body *b = &m.bodies[slot];
    memset(b, 0, sizeof *b);
    b->live = 1;
    b->rigid = 1;
    b->vertex_count = 8;
    b->a = out;
    b->b = out_b;
    for (int k = 0; k < MAX_BODIES; ++k) m.pairs[slot][k].declared = m.pairs[k][slot].declared = 0;
  }
}

/* sc_body_get/set_transform and sc_body_get/set_rigid_velocity on any target: other kinds
 * of body refuse (a value fault), as do quaternions of norm off 1 and non-finite values. */
static void op_rigid_motion(void) {
  Target t = random_target();
  int which = (int)below(4);
  static const char *names[] = {"sc_body_set_transform", "sc_body_set_rigid_velocity", "sc_body_get_transform",
                                "sc_body_get_rigid_velocity"};
  ScWorld *world = chance(5) ? NULL : m.a;
  unsigned faults = (world ? 0u : F_NULL) | t.fault | (t.slot < 0 ? F_HANDLE : 0u);
  float a[4], b[4];
  float *pa = chance(5) ? NULL : a, *pb = chance(5) ? NULL : b;
  if (!pa || !pb) faults |= F_NULL;
  if (which == 0) {
    double angle = uniform(-3.0, 3.0);
    for (int r = 0; r < 3; ++r) a[r] = (float)uniform(-0.5, 0.5);
    b[0] = (float)cos(angle / 2), b[1] = 0.0f, b[2] = (float)sin(angle / 2), b[3] = 0.0f;
    if (chance(10)) { b[0] *= 1.1f; b[2] *= 1.1f; faults |= F_VALUE; }
  } else if (which == 1) {
    for (int r = 0; r < 3; ++r) a[r] = (float)uniform(-1.0, 1.0), b[r] = (float)uniform(-5.0, 5.0);
  }
  if (which < 2 && chance(10)) { (chance(50) ? a : b)[below(3)] = nasty_float(); faults |= F_VALUE; }
  if (t.slot >= 0 && !m.bodies[t.slot].rigid) faults |= F_VALUE;
  snprintf(what, sizeof what, "%s(%s, {%u, %u}) faults %u", names[which], world ? "A" : "NULL", t.a.index,
           t.a.generation, faults);
  ScStatus st;
  switch (which) {
    case 0: st = sc_body_set_transform(world, t.a, pa, pb); break;
    case 1: st = sc_body_set_rigid_velocity(world, t.a, pa, pb); break;
    case 2: st = sc_body_get_transform(world, t.a, pa, pb); break;
    default: st = sc_body_get_rigid_velocity(world, t.a, pa, pb); break;
  }
  if (which >= 2 && st != SC_OK && pa && (a[0] != 0.0f || a[1] != 0.0f || a[2] != 0.0f))
    violation("%sthe out-parameters were not cleared on failure", "");
  if (after_a(st, faults, MAY_NOTHING) && which < 2)
    twin_must_succeed(which == 0 ? sc_body_set_transform(m.b, t.b, pa, pb)
                                 : sc_body_set_rigid_velocity(m.b, t.b, pa, pb));
}

/* sc_body_get_kind: the kind the model knows, or a refusal with out_kind cleared. */
static void op_get_kind(void) {
  Target t = random_target();
  ScWorld *world = chance(5) ? NULL : m.a;
  unsigned faults = (world ? 0 : F_NULL) | t.fault;
  if (t.slot < 0) faults |= F_HANDLE;
  ScBodyKind kind = 77, *outp = chance(5) ? NULL : &kind;
  if (!outp) faults |= F_NULL;
  snprintf(what, sizeof what, "sc_body_get_kind(%s, {%u, %u}) faults %u", world ? "A" : "NULL", t.a.index,
           t.a.generation, faults);
  ScStatus st = sc_body_get_kind(world, t.a, outp);
  if (outp && st != SC_OK && kind != SC_BODY_SOLID) violation("%sout_kind not cleared on failure", "");
  if (after_a(st, faults, MAY_NOTHING)) {
    const Body *b = &m.bodies[t.slot];
    ScBodyKind want = b->points_only ? SC_BODY_KINEMATIC_POINTS
                      : b->shell     ? SC_BODY_SHELL
                      : b->rigid     ? SC_BODY_RIGID
                      : b->kinematic ? SC_BODY_KINEMATIC_MESH
                                     : SC_BODY_SOLID;
    if (kind != want) violation("%sthe kind differs from the model's", "");
  }
}

static void op_remove_body(void) {
  Target t = random_target();
  ScWorld *world = chance(5) ? NULL : m.a;
  unsigned faults = (world ? 0 : F_NULL) | t.fault;
  if (t.slot < 0 && !t.fault) t.fault = faults |= F_HANDLE;
  snprintf(what, sizeof what, "sc_world_remove_body(%s, {%u, %u}) faults %u", world ? "A" : "NULL",
           t.a.index, t.a.generation, faults);
  ScStatus st = sc_world_remove_body(world, t.a);
  if (after_a(st, faults, MAY_NOTHING)) {
    twin_must_succeed(sc_world_remove_body(m.b, t.b));
    remember_stale(t.a);
    m.bodies[t.slot].live = 0;
    for (int k = 0; k < MAX_BODIES; ++k) m.pairs[t.slot][k].declared = m.pairs[k][t.slot].declared = 0;
  }
}

static void op_add_contact(void) {
  Target s = random_target(), p = random_target();
  ScContactDef def = sc_default_contact_def();
  if (chance(30)) def.friction = uniform(0.0, 1.0);
  if (chance(20)) def.surface = SC_SURFACE_POLYGONAL;
  const ScContactDef *defp = &def;
  ScWorld *world = m.a;
  unsigned faults = s.fault | p.fault;
  if (s.slot < 0 || p.slot < 0) faults |= F_HANDLE;
  if (chance(5)) { world = NULL; faults |= F_NULL; }
  if (chance(5)) { defp = NULL; faults |= F_NULL; }
  if (chance(5)) { def.internal_cookie = 0; faults |= F_COOKIE; }
  if (chance(5)) { def.radius_multiplier = chance(50) ? 0.0 : (double)NAN; faults |= F_VALUE; }
  if (chance(3)) { def.surface = 7; faults |= F_VALUE; }
  if (!(faults & (F_HANDLE))) {
    Body *bs = &m.bodies[s.slot], *bp = &m.bodies[p.slot];
    /* a body with itself: a self pair for solids and shells, refused for the others */
    if ((s.slot == p.slot && (bs->kinematic || bs->rigid)) || (bs->kinematic && bp->kinematic) ||
        bs->points_only || m.pairs[s.slot][p.slot].declared)
      faults |= F_VALUE;
    else if (bs->degenerate)
      faults |= F_MESH;
  }
  snprintf(what, sizeof what, "sc_world_add_contact(%s, {%u, %u}, {%u, %u}, def%s) faults %u",
           world ? "A" : "NULL", s.a.index, s.a.generation, p.a.index, p.a.generation,
           defp ? "" : "=NULL", faults);
  ScStatus st = sc_world_add_contact(world, s.a, p.a, defp);
  if (after_a(st, faults, MAY_NOTHING)) {
    twin_must_succeed(sc_world_add_contact(m.b, s.b, p.b, defp));
    m.pairs[s.slot][p.slot].declared = 1;
  }
}

/* A group of 0..5 ids (repeats and bad ids included): the model predicts the pairs it adds
 * (distinct bodies in first-occurrence order, both orders, skipping pairs of two kinematic
 * bodies, point sets as surface and declared pairs) and whether a surface among them cannot
 * be built (a degenerate mesh: SC_ERROR_INVALID_MESH, nothing added). */
static void op_add_contact_group(void) {
  Target t[5];
  ScBodyId ids_a[5], ids_b[5];
  size_t n = below(6), count = n;
  unsigned faults = 0;
  int all_live = 1;
  for (size_t i = 0; i < n; ++i) {
    t[i] = random_target();
    faults |= t[i].fault | (t[i].slot < 0 ? F_HANDLE : 0u);
    all_live &= t[i].slot >= 0;
    ids_a[i] = t[i].a;
    ids_b[i] = t[i].b;
  }
  ScContactDef def = sc_default_contact_def();
  if (chance(30)) def.friction = uniform(0.0, 1.0);
  if (chance(20)) def.surface = SC_SURFACE_POLYGONAL;
  const ScContactDef *defp = &def;
  const ScBodyId *bodies = ids_a;
  ScWorld *world = m.a;
  if (chance(5)) { world = NULL; faults |= F_NULL; }
  if (chance(5)) { defp = NULL; faults |= F_NULL; }
  if (chance(5)) {
    bodies = NULL;
    if (n > 0) faults |= F_NULL;
  }
  int huge = chance(3);
  if (huge) count = chance(50) ? SIZE_MAX : SIZE_MAX / sizeof(ScBodyId) + 1;
  if (chance(5)) { def.internal_cookie = 0; faults |= F_COOKIE; }
  if (chance(5)) { def.radius_multiplier = chance(50) ? 0.0 : (double)NAN; faults |= F_VALUE; }
  if (chance(5)) def.self_contact = 1; /* each solid and shell against itself too */
  if (chance(3)) { def.self_contact = 2 + below(100); faults |= F_VALUE; }
  /* A count no buffer can have is refused after the NULL checks and before the buffer (the
   * handles) is read: before the handles, the cookie and the def's values. */
  if (huge && bodies == NULL) faults |= F_NULL;
  if (huge && !(faults & F_NULL)) faults = F_VALUE;
  int members[5], k = 0, adds[MAX_BODIES][MAX_BODIES];
  memset(adds, 0, sizeof adds);
  if (all_live) { /* predict the pairs */
    for (size_t i = 0; i < n; ++i) {
      int seen = 0;
      for (int j = 0; j < k; ++j) seen |= members[j] == t[i].slot;
      if (!seen) members[k++] = t[i].slot;
    }
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        Body *bs = &m.bodies[members[i]], *bp = &m.bodies[members[j]];
        int self_pair = i == j && def.self_contact == 1 && !bs->kinematic && !bs->rigid;
        if ((i == j && !self_pair) || (bs->kinematic && bp->kinematic) || bs->points_only ||
            m.pairs[members[i]][members[j]].declared)
          continue;
        if (bs->degenerate) faults |= F_MESH;
        adds[members[i]][members[j]] = 1;
      }
  }
  snprintf(what, sizeof what, "sc_world_add_contact_group(%s, %s, %zu ids, def%s, self_contact %u) faults %u",
           world ? "A" : "NULL", bodies ? "ids" : "NULL", count, defp ? "" : "=NULL", def.self_contact, faults);
  ScStatus st = sc_world_add_contact_group(world, bodies, count, defp);
  if (after_a(st, faults, MAY_NOTHING)) {
    twin_must_succeed(sc_world_add_contact_group(m.b, bodies ? ids_b : NULL, count, defp));
    for (int i = 0; i < MAX_BODIES; ++i)
      for (int j = 0; j < MAX_BODIES; ++j)
        if (adds[i][j]) m.pairs[i][j].declared = 1;
  }
}

static void op_remove_contact(void) {
  Target s = random_target(), p = random_target();
  unsigned faults = s.fault | p.fault;
  if (s.slot < 0 || p.slot < 0) faults |= F_HANDLE;
  if (!(faults & F_HANDLE) && !m.pairs[s.slot][p.slot].declared) faults |= F_VALUE;
  snprintf(what, sizeof what, "sc_world_remove_contact(A, {%u, %u}, {%u, %u}) faults %u", s.a.index,
           s.a.generation, p.a.index, p.a.generation, faults);
  ScStatus st = sc_world_remove_contact(m.a, s.a, p.a);
  if (after_a(st, faults, MAY_NOTHING)) {
    twin_must_succeed(sc_world_remove_contact(m.b, s.b, p.b));
    m.pairs[s.slot][p.slot].declared = 0;
  }
}

static void op_step(void) {
  static const double dts[] = {5e-324, 1e-300, 1e-12, 1e-9,  1e-6, 1e-4, 1e-3, 0.01,
                               0.01,   0.01,   0.01,  0.033, 0.1,  1.0,  100.0, 1e9};
  double dt = dts[below(sizeof dts / sizeof dts[0])];
  unsigned faults = 0;
  ScWorld *world = m.a;
  switch (below(25)) {
    case 0: dt = NAN; faults |= F_VALUE; break;
    case 1: dt = INFINITY; faults |= F_VALUE; break;
    case 2: dt = chance(50) ? 0.0 : -0.01; faults |= F_VALUE; break;
    case 3: world = NULL; faults |= F_NULL; break;
    default: break;
  }
  if (dt < 1e-9) faults |= F_VALUE; /* the shortest honoured step (docs/API.md) */
  snprintf(what, sizeof what, "sc_world_step(%s, %g) faults %u", world ? "A" : "NULL", dt, faults);
  ScStatus st = sc_world_step(world, dt);
  if (after_a(st, faults, MAY_NOT_CONVERGE)) twin_must_succeed(sc_world_step(m.b, dt));
}

/* set_positions / set_velocities / set_external_forces / set_animated_positions */
static void op_set_points(void) {
  Target t = random_target();
  int which = (int)below(4);
  static const char *names[] = {"sc_body_set_positions", "sc_body_set_velocities",
                                "sc_body_set_external_forces", "sc_body_set_animated_positions"};
  size_t n = below(30); /* a stale or forged id: any count */
  if (t.slot >= 0) n = which == 3 ? m.bodies[t.slot].animated : m.bodies[t.slot].vertex_count;
  int wild = chance(10), bad = 0;
  if (t.slot >= 0 && (which == 0 || which == 3) && !wild) {
    /* near the current positions (a solid's animated targets follow its list, which the
     * model does not keep: any nearby points do) */
    size_t nv = m.bodies[t.slot].vertex_count;
    if (sc_body_get_positions(m.a, t.a, buf_b, nv) != SC_OK) violation("%sget_positions failed", "");
    double reach = which == 0 ? 1e-3 : 1e-2;
    for (size_t i = 0; i < 3 * n; ++i) buf_a[i] = buf_b[i % (3 * nv)] + (float)uniform(-reach, reach);
  } else {
    fill_points(buf_a, n, 0, wild);
    if (which == 2 && !wild)
      for (size_t i = 0; i < 3 * n; ++i) buf_a[i] *= 10.0f; /* forces of about 10 N */
  }
  if (chance(12) && n > 0) {
    buf_a[below((uint32_t)(3 * n))] = nasty_float();
    bad = 1;
  }
  size_t count = n;
  if (chance(8)) count = chance(50) && n > 0 ? n - 1 : n + 1 + below(3);
  ScWorld *world = chance(4) ? NULL : m.a;
  const float *p = chance(5) ? NULL : buf_a;
  /* the faults, in the order the library checks them */
  unsigned faults = (world ? 0u : F_NULL) | t.fault | (t.slot < 0 ? F_HANDLE : 0u);
  if (which == 2) { /* NULL forces clear them, with count 0 or the vertex count */
    if (p ? count != n : (count != 0 && count != n)) faults |= F_VALUE;
  } else {
    if (!p && count > 0) faults |= F_NULL;
    if (count != n) faults |= F_VALUE;
  }
  if (p && count == n && bad) faults |= F_VALUE;
  if (t.slot >= 0 && m.bodies[t.slot].rigid && which < 2) faults |= F_VALUE; /* names the rigid setter */
  snprintf(what, sizeof what, "%s(%s, {%u, %u}, %s, %zu) faults %u (body has %zu)", names[which],
           world ? "A" : "NULL", t.a.index, t.a.generation, p ? "buffer" : "NULL", count, faults, n);
  ScStatus (*set[4])(ScWorld *, ScBodyId, const float *, size_t) = {
      sc_body_set_positions, sc_body_set_velocities, sc_body_set_external_forces,
      sc_body_set_animated_positions};
  ScStatus st = set[which](world, t.a, p, count);
  if (after_a(st, faults, MAY_NOTHING)) twin_must_succeed(set[which](m.b, t.b, p, count));
}

static void op_set_animated_vertices(void) {
  Target t = random_target();
  unsigned faults = t.fault | (t.slot < 0 ? F_HANDLE : 0);
  size_t n = t.slot >= 0 ? m.bodies[t.slot].vertex_count : 8;
  size_t count = below(4) == 0 ? 0 : below((uint32_t)(n < 6 ? n : 6) + 1);
  /* distinct indices: a random subset in random order */
  for (size_t i = 0; i < n; ++i) idx[i] = (uint32_t)i;
  for (size_t i = 0; i + 1 < n; ++i) {
    size_t j = i + below((uint32_t)(n - i));
    uint32_t s = idx[i];
    idx[i] = idx[j];
    idx[j] = s;
  }
  if (count > n) count = n;
  if (chance(10) && count > 1) { idx[1] = idx[0]; faults |= F_VALUE; }
  if (chance(10) && count > 0) { idx[0] = (uint32_t)n + below(4); faults |= F_VALUE; }
  if (t.slot >= 0 && (m.bodies[t.slot].kinematic || m.bodies[t.slot].rigid)) faults |= F_VALUE;
  const uint32_t *list = idx;
  if (chance(4) && count > 0) { list = NULL; faults |= F_NULL; }
  snprintf(what, sizeof what, "sc_body_set_animated_vertices(A, {%u, %u}, %s, %zu) faults %u",
           t.a.index, t.a.generation, list ? "list" : "NULL", count, faults);
  ScStatus st = sc_body_set_animated_vertices(m.a, t.a, list, count);
  if (after_a(st, faults, MAY_NOTHING)) {
    twin_must_succeed(sc_body_set_animated_vertices(m.b, t.b, list, count));
    m.bodies[t.slot].animated = count;
  }
}

static void op_getters(void) {
  Target t = random_target();
  unsigned faults = t.fault | (t.slot < 0 ? F_HANDLE : 0);
  size_t n = t.slot >= 0 ? m.bodies[t.slot].vertex_count : below(20);
  size_t count = n;
  const ScWorld *world = m.a;
  if (chance(8)) { count = n + 1; faults |= F_VALUE; }
  if (chance(4)) { world = NULL; faults |= F_NULL; }
  int which = (int)below(6);
  /* a sentinel in the output: a failed call must not write it */
  for (size_t i = 0; i < 3 * 4096; ++i) buf_a[i] = 12345.0f;
  float *out = chance(5) ? NULL : buf_a;
  ScStatus st;
  switch (which) {
    case 0:
    case 1:
    case 2: {
      if (!out && count > 0) faults |= F_NULL;
      ScStatus (*get[3])(const ScWorld *, ScBodyId, float *, size_t) = {
          sc_body_get_positions, sc_body_get_velocities, sc_body_get_contact_impulses};
      snprintf(what, sizeof what, "get %d(%s, {%u, %u}, %s, %zu) faults %u", which, world ? "A" : "NULL",
               t.a.index, t.a.generation, out ? "buffer" : "NULL", count, faults);
      st = get[which](world, t.a, out, count);
      break;
    }
    case 3: {
      faults &= ~(unsigned)F_VALUE; /* no count */
      size_t vc = 77, *outc = chance(5) ? NULL : &vc;
      if (!outc) faults |= F_NULL;
      snprintf(what, sizeof what, "sc_body_get_vertex_count(%s, {%u, %u}) faults %u", world ? "A" : "NULL",
               t.a.index, t.a.generation, faults);
      st = sc_body_get_vertex_count(world, t.a, outc);
      if (outc && st != SC_OK && vc != 0) violation("%s*out_count not cleared", "");
      if (st == SC_OK && vc != n) violation("%sthe vertex count differs from the model", "");
      break;
    }
    case 4: {
      faults &= ~(unsigned)F_VALUE;
      size_t tc = 77, *outc = chance(5) ? NULL : &tc;
      if (!outc) faults |= F_NULL;
      uint32_t *tris = chance(50) ? NULL : idx;
      size_t cap = 4096 / 3;
      if (tris && chance(20)) cap = 0; /* too small: every body but a point set has a triangle */
      if (tris && cap == 0 && !(t.slot >= 0 && m.bodies[t.slot].points_only)) faults |= F_VALUE;
      snprintf(what, sizeof what, "sc_body_get_surface_triangles(%s, {%u, %u}, %s, %zu) faults %u",
               world ? "A" : "NULL", t.a.index, t.a.generation, tris ? "buffer" : "NULL", cap, faults);
      st = sc_body_get_surface_triangles(world, t.a, tris, cap, outc);
      break;
    }
    default: {
      faults &= ~(unsigned)(F_VALUE | F_HANDLE);
      ScStepStats stats, *outs = chance(5) ? NULL : &stats;
      if (!outs) faults |= F_NULL;
      snprintf(what, sizeof what, "sc_world_get_step_stats(%s) faults %u", world ? "A" : "NULL", faults);
      st = sc_world_get_step_stats(world, outs);
    }
  }
  check_status(st, faults, MAY_NOTHING); /* const calls: nothing to compare */
  if (st != SC_OK && which <= 2 && buf_a[0] != 12345.0f) violation("%sa failed getter wrote its buffer", "");
}

static void op_gravity(void) {
  double g[3] = {uniform(-20, 20), uniform(-20, 20), uniform(-20, 20)};
  unsigned faults = 0;
  if (chance(20)) g[0] = g[2] = 0.0, g[1] = -9.81;
  if (chance(15)) { g[below(3)] = nasty_float(); faults |= F_VALUE; }
  ScWorld *world = chance(5) ? NULL : m.a;
  if (!world) faults |= F_NULL;
  snprintf(what, sizeof what, "sc_world_set_gravity(%s, %g, %g, %g) faults %u", world ? "A" : "NULL", g[0],
           g[1], g[2], faults);
  ScStatus st = sc_world_set_gravity(world, g[0], g[1], g[2]);
  if (after_a(st, faults, MAY_NOTHING)) twin_must_succeed(sc_world_set_gravity(m.b, g[0], g[1], g[2]));
}

static void op_save(void) {
  snprintf(what, sizeof what, "sc_world_save_state(A and B)");
  size_t size = 0;
  uint8_t small[8];
  /* a capacity below the size is refused, the buffer untouched */
  ScStatus st = sc_world_save_state(m.a, small, sizeof small, &size);
  if (check_status(st, F_VALUE, MAY_NOTHING) || size != 0) violation("%ssmall capacity accepted", "");
  st = sc_world_save_state(m.a, NULL, 0, NULL);
  check_status(st, F_NULL, MAY_NOTHING);
  free(m.saved_a);
  free(m.saved_b);
  m.saved_a = save(m.a, &m.saved_size_a);
  m.saved_b = save(m.b, &m.saved_size_b);
  for (int k = 0; k < MAX_BODIES; ++k) m.saved_animated[k] = m.bodies[k].animated;
}

static void op_restore(void) {
  if (!m.saved_a) return;
  size_t size = m.saved_size_a;
  uint8_t *bytes = malloc(size);
  if (!bytes) violation("%sfuzzer out of memory", "");
  memcpy(bytes, m.saved_a, size);
  unsigned faults = 0;
  int kind = (int)below(10);
  if (kind == 0) { bytes[below((uint32_t)size)] ^= (uint8_t)(1u << below(8)); faults |= F_VALUE; }
  if (kind == 1) { size = below((uint32_t)size); faults |= F_VALUE; }
  const uint8_t *p = bytes;
  if (kind == 2) { p = NULL; faults |= size ? F_NULL : F_VALUE; }
  snprintf(what, sizeof what, "sc_world_restore_state(A, %s, %zu) kind %d faults %u", p ? "bytes" : "NULL",
           size, kind, faults);
  snapshot_a();
  ScStatus st = sc_world_restore_state(m.a, p, size);
  /* a valid state of another topology (bodies added or removed since) is refused */
  if (after_a(st, faults, MAY_REFUSE)) {
    twin_must_succeed(sc_world_restore_state(m.b, m.saved_b, m.saved_size_b));
    for (int k = 0; k < MAX_BODIES; ++k) m.bodies[k].animated = m.saved_animated[k];
  }
  free(bytes);
}

static void op_world_create_bad(void) {
  ScWorldDef def = sc_default_world_def();
  unsigned faults = 0;
  ScWorld *w = (ScWorld *)&def, **outp = &w; /* a non-NULL junk value: must be cleared */
  const ScWorldDef *defp = &def;
  switch (below(5)) {
    case 0: defp = NULL; faults |= F_NULL; break;
    case 1: outp = NULL; faults |= F_NULL; break;
    case 2: def.internal_cookie = 0; faults |= F_COOKIE; break;
    case 3: def.tolerance = chance(50) ? 0.0 : (double)NAN; faults |= F_VALUE; break;
    default: def.gravity[below(3)] = nasty_float(); faults |= F_VALUE; break;
  }
  snprintf(what, sizeof what, "sc_world_create(bad) faults %u", faults);
  ScStatus st = sc_world_create(defp, outp);
  check_status(st, faults, MAY_NOTHING);
  if (outp && w != NULL) violation("%s*out_world not cleared", "");
}

static void op_implicit_surface(void) {
  /* a standalone surface: an octahedron, maybe broken */
  static const float octa[18] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  static const uint32_t tris[24] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  float p[18];
  uint32_t t[24];
  memcpy(p, octa, sizeof p);
  memcpy(t, tris, sizeof t);
  unsigned faults = 0;
  ScContactDef def = sc_default_contact_def();
  switch (below(6)) {
    case 0: p[below(18)] = nasty_float(); faults |= F_VALUE; break;
    case 1: t[below(24)] = 6 + below(3); faults |= F_MESH; break;
    case 2: def.internal_cookie = 0; faults |= F_COOKIE; break;
    case 3: def.kernel_tolerance = -1.0; faults |= F_VALUE; break;
    default: break;
  }
  ScImplicitSurface *s = NULL;
  snprintf(what, sizeof what, "sc_implicit_surface_create(octahedron) faults %u", faults);
  ScStatus st = sc_implicit_surface_create(p, 6, t, 8, &def, &s);
  if (!check_status(st, faults, MAY_NOTHING)) {
    if (s != NULL) violation("%s*out_surface not cleared", "");
    return;
  }
  float q[3 * 16], phi[16], grad[3 * 16];
  size_t n = 1 + below(16);
  unsigned qf = fill_points(q, n, chance(20), chance(30));
  snprintf(what, sizeof what, "sc_implicit_surface_potential(%zu points) faults %u", n, qf);
  st = sc_implicit_surface_potential(s, q, n, phi, chance(50) ? grad : NULL);
  check_status(st, qf, MAY_NOTHING);
  if (st == SC_OK)
    for (size_t i = 0; i < n; ++i)
      if (isnan(phi[i])) violation("%sa potential is NaN", "");
  sc_implicit_surface_destroy(s);
}

int main(int argc, char **argv) {
  uint64_t calls = 2000;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--seed") && i + 1 < argc) seed = strtoull(argv[++i], NULL, 10);
    else if (!strcmp(argv[i], "--calls") && i + 1 < argc) calls = strtoull(argv[++i], NULL, 10);
    else if (!strcmp(argv[i], "--verbose")) verbose = 1;
    else {
      fprintf(stderr, "usage: fuzz_api [--seed N] [--calls M] [--verbose]\n");
      return 2;
    }
  }
  rng_state = seed;
  new_worlds();
  for (call_number = 0; call_number < calls; ++call_number) {
    snapshot_a();
    uint32_t r = below(1000);
    if (r < 90) op_add_solid();
    else if (r < 130) op_add_sheet(0);
    else if (r < 145) op_add_sheet(1);
    else if (r < 155) op_add_points();
    else if (r < 160) op_add_rigid();
    else if (r < 165) op_get_kind();
    else if (r < 205) op_remove_body();
    else if (r < 275) op_add_contact();
    else if (r < 290) op_add_contact_group();
    else if (r < 320) op_remove_contact();
    else if (r < 480) op_step();
    else if (r < 640) op_set_points();
    else if (r < 690) op_set_animated_vertices();
    else if (r < 830) op_getters();
    else if (r < 860) op_gravity();
    else if (r < 890) op_save();
    else if (r < 930) op_restore();
    else if (r < 950) op_world_create_bad();
    else if (r < 975) op_implicit_surface();
    else if (r < 985) op_rigid_motion();
    else {
      snprintf(what, sizeof what, "destroy and recreate the worlds");
      destroy_worlds();
      new_worlds();
    }
    compare_twins();
  }
  destroy_worlds();
  free(before);
  printf("fuzz_api: seed %llu, %llu calls, no violation. Statuses:", (unsigned long long)seed,
         (unsigned long long)calls);
  for (int s = 0; s < 16; ++s)
    if (status_counts[s]) printf(" %s %lu;", sc_status_string((ScStatus)s), status_counts[s]);
  printf("\n");
  return 0;
}
