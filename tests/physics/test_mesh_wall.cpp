// Triangle-mesh walls in the engine (kernels/geometry/mesh_wall.hpp, the mesh loop of compute_forces):
// a triangulated floor must act exactly as the analytic plane it tessellates, wherever the sphere
// touches it (face, edge, vertex) and while it rolls across triangles (the tangential spring is
// one per mesh and follows the contact), and a rotating triangulated cylinder must drive a
// particle as the analytic rotating drum does. Meshes are written as STL files into a temporary
// folder and read back with io::load_stl, as a scene would.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "backends.hpp"
#include "io/checkpoint.hpp"
#include "io/stl_mesh.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.141592653589793238462643383279502884;

template <class C>
class MeshWallTest : public ::testing::Test {};
TYPED_TEST_SUITE(MeshWallTest, test::AllConfigs);

struct Surface {
  std::vector<Vec3<double>> v;
  std::vector<std::array<int, 3>> t;
};

// One folder per process: ctest runs each configuration of a test as its own process, in parallel.
fs::path test_dir() { return fs::temp_directory_path() / ("tumbler_test_mesh_wall_" + std::to_string(::getpid())); }

// ASCII STL of the surface (the stored normal is not used by the reader).
std::string write_stl(const Surface& s, const std::string& name) {
  const fs::path dir = test_dir();
  fs::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream out(path);
  out.precision(17);
  out << "solid " << name << "\n";
  for (const auto& t : s.t) {
    out << "facet normal 0 0 0\nouter loop\n";
    for (int k : t) out << "vertex " << s.v[k].x << " " << s.v[k].y << " " << s.v[k].z << "\n";
    out << "endloop\nendfacet\n";
  }
  out << "endsolid " << name << "\n";
  return path;
}

// A level floor z = 0 of n × n squares of side h from (x0, y0), each split along its diagonal
// into two triangles, counter-clockwise seen from +z.
Surface floor_surface(int n, double h, double x0, double y0) {
  Surface s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) s.v.push_back({x0 + i * h, y0 + j * h, 0.0});
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s.t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      s.t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return s;
}

// The mantle of a drum about +y, radius R at the facets' centres (vertices at R / cos(π/n)),
// length L, one facet centred at the bottom (−z); normals point to the axis.
Surface cylinder_surface(int n, double R, double L) {
  Surface s;
  const double rv = R / std::cos(kPi / n);
  for (int k = 0; k < n; ++k) {
    const double a = -0.5 * kPi + (2 * k - 1) * kPi / n;
    for (double y : {-0.5 * L, 0.5 * L}) s.v.push_back({rv * std::cos(a), y, rv * std::sin(a)});
  }
  for (int k = 0; k < n; ++k) {
    const int a0 = 2 * k, a1 = 2 * k + 1, b0 = 2 * ((k + 1) % n), b1 = b0 + 1;
    for (std::array<int, 3> t : {std::array<int, 3>{a0, b0, b1}, std::array<int, 3>{a0, b1, a1}}) {
      const Vec3<double> c = (1.0 / 3) * (s.v[t[0]] + s.v[t[1]] + s.v[t[2]]);
      const Vec3<double> nrm = cross(s.v[t[1]] - s.v[t[0]], s.v[t[2]] - s.v[t[0]]);
      if (nrm.x * c.x + nrm.z * c.z > 0) std::swap(t[1], t[2]);  // face the axis
      s.t.push_back(t);
    }
  }
  return s;
}

MeshSpec mesh_from_file(const std::string& path, const std::string& name) {
  const io::TriangleMesh m = io::load_stl(path);
  MeshSpec ms;
  ms.name = name;
  ms.file = ms.path = path;
  ms.material = "glass";
  for (const auto& v : m.vertices) ms.vertices.push_back({v.x, v.y, v.z});
  ms.triangles = m.triangles;
  return ms;
}

struct Sample {
  Vec3<double> x, v, w, f;
  int wall_contacts = 0;
};

