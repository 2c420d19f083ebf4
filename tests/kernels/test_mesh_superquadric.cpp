// Depth of a point or a line inside a superquadric (kernels/geometry/mesh_superquadric.hpp), the contact of
// a mesh's convex edge or vertex with a superquadric, run inside parallel_for on every backend and
// precision, against geometry whose answer is known in closed form:
//  * a sphere-shaped superquadric (a = b = c = 1, n = 2): a point or a line at distance D from the
//    centre is at depth 1 − D, with the normal along the perpendicular from the centre; beyond
//    D = 1 there is no contact;
//  * any shape, near its surface: the point p = s − δ n below a surface point s with outward
//    normal n, and the line through p along a tangent direction, are at depth δ with normal n,
//    for δ below the surface's smallest curvature radius at s (the closest surface point of p is s);
//    ellipsoids, spheroids and box-like shapes up to n = 8, in random directions.
// Tolerances on the depth, relative to the size: double 1e-14 (measured 4.4e-16: the Newton solve
// stops at residuals of 1e-12 of the size, and the depth h(n) − n·p is second order in the
// normal's error); float 2e-6 (measured 5.5e-7: h(n) − n·p cancels two lengths of order 1 rounded
// to 6e-8). On the normal: double 1e-10 (measured 3.5e-12), float 5e-5 (measured 1e-5).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "backends.hpp"
#include "kernels/geometry/mesh_superquadric.hpp"

namespace tumbler {
namespace {

template <class C>
class MeshSuperquadricTest : public ::testing::Test {};
TYPED_TEST_SUITE(MeshSuperquadricTest, test::AllConfigs);

struct Case {
  SuperquadricShape<double> shape;
  Vec3<double> p, e;
  bool line = false;
  double depth = -1;  // expected; <= 0: no contact
  Vec3<double> normal;  // expected body outward normal when depth > 0
};

struct Result {
  double depth = -1;
  Vec3<double> d;
  int iterations = 0;
  bool converged = false;
};

// Every case solved on the backend in one parallel_for.
template <class Exec, class R>
std::vector<Result> solve(const std::vector<Case>& cases) {
  using Mem = typename Exec::memory_space;
  const int n = int(cases.size());
  Kokkos::View<R* [11], Mem> in("in", n);
  Kokkos::View<R* [5], Mem> out("out", n);
  auto hin = Kokkos::create_mirror_view(in);
  for (int i = 0; i < n; ++i) {
    const Case& c = cases[i];
    const double v[11] = {c.shape.a, c.shape.b, c.shape.c, c.shape.n1, c.shape.n2, c.p.x, c.p.y, c.p.z,
                          c.e.x, c.e.y, c.e.z};
    for (int k = 0; k < 11; ++k) hin(i, k) = R(v[k]);
  }
  Kokkos::deep_copy(in, hin);
  Kokkos::View<int*, Mem> is_line("is_line", n);
  auto hl = Kokkos::create_mirror_view(is_line);
  for (int i = 0; i < n; ++i) hl(i) = cases[i].line ? 1 : 0;
  Kokkos::deep_copy(is_line, hl);
  Kokkos::parallel_for(
      "feature_depth", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> sh{in(i, 0), in(i, 1), in(i, 2), in(i, 3), in(i, 4)};
        const Vec3<R> p{in(i, 5), in(i, 6), in(i, 7)}, e{in(i, 8), in(i, 9), in(i, 10)};
        const SqFeatureDepth<R> fd = superquadric_feature_depth(sh, p, e, is_line(i) != 0);
        out(i, 0) = fd.depth;
        out(i, 1) = fd.d.x;
        out(i, 2) = fd.d.y;
        out(i, 3) = fd.d.z;
        out(i, 4) = R(fd.iterations) + (fd.converged ? R(0.5) : R(0));
      });
  auto hout = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  std::vector<Result> r(n);
  for (int i = 0; i < n; ++i) {
    r[i].depth = hout(i, 0);
    r[i].d = {hout(i, 1), hout(i, 2), hout(i, 3)};
    r[i].iterations = int(hout(i, 4));
    r[i].converged = hout(i, 4) - std::floor(hout(i, 4)) > 0.25;
  }
  return r;
}

Vec3<double> random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Vec3<double> v{g(rng), g(rng), g(rng)};
  return v / norm(v);
}

template <class R>
double tolerance() {
  return sizeof(R) == 8 ? 1e-14 : 2e-6;
}
template <class R>
double normal_tolerance() {
  return sizeof(R) == 8 ? 1e-10 : 5e-5;
}

