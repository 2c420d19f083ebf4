// Stability envelope of the contact geometry (docs/stability.md): superquadric pairs from
// blockiness 2 to 10 meeting face to face (nearly parallel, nearly flat faces: a nearly degenerate
// Newton problem) and edge to face, aspect ratios from 1:10 needles to 10:1 discs (the thesis's
// oblate 6:6:1.5 mm included), particles exactly touching and with coincident centres.
//
// Reference for every superquadric pair: an exact construction in long double (as in
// tests/kernels/test_superquadric_contact.cpp, written again here so that this file stands on its
// own): pick the contact normal nu (A to B) and the scale t < 1; the midway point is
// x = c_A + t p_A(nu) (p the closed-form support point, no iteration) and B's centre is put where B
// scaled by t touches x with normal -nu. Then (t, x) solve the midway conditions, which have one
// solution for convex bodies, whatever the solver does. The surface points along the normal come
// from bisection on the gauge. Same numbers on Serial and OpenMP.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

using LD = long double;

template <class C>
class StabilityContact : public ::testing::Test {};
TYPED_TEST_SUITE(StabilityContact, test::AllConfigs);

template <class R, class S>
SuperquadricShape<R> cast_shape(const SuperquadricShape<S>& s) {
  return {R(s.a), R(s.b), R(s.c), R(s.n1), R(s.n2)};
}
template <class R, class S>
Quat<R> cast_quat(const Quat<S>& q) {
  return {R(q.w), R(q.x), R(q.y), R(q.z)};
}
double min_axis(const SuperquadricShape<double>& s) { return std::min(s.a, std::min(s.b, s.c)); }
double angle(const Vec3<double>& a, const Vec3<double>& b) { return std::atan2(norm(cross(a, b)), dot(a, b)); }

struct Pair {
  SuperquadricShape<double> sa, sb;
  Vec3<double> xa, xb;
  Quat<double> qa, qb;
  double overlap = 0;       // reference overlap along the midway normal
  Vec3<double> normal{};    // reference normal, B to A
  std::string label;
};

// Distance from x along the unit direction dir to the surface of (s, q, c), x inside: bisection on
// the gauge, which increases monotonically along dir when dir points outward at x.
LD distance_out(const SuperquadricShape<LD>& s, const Quat<LD>& q, const Vec3<LD>& c, const Vec3<LD>& x,
                const Vec3<LD>& dir) {
  auto g = [&](LD d) { return gauge(s, rotate_inv(q, x + d * dir - c)); };
  LD lo = 0, hi = 4 * bounding_radius(s);
  for (int k = 0; k < 200; ++k) {
    const LD m = 0.5L * (lo + hi);
    (g(m) > 1 ? hi : lo) = m;
  }
  return 0.5L * (lo + hi);
}

// The exact construction above. nu: world unit normal from A to B; fraction: target overlap as a
// fraction of the smaller semi-axis.
Pair construct(const SuperquadricShape<double>& sa, const Quat<double>& qa, const SuperquadricShape<double>& sb,
               const Quat<double>& qb, const Vec3<double>& nu_d, double fraction, const std::string& label) {
  Pair p;
  p.sa = sa, p.sb = sb, p.qa = qa, p.qb = qb, p.label = label;
  p.xa = {0.071, -0.032, 0.054};  // inside a 0.14 m drum, as in the accuracy tests
  const SuperquadricShape<LD> la = cast_shape<LD>(sa), lb = cast_shape<LD>(sb);
  const Quat<LD> lqa = cast_quat<LD>(qa), lqb = cast_quat<LD>(qb);
  const Vec3<LD> nu = normalized(Vec3<LD>(nu_d));
  const SupportEval<LD> spa = support(la, rotate_inv(lqa, nu)), spb = support(lb, rotate_inv(lqb, -nu));
  const LD target = fraction * std::min(min_axis(sa), min_axis(sb));
  const LD t = 1 - target / (spa.h + spb.h);
  const Vec3<LD> xa(p.xa);
  const Vec3<LD> xm = xa + t * rotate(lqa, spa.point);
  const Vec3<LD> xb = xm - t * rotate(lqb, spb.point);
  p.xb = Vec3<double>(xb);
  p.overlap = double(distance_out(la, lqa, xa, xm, nu) + distance_out(lb, lqb, xb, xm, -nu));
  p.normal = Vec3<double>(-nu);
  return p;
}

