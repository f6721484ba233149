/* Every exported function, called with each kind of bad argument, returns the specific
 * status with a non-empty message, clears its out-parameters, leaves output buffers alone,
 * and leaves the world bitwise unchanged; afterwards the world steps exactly like a twin
 * world that never saw a bad call.
 *
 * Checks run in the order of the contract: NULL pointers, handles, def cookies, argument
 * values, mesh contents; several calls below have two faults to pin that order down. */
#include "smoothcontact.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "box_mesh.h"

static int failures = 0;
static int checks = 0;
/* The message of the last checked call (later calls, e.g. snapshots, overwrite the library's). */
static char message[1024];

static void fail(int line, const char *what) {
  fprintf(stdout, "FAILED line %d: %s\n", line, what);
  ++failures;
}

#define CHECK(cond)                   \
  do {                                \
    ++checks;                         \
    if (!(cond)) fail(__LINE__, #cond); \
  } while (0)

/* Checks the status and the message of a call that just returned `got`. */
static void expect_status(int line, const char *call, ScStatus got, ScStatus want) {
  const char *msg = sc_last_error_message();
  snprintf(message, sizeof message, "%s", msg ? msg : "");
  ++checks;
  if (msg == NULL) {
    fprintf(stdout, "FAILED line %d: %s\n  sc_last_error_message() returned NULL\n", line, call);
    ++failures;
  } else if (got != want) {
    fprintf(stdout, "FAILED line %d: %s\n  returned %u (%s), expected %u (%s)\n  message: \"%s\"\n",
            line, call, (unsigned)got, sc_status_string(got), (unsigned)want,
            sc_status_string(want), msg);
    ++failures;
  } else if (want != SC_OK && msg[0] == '\0') {
    fprintf(stdout, "FAILED line %d: %s\n  returned %s with an empty message\n", line, call,
            sc_status_string(got));
    ++failures;
  } else if (want == SC_OK && msg[0] != '\0') {
    fprintf(stdout, "FAILED line %d: %s\n  succeeded but the message is \"%s\"\n", line, call, msg);
    ++failures;
  } else if (want != SC_OK) {
    printf("ok %-26s %s\n", sc_status_string(got), msg);
  }
}

#define EXPECT(want, call) expect_status(__LINE__, #call, (call), (want))

/* The message of the last checked call contains `text`. */
#define MESSAGE_HAS(text)                                                                    \
  do {                                                                                       \
    ++checks;                                                                                \
    if (strstr(message, (text)) == NULL) {                                                   \
      fprintf(stdout, "FAILED line %d: message \"%s\" lacks \"%s\"\n", __LINE__, message, \
              (text));                                                                       \
      ++failures;                                                                            \
    }                                                                                        \
  } while (0)

/* ---- The scene: a soft cube with an animated top face, a kinematic ground it is in contact
 * with, a second kinematic mesh (the plate, in contact with nothing), a removed body */

#define MAXV 64
#define MAXT 256

typedef struct Scene {
  ScWorld *world;
  ScBodyId solid, ground, plate, removed;
  BoxMesh cube;
  size_t solid_n, ground_n;
} Scene;

/* The ground touches the bottom of the cube, so the contact impulses are not zero. */
static const float ground_positions[4 * 3] = {-2, 0, -2, 2, 0, -2, 2, 0, 2, -2, 0, 2};
static const uint32_t ground_triangles[2 * 3] = {0, 2, 1, 0, 3, 2}; /* facing +y */
static const float plate_positions[4 * 3] = {-1, -5, -1, 1, -5, -1, 1, -5, 1, -1, -5, 1};
static uint32_t top_face[9];

static void must(int line, ScStatus status, const char *call) {
  if (status != SC_OK) {
    fprintf(stdout, "setup line %d: %s failed: %s: %s\n", line, call, sc_status_string(status),
            sc_last_error_message());
    exit(2);
  }
}
#define MUST(call) must(__LINE__, (call), #call)

static void build_scene(Scene *s) {
  const double lo[3] = {-0.5, 0.0, -0.5}, hi[3] = {0.5, 1.0, 0.5};
  if (box_mesh_make(&s->cube, lo, hi, 2, 2, 2) != 0) exit(2);
  ScWorldDef wdef = sc_default_world_def();
  MUST(sc_world_create(&wdef, &s->world));
  ScSolidDef sdef = sc_default_solid_def();
  sdef.damping = 0.01;
  MUST(sc_world_add_solid(s->world, &sdef, s->cube.positions, s->cube.vertex_count, s->cube.tets,
                          s->cube.tet_count, &s->solid));
  MUST(sc_world_add_kinematic_mesh(s->world, ground_positions, 4, ground_triangles, 2, &s->ground));
  MUST(sc_world_add_kinematic_mesh(s->world, plate_positions, 4, ground_triangles, 2, &s->plate));
  /* The cube's points are kept above the ground. */
  ScContactDef cdef = sc_default_contact_def();
  cdef.friction = 0.3;
  MUST(sc_world_add_contact(s->world, s->ground, s->solid, &cdef));
  /* A body that is removed again: its id must be refused from then on. */
  MUST(sc_world_add_solid(s->world, &sdef, s->cube.positions, s->cube.vertex_count, s->cube.tets,
                          s->cube.tet_count, &s->removed));
  MUST(sc_world_remove_body(s->world, s->removed));
  MUST(sc_body_get_vertex_count(s->world, s->solid, &s->solid_n));
  MUST(sc_body_get_vertex_count(s->world, s->ground, &s->ground_n));
  /* Animate the top face (j = 2) and lift it a little; push sideways; give it a velocity. */
  int n = 0;
  for (int k = 0; k <= 2; ++k)
    for (int i = 0; i <= 2; ++i) top_face[n++] = box_vertex(&s->cube, i, 2, k);
  MUST(sc_body_set_animated_vertices(s->world, s->solid, top_face, 9));
  float targets[9 * 3];
  for (int v = 0; v < 9; ++v)
    for (int r = 0; r < 3; ++r)
      targets[3 * v + r] = s->cube.positions[3 * top_face[v] + r] + (r == 1 ? 0.01f : 0.0f);
  MUST(sc_body_set_animated_positions(s->world, s->solid, targets, 9));
  float forces[MAXV * 3], velocities[MAXV * 3];
  for (size_t v = 0; v < s->solid_n; ++v) {
    forces[3 * v] = 0.5f;
    forces[3 * v + 1] = 0.0f;
    forces[3 * v + 2] = 0.0f;
    velocities[3 * v] = 0.0f;
    velocities[3 * v + 1] = 0.0f;
    velocities[3 * v + 2] = 0.05f;
  }
  MUST(sc_body_set_external_forces(s->world, s->solid, forces, s->solid_n));
  MUST(sc_body_set_velocities(s->world, s->solid, velocities, s->solid_n));
  MUST(sc_world_step(s->world, 0.01));
}

/* ---- Snapshots: everything observable through the API, compared bitwise */

typedef struct Snapshot {
  float solid_x[MAXV * 3], solid_v[MAXV * 3], ground_x[MAXV * 3], ground_v[MAXV * 3];
  float solid_impulses[MAXV * 3], ground_impulses[MAXV * 3];
  uint32_t triangles[MAXT * 3];
  size_t triangle_count;
  ScStepStats stats;
} Snapshot;

static void snapshot(const Scene *s, Snapshot *out) {
  memset(out, 0, sizeof *out);
  MUST(sc_body_get_positions(s->world, s->solid, out->solid_x, s->solid_n));
  MUST(sc_body_get_velocities(s->world, s->solid, out->solid_v, s->solid_n));
  MUST(sc_body_get_positions(s->world, s->ground, out->ground_x, s->ground_n));
  MUST(sc_body_get_velocities(s->world, s->ground, out->ground_v, s->ground_n));
  MUST(sc_body_get_surface_triangles(s->world, s->solid, out->triangles, MAXT, &out->triangle_count));
  MUST(sc_body_get_contact_impulses(s->world, s->solid, out->solid_impulses, s->solid_n));
  MUST(sc_body_get_contact_impulses(s->world, s->ground, out->ground_impulses, s->ground_n));
  MUST(sc_world_get_step_stats(s->world, &out->stats));
}

static int same_stats(const ScStepStats *a, const ScStepStats *b) {
  return a->newton_iterations == b->newton_iterations && a->substeps == b->substeps &&
         a->active_contacts == b->active_contacts &&
         memcmp(&a->residual, &b->residual, sizeof(double)) == 0 &&
         memcmp(&a->max_penetration, &b->max_penetration, sizeof(double)) == 0 &&
         memcmp(&a->seconds, &b->seconds, sizeof(double)) == 0;
}

static Scene scene, twin;
static Snapshot baseline;

static void expect_unchanged(int line) {
  Snapshot now;
  snapshot(&scene, &now);
  ++checks;
  if (memcmp(now.solid_x, baseline.solid_x, sizeof now.solid_x) != 0 ||
      memcmp(now.solid_v, baseline.solid_v, sizeof now.solid_v) != 0 ||
      memcmp(now.ground_x, baseline.ground_x, sizeof now.ground_x) != 0 ||
      memcmp(now.ground_v, baseline.ground_v, sizeof now.ground_v) != 0 ||
      memcmp(now.solid_impulses, baseline.solid_impulses, sizeof now.solid_impulses) != 0 ||
      memcmp(now.ground_impulses, baseline.ground_impulses, sizeof now.ground_impulses) != 0 ||
      now.triangle_count != baseline.triangle_count ||
      memcmp(now.triangles, baseline.triangles, sizeof now.triangles) != 0 ||
      !same_stats(&now.stats, &baseline.stats))
    fail(line, "the world changed after a failed call");
}

/* A call that must fail with `want` and leave the scene's world as it was. */
#define BAD(want, call)                                \
  do {                                                 \
    expect_status(__LINE__, #call, (call), (want));    \
    expect_unchanged(__LINE__);                        \
  } while (0)

static int all_equal(const float *p, size_t n, float value) {
  for (size_t i = 0; i < n; ++i)
    if (memcmp(&p[i], &value, sizeof value) != 0) return 0;
  return 1;
}

static int is_zero_id(ScBodyId id) { return id.index == 0 && id.generation == 0; }

/* ---- The checks, one function per exported function or group */

static void status_and_messages(void) {
  CHECK(strcmp(sc_status_string(SC_OK), "unknown status") != 0);
  for (ScStatus s = 0; s <= 7; ++s) CHECK(sc_status_string(s) != NULL && sc_status_string(s)[0] != 0);
  CHECK(strcmp(sc_status_string(SC_ERROR_OUT_OF_MEMORY), "unknown status") != 0 && SC_ERROR_OUT_OF_MEMORY == 8);
  CHECK(strcmp(sc_status_string(SC_INTERRUPTED), "unknown status") != 0 && SC_INTERRUPTED == 9);
  CHECK(strcmp(sc_status_string(10), "unknown status") == 0);
  CHECK(strcmp(sc_status_string((ScStatus)-1), "unknown status") == 0);
  CHECK(strcmp(sc_status_string(0x7fffffffu), "unknown status") == 0);

  /* The message stays through the query functions until the next fallible call. */
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_step(scene.world, -1.0));
  char kept[512];
  snprintf(kept, sizeof kept, "%s", sc_last_error_message());
  (void)sc_status_string(SC_ERROR_INTERNAL);
  (void)sc_version_string();
  (void)sc_default_world_def();
  (void)sc_default_solid_def();
  (void)sc_default_contact_def();
  sc_world_destroy(NULL);
  sc_implicit_surface_destroy(NULL);
  (void)sc_last_error_message();
  CHECK(strcmp(sc_last_error_message(), kept) == 0);
  /* ... and a successful fallible call clears it. */
  size_t n = 0;
  EXPECT(SC_OK, sc_body_get_vertex_count(scene.world, scene.solid, &n));
  CHECK(n == scene.solid_n);
  CHECK(strcmp(sc_last_error_message(), "") == 0);
}

static void defaults(void) {
  ScWorldDef w = sc_default_world_def();
  CHECK(w.gravity[0] == 0.0 && w.gravity[1] == -9.81 && w.gravity[2] == 0.0);
  CHECK(w.tolerance == 1e-6 && w.max_iterations == 50 && w.friction_iterations == 1);
  CHECK(w.thread_count == 0);
  ScSolidDef s = sc_default_solid_def();
  CHECK(s.density == 1000.0 && s.youngs_modulus == 1e5 && s.poisson_ratio == 0.4);
  CHECK(s.damping == 0.0 && s.model == SC_ELASTIC_STABLE_NEO_HOOKEAN);
  CHECK(w.internal_cookie != 0 && s.internal_cookie != 0 && w.internal_cookie != s.internal_cookie);
  ScContactDef c = sc_default_contact_def();
  CHECK(c.friction == 0.0 && c.radius_multiplier == 1.5 && c.kernel_tolerance == 1e-3);
  CHECK(c.offset == 0.0 && c.surface == SC_SURFACE_SMOOTH && c.self_contact == 0);
  CHECK(c.internal_cookie != 0 && c.internal_cookie != w.internal_cookie &&
        c.internal_cookie != s.internal_cookie);
}

static ScWorld *const NOT_NULL_WORLD = (ScWorld *)&checks; /* a sentinel, never dereferenced */

static void world_create(void) {
  ScWorldDef def = sc_default_world_def();
  ScWorld *w = NOT_NULL_WORLD;
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_create(NULL, &w));
  CHECK(w == NULL);
  MESSAGE_HAS("def");
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_create(&def, NULL));
  MESSAGE_HAS("out_world");

  ScWorldDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  w = NOT_NULL_WORLD;
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, sc_world_create(&zeroed, &w));
  CHECK(w == NULL);
  ScWorldDef tampered = def;
  tampered.internal_cookie += 1;
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, sc_world_create(&tampered, &w));
  /* A solid def is not a world def (and vice versa, below). */
  ScSolidDef solid_def = sc_default_solid_def();
  ScWorldDef wrong_kind = def;
  wrong_kind.internal_cookie = solid_def.internal_cookie;
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, sc_world_create(&wrong_kind, &w));
  /* NULL before the cookie; the cookie before values. */
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_create(&zeroed, NULL));
  zeroed.tolerance = -1.0;
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, sc_world_create(&zeroed, &w));

  const double bad_tolerance[] = {0.0, -1e-6, NAN, INFINITY};
  for (size_t i = 0; i < sizeof bad_tolerance / sizeof *bad_tolerance; ++i) {
    ScWorldDef d = def;
    d.tolerance = bad_tolerance[i];
    w = NOT_NULL_WORLD;
    EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
    CHECK(w == NULL);
  }
  ScWorldDef d = def;
  d.max_iterations = 0;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
  d = def;
  d.friction_iterations = 0;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
  for (int axis = 0; axis < 3; ++axis) {
    d = def;
    d.gravity[axis] = NAN;
    EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
    d.gravity[axis] = -INFINITY;
    EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
    CHECK(w == NULL);
  }
  /* More threads than a world may have is refused, not clamped. */
  d = def;
  d.thread_count = 1025;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
  MESSAGE_HAS("thread_count = 1025");
  CHECK(w == NULL);
  d.thread_count = 0xFFFFFFFFu;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_create(&d, &w));
  /* thread_count 1 and 3 are fine. */
  d = def;
  d.thread_count = 1;
  EXPECT(SC_OK, sc_world_create(&d, &w));
  CHECK(w != NULL && w != NOT_NULL_WORLD);
  sc_world_destroy(w);
  d.thread_count = 3;
  EXPECT(SC_OK, sc_world_create(&d, &w));
  sc_world_destroy(w);
}

