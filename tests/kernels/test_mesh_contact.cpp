// Sphere–triangle-mesh contact (kernels/geometry/mesh_contact.hpp, packed by kernels/geometry/mesh_topology.hpp),
// run inside parallel_for on every backend and precision, against analytic geometry:
//  * an open floor of many triangles: the nearest point of a rectangle is the clamped centre, so
//    the overlap is r − |c − clamp(c)| and the normal (c − clamp(c)) / |…|; above the floor that is
//    the plane's r − z and +z. Exactly one contact must be accepted everywhere, over face
//    centres, edges, vertices (exact ties there) and beyond the open boundary;
//  * a cube (a convex body): the same clamping gives the exact sphere–face, sphere–segment and
//    sphere–point results near its faces, edges and corners;
//  * inside a triangulated cylinder (concave edges): only face contacts, and the summed contact
//    vector Σ overlap · normal (a linear spring's force) is continuous across an edge.
// Tolerances: double 1e-12 on lengths (coordinates of order 1, a few dozen roundings of 1e-16);
// float 2e-6 on lengths (about 30 roundings of 6e-8). A normal d/|d| carries the position error
// divided by the distance |d|, so its tolerance is 4 × the length tolerance / |d|.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "backends.hpp"
#include "kernels/geometry/mesh_contact.hpp"
#include "kernels/geometry/mesh_topology.hpp"

namespace tumbler {
namespace {

using V = Vec3<double>;
const double kPi = 3.141592653589793238462643383279502884;

struct Mesh {
  std::vector<V> vertices;
  std::vector<std::array<int, 3>> triangles;
};

// n x n unit squares in z = 0, diagonals alternating so that vertices have 4 or 8 triangles.
Mesh floor_mesh(int n) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.push_back({double(i), double(j), 0});
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) {
        m.triangles.push_back({a, b, c});
        m.triangles.push_back({a, c, d});
      } else {
        m.triangles.push_back({a, b, d});
        m.triangles.push_back({b, c, d});
      }
    }
  return m;
}

// Unit cube, corner index x + 2y + 4z, two triangles per face, outward.
Mesh cube_mesh() {
  Mesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back({double(k & 1), double(k >> 1 & 1), double(k >> 2 & 1)});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Closed cylinder about z (radius 1 at the vertices, length len, n sides) seen from inside:
// normals towards the axis, so every bend is concave.
Mesh drum_mesh(int n, double len) {
  Mesh m;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < n; ++i) m.vertices.push_back({std::cos(2 * kPi * i / n), std::sin(2 * kPi * i / n), k * len});
  m.vertices.push_back({0, 0, 0});
  m.vertices.push_back({0, 0, len});
  for (int i = 0; i < n; ++i) {
    const int a = i, b = (i + 1) % n, c = n + (i + 1) % n, d = n + i;
    m.triangles.push_back({a, c, b});
    m.triangles.push_back({a, d, c});
    m.triangles.push_back({2 * n, a, b});
    m.triangles.push_back({2 * n + 1, c, d});
  }
  return m;
}

template <class Exec, class R>
struct DeviceMesh {
  using memory_space = typename Exec::memory_space;
  Kokkos::View<MeshTriangle<R>*, memory_space> triangles;
  MeshVertexEdges<R, memory_space> vertex_edges;
};