template <class Real, class Exec, bool SQ>
Sample sample(Simulation<Real, Exec, SQ>& sim) {
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().x);
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().v);
  auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().omega);
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().f);
  Sample s;
  for (int d = 0; d < 3; ++d) {
    s.x[d] = x(0, d);
    s.v[d] = v(0, d);
    s.w[d] = w(0, d);
    s.f[d] = f(0, d);
  }
  s.wall_contacts = sim.report().wall_contacts;
  return s;
}

// The largest differences between two runs of one sphere, step by step.
struct Gap {
  double x = 0, v = 0, w = 0, f = 0;
  int contact_mismatch = 0, steps_touching = 0, steps_touching_b = 0;
  Sample last_a, last_b;
};

// One particle from x0 with velocity v0, spin w0 and orientation q0, on `a` and on `b`, for `steps`.
template <class Real, class Exec, bool SQ = false>
Gap compare_runs(const Scene& a, const Scene& b, const Vec3<double>& x0, const Vec3<double>& v0, const Vec3<double>& w0,
                 int steps, const Quat<double>& q0 = {}) {
  Simulation<Real, Exec, SQ> sa(a), sb(b);
  sa.add_particle(0, x0, v0, w0, q0);
  sb.add_particle(0, x0, v0, w0, q0);
  sa.setup();
  sb.setup();
  Gap g;
  for (int k = 0; k < steps; ++k) {
    sa.step();
    sb.step();
    const Sample p = sample(sa), q = sample(sb);
    g.x = std::max(g.x, norm(p.x - q.x));
    g.v = std::max(g.v, norm(p.v - q.v));
    g.w = std::max(g.w, norm(p.w - q.w));
    g.f = std::max(g.f, norm(p.f - q.f));
    g.contact_mismatch += p.wall_contacts != q.wall_contacts;
    g.steps_touching += p.wall_contacts > 0;
    g.steps_touching_b += q.wall_contacts > 0;
    g.last_a = p;
    g.last_b = q;
  }
  return g;
}

const double kRadius = 1e-3;
const double kSide = 1e-3;  // floor squares

Scene plane_scene(double restitution, double friction, double dt) {
  Scene s = test::basic_scene(1e7, restitution, friction, dt);
  s.species.push_back(test::sphere_species("s", kRadius));
  s.planes.push_back(test::floor_plane());
  return s;
}
Scene floor_scene(double restitution, double friction, double dt) {
  Scene s = plane_scene(restitution, friction, dt);
  s.planes.clear();
  static const std::string path = write_stl(floor_surface(16, kSide, -8 * kSide, -8 * kSide), "floor.stl");
  s.meshes.push_back(mesh_from_file(path, "floor"));
  return s;
}

// Relative round-off of the contact: the plane computes the gap r − z in the kernel's Real from a
// height rounded to Real, the mesh rounds r − z computed in double; in double both are the same
// expression, so the histories agree to the last bits, in float they differ by ulp(r) / 2 over an
// overlap of ~6e-7 m (2e-4 of the overlap, 1.5 times that in the Hertz force).
template <class Real>
double force_tolerance(double weight) {
  return sizeof(Real) == 8 ? 1e-12 * weight : 2e-3 * weight;
}

