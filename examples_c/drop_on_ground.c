/* A soft cube dropped on a kinematic ground comes to rest on it, without penetrating it
 * by more than the length tolerance in any step, and the contact impulses balance its weight.
 *
 * Cube: 0.1 m, 3 x 3 x 3 cells of 6 tets, default solid def (rho = 1000, E = 1e5, nu = 0.4),
 * its bottom 5 cm above the ground. Ground: a kinematic 1 m x 1 m grid of 10 x 10 cells at
 * y = 0, facing +y (counter-clockwise seen from above). Contact: ground = surface body, cube =
 * point body, default contact def (smooth surface, no friction). 90 steps of 1/60 s.
 *
 * Checks and their tolerances:
 *  (a) at rest the lowest vertex is within [-tol_len, 1e-3] of the ground, tol_len =
 *      tolerance x the bounding-box diagonal of the cube (docs/API.md "Tolerance"; 1e-6 x 0.173 m).
 *      Below: the solver keeps penetration within tol_len (see (b)). Above: the bottom face
 *      is held by active constraints at phi = 0, and over a flat grid with one normal the
 *      smooth potential is exactly the distance to the plane, so it sits at y = 0 up to about
 *      tol_len (measured: 1.7e-7 m). The 1 mm bound (1% of the cube) is loose on purpose: it
 *      does not depend on how the solver splits tol_len, yet a cube held off the ground by a
 *      wrong offset or by the kernel support (R ~ 0.11 m here) is off by centimetres. The
 *      largest vertex speed at rest must be below 1e-3 m/s: the impact speed is
 *      sqrt(2 g 0.05) ~ 1 m/s and backward Euler at 60 Hz damps the cube's vibration (first
 *      mode ~ 50 Hz) within a few steps, so after 1.5 s anything above 0.1% of the impact
 *      speed means it did not settle (measured: 1.4e-7 m/s).
 *  (b) in every step max_penetration <= tol_len (the allowed penetration, docs/API.md), with the
 *      tolerance taken from the cube at the start of that step, as the library does; a
 *      relative slack of 1e-4 covers computing the diagonal from the float positions.
 *  (c) at rest the y-components of the cube's contact impulses sum to m g dt within 1%
 *      (m = rho V = 1 kg; the lumped masses sum to rho V exactly). The momentum balance of
 *      the last step is impulse - m g dt = m dv (mean velocity change of the cube): with both
 *      ends of the step at rest to the speed bound of (a), |m dv| <= 2e-3 N s would allow
 *      1.2%; measured it is ~1e-7 N s, so 1% has room to spare,
 *      and a missing or doubled substep, a wrong mass or a wrong dt each miss by far more.
 *      The ground's impulses sum to the opposite: the potential depends only on the relative
 *      position of point and surface, so its vertex derivatives sum to minus its point
 *      derivative; the only difference is float rounding of the per-vertex output, 1e-5
 *      relative is ample (a float has 6e-8, over 121 summands).
 *  (d) active_contacts > 0 at rest (it rests on constraints, not on luck). */
#include "smoothcontact.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "box_mesh.h"

#define CELLS 3
#define GROUND_CELLS 10

static const double SIZE = 0.1, DROP = 0.05, GROUND = 1.0;
static const double DT = 1.0 / 60.0, G = 9.81;
static const int STEPS = 90;

static int failures = 0;

static void must(ScStatus status, const char *what) {
  if (status != SC_OK) {
    fprintf(stderr, "%s failed: %s: %s\n", what, sc_status_string(status), sc_last_error_message());
    exit(1);
  }
}

static void check(int ok, const char *what, double value, double lo, double hi) {
  printf("%s %-44s %.6g in [%.6g, %.6g]\n", ok ? "ok  " : "FAIL", what, value, lo, hi);
  if (!ok) ++failures;
}

static void check_range(const char *what, double value, double lo, double hi) {
  check(value >= lo && value <= hi, what, value, lo, hi);
}

/* The diagonal of the bounding box of n points. */
static double bbox_diagonal(const float *x, size_t n) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t v = 0; v < n; ++v)
    for (int r = 0; r < 3; ++r) {
      lo[r] = fmin(lo[r], x[3 * v + r]);
      hi[r] = fmax(hi[r], x[3 * v + r]);
    }
  double d2 = 0.0;
  for (int r = 0; r < 3; ++r) d2 += (hi[r] - lo[r]) * (hi[r] - lo[r]);
  return sqrt(d2);
}

