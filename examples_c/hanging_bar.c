/* A bar hanging from its animated (clamped) top face under gravity comes to rest at the static
 * elongation of a bar under its own weight:
 *
 *   u(s) = rho g / E (L s - s^2 / 2)   (s: distance from the top),   delta = u(L) = rho g L^2 / (2 E)
 *
 * Bar: 0.1 x 1 x 0.1 m, rho = 1000 kg/m^3, E = 1e7 Pa, so the largest strain (at the top) is
 * rho g L / E ~ 1e-3 (small strain) and delta ~ 0.49 mm.
 *
 * Tolerance 5% on delta. The 1-D formula neglects:
 *  - the clamp: the top face cannot contract sideways, so over a length of about half the width
 *    (0.05 m) the material is stiffer by (1 - nu) / ((1 + nu)(1 - 2 nu)) = 1.35 (nu = 0.3). There
 *    the strain is ~rho g L / E, so the loss is ~0.05 (1 - 1/1.35) rho g L / E ~ 2.6% of delta;
 *  - discretisation: linear tets reproduce this axial field with nodal errors O((h/L)^2) with
 *    30 cells along the bar (< 0.2%), and the lumped gravity loads differ from consistent ones
 *    by the same order;
 *  - finite strain (neo-Hookean vs linear) at strain 1e-3: ~0.1%; solver tolerance: << 0.1%.
 * So 5% holds the clamp effect with a margin and still catches a wrong modulus, a wrong
 * gravity load or an unconverged solve (each an error of tens of percent). The shape of u is
 * checked too: u(L/2) / u(L) = 0.75, to 3% (the clamp shifts both by about the same amount).
 *
 * Backward Euler with large steps (and some Rayleigh damping) brings the bar to rest quickly;
 * the loop stops when the elongation stops changing. */
#include "smoothcontact.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "box_mesh.h"

#define NX 3
#define NY 30
#define NZ 3

static const double L = 1.0, WIDTH = 0.1;
static const double RHO = 1000.0, E = 1e7, NU = 0.3, G = 9.81;

static void must(ScStatus status, const char *what) {
  if (status != SC_OK) {
    fprintf(stderr, "%s failed: %s: %s\n", what, sc_status_string(status), sc_last_error_message());
    exit(1);
  }
}

/* Mean downward displacement of the layer j of vertices. */
static double layer_drop(const BoxMesh *m, const float *x, int j) {
  double sum = 0.0;
  int n = 0;
  for (int k = 0; k <= NZ; ++k)
    for (int i = 0; i <= NX; ++i) {
      uint32_t v = box_vertex(m, i, j, k);
      sum += (double)m->positions[3 * v + 1] - (double)x[3 * v + 1];
      ++n;
    }
  return sum / n;
}

int main(void) {
  BoxMesh bar;
  const double lo[3] = {-WIDTH / 2, -L, -WIDTH / 2}, hi[3] = {WIDTH / 2, 0.0, WIDTH / 2};
  if (box_mesh_make(&bar, lo, hi, NX, NY, NZ) != 0) return 1;

  ScWorldDef wdef = sc_default_world_def(); /* gravity (0, -9.81, 0) */
  wdef.gravity[1] = -G;
  ScWorld *world = NULL;
  must(sc_world_create(&wdef, &world), "sc_world_create");

  ScSolidDef sdef = sc_default_solid_def();
  sdef.density = RHO;
  sdef.youngs_modulus = E;
  sdef.poisson_ratio = NU;
  sdef.damping = 0.005; /* beta: damping ratio beta w / 2 ~ 0.4 for the first axial mode */
  ScBodyId body;
  must(sc_world_add_solid(world, &sdef, bar.positions, bar.vertex_count, bar.tets, bar.tet_count,
                          &body),
       "sc_world_add_solid");

  /* Clamp the top face (j = NY): animated, its targets are its current (rest) positions. */
  uint32_t top[(NX + 1) * (NZ + 1)];
  size_t n_top = 0;
  for (int k = 0; k <= NZ; ++k)
    for (int i = 0; i <= NX; ++i) top[n_top++] = box_vertex(&bar, i, NY, k);
  must(sc_body_set_animated_vertices(world, body, top, n_top), "sc_body_set_animated_vertices");

  float *x = (float *)malloc(3 * bar.vertex_count * sizeof(float));
  float *v = (float *)malloc(3 * bar.vertex_count * sizeof(float));
  if (!x || !v) return 1;

  const double dt = 0.02;
  const double expected = RHO * G * L * L / (2.0 * E);
  double drop = 0.0, previous = -1.0, max_speed = 0.0;
  int step = 0;
  for (step = 1; step <= 500; ++step) {
    must(sc_world_step(world, dt), "sc_world_step");
    must(sc_body_get_positions(world, body, x, bar.vertex_count), "sc_body_get_positions");
    must(sc_body_get_velocities(world, body, v, bar.vertex_count), "sc_body_get_velocities");
    drop = layer_drop(&bar, x, 0);
    max_speed = 0.0;
    for (size_t i = 0; i < bar.vertex_count; ++i) {
      double s = sqrt((double)v[3 * i] * v[3 * i] + (double)v[3 * i + 1] * v[3 * i + 1] +
                      (double)v[3 * i + 2] * v[3 * i + 2]);
      if (s > max_speed) max_speed = s;
    }
    if (step % 10 == 0 || step < 5) {
      ScStepStats stats;
      must(sc_world_get_step_stats(world, &stats), "sc_world_get_step_stats");
      printf("step %3d  t = %5.2f s  drop = %.6e m (%.4f of theory)  max |v| = %.2e m/s  "
             "newton = %u  residual = %.1e\n",
             step, step * dt, drop, drop / expected, max_speed, stats.newton_iterations,
             stats.residual);
    }
    /* At rest: the elongation changes by < 1e-5 of itself per step, and nothing moves. */
    if (step >= 20 && fabs(drop - previous) < 1e-5 * expected && max_speed < 1e-6) break;
    previous = drop;
  }

  const double mid = layer_drop(&bar, x, NY / 2);
  const double error = fabs(drop - expected) / expected;
  const double shape = mid / drop;
  printf("after %d steps: elongation %.6e m, theory rho g L^2 / (2 E) = %.6e m, error %.2f%%\n",
         step, drop, expected, 100.0 * error);
  printf("u(L/2) / u(L) = %.4f (theory 0.75), max |v| = %.2e m/s\n", shape, max_speed);

  int ok = 1;
  if (!(error <= 0.05)) {
    fprintf(stderr, "FAILED: elongation off by %.2f%% (> 5%%)\n", 100.0 * error);
    ok = 0;
  }
  if (!(fabs(shape - 0.75) <= 0.03 * 0.75)) {
    fprintf(stderr, "FAILED: u(L/2) / u(L) = %.4f, not 0.75 to 3%%\n", shape);
    ok = 0;
  }
  if (!(max_speed < 1e-4)) {
    fprintf(stderr, "FAILED: not at rest, max |v| = %.2e m/s\n", max_speed);
    ok = 0;
  }
  /* The clamped face stayed exactly where it was. */
  for (size_t i = 0; i < n_top; ++i)
    for (int r = 0; r < 3; ++r)
      if (x[3 * top[i] + r] != bar.positions[3 * top[i] + r]) {
        fprintf(stderr, "FAILED: clamped vertex %u moved\n", top[i]);
        ok = 0;
      }

  free(x);
  free(v);
  sc_world_destroy(world);
  box_mesh_free(&bar);
  if (ok) printf("hanging_bar: OK\n");
  return ok ? 0 : 1;
}