// (a) A sphere set down on the floor (at rest, touching by 1e-7 m: exactly touching would leave the
// first step's contact to the last bit of float) bounces and settles;
// its force, position and velocity histories over 2500 steps (many contact oscillations) must
// equal the analytic plane's at a triangle's centroid, on an axis-aligned edge, on a diagonal edge
// and on a vertex where six triangles meet. Tolerance: force_tolerance (round-off).
TYPED_TEST(MeshWallTest, RestingSphereMatchesPlaneAtFaceEdgeAndVertex) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Scene plane = plane_scene(0.5, 0.5, 1e-6), mesh = floor_scene(0.5, 0.5, 1e-6);
  const double weight = 2500 * 4.0 / 3 * kPi * std::pow(kRadius, 3) * 9.81;
  const struct {
    const char* where;
    double x, y;
  } spots[] = {
      {"face centroid", 2.0 / 3 * kSide, 1.0 / 3 * kSide},
      {"axis-aligned edge", 0.5 * kSide, 0.0},
      {"diagonal edge", 0.5 * kSide, 0.5 * kSide},
      {"vertex", 0.0, 0.0},
  };
  for (const auto& sp : spots) {
    const Gap g = compare_runs<R, E>(plane, mesh, {sp.x, sp.y, kRadius - 1e-7}, {}, {}, 2500);
    std::printf("[measured] resting on the %s: max |dF| %.3g N (weight %.3g N), |dx| %.3g m, %d touching steps\n",
                sp.where, g.f, weight, g.x, g.steps_touching);
    EXPECT_EQ(g.steps_touching, 2500) << sp.where;
    EXPECT_EQ(g.contact_mismatch, 0) << sp.where;
    EXPECT_LE(g.f, force_tolerance<R>(weight)) << sp.where;
    EXPECT_LE(g.x, sizeof(R) == 8 ? 1e-15 : 1e-9) << sp.where;
  }
}

// (b) A sphere launched along the floor slides, then rolls (friction 0.5), crossing edges and
// vertices: once along a direction that crosses edges at generic points, once along the squares'
// diagonals (through vertices and along diagonal edges). Its trajectory must equal the plane's:
// the tangential spring carries from triangle to triangle (a spring reset at each crossing would
// change the sliding force by μ N at once). Tolerance: round-off in double (measured: identical);
// in float the normal force differs by ~2e-4 (force_tolerance), which moved the trajectory by
// 2.2e-8 m over the run (measured); tolerance 1e-7 m.
TYPED_TEST(MeshWallTest, RollingAcrossTrianglesMatchesPlane) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Scene plane = plane_scene(0.5, 0.5, 2e-6), mesh = floor_scene(0.5, 0.5, 2e-6);
  const double z0 = kRadius - 6e-7;  // near the resting overlap
  const struct {
    const char* path;
    Vec3<double> x0, v0;
  } runs[] = {
      {"generic", {-3.3e-4, 1.7e-4, z0}, {0.1, 0.037, 0}},
      {"diagonal", {0, 0, z0}, {0.07, 0.07, 0}},
  };
  for (const auto& run : runs) {
    const Gap g = compare_runs<R, E>(plane, mesh, run.x0, run.v0, {}, 25000);
    const double travel = norm(g.last_a.x - run.x0);
    std::printf(
        "[measured] rolling (%s, %.3g m travelled, spin %.3g rad/s): max |dx| %.3g m, |dv| %.3g m/s, |dw| %.3g rad/s\n",
        run.path, travel, norm(g.last_a.w), g.x, g.v, g.w);
    EXPECT_GT(travel, 3 * kSide) << run.path;                               // several triangles crossed
    EXPECT_GT(norm(g.last_a.w), 0.5 * norm(run.v0) / kRadius) << run.path;  // friction made it roll
    EXPECT_EQ(g.contact_mismatch, 0) << run.path;
    EXPECT_LE(g.x, sizeof(R) == 8 ? 1e-14 : 1e-7) << run.path;
    EXPECT_LE(g.v, sizeof(R) == 8 ? 1e-12 : 1e-5) << run.path;
  }
}