template <class Exec, class R>
DeviceMesh<Exec, R> upload(const Mesh& m, double flat_angle = kDefaultFlatAngle) {
  const PackedMesh<R> p =
      pack_mesh_triangles<R>(m.vertices, m.triangles, mesh_edges(m.vertices, m.triangles, flat_angle));
  using Mem = typename Exec::memory_space;
  DeviceMesh<Exec, R> d;
  d.triangles = Kokkos::View<MeshTriangle<R>*, Mem>("mesh_triangles", p.triangles.size());
  auto ht = Kokkos::create_mirror_view(d.triangles);
  for (std::size_t i = 0; i < p.triangles.size(); ++i) ht(i) = p.triangles[i];
  Kokkos::deep_copy(d.triangles, ht);
  Kokkos::View<int*, Mem> off("vertex_offsets", p.vertex_offsets.size());
  Kokkos::View<R* [3], Mem> vec("vertex_edge_vectors", p.vertex_edge_vectors.size());
  auto ho = Kokkos::create_mirror_view(off);
  auto hv = Kokkos::create_mirror_view(vec);
  for (std::size_t i = 0; i < p.vertex_offsets.size(); ++i) ho(i) = p.vertex_offsets[i];
  for (std::size_t i = 0; i < p.vertex_edge_vectors.size(); ++i) store3(hv, int(i), p.vertex_edge_vectors[i]);
  Kokkos::deep_copy(off, ho);
  Kokkos::deep_copy(vec, hv);
  d.vertex_edges.offsets = off;
  d.vertex_edges.vectors = vec;
  return d;
}

// What a sphere at each centre gets from the whole mesh.
struct Result {
  int count = 0;       // accepted contacts
  int non_face = 0;    // of those, on an edge or a vertex
  V sum;               // Σ overlap · normal
  double overlap = 0;  // the last accepted contact
  V normal;
};

// Every triangle against every centre (the kernel of the tests below; a free function because
// nvcc accepts no device lambda inside a test body).
template <class Exec, class R>
void mesh_contacts(const DeviceMesh<Exec, R>& mesh, const Kokkos::View<R* [3], typename Exec::memory_space>& centres,
                   R radius, const Kokkos::View<R* [9], typename Exec::memory_space>& out) {
  const auto tris = mesh.triangles;
  const auto ve = mesh.vertex_edges;
  Kokkos::parallel_for(
      "mesh_contacts", Kokkos::RangePolicy<Exec>(0, int(centres.extent(0))), KOKKOS_LAMBDA(int i) {
        const Vec3<R> c = load3<R>(centres, i);
        int count = 0, non_face = 0;
        Vec3<R> sum, normal;
        R overlap = 0;
        for (int t = 0; t < int(tris.extent(0)); ++t) {
          const MeshContact<R> m = mesh_triangle_contact(tris(t), ve, c, radius);
          if (!(m.overlap > R(0))) continue;
          ++count;
          non_face += m.feature != TriangleFeature::face;
          sum += m.overlap * m.normal;
          overlap = m.overlap;
          normal = m.normal;
        }
        out(i, 0) = R(count), out(i, 1) = R(non_face), out(i, 2) = sum.x, out(i, 3) = sum.y, out(i, 4) = sum.z;
        out(i, 5) = overlap, out(i, 6) = normal.x, out(i, 7) = normal.y, out(i, 8) = normal.z;
      });
}

template <class Exec, class R>
std::vector<Result> run(const DeviceMesh<Exec, R>& mesh, const std::vector<V>& centres, double radius) {
  using Mem = typename Exec::memory_space;
  Kokkos::View<R* [3], Mem> c("centres", centres.size());
  Kokkos::View<R* [9], Mem> out("out", centres.size());
  auto hc = Kokkos::create_mirror_view(c);
  for (std::size_t i = 0; i < centres.size(); ++i) store3(hc, int(i), Vec3<R>(centres[i]));
  Kokkos::deep_copy(c, hc);
  mesh_contacts<Exec, R>(mesh, c, R(radius), out);
  auto ho = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  std::vector<Result> r(centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i) {
    r[i].count = int(ho(i, 0)), r[i].non_face = int(ho(i, 1));
    r[i].sum = {double(ho(i, 2)), double(ho(i, 3)), double(ho(i, 4))};
    r[i].overlap = double(ho(i, 5));
    r[i].normal = {double(ho(i, 6)), double(ho(i, 7)), double(ho(i, 8))};
  }
  return r;
}

template <class R>
double length_tol() {
  return sizeof(R) == 8 ? 1e-12 : 2e-6;
}

V clamp_box(const V& c, const V& lo, const V& hi) {
  return {std::fmin(std::fmax(c.x, lo.x), hi.x), std::fmin(std::fmax(c.y, lo.y), hi.y),
          std::fmin(std::fmax(c.z, lo.z), hi.z)};
}

