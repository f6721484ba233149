/* The implicit surface of an icosphere (radius 1) approximates the signed distance to the
 * sphere near it, has the right sign inside and outside, falls back to the distance to the
 * closest sample far away, and the polygonal model is the exact distance to the mesh.
 *
 * Mesh: an icosahedron subdivided 3 times (each triangle into 4, midpoints pushed out to the
 * sphere): 642 vertices, 1280 triangles, counter-clockwise seen from outside. Two scales of
 * the mesh, computed below from it, set every tolerance:
 *  - r_t = the largest centroid-to-corner distance, 0.095. It is the base radius, so the
 *    default kernel radius is R = 1.5 r_t = 0.143; and every direction is within an angle
 *    theta = r_t / (1 - s) (0.096) of some triangle's centroid.
 *  - s = the sagitta, 1 - the smallest distance from the centre to a triangle's plane,
 *    4.5e-3: the mesh lies between the spheres of radius 1 - s and 1 (a triangle is no
 *    closer to the centre than its plane, and its corners are on the unit sphere).
 *
 * Samples: the library splits each triangle (longest edge 0.17) by longest-edge bisection
 * into leaves whose longest edge is at most h = the mesh's box diagonal / 32 (about 0.107);
 * each leaf is a sample with radius R_s = 1.5 x its largest centroid-to-corner distance
 * rho. A leaf's longest edge is more than h / 2 (its parent's was more than h), so rho > h / 4
 * (0.027), and a point at height |d| < 1.1 rho above any point of a leaf is within R_s of
 * its sample. R_s <= 1.5 r_t (a leaf is no larger than its triangle).
 *
 * Checks, at the points (1 + d) u for 500 directions u (a Fibonacci lattice, so they fall
 * anywhere on the triangles) and d in {-0.025, 0, +0.025} (|d| < h / 4: inside the samples'
 * support, so it is the MLS potential that is measured; with one global radius R = 0.143
 * this used |d| = 0.05):
 *  - smooth: |phi - d| <= 2 s (9e-3). The samples (centroids) sit up to s inside the sphere,
 *    and the planes the MLS blends are the mesh's tangent planes, not the sphere's: each is
 *    off by up to s where it has weight, and the curvature of the blend adds the same order
 *    (measured with the global radius: 4.5e-3 ~ s). 2 s is 36% of |d|: a wrong sign, offset,
 *    radius or a missed neighbourhood fails it by far.
 *  - smooth: the angle between grad phi and u <= R (0.14 rad). The leading term is the
 *    weighted mean of the facet normals in the kernel support; a facet normal points along
 *    its centroid, which is within R_s <= R of the point, so each is within about R of u, and a
 *    weighted mean of unit vectors in a cone stays in it. The weight-gradient terms are
 *    small on a sphere (the planes' values at the point agree to O(s)). Measured: 0.082 rad
 *    (the Rust test: 0.088).
 *  - smooth and polygonal: phi < 0 inside and > 0 outside. At the centre (beyond the kernel
 *    support) the smooth phi is minus the distance to the closest centroid, so it is in
 *    [-1, -(1 - s)].
 *  - smooth, far away: phi(10 e_x) is the distance |q - c| to the closest centroid c, at
 *    radius rho in [1 - s, 1] and within theta of e_x, so 9 <= phi <= 10 - rho cos(theta) +
 *    rho^2 sin^2(theta) / 18 <= 9 + s + (theta^2 / 2)(10 / 9); its gradient (q - c) / |q - c|
 *    makes an angle of at most asin(theta / 9) (0.011 rad) with e_x. The polygonal phi
 *    there is the distance to the mesh, within the same bounds minus the theta term.
 *  - polygonal: 0 <= phi - d <= s. The distance from (1 + d) u to a mesh lying between the
 *    spheres of radius 1 - s and 1 is between |d| and |d| + s, with the sign of d: exact
 *    geometry, no modelling slack.
 *  - out_gradients may be NULL: the potentials are then bitwise the same.
 * Every bound gets 1e-6 more for the float output and the float vertices (each ~6e-8). */
#include "smoothcontact.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SUBDIVISIONS 3
#define MAX_VERTICES (10 * (1 << (2 * SUBDIVISIONS)) + 2)
#define MAX_TRIANGLES (20 * (1 << (2 * SUBDIVISIONS)))
#define DIRECTIONS 500

static float vx[3 * MAX_VERTICES];
static uint32_t tris[3 * MAX_TRIANGLES];
static size_t vertex_count, triangle_count;

static int failures = 0;

static void must(ScStatus status, const char *what) {
  if (status != SC_OK) {
    fprintf(stderr, "%s failed: %s: %s\n", what, sc_status_string(status), sc_last_error_message());
    exit(1);
  }
}

static void check_range(const char *what, double value, double lo, double hi) {
  int ok = value >= lo && value <= hi;
  printf("%s %-52s %.6g in [%.6g, %.6g]\n", ok ? "ok  " : "FAIL", what, value, lo, hi);
  if (!ok) ++failures;
}