static void world_step_gravity_stats(void) {
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_step(NULL, 0.01));
  const double bad_dt[] = {0.0, -0.01, -0.0, NAN, INFINITY, -INFINITY};
  for (size_t i = 0; i < sizeof bad_dt / sizeof *bad_dt; ++i)
    BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_step(scene.world, bad_dt[i]));

  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_set_gravity(NULL, 0, -9.81, 0));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_set_gravity(scene.world, NAN, -9.81, 0));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_set_gravity(scene.world, 0, INFINITY, 0));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_set_gravity(scene.world, 0, -9.81, -INFINITY));

  ScStepStats stats;
  memset(&stats, 0xAB, sizeof stats);
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_get_step_stats(NULL, &stats));
  CHECK(stats.newton_iterations == 0 && stats.substeps == 0 && stats.active_contacts == 0);
  CHECK(stats.residual == 0.0 && stats.max_penetration == 0.0 && stats.seconds == 0.0);
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_get_step_stats(scene.world, NULL));
  EXPECT(SC_OK, sc_world_get_step_stats(scene.world, &stats));
  CHECK(stats.substeps >= 1 && stats.newton_iterations >= 1);

  /* A fresh world's stats are zero. */
  ScWorldDef def = sc_default_world_def();
  ScWorld *fresh = NULL;
  MUST(sc_world_create(&def, &fresh));
  memset(&stats, 0xAB, sizeof stats);
  EXPECT(SC_OK, sc_world_get_step_stats(fresh, &stats));
  CHECK(stats.newton_iterations == 0 && stats.substeps == 0 && stats.seconds == 0.0);
  sc_world_destroy(fresh);
}

/* A single tet and helpers to break it. */
static const float tet_x[4 * 3] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
static const uint32_t tet_t[4] = {0, 1, 2, 3};

static void add_solid(void) {
  ScWorld *w = scene.world;
  const BoxMesh *m = &scene.cube;
  ScSolidDef def = sc_default_solid_def();
  ScBodyId out = {77, 77};
#define ADD(d, x, nv, t, nt) sc_world_add_solid(w, (d), (x), (nv), (t), (nt), &out)

  /* NULL pointers, left to right. */
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_solid(NULL, &def, tet_x, 4, tet_t, 1, &out));
  CHECK(is_zero_id(out));
  MESSAGE_HAS("world");
  out.index = 77;
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(NULL, tet_x, 4, tet_t, 1));
  CHECK(is_zero_id(out));
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&def, NULL, 4, tet_t, 1));
  MESSAGE_HAS("positions");
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&def, tet_x, 4, NULL, 1));
  MESSAGE_HAS("tets");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_solid(w, &def, tet_x, 4, tet_t, 1, NULL));
  MESSAGE_HAS("out_body");

  /* Cookies. */
  ScSolidDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  out.index = 77;
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&zeroed, tet_x, 4, tet_t, 1));
  CHECK(is_zero_id(out));
  ScSolidDef tampered = def;
  tampered.internal_cookie ^= 0x100;
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&tampered, tet_x, 4, tet_t, 1));
  ScWorldDef world_def = sc_default_world_def();
  tampered.internal_cookie = world_def.internal_cookie;
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&tampered, tet_x, 4, tet_t, 1));
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&zeroed, NULL, 4, tet_t, 1)); /* NULL first */
  zeroed.density = -1;
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&zeroed, tet_x, 4, tet_t, 1)); /* cookie before values */

  /* Def values. */
  struct {
    const char *name;
    double *field;
    double value;
  } bad_values[] = {
      {"density", &def.density, 0.0},          {"density", &def.density, -1000.0},
      {"density", &def.density, NAN},          {"density", &def.density, INFINITY},
      {"youngs_modulus", &def.youngs_modulus, 0.0}, {"youngs_modulus", &def.youngs_modulus, -1e5},
      {"youngs_modulus", &def.youngs_modulus, NAN}, {"youngs_modulus", &def.youngs_modulus, INFINITY},
      {"poisson_ratio", &def.poisson_ratio, 0.5},   {"poisson_ratio", &def.poisson_ratio, -1.0},
      {"poisson_ratio", &def.poisson_ratio, 0.7},   {"poisson_ratio", &def.poisson_ratio, NAN},
      {"damping", &def.damping, -0.1},         {"damping", &def.damping, NAN},
      {"damping", &def.damping, INFINITY},
  };
  for (size_t i = 0; i < sizeof bad_values / sizeof *bad_values; ++i) {
    double saved = *bad_values[i].field;
    *bad_values[i].field = bad_values[i].value;
    out.index = 77;
    BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, 1));
    CHECK(is_zero_id(out));
    MESSAGE_HAS(bad_values[i].name);
    *bad_values[i].field = saved;
  }
  def.model = 2;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, 1));
  MESSAGE_HAS("model");
  def.model = 0xFFFFFFFFu;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, 1));
  def.density = -1.0; /* fields left to right: density before model */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, 1));
  MESSAGE_HAS("density");
  def.density = 1000.0;
  def.model = SC_ELASTIC_NEO_HOOKEAN; /* needs poisson_ratio >= 0 */
  def.poisson_ratio = -0.2;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, 1));
  def = sc_default_solid_def();

  /* Counts. */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, NULL, 0, tet_t, 1));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, NULL, 0));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, SIZE_MAX, tet_t, 1));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, SIZE_MAX / 3 + 1, tet_t, 1));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, (size_t)UINT32_MAX + 2, tet_t, 1));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, SIZE_MAX));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, tet_t, SIZE_MAX / 4 + 1));

  /* Non-finite coordinates are argument values. */
  float x[MAXV * 3];
  memcpy(x, tet_x, sizeof tet_x);
  x[4] = NAN;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, tet_t, 1));
  x[4] = INFINITY;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, tet_t, 1));
  /* ... reported before a bad mesh. */
  uint32_t t[MAXT * 4];
  memcpy(t, tet_t, sizeof tet_t);
  t[3] = 4;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, t, 1));
  /* ... and, arguments left to right, before a bad tet count. */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, tet_t, 0));
  MESSAGE_HAS("positions");
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, tet_t, SIZE_MAX / 4 + 1));
  MESSAGE_HAS("positions");
  def.density = -1.0;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, tet_x, 4, t, 1));
  def = sc_default_solid_def();

  /* Mesh contents. */
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, tet_x, 4, t, 1)); /* index == vertex_count */
  t[3] = 0xFFFFFFFFu;
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, tet_x, 4, t, 1));
  t[3] = 1; /* repeated index */
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, tet_x, 4, t, 1));
  memcpy(t, tet_t, sizeof tet_t);
  memcpy(x, tet_x, sizeof tet_x);
  x[9] = 0.3f; /* vertex 3 = (0.3, 0.3, 0): in the plane of vertices 0, 1, 2 */
  x[10] = 0.3f;
  x[11] = 0.0f;
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, x, 4, t, 1)); /* zero volume */
  memcpy(x, tet_x, sizeof tet_x);
  x[12] = 5.0f;
  x[13] = 5.0f;
  x[14] = 5.0f;
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, x, 5, t, 1)); /* vertex 4 is used by no tet */
  /* A bad element late in a big mesh. */
  memcpy(t, m->tets, 4 * m->tet_count * sizeof(uint32_t));
  t[4 * (m->tet_count - 1) + 2] = (uint32_t)m->vertex_count;
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, m->positions, m->vertex_count, t, m->tet_count));

  /* A negatively oriented tet is accepted (reoriented) -- in a separate world. */
  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  const uint32_t flipped[4] = {0, 2, 1, 3};
  EXPECT(SC_OK, sc_world_add_solid(other, &def, tet_x, 4, flipped, 1, &out));
  CHECK(out.generation != 0);
  sc_world_destroy(other);
