// The C++17 layer (smoothcontact.hpp): RAII handles, exceptions and Result, spans.
//
// Checks and their tolerances:
//  (a) free fall of one tet (thread_count 1, 10 steps of h = 1/60 s): backward Euler gives
//      v_n = -g n h and y_n = y_0 - g h^2 n (n + 1) / 2 for every vertex, exactly up to
//      rounding: a rigid translation has zero strain, so the Newton step is the translation
//      itself. 1e-6 m covers the float output (y ~ 0.5 m, ulp 6e-8) and the 1e-6 relative
//      solver tolerance on a 0.17 m body, many times over; a wrong h, a missed or doubled
//      step is off by > 1e-3 m. The same in a 2-thread world, bitwise.
//  (b) every failure throws sc::Error with the C status and a message naming the argument;
//      the try_* forms return it instead; the world is unchanged afterwards.
//  (c) the polygonal implicit surface of the octahedron |x| + |y| + |z| = 1: phi is the
//      distance to the nearest face, (x + y + z - 1) / sqrt(3) in the first octant, exactly
//      up to float rounding (1e-6).
//  (d) handles: a moved-from world is empty, a 2-thread world's threads are gone when its
//      owner goes out of scope (the count of /proc/self/task is back).
#include "smoothcontact.hpp"

#include <dirent.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

static int failures = 0;