// (c) A normal impact at 0.3 m/s without gravity: the rebound speed on the mesh equals the
// plane's (the same restitution). Tolerance: round-off, relative 1e-12 in double, 1e-4 in float.
TYPED_TEST(MeshWallTest, NormalImpactRestitutionMatchesPlane) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  for (double e : {0.3, 0.8}) {
    Scene plane = plane_scene(e, 0.0, 4e-6), mesh = floor_scene(e, 0.0, 4e-6);
    plane.simulation.gravity = mesh.simulation.gravity = {0, 0, 0};
    const Gap g = compare_runs<R, E>(plane, mesh, {0.2 * kSide, 0.6 * kSide, kRadius + 2e-5}, {0, 0, -0.3}, {}, 800);
    const double ea = g.last_a.v.z / 0.3, eb = g.last_b.v.z / 0.3;
    std::printf("[measured] impact, e = %.2g: rebound ratio plane %.12g, mesh %.12g\n", e, ea, eb);
    EXPECT_GT(ea, 0.5 * e);  // it rebounded within the run
    EXPECT_NEAR(eb, ea, (sizeof(R) == 8 ? 1e-12 : 1e-4) * ea);
  }
}

// (d) A drum of 180 (then 720) flat facets turning at 2 rad/s about +y carries a resting particle as the
// analytic drum of the facets' inner radius does: the wall velocity at the contact, ω × (p − c),
// drags it. A sphere starting from rest on a moving wall slips until it rolls at 2/7 of the wall
// speed (friction 0.5: after (2/7) v / μ g ≈ 6 ms), then the wall slides under it at 5/7 of its
// speed and it crosses facets. Where it touches two facets (their concave edge, 2° bend) it has
// two contacts; the circle and the polygon differ there by up to d² / 2R and the normal by up to
// π/180 rad, so the runs differ by faceting, not round-off. Measured (double and float): largest
// speed difference during the run 1.6% of the wall speed, 0.34% at the end, positions 8e-6 m
// with 180 facets (720: 0.9%, 0.053%, 5e-7 m; 90: 3%, 3%, 2.8e-5 m). Tolerances: 4%, 1.5% and
// 3e-5 m (2.5 to 4x at 180 facets). Without the wall velocity the particle would not
// move at all; with a wrong lever arm it would not reach 2/7 of the wall speed.
TYPED_TEST(MeshWallTest, RotatingMeshDrumDrivesLikeAnalyticDrum) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double Rd = 0.05, L = 0.04, r = 2e-3, omega = 2.0;
  Scene drum = test::basic_scene(1e7, 0.5, 0.5, 2e-6);
  drum.species.push_back(test::sphere_species("s", r));
  drum.drum.enabled = true;
  drum.drum.axis = {0, 1, 0};
  drum.drum.radius = Rd;
  drum.drum.length = L;
  drum.drum.end_plates = false;
  drum.drum.mantle_material = drum.drum.end_material = "glass";
  drum.drum.angular_velocity = omega;
  const double wall_speed = omega * Rd;
  double end_gaps[2] = {0, 0};
  const int facets[2] = {180, 720};
  for (int f = 0; f < 2; ++f) {
    Scene mesh = drum;
    mesh.drum = DrumSpec{};
    MeshSpec ms = mesh_from_file(write_stl(cylinder_surface(facets[f], Rd, L), "drum.stl"), "drum");
    ms.motion = MeshSpec::Motion::Rotation;
    ms.axis = {0, 1, 0};
    ms.angular_velocity = omega;
    mesh.meshes.push_back(ms);
    const Gap g = compare_runs<R, E>(drum, mesh, {0, 0, -Rd + r - 1e-6}, {}, {}, 10000);
    end_gaps[f] = norm(g.last_a.v - g.last_b.v);
    std::printf(
        "[measured] rotating mesh drum, %d facets: particle velocity drum (%.6g, %.6g) m/s, mesh (%.6g, %.6g) m/s "
        "(wall %.3g "
        "m/s); max |dv| %.3g of the wall speed, at the end %.3g; max |dx| %.3g m\n",
        facets[f], g.last_a.v.x, g.last_a.v.z, g.last_b.v.x, g.last_b.v.z, wall_speed, g.v / wall_speed,
        end_gaps[f] / wall_speed, g.x);
    EXPECT_NEAR(-g.last_b.v.x / wall_speed, 2.0 / 7, 0.03);  // rolling on the moving wall, as on a belt
    EXPECT_EQ(g.steps_touching_b, 10000);
    EXPECT_LE(g.v, 0.04 * wall_speed);
    EXPECT_LE(end_gaps[f], 0.015 * wall_speed);
    EXPECT_LE(g.x, 3e-5);
  }
  // Faceting, not the wall velocity, makes the difference: 4 times finer facets, measured 6 times
  // closer at the end (0.34% -> 0.053% of the wall speed); required: 3 times.
  EXPECT_LT(end_gaps[1], end_gaps[0] / 3);
}