// Rounds a pair to R (the reference stays the exact one: in float it includes the input rounding,
// which no float solver can undo, 4e-9 m at 0.07 m).
template <class R>
Pair rounded(Pair p) {
  p.sa = cast_shape<double>(cast_shape<R>(p.sa));
  p.sb = cast_shape<double>(cast_shape<R>(p.sb));
  p.xa = Vec3<double>(Vec3<R>(p.xa));
  p.xb = Vec3<double>(Vec3<R>(p.xb));
  p.qa = cast_quat<double>(cast_quat<R>(p.qa));
  p.qb = cast_quat<double>(cast_quat<R>(p.qb));
  return p;
}

struct Solved {
  bool contact, converged, fallback, finite;
  double overlap;
  Vec3<double> normal;
  int iterations;
};

// Cold-start superquadric_contact on Exec for every pair.
template <class Exec, class R>
std::vector<Solved> solve(const std::vector<Pair>& pairs) {
  const int n = int(pairs.size());
  Kokkos::View<R* [24], typename Exec::memory_space> in("in", n);
  Kokkos::View<R* [9], typename Exec::memory_space> out("out", n);
  auto hin = Kokkos::create_mirror_view(in);
  for (int i = 0; i < n; ++i) {
    const Pair& p = pairs[i];
    const double v[24] = {p.sa.a, p.sa.b, p.sa.c, p.sa.n1, p.sa.n2, p.sb.a, p.sb.b, p.sb.c, p.sb.n1, p.sb.n2, p.xa.x, p.xa.y,
                          p.xa.z, p.xb.x, p.xb.y, p.xb.z, p.qa.w,  p.qa.x,  p.qa.y, p.qa.z, p.qb.w, p.qb.x,  p.qb.y,  p.qb.z};
    for (int k = 0; k < 24; ++k) hin(i, k) = R(v[k]);
  }
  Kokkos::deep_copy(in, hin);
  Kokkos::parallel_for(
      "stability_sq_pairs", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> sa{in(i, 0), in(i, 1), in(i, 2), in(i, 3), in(i, 4)};
        const SuperquadricShape<R> sb{in(i, 5), in(i, 6), in(i, 7), in(i, 8), in(i, 9)};
        const SqContactResult<R> r = superquadric_contact(
            sa, Vec3<R>{in(i, 10), in(i, 11), in(i, 12)}, Quat<R>{in(i, 16), in(i, 17), in(i, 18), in(i, 19)}, sb,
            Vec3<R>{in(i, 13), in(i, 14), in(i, 15)}, Quat<R>{in(i, 20), in(i, 21), in(i, 22), in(i, 23)},
            SqContactOptions<R>{});
        const bool fin = kmath::isfinite(r.overlap) && kmath::isfinite(r.normal.x) && kmath::isfinite(r.normal.y) &&
                         kmath::isfinite(r.normal.z) && kmath::isfinite(r.point.x) && kmath::isfinite(r.point.y) &&
                         kmath::isfinite(r.point.z) && kmath::isfinite(r.radius_a) && kmath::isfinite(r.radius_b);
        out(i, 0) = R(r.contact), out(i, 1) = R(r.converged), out(i, 2) = R(r.fallback), out(i, 3) = R(fin);
        out(i, 4) = r.overlap, out(i, 5) = r.normal.x, out(i, 6) = r.normal.y, out(i, 7) = r.normal.z;
        out(i, 8) = R(r.iterations);
      });
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  std::vector<Solved> res(n);
  for (int i = 0; i < n; ++i)
    res[i] = {h(i, 0) != 0, h(i, 1) != 0,    h(i, 2) != 0, h(i, 3) != 0, double(h(i, 4)), {double(h(i, 5)), double(h(i, 6)), double(h(i, 7))},
              int(h(i, 8))};
  return res;
}

Quat<double> random_quat(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return normalized(Quat<double>{g(rng), g(rng), g(rng), g(rng)});
}
// A unit vector at angle `tilt` from `axis`, in a random direction.
Vec3<double> tilted(std::mt19937& rng, const Vec3<double>& axis, double tilt) {
  std::normal_distribution<double> g;
  const Vec3<double> r{g(rng), g(rng), g(rng)};
  const Vec3<double> perp = normalized(r - dot(r, axis) * axis);
  return std::cos(tilt) * axis + std::sin(tilt) * perp;
}