// Checks each centre against the nearest point of the box [lo, hi] (the floor: hi.z = lo.z):
// one contact with the analytic overlap and normal where the sphere reaches the box, none
// elsewhere. Centres as near the reach as the tolerance are skipped (either answer is right).
template <class R>
void expect_box_contacts(const std::vector<V>& centres, const std::vector<Result>& got, double r, const V& lo,
                         const V& hi) {
  const double tol = length_tol<R>();
  int touching = 0, failures = 0;
  for (std::size_t i = 0; i < centres.size() && failures < 10; ++i) {
    const V d = centres[i] - clamp_box(centres[i], lo, hi);
    const double dist = norm(d);
    if (std::fabs(dist - r) < 10 * tol) continue;
    const int expected = dist < r ? 1 : 0;
    touching += expected;
    const V& c = centres[i];
    const Result& g = got[i];
    if (g.count != expected) {
      ADD_FAILURE() << "centre (" << c.x << ", " << c.y << ", " << c.z << "): " << g.count << " contacts, expected "
                    << expected << " (distance " << dist << ")";
      ++failures;
      continue;
    }
    if (!expected) continue;
    EXPECT_NEAR(g.overlap, r - dist, tol) << "centre (" << c.x << ", " << c.y << ", " << c.z << ")";
    if (dist > 1e-3 * r) {
      const double tn = 4 * tol / dist;
      EXPECT_NEAR(g.normal.x, d.x / dist, tn);
      EXPECT_NEAR(g.normal.y, d.y / dist, tn);
      EXPECT_NEAR(g.normal.z, d.z / dist, tn);
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(touching, int(centres.size() / 4));  // the sweep did test contacts
}

template <class T>
class MeshContactTest : public ::testing::Test {};
TYPED_TEST_SUITE(MeshContactTest, test::AllConfigs);

TYPED_TEST(MeshContactTest, FloorGivesOneContactEverywhere) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const int n = 4;
  const auto mesh = upload<Exec, R>(floor_mesh(n));
  const double r = 0.3;
  // A lattice of step 1/8: face centres, edge points, vertices (where every edge plane through the
  // vertex ties exactly) and beyond the open boundary, at two heights; then random centres.
  std::vector<V> c;
  for (double z : {0.1, 0.29})
    for (int j = -4; j <= 8 * n + 4; ++j)
      for (int i = -4; i <= 8 * n + 4; ++i) c.push_back({i / 8.0, j / 8.0, z});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uxy(-0.5, n + 0.5), uz(1e-3, r);
  for (int k = 0; k < 4000; ++k) c.push_back({uxy(rng), uxy(rng), uz(rng)});
  const std::vector<Result> got = run<Exec, R>(mesh, c, r);
  expect_box_contacts<R>(c, got, r, {0, 0, 0}, {double(n), double(n), 0});
  // Above the floor proper the contact is the plane's, on a face.
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i].x > 0 && c[i].x < n && c[i].y > 0 && c[i].y < n) {
      ASSERT_EQ(got[i].non_face, 0) << c[i].x << " " << c[i].y;
      EXPECT_NEAR(got[i].overlap, r - c[i].z, length_tol<R>());
      EXPECT_EQ(got[i].normal.z, 1.0);
    }
}