// A concave corner: a floor and a vertical wall x = 0 meeting at a right angle, one mesh (the
// wall's squares continue the floor's grid). A sphere pushed into the corner by gravity tilted
// towards the wall touches both faces: two contacts from one mesh, each the face's own plane
// contact (the face region reaches over the concave edge), so without friction the run equals
// the two analytic planes' to round-off. With friction only the deeper contact keeps a spring
// (docs/scenes.md), which this frictionless check does not see.
TYPED_TEST(MeshWallTest, ConcaveCornerGivesTwoPlaneContacts) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene planes = plane_scene(0.5, 0.0, 1e-6);
  planes.simulation.gravity = {-4.0, 0, -9.81};
  PlaneSpec side = test::floor_plane();
  side.name = "side";
  side.normal = {1, 0, 0};
  planes.planes.push_back(side);
  Surface corner = floor_surface(8, kSide, 0, -4 * kSide);
  const int n0 = int(corner.v.size());
  for (int j = 0; j <= 8; ++j)  // the wall: y from −4 to 4 mm, z from 0 to 8 mm, facing +x
    for (int i = 0; i <= 8; ++i) corner.v.push_back({0.0, -4 * kSide + i * kSide, j * kSide});
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      const int a = n0 + j * 9 + i, b = a + 1, c = a + 10, d = a + 9;
      corner.t.push_back({a, b, c});  // (b − a) × (c − a) along +x
      corner.t.push_back({a, c, d});
    }
  Scene mesh = planes;
  mesh.planes.clear();
  mesh.meshes.push_back(mesh_from_file(write_stl(corner, "corner.stl"), "corner"));
  const Gap g = compare_runs<R, E>(planes, mesh, {kRadius - 1e-7, 0.3 * kSide, kRadius - 1e-7}, {}, {}, 4000);
  std::printf("[measured] concave corner: contacts at the end %d (planes %d), max |dF| %.3g N, |dx| %.3g m\n",
              g.last_b.wall_contacts, g.last_a.wall_contacts, g.f, g.x);
  EXPECT_EQ(g.last_b.wall_contacts, 2);
  EXPECT_EQ(g.contact_mismatch, 0);
  const double weight = 2500 * 4.0 / 3 * kPi * std::pow(kRadius, 3) * 9.81;
  EXPECT_LE(g.f, force_tolerance<R>(weight));
  EXPECT_LE(g.x, sizeof(R) == 8 ? 1e-15 : 1e-9);
}

