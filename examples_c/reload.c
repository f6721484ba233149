/* A plugin's lifecycle: load the library with dlopen, use it, unload it with dlclose and load
 * it again, three times. The program is not linked against the library; its path comes from
 * the build (SC_LIBRARY_PATH) or argv[1]; argv[2], if given, is the cube's cells per side
 * (default 2).
 *
 * Each round:
 *  - a 4-thread world drops a soft cube onto a rough kinematic ground (contact and friction
 *    run on its pool); while it lives the process has exactly 4 more threads, and right after
 *    sc_world_destroy returns the thread count is back where it was (the pool's threads have
 *    exited, not merely been told to);
 *  - the same scene in a 1-thread world starts no thread at sc_world_create (also: nothing
 *    starts rayon's global pool) and at most one while it steps (its dense-kernel thread, for
 *    a scene big enough for the supernodal factorisation: 8 cells; none at 2), gone again when
 *    sc_world_destroy returns; it ends bitwise equal to the 4-thread world (results do not
 *    depend on thread_count) and to round 0 (a reloaded library computes the same);
 *  - errors are made and their messages read on this thread and on a second thread that
 *    then exits: the last error message must not keep the library loaded;
 *  - a standalone implicit surface is made, queried and destroyed;
 *  - after dlclose no mapping of the library is left in /proc/self/maps.
 *
 * Exit code 0 when every check passes, 1 otherwise. */
#include "smoothcontact.h"

#include <dirent.h>
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <sched.h>
#include <string.h>

#include "box_mesh.h"

#ifndef SC_LIBRARY_PATH
#define SC_LIBRARY_PATH "libsmoothcontact.so"
#endif

#define ROUNDS 3
#define STEPS 6
#define POOL_THREADS 4

static int failures = 0;

static void check(int ok, int round, const char *what) {
  printf("%s round %d: %s\n", ok ? "ok  " : "FAIL", round, what);
  if (!ok) ++failures;
}

/* The functions this program uses, looked up with dlsym after each dlopen. */
typedef struct Api {
  const char *(*status_string)(ScStatus);
  const char *(*last_error_message)(void);
  ScWorldDef (*default_world_def)(void);
  ScStatus (*world_create)(const ScWorldDef *, ScWorld **);
  void (*world_destroy)(ScWorld *);
  ScStatus (*world_step)(ScWorld *, double);
  ScSolidDef (*default_solid_def)(void);
  ScStatus (*world_add_solid)(ScWorld *, const ScSolidDef *, const float *, size_t, const uint32_t *,
                              size_t, ScBodyId *);
  ScStatus (*world_add_kinematic_mesh)(ScWorld *, const float *, size_t, const uint32_t *, size_t,
                                       ScBodyId *);
  ScContactDef (*default_contact_def)(void);
  ScStatus (*world_add_contact)(ScWorld *, ScBodyId, ScBodyId, const ScContactDef *);
  ScStatus (*body_get_positions)(const ScWorld *, ScBodyId, float *, size_t);
  ScStatus (*implicit_surface_create)(const float *, size_t, const uint32_t *, size_t,
                                      const ScContactDef *, ScImplicitSurface **);
  void (*implicit_surface_destroy)(ScImplicitSurface *);
  ScStatus (*implicit_surface_potential)(const ScImplicitSurface *, const float *, size_t, float *,
                                         float *);
} Api;

/* dlsym returns an object pointer; POSIX guarantees it converts to a function pointer. The
 * memcpy keeps -Wpedantic quiet about the conversion. */
static int lookup(void *library, const char *name, void *slot, size_t size) {
  void *symbol = dlsym(library, name);
  if (!symbol) {
    fprintf(stderr, "dlsym(%s): %s\n", name, dlerror());
    return -1;
  }
  memcpy(slot, &symbol, size);
  return 0;
}

#define LOOKUP(field, name) (lookup(library, name, &api->field, sizeof api->field) == 0)

static int load_api(void *library, Api *api) {
  return LOOKUP(status_string, "sc_status_string") && LOOKUP(last_error_message, "sc_last_error_message") &&
         LOOKUP(default_world_def, "sc_default_world_def") && LOOKUP(world_create, "sc_world_create") &&
         LOOKUP(world_destroy, "sc_world_destroy") && LOOKUP(world_step, "sc_world_step") &&
         LOOKUP(default_solid_def, "sc_default_solid_def") && LOOKUP(world_add_solid, "sc_world_add_solid") &&
         LOOKUP(world_add_kinematic_mesh, "sc_world_add_kinematic_mesh") &&
         LOOKUP(default_contact_def, "sc_default_contact_def") &&
         LOOKUP(world_add_contact, "sc_world_add_contact") &&
         LOOKUP(body_get_positions, "sc_body_get_positions") &&
         LOOKUP(implicit_surface_create, "sc_implicit_surface_create") &&
         LOOKUP(implicit_surface_destroy, "sc_implicit_surface_destroy") &&
         LOOKUP(implicit_surface_potential, "sc_implicit_surface_potential");
}