TYPED_TEST(MeshContactTest, CubeEdgesAndCornersMatchSegmentAndPoint) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const auto mesh = upload<Exec, R>(cube_mesh());
  const double r = 0.2;
  std::vector<V> c;
  // Around the edge x = z = 1 (along y): the centre circles the edge at distance 0.15 from just
  // over the top face to just beside the side face; the edge's cone is 0 < phi < pi/2.
  for (int k = 0; k <= 200; ++k) {
    const double phi = -0.4 + (kPi / 2 + 0.8) * k / 200;
    c.push_back({1 + 0.15 * std::cos(phi), 0.37, 1 + 0.15 * std::sin(phi)});
  }
  // Around the corner (1, 1, 1): directions over the octant and a little beyond.
  for (int a = 0; a <= 20; ++a)
    for (int b = 0; b <= 20; ++b) {
      const double th = -0.2 + (kPi / 2 + 0.4) * a / 20, ph = -0.2 + (kPi / 2 + 0.4) * b / 20;
      c.push_back(V{1, 1, 1} + 0.12 * V{std::cos(th) * std::cos(ph), std::sin(th) * std::cos(ph), std::sin(ph)});
    }
  // Anywhere outside within reach.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-r, 1 + r);
  while (c.size() < 6000) {
    const V p{u(rng), u(rng), u(rng)};
    const V q = clamp_box(p, {0, 0, 0}, {1, 1, 1});
    if (norm(p - q) > 1e-3) c.push_back(p);
  }
  const std::vector<Result> got = run<Exec, R>(mesh, c, r);
  expect_box_contacts<R>(c, got, r, {0, 0, 0}, {1, 1, 1});
  // The edge sweep: the segment's distance 0.15 inside the cone, reported by the edge.
  for (int k = 0; k <= 200; ++k) {
    const double phi = -0.4 + (kPi / 2 + 0.8) * k / 200;
    if (phi > 0.01 && phi < kPi / 2 - 0.01) {
      EXPECT_EQ(got[k].non_face, 1);
      EXPECT_NEAR(got[k].overlap, r - 0.15, length_tol<R>());
    }
  }
}

TYPED_TEST(MeshContactTest, InsideACylinderOnlyFacesPushAndTheForceIsContinuous) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const int n = 24;
  const double len = 4, r = 0.1;
  const auto mesh = upload<Exec, R>(drum_mesh(n, len));
  // The centre moves at a fixed distance rho from the axis, halfway along, from the middle of
  // face 0 past the edge at angle 2 pi / n to the middle of face 1. rho is chosen so that the
  // overlap at the edge is 0.01 (10 % of r): there both faces push, and a face region that
  // stopped at its edge would drop a contact of overlap 0.008 (the extension across concave
  // edges carries it on until its overlap reaches zero).
  const double half = kPi / n, apothem = std::cos(half);
  const double rho = (apothem - r + 0.01) / std::cos(half);
  const int steps = 2000;
  std::vector<V> c;
  for (int k = 0; k <= steps; ++k) {
    const double phi = half + 2 * half * k / steps;  // face 0's middle at angle pi/n
    c.push_back({rho * std::cos(phi), rho * std::sin(phi), len / 2});
  }
  const std::vector<Result> got = run<Exec, R>(mesh, c, r);
  const double step = rho * 2 * half / steps;
  double worst = 0;
  int both = 0;
  for (int k = 0; k <= steps; ++k) {
    ASSERT_GE(got[k].count, 1) << k;
    EXPECT_EQ(got[k].non_face, 0) << k;
    both += got[k].count == 2;
    if (k > 0) worst = std::max(worst, norm(got[k].sum - got[k - 1].sum));
  }
  EXPECT_GT(both, steps / 10);  // the sweep did cross the region where both faces push
  // Each face's overlap changes by at most the step, its normal is fixed, and contacts come and
  // go at zero overlap: two contacts move the sum by at most 2 steps (plus round-off).
  EXPECT_LT(worst, 2 * step + 10 * length_tol<R>());
  // At the face middles: the face's plane alone, overlap r - (apothem - rho).
  EXPECT_EQ(got[0].count, 1);
  EXPECT_NEAR(got[0].overlap, r - (apothem - rho), length_tol<R>());
  EXPECT_NEAR(got[steps].overlap, r - (apothem - rho), length_tol<R>());
}