// A translating mesh: a sphere at rest on a floor that slides at u = (0.08, 0.03, 0) m/s behaves
// as a sphere launched at −u on the floor at rest, seen from the floor (Galilean invariance): the
// floor's velocity enters the contact through mesh_point_velocity and its position through
// x_b = x − u t. Compared in the floor's frame, x_moving − u t against x_still, and v_moving − u
// against v_still. Tolerance: the frames differ by the rounding of u t and of v − u (1e-17 m
// and 1e-17 m/s per step in double); 1e-12 m and 1e-10 m/s; float 1e-7 m and 1e-5 m/s (as (b)).
TYPED_TEST(MeshWallTest, TranslatingFloorIsGalilean) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const Vec3<double> u{0.08, 0.03, 0};
  Scene still = floor_scene(0.5, 0.5, 2e-6), moving = still;
  moving.meshes[0].motion = MeshSpec::Motion::Translation;
  moving.meshes[0].velocity = {u.x, u.y, u.z};
  // The sliding floor carries the sphere to +x: start it on the floor's −x side.
  const Vec3<double> x0{-3e-3, -1e-3, kRadius - 6e-7};
  Simulation<R, E> a(still), b(moving);
  a.add_particle(0, x0, -1.0 * u);
  b.add_particle(0, x0, {});
  a.setup();
  b.setup();
  double dx = 0, dv = 0;
  const int steps = 20000;
  for (int k = 1; k <= steps; ++k) {
    a.step();
    b.step();
    const Sample p = sample(a), q = sample(b);
    dx = std::max(dx, norm(q.x - (double(k) * 2e-6) * u - p.x));
    dv = std::max(dv, norm(q.v - u - p.v));
  }
  const Sample p = sample(a), q = sample(b);
  std::printf(
      "[measured] translating floor: sphere speed over the floor %.4g m/s, spin %.4g rad/s; max |dx| %.3g m, |dv| %.3g "
      "m/s\n",
      norm(p.v), norm(p.w), dx, dv);
  EXPECT_GT(norm(q.w), 0.5 * norm(p.v) / kRadius);  // the floor's friction made it roll
  EXPECT_EQ(q.wall_contacts, 1);
  EXPECT_LE(dx, sizeof(R) == 8 ? 1e-12 : 1e-7);
  EXPECT_LE(dv, sizeof(R) == 8 ? 1e-10 : 1e-5);
}

// Superquadrics touch mesh faces (superquadric_plane_touch against the triangle's plane, kept
// when the contact point lies in the triangle's face region). On a flat triangulated floor the
// face regions tile the plane exactly (shared edge planes, one tie rule), so a blocky particle
// thrown down tilted onto it (0.2 m/s), bouncing, rocking and sliding (friction 0.5) must follow the
// analytic plane's run to round-off. Measured: identical in double and float (on a level floor the
// triangle's plane seen from the particle rounds to the plane wall's, bit for bit); tolerances
// 1e-14 m (double) and 1e-7 m (float, as (b)).
TYPED_TEST(MeshWallTest, SuperquadricOnTriangulatedFloorMatchesPlane) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene plane = plane_scene(0.5, 0.5, 1e-6), mesh = floor_scene(0.5, 0.5, 1e-6);
  for (Scene* sc : {&plane, &mesh}) sc->species[0] = test::superquadric_species("block", 1.2e-3, 1.0e-3, 0.8e-3, 4);
  const double half = 0.2;  // half the tilt angle about (1, 2, 0) / |(1, 2, 0)|
  const Quat<double> q{std::cos(half), std::sin(half) / std::sqrt(5.0), 2 * std::sin(half) / std::sqrt(5.0), 0};
  const struct {
    const char* where;
    double x, y;
  } spots[] = {{"inside a triangle", 0.3 * kSide, 0.2 * kSide}, {"over a vertex", 0, 0}};
  for (const auto& sp : spots) {
    const Gap g = compare_runs<R, E, true>(plane, mesh, {sp.x, sp.y, 1.6e-3}, {0.02, 0, -0.2}, {}, 10000, q);
    std::printf(
        "[measured] superquadric dropped %s: %d touching steps, max |dF| %.3g N, |dx| %.3g m, |dw| %.3g rad/s\n",
        sp.where, g.steps_touching, g.f, g.x, g.w);
    EXPECT_GT(g.steps_touching, 500) << sp.where;  // bounces (845 steps in contact)
    EXPECT_EQ(g.contact_mismatch, 0) << sp.where;
    EXPECT_LE(g.x, sizeof(R) == 8 ? 1e-14 : 1e-7) << sp.where;
  }
}