struct Summary {
  int pairs = 0, missed = 0, nonfinite = 0, fallbacks = 0, unconverged = 0, max_it = 0;
  double max_overlap_err = 0, max_normal_err = 0;  // overlap error / smaller semi-axis; radians
};

template <class Exec, class R>
Summary evaluate(const std::vector<Pair>& exact) {
  std::vector<Pair> pairs;
  for (const Pair& p : exact) pairs.push_back(rounded<R>(p));
  const auto got = solve<Exec, R>(pairs);
  Summary s;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    ++s.pairs;
    s.nonfinite += !got[i].finite;
    s.fallbacks += got[i].fallback;
    s.unconverged += !got[i].converged;
    s.max_it = std::max(s.max_it, got[i].iterations);
    if (!got[i].contact) {
      ++s.missed;
      continue;
    }
    s.max_overlap_err = std::max(s.max_overlap_err, std::fabs(got[i].overlap - pairs[i].overlap) / ms);
    s.max_normal_err = std::max(s.max_normal_err, angle(got[i].normal, pairs[i].normal));
  }
  return s;
}

void print(const std::string& what, const Summary& s) {
  std::printf("[measured] %s: %d pairs, missed %d, non-finite %d, fallbacks %d, unconverged %d, max iterations %d, "
              "overlap err/semi-axis %.2e, normal err %.2e rad\n",
              what.c_str(), s.pairs, s.missed, s.nonfinite, s.fallbacks, s.unconverged, s.max_it, s.max_overlap_err,
              s.max_normal_err);
}

template <class Real, class Exec>
std::string cfg() {
  return std::string(test::backend_name<Exec>()) + "_" + test::real_name<Real>();
}

// Blockiness n1 = n2 = n from 2 to 10, cubes of semi-axis 0.5 mm (and a 0.5 x 0.5 x 0.35 mm box
// against a cube, so the two faces differ), overlaps 1e-3, 1e-2, 1e-1 of the semi-axis:
//  * face to face: B turned from A by 0 ... 0.02 rad, the normal within 0.02 rad of A's face normal.
//    For large n the faces are nearly flat, the support point in a direction near the face normal
//    moves across most of the face for a small change of direction (for n = 10, a 0.01 rad tilt
//    puts it at 60% of the half-width), and the Hessian is nearly singular along the face: the
//    nearly degenerate Newton problem. The centre-line cold start is not the solution (the faces
//    are offset sideways by the construction). Measured: at most 10 iterations, no fallback.
//  * edge to face: B turned 45 degrees about its z axis, so the edge between two of its faces
//    meets A's face (and a small random tilt on top).
// Pass: every contact found, all values finite, no unconverged result; overlap error < 1e-7 of
// the semi-axis and normal error < 1e-6 rad in double (the solver tolerance is 1e-8, as in the
// accuracy tests); float < 5e-4 of the semi-axis and < 5e-4 rad: the 0.07 m positions round to
// 4e-9 m (1e-5 of 0.35 mm) and the float tolerance is 2e-5 (measured max 5e-5 and 1e-5 rad here;
// the 5e-4 also covers the needles and discs below, where the 10:1 curvature contrast amplifies
// float's error to 2.5e-4). Fallbacks are counted and printed; they are allowed (the fallback is
// the documented recovery path) as long as the result converges. Float is asserted up to n = 8,
// the float limit that Simulation enforces (n = 10 in float is printed only).
TYPED_TEST(StabilityContact, BlockinessFaceToFaceAndEdgeToFace) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const bool dbl = sizeof(R) == 8;
  for (double n : {2.0, 3.0, 4.0, 6.0, 8.0, 10.0}) {
    std::mt19937 rng(1000 + int(10 * n));
    std::uniform_real_distribution<double> u(0, 1);
    const SuperquadricShape<double> cube{0.5e-3, 0.5e-3, 0.5e-3, n, n};
    const SuperquadricShape<double> box{0.5e-3, 0.5e-3, 0.35e-3, n, n};
    std::vector<Pair> face, edge;
    for (int k = 0; k < 36; ++k) {
      const double fraction = std::pow(10.0, -3.0 + (k % 3));
      const Quat<double> qa = random_quat(rng);
      const SuperquadricShape<double>& sb = k % 2 ? box : cube;
      // Face to face: B's -x face (its x axis reversed) opposite A's +x face, turned a little.
      const Quat<double> flip = quat_axis_angle(Vec3<double>{0, 0, 1}, M_PI);
      const Quat<double> turn_b = quat_axis_angle(tilted(rng, Vec3<double>{1, 0, 0}, M_PI / 2), 0.02 * u(rng));
      const Vec3<double> nu_face = rotate(qa, tilted(rng, Vec3<double>{1, 0, 0}, 0.02 * u(rng)));
      face.push_back(construct(cube, qa, sb, qa * turn_b * flip, nu_face, fraction, "face"));
      // Edge to face: B's edge along its z axis (between its +x and +y faces) pointing at A's face.
      const Quat<double> edge_b = quat_axis_angle(Vec3<double>{0, 0, 1}, M_PI + M_PI / 4);
      const Quat<double> wobble = quat_axis_angle(tilted(rng, Vec3<double>{1, 0, 0}, M_PI / 2), 0.05 * u(rng));
      const Vec3<double> nu_edge = rotate(qa, tilted(rng, Vec3<double>{1, 0, 0}, 0.02 * u(rng)));
      edge.push_back(construct(cube, qa, sb, qa * wobble * edge_b, nu_edge, fraction, "edge"));
    }
    for (const auto* set : {&face, &edge}) {
      const Summary s = evaluate<E, R>(*set);
      const bool face_case = set == &face;
      print(cfg<R, E>() + (face_case ? " face-to-face n = " : " edge-to-face n = ") + std::to_string(int(n)), s);
      if (!dbl && n > 8) continue;
      EXPECT_EQ(s.missed, 0) << "n = " << n;
      EXPECT_EQ(s.nonfinite, 0) << "n = " << n;
      EXPECT_EQ(s.unconverged, 0) << "n = " << n;
      EXPECT_LT(s.max_overlap_err, dbl ? 1e-7 : 5e-4) << "n = " << n;
      EXPECT_LT(s.max_normal_err, dbl ? 1e-6 : 5e-4) << "n = " << n;
    }
  }
}