#undef ADD
}

static void add_kinematic_mesh(void) {
  ScWorld *w = scene.world;
  ScBodyId out = {77, 77};
#define ADD(x, nv, t, nt) sc_world_add_kinematic_mesh(w, (x), (nv), (t), (nt), &out)
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_kinematic_mesh(NULL, ground_positions, 4, ground_triangles, 2, &out));
  CHECK(is_zero_id(out));
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(NULL, 4, ground_triangles, 2));
  MESSAGE_HAS("positions");
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(ground_positions, 4, NULL, 2));
  MESSAGE_HAS("triangles");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_kinematic_mesh(w, ground_positions, 4, ground_triangles, 2, NULL));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(NULL, 0, ground_triangles, 2));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(ground_positions, SIZE_MAX, ground_triangles, 2));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(ground_positions, 4, ground_triangles, SIZE_MAX / 3 + 1));
  float x[12];
  memcpy(x, ground_positions, sizeof x);
  x[7] = NAN;
  out.index = 77;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(x, 4, ground_triangles, 2));
  CHECK(is_zero_id(out));
  x[7] = -INFINITY;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(x, 4, ground_triangles, 2));
  uint32_t t[6];
  memcpy(t, ground_triangles, sizeof t);
  t[4] = 4;
  BAD(SC_ERROR_INVALID_MESH, ADD(ground_positions, 4, t, 2));
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(x, 4, t, 2)); /* values before mesh contents */
  /* arguments left to right: the coordinates before the triangle count */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(x, 4, ground_triangles, SIZE_MAX / 3 + 1));
  MESSAGE_HAS("positions");
  t[4] = t[3];
  BAD(SC_ERROR_INVALID_MESH, ADD(ground_positions, 4, t, 2));

  /* Zero-area triangles are accepted -- in a separate world. */
  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  const float flat[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t tri[3] = {0, 1, 2};
  EXPECT(SC_OK, sc_world_add_kinematic_mesh(other, flat, 3, tri, 1, &out));
  CHECK(out.generation != 0);
  sc_world_destroy(other);
#undef ADD
}

/* Ids that are not bodies of scene.world. */
static ScBodyId bad_ids[5];
static const char *bad_id_names[5] = {"{0, 0}", "removed", "other world", "unknown", "generation 0"};

/* sc_world_add_kinematic_points: refusals leave scene.world unchanged; a point set is never
 * a contact surface. */
static void add_kinematic_points(void) {
  ScWorld *w = scene.world;
  ScBodyId out = {77, 77};
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_kinematic_points(NULL, ground_positions, 4, &out));
  CHECK(is_zero_id(out));
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_kinematic_points(w, NULL, 4, &out));
  MESSAGE_HAS("positions");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_kinematic_points(w, ground_positions, 4, NULL));
  MESSAGE_HAS("out_body");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_kinematic_points(w, NULL, 0, &out));
  MESSAGE_HAS("point_count = 0");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_kinematic_points(w, ground_positions, SIZE_MAX, &out));
  MESSAGE_HAS("point_count");
  float x[12];
  memcpy(x, ground_positions, sizeof x);
  x[10] = NAN;
  out.index = 77;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_kinematic_points(w, x, 4, &out));
  MESSAGE_HAS("positions[3]");
  CHECK(is_zero_id(out));

  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  ScBodyId points = {0, 0}, ground = {0, 0};
  EXPECT(SC_OK, sc_world_add_kinematic_points(other, plate_positions, 4, &points));
  EXPECT(SC_OK, sc_world_add_kinematic_mesh(other, ground_positions, 4, ground_triangles, 2, &ground));
  ScBodyKind kind = 99;
  EXPECT(SC_OK, sc_body_get_kind(other, points, &kind));
  CHECK(kind == SC_BODY_KINEMATIC_POINTS);
  size_t count = 0;
  EXPECT(SC_OK, sc_body_get_surface_triangles(other, points, NULL, 0, &count));
  CHECK(count == 0);
  ScContactDef def = sc_default_contact_def();
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, points, ground, &def));
  MESSAGE_HAS("kinematic point set");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, ground, points, &def));
  MESSAGE_HAS("both kinematic");
  uint32_t one = 0;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(other, points, &one, 1));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(other, points, plate_positions, 3));
  EXPECT(SC_OK, sc_body_set_animated_positions(other, points, ground_positions, 4));
  EXPECT(SC_OK, sc_world_step(other, 0.01));
  float moved[12];
  EXPECT(SC_OK, sc_body_get_positions(other, points, moved, 4));
  CHECK(memcmp(moved, ground_positions, sizeof moved) == 0);
  sc_world_destroy(other);
}

/* sc_world_add_shell: NULLs, cookie, def values, counts, coordinates, mesh contents, all
 * refused with scene.world unchanged; a good shell in another world. */
static void add_shell(void) {
  ScWorld *w = scene.world;
  ScShellDef def = sc_default_shell_def();
  ScBodyId out = {77, 77};
  const float x[4 * 3] = {0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1};
  const uint32_t t[2 * 3] = {0, 2, 1, 0, 3, 2};
#define ADD(d, xx, nv, tt, nt) sc_world_add_shell(w, (d), (xx), (nv), (tt), (nt), &out)
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_shell(NULL, &def, x, 4, t, 2, &out));
  CHECK(is_zero_id(out));
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(NULL, x, 4, t, 2));
  MESSAGE_HAS("def");
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&def, NULL, 4, t, 2));
  MESSAGE_HAS("positions");
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&def, x, 4, NULL, 2));
  MESSAGE_HAS("triangles");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_shell(w, &def, x, 4, t, 2, NULL));
  ScShellDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&zeroed, x, 4, t, 2));
  ScSolidDef solid_def = sc_default_solid_def();
  ScShellDef other_kind = def;
  other_kind.internal_cookie = solid_def.internal_cookie;
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&other_kind, x, 4, t, 2));
  struct {
    const char *name;
    double *field;
    double value;
  } bad_values[] = {
      {"density", &def.density, 0.0},
      {"thickness", &def.thickness, 0.0},
      {"thickness", &def.thickness, NAN},
      {"youngs_modulus", &def.youngs_modulus, -1.0},
      {"poisson_ratio", &def.poisson_ratio, 0.5},
      {"bending_stiffness", &def.bending_stiffness, -1e-4},
      {"bending_stiffness", &def.bending_stiffness, INFINITY},
      {"damping", &def.damping, NAN},
  };
  for (size_t i = 0; i < sizeof bad_values / sizeof *bad_values; ++i) {
    double saved = *bad_values[i].field;
    *bad_values[i].field = bad_values[i].value;
    out.index = 77;
    BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, t, 2));
    CHECK(is_zero_id(out));
    MESSAGE_HAS(bad_values[i].name);
    *bad_values[i].field = saved;
  }
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, NULL, 0, t, 2));
  MESSAGE_HAS("vertex_count = 0");
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, x, 4, NULL, 0));
  MESSAGE_HAS("triangle_count = 0");
  float nan_x[12];
  memcpy(nan_x, x, sizeof nan_x);
  nan_x[4] = NAN;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, nan_x, 4, t, 2));
  MESSAGE_HAS("positions[1]");
  uint32_t bad_t[6];
  memcpy(bad_t, t, sizeof bad_t);
  bad_t[5] = 4;
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, x, 4, bad_t, 2));
  memcpy(bad_t, t, sizeof bad_t);
  bad_t[3] = 1, bad_t[4] = 2, bad_t[5] = 3; /* 1 -> 2 again: the first triangle runs 2 -> 1 ... */
  bad_t[0] = 0, bad_t[1] = 1, bad_t[2] = 2; /* ... now both run 1 -> 2 */
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, x, 4, bad_t, 2));
  MESSAGE_HAS("same direction");
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, x, 4, t, 1)); /* vertex 3 in no triangle */
  MESSAGE_HAS("vertex 3");
  const float line[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t one[3] = {0, 1, 2};
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, line, 3, one, 1));
  MESSAGE_HAS("zero area");
#undef ADD

  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  EXPECT(SC_OK, sc_world_add_shell(other, &def, x, 4, t, 2, &out));
  ScBodyKind kind = 99;
  EXPECT(SC_OK, sc_body_get_kind(other, out, &kind));
  CHECK(kind == SC_BODY_SHELL);
  const uint32_t pinned[2] = {0, 1};
  EXPECT(SC_OK, sc_body_set_animated_vertices(other, out, pinned, 2));
  EXPECT(SC_OK, sc_world_step(other, 0.01));
  float after[12];
  EXPECT(SC_OK, sc_body_get_positions(other, out, after, 4));
  CHECK(after[0] == 0.0f && after[3] == 1.0f && after[7] < 0.0f); /* pinned stay, vertex 2 falls */
  sc_world_destroy(other);
}

/* sc_world_add_rigid: NULLs, cookie, def values, counts, coordinates, mesh contents, all
 * refused with scene.world unchanged; a good rigid cube in another world. */
