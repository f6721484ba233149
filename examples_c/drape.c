/* A square of cloth (a shell) dropped onto a kinematic sphere drapes over it.
 *
 * Sphere: radius 0.1 m at the origin, a UV sphere of 24 x 12 facets (triangles facing out).
 * Cloth: 0.5 m x 0.5 m, 16 x 16 cells of 2 triangles, 2 cm above the sphere's top, default
 * shell def (rho 200, t 1 mm, E 1e6, nu 0.3, D 1e-4 N m) with damping 0.02 s. Contact: sphere
 * = surface body, cloth = point body, mu = 0.3. 120 steps of 0.01 s.
 *
 * Checks:
 *  (a) no cloth vertex is ever inside the sphere mesh: every vertex stays at least
 *      r_in - 1e-5 m from the centre, r_in the radius of the largest ball inside the
 *      polyhedron (its smallest facet-plane distance); 1e-5 m covers the step's length
 *      tolerance (1e-6 x scene size) and the smooth surface, which lies outside the facets.
 *  (b) it drapes: the cloth's corners end below the sphere's equator (y < 0), its centre
 *      rests on the top (within 2 mm of y = r_in..0.1 m), and it has come to rest
 *      (every vertex slower than 1 cm/s, from a 0.6 m/s impact; measured 2e-3).
 * Writes the final cloth and sphere as OBJ files when given a directory: drape [DIR]. */
#include <math.h>
#include <smoothcontact.h>
#include <stdio.h>
#include <stdlib.h>

#define SLICES 24
#define STACKS 12
#define N 16
#define NV ((N + 1) * (N + 1))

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

static float sphere_x[(2 + SLICES * (STACKS - 1)) * 3];
static uint32_t sphere_t[2 * SLICES * (STACKS - 1) * 3];
static float cloth_x[NV * 3];
static uint32_t cloth_t[2 * N * N * 3];

/* Returns the vertex count and fills the triangle count. */
static size_t uv_sphere(double r, size_t *triangle_count) {
  const double pi = 3.14159265358979323846;
  size_t nv = 0, nt = 0;
  sphere_x[3 * nv + 0] = 0, sphere_x[3 * nv + 1] = (float)-r, sphere_x[3 * nv + 2] = 0, ++nv;
  for (int i = 1; i < STACKS; ++i) {
    double th = pi * i / STACKS;
    for (int j = 0; j < SLICES; ++j) {
      double ph = 2 * pi * j / SLICES;
      sphere_x[3 * nv + 0] = (float)(r * sin(th) * cos(ph));
      sphere_x[3 * nv + 1] = (float)(-r * cos(th));
      sphere_x[3 * nv + 2] = (float)(r * sin(th) * sin(ph));
      ++nv;
    }
  }
  sphere_x[3 * nv + 0] = 0, sphere_x[3 * nv + 1] = (float)r, sphere_x[3 * nv + 2] = 0, ++nv;
#define RING(i, j) ((uint32_t)(1 + ((i) - 1) * SLICES + ((j) % SLICES)))
#define TRI(a, b, c) (sphere_t[3 * nt] = (a), sphere_t[3 * nt + 1] = (b), sphere_t[3 * nt + 2] = (c), ++nt)
  const uint32_t top = (uint32_t)(nv - 1);
  for (int j = 0; j < SLICES; ++j) {
    TRI(0, RING(1, j), RING(1, j + 1));
    TRI(top, RING(STACKS - 1, j + 1), RING(STACKS - 1, j));
    for (int i = 1; i < STACKS - 1; ++i) {
      TRI(RING(i, j), RING(i + 1, j), RING(i + 1, j + 1));
      TRI(RING(i, j), RING(i + 1, j + 1), RING(i, j + 1));
    }
  }
  *triangle_count = nt;
  return nv;
}