static uint32_t add_vertex(double x, double y, double z) {
  double r = sqrt(x * x + y * y + z * z);
  float *p = vx + 3 * vertex_count;
  p[0] = (float)(x / r);
  p[1] = (float)(y / r);
  p[2] = (float)(z / r);
  return (uint32_t)vertex_count++;
}

/* The midpoint vertex of edge (a, b), made once: a linear search of the edges made so far
 * in this level is plenty for 1920 edges. */
static uint32_t edge_a[3 * MAX_TRIANGLES], edge_b[3 * MAX_TRIANGLES], edge_mid[3 * MAX_TRIANGLES];
static size_t edge_count;

static uint32_t midpoint(uint32_t a, uint32_t b) {
  if (a > b) {
    uint32_t t = a;
    a = b;
    b = t;
  }
  for (size_t e = 0; e < edge_count; ++e)
    if (edge_a[e] == a && edge_b[e] == b) return edge_mid[e];
  const float *p = vx + 3 * a, *q = vx + 3 * b;
  uint32_t m = add_vertex((double)p[0] + q[0], (double)p[1] + q[1], (double)p[2] + q[2]);
  edge_a[edge_count] = a;
  edge_b[edge_count] = b;
  edge_mid[edge_count] = m;
  ++edge_count;
  return m;
}