// Aspect ratios 1:10 (needles, semi-axes 0.1, 0.1, 1 mm) to 10:1 (discs, 1, 1, 0.1 mm), with 1:4,
// 1:2, 2:1, 4:1 in between, the thesis's oblate (axes 6 x 6 x 1.5 mm: semi-axes 3, 3, 0.75 mm)
// and prolate (axes 3 x 3 x 6 mm: semi-axes 1.5, 1.5, 3 mm), as ellipsoids and with n = 4, random
// orientations and normals, overlaps 1e-3 ... 1e-1 of the smaller semi-axis; needles against discs
// too. Pass as for blockiness (double 1e-7 / 1e-6 rad; float 5e-4 / 5e-4 rad). Measured: at 10:1
// (needles, discs, needle against disc) a quarter of the cold starts need the fallback (up to ~56
// iterations in all) and still converge; up to 4:1 none does.
TYPED_TEST(StabilityContact, AspectRatioPairs) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const bool dbl = sizeof(R) == 8;
  struct Shape { const char* name; double a, b, c; };
  const Shape shapes[] = {{"needle 1:10", 0.1e-3, 0.1e-3, 1e-3}, {"1:4", 0.25e-3, 0.25e-3, 1e-3}, {"1:2", 0.5e-3, 0.5e-3, 1e-3},
                          {"2:1", 1e-3, 1e-3, 0.5e-3},          {"4:1", 1e-3, 1e-3, 0.25e-3},  {"disc 10:1", 1e-3, 1e-3, 0.1e-3},
                          {"thesis oblate", 3e-3, 3e-3, 0.75e-3}, {"thesis prolate", 1.5e-3, 1.5e-3, 3e-3}};
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(-3, -1);
  std::normal_distribution<double> g;
  auto random_pairs = [&](const Shape& A, const Shape& B, double n) {
    std::vector<Pair> v;
    for (int k = 0; k < 24; ++k)
      v.push_back(construct({A.a, A.b, A.c, n, n}, random_quat(rng), {B.a, B.b, B.c, n, n}, random_quat(rng),
                            Vec3<double>{g(rng), g(rng), g(rng)}, std::pow(10.0, u(rng)), A.name));
    return v;
  };
  for (double n : {2.0, 4.0}) {
    for (const Shape& s : shapes) {
      const Summary sum = evaluate<E, R>(random_pairs(s, s, n));
      print(cfg<R, E>() + " aspect " + s.name + " (n = " + std::to_string(int(n)) + ")", sum);
      EXPECT_EQ(sum.missed, 0) << s.name;
      EXPECT_EQ(sum.nonfinite, 0) << s.name;
      EXPECT_EQ(sum.unconverged, 0) << s.name;
      EXPECT_LT(sum.max_overlap_err, dbl ? 1e-7 : 5e-4) << s.name;
      EXPECT_LT(sum.max_normal_err, dbl ? 1e-6 : 5e-4) << s.name;
    }
    const Summary mixed = evaluate<E, R>(random_pairs(shapes[0], shapes[5], n));
    print(cfg<R, E>() + " needle against disc (n = " + std::to_string(int(n)) + ")", mixed);
    EXPECT_EQ(mixed.missed + mixed.nonfinite + mixed.unconverged, 0);
    EXPECT_LT(mixed.max_overlap_err, dbl ? 1e-7 : 5e-4);
    EXPECT_LT(mixed.max_normal_err, dbl ? 1e-6 : 5e-4);
  }
}

