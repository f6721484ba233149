/* The grasp (the paper's Fig. 1 scene): two soft fingertips squeeze a rigid glass and lift it.
 *
 * Glass: a rigid closed cylinder, radius 3 cm, height 10 cm, 64 side facets, axis along z,
 * density 200 kg/m^3 (mass from the mesh: 56.5 g). Fingertips: 2 cm tet cubes (3^3 cells,
 * E 1e5 Pa, damping 0.01 s) on either side in x, their front faces touching the glass; their
 * back faces are animated: squeezed 3 mm inward over 0.2 s, then lifted 10 cm over 0.5 s,
 * then held 0.1 s. Gravity -z. Contact: glass = surface body, each fingertip = point body,
 * mu = 1 (m g / (2 N) is 0.04). Steps of 0.01 s.
 *
 * Checks: the glass rises with the fingertips, slipping less than 1 mm against the right
 * fingertip's front face from the end of the squeeze to the end (tests/grasp.rs measured
 * 2.7e-6 m); the glass's transform keeps its axis along z (it does not tip: within 0.05 rad).
 * Writes every 5th frame (glass and fingertips' surfaces) as OBJ files when given a
 * directory: grasp [DIR], and prints the glass's and the fingertips' heights per frame. */
#include <math.h>
#include <smoothcontact.h>
#include <stdio.h>
#include <stdlib.h>

#include "box_mesh.h"

#define FACETS 64
#define GV (2 * FACETS)
#define GT (4 * FACETS - 4)

static const double R = 0.03, H = 0.1, TIP = 0.02, SQUEEZE = 0.003, T_SQUEEZE = 0.2, LIFT = 0.1, T_LIFT = 0.5;
static const double DT = 0.01;