// A roof: two faces sloping down at `slope` rad from a ridge along y at z = 0 (a convex edge),
// x in [−L, L], y in [−W, W]; and a four-sided pyramid with its apex at the origin (a convex
// vertex). Counter-clockwise seen from above.
Surface ridge_surface(double L, double W, double slope) {
  Surface s;
  const double h = -L * std::tan(slope);
  s.v = {{-L, -W, h}, {0, -W, 0}, {L, -W, h}, {-L, W, h}, {0, W, 0}, {L, W, h}};
  s.t = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  return s;
}
Surface apex_surface(double L, double slope) {
  Surface s;
  const double h = -L * std::sqrt(2.0) * std::tan(slope);
  s.v = {{0, 0, 0}, {L, L, h}, {-L, L, h}, {-L, -L, h}, {L, -L, h}};
  s.t = {{0, 2, 3}, {0, 3, 4}, {0, 4, 1}, {0, 1, 2}};
  return s;
}

Scene scene_on(const Surface& surface, const std::string& name, const SpeciesSpec& species) {
  Scene s = plane_scene(0.5, 0.5, 1e-6);
  s.planes.clear();
  s.species[0] = species;
  s.meshes.push_back(mesh_from_file(write_stl(surface, name + ".stl"), name));
  return s;
}

// (g) A superquadric meets a convex edge and a convex vertex (kernels/geometry/mesh_superquadric.hpp). A
// sphere-shaped superquadric (a = b = c = r, n = 2) must move exactly as a sphere of radius r:
// set on the ridge or the apex with a sideways push (1e-7 m overlap, its normal inside the
// feature's normal cone), it bounces on the edge or vertex, rolls off onto a face and slides down,
// so edge, vertex and face regions and the hand-over between them are all crossed. The sphere's
// contact is exact geometry (mesh_contact.hpp); the superquadric's is Newton's solve of the
// closest point, converged to 1e-12 of its size. Before edges and vertices were modelled the
// superquadric fell through the ridge (no face holds a contact there). Measured: 4e-18 m in double
// (after the superquadric's plane contact point was put on the wall surface, as the sphere's is;
// it had been an overlap inside the wall, 5e-10 m here), 1.6e-8 m in float. Tolerance: 1e-15 m in
// double, 1e-7 m in float (as (b)).
TYPED_TEST(MeshWallTest, SphericalSuperquadricOnConvexEdgeAndVertexMovesAsSphere) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double slope = 20 * kPi / 180;
  const SpeciesSpec ball = test::sphere_species("ball", kRadius);
  const SpeciesSpec sq_ball = test::superquadric_species("sq_ball", kRadius, kRadius, kRadius, 2);
  const Surface ridge = ridge_surface(8 * kRadius, 8 * kRadius, slope), apex = apex_surface(8 * kRadius, slope);
  const struct {
    const char* where;
    const Surface* surface;
    Vec3<double> dir, v0;  // from the feature to the centre; initial velocity
  } cases[] = {
      {"ridge", &ridge, {0.3, 0.0, std::sqrt(1 - 0.09)}, {0.05, 0.01, 0}},
      {"apex", &apex, {0.1, 0.15, std::sqrt(1 - 0.0325)}, {0.03, 0.02, 0}},
  };
  for (const auto& c : cases) {
    const Scene a = scene_on(*c.surface, std::string(c.where) + "_sphere", ball);
    const Scene b = scene_on(*c.surface, std::string(c.where) + "_sq", sq_ball);
    const Vec3<double> x0 = (kRadius - 1e-7) * c.dir;
    const Gap g = compare_runs<R, E, true>(a, b, x0, c.v0, {}, 10000);
    std::printf(
        "[measured] sphere-shaped superquadric on the %s: %d touching steps (%d differing), max |dx| %.3g m, |dv| %.3g "
        "m/s, |dF| %.3g N; travelled %.3g m, dropped %.3g m\n",
        c.where, g.steps_touching, g.contact_mismatch, g.x, g.v, g.f, norm(g.last_a.x - x0), x0.z - g.last_a.x.z);
    EXPECT_GT(g.steps_touching, 500) << c.where;  // it bounces (restitution 0.5) and slides
    // In float the two expressions of a lift-off can round to opposite sides of zero for a step.
    EXPECT_LE(g.contact_mismatch, sizeof(R) == 8 ? 0 : 2) << c.where;
    EXPECT_GT(x0.z - g.last_a.x.z, 0.05 * kRadius) << c.where;  // it left the feature and went down a face
    EXPECT_LE(g.x, sizeof(R) == 8 ? 1e-15 : 1e-7) << c.where;
  }
}

