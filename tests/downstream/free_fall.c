/* A minimal host: one free tet falls for n = 10 steps of h = 1/60 s (thread_count 1).
 * Backward Euler gives y_n = y_0 - g h^2 n (n + 1) / 2 for every vertex, exactly up to
 * rounding (a rigid translation has no strain: the Newton step is the translation itself);
 * 1e-6 m covers the float output many times over, a wrong h or step count misses by > 1e-3 m.
 * Built by tests/c_examples.rs through CMake (add_subdirectory) and through pkg-config flags.
 * Prints the library version it runs against; exit code 0 when the positions match. */
#include <smoothcontact.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

int main(void) {
  /* The library loaded at run time is the MAJOR.MINOR of the header compiled against. */
  char expect[32];
  snprintf(expect, sizeof expect, "%d.%d.", SC_VERSION_MAJOR, SC_VERSION_MINOR);
  if (strncmp(sc_version_string(), expect, strlen(expect)) != 0) {
    fprintf(stderr, "header %s but library %s\n", expect, sc_version_string());
    return 1;
  }
  ScWorldDef wdef = sc_default_world_def();
  wdef.thread_count = 1;
  ScWorld *world = NULL;
  ScStatus s = sc_world_create(&wdef, &world);
  if (s != SC_OK) {
    fprintf(stderr, "sc_world_create: %s\n", sc_last_error_message());
    return 1;
  }
  const float x[] = {0, 0.5f, 0, 0.1f, 0.5f, 0, 0, 0.6f, 0, 0, 0.5f, 0.1f};
  const uint32_t tet[] = {0, 1, 2, 3};
  ScSolidDef sdef = sc_default_solid_def();
  ScBodyId body;
  s = sc_world_add_solid(world, &sdef, x, 4, tet, 1, &body);
  const int n = 10;
  const double h = 1.0 / 60.0, g = 9.81;
  for (int i = 0; s == SC_OK && i < n; ++i) s = sc_world_step(world, h);
  float out[12];
  if (s == SC_OK) s = sc_body_get_positions(world, body, out, 4);
  if (s != SC_OK) {
    fprintf(stderr, "%s: %s\n", sc_status_string(s), sc_last_error_message());
    sc_world_destroy(world);
    return 1;
  }
  sc_world_destroy(world);
  const double drop = g * h * h * n * (n + 1) / 2.0;
  double worst = 0.0;
  for (int i = 0; i < 12; ++i) worst = fmax(worst, fabs(out[i] - (x[i] - (i % 3 == 1 ? drop : 0.0))));
  printf("smoothcontact %s: free fall of %.6f m, worst vertex error %.3g m (< 1e-6)\n", sc_version_string(), drop,
         worst);
  return worst < 1e-6 ? 0 : 1;
}
