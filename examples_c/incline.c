/* Coulomb friction seen from a C host: a soft block on a rough kinematic plane sticks below
 * the friction angle and slides with the Coulomb acceleration above it, in any azimuth.
 *
 * Block: 0.1 m, 3 x 3 x 3 cells of 6 tets, default solid def (rho = 1000, E = 1e5, nu = 0.4),
 * resting on a kinematic 4 m x 4 m ground grid (40 x 40 cells, facing +y); contact
 * (ground = surface, block = points) with friction mu = 0.5. The slope is made by tilting
 * gravity: g = 9.81 (sin t cos a, -cos t, sin t sin a) for slope t and downhill azimuth a,
 * which is the same physics as tilting the plane and exact for every azimuth.
 *
 * Checks and their tolerances:
 *  - stick, t = 20 deg (tan t = 0.36 < mu): after 0.6 s of settling, over the next 0.5 s the
 *    block's mean velocity stays below 1e-5 m/s and it moves less than 1e-5 m. A sticking
 *    contact must not creep; the bound leaves room for the settling of the elastic block
 *    (measured ~1e-7 m/s) and is 5 orders below the sliding speeds of the next check.
 *  - slide, t = 35 deg (tan t = 0.70 > mu), at azimuths 0, 50 and 200 degrees: the downhill
 *    acceleration over the second half of 0.4 s equals g (sin t - mu cos t) = 1.609 m/s^2
 *    within 2%: the block slides as a rigid body once the transient of landing on its own
 *    weight has passed, so the remaining error is the solver tolerance and the elastic
 *    rocking of the block (measured under 0.1%). A pyramidal cone would be off by up to
 *    29% (4 sides) in some azimuth; the polar cone must not be. */
#include "smoothcontact.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "box_mesh.h"

static const double G = 9.81, MU = 0.5, DT = 0.01;
static const double PI = 3.14159265358979323846;
static int failures = 0;

static void must(ScStatus status, const char *what) {
  if (status != SC_OK) {
    fprintf(stderr, "%s failed: %s: %s\n", what, sc_status_string(status), sc_last_error_message());
    exit(1);
  }
}

typedef struct Scene {
  ScWorld *world;
  ScBodyId block;
  size_t n;
  float *x, *v;
} Scene;

static Scene scene(double slope, double azimuth) {
  Scene s;
  ScWorldDef wdef = sc_default_world_def();
  wdef.gravity[0] = G * sin(slope) * cos(azimuth);
  wdef.gravity[1] = -G * cos(slope);
  wdef.gravity[2] = G * sin(slope) * sin(azimuth);
  must(sc_world_create(&wdef, &s.world), "sc_world_create");
  /* ground grid */
  enum { N = 40 };
  static float gp[3 * (N + 1) * (N + 1)];
  static uint32_t gt[3 * 2 * N * N];
  for (int j = 0; j <= N; ++j)
    for (int i = 0; i <= N; ++i) {
      float *p = gp + 3 * (i + (N + 1) * j);
      p[0] = (float)(0.05 - 2.0 + 4.0 * i / N);
      p[1] = 0.0f;
      p[2] = (float)(0.05 - 2.0 + 4.0 * j / N);
    }
  uint32_t *t = gt;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      uint32_t a = (uint32_t)(i + (N + 1) * j), b = a + 1, c = a + N + 1, d = c + 1;
      /* counter-clockwise seen from +y in the (x, z) grid: a -> c -> b, b -> c -> d */
      t[0] = a; t[1] = c; t[2] = b;
      t[3] = b; t[4] = c; t[5] = d;
      t += 6;
    }
  ScBodyId ground;
  must(sc_world_add_kinematic_mesh(s.world, gp, (size_t)(N + 1) * (N + 1), gt, (size_t)2 * N * N, &ground),
       "sc_world_add_kinematic_mesh");
  BoxMesh m;
  const double lo[3] = {0, 0, 0}, hi[3] = {0.1, 0.1, 0.1};
  if (box_mesh_make(&m, lo, hi, 3, 3, 3) != 0) exit(1);
  ScSolidDef sdef = sc_default_solid_def();
  must(sc_world_add_solid(s.world, &sdef, m.positions, m.vertex_count, m.tets, m.tet_count, &s.block),
       "sc_world_add_solid");
  s.n = m.vertex_count;
  box_mesh_free(&m);
  ScContactDef cdef = sc_default_contact_def();
  cdef.friction = MU;
  must(sc_world_add_contact(s.world, ground, s.block, &cdef), "sc_world_add_contact");
  s.x = (float *)malloc(3 * s.n * sizeof(float));
  s.v = (float *)malloc(3 * s.n * sizeof(float));
  if (!s.x || !s.v) exit(1);
  return s;
}