// (h) An oblate spheroid (semi-axes 2r, 2r, r/2) lying flat on the ridge, across it, is held by
// the edge alone: the edge's depth in it is the gap below its lowest point (the cross-section's
// curvature radius there, a^2 / c = 8 r, exceeds the overlap), with the same R* as on a plane, so
// set down touching by 1e-7 m it must bounce and settle exactly as on the plane z = 0. Tolerance:
// 1e-13 m in double (measured 0), 1e-7 m in float (as (b)).
TYPED_TEST(MeshWallTest, OblateLyingOnARidgeRestsAsOnAPlane) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const SpeciesSpec disc = test::superquadric_species("disc", 2 * kRadius, 2 * kRadius, 0.5 * kRadius, 2);
  Scene plane = plane_scene(0.5, 0.5, 1e-6);
  plane.species[0] = disc;
  const Scene ridge = scene_on(ridge_surface(8 * kRadius, 8 * kRadius, 20 * kPi / 180), "disc_ridge", disc);
  const Gap g = compare_runs<R, E, true>(plane, ridge, {0, 0, 0.5 * kRadius - 1e-7}, {}, {}, 10000);
  const double weight = 2500 * 4.0 / 3 * kPi * 2 * 2 * 0.5 * std::pow(kRadius, 3) * 9.81;
  std::printf("[measured] oblate on the ridge vs the plane: max |dx| %.3g m, |dF| %.3g N (weight %.3g N), final z %.9g m\n",
              g.x, g.f, weight, g.last_b.x.z);
  EXPECT_EQ(g.steps_touching, 10000);
  EXPECT_EQ(g.contact_mismatch, 0);
  EXPECT_LE(g.x, sizeof(R) == 8 ? 1e-13 : 1e-7);
}

// A checkpoint taken while a sphere rolls on the mesh keeps the mesh's spring (a wall slot after
// the plane's, partner −1 − slot) and the resumed run continues bit for bit: the run with a plane
// and a mesh holds two wall slots, both written and read back.
TYPED_TEST(MeshWallTest, CheckpointKeepsTheMeshSpring) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  Scene s = floor_scene(0.5, 0.5, 2e-6);
  PlaneSpec wall;  // a side wall the sphere never reaches: slot 0; the mesh is slot 1
  wall.name = "side";
  wall.point = {-0.05, 0, 0};
  wall.normal = {1, 0, 0};
  wall.material = "glass";
  s.planes.push_back(wall);
  Simulation<R, E> a(s);
  a.add_particle(0, {0, 0, kRadius - 6e-7}, {0.1, 0.037, 0});
  a.setup();
  a.advance(3000);
  const RunState st = a.state();
  bool has_spring = false;
  for (std::size_t k = 0; k < st.history.owner_id.size(); ++k)
    has_spring = has_spring || st.history.partner_id[k] == -2;
  EXPECT_TRUE(has_spring) << "no stored spring for the mesh's wall slot";
  const std::string path = (test_dir() / "resume.h5").string();
  io::write_checkpoint(path, st);
  Simulation<R, E> b(s);
  b.restore(io::read_checkpoint(path));
  a.advance(2000);
  b.advance(2000);
  const Sample p = sample(a), q = sample(b);
  EXPECT_EQ(norm(p.x - q.x), 0.0);
  EXPECT_EQ(norm(p.v - q.v), 0.0);
  EXPECT_EQ(norm(p.w - q.w), 0.0);
}

}  // namespace
}  // namespace tumbler