// (a) Sphere-shaped superquadric: points and lines at distance D, inside and outside.
TYPED_TEST(MeshSuperquadricTest, SphereShapeGivesOneMinusDistance) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> inside(0.3, 0.999), outside(1.001, 1.5);
  const SuperquadricShape<double> ball{1, 1, 1, 2, 2};
  std::vector<Case> cases;
  for (int k = 0; k < 200; ++k) {
    const bool in = k % 4 != 3;
    const double D = in ? inside(rng) : outside(rng);
    const Vec3<double> n = random_unit(rng);
    Case c;
    c.shape = ball;
    c.line = k % 2 == 1;
    if (c.line) {
      Vec3<double> e = random_unit(rng);
      e = e - dot(e, n) * n;  // perpendicular to n: the line's nearest point is D n
      e = e / norm(e);
      std::uniform_real_distribution<double> shift(-2, 2);
      c.p = D * n - shift(rng) * e;  // the line given by some other point of it
      c.e = 0.7 * e;
    } else {
      c.p = D * n;
    }
    c.depth = in ? 1 - D : -1;
    c.normal = n;
    cases.push_back(c);
  }
  const std::vector<Result> r = solve<E, R>(cases);
  double worst = 0, worst_n = 0;
  int worst_iter = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    if (c.depth <= 0) {
      EXPECT_LE(r[i].depth, 0) << "case " << i << " (outside) reported a contact";
      continue;
    }
    ASSERT_GT(r[i].depth, 0) << "case " << i;
    worst = std::max(worst, std::abs(r[i].depth - c.depth));
    worst_n = std::max(worst_n, norm(r[i].d - c.normal));
    worst_iter = std::max(worst_iter, r[i].iterations);
    EXPECT_TRUE(r[i].converged) << "case " << i;
  }
  std::printf("[measured] sphere shape: max |depth error| %.3g, max |normal error| %.3g, at most %d Newton steps\n",
              worst, worst_n, worst_iter);
  EXPECT_LE(worst, tolerance<R>());
  EXPECT_LE(worst_n, normal_tolerance<R>());
}

// (b) Any shape: a point δ below a surface point s (along the normal) and the tangent line through
// it are at depth δ with normal n(s).
TYPED_TEST(MeshSuperquadricTest, NearSurfaceFeatureIsAtItsDepthAlongTheNormal) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const SuperquadricShape<double> shapes[] = {
      {1, 2, 0.5, 2, 2},      // ellipsoid
      {0.5, 1, 0.5, 2, 2},    // prolate spheroid
      {1, 1, 0.25, 2, 2},     // oblate spheroid
      {1, 0.8, 0.6, 4, 4},    // rounded box
      {1, 1, 1, 8, 8},        // cube-like
      {0.7, 1.2, 0.9, 3, 6},  // mixed blockiness
  };
  std::mt19937_64 rng(11);
  std::vector<Case> cases;
  for (const auto& sh : shapes) {
    const double size = bounding_radius(sh);
    for (int k = 0; k < 60; ++k) {
      const Vec3<double> s = surface_point_along(sh, random_unit(rng));
      const Vec3<double> g = gradient(sh, s);
      const Vec3<double> n = g / norm(g);
      const PrincipalCurvatures<double> kc = principal_curvatures(sh, s);
      const double delta = std::min(1e-2 * size, 0.2 / kc.k1);
      Case c;
      c.shape = sh;
      c.p = s - delta * n;
      c.depth = delta;
      c.normal = n;
      c.line = k % 2 == 1;
      if (c.line) {
        Vec3<double> e = random_unit(rng);
        e = e - dot(e, n) * n;
        c.e = e / norm(e);
      }
      cases.push_back(c);
    }
  }
  const std::vector<Result> r = solve<E, R>(cases);
  double worst = 0, worst_n = 0;
  int worst_iter = 0, unconverged = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const double size = bounding_radius(c.shape);
    ASSERT_GT(r[i].depth, 0) << "case " << i;
    worst = std::max(worst, std::abs(r[i].depth - c.depth) / size);
    if (std::abs(r[i].depth - c.depth) / size > tolerance<R>() || !r[i].converged)
      std::printf("  case %zu shape (%g %g %g %g %g) line %d: depth %.9g expected %.9g, %d steps%s\n", i, c.shape.a,
                  c.shape.b, c.shape.c, c.shape.n1, c.shape.n2, int(c.line), r[i].depth, c.depth, r[i].iterations,
                  r[i].converged ? "" : " (unconverged)");
    worst_n = std::max(worst_n, norm(r[i].d - c.normal));
    worst_iter = std::max(worst_iter, r[i].iterations);
    unconverged += !r[i].converged;
  }
  std::printf(
      "[measured] near-surface features: max |depth error| / size %.3g, max |normal error| %.3g, at most %d Newton "
      "steps, %d of %zu unconverged\n",
      worst, worst_n, worst_iter, unconverged, cases.size());
  EXPECT_LE(worst, tolerance<R>());
  EXPECT_LE(worst_n, normal_tolerance<R>());
  EXPECT_EQ(unconverged, 0);
}

}  // namespace
}  // namespace tumbler