int main(void) {
  /* The cube, its bottom DROP above the ground. */
  BoxMesh cube;
  const double lo[3] = {-SIZE / 2, DROP, -SIZE / 2}, hi[3] = {SIZE / 2, DROP + SIZE, SIZE / 2};
  if (box_mesh_make(&cube, lo, hi, CELLS, CELLS, CELLS) != 0) return 1;

  /* The ground grid: vertex (i, k) at x = -0.5 + i h, z = -0.5 + k h. */
  enum { GN = GROUND_CELLS + 1 };
  static float ground_x[GN * GN * 3];
  static uint32_t ground_t[GROUND_CELLS * GROUND_CELLS * 2 * 3];
  for (int k = 0; k < GN; ++k)
    for (int i = 0; i < GN; ++i) {
      float *p = ground_x + 3 * (i + GN * k);
      p[0] = (float)(-GROUND / 2 + GROUND * i / GROUND_CELLS);
      p[1] = 0.0f;
      p[2] = (float)(-GROUND / 2 + GROUND * k / GROUND_CELLS);
    }
  uint32_t *t = ground_t;
  for (int k = 0; k < GROUND_CELLS; ++k)
    for (int i = 0; i < GROUND_CELLS; ++i) {
      uint32_t a = (uint32_t)(i + GN * k), b = a + 1, c = a + 1 + GN, d = a + GN;
      /* (c - a) x (b - a) and (d - a) x (c - a) point to +y. */
      uint32_t tris[6] = {a, c, b, a, d, c};
      for (int j = 0; j < 6; ++j) *t++ = tris[j];
    }

  ScWorldDef wdef = sc_default_world_def(); /* gravity (0, -9.81, 0), tolerance 1e-6 */
  ScWorld *world = NULL;
  must(sc_world_create(&wdef, &world), "sc_world_create");
  ScSolidDef sdef = sc_default_solid_def();
  ScBodyId body, ground;
  must(sc_world_add_solid(world, &sdef, cube.positions, cube.vertex_count, cube.tets,
                          cube.tet_count, &body),
       "sc_world_add_solid");
  must(sc_world_add_kinematic_mesh(world, ground_x, GN * GN, ground_t,
                                   GROUND_CELLS * GROUND_CELLS * 2, &ground),
       "sc_world_add_kinematic_mesh");
  ScContactDef cdef = sc_default_contact_def();
  must(sc_world_add_contact(world, ground, body, &cdef), "sc_world_add_contact");

  const size_t n = cube.vertex_count;
  float *x = malloc(3 * n * sizeof(float));
  float *v = malloc(3 * n * sizeof(float));
  float *impulses = malloc(3 * n * sizeof(float));
  float *ground_impulses = malloc(3 * GN * GN * sizeof(float));
  if (!x || !v || !impulses || !ground_impulses) return 1;

  /* Zero before the first step. */
  must(sc_body_get_contact_impulses(world, body, impulses, n), "sc_body_get_contact_impulses");
  int zero = 1;
  for (size_t i = 0; i < 3 * n; ++i) zero &= impulses[i] == 0.0f;
  check(zero, "impulses before the first step are zero", 0.0, 0.0, 0.0);

  double worst_penetration_ratio = 0.0, tol_len = 0.0;
  ScStepStats stats = {0};
  for (int step = 0; step < STEPS; ++step) {
    must(sc_body_get_positions(world, body, x, n), "sc_body_get_positions");
    tol_len = wdef.tolerance * bbox_diagonal(x, n);
    must(sc_world_step(world, DT), "sc_world_step");
    must(sc_world_get_step_stats(world, &stats), "sc_world_get_step_stats");
    double ratio = stats.max_penetration / tol_len;
    if (ratio > worst_penetration_ratio) worst_penetration_ratio = ratio;
    if (stats.max_penetration > tol_len * (1.0 + 1e-4))
      printf("     step %d: max_penetration %.3g m > tol_len %.3g m\n", step, stats.max_penetration,
             tol_len);
  }
  /* (b) */
  check_range("(b) max over steps of max_penetration / tol_len", worst_penetration_ratio, 0.0,
              1.0 + 1e-4);

  /* (a) */
  must(sc_body_get_positions(world, body, x, n), "sc_body_get_positions");
  must(sc_body_get_velocities(world, body, v, n), "sc_body_get_velocities");
  double min_y = INFINITY, max_speed = 0.0;
  for (size_t i = 0; i < n; ++i) {
    min_y = fmin(min_y, x[3 * i + 1]);
    double s = sqrt((double)v[3 * i] * v[3 * i] + (double)v[3 * i + 1] * v[3 * i + 1] +
                    (double)v[3 * i + 2] * v[3 * i + 2]);
    max_speed = fmax(max_speed, s);
  }
  tol_len = wdef.tolerance * bbox_diagonal(x, n);
  check_range("(a) lowest vertex at rest (m)", min_y, -tol_len * (1.0 + 1e-4), 1e-3);
  check_range("(a) largest vertex speed at rest (m/s)", max_speed, 0.0, 1e-3);

  /* (c) */
  must(sc_body_get_contact_impulses(world, body, impulses, n), "sc_body_get_contact_impulses");
  must(sc_body_get_contact_impulses(world, ground, ground_impulses, GN * GN),
       "sc_body_get_contact_impulses");
  double on_cube = 0.0, on_ground = 0.0;
  for (size_t i = 0; i < n; ++i) on_cube += impulses[3 * i + 1];
  for (size_t i = 0; i < GN * GN; ++i) on_ground += ground_impulses[3 * i + 1];
  const double weight_dt = sdef.density * SIZE * SIZE * SIZE * G * DT;
  check_range("(c) sum of the cube's y impulses (N s)", on_cube, 0.99 * weight_dt,
              1.01 * weight_dt);
  check_range("(c) sum of the ground's y impulses (N s)", on_ground, -1.01 * weight_dt,
              -0.99 * weight_dt);
  check_range("(c) cube + ground (N s)", on_cube + on_ground, -1e-5 * weight_dt, 1e-5 * weight_dt);

  /* (d) */
  check_range("(d) active_contacts at rest", stats.active_contacts, 1, 1e9);

  printf("drop_on_ground: %d steps, last step %u Newton iterations, %u substeps; %d failed\n", STEPS,
         stats.newton_iterations, stats.substeps, failures);
  free(x);
  free(v);
  free(impulses);
  free(ground_impulses);
  sc_world_destroy(world);
  box_mesh_free(&cube);
  return failures == 0 ? 0 : 1;
}