/* Threads of this process that the library started: the entries of /proc/self/task named so. */
static int thread_count(void) {
  /* The library's threads only, by the name it gives each ("smoothcontact-N"): a runtime's
   * own threads (a sanitizer's background thread, started when it chooses) do not count. */
  DIR *dir = opendir("/proc/self/task");
  if (!dir) return -1;
  int n = 0;
  struct dirent *e;
  while ((e = readdir(dir)) != NULL) {
    if (e->d_name[0] == '.') continue;
    char path[300], name[32] = {0};
    snprintf(path, sizeof path, "/proc/self/task/%s/comm", e->d_name);
    FILE *f = fopen(path, "r");
    if (!f) continue; /* a thread that ended meanwhile */
    if (fgets(name, sizeof name, f) && strncmp(name, "smoothcontact", 13) == 0) ++n;
    fclose(f);
  }
  closedir(dir);
  return n;
}

/* thread_count() once it reads `want`, or after 20000 reads (about a second) what it reads
 * then: a thread names itself as it starts, a moment after sc_world_create returns. */
static int thread_count_reaching(int want) {
  int n = thread_count();
  for (int i = 0; i < 20000 && n != want; ++i) {
    sched_yield();
    n = thread_count();
  }
  return n;
}

/* Lines of /proc/self/maps that name the library file (by its base name). */
static int mappings_of(const char *path) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  FILE *f = fopen("/proc/self/maps", "r");
  if (!f) return -1;
  char line[4096];
  int n = 0;
  while (fgets(line, sizeof line, f))
    if (strstr(line, base)) ++n;
  fclose(f);
  return n;
}

/* The scene: a 2 x 2 x 2-cell cube of 0.1 m, its bottom 2 mm above a 4 x 4-cell ground at
 * y = 0 (mu = 0.5), given a sideways push by a tilted gravity so that friction has work. */
static int cells = 2;

static int run_scene(const Api *api, uint32_t threads, float *out, size_t out_len, int *extra_threads,
                     int round) {
  BoxMesh cube;
  const double lo[3] = {-0.05, 0.002, -0.05}, hi[3] = {0.05, 0.102, 0.05};
  if (box_mesh_make(&cube, lo, hi, cells, cells, cells) != 0 || 3 * cube.vertex_count > out_len) return -1;
  enum { GC = 4, GN = GC + 1 };
  float gx[GN * GN * 3];
  uint32_t gt[GC * GC * 6];
  for (int k = 0; k < GN; ++k)
    for (int i = 0; i < GN; ++i) {
      float *p = gx + 3 * (i + GN * k);
      p[0] = -0.5f + 0.25f * (float)i;
      p[1] = 0.0f;
      p[2] = -0.5f + 0.25f * (float)k;
    }
  uint32_t *t = gt;
  for (int k = 0; k < GC; ++k)
    for (int i = 0; i < GC; ++i) {
      uint32_t a = (uint32_t)(i + GN * k), b = a + 1, c = a + 1 + GN, d = a + GN;
      uint32_t tris[6] = {a, c, b, a, d, c}; /* facing +y */
      for (int j = 0; j < 6; ++j) *t++ = tris[j];
    }

  int before = thread_count();
  ScWorldDef wdef = api->default_world_def();
  wdef.thread_count = threads;
  wdef.gravity[0] = 3.0;
  ScWorld *world = NULL;
  int ok = api->world_create(&wdef, &world) == SC_OK;
  *extra_threads = thread_count_reaching(before + (int)threads) - before;
  ScSolidDef sdef = api->default_solid_def();
  ScContactDef cdef = api->default_contact_def();
  cdef.friction = 0.5;
  ScBodyId body, ground;
  ok = ok && api->world_add_solid(world, &sdef, cube.positions, cube.vertex_count, cube.tets, cube.tet_count,
                                  &body) == SC_OK;
  ok = ok && api->world_add_kinematic_mesh(world, gx, GN * GN, gt, GC * GC * 2, &ground) == SC_OK;
  ok = ok && api->world_add_contact(world, ground, body, &cdef) == SC_OK;
  for (int s = 0; ok && s < STEPS; ++s) {
    ScStatus st = api->world_step(world, 1.0 / 60.0);
    if (st != SC_OK) {
      fprintf(stderr, "round %d, %u threads, step %d: %s: %s\n", round, threads, s, api->status_string(st),
              api->last_error_message());
      ok = 0;
    }
  }
  ok = ok && api->body_get_positions(world, body, out, cube.vertex_count) == SC_OK;
  if (!ok) fprintf(stderr, "round %d, %u threads: %s\n", round, threads, api->last_error_message());
  int during = thread_count();
  api->world_destroy(world);
  int after = thread_count();
  char what[160];
  /* A 1-thread world may have started its dense-kernel thread (docs/API.md, thread_count). */
  if (threads == 1) {
    snprintf(what, sizeof what, "1-thread world: %d threads while alive (expected 0 or 1 more than %d)", during,
             before);
    check(during - before == 0 || during - before == 1, round, what);
  } else {
    snprintf(what, sizeof what, "%u-thread world: %d threads while alive (expected %u more than %d)", threads,
             during, threads, before);
    check(during - before == (int)threads, round, what);
  }
  snprintf(what, sizeof what, "%u-thread world: %d threads right after sc_world_destroy (expected %d)", threads,
           after, before);
  check(after == before, round, what);
  /* The cube fell onto the ground: its lowest vertex went from 2 mm to within 1 mm of it (it
   * needs sqrt(2 * 0.002 / 9.81) = 0.02 s of the 0.1 s to get there). */
  double lowest = INFINITY;
  for (size_t v = 0; v < cube.vertex_count; ++v) lowest = fmin(lowest, out[3 * v + 1]);
  snprintf(what, sizeof what, "%u-thread world: the cube landed (lowest y = %.3g m in [-1e-6, 1e-3])", threads,
           lowest);
  check(ok && lowest > -1e-6 && lowest < 1e-3, round, what);
  box_mesh_free(&cube);
  return ok ? (int)cube.vertex_count : -1;
}