TYPED_TEST(MeshContactTest, TiltedFloorGivesOneContact) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // The floor turned by 0.7 rad about (1, 2, 2)/3 and moved: no plane is axis-aligned, nothing
  // ties exactly. Random centres within reach, in the floor's own frame for the reference.
  Mesh m = floor_mesh(4);
  const V u = V{1, 2, 2} / 3.0;
  const double ca = std::cos(0.7), sa = std::sin(0.7);
  auto turn = [&](const V& p) { return ca * p + sa * cross(u, p) + (1 - ca) * dot(u, p) * u + V{0.3, -0.2, 0.5}; };
  for (V& v : m.vertices) v = turn(v);
  const auto mesh = upload<Exec, R>(m);
  const double r = 0.3;
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uxy(-0.5, 4.5), uz(1e-3, r);
  std::vector<V> local, world;
  for (int k = 0; k < 4000; ++k) {
    local.push_back({uxy(rng), uxy(rng), uz(rng)});
    world.push_back(turn(local.back()));
  }
  const std::vector<Result> got = run<Exec, R>(mesh, world, r);
  int failures = 0;
  for (std::size_t i = 0; i < local.size() && failures < 10; ++i) {
    const double dist = norm(local[i] - clamp_box(local[i], {0, 0, 0}, {4, 4, 0}));
    if (std::fabs(dist - r) < 1e-4) continue;
    if (got[i].count != (dist < r ? 1 : 0)) ++failures;
    // The float floor is rounded off its plane by about 6e-8 per coordinate of size 5.
    if (dist < r) {
      EXPECT_NEAR(got[i].overlap, r - dist, sizeof(R) == 8 ? 1e-12 : 4e-6);
    }
  }
  EXPECT_EQ(failures, 0);
}

TEST(MeshContactHost, ClosestPointMatchesBruteForce) {
  // Against the minimum over the plane projection (when inside) and the three segments, in long
  // double; the feature must agree wherever the centre is not within 1e-9 of a region boundary.
  using LD = long double;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int k = 0; k < 20000; ++k) {
    const V a{u(rng), u(rng), u(rng)}, b{u(rng), u(rng), u(rng)}, c{u(rng), u(rng), u(rng)}, p{u(rng), u(rng), u(rng)};
    if (norm(cross(b - a, c - a)) < 1e-2) continue;
    const ClosestOnTriangle<double> got = closest_point_on_triangle(p, a, b, c);
    const Vec3<LD> A(a), B(b), C(c), P(p);
    const Vec3<LD> corners[3] = {A, B, C};
    LD best = 1e30L;
    for (int e = 0; e < 3; ++e) {
      const Vec3<LD> s = corners[e], t = corners[(e + 1) % 3];
      LD w = dot(P - s, t - s) / dot(t - s, t - s);
      w = w < 0 ? 0 : (w > 1 ? 1 : w);
      best = std::min(best, norm(P - (s + w * (t - s))));
    }
    const Vec3<LD> n = normalized(cross(B - A, C - A));
    const Vec3<LD> q = P - dot(P - A, n) * n;
    const LD l0 = dot(cross(B - A, q - A), n), l1 = dot(cross(C - B, q - B), n), l2 = dot(cross(A - C, q - C), n);
    if (l0 >= 0 && l1 >= 0 && l2 >= 0) best = std::min(best, std::fabs(dot(P - A, n)));
    EXPECT_NEAR(norm(got.point - p), double(best), 1e-12);
    if (got.feature == TriangleFeature::face) {
      EXPECT_TRUE(l0 > -1e-9 && l1 > -1e-9 && l2 > -1e-9);
    }
  }
}

TEST(MeshContactHost, PointVelocityIsTranslationPlusRotation) {
  // omega = 2 rad/s about z through (1, 0, 0); the point (1, 3, 5) is 3 m off the axis along y:
  // rotation gives 2 x 3 = 6 m/s along -x; plus the translation (0.5, 0, 1).
  const V v = mesh_point_velocity(V{0.5, 0, 1}, V{0, 0, 2}, V{1, 0, 0}, V{1, 3, 5});
  EXPECT_DOUBLE_EQ(v.x, 0.5 - 6);
  EXPECT_DOUBLE_EQ(v.y, 0.0);
  EXPECT_DOUBLE_EQ(v.z, 1.0);
}

}  // namespace
}  // namespace tumbler