/* The largest ball about the origin inside the polyhedron (also checks the facets face out). */
static double inscribed_radius(size_t nt) {
  double r = 1e30;
  for (size_t k = 0; k < nt; ++k) {
    const float *a = &sphere_x[3 * sphere_t[3 * k]], *b = &sphere_x[3 * sphere_t[3 * k + 1]],
                *c = &sphere_x[3 * sphere_t[3 * k + 2]];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double d = (n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / len;
    if (d <= 0) return -1; /* a facet facing in */
    if (d < r) r = d;
  }
  return r;
}

static void write_obj(const char *dir, const char *name, const float *x, size_t nv, const uint32_t *t, size_t nt) {
  char path[1024];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "w");
  if (!f) {
    printf("cannot write %s\n", path);
    ++failures;
    return;
  }
  for (size_t i = 0; i < nv; ++i) fprintf(f, "v %g %g %g\n", x[3 * i], x[3 * i + 1], x[3 * i + 2]);
  for (size_t k = 0; k < nt; ++k) fprintf(f, "f %u %u %u\n", t[3 * k] + 1, t[3 * k + 1] + 1, t[3 * k + 2] + 1);
  fclose(f);
}

int main(int argc, char **argv) {
  const double r = 0.1, half = 0.25, start = r + 0.02;
  size_t sphere_nt = 0;
  size_t sphere_nv = uv_sphere(r, &sphere_nt);
  double r_in = inscribed_radius(sphere_nt);
  CHECK(r_in > 0.95 * r, "inscribed radius %g", r_in);
  for (int j = 0; j <= N; ++j)
    for (int i = 0; i <= N; ++i) {
      float *p = &cloth_x[3 * (i + (N + 1) * j)];
      p[0] = (float)(-half + 2 * half * i / N), p[1] = (float)start, p[2] = (float)(-half + 2 * half * j / N);
    }
  size_t nt = 0;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      uint32_t a = (uint32_t)(i + (N + 1) * j), b = a + 1, c = a + N + 1, d = c + 1;
      /* counter-clockwise seen from +y */
      cloth_t[3 * nt] = a, cloth_t[3 * nt + 1] = c, cloth_t[3 * nt + 2] = b, ++nt;
      cloth_t[3 * nt] = b, cloth_t[3 * nt + 1] = c, cloth_t[3 * nt + 2] = d, ++nt;
    }

  ScWorldDef wdef = sc_default_world_def();
  ScWorld *world = NULL;
  MUST(sc_world_create(&wdef, &world));
  ScBodyId sphere, cloth;
  MUST(sc_world_add_kinematic_mesh(world, sphere_x, sphere_nv, sphere_t, sphere_nt, &sphere));
  ScShellDef sdef = sc_default_shell_def();
  sdef.damping = 0.02;
  MUST(sc_world_add_shell(world, &sdef, cloth_x, NV, cloth_t, nt, &cloth));
  ScContactDef cdef = sc_default_contact_def();
  cdef.friction = 0.3;
  MUST(sc_world_add_contact(world, sphere, cloth, &cdef));

  static float x[NV * 3], v[NV * 3];
  double closest = 1e30;
  for (int step = 0; step < 120; ++step) {
    MUST(sc_world_step(world, 0.01));
    MUST(sc_body_get_positions(world, cloth, x, NV));
    for (size_t i = 0; i < NV; ++i) {
      double d = sqrt(x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]);
      if (d < closest) closest = d;
    }
  }
  CHECK(closest >= r_in - 1e-5, "a cloth vertex came within %.7f m of the centre (r_in %.7f)", closest, r_in);
  const float *corner = &x[0], *centre = &x[3 * (N / 2 + (N + 1) * (N / 2))];
  CHECK(corner[1] < 0.0f, "corner at y = %g: the cloth did not drape", corner[1]);
  CHECK(centre[1] > r_in - 1e-5 && centre[1] < r + 2e-3, "centre at y = %g", centre[1]);
  MUST(sc_body_get_velocities(world, cloth, v, NV));
  double fastest = 0;
  for (size_t i = 0; i < NV; ++i) {
    double s = sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]);
    if (s > fastest) fastest = s;
  }
  CHECK(fastest < 1e-2, "still moving at %g m/s", fastest);
  if (argc > 1) {
    write_obj(argv[1], "cloth.obj", x, NV, cloth_t, nt);
    write_obj(argv[1], "sphere.obj", sphere_x, sphere_nv, sphere_t, sphere_nt);
  }
  printf("drape: closest %.6f m (r_in %.6f), corner y %.4f, centre y %.5f, fastest %.2e m/s\n", closest, r_in,
         corner[1], centre[1], fastest);
  sc_world_destroy(world);
  return failures == 0 ? 0 : 1;
}