static const float cube_x[8 * 3] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1};
static const uint32_t cube_t[12 * 3] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                        2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
static void add_rigid(void) {
  ScWorld *w = scene.world;
  ScRigidDef def = sc_default_rigid_def();
  CHECK(def.density == 1000.0 && def.mass == 0.0 && def.damping == 0.0);
  ScBodyId out = {77, 77};
#define ADD(d, xx, nv, tt, nt) sc_world_add_rigid(w, (d), (xx), (nv), (tt), (nt), &out)
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_rigid(NULL, &def, cube_x, 8, cube_t, 12, &out));
  CHECK(is_zero_id(out));
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(NULL, cube_x, 8, cube_t, 12));
  MESSAGE_HAS("def");
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&def, NULL, 8, cube_t, 12));
  MESSAGE_HAS("positions");
  BAD(SC_ERROR_NULL_ARGUMENT, ADD(&def, cube_x, 8, NULL, 12));
  MESSAGE_HAS("triangles");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_rigid(w, &def, cube_x, 8, cube_t, 12, NULL));
  ScRigidDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&zeroed, cube_x, 8, cube_t, 12));
  ScShellDef shell_def = sc_default_shell_def();
  ScRigidDef other_kind = def;
  other_kind.internal_cookie = shell_def.internal_cookie;
  BAD(SC_ERROR_UNINITIALIZED_DEF, ADD(&other_kind, cube_x, 8, cube_t, 12));
  struct {
    const char *name;
    double *field;
    double value;
  } bad_values[] = {
      {"density", &def.density, 0.0},
      {"density", &def.density, NAN},
      {"mass", &def.mass, -1.0},
      {"mass", &def.mass, INFINITY},
      {"damping", &def.damping, -0.5},
  };
  for (size_t i = 0; i < sizeof bad_values / sizeof *bad_values; ++i) {
    double saved = *bad_values[i].field;
    *bad_values[i].field = bad_values[i].value;
    out.index = 77;
    BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, cube_x, 8, cube_t, 12));
    CHECK(is_zero_id(out));
    MESSAGE_HAS(bad_values[i].name);
    *bad_values[i].field = saved;
  }
  /* given mass properties: the inertia must be symmetric, positive definite and possible */
  ScRigidDef given = def;
  given.mass = 2.0;
  given.center_of_mass[0] = given.center_of_mass[1] = given.center_of_mass[2] = 0.5;
  const double good_inertia[9] = {0.3, 0, 0, 0, 0.3, 0, 0, 0, 0.3};
  memcpy(given.inertia, good_inertia, sizeof good_inertia);
  given.inertia[1] = 0.1; /* (0, 1) without (1, 0) */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&given, cube_x, 8, cube_t, 12));
  MESSAGE_HAS("inertia[1]");
  memcpy(given.inertia, good_inertia, sizeof good_inertia);
  given.inertia[8] = -0.3;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&given, cube_x, 8, cube_t, 12));
  MESSAGE_HAS("positive definite");
  given.inertia[8] = 0.9; /* 0.9 > 0.3 + 0.3: no body has it */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&given, cube_x, 8, cube_t, 12));
  MESSAGE_HAS("sum of the other two");
  given.inertia[8] = 0.3;
  given.center_of_mass[2] = NAN;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&given, cube_x, 8, cube_t, 12));
  MESSAGE_HAS("center_of_mass[2]");
  given.center_of_mass[2] = 0.5;
  /* counts and contents */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, NULL, 0, cube_t, 12));
  MESSAGE_HAS("vertex_count = 0");
  float nan_x[24];
  memcpy(nan_x, cube_x, sizeof nan_x);
  nan_x[4] = NAN;
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, nan_x, 8, cube_t, 12));
  MESSAGE_HAS("positions[1]");
  uint32_t bad_t[36];
  memcpy(bad_t, cube_t, sizeof bad_t);
  bad_t[5] = 8;
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, cube_x, 8, bad_t, 12));
  BAD(SC_ERROR_INVALID_MESH, ADD(&def, cube_x, 8, cube_t, 11)); /* open: density needs a closed mesh */
  BAD(SC_ERROR_INVALID_ARGUMENT, ADD(&def, cube_x, 8, NULL, 0)); /* points need a given mass */
  MESSAGE_HAS("mass");
#undef ADD

  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  EXPECT(SC_OK, sc_world_add_rigid(other, &def, cube_x, 8, cube_t, 12, &out));
  ScBodyKind kind = 99;
  EXPECT(SC_OK, sc_body_get_kind(other, out, &kind));
  CHECK(kind == SC_BODY_RIGID);
  ScBodyId cloud = {0, 0};
  EXPECT(SC_OK, sc_world_add_rigid(other, &given, cube_x, 8, NULL, 0, &cloud));
  ScContactDef cdef = sc_default_contact_def();
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, cloud, out, &cdef));
  MESSAGE_HAS("point-sampled");
  EXPECT(SC_OK, sc_world_step(other, 0.01));
  float v[3], a[3];
  EXPECT(SC_OK, sc_body_get_rigid_velocity(other, out, v, a));
  CHECK(fabsf(v[1] + 9.81f * 0.01f) < 1e-6f && a[0] == 0.0f); /* v = g h: free fall */
  sc_world_destroy(other);
}

/* sc_body_get/set_transform and sc_body_get/set_rigid_velocity: NULLs, bad handles, other
 * kinds of body (scene.world unchanged); in a world with a rigid cube, bad quaternions and
 * non-finite values leave it where it was, and the per-vertex setters name the rigid ones. */
static void rigid_motion(void) {
  float t[3] = {9, 9, 9}, q[4] = {9, 9, 9, 9}, v[3] = {9, 9, 9}, a[3] = {9, 9, 9};
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_transform(NULL, scene.solid, t, q));
  CHECK(t[0] == 0.0f && q[0] == 0.0f && q[3] == 0.0f);
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_transform(scene.world, scene.solid, NULL, q));
  MESSAGE_HAS("out_translation");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_transform(scene.world, scene.solid, t, NULL));
  MESSAGE_HAS("out_rotation");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_transform(scene.world, scene.solid, t, q));
  MESSAGE_HAS("not a rigid body");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_rigid_velocity(scene.world, scene.ground, v, a));
  MESSAGE_HAS("not a rigid body");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_rigid_velocity(scene.world, scene.solid, NULL, a));
  MESSAGE_HAS("out_linear");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_rigid_velocity(scene.world, scene.solid, v, NULL));
  MESSAGE_HAS("out_angular");
  const float zero3[3] = {0, 0, 0}, unit[4] = {1, 0, 0, 0};
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_transform(scene.world, scene.solid, zero3, unit));
  MESSAGE_HAS("not a rigid body");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_transform(scene.world, scene.solid, NULL, unit));
  MESSAGE_HAS("translation");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_transform(scene.world, scene.solid, zero3, NULL));
  MESSAGE_HAS("rotation");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_transform(NULL, scene.solid, zero3, unit));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_rigid_velocity(scene.world, scene.solid, zero3, zero3));
  MESSAGE_HAS("not a rigid body");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_rigid_velocity(scene.world, scene.solid, NULL, zero3));
  MESSAGE_HAS("linear");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_rigid_velocity(scene.world, scene.solid, zero3, NULL));
  MESSAGE_HAS("angular");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_rigid_velocity(NULL, scene.solid, zero3, zero3));
  for (int i = 0; i < 5; ++i) {
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_transform(scene.world, bad_ids[i], t, q));
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_set_transform(scene.world, bad_ids[i], zero3, unit));
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_rigid_velocity(scene.world, bad_ids[i], v, a));
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_set_rigid_velocity(scene.world, bad_ids[i], zero3, zero3));
  }

  ScWorldDef wdef = sc_default_world_def();
  ScWorld *w = NULL;
  MUST(sc_world_create(&wdef, &w));
  ScRigidDef def = sc_default_rigid_def();
  ScBodyId cube = {0, 0};
  MUST(sc_world_add_rigid(w, &def, cube_x, 8, cube_t, 12, &cube));
  const float moved[3] = {1, 2, 3}, turn[4] = {0.70710678f, 0, 0.70710678f, 0};
  EXPECT(SC_OK, sc_body_set_transform(w, cube, moved, turn));
  const float spin[3] = {0, 0, 2};
  EXPECT(SC_OK, sc_body_set_rigid_velocity(w, cube, zero3, spin));
  float before[24], after[24];
  EXPECT(SC_OK, sc_body_get_positions(w, cube, before, 8));
  /* vertex 1 = (1, 0, 0) turned 90 degrees about y is (0, 0, -1), plus the translation */
  CHECK(fabsf(before[3] - 1.0f) < 1e-6f && fabsf(before[4] - 2.0f) < 1e-6f && fabsf(before[5] - 2.0f) < 1e-6f);
  const float long_q[4] = {1.01f, 0, 0, 0}, nan_q[4] = {NAN, 0, 0, 0}, nan_t[3] = {0, INFINITY, 0};
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_transform(w, cube, moved, long_q));
  MESSAGE_HAS("rotation");
  MESSAGE_HAS("norm");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_transform(w, cube, moved, nan_q));
  MESSAGE_HAS("rotation[0]");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_transform(w, cube, nan_t, unit));
  MESSAGE_HAS("translation");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_rigid_velocity(w, cube, nan_t, zero3));
  MESSAGE_HAS("linear");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_rigid_velocity(w, cube, zero3, nan_t));
  MESSAGE_HAS("angular");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_positions(w, cube, before, 8));
  MESSAGE_HAS("sc_body_set_transform");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_velocities(w, cube, before, 8));
  MESSAGE_HAS("sc_body_set_rigid_velocity");
  const uint32_t one[1] = {0};
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, cube, one, 1));
  MESSAGE_HAS("sc_body_set_transform");
  EXPECT(SC_OK, sc_body_get_positions(w, cube, after, 8));
  CHECK(memcmp(before, after, sizeof before) == 0);
  EXPECT(SC_OK, sc_body_get_transform(w, cube, t, q));
  CHECK(t[0] == 1.0f && t[1] == 2.0f && t[2] == 3.0f && fabsf(q[0] - 0.70710678f) < 1e-6f);
  EXPECT(SC_OK, sc_body_get_rigid_velocity(w, cube, v, a));
  CHECK(v[0] == 0.0f && a[2] == 2.0f);
  sc_world_destroy(w);
}

