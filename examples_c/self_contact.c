/* A corner-pinned sheet lifted from behind by kinematic points, with self-contact declared
 * through a contact group (self_contact = 1).
 *
 * Sheet: 0.6 m x 0.6 m at y = 0, 12 x 12 cells of 2 triangles facing +y (its front is up),
 * default shell def (rho 200, t 1 mm, E 1e6, nu 0.3, D 1e-4 N m), its 4 corners animated
 * (held where they are). Points: 4 kinematic points in a square 0.2 m wide under the
 * sheet's middle, starting 5 mm below it and rising 6 cm over 30 steps of 1/60 s. Contact:
 * one group of {sheet, points} with self_contact = 1, which declares (sheet, points) (a point
 * set has no surface: (points, sheet) is skipped) and (sheet, sheet), the sheet against
 * itself; mu 0.5.
 *
 * Checks:
 *  (a) the group declared exactly those pairs: declaring (sheet, sheet) again is refused as
 *      already declared, and a kinematic body against itself is refused;
 *  (b) the points never cross the sheet: at every step each point is below the sheet over
 *      it (the height of the sheet's triangle over the point's x-z position), by at least
 *      half the thickness less 1e-5 m (the step's length tolerance and round-off); a
 *      one-sided sheet pushed every such point through to its front;
 *  (c) the sheet is lifted: its middle vertex ends above the points' starting height plus
 *      5 cm (the points rose 6 cm; the sheet rests on them, sagging between). */
#include <math.h>
#include <smoothcontact.h>
#include <stdio.h>
#include <string.h>

#define N 12
#define NV ((N + 1) * (N + 1))
#define STEPS 30

static int failures = 0;
#define CHECK(cond, ...)                                    \
  do {                                                      \
    if (!(cond)) {                                          \
      printf("FAIL line %d: %s: ", __LINE__, #cond);        \
      printf(__VA_ARGS__);                                  \
      printf("\n");                                         \
      ++failures;                                           \
    }                                                       \
  } while (0)
#define MUST(call)                                                             \
  do {                                                                         \
    ScStatus s_ = (call);                                                      \
    if (s_ != SC_OK) {                                                         \
      printf("FAIL %s: %d %s\n", #call, (int)s_, sc_last_error_message());     \
      return 1;                                                                \
    }                                                                          \
  } while (0)

static float sheet_x[NV * 3];
static uint32_t sheet_t[2 * N * N * 3];

/* The sheet's height over (x, z): the lowest triangle whose x-z projection contains it. */
static int sheet_height(const float *p, size_t nt, double x, double z, double *y) {
  int found = 0;
  for (size_t k = 0; k < nt; ++k) {
    const float *a = &p[3 * sheet_t[3 * k]], *b = &p[3 * sheet_t[3 * k + 1]], *c = &p[3 * sheet_t[3 * k + 2]];
    double d = (b[0] - a[0]) * (c[2] - a[2]) - (c[0] - a[0]) * (b[2] - a[2]);
    if (d == 0) continue;
    double u = ((x - a[0]) * (c[2] - a[2]) - (c[0] - a[0]) * (z - a[2])) / d;
    double v = ((b[0] - a[0]) * (z - a[2]) - (x - a[0]) * (b[2] - a[2])) / d;
    if (u >= 0 && v >= 0 && u + v <= 1) {
      double h = a[1] + u * (b[1] - a[1]) + v * (c[1] - a[1]);
      if (!found || h < *y) *y = h;
      found = 1;
    }
  }
  return found;
}

static void points_at(int step, float *q) {
  const double start = -0.005, rise = 0.06;
  double y = start + rise * step / STEPS;
  for (int k = 0; k < 4; ++k) {
    q[3 * k + 0] = (float)((k % 2) ? 0.1 : -0.1);
    q[3 * k + 1] = (float)y;
    q[3 * k + 2] = (float)((k / 2) ? 0.1 : -0.1);
  }
}

int main(void) {
  const double half = 0.3;
  for (int j = 0; j <= N; ++j)
    for (int i = 0; i <= N; ++i) {
      float *p = &sheet_x[3 * (i + (N + 1) * j)];
      p[0] = (float)(-half + 2 * half * i / N), p[1] = 0.0f, p[2] = (float)(-half + 2 * half * j / N);
    }
  size_t nt = 0;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      uint32_t a = (uint32_t)(i + (N + 1) * j), b = a + 1, c = a + N + 1, d = c + 1;
      /* counter-clockwise seen from +y */
      sheet_t[3 * nt] = a, sheet_t[3 * nt + 1] = c, sheet_t[3 * nt + 2] = b, ++nt;
      sheet_t[3 * nt] = b, sheet_t[3 * nt + 1] = c, sheet_t[3 * nt + 2] = d, ++nt;
    }

  ScWorldDef wdef = sc_default_world_def();
  wdef.gravity[0] = 0.0, wdef.gravity[1] = -9.81, wdef.gravity[2] = 0.0;
  ScWorld *world = NULL;
  MUST(sc_world_create(&wdef, &world));
  ScBodyId sheet, points;
  ScShellDef sdef = sc_default_shell_def();
  MUST(sc_world_add_shell(world, &sdef, sheet_x, NV, sheet_t, nt, &sheet));
  const uint32_t corners[4] = {0, N, N * (N + 1), NV - 1};
  MUST(sc_body_set_animated_vertices(world, sheet, corners, 4));
  float q[12];
  points_at(0, q);
  MUST(sc_world_add_kinematic_points(world, q, 4, &points));

  ScContactDef cdef = sc_default_contact_def();
  cdef.friction = 0.5;
  cdef.self_contact = 1;
  const ScBodyId group[2] = {sheet, points};
  MUST(sc_world_add_contact_group(world, group, 2, &cdef));
  /* (a) */
  CHECK(sc_world_add_contact(world, sheet, sheet, &cdef) == SC_ERROR_INVALID_ARGUMENT &&
            strstr(sc_last_error_message(), "already declared"),
        "(sheet, sheet) again: %s", sc_last_error_message());
  CHECK(sc_world_add_contact(world, points, points, &cdef) == SC_ERROR_INVALID_ARGUMENT,
        "a point set against itself: %s", sc_last_error_message());

  static float x[NV * 3];
  double worst = -1e30; /* the highest point above the sheet less the clearance (m; < 0 clear) */
  const double clearance = 0.5 * sdef.thickness;
  for (int step = 0; step < STEPS; ++step) {
    points_at(step + 1, q);
    MUST(sc_body_set_animated_positions(world, points, q, 4));
    MUST(sc_world_step(world, 1.0 / 60.0));
    MUST(sc_body_get_positions(world, sheet, x, NV));
    for (int k = 0; k < 4; ++k) {
      double y = 0;
      if (!sheet_height(x, nt, q[3 * k], q[3 * k + 2], &y)) {
        CHECK(0, "step %d: point %d is under no triangle", step, k);
        continue;
      }
      double above = q[3 * k + 1] - (y - clearance);
      if (above > worst) worst = above;
      /* (b) */
      CHECK(above <= 1e-5, "step %d: point %d is %.3g m above the sheet's underside", step, k, above);
    }
  }
  /* (c) */
  const double middle = x[3 * (N / 2 + (N + 1) * (N / 2)) + 1];
  CHECK(middle > -0.005 + 0.05, "the sheet's middle ends at y = %g m", middle);
  printf("self_contact: worst point %.3g m past the sheet's underside, middle at y = %.4f m\n", worst, middle);
  sc_world_destroy(world);
  return failures == 0 ? 0 : 1;
}