static int failures = 0;
#define CHECK(cond, ...)                             \
  do {                                               \
    if (!(cond)) {                                   \
      printf("FAIL line %d: %s: ", __LINE__, #cond); \
      printf(__VA_ARGS__);                           \
      printf("\n");                                  \
      ++failures;                                    \
    }                                                \
  } while (0)
#define MUST(call)                                                         \
  do {                                                                     \
    ScStatus s_ = (call);                                                  \
    if (s_ != SC_OK) {                                                     \
      printf("FAIL %s: %d %s\n", #call, (int)s_, sc_last_error_message()); \
      return 1;                                                            \
    }                                                                      \
  } while (0)

static float glass_x[GV * 3];
static uint32_t glass_t[GT * 3];

/* A closed cylinder along z about the origin, counter-clockwise seen from outside. */
static void cylinder(void) {
  const double pi = 3.14159265358979323846;
  for (int ring = 0; ring < 2; ++ring)
    for (int i = 0; i < FACETS; ++i) {
      double a = 2 * pi * i / FACETS;
      float *p = &glass_x[3 * (ring * FACETS + i)];
      p[0] = (float)(R * cos(a)), p[1] = (float)(R * sin(a)), p[2] = (float)(ring ? H / 2 : -H / 2);
    }
  size_t nt = 0;
#define TRI(a, b, c) (glass_t[3 * nt] = (a), glass_t[3 * nt + 1] = (b), glass_t[3 * nt + 2] = (c), ++nt)
  for (uint32_t i = 0; i < FACETS; ++i) {
    uint32_t lo0 = i, lo1 = (i + 1) % FACETS, hi0 = FACETS + i, hi1 = FACETS + (i + 1) % FACETS;
    TRI(lo0, lo1, hi1);
    TRI(lo0, hi1, hi0);
  }
  for (uint32_t i = 1; i + 1 < FACETS; ++i) {
    TRI(FACETS, FACETS + i, FACETS + i + 1);
    TRI(0, i + 1, i);
  }
}

static void write_obj(const char *dir, const char *name, int frame, const float *x, size_t nv, const uint32_t *t,
                      size_t nt) {
  char path[1024];
  snprintf(path, sizeof path, "%s/%s_%04d.obj", dir, name, frame);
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
  cylinder();
  ScWorldDef wdef = sc_default_world_def();
  wdef.gravity[0] = 0, wdef.gravity[1] = 0, wdef.gravity[2] = -9.81;
  ScWorld *world = NULL;
  MUST(sc_world_create(&wdef, &world));
  ScRigidDef gdef = sc_default_rigid_def();
  gdef.density = 200.0;
  ScBodyId glass;
  MUST(sc_world_add_rigid(world, &gdef, glass_x, GV, glass_t, GT, &glass));

  BoxMesh tip[2];
  ScBodyId tips[2];
  uint32_t back[2][16], front[16];
  float rest[2][16 * 3];
  int nback = 0, nfront = 0;
  ScSolidDef sdef = sc_default_solid_def();
  sdef.youngs_modulus = 1e5;
  sdef.damping = 0.01;
  ScContactDef cdef = sc_default_contact_def();
  cdef.friction = 1.0;
  for (int s = 0; s < 2; ++s) {
    double side = s == 0 ? 1.0 : -1.0;
    double lo[3] = {side > 0 ? R : -R - TIP, -TIP / 2, -TIP / 2}, hi[3] = {side > 0 ? R + TIP : -R, TIP / 2, TIP / 2};
    if (box_mesh_make(&tip[s], lo, hi, 3, 3, 3) != 0) {
      printf("FAIL: out of memory\n");
      return 1;
    }
    MUST(sc_world_add_solid(world, &sdef, tip[s].positions, tip[s].vertex_count, tip[s].tets, tip[s].tet_count,
                            &tips[s]));
    nback = 0;
    for (int k = 0; k <= 3; ++k)
      for (int j = 0; j <= 3; ++j) {
        uint32_t v = box_vertex(&tip[s], side > 0 ? 3 : 0, j, k);
        back[s][nback] = v;
        for (int r = 0; r < 3; ++r) rest[s][3 * nback + r] = tip[s].positions[3 * v + r];
        ++nback;
        if (s == 0) front[nfront++] = box_vertex(&tip[s], 0, j, k);
      }
    MUST(sc_body_set_animated_vertices(world, tips[s], back[s], (size_t)nback));
    MUST(sc_world_add_contact(world, glass, tips[s], &cdef));
  }

  size_t tv = tip[0].vertex_count;
  float *x = malloc(3 * tv * sizeof *x);
  size_t tri_count = 0;
  MUST(sc_body_get_surface_triangles(world, tips[0], NULL, 0, &tri_count));
  uint32_t *tri[2] = {malloc(3 * tri_count * sizeof(uint32_t)), malloc(3 * tri_count * sizeof(uint32_t))};
  if (!x || !tri[0] || !tri[1]) {
    printf("FAIL: out of memory\n");
    return 1;
  }
  for (int s = 0; s < 2; ++s) MUST(sc_body_get_surface_triangles(world, tips[s], tri[s], tri_count, &tri_count));

  int steps = (int)lround((T_SQUEEZE + T_LIFT + 0.1) / DT), squeezed = (int)lround(T_SQUEEZE / DT);
  double glass_start = 0, front_start = 0, glass_z = 0, front_z = 0, tilt = 0;
  float targets[16 * 3], t[3], q[4], gx[GV * 3];
  for (int k = 1; k <= steps; ++k) {
    double time = k * DT;
    double sq = fmin(time / T_SQUEEZE, 1.0), lift = fmax(0.0, fmin((time - T_SQUEEZE) / T_LIFT, 1.0));
    for (int s = 0; s < 2; ++s) {
      double side = s == 0 ? 1.0 : -1.0;
      for (int i = 0; i < nback; ++i) {
        targets[3 * i + 0] = (float)(rest[s][3 * i + 0] - side * SQUEEZE * sq);
        targets[3 * i + 1] = rest[s][3 * i + 1];
        targets[3 * i + 2] = (float)(rest[s][3 * i + 2] + LIFT * lift);
      }
      MUST(sc_body_set_animated_positions(world, tips[s], targets, (size_t)nback));
    }
    MUST(sc_world_step(world, DT));
    MUST(sc_body_get_transform(world, glass, t, q));
    MUST(sc_body_get_positions(world, tips[0], x, tv));
    glass_z = t[2];
    front_z = 0;
    for (int i = 0; i < nfront; ++i) front_z += x[3 * front[i] + 2] / nfront;
    /* the glass axis R e_z: its angle from z, from the quaternion (w, x, y, z) */
    double az = 1 - 2 * ((double)q[1] * q[1] + (double)q[2] * q[2]);
    tilt = fmax(tilt, acos(fmin(1.0, az)));
    if (k == squeezed) glass_start = glass_z, front_start = front_z;
    if (k % 5 == 0) {
      printf("t %.2f s: glass z %.5f m, fingertip face z %.5f m\n", time, glass_z, front_z);
      if (argc > 1) {
        MUST(sc_body_get_positions(world, glass, gx, GV));
        write_obj(argv[1], "glass", k, gx, GV, glass_t, GT);
        for (int s = 0; s < 2; ++s) {
          MUST(sc_body_get_positions(world, tips[s], x, tv));
          write_obj(argv[1], s == 0 ? "tip_right" : "tip_left", k, x, tv, tri[s], tri_count);
        }
      }
    }
  }
  double slip = (front_z - front_start) - (glass_z - glass_start);
  CHECK(front_z - front_start > 0.099, "the fingertips rose only %g m", front_z - front_start);
  CHECK(fabs(slip) < 1e-3, "the glass slipped %g m against the fingertip", slip);
  CHECK(tilt < 0.05, "the glass tipped by %g rad", tilt);
  printf("grasp: glass rose %.5f m, fingertip face %.5f m, slip %.2e m, largest tilt %.2e rad\n",
         glass_z - glass_start, front_z - front_start, slip, tilt);
  free(x);
  free(tri[0]);
  free(tri[1]);
  box_mesh_free(&tip[0]);
  box_mesh_free(&tip[1]);
  sc_world_destroy(world);
  return failures == 0 ? 0 : 1;
}