static void scene_free(Scene *s) {
  sc_world_destroy(s->world);
  free(s->x);
  free(s->v);
}

/* Mean vertex velocity (all vertices have equal lumped mass share on average; the mean of
 * a rigid motion is exact) — used along a direction d. */
static double mean_speed_along(Scene *s, const double d[3]) {
  must(sc_body_get_velocities(s->world, s->block, s->v, s->n), "sc_body_get_velocities");
  double sum = 0;
  for (size_t i = 0; i < s->n; ++i) sum += s->v[3 * i] * d[0] + s->v[3 * i + 1] * d[1] + s->v[3 * i + 2] * d[2];
  return sum / (double)s->n;
}

static double mean_speed(Scene *s) {
  must(sc_body_get_velocities(s->world, s->block, s->v, s->n), "sc_body_get_velocities");
  double m[3] = {0, 0, 0};
  for (size_t i = 0; i < s->n; ++i)
    for (int k = 0; k < 3; ++k) m[k] += s->v[3 * i + k];
  for (int k = 0; k < 3; ++k) m[k] /= (double)s->n;
  return sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
}

int main(void) {
  /* stick */
  {
    Scene s = scene(20.0 * PI / 180.0, 0.0);
    for (int k = 0; k < 60; ++k) must(sc_world_step(s.world, DT), "sc_world_step");
    must(sc_body_get_positions(s.world, s.block, s.x, s.n), "sc_body_get_positions");
    double x0[3] = {s.x[0], s.x[1], s.x[2]};
    double worst = 0;
    for (int k = 0; k < 50; ++k) {
      must(sc_world_step(s.world, DT), "sc_world_step");
      double v = mean_speed(&s);
      if (v > worst) worst = v;
    }
    must(sc_body_get_positions(s.world, s.block, s.x, s.n), "sc_body_get_positions");
    double drift = sqrt((s.x[0] - x0[0]) * (s.x[0] - x0[0]) + (s.x[1] - x0[1]) * (s.x[1] - x0[1]) +
                        (s.x[2] - x0[2]) * (s.x[2] - x0[2]));
    printf("stick at 20 deg: max mean speed %.3e m/s, drift %.3e m\n", worst, drift);
    if (!(worst < 1e-5 && drift < 1e-5)) {
      fprintf(stderr, "FAIL: the block creeps below the friction angle\n");
      ++failures;
    }
    scene_free(&s);
  }
  /* slide, in three azimuths */
  const double slope = 35.0 * PI / 180.0;
  const double expect = G * (sin(slope) - MU * cos(slope));
  const double azimuths[3] = {0.0, 50.0, 200.0};
  for (int a = 0; a < 3; ++a) {
    double az = azimuths[a] * PI / 180.0;
    Scene s = scene(slope, az);
    const double d[3] = {cos(az), 0.0, sin(az)};
    double v_mid = 0;
    for (int k = 1; k <= 40; ++k) {
      must(sc_world_step(s.world, DT), "sc_world_step");
      if (k == 20) v_mid = mean_speed_along(&s, d);
    }
    double acc = (mean_speed_along(&s, d) - v_mid) / (20 * DT);
    printf("slide at 35 deg, azimuth %3.0f deg: a = %.4f m/s^2 (Coulomb %.4f, %+.2f%%)\n", azimuths[a], acc, expect,
           100.0 * (acc / expect - 1.0));
    if (!(fabs(acc - expect) < 0.02 * expect)) {
      fprintf(stderr, "FAIL: sliding acceleration off by more than 2%%\n");
      ++failures;
    }
    scene_free(&s);
  }
  if (failures) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("incline: all checks passed\n");
  return 0;
}