/* sc_body_get_kind: every kind of scene.world, and the refusals (*out_kind cleared to 0). */
static void body_get_kind(void) {
  ScBodyKind kind = 99;
  EXPECT(SC_OK, sc_body_get_kind(scene.world, scene.solid, &kind));
  CHECK(kind == SC_BODY_SOLID);
  EXPECT(SC_OK, sc_body_get_kind(scene.world, scene.ground, &kind));
  CHECK(kind == SC_BODY_KINEMATIC_MESH);
  kind = 99;
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_kind(NULL, scene.solid, &kind));
  CHECK(kind == SC_BODY_SOLID);
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_kind(scene.world, scene.solid, NULL));
  MESSAGE_HAS("out_kind");
  for (int i = 0; i < 5; ++i) {
    kind = 99;
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_kind(scene.world, bad_ids[i], &kind));
    CHECK(kind == SC_BODY_SOLID);
  }
}


static void remove_body(void) {
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_remove_body(NULL, scene.solid));
  for (int i = 0; i < 5; ++i) {
    printf("   (handle: %s)\n", bad_id_names[i]);
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_remove_body(scene.world, bad_ids[i]));
  }
}

/* sc_body_is_valid: 1 for the live bodies of the world, 0 for every bad id and a NULL world;
 * it never fails, so it keeps the last error message (here from a refused step). */
static void body_is_valid(void) {
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_step(scene.world, -1.0));
  char kept[512];
  snprintf(kept, sizeof kept, "%s", sc_last_error_message());
  CHECK(sc_body_is_valid(scene.world, scene.solid) == 1);
  CHECK(sc_body_is_valid(scene.world, scene.ground) == 1);
  CHECK(sc_body_is_valid(scene.world, scene.plate) == 1);
  CHECK(sc_body_is_valid(twin.world, twin.solid) == 1);
  for (int i = 0; i < 5; ++i) {
    printf("   (is_valid: %s)\n", bad_id_names[i]);
    CHECK(sc_body_is_valid(scene.world, bad_ids[i]) == 0);
  }
  CHECK(sc_body_is_valid(NULL, scene.solid) == 0);
  CHECK(strcmp(sc_last_error_message(), kept) == 0);
  expect_unchanged(__LINE__);
}

static void animated(void) {
  ScWorld *w = scene.world;
  ScBodyId solid = scene.solid;
  uint32_t list[16];
  memcpy(list, top_face, sizeof top_face);

  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_animated_vertices(NULL, solid, list, 9));
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_animated_vertices(w, solid, NULL, 9));
  MESSAGE_HAS("vertex_indices");
  for (int i = 0; i < 5; ++i)
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_set_animated_vertices(w, bad_ids[i], list, 9));
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_animated_vertices(w, bad_ids[1], NULL, 9));
  list[5] = list[2]; /* duplicate */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, solid, list, 9));
  BAD(SC_ERROR_INVALID_HANDLE, sc_body_set_animated_vertices(w, bad_ids[2], list, 9));
  memcpy(list, top_face, sizeof top_face);
  list[8] = (uint32_t)scene.solid_n; /* out of range */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, solid, list, 9));
  list[8] = 0xFFFFFFFFu;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, solid, list, 9));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, solid, list, SIZE_MAX));
  /* a list longer than the body is refused before it is read (list holds only 16) */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, solid, list, scene.solid_n + 1));
  MESSAGE_HAS("exceeds");
  /* A kinematic mesh refuses an animated list (all its vertices are animated). */
  const uint32_t one[1] = {0};
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_vertices(w, scene.ground, one, 1));

  float targets[MAXV * 3];
  for (int v = 0; v < 9; ++v)
    for (int r = 0; r < 3; ++r) targets[3 * v + r] = scene.cube.positions[3 * top_face[v] + r];
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_animated_positions(NULL, solid, targets, 9));
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_set_animated_positions(w, solid, NULL, 9));
  for (int i = 0; i < 5; ++i)
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_set_animated_positions(w, bad_ids[i], targets, 9));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, targets, 8));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, targets, 10));
  MESSAGE_HAS("count = 10");
  /* a count above the list is refused before the buffer is read (targets holds MAXV) */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, targets, 1000000));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, NULL, 0));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, targets, SIZE_MAX));
  targets[3 * 4 + 1] = NAN;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, targets, 9));
  targets[3 * 4 + 1] = INFINITY;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, solid, targets, 9));
  /* A kinematic mesh takes exactly vertex_count targets. */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, scene.ground, ground_positions, 3));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_animated_positions(w, scene.ground, targets, 5));
}

typedef ScStatus (*GetFn)(const ScWorld *, ScBodyId, float *, size_t);
typedef ScStatus (*SetFn)(ScWorld *, ScBodyId, const float *, size_t);

static void getters(void) {
  const ScWorld *w = scene.world;
  size_t count = 77;
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_body_get_vertex_count(NULL, scene.solid, &count));
  CHECK(count == 0);
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_vertex_count(w, scene.solid, NULL));
  for (int i = 0; i < 5; ++i) {
    count = 77;
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_vertex_count(w, bad_ids[i], &count));
    CHECK(count == 0);
  }
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_vertex_count(w, bad_ids[0], NULL));

  const GetFn get[2] = {sc_body_get_positions, sc_body_get_velocities};
  const char *names[2] = {"sc_body_get_positions", "sc_body_get_velocities"};
  float buffer[(MAXV + 1) * 3];
  const size_t n = scene.solid_n;
  for (int g = 0; g < 2; ++g) {
    printf("   (%s)\n", names[g]);
    for (size_t i = 0; i < sizeof buffer / sizeof *buffer; ++i) buffer[i] = 12345.0f;
    BAD(SC_ERROR_NULL_ARGUMENT, get[g](NULL, scene.solid, buffer, n));
    BAD(SC_ERROR_NULL_ARGUMENT, get[g](w, scene.solid, NULL, n));
    for (int i = 0; i < 5; ++i) BAD(SC_ERROR_INVALID_HANDLE, get[g](w, bad_ids[i], buffer, n));
    BAD(SC_ERROR_INVALID_ARGUMENT, get[g](w, scene.solid, buffer, n - 1));
    MESSAGE_HAS("vertex_count");
    BAD(SC_ERROR_INVALID_ARGUMENT, get[g](w, scene.solid, buffer, n + 1));
    BAD(SC_ERROR_INVALID_ARGUMENT, get[g](w, scene.solid, NULL, 0));
    BAD(SC_ERROR_INVALID_ARGUMENT, get[g](w, scene.solid, buffer, SIZE_MAX));
    BAD(SC_ERROR_INVALID_ARGUMENT, get[g](w, scene.ground, buffer, scene.ground_n + 1));
    CHECK(all_equal(buffer, sizeof buffer / sizeof *buffer, 12345.0f)); /* never written */
    EXPECT(SC_OK, get[g](w, scene.solid, buffer, n));
    CHECK(buffer[3 * n] == 12345.0f && buffer[3 * n - 1] != 12345.0f);
  }

  uint32_t tris[MAXT * 3];
  for (size_t i = 0; i < MAXT * 3; ++i) tris[i] = 0xDEADu;
  count = 77;
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_body_get_surface_triangles(NULL, scene.solid, tris, MAXT, &count));
  CHECK(count == 0);
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_surface_triangles(w, scene.solid, tris, MAXT, NULL));
  MESSAGE_HAS("out_count");
  for (int i = 0; i < 5; ++i) {
    count = 77;
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_surface_triangles(w, bad_ids[i], tris, MAXT, &count));
    CHECK(count == 0);
  }
  /* Count only, then a buffer one triangle too small. */
  size_t surface = 0;
  EXPECT(SC_OK, sc_body_get_surface_triangles(w, scene.solid, NULL, 0, &surface));
  CHECK(surface == 2 * 6 * 2 * 2); /* 2 triangles per boundary square, 6 faces of 2 x 2 */
  count = 77;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_surface_triangles(w, scene.solid, tris, surface - 1, &count));
  CHECK(count == 0);
  char numbers[64];
  snprintf(numbers, sizeof numbers, "%zu", surface - 1);
  MESSAGE_HAS(numbers);
  snprintf(numbers, sizeof numbers, "%zu", surface);
  MESSAGE_HAS(numbers);
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_surface_triangles(w, scene.solid, tris, 0, &count));
  int untouched = 1;
  for (size_t i = 0; i < MAXT * 3; ++i) untouched &= tris[i] == 0xDEADu;
  CHECK(untouched);
  EXPECT(SC_OK, sc_body_get_surface_triangles(w, scene.solid, tris, surface, &count));
  CHECK(count == surface && tris[3 * surface] == 0xDEADu);
  size_t ground_tris = 0;
  EXPECT(SC_OK, sc_body_get_surface_triangles(w, scene.ground, tris, MAXT, &ground_tris));
  CHECK(ground_tris == 2 && memcmp(tris, ground_triangles, sizeof ground_triangles) == 0);
}

static void setters(void) {
  ScWorld *w = scene.world;
  const SetFn set[3] = {sc_body_set_velocities, sc_body_set_positions, sc_body_set_external_forces};
  const char *names[3] = {"sc_body_set_velocities", "sc_body_set_positions",
                          "sc_body_set_external_forces"};
  const size_t n = scene.solid_n;
  float values[(MAXV + 1) * 3];
  for (int s = 0; s < 3; ++s) {
    printf("   (%s)\n", names[s]);
    memcpy(values, baseline.solid_x, sizeof baseline.solid_x);
    BAD(SC_ERROR_NULL_ARGUMENT, set[s](NULL, scene.solid, values, n));
    if (s != 2) BAD(SC_ERROR_NULL_ARGUMENT, set[s](w, scene.solid, NULL, n));
    for (int i = 0; i < 5; ++i) BAD(SC_ERROR_INVALID_HANDLE, set[s](w, bad_ids[i], values, n));
    if (s != 2) BAD(SC_ERROR_NULL_ARGUMENT, set[s](w, bad_ids[1], NULL, n)); /* NULL first */
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.solid, values, n - 1));
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.solid, values, n + 1));
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.solid, values, SIZE_MAX));
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.ground, values, scene.ground_n - 1));
    values[3 * (n - 1) + 2] = NAN;
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.solid, values, n));
    values[3 * (n - 1) + 2] = -INFINITY;
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.solid, values, n));
    values[0] = INFINITY;
    BAD(SC_ERROR_INVALID_ARGUMENT, set[s](w, scene.ground, values, scene.ground_n));
    BAD(SC_ERROR_INVALID_HANDLE, set[s](w, bad_ids[2], values, n + 5)); /* handle before count */
  }
  if (n != 0) {
    /* set_positions NULL with count 0 is a wrong count. */
    BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_positions(w, scene.solid, NULL, 0));
    /* External forces: NULL clears, with count 0 or the vertex count; another count is wrong. */
    BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_set_external_forces(w, scene.solid, NULL, n + 1));
  }
}