static void make_icosphere(void) {
  const double g = (1.0 + sqrt(5.0)) / 2.0;
  const double corners[12][3] = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                                 {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                                 {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  static const uint32_t faces[20][3] = {
      {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  vertex_count = 0;
  for (int i = 0; i < 12; ++i) add_vertex(corners[i][0], corners[i][1], corners[i][2]);
  memcpy(tris, faces, sizeof faces);
  triangle_count = 20;
  static uint32_t next[3 * MAX_TRIANGLES];
  for (int level = 0; level < SUBDIVISIONS; ++level) {
    edge_count = 0;
    size_t n = 0;
    for (size_t t = 0; t < triangle_count; ++t) {
      uint32_t a = tris[3 * t], b = tris[3 * t + 1], c = tris[3 * t + 2];
      uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      const uint32_t four[12] = {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca};
      memcpy(next + 3 * n, four, sizeof four);
      n += 4;
    }
    memcpy(tris, next, 3 * n * sizeof(uint32_t));
    triangle_count = n;
  }
}

/* Outward unit normal and plane distance from the centre of triangle t; returns the
 * circumradius-like size max |corner - centroid|. */
static double triangle_geometry(size_t t, double n[3], double *plane) {
  const float *a = vx + 3 * tris[3 * t], *b = vx + 3 * tris[3 * t + 1], *c = vx + 3 * tris[3 * t + 2];
  double u[3], v[3], centroid[3];
  for (int r = 0; r < 3; ++r) {
    u[r] = (double)b[r] - a[r];
    v[r] = (double)c[r] - a[r];
    centroid[r] = ((double)a[r] + b[r] + c[r]) / 3.0;
  }
  n[0] = u[1] * v[2] - u[2] * v[1];
  n[1] = u[2] * v[0] - u[0] * v[2];
  n[2] = u[0] * v[1] - u[1] * v[0];
  double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int r = 0; r < 3; ++r) n[r] /= len;
  *plane = n[0] * a[0] + n[1] * a[1] + n[2] * a[2];
  double size = 0.0;
  const float *corner[3] = {a, b, c};
  for (int k = 0; k < 3; ++k) {
    double d2 = 0.0;
    for (int r = 0; r < 3; ++r) d2 += (corner[k][r] - centroid[r]) * (corner[k][r] - centroid[r]);
    size = fmax(size, sqrt(d2));
  }
  return size;
}

/* The angle between g and the unit vector u, well conditioned also when it is small. */
static double angle_between(const float *g, const double *u) {
  double c[3] = {g[1] * u[2] - g[2] * u[1], g[2] * u[0] - g[0] * u[2], g[0] * u[1] - g[1] * u[0]};
  double sine = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  return atan2(sine, g[0] * u[0] + g[1] * u[1] + g[2] * u[2]);
}

int main(void) {
  make_icosphere();
  printf("icosphere: %zu vertices, %zu triangles\n", vertex_count, triangle_count);
  if (vertex_count != MAX_VERTICES || triangle_count != MAX_TRIANGLES) return 1;

  /* The mesh's own scales: the sagitta s and the triangle size r_t; every triangle faces
   * outward (its normal points away from the centre). */
  double sagitta = 0.0, r_t = 0.0;
  int outward = 1;
  for (size_t t = 0; t < triangle_count; ++t) {
    double n[3], plane;
    r_t = fmax(r_t, triangle_geometry(t, n, &plane));
    outward &= plane > 0.0;
    sagitta = fmax(sagitta, 1.0 - plane);
  }
  const double radius = 1.5 * r_t, theta = r_t / (1.0 - sagitta), slack = 1e-6;
  printf("sagitta s = %.4g, largest centroid-to-corner distance r_t = %.4g, R = %.4g\n",
         sagitta, r_t, radius);
  check_range("every triangle faces outward (1 = yes)", outward, 1, 1);

  ScContactDef def = sc_default_contact_def();
  ScImplicitSurface *smooth = NULL, *polygonal = NULL;
  must(sc_implicit_surface_create(vx, vertex_count, tris, triangle_count, &def, &smooth),
       "sc_implicit_surface_create (smooth)");
  def.surface = SC_SURFACE_POLYGONAL;
  must(sc_implicit_surface_create(vx, vertex_count, tris, triangle_count, &def, &polygonal),
       "sc_implicit_surface_create (polygonal)");

  /* The query points: (1 + d) u, three distances per direction. */
  static const double distances[3] = {-0.025, 0.0, 0.025};
  enum { N = 3 * DIRECTIONS };
  static float q[3 * N], phi[N], grad[3 * N], phi_alone[N], poly[N], poly_grad[3 * N];
  static double dirs[3 * DIRECTIONS];
  const double golden_angle = 3.14159265358979323846 * (3.0 - sqrt(5.0));
  for (int i = 0; i < DIRECTIONS; ++i) {
    double y = 1.0 - 2.0 * (i + 0.5) / DIRECTIONS, r = sqrt(1.0 - y * y);
    double *u = dirs + 3 * i;
    u[0] = r * cos(golden_angle * i);
    u[1] = y;
    u[2] = r * sin(golden_angle * i);
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) q[3 * (3 * i + k) + c] = (float)((1.0 + distances[k]) * u[c]);
  }
  must(sc_implicit_surface_potential(smooth, q, N, phi, grad), "sc_implicit_surface_potential");
  must(sc_implicit_surface_potential(smooth, q, N, phi_alone, NULL),
       "sc_implicit_surface_potential (no gradients)");
  must(sc_implicit_surface_potential(polygonal, q, N, poly, poly_grad),
       "sc_implicit_surface_potential (polygonal)");

  double err[3] = {0}, angle[3] = {0}, poly_lo = INFINITY, poly_hi = -INFINITY;
  int sign_ok = 1;
  for (int i = 0; i < DIRECTIONS; ++i)
    for (int k = 0; k < 3; ++k) {
      int j = 3 * i + k;
      /* The distance of the float point from the sphere, not the nominal d. */
      const float *p = q + 3 * j;
      double d = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]) - 1.0;
      err[k] = fmax(err[k], fabs(phi[j] - d));
      angle[k] = fmax(angle[k], angle_between(grad + 3 * j, dirs + 3 * i));
      if (distances[k] < 0) sign_ok &= phi[j] < 0.0f && poly[j] < 0.0f;
      if (distances[k] > 0) sign_ok &= phi[j] > 0.0f && poly[j] > 0.0f;
      poly_lo = fmin(poly_lo, poly[j] - d);
      poly_hi = fmax(poly_hi, poly[j] - d);
    }
  for (int k = 0; k < 3; ++k) {
    char what[96];
    snprintf(what, sizeof what, "smooth max |phi - d| at d = %+.2f", distances[k]);
    check_range(what, err[k], 0.0, 2.0 * sagitta + slack);
    snprintf(what, sizeof what, "smooth max angle(grad phi, u) (rad) at d = %+.2f", distances[k]);
    check_range(what, angle[k], 0.0, radius);
  }
  check_range("sign: phi < 0 inside, > 0 outside (1 = yes)", sign_ok, 1, 1);
  check_range("polygonal min (phi - d)", poly_lo, -slack, sagitta + slack);
  check_range("polygonal max (phi - d)", poly_hi, -slack, sagitta + slack);
  check_range("phi bitwise the same without gradients (1 = yes)",
              memcmp(phi, phi_alone, sizeof phi) == 0, 1, 1);

  /* The centre and far away: the background potential. */
  const float centre[3] = {0, 0, 0}, far[3] = {10, 0, 0};
  float p0, g0[3], pf, gf[3];
  must(sc_implicit_surface_potential(smooth, centre, 1, &p0, g0), "potential at the centre");
  must(sc_implicit_surface_potential(smooth, far, 1, &pf, gf), "potential far away");
  check_range("smooth phi at the centre", p0, -1.0 - slack, -1.0 + sagitta + slack);
  check_range("smooth phi(10 e_x) - 9", pf - 9.0, -slack,
              sagitta + theta * theta / 2.0 * 10.0 / 9.0 + slack);
  const double ex[3] = {1, 0, 0};
  check_range("smooth angle(grad phi(10 e_x), e_x) (rad)", angle_between(gf, ex), 0.0,
              asin(theta / 9.0) + slack);
  must(sc_implicit_surface_potential(polygonal, far, 1, &pf, gf), "polygonal far away");
  check_range("polygonal phi(10 e_x) - 9", pf - 9.0, -slack, sagitta + slack);
  check_range("polygonal angle(grad phi(10 e_x), e_x) (rad)", angle_between(gf, ex), 0.0,
              asin(theta / 9.0) + slack);

  sc_implicit_surface_destroy(smooth);
  sc_implicit_surface_destroy(polygonal);
  sc_implicit_surface_destroy(NULL);
  printf("implicit_sphere: %d failed\n", failures);
  return failures == 0 ? 0 : 1;
}