typedef struct ErrorJob {
  const Api *api;
  int ok;
} ErrorJob;

/* On its own thread: an error, its message read, then the thread exits. */
static void *error_on_a_thread(void *arg) {
  ErrorJob *job = (ErrorJob *)arg;
  ScWorldDef wdef = job->api->default_world_def();
  wdef.tolerance = -1.0;
  ScWorld *world = NULL;
  ScStatus st = job->api->world_create(&wdef, &world);
  const char *m = job->api->last_error_message();
  job->ok = st == SC_ERROR_INVALID_ARGUMENT && world == NULL && strstr(m, "tolerance") != NULL;
  return NULL;
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : SC_LIBRARY_PATH;
  if (argc > 2) cells = atoi(argv[2]);
  if (cells < 1 || cells > 16) {
    fprintf(stderr, "usage: reload [LIBRARY [CELLS 1..16]]\n");
    return 2;
  }
  enum { MAX_FLOATS = 3 * 17 * 17 * 17 };
  static float first[MAX_FLOATS], pooled[MAX_FLOATS], inline_[MAX_FLOATS];
  int vertices = 0;
  const int baseline = thread_count();
  for (int round = 0; round < ROUNDS; ++round) {
    check(mappings_of(path) == 0, round, "the library is not mapped before dlopen");
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
      fprintf(stderr, "dlopen(%s): %s\n", path, dlerror());
      return 1;
    }
    check(mappings_of(path) > 0, round, "the library is mapped after dlopen");
    Api api;
    if (!load_api(library, &api)) return 1;

    int extra = 0;
    int n = run_scene(&api, POOL_THREADS, pooled, MAX_FLOATS, &extra, round);
    check(extra == POOL_THREADS, round, "sc_world_create started the pool's threads");
    int m = run_scene(&api, 1, inline_, MAX_FLOATS, &extra, round);
    check(extra == 0, round, "sc_world_create of a 1-thread world starts no thread");
    check(n > 0 && n == m && memcmp(pooled, inline_, 3 * (size_t)n * sizeof(float)) == 0, round,
          "1 and 4 threads give bitwise equal positions");
    if (round == 0) {
      vertices = n;
      memcpy(first, pooled, sizeof first);
    } else {
      check(n == vertices && memcmp(first, pooled, 3 * (size_t)n * sizeof(float)) == 0, round,
            "bitwise equal to round 0 (the reloaded library computes the same)");
    }

    /* Errors on this thread and on one that exits. */
    ScWorld *world = NULL;
    ScStatus st = api.world_create(NULL, &world);
    check(st == SC_ERROR_NULL_ARGUMENT && strstr(api.last_error_message(), "def") != NULL, round,
          "an error on this thread has its message");
    ErrorJob job = {&api, 0};
    pthread_t thread;
    check(pthread_create(&thread, NULL, error_on_a_thread, &job) == 0 && pthread_join(thread, NULL) == 0 && job.ok,
          round, "an error on a second thread has its message");

    /* A standalone implicit surface: a tet, phi < 0 at its centroid and > 0 far outside. */
    const float tx[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    const uint32_t tt[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    ScContactDef cdef = api.default_contact_def();
    ScImplicitSurface *surface = NULL;
    const float q[] = {0.25f, 0.25f, 0.25f, 5, 5, 5};
    float phi[2] = {0, 0};
    int ok = api.implicit_surface_create(tx, 4, tt, 4, &cdef, &surface) == SC_OK &&
             api.implicit_surface_potential(surface, q, 2, phi, NULL) == SC_OK;
    check(ok && phi[0] < 0 && phi[1] > 0, round, "implicit surface: inside < 0 < outside");
    api.implicit_surface_destroy(surface);

    check(thread_count() == baseline, round, "no thread is left before dlclose");
    check(dlclose(library) == 0, round, "dlclose succeeds");
    char what[96];
    int left = mappings_of(path);
    snprintf(what, sizeof what, "dlclose unloaded the library (%d mappings left in /proc/self/maps)", left);
    check(left == 0, round, what);
  }
  printf("%s: %d failure(s)\n", failures ? "FAIL" : "ok", failures);
  return failures ? 1 : 0;
}