/* The bad values of each ScContactDef field, shared by add_contact and the implicit surface. */
typedef struct BadField {
  const char *name;
  size_t offset;
  double value;
} BadField;
#define FIELD(f) #f, offsetof(ScContactDef, f)
static const BadField bad_contact_fields[] = {
    {FIELD(friction), -0.1},         {FIELD(friction), -INFINITY},
    {FIELD(friction), NAN},          {FIELD(friction), INFINITY},
    {FIELD(radius_multiplier), 0.0}, {FIELD(radius_multiplier), -1.5},
    {FIELD(radius_multiplier), NAN}, {FIELD(radius_multiplier), INFINITY},
    {FIELD(kernel_tolerance), 0.0},  {FIELD(kernel_tolerance), -1e-3},
    {FIELD(kernel_tolerance), NAN},  {FIELD(kernel_tolerance), INFINITY},
    {FIELD(offset), NAN},            {FIELD(offset), INFINITY},
    {FIELD(offset), -INFINITY},
};
#undef FIELD
#define BAD_FIELD_COUNT (sizeof bad_contact_fields / sizeof *bad_contact_fields)

static ScContactDef with_bad_field(size_t i) {
  ScContactDef d = sc_default_contact_def();
  memcpy((char *)&d + bad_contact_fields[i].offset, &bad_contact_fields[i].value, sizeof(double));
  return d;
}

static void add_contact(void) {
  ScWorld *w = scene.world;
  const ScBodyId solid = scene.solid, ground = scene.ground, plate = scene.plate;
  ScContactDef def = sc_default_contact_def();

  /* NULL pointers, then handles (surface_body before point_body). */
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact(NULL, ground, solid, &def));
  MESSAGE_HAS("world");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact(w, plate, solid, NULL));
  MESSAGE_HAS("def");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact(w, bad_ids[1], solid, NULL)); /* NULL first */
  for (int i = 0; i < 5; ++i) {
    printf("   (handle: %s)\n", bad_id_names[i]);
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_add_contact(w, bad_ids[i], solid, &def));
    MESSAGE_HAS("surface_body");
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_add_contact(w, plate, bad_ids[i], &def));
    MESSAGE_HAS("point_body");
  }
  BAD(SC_ERROR_INVALID_HANDLE, sc_world_add_contact(w, bad_ids[2], bad_ids[1], &def));
  MESSAGE_HAS("surface_body");

  /* Cookies: after handles, before values. */
  ScContactDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact(w, plate, solid, &zeroed));
  MESSAGE_HAS("ScContactDef");
  ScContactDef tampered = def;
  tampered.internal_cookie ^= 1;
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact(w, plate, solid, &tampered));
  tampered.internal_cookie = sc_default_solid_def().internal_cookie;
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact(w, plate, solid, &tampered));
  tampered.internal_cookie = sc_default_world_def().internal_cookie;
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact(w, plate, solid, &tampered));
  BAD(SC_ERROR_INVALID_HANDLE, sc_world_add_contact(w, bad_ids[0], solid, &zeroed));
  zeroed.friction = -1.0;
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact(w, solid, solid, &zeroed));

  /* Def values, field by field; the first bad field is reported. */
  for (size_t i = 0; i < BAD_FIELD_COUNT; ++i) {
    ScContactDef d = with_bad_field(i);
    BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, plate, solid, &d));
    MESSAGE_HAS(bad_contact_fields[i].name);
  }
  def.surface = 2;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, plate, solid, &def));
  MESSAGE_HAS("surface = 2");
  def.surface = 0xFFFFFFFFu;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, plate, solid, &def));
  def.friction = -1.0; /* friction before surface */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, plate, solid, &def));
  MESSAGE_HAS("friction");
  def = sc_default_contact_def();

  /* The pair: a kinematic body with itself, two kinematic bodies, a pair declared already. */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, ground, ground, &def));
  MESSAGE_HAS("cannot meet itself");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, ground, plate, &def));
  MESSAGE_HAS("kinematic");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, plate, ground, &def));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, ground, solid, &def));
  MESSAGE_HAS("already declared");
  def.surface = SC_SURFACE_POLYGONAL; /* another model does not make it another pair */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(w, ground, solid, &def));
  def = sc_default_contact_def();

  /* In another world: the reverse pair is a pair of its own; any finite offset is fine;
   * the polygonal model; a pair removed can be declared again. */
  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  ScBodyId a, b, k;
  ScSolidDef sdef = sc_default_solid_def();
  MUST(sc_world_add_solid(other, &sdef, tet_x, 4, tet_t, 1, &a));
  MUST(sc_world_add_solid(other, &sdef, tet_x, 4, tet_t, 1, &b));
  MUST(sc_world_add_kinematic_mesh(other, ground_positions, 4, ground_triangles, 2, &k));
  EXPECT(SC_OK, sc_world_add_contact(other, a, b, &def));
  EXPECT(SC_OK, sc_world_add_contact(other, b, a, &def));
  def.offset = -0.01;
  def.friction = 2.0;
  EXPECT(SC_OK, sc_world_add_contact(other, k, a, &def));
  def.offset = 0.01;
  def.surface = SC_SURFACE_POLYGONAL;
  EXPECT(SC_OK, sc_world_add_contact(other, a, k, &def));
  EXPECT(SC_OK, sc_world_remove_contact(other, k, a));
  EXPECT(SC_OK, sc_world_add_contact(other, k, a, &def));
  /* A surface without a triangle of positive area has nothing to contact; a kernel radius
   * whose square overflows is refused. */
  def = sc_default_contact_def();
  const float flat[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t tri[3] = {0, 1, 2};
  ScBodyId z;
  MUST(sc_world_add_kinematic_mesh(other, flat, 3, tri, 1, &z));
  EXPECT(SC_ERROR_INVALID_MESH, sc_world_add_contact(other, z, a, &def));
  MESSAGE_HAS("positive area");
  def.radius_multiplier = 1e300;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, k, b, &def));
  MESSAGE_HAS("radius_multiplier");
  sc_world_destroy(other);
}

/* sc_world_add_contact_group. Its refused calls use the list {plate, solid, ...}: a pair
 * left behind would show as (solid, plate) or (plate, solid) declared at the end of main. */
static void add_contact_group(void) {
  ScWorld *w = scene.world;
  const ScBodyId solid = scene.solid, ground = scene.ground, plate = scene.plate;
  ScContactDef def = sc_default_contact_def();
  ScBodyId list[3] = {plate, solid, ground};

  /* NULL pointers (world, def, then bodies with a count), then the count. */
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact_group(NULL, list, 2, &def));
  MESSAGE_HAS("world is NULL");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact_group(w, list, 2, NULL));
  MESSAGE_HAS("def is NULL");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact_group(w, NULL, 2, &def));
  MESSAGE_HAS("bodies is NULL but body_count = 2");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_add_contact_group(w, NULL, SIZE_MAX, NULL)); /* def first */
  MESSAGE_HAS("def is NULL");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact_group(w, list, SIZE_MAX, &def));
  MESSAGE_HAS("body_count");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact_group(w, list, SIZE_MAX / 8 + 1, &def));
  MESSAGE_HAS("too large");

  /* Handles, each place of the list, before the cookie: the valid pairs before a bad
   * handle are not added either. */
  ScContactDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  for (int i = 0; i < 5; ++i) {
    printf("   (handle: %s)\n", bad_id_names[i]);
    ScBodyId with_bad[3] = {plate, solid, bad_ids[i]};
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_add_contact_group(w, with_bad, 3, &def));
    MESSAGE_HAS("bodies[2] = {index");
    with_bad[0] = bad_ids[i];
    with_bad[2] = ground;
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_add_contact_group(w, with_bad, 3, &zeroed));
    MESSAGE_HAS("bodies[0]");
  }

  /* Cookies, then the fields in declaration order, self_contact last. */
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact_group(w, list, 2, &zeroed));
  MESSAGE_HAS("ScContactDef");
  ScContactDef tampered = def;
  tampered.internal_cookie = sc_default_solid_def().internal_cookie;
  BAD(SC_ERROR_UNINITIALIZED_DEF, sc_world_add_contact_group(w, list, 2, &tampered));
  for (size_t i = 0; i < BAD_FIELD_COUNT; ++i) {
    ScContactDef d = with_bad_field(i);
    d.self_contact = 5;
    BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact_group(w, list, 2, &d));
    MESSAGE_HAS(bad_contact_fields[i].name);
  }
  def.surface = 2;
  def.self_contact = 5;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact_group(w, list, 2, &def));
  MESSAGE_HAS("surface = 2");
  def.surface = SC_SURFACE_SMOOTH;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact_group(w, list, 2, &def));
  MESSAGE_HAS("def->self_contact = 5 must be 0 or 1");
  def.self_contact = 0xFFFFFFFFu;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact_group(w, list, 2, &def));
  MESSAGE_HAS("self_contact");
  def = sc_default_contact_def();

  /* Calls that add nothing succeed: no bodies, one body, only pairs of kinematic bodies or
   * pairs declared already ((ground, solid) is the scene's pair). */
  EXPECT(SC_OK, sc_world_add_contact_group(w, NULL, 0, &def));
  EXPECT(SC_OK, sc_world_add_contact_group(w, list, 1, &def));
  ScBodyId meshes[3] = {ground, plate, ground};
  EXPECT(SC_OK, sc_world_add_contact_group(w, meshes, 3, &def));
  expect_unchanged(__LINE__);

  /* In another world: a point set is only ever the point body; a group adds what is not
   * declared yet, once; a surface that cannot be built fails the whole group. */
  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  ScBodyId a, b, k, cloud, z;
  ScSolidDef sdef = sc_default_solid_def();
  MUST(sc_world_add_solid(other, &sdef, tet_x, 4, tet_t, 1, &a));
  MUST(sc_world_add_solid(other, &sdef, tet_x, 4, tet_t, 1, &b));
  MUST(sc_world_add_kinematic_mesh(other, ground_positions, 4, ground_triangles, 2, &k));
  const float point[3] = {0, -1, 0};
  MUST(sc_world_add_kinematic_points(other, point, 1, &cloud));
  const float flat[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t tri[3] = {0, 1, 2};
  MUST(sc_world_add_kinematic_mesh(other, flat, 3, tri, 1, &z));
  ScBodyId failing[4] = {k, a, b, z};
  EXPECT(SC_ERROR_INVALID_MESH, sc_world_add_contact_group(other, failing, 4, &def));
  MESSAGE_HAS("positive area");
  EXPECT(SC_OK, sc_world_add_contact(other, k, a, &def)); /* the failed group left it free */
  ScBodyId group[4] = {cloud, k, a, b};
  EXPECT(SC_OK, sc_world_add_contact_group(other, group, 4, &def));
  /* (k, a) was declared; the group added (k, b), (a, cloud), (a, k), (a, b), (b, cloud),
   * (b, k), (b, a), and neither (cloud, *) nor (k, cloud). */
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, b, cloud, &def));
  MESSAGE_HAS("already declared");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, k, b, &def));
  MESSAGE_HAS("already declared");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, cloud, a, &def));
  MESSAGE_HAS("kinematic point set");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_add_contact(other, k, cloud, &def));
  MESSAGE_HAS("both kinematic");
  EXPECT(SC_OK, sc_world_add_contact_group(other, group, 4, &def));
  EXPECT(SC_OK, sc_world_step(other, 0.01));
  sc_world_destroy(other);
}