static void check(bool ok, const std::string &what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

static int thread_count() {
  DIR *dir = opendir("/proc/self/task");
  if (!dir) return -1;
  int n = 0;
  while (dirent *e = readdir(dir))
    if (e->d_name[0] != '.') ++n;
  closedir(dir);
  return n;
}

// Throws nothing: runs f, expects an sc::Error with `status` whose message contains `part`.
template <class F>
static void expect_error(ScStatus status, const char *part, const std::string &what, F &&f) {
  try {
    f();
    check(false, what + " (no exception)");
  } catch (const sc::Error &e) {
    check(e.status() == status && std::strstr(e.what(), part) != nullptr,
          what + ": " + sc_status_string(e.status()) + ": " + e.what());
  }
}

static const std::vector<float> TET = {0, 0.5f, 0, 0.1f, 0.5f, 0, 0, 0.6f, 0, 0, 0.5f, 0.1f};
static const std::vector<std::uint32_t> TET_INDICES = {0, 1, 2, 3};

static std::vector<float> free_fall(std::uint32_t threads, int steps, double h) {
  ScWorldDef def = sc_default_world_def();
  def.thread_count = threads;
  sc::World world(def);
  ScBodyId body = world.add_solid(TET, TET_INDICES);
  for (int i = 0; i < steps; ++i) world.step(h);
  return world.positions(body);
}

int main() {
  const double g = 9.81, h = 1.0 / 60.0;
  const int n = 10;

  // (a) free fall against the discrete solution.
  {
    std::vector<float> x = free_fall(1, n, h);
    const double drop = g * h * h * n * (n + 1) / 2.0;
    double worst = 0.0;
    for (std::size_t v = 0; v < 4; ++v)
      for (int r = 0; r < 3; ++r) {
        double expected = TET[3 * v + r] - (r == 1 ? drop : 0.0);
        worst = std::fmax(worst, std::fabs(x[3 * v + r] - expected));
      }
    check(worst < 1e-6, "free fall: y_n = y_0 - g h^2 n (n + 1) / 2, worst error " + std::to_string(worst) + " m");
    check(free_fall(2, n, h) == x, "free fall: a 2-thread world is bitwise equal");
  }

  // (b) failures: exceptions and Results; the world is unchanged.
  {
    sc::World world;
    ScBodyId body = world.add_solid(TET, TET_INDICES);
    const std::vector<float> before = world.positions(body);
    const std::vector<float> seven(7, 0.0f);
    expect_error(SC_ERROR_INVALID_ARGUMENT, "positions has 7 values, not a multiple of 3",
                 "add_solid with 7 floats", [&] { world.add_solid(seven, TET_INDICES); });
    const std::vector<std::uint32_t> bad = {0, 1, 2, 9};
    expect_error(SC_ERROR_INVALID_MESH, "9", "add_solid with index 9 of 4 vertices",
                 [&] { world.add_solid(TET, bad); });
    expect_error(SC_ERROR_INVALID_ARGUMENT, "dt", "step(-1)", [&] { world.step(-1.0); });
    sc::Result<void> r = world.try_step(std::nan(""));
    check(!r && r.status() == SC_ERROR_INVALID_ARGUMENT && r.message().find("dt") != std::string::npos,
          "try_step(NaN) returns the failure: " + r.message());
    expect_error(SC_ERROR_INVALID_ARGUMENT, "dt", "Result::value() rethrows", [&] { r.value(); });
    std::vector<float> small(6);
    expect_error(SC_ERROR_INVALID_ARGUMENT, "vertex_count", "get_positions into 2 points of 4",
                 [&] { world.get_positions(body, small); });
    check(world.positions(body) == before, "the world is unchanged after the failures");
    check(world.try_step(h).ok(), "try_step(h) succeeds");
    check(world.surface_triangles(body).size() == 4 * 3, "a tet has 4 surface triangles");
    const std::vector<float> under = {0.02f, -0.5f, 0.02f, 0.05f, -0.5f, 0.02f};
    ScBodyId points = world.add_kinematic_points(under);
    check(world.kind(points) == SC_BODY_KINEMATIC_POINTS && world.kind(body) == SC_BODY_SOLID,
          "kind() tells a point set from a solid");
    expect_error(SC_ERROR_INVALID_ARGUMENT, "kinematic point set", "a point set as a contact surface",
                 [&] { world.add_contact(points, body); });
    check(world.positions(points) == under && world.surface_triangles(points).empty(),
          "a point set is where it was put and has no triangles");
    // a group: (body, points) only (a point set has no surface); a second call adds nothing
    const std::vector<ScBodyId> group = {points, body};
    world.add_contact_group(group);
    expect_error(SC_ERROR_INVALID_ARGUMENT, "already declared", "a pair the group declared, again",
                 [&] { world.add_contact(body, points); });
    world.add_contact_group(group);
    // with self_contact = 1 the solid is also paired with itself (the point set cannot be)
    ScContactDef self = sc_default_contact_def();
    self.self_contact = 1;
    world.add_contact_group(group, self);
    expect_error(SC_ERROR_INVALID_ARGUMENT, "already declared", "the self pair the group declared, again",
                 [&] { world.add_contact(body, body); });
    // a rigid tet: it follows its transform, refuses a per-vertex setter and a bad quaternion
    const std::vector<std::uint32_t> tet_faces = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    ScBodyId rigid = world.add_rigid(TET, tet_faces);
    check(world.kind(rigid) == SC_BODY_RIGID, "kind() tells a rigid body");
    world.set_transform(rigid, {1.0f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f, 0.0f});
    world.set_rigid_velocity(rigid, {0.0f, 0.0f, 0.0f}, {0.0f, 2.0f, 0.0f});
    sc::World::Transform tf = world.transform(rigid);
    check(tf.translation[0] == 1.0f && tf.rotation[0] == 1.0f, "transform() reads back set_transform()");
    check(world.positions(rigid)[0] == TET[0] + 1.0f, "the vertices follow the transform");
    check(world.rigid_velocity(rigid).angular[1] == 2.0f, "rigid_velocity() reads back set_rigid_velocity()");
    expect_error(SC_ERROR_INVALID_ARGUMENT, "sc_body_set_transform", "set_positions on a rigid body",
                 [&] { world.set_positions(rigid, TET); });
    expect_error(SC_ERROR_INVALID_ARGUMENT, "rotation", "a quaternion of norm 2",
                 [&] { world.set_transform(rigid, {0.0f, 0.0f, 0.0f}, {2.0f, 0.0f, 0.0f, 0.0f}); });
    expect_error(SC_ERROR_INVALID_ARGUMENT, "not a rigid body", "transform() of a solid",
                 [&] { world.transform(body); });

    ScWorldDef def = sc_default_world_def();
    def.tolerance = -1.0;
    sc::Result<sc::World> made = sc::World::create(def);
    check(!made && made.status() == SC_ERROR_INVALID_ARGUMENT && made.message().find("tolerance") != std::string::npos,
          "World::create(tolerance -1) returns the failure: " + made.message());
    sc::Result<sc::World> good = sc::World::create();
    check(good.ok() && good.value().get() != nullptr, "World::create() succeeds");
  }

  // (c) the polygonal octahedron.
  {
    const float x[] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    const std::array<std::uint32_t, 24> t = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                             2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    ScContactDef def = sc_default_contact_def();
    def.surface = SC_SURFACE_POLYGONAL;
    sc::ImplicitSurface surface(x, t, def);
    const std::vector<float> q = {0, 0, 0, 0.2f, 0.2f, 0.2f, 1, 1, 1};
    std::vector<float> phi(3), grad(9);
    surface.potential(q, phi, grad);
    const double s3 = std::sqrt(3.0);
    const double expected[3] = {-1.0 / s3, (0.6 - 1.0) / s3, (3.0 - 1.0) / s3};
    double worst = 0.0, worst_grad = 0.0;
    for (int i = 0; i < 3; ++i) {
      worst = std::fmax(worst, std::fabs(phi[i] - expected[i]));
      // At the centre all eight faces are nearest: the gradient is only defined off it.
      for (int r = 0; i > 0 && r < 3; ++r)
        worst_grad = std::fmax(worst_grad, std::fabs(grad[3 * i + r] - 1.0 / s3));
    }
    check(worst < 1e-6, "octahedron: phi = (x + y + z - 1) / sqrt(3), worst error " + std::to_string(worst));
    check(worst_grad < 1e-6, "octahedron: grad phi = (1, 1, 1) / sqrt(3) off the centre, worst error " + std::to_string(worst_grad));
    check(surface.potential(q) == phi, "potential without gradients gives the same phi");
    expect_error(SC_ERROR_INVALID_ARGUMENT, "out_phi has 2 values for 3 points", "potential into a short buffer",
                 [&] {
                   std::vector<float> two(2);
                   surface.potential(q, two);
                 });
    sc::Result<sc::ImplicitSurface> none = sc::ImplicitSurface::create(sc::Span<const float>(), t);
    check(!none && none.status() == SC_ERROR_INVALID_ARGUMENT, "an empty surface is refused: " + none.message());
  }

  // (d) ownership.
  {
    const int before = thread_count();
    {
      ScWorldDef def = sc_default_world_def();
      def.thread_count = 2;
      sc::World a(def);
      sc::World b = std::move(a);
      check(a.get() == nullptr && b.get() != nullptr, "a moved-from world is empty");
      check(thread_count() == before + 2, "a 2-thread world runs 2 threads");
    }
    check(thread_count() == before, "its threads are gone when it goes out of scope");
  }

  std::printf("%s: %d failure(s)\n", failures ? "FAIL" : "ok", failures);
  return failures ? 1 : 0;
}