// ------------------------------------------------------------------ touching and coincident

template <class Real, class Exec, bool SQ>
struct Forces {
  std::vector<Vec3<double>> f;
  StepReport report;
  bool finite = true;
};

// Places the particles (no gravity, at rest), evaluates the initial forces, returns them.
template <class Real, class Exec, bool SQ>
Forces<Real, Exec, SQ> initial_forces(const Scene& s, const std::vector<std::pair<int, Vec3<double>>>& parts,
                                      const std::vector<Quat<double>>& qs = {}) {
  Simulation<Real, Exec, SQ> sim(s);
  for (size_t k = 0; k < parts.size(); ++k)
    sim.add_particle(parts[k].first, parts[k].second, {0, 0, 0}, {0, 0, 0}, k < qs.size() ? qs[k] : Quat<double>{});
  sim.setup();
  Forces<Real, Exec, SQ> out;
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().f);
  auto t = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().torque);
  for (size_t i = 0; i < parts.size(); ++i) {
    out.f.push_back({double(f(i, 0)), double(f(i, 1)), double(f(i, 2))});
    for (int d = 0; d < 3; ++d) out.finite = out.finite && std::isfinite(double(f(i, d))) && std::isfinite(double(t(i, d)));
  }
  out.report = sim.report();
  return out;
}

Scene still_scene() {
  Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.sort_particles = false;  // keep the indices for the reads
  return s;
}

SpeciesSpec sq_species(const std::string& name, double a, double b, double c, double n = 2) {
  return test::superquadric_species(name, a, b, c, n);
}

// Exactly touching: the Hertz force is 4/3 Y* sqrt(R*) delta^{3/2}, so zero overlap gives zero
// force, and it must be finite (sqrt(R* delta) at delta = 0, the damping sqrt(S_n m*) at S_n = 0).
// Spheres of radius 2^-11 m at centres 2^-10 m apart (exactly representable in both precisions,
// so the overlap is exactly 0): the force is exactly 0. A sphere exactly touching a plane: same.
// Ellipsoids (2r, r, r with r = 2^-11 m) end to end at exactly a_A + a_B apart along their long
// axes: their bounding spheres touch exactly, so the pair never reaches the Newton solver
// (measured: 0 iterations, on every backend and precision) and the force is exactly 0, asserted
// as such (it was bounded by the Hertz force at the solver's tolerance, 1e-9 N, which a pair the
// solver never sees cannot test). Finite in every case.
TYPED_TEST(StabilityContact, ExactlyTouchingGivesZeroFiniteForce) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double r = std::ldexp(1.0, -11);
  {
    Scene s = still_scene();
    s.species.push_back(test::sphere_species("a", r));
    s.planes.push_back(test::floor_plane(0));
    const auto res = initial_forces<R, E, false>(s, {{0, {0, 0, 4 * r}}, {0, {0, 0, 6 * r}}, {0, {8 * r, 0, r}}});
    EXPECT_TRUE(res.finite);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(norm(res.f[i]), 0.0) << "particle " << i;
    std::printf("[measured] %s touching spheres and sphere-plane: |F| = %g, %g, %g N\n", cfg<R, E>().c_str(), norm(res.f[0]),
                norm(res.f[1]), norm(res.f[2]));
  }
  {
    Scene s = still_scene();
    s.species.push_back(sq_species("e", 2 * r, r, r));
    const auto res = initial_forces<R, E, true>(s, {{0, {16 * r, 0, 0}}, {0, {20 * r, 0, 0}}});
    EXPECT_TRUE(res.finite);
    EXPECT_EQ(norm(res.f[0]), 0.0);
    EXPECT_EQ(res.report.newton_unconverged, 0);
    std::printf("[measured] %s touching ellipsoids end to end: |F| = %g N, Newton iterations %lld\n", cfg<R, E>().c_str(),
                norm(res.f[0]), (long long)res.report.newton_iterations);
  }
}