static void remove_contact(void) {
  ScWorld *w = scene.world;
  const ScBodyId solid = scene.solid, ground = scene.ground, plate = scene.plate;
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_remove_contact(NULL, ground, solid));
  MESSAGE_HAS("world");
  for (int i = 0; i < 5; ++i) {
    printf("   (handle: %s)\n", bad_id_names[i]);
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_remove_contact(w, bad_ids[i], solid));
    MESSAGE_HAS("surface_body");
    BAD(SC_ERROR_INVALID_HANDLE, sc_world_remove_contact(w, ground, bad_ids[i]));
    MESSAGE_HAS("point_body");
  }
  /* Pairs that were never declared: the reverse of the declared one, and others. */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_remove_contact(w, solid, ground));
  MESSAGE_HAS("no contact");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_remove_contact(w, plate, solid));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_remove_contact(w, ground, plate));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_remove_contact(w, solid, solid));

  /* In another world: a pair removed twice; a pair gone with its body. */
  ScWorldDef wdef = sc_default_world_def();
  ScWorld *other = NULL;
  MUST(sc_world_create(&wdef, &other));
  ScBodyId a, k;
  ScSolidDef sdef = sc_default_solid_def();
  ScContactDef def = sc_default_contact_def();
  MUST(sc_world_add_solid(other, &sdef, tet_x, 4, tet_t, 1, &a));
  MUST(sc_world_add_kinematic_mesh(other, ground_positions, 4, ground_triangles, 2, &k));
  MUST(sc_world_add_contact(other, k, a, &def));
  EXPECT(SC_OK, sc_world_remove_contact(other, k, a));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_remove_contact(other, k, a));
  MUST(sc_world_add_contact(other, k, a, &def));
  MUST(sc_world_remove_body(other, k));
  EXPECT(SC_ERROR_INVALID_HANDLE, sc_world_remove_contact(other, k, a));
  sc_world_destroy(other);
}

static void contact_impulses(void) {
  const ScWorld *w = scene.world;
  const size_t n = scene.solid_n;
  float buffer[(MAXV + 1) * 3];
  for (size_t i = 0; i < sizeof buffer / sizeof *buffer; ++i) buffer[i] = 12345.0f;
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_body_get_contact_impulses(NULL, scene.solid, buffer, n));
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_contact_impulses(w, scene.solid, NULL, n));
  MESSAGE_HAS("out_impulses");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_body_get_contact_impulses(w, bad_ids[1], NULL, n));
  for (int i = 0; i < 5; ++i)
    BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_contact_impulses(w, bad_ids[i], buffer, n));
  BAD(SC_ERROR_INVALID_HANDLE, sc_body_get_contact_impulses(w, bad_ids[2], buffer, n + 7));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_contact_impulses(w, scene.solid, buffer, n - 1));
  MESSAGE_HAS("vertex_count");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_contact_impulses(w, scene.solid, buffer, n + 1));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_contact_impulses(w, scene.solid, NULL, 0));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_contact_impulses(w, scene.solid, buffer, SIZE_MAX));
  BAD(SC_ERROR_INVALID_ARGUMENT,
      sc_body_get_contact_impulses(w, scene.ground, buffer, scene.ground_n + 1));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_body_get_contact_impulses(w, scene.plate, buffer, n));
  CHECK(all_equal(buffer, sizeof buffer / sizeof *buffer, 12345.0f)); /* never written */
  EXPECT(SC_OK, sc_body_get_contact_impulses(w, scene.solid, buffer, n));
  CHECK(buffer[3 * n] == 12345.0f && memcmp(buffer, baseline.solid_impulses, 3 * n * sizeof(float)) == 0);
  /* The plate is in contact with nothing: zero impulses. */
  for (size_t i = 0; i < sizeof buffer / sizeof *buffer; ++i) buffer[i] = 12345.0f;
  EXPECT(SC_OK, sc_body_get_contact_impulses(w, scene.plate, buffer, 4));
  CHECK(all_equal(buffer, 12, 0.0f) && buffer[12] == 12345.0f);
}

/* A closed surface for the implicit-surface checks: the octahedron |x| + |y| + |z| = 1. */
static const float octa_x[6 * 3] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
static const uint32_t octa_t[8 * 3] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                       2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};

static ScImplicitSurface *const NOT_NULL_SURFACE = (ScImplicitSurface *)&checks; /* a sentinel */

static void implicit_surface_create(void) {
  ScContactDef def = sc_default_contact_def();
  ScImplicitSurface *s = NOT_NULL_SURFACE;
#define CREATE(x, nv, t, nt, d) sc_implicit_surface_create((x), (nv), (t), (nt), (d), &s)
  /* NULL pointers, left to right. */
  EXPECT(SC_ERROR_NULL_ARGUMENT, CREATE(NULL, 6, octa_t, 8, &def));
  CHECK(s == NULL);
  MESSAGE_HAS("positions");
  EXPECT(SC_ERROR_NULL_ARGUMENT, CREATE(octa_x, 6, NULL, 8, &def));
  MESSAGE_HAS("triangles");
  s = NOT_NULL_SURFACE;
  EXPECT(SC_ERROR_NULL_ARGUMENT, CREATE(octa_x, 6, octa_t, 8, NULL));
  CHECK(s == NULL);
  MESSAGE_HAS("def");
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_implicit_surface_create(octa_x, 6, octa_t, 8, &def, NULL));
  MESSAGE_HAS("out_surface");

  /* Cookies: after NULL, before values. */
  ScContactDef zeroed;
  memset(&zeroed, 0, sizeof zeroed);
  s = NOT_NULL_SURFACE;
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, CREATE(octa_x, 6, octa_t, 8, &zeroed));
  CHECK(s == NULL);
  ScContactDef tampered = def;
  tampered.internal_cookie = sc_default_solid_def().internal_cookie;
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, CREATE(octa_x, 6, octa_t, 8, &tampered));
  EXPECT(SC_ERROR_NULL_ARGUMENT, CREATE(NULL, 6, octa_t, 8, &zeroed));
  EXPECT(SC_ERROR_UNINITIALIZED_DEF, CREATE(NULL, 0, NULL, 0, &zeroed));

  /* Argument values, left to right: counts, coordinates, the def's fields. */
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(NULL, 0, octa_t, 8, &def));
  MESSAGE_HAS("vertex_count");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, SIZE_MAX, octa_t, 8, &def));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, (size_t)UINT32_MAX + 2, octa_t, 8, &def));
  float x[7 * 3];
  memcpy(x, octa_x, sizeof octa_x);
  x[3 * 4 + 2] = NAN;
  s = NOT_NULL_SURFACE;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(x, 6, octa_t, 8, &def));
  CHECK(s == NULL);
  MESSAGE_HAS("positions[4]");
  x[3 * 4 + 2] = -INFINITY;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(x, 6, octa_t, 8, &def));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, 6, NULL, 0, &def));
  MESSAGE_HAS("triangle_count");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, 6, octa_t, SIZE_MAX / 3 + 1, &def));
  for (size_t i = 0; i < BAD_FIELD_COUNT; ++i) {
    ScContactDef d = with_bad_field(i);
    s = NOT_NULL_SURFACE;
    EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, 6, octa_t, 8, &d));
    CHECK(s == NULL);
    MESSAGE_HAS(bad_contact_fields[i].name);
  }
  def.surface = 2;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, 6, octa_t, 8, &def));
  MESSAGE_HAS("surface");
  def.surface = 0x80000000u;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, 6, octa_t, 8, &def));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(x, 6, octa_t, 8, &def)); /* coordinates first */
  MESSAGE_HAS("positions[4]");
  def = sc_default_contact_def();

  /* Mesh contents, last. */
  uint32_t t[9 * 3];
  memcpy(t, octa_t, sizeof octa_t);
  t[3 * 7 + 1] = 6; /* index == vertex_count */
  s = NOT_NULL_SURFACE;
  EXPECT(SC_ERROR_INVALID_MESH, CREATE(octa_x, 6, t, 8, &def));
  CHECK(s == NULL);
  MESSAGE_HAS("triangles[7]");
  t[3 * 7 + 1] = 0xFFFFFFFFu;
  EXPECT(SC_ERROR_INVALID_MESH, CREATE(octa_x, 6, t, 8, &def));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(x, 6, t, 8, &def)); /* values before contents */
  def.kernel_tolerance = 0.0;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, CREATE(octa_x, 6, t, 8, &def));
  def = sc_default_contact_def();
  t[3 * 7 + 1] = t[3 * 7 + 2]; /* repeated index */
  EXPECT(SC_ERROR_INVALID_MESH, CREATE(octa_x, 6, t, 8, &def));
  /* No triangle of positive area: no surface (either model). */
  const float flat[9] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t flat_t[6] = {0, 1, 2, 2, 0, 1};
  EXPECT(SC_ERROR_INVALID_MESH, CREATE(flat, 3, flat_t, 2, &def));
  MESSAGE_HAS("positive area");
  def.surface = SC_SURFACE_POLYGONAL;
  s = NOT_NULL_SURFACE;
  EXPECT(SC_ERROR_INVALID_MESH, CREATE(flat, 3, flat_t, 2, &def));
  CHECK(s == NULL);
  def = sc_default_contact_def();

  /* Good: a zero-area triangle among good ones is accepted, so is an unused vertex. */
  memcpy(x, octa_x, sizeof octa_x);
  x[18] = 1.0f; /* vertex 6 = vertex 0 */
  x[19] = 0.0f;
  x[20] = 0.0f;
  memcpy(t, octa_t, sizeof octa_t);
  t[24] = 0;
  t[25] = 6;
  t[26] = 2;
  EXPECT(SC_OK, CREATE(x, 7, t, 9, &def));
  CHECK(s != NULL && s != NOT_NULL_SURFACE);
  sc_implicit_surface_destroy(s);
  EXPECT(SC_OK, CREATE(x, 7, octa_t, 8, &def));
  sc_implicit_surface_destroy(s);
#undef CREATE
}

