/* Caching and callbacks through the C API (API.md "Host integration"):
 *
 *  (a) save, step, restore, step: the second step is bitwise the first (positions,
 *      velocities, contact impulses read back, the step stats except wall time, and the
 *      state saved after each step), in the same world and in a twin built by the same
 *      calls, with thread_count 1 and 2. The scene carries friction and warm starts between
 *      steps (a soft block sliding on a rough 30-degree slope), which positions and
 *      velocities alone would not restore.
 *  (b) an interrupt callback that answers 1 ends the step with SC_INTERRUPTED and the world
 *      unchanged (the saved state is byte for byte the one before); a counting callback
 *      that answers 0 is polled at least once per Newton iteration.
 *  (c) the log callback receives a "substep split" warning from a step that has to split,
 *      on the thread that called sc_world_step (also with a 2-thread pool), before it
 *      returns; NULL removes it.
 *      The library itself writes nothing to stdout or stderr meanwhile (both are redirected
 *      to a file during the step, which must stay empty).
 * Exact equality is the right tolerance: the contract promises bitwise reproduction. */
#define _POSIX_C_SOURCE 200809L
#include "smoothcontact.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "box_mesh.h"

static int failures = 0;

#define CHECK(cond)                                                  \
  do {                                                               \
    if (!(cond)) {                                                   \
      printf("FAILED line %d: %s\n", __LINE__, #cond);               \
      ++failures;                                                    \
    }                                                                \
  } while (0)

static void must(int line, ScStatus status, const char *call) {
  if (status != SC_OK) {
    printf("line %d: %s failed: %s: %s\n", line, call, sc_status_string(status),
           sc_last_error_message());
    exit(1);
  }
}
#define MUST(call) must(__LINE__, (call), #call)

#define GN 8 /* ground grid cells per side */
#define GV ((GN + 1) * (GN + 1))

typedef struct Scene {
  ScWorld *world;
  ScBodyId ground, block;
  BoxMesh cube;
  float ground_x[GV * 3];
  uint32_t ground_t[GN * GN * 2 * 3];
} Scene;

static void build(Scene *s, uint32_t threads) {
  const double th = 30.0 * 3.14159265358979323846 / 180.0;
  ScWorldDef wdef = sc_default_world_def();
  wdef.gravity[0] = 9.81 * sin(th);
  wdef.gravity[1] = -9.81 * cos(th);
  wdef.gravity[2] = 0.0;
  wdef.thread_count = threads;
  MUST(sc_world_create(&wdef, &s->world));
  /* a 2 m ground grid at y = 0, facing +y */
  int v = 0, t = 0;
  for (int k = 0; k <= GN; ++k)
    for (int i = 0; i <= GN; ++i) {
      s->ground_x[3 * v] = -1.0f + 2.0f * (float)i / GN;
      s->ground_x[3 * v + 1] = 0.0f;
      s->ground_x[3 * v + 2] = -1.0f + 2.0f * (float)k / GN;
      ++v;
    }
  for (int k = 0; k < GN; ++k)
    for (int i = 0; i < GN; ++i) {
      uint32_t a = (uint32_t)(i + (GN + 1) * k), b = a + 1, c = a + GN + 1, d = c + 1;
      uint32_t tri[6] = {a, c, b, b, c, d};
      memcpy(&s->ground_t[3 * t], tri, sizeof tri);
      t += 2;
    }
  MUST(sc_world_add_kinematic_mesh(s->world, s->ground_x, GV, s->ground_t, (size_t)t, &s->ground));
  const double lo[3] = {0, 0, 0}, hi[3] = {0.1, 0.1, 0.1};
  if (box_mesh_make(&s->cube, lo, hi, 2, 2, 2) != 0) exit(1);
  ScSolidDef sdef = sc_default_solid_def();
  sdef.damping = 0.01;
  MUST(sc_world_add_solid(s->world, &sdef, s->cube.positions, s->cube.vertex_count, s->cube.tets,
                          s->cube.tet_count, &s->block));
  ScContactDef cdef = sc_default_contact_def();
  cdef.friction = 0.5;
  MUST(sc_world_add_contact(s->world, s->ground, s->block, &cdef));
}

static void destroy(Scene *s) {
  sc_world_destroy(s->world);
  box_mesh_free(&s->cube);
}

/* Before step k the host moves the ground a little along z (animated targets). */
static void animate(Scene *s, int k) {
  float x[GV * 3];
  memcpy(x, s->ground_x, sizeof x);
  for (int v = 0; v < GV; ++v) x[3 * v + 2] += 1e-3f * (float)k;
  MUST(sc_body_set_animated_positions(s->world, s->ground, x, GV));
}

static unsigned char *save(const ScWorld *w, size_t *size) {
  MUST(sc_world_save_state(w, NULL, 0, size));
  unsigned char *b = (unsigned char *)malloc(*size);
  size_t written = 0;
  MUST(sc_world_save_state(w, b, *size, &written));
  CHECK(written == *size);
  return b;
}

/* What a host reads after a step, compared bitwise. */
typedef struct Observed {
  float x[64 * 3], v[64 * 3], r[64 * 3];
  ScStepStats stats;
} Observed;

static void observe(const Scene *s, Observed *o) {
  memset(o, 0, sizeof *o);
  size_t n = s->cube.vertex_count;
  MUST(sc_body_get_positions(s->world, s->block, o->x, n));
  MUST(sc_body_get_velocities(s->world, s->block, o->v, n));
  MUST(sc_body_get_contact_impulses(s->world, s->block, o->r, n));
  MUST(sc_world_get_step_stats(s->world, &o->stats));
  o->stats.seconds = 0.0; /* wall time is not state */
}

static int same(const Observed *a, const Observed *b) {
  return memcmp(a->x, b->x, sizeof a->x) == 0 && memcmp(a->v, b->v, sizeof a->v) == 0 &&
         memcmp(a->r, b->r, sizeof a->r) == 0 &&
         a->stats.newton_iterations == b->stats.newton_iterations &&
         a->stats.substeps == b->stats.substeps &&
         a->stats.active_contacts == b->stats.active_contacts &&
         memcmp(&a->stats.residual, &b->stats.residual, sizeof(double)) == 0 &&
         memcmp(&a->stats.max_penetration, &b->stats.max_penetration, sizeof(double)) == 0;
}

static void save_step_restore_step(uint32_t threads) {
  Scene s;
  build(&s, threads);
  for (int k = 0; k < 8; ++k) {
    animate(&s, k);
    MUST(sc_world_step(s.world, 0.01));
  }
  Observed warm;
  observe(&s, &warm);
  CHECK(warm.stats.active_contacts > 0);
  animate(&s, 8);
  size_t size = 0;
  unsigned char *state = save(s.world, &size);
  MUST(sc_world_step(s.world, 0.01));
  Observed first, second;
  observe(&s, &first);
  /* wander off, then come back */
  for (int k = 9; k < 12; ++k) {
    animate(&s, k);
    MUST(sc_world_step(s.world, 0.01));
  }
  MUST(sc_world_set_gravity(s.world, 0.0, -1.0, 0.0));
  MUST(sc_world_restore_state(s.world, state, size));
  size_t size2 = 0;
  unsigned char *again = save(s.world, &size2);
  CHECK(size2 == size && memcmp(again, state, size) == 0);
  free(again);
  MUST(sc_world_step(s.world, 0.01));
  observe(&s, &second);
  CHECK(same(&first, &second));
  /* a twin built by the same calls, with the other thread count */
  Scene twin;
  build(&twin, threads == 1 ? 2 : 1);
  MUST(sc_world_restore_state(twin.world, state, size));
  MUST(sc_world_step(twin.world, 0.01));
  Observed third;
  observe(&twin, &third);
  CHECK(same(&first, &third));
  /* both go on alike */
  animate(&s, 9);
  animate(&twin, 9);
  MUST(sc_world_step(s.world, 0.01));
  MUST(sc_world_step(twin.world, 0.01));
  observe(&s, &second);
  observe(&twin, &third);
  CHECK(same(&second, &third));
  printf("threads %u: state of %zu bytes; restore + step bitwise equal in the world and its twin\n",
         (unsigned)threads, size);
  free(state);
  destroy(&twin);
  destroy(&s);
}

/* (b) */
typedef struct Poll {
  int calls;
  int stop_after; /* answer 1 from this call on; < 0: never */
} Poll;

static pthread_mutex_t poll_lock = PTHREAD_MUTEX_INITIALIZER;

static int poll_fn(void *user) {
  Poll *p = (Poll *)user;
  pthread_mutex_lock(&poll_lock); /* may run on a pool thread */
  int n = p->calls++;
  pthread_mutex_unlock(&poll_lock);
  return p->stop_after >= 0 && n >= p->stop_after;
}

static void interrupt(uint32_t threads) {
  Scene s;
  build(&s, threads);
  for (int k = 0; k < 3; ++k) {
    animate(&s, k);
    MUST(sc_world_step(s.world, 0.01));
  }
  Poll counting = {0, -1};
  MUST(sc_world_set_interrupt_callback(s.world, poll_fn, &counting));
  size_t size = 0;
  unsigned char *before = save(s.world, &size);
  MUST(sc_world_step(s.world, 0.01));
  ScStepStats st;
  MUST(sc_world_get_step_stats(s.world, &st));
  CHECK(counting.calls >= (int)st.newton_iterations && st.newton_iterations > 0);
  MUST(sc_world_restore_state(s.world, before, size));
  Poll stopping = {0, 2};
  MUST(sc_world_set_interrupt_callback(s.world, poll_fn, &stopping));
  ScStatus got = sc_world_step(s.world, 0.01);
  char why[512];
  snprintf(why, sizeof why, "%s", sc_last_error_message());
  CHECK(got == SC_INTERRUPTED);
  CHECK(strstr(why, "interrupt") != NULL);
  CHECK(strcmp(sc_status_string(SC_INTERRUPTED), "unknown status") != 0);
  size_t size2 = 0;
  unsigned char *after = save(s.world, &size2);
  CHECK(size2 == size && memcmp(after, before, size) == 0);
  printf("threads %u: interrupted after %d polls: %s\n", (unsigned)threads, stopping.calls, why);
  MUST(sc_world_set_interrupt_callback(s.world, NULL, NULL));
  MUST(sc_world_step(s.world, 0.01));
  free(before);
  free(after);
  destroy(&s);
}

/* (c) */
typedef struct LogRecord {
  int splits, others, wrong_thread;
  pthread_t caller;
  char first_split[512];
} LogRecord;

static void log_fn(void *user, uint32_t level, const char *message) {
  LogRecord *r = (LogRecord *)user;
  if (!pthread_equal(pthread_self(), r->caller)) ++r->wrong_thread;
  if (level == 2 && strncmp(message, "substep split", 13) == 0) {
    if (r->splits++ == 0) snprintf(r->first_split, sizeof r->first_split, "%s", message);
  } else {
    ++r->others;
  }
}

static void log_split(uint32_t threads) {
  /* a block squashed to half its height released with 4 Newton iterations per solve: the
     whole 1/30 s step does not converge in 4, eighths of it do (measured: 8 substeps) */
  ScWorldDef wdef = sc_default_world_def();
  wdef.max_iterations = 4;
  wdef.gravity[1] = 0.0;
  wdef.thread_count = threads;
  ScWorld *w = NULL;
  MUST(sc_world_create(&wdef, &w));
  BoxMesh cube;
  const double lo[3] = {0, 0, 0}, hi[3] = {0.1, 0.1, 0.1};
  if (box_mesh_make(&cube, lo, hi, 2, 2, 2) != 0) exit(1);
  ScSolidDef sdef = sc_default_solid_def();
  ScBodyId b;
  MUST(sc_world_add_solid(w, &sdef, cube.positions, cube.vertex_count, cube.tets, cube.tet_count, &b));
  for (size_t v = 0; v < cube.vertex_count; ++v) cube.positions[3 * v + 1] *= 0.5f;
  MUST(sc_body_set_positions(w, b, cube.positions, cube.vertex_count));
  LogRecord r;
  memset(&r, 0, sizeof r);
  r.caller = pthread_self();
  sc_set_log_callback(log_fn, &r);
  /* stdout and stderr into a file for the step */
  fflush(stdout);
  fflush(stderr);
  FILE *quiet = tmpfile();
  if (quiet == NULL) exit(1);
  int out_fd = dup(1), err_fd = dup(2);
  if (out_fd < 0 || err_fd < 0 || dup2(fileno(quiet), 1) < 0 || dup2(fileno(quiet), 2) < 0) exit(1);
  ScStatus st = sc_world_step(w, 1.0 / 30.0);
  fflush(stdout);
  fflush(stderr);
  dup2(out_fd, 1);
  dup2(err_fd, 2);
  close(out_fd);
  close(err_fd);
  struct stat info;
  CHECK(fstat(fileno(quiet), &info) == 0 && info.st_size == 0);
  fclose(quiet);
  ScStepStats stats;
  MUST(sc_world_get_step_stats(w, &stats));
  CHECK(st == SC_OK && stats.substeps > 1);
  CHECK(r.splits >= 1 && r.splits == (int)stats.substeps - 1);
  CHECK(strstr(r.first_split, "no convergence in 4 Newton iterations") != NULL);
  CHECK(r.wrong_thread == 0);
  printf("threads %u: %d split messages, the first: %s\n", (unsigned)threads, r.splits, r.first_split);
  /* a refused step is an error message */
  int before = r.others;
  CHECK(sc_world_step(w, -1.0) == SC_ERROR_INVALID_ARGUMENT);
  CHECK(r.others == before + 1);
  sc_set_log_callback(NULL, NULL);
  CHECK(sc_world_step(w, -1.0) == SC_ERROR_INVALID_ARGUMENT);
  CHECK(r.others == before + 1);
  sc_world_destroy(w);
  box_mesh_free(&cube);
}

int main(void) {
  save_step_restore_step(1);
  save_step_restore_step(2);
  interrupt(1);
  interrupt(2);
  log_split(1);
  log_split(2);
  printf("host_state: %d failed\n", failures);
  return failures == 0 ? 0 : 1;
}