// Coincident centres (e.g. two particles inserted at the same point): there is no contact normal.
// Must not produce NaN. Spheres: the kernel picks +z and applies the (finite, huge) Hertz force at
// overlap 2r, and the overlap ratio 2 (200% of the radius) is what the run guard reports
// (tumbler run stops above guard_max_overlap, 20% by default). Superquadrics (and a sphere inside a
// superquadric): the solver reports a deep, unconverged contact; the pair applies no force and
// counts it as unconverged (StepReport::newton_unconverged), which is reported at the end of a run.
// Pass: all forces finite; sphere pair force along z with |F| = Hertz at delta = 2r, overlap
// ratio 2; superquadric pairs: zero force and an unconverged count of 1.
TYPED_TEST(StabilityContact, CoincidentCentresAreFiniteAndReported) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double r = 1e-3;
  {
    Scene s = still_scene();
    s.species.push_back(test::sphere_species("a", r));
    const auto res = initial_forces<R, E, false>(s, {{0, {0.02, 0.01, 0.03}}, {0, {0.02, 0.01, 0.03}}});
    EXPECT_TRUE(res.finite);
    const double ystar = effective_youngs(1e7, 0.25, 1e7, 0.25);
    const double hertz = 4.0 / 3.0 * ystar * std::sqrt(r / 2) * std::pow(2 * r, 1.5);
    EXPECT_NEAR(std::fabs(res.f[0].z), hertz, 1e-5 * hertz);
    EXPECT_NEAR(res.f[0].z, -res.f[1].z, 1e-6 * hertz);
    EXPECT_NEAR(res.report.max_overlap_ratio, 2.0, 1e-6);
    std::printf("[measured] %s coincident spheres: F = (%g, %g, %g) N (Hertz at 2r: %g), overlap ratio %g\n",
                cfg<R, E>().c_str(), res.f[0].x, res.f[0].y, res.f[0].z, hertz, res.report.max_overlap_ratio);
  }
  {
    Scene s = still_scene();
    s.species.push_back(sq_species("e", 0.5e-3, 0.25e-3, 0.25e-3, 4));
    s.species.push_back(test::sphere_species("s", 0.2e-3));
    const Quat<double> q = quat_axis_angle(Vec3<double>{1, 2, 3}, 0.7);
    // Two superquadrics on the same centre, and (far away) a sphere inside a superquadric.
    const auto res = initial_forces<R, E, true>(s, {{0, {0.02, 0.01, 0.03}}, {0, {0.02, 0.01, 0.03}}, {0, {0.05, 0, 0}},
                                                    {1, {0.05, 0, 0}}},
                                                {q, Quat<double>{}, q});
    EXPECT_TRUE(res.finite);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(norm(res.f[i]), 0.0) << i;
    EXPECT_EQ(res.report.newton_unconverged, 2);
    std::printf("[measured] %s coincident superquadrics / sphere in superquadric: |F| = %g, %g N, unconverged %lld, fallbacks %lld\n",
                cfg<R, E>().c_str(), norm(res.f[0]), norm(res.f[2]), (long long)res.report.newton_unconverged,
                (long long)res.report.newton_fallbacks);
  }
}

}  // namespace
}  // namespace tumbler