static void implicit_surface_potential(void) {
  ScContactDef def = sc_default_contact_def();
  ScImplicitSurface *s = NULL;
  MUST(sc_implicit_surface_create(octa_x, 6, octa_t, 8, &def, &s));
  float q[4 * 3] = {0, 0, 0, 2, 0, 0, 0.2f, 0.3f, -0.1f, 0, -3, 0};
  float phi[5], grad[5 * 3];
  for (int i = 0; i < 5; ++i) phi[i] = 777.0f;
  for (int i = 0; i < 15; ++i) grad[i] = 777.0f;
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_implicit_surface_potential(NULL, q, 4, phi, grad));
  MESSAGE_HAS("surface");
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_implicit_surface_potential(s, NULL, 4, phi, grad));
  MESSAGE_HAS("points");
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_implicit_surface_potential(s, q, 4, NULL, grad));
  MESSAGE_HAS("out_potentials");
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_implicit_surface_potential(NULL, NULL, 4, NULL, NULL));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_implicit_surface_potential(s, q, SIZE_MAX, phi, grad));
  /* A non-finite point: its index is named, nothing is written. */
  q[3 * 2 + 1] = NAN;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_implicit_surface_potential(s, q, 4, phi, grad));
  MESSAGE_HAS("points[2]");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_implicit_surface_potential(s, q, 4, phi, NULL));
  q[3 * 2 + 1] = 0.3f;
  q[3 * 3 + 0] = -INFINITY;
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_implicit_surface_potential(s, q, 4, phi, grad));
  MESSAGE_HAS("points[3]");
  CHECK(all_equal(phi, 5, 777.0f) && all_equal(grad, 15, 777.0f));
  q[3 * 3 + 0] = 0.0f;
  /* Good calls: out_gradients NULL; no points at all. */
  EXPECT(SC_OK, sc_implicit_surface_potential(s, q, 4, phi, NULL));
  CHECK(phi[0] < 0.0f && phi[1] > 0.0f && phi[3] > 0.0f && phi[4] == 777.0f);
  CHECK(all_equal(grad, 15, 777.0f));
  EXPECT(SC_OK, sc_implicit_surface_potential(s, q, 4, phi, grad));
  CHECK(grad[3] > 0.9f && grad[3 * 3 + 1] < -0.9f && grad[12] == 777.0f);
  EXPECT(SC_OK, sc_implicit_surface_potential(s, NULL, 0, NULL, NULL));
  /* The message of a failure stays through destroy. */
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_implicit_surface_potential(NULL, q, 4, phi, grad));
  char kept[512];
  snprintf(kept, sizeof kept, "%s", sc_last_error_message());
  sc_implicit_surface_destroy(s);
  CHECK(strcmp(sc_last_error_message(), kept) == 0);
}

/* sc_world_save_state / sc_world_restore_state: NULLs, a small capacity, and buffers that
 * are truncated, corrupted, of another layout or another version. */
static void save_restore_state(void) {
  ScWorld *w = scene.world;
  size_t size = 77;
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_save_state(NULL, NULL, 0, &size));
  MESSAGE_HAS("world");
  CHECK(size == 0);
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_save_state(w, NULL, 0, NULL));
  MESSAGE_HAS("out_size");
  EXPECT(SC_OK, sc_world_save_state(w, NULL, 0, &size));
  CHECK(size > 52);
  unsigned char *good = (unsigned char *)malloc(size + 1);
  unsigned char *bad = (unsigned char *)malloc(size + 1);
  memset(good, 0xAB, size + 1);
  size_t got = 77;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_save_state(w, good, size - 1, &got));
  MESSAGE_HAS("capacity");
  CHECK(got == 0);
  int untouched = 1;
  for (size_t i = 0; i <= size; ++i) untouched &= good[i] == 0xAB;
  CHECK(untouched);
  EXPECT(SC_OK, sc_world_save_state(w, good, size + 1, &got));
  CHECK(got == size && good[size] == 0xAB);

  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_restore_state(NULL, good, size));
  MESSAGE_HAS("world");
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_restore_state(w, NULL, size));
  MESSAGE_HAS("bytes");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, NULL, 0));
  MESSAGE_HAS("truncated");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, good, 10));
  MESSAGE_HAS("truncated");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, good, size - 1));
  MESSAGE_HAS("truncated");
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, good, size + 1));
  MESSAGE_HAS("size");
  memcpy(bad, good, size);
  bad[size / 2] ^= 0x01;
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, bad, size));
  MESSAGE_HAS("corrupted");
  memcpy(bad, good, size);
  bad[0] = 'X';
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, bad, size));
  MESSAGE_HAS("not a smoothcontact state");
  memcpy(bad, good, size);
  bad[14] ^= 0x01; /* the minor version */
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, bad, size));
  MESSAGE_HAS("another library version");
  /* another world: a single tet */
  ScWorldDef wdef = sc_default_world_def();
  wdef.thread_count = 1;
  ScWorld *other = NULL;
  ScSolidDef sdef = sc_default_solid_def();
  ScBodyId id;
  MUST(sc_world_create(&wdef, &other));
  MUST(sc_world_add_solid(other, &sdef, tet_x, 4, tet_t, 1, &id));
  size_t osize = 0;
  MUST(sc_world_save_state(other, NULL, 0, &osize));
  unsigned char *foreign = (unsigned char *)malloc(osize);
  MUST(sc_world_save_state(other, foreign, osize, &osize));
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(w, foreign, osize));
  MESSAGE_HAS("another world layout");
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_restore_state(other, good, size));
  MESSAGE_HAS("another world layout");
  sc_world_destroy(other);
  free(foreign);
  /* its own state restores and changes nothing observable */
  EXPECT(SC_OK, sc_world_restore_state(w, good, size));
  expect_unchanged(__LINE__);
  free(good);
  free(bad);
}

static int stop_always(void *user) {
  (void)user;
  return 1;
}

static void ignore_log(void *user, uint32_t level, const char *text) {
  (void)user;
  (void)level;
  (void)text;
}

/* sc_world_set_interrupt_callback and sc_set_log_callback. */
static void callbacks(void) {
  BAD(SC_ERROR_NULL_ARGUMENT, sc_world_set_interrupt_callback(NULL, stop_always, NULL));
  MESSAGE_HAS("world");
  EXPECT(SC_OK, sc_world_set_interrupt_callback(scene.world, stop_always, NULL));
  BAD(SC_INTERRUPTED, sc_world_step(scene.world, 0.01));
  MESSAGE_HAS("interrupt");
  EXPECT(SC_OK, sc_world_set_interrupt_callback(scene.world, NULL, NULL));
  /* the log callback returns nothing and leaves the last error message alone */
  EXPECT(SC_ERROR_NULL_ARGUMENT, sc_world_step(NULL, 0.01));
  char kept[512];
  snprintf(kept, sizeof kept, "%s", sc_last_error_message());
  sc_set_log_callback(ignore_log, NULL);
  CHECK(strcmp(sc_last_error_message(), kept) == 0);
  BAD(SC_ERROR_INVALID_ARGUMENT, sc_world_step(scene.world, -1.0));
  EXPECT(SC_ERROR_INVALID_ARGUMENT, sc_world_step(scene.world, -1.0));
  sc_set_log_callback(NULL, NULL);
  CHECK(strcmp(sc_last_error_message(), message) == 0);
}

/* After all that, the scene steps exactly like its twin. */
static void still_steps(void) {
  for (int s = 0; s < 3; ++s) {
    EXPECT(SC_OK, sc_world_step(scene.world, 0.01));
    EXPECT(SC_OK, sc_world_step(twin.world, 0.01));
  }
  Snapshot a, b;
  snapshot(&scene, &a);
  snapshot(&twin, &b);
  CHECK(memcmp(a.solid_x, b.solid_x, sizeof a.solid_x) == 0);
  CHECK(memcmp(a.solid_v, b.solid_v, sizeof a.solid_v) == 0);
  CHECK(memcmp(a.ground_x, b.ground_x, sizeof a.ground_x) == 0);
  CHECK(a.stats.newton_iterations == b.stats.newton_iterations);
  CHECK(memcmp(a.solid_impulses, b.solid_impulses, sizeof a.solid_impulses) == 0);
  CHECK(memcmp(a.ground_impulses, b.ground_impulses, sizeof a.ground_impulses) == 0);
  /* The animated top face reached its lifted target and stays there. */
  for (int v = 0; v < 9; ++v) {
    const float *x = a.solid_x + 3 * top_face[v];
    const float *x0 = scene.cube.positions + 3 * top_face[v];
    CHECK(x[0] == x0[0] && x[2] == x0[2] && x[1] == x0[1] + 0.01f);
  }
  /* Removing a body for real works, and then its id is refused. */
  EXPECT(SC_OK, sc_world_remove_body(scene.world, scene.ground));
  EXPECT(SC_ERROR_INVALID_HANDLE, sc_world_remove_body(scene.world, scene.ground));
  size_t count = 77;
  EXPECT(SC_ERROR_INVALID_HANDLE, sc_body_get_vertex_count(scene.world, scene.ground, &count));
  CHECK(count == 0);
  EXPECT(SC_OK, sc_world_step(scene.world, 0.01));
}

int main(void) {
  printf("smoothcontact %s\n", sc_version_string());
  build_scene(&scene);
  build_scene(&twin);
  bad_ids[0] = (ScBodyId){0, 0};
  bad_ids[1] = scene.removed;
  bad_ids[2] = twin.solid;
  bad_ids[3] = (ScBodyId){12345, 0xFFFFFFF0u};
  bad_ids[4] = (ScBodyId){scene.solid.index, 0};
  snapshot(&scene, &baseline);
  /* The cube presses on the ground, so "unchanged" covers non-zero contact impulses. */
  double pressed = 0.0;
  for (size_t v = 0; v < scene.solid_n; ++v) pressed += baseline.solid_impulses[3 * v + 1];
  CHECK(pressed > 1.0);

  status_and_messages();
  defaults();
  world_create();
  world_step_gravity_stats();
  add_solid();
  add_kinematic_mesh();
  add_kinematic_points();
  add_shell();
  add_rigid();
  rigid_motion();
  remove_body();
  body_is_valid();
  body_get_kind();
  animated();
  getters();
  setters();
  add_contact();
  add_contact_group();
  remove_contact();
  contact_impulses();
  implicit_surface_create();
  implicit_surface_potential();
  save_restore_state();
  callbacks();
  expect_unchanged(__LINE__);
  still_steps();
  /* No refused add_contact left a pair behind: the one tried most is still free; nor did a
   * refused group (its list starts plate, solid). */
  ScContactDef cdef = sc_default_contact_def();
  EXPECT(SC_OK, sc_world_add_contact(scene.world, scene.plate, scene.solid, &cdef));
  EXPECT(SC_OK, sc_world_add_contact(scene.world, scene.solid, scene.plate, &cdef));

  sc_world_destroy(scene.world);
  sc_world_destroy(twin.world);
  box_mesh_free(&scene.cube);
  box_mesh_free(&twin.cube);
  printf("bad_input: %d checks, %d failed\n", checks, failures);
  return failures == 0 ? 0 : 1;
}
