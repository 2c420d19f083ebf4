// Superquadric narrow phase (kernels/geometry/superquadric_contact.hpp), run inside parallel_for on every
// backend, against references computed on the host in long double by different methods:
//  * the midway point through support functions: the two bodies scaled by t touch when
//    t (h_A(n) + h_B(-n)) = d.n for the best separating direction n, so
//    t* = max_n d.n / (h_A(n) + h_B(-n)) and the touching point is c_A + t* p_A(n*) (a direction
//    search on the sphere; no Newton, no Hessians), then the surface points along the normal by
//    bisection;
//  * the penetration depth (minimum translation distance) min_n h_A(n) + h_B(-n) - d.n, the
//    textbook overlap of two convex bodies, to measure how far the midway definition is from it;
//  * for ellipsoids, Perram & Wertheim's contact function (an independent algorithm in the header).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <sstream>
#include <vector>

#include "backends.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "kernels/geometry/superquadric_wall.hpp"

namespace tumbler {
namespace {

using LD = long double;

// ---------------------------------------------------------------- host reference (long double)

struct PairSpec {
  SuperquadricShape<double> sa, sb;
  Vec3<double> xa, xb;
  Quat<double> qa, qb;
};

template <class R, class S>
SuperquadricShape<R> cast(const SuperquadricShape<S>& s) {
  return {R(s.a), R(s.b), R(s.c), R(s.n1), R(s.n2)};
}
template <class R, class S>
Quat<R> cast(const Quat<S>& q) {
  return {R(q.w), R(q.x), R(q.y), R(q.z)};
}

// Support function of the Minkowski sum A + (-B) (centres excluded) in world direction n.
struct RefPair {
  SuperquadricShape<LD> sa, sb;
  Quat<LD> qa, qb;
  Vec3<LD> d;  // c_B - c_A
  LD hk(const Vec3<LD>& n) const { return support(sa, rotate_inv(qa, n)).h + support(sb, rotate_inv(qb, -n)).h; }
};

Vec3<LD> unit_from(const Vec3<LD>& n, const Vec3<LD>& e1, const Vec3<LD>& e2, LD c, LD s, LD step) {
  return normalized(n + step * (c * e1 + s * e2));
}
void tangent_basis(const Vec3<LD>& n, Vec3<LD>& e1, Vec3<LD>& e2) {
  const Vec3<LD> t = std::fabs(n.x) < 0.6L ? Vec3<LD>{1, 0, 0} : Vec3<LD>{0, 1, 0};
  e1 = normalized(cross(n, t));
  e2 = cross(n, e1);
}
// Maximises phi over the unit sphere from n: compass search with 8 tangent directions, halving the
// step when none improves, down to 1e-15 rad (or 1500 evaluations).
template <class F>
Vec3<LD> maximise_on_sphere(F phi, Vec3<LD> n, LD step) {
  LD best = phi(n);
  Vec3<LD> e1, e2;
  tangent_basis(n, e1, e2);
  int evals = 0;
  while (step > 1e-15L && evals < 1500) {
    bool moved = false;
    for (int k = 0; k < 8; ++k) {
      const LD ang = k * 0.78539816339744830962L;
      const Vec3<LD> m = unit_from(n, e1, e2, std::cos(ang), std::sin(ang), step);
      const LD v = phi(m);
      ++evals;
      if (v > best) {
        best = v, n = m, moved = true;
        tangent_basis(n, e1, e2);
        step *= 1.5L;  // accelerate along a ridge
        break;
      }
    }
    if (!moved) step *= 0.5L;
  }
  return n;
}

struct Reference {
  double t = 0;               // midway scaling factor
  double overlap_mid = 0;     // overlap along the midway normal (same definition as the solver)
  Vec3<double> normal_mid{};  // B -> A
  double overlap_mtd = 0;     // penetration depth (compass search: an upper bound, informational)
  Vec3<double> normal_mtd{};  // B -> A
};

// Distance along dir from x to where the line leaves the body (x inside or outside): golden
// section for the minimum of the (convex) gauge along the line, then bisection beyond it.
LD surface_distance(const SuperquadricShape<LD>& s, const Quat<LD>& q, const Vec3<LD>& c, const Vec3<LD>& x,
                    const Vec3<LD>& dir) {
  auto phi = [&](LD t) { return gauge(s, rotate_inv(q, x + t * dir - c)) - 1; };
  const LD r = 4 * bounding_radius(s);
  LD a = -r, b = r;
  for (int i = 0; i < 200; ++i) {
    const LD m1 = a + (b - a) * 0.381966L, m2 = a + (b - a) * 0.618034L;
    if (phi(m1) < phi(m2)) b = m2; else a = m1;
  }
  LD lo = 0.5L * (a + b), hi = r;
  for (int i = 0; i < 200; ++i) {
    const LD m = 0.5L * (lo + hi);
    (phi(m) > 0 ? hi : lo) = m;
  }
  return 0.5L * (lo + hi);
}

// Random unit quaternion (uniform on SO(3)).
Quat<double> random_quat(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return normalized(Quat<double>{g(rng), g(rng), g(rng), g(rng)});
}
// Semi-axes with aspect ratio up to 5:1 (log-uniform in [1, 5] times a base of 0.2 mm), blockiness
// in [2, 8]: a quarter integer (fast path), a tenth ellipsoids.
SuperquadricShape<double> random_shape(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto axis = [&] { return 2e-4 * std::pow(5.0, u(rng)); };
  auto block = [&] {
    const double r = u(rng);
    if (r < 0.1) return 2.0;
    if (r < 0.35) return double(2 + int(u(rng) * 7));
    return 2 + 6 * u(rng);
  };
  SuperquadricShape<double> s{axis(), axis(), axis(), block(), block()};
  if (u(rng) < 0.1) s.n1 = s.n2 = 2;
  return s;
}
double min_axis(const SuperquadricShape<double>& s) { return std::min(s.a, std::min(s.b, s.c)); }

struct RefPairCase {
  PairSpec pair;
  Reference ref;
};

// Exact construction of a pair with a known midway solution: pick a normal nu (A -> B) and a scale
// t < 1; put x_m on A scaled by t where its normal is nu (c_A + t p_A(nu), p the closed-form
// support point), and B's centre where B scaled by t touches x_m with normal -nu. Then t and x_m
// solve the midway conditions (unique for convex bodies). t = 1 - target / (h_A + h_B) gives an
// overlap of about target. The surface points along the normal come from bisection.
RefPairCase make_pair(std::mt19937& rng, double target_fraction, bool ellipsoids = false, bool with_mtd = true,
                      double blockiness = 0) {
  RefPairCase out;
  PairSpec& p = out.pair;
  p.sa = random_shape(rng);
  p.sb = random_shape(rng);
  if (ellipsoids) p.sa.n1 = p.sa.n2 = p.sb.n1 = p.sb.n2 = 2;
  if (blockiness > 0) p.sa.n1 = p.sa.n2 = p.sb.n1 = p.sb.n2 = blockiness;
  p.qa = random_quat(rng);
  p.qb = random_quat(rng);
  p.xa = {0.071, -0.032, 0.054};  // inside a 0.14 m drum: float positions carry ~4e-9 m rounding
  std::normal_distribution<double> g;
  const Vec3<LD> nu = normalized(Vec3<LD>{g(rng), g(rng), g(rng)});
  const SuperquadricShape<LD> sa = cast<LD>(p.sa), sb = cast<LD>(p.sb);
  const Quat<LD> qa = cast<LD>(p.qa), qb = cast<LD>(p.qb);
  const SupportEval<LD> spa = support(sa, rotate_inv(qa, nu)), spb = support(sb, rotate_inv(qb, -nu));
  const LD target = target_fraction * std::min(min_axis(p.sa), min_axis(p.sb));
  const LD t = 1 - target / (spa.h + spb.h);
  const Vec3<LD> xa(p.xa);
  const Vec3<LD> xm = xa + t * rotate(qa, spa.point);
  const Vec3<LD> xb = xm - t * rotate(qb, spb.point);
  p.xb = Vec3<double>(xb);
  Reference& r = out.ref;
  r.t = double(t);
  r.normal_mid = Vec3<double>(-nu);
  r.overlap_mid = double(surface_distance(sa, qa, xa, xm, nu) + surface_distance(sb, qb, xb, xm, -nu));
  if (with_mtd) {
    // Penetration depth min_n h_A(n) + h_B(-n) - d.n, from the midway normal.
    RefPair rp{sa, sb, qa, qb, xb - xa};
    auto depth = [&](const Vec3<LD>& n) { return -(rp.hk(n) - dot(rp.d, n)); };
    const Vec3<LD> nm = maximise_on_sphere(depth, nu, 0.02L);
    r.overlap_mtd = double(-depth(nm));
    r.normal_mtd = Vec3<double>(-nm);
  }
  return out;
}

template <class R>
PairSpec rounded(const PairSpec& p) {
  PairSpec q;
  q.sa = cast<double>(cast<R>(p.sa));
  q.sb = cast<double>(cast<R>(p.sb));
  q.xa = Vec3<double>(Vec3<R>(p.xa));
  q.xb = Vec3<double>(Vec3<R>(p.xb));
  q.qa = cast<double>(cast<R>(p.qa));
  q.qb = cast<double>(cast<R>(p.qb));
  return q;
}

// ---------------------------------------------------------------- running the solver on a backend

template <class R>
struct PairView {
  R v[24];  // shapes (10), xa, xb (6), qa, qb (8)
};

struct SolverOut {
  bool contact, converged, fallback;
  double overlap, t, radius_a, radius_b;
  Vec3<double> normal, point, warm_a, warm_b;
  double warm_lambda;
  int iterations;
};

// General: superquadric_contact as the engine calls it (two ellipsoids take the Perram-Wertheim
// path); GeneralNewton: the general 4x4 Newton on every pair, ellipsoids too (the independent check).
enum class Method { General, GeneralNewton, General_NoObb };

// Solves every pair on Exec in precision R; warm (optional) gives per-pair warm starts.
template <class Exec, class R>
std::vector<SolverOut> solve_on_backend(const std::vector<PairSpec>& pairs, Method method,
                                        const SqContactOptions<R>& opt, const std::vector<SolverOut>* warm = nullptr) {
  const int n = int(pairs.size());
  Kokkos::View<R* [31], typename Exec::memory_space> in("in", n);
  Kokkos::View<R* [23], typename Exec::memory_space> out("out", n);
  auto hin = Kokkos::create_mirror_view(in);
  for (int i = 0; i < n; ++i) {
    const PairSpec& p = pairs[i];
    const double v[24] = {p.sa.a, p.sa.b, p.sa.c, p.sa.n1, p.sa.n2, p.sb.a, p.sb.b, p.sb.c,
                          p.sb.n1, p.sb.n2, p.xa.x, p.xa.y, p.xa.z, p.xb.x, p.xb.y, p.xb.z,
                          p.qa.w, p.qa.x, p.qa.y, p.qa.z, p.qb.w, p.qb.x, p.qb.y, p.qb.z};
    for (int k = 0; k < 24; ++k) hin(i, k) = R(v[k]);
    for (int k = 24; k < 31; ++k) hin(i, k) = R(0);
    if (warm) {
      const SolverOut& w = (*warm)[i];
      for (int k = 0; k < 3; ++k) hin(i, 24 + k) = R(w.warm_a[k]), hin(i, 27 + k) = R(w.warm_b[k]);
      hin(i, 30) = R(w.warm_lambda);
    }
  }
  Kokkos::deep_copy(in, hin);
  Kokkos::parallel_for(
      "sq_contact", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> sa{in(i, 0), in(i, 1), in(i, 2), in(i, 3), in(i, 4)};
        const SuperquadricShape<R> sb{in(i, 5), in(i, 6), in(i, 7), in(i, 8), in(i, 9)};
        const Vec3<R> xa{in(i, 10), in(i, 11), in(i, 12)}, xb{in(i, 13), in(i, 14), in(i, 15)};
        const Quat<R> qa{in(i, 16), in(i, 17), in(i, 18), in(i, 19)}, qb{in(i, 20), in(i, 21), in(i, 22), in(i, 23)};
        SqWarmStart<R> w;
        w.point_a = {in(i, 24), in(i, 25), in(i, 26)};
        w.point_b = {in(i, 27), in(i, 28), in(i, 29)};
        w.lambda = in(i, 30);
        SqContactResult<R> r;
        if (method == Method::GeneralNewton) {
          detail::SqShortcuts sc;
          sc.ellipsoid_closed_form = false;
          r = detail::superquadric_contact_with(sc, sa, xa, qa, sb, xb, qb, opt, w);
        } else {
          SqContactOptions<R> o = opt;
          if (method == Method::General_NoObb) o.use_obb = false;
          r = superquadric_contact(sa, xa, qa, sb, xb, qb, o, w);
        }
        const R v[23] = {R(r.contact),     R(r.converged),    R(r.fallback),     r.overlap,         r.scale,
                         r.radius_a,       r.radius_b,        r.normal.x,        r.normal.y,        r.normal.z,
                         r.point.x,        r.point.y,         r.point.z,         r.warm.point_a.x,  r.warm.point_a.y,
                         r.warm.point_a.z, r.warm.point_b.x,  r.warm.point_b.y,  r.warm.point_b.z,  r.warm.lambda,
                         R(r.iterations),  0,                 0};
        for (int k = 0; k < 23; ++k) out(i, k) = v[k];
      });
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  std::vector<SolverOut> res(n);
  for (int i = 0; i < n; ++i) {
    SolverOut& s = res[i];
    s.contact = h(i, 0) != 0, s.converged = h(i, 1) != 0, s.fallback = h(i, 2) != 0;
    s.overlap = h(i, 3), s.t = h(i, 4), s.radius_a = h(i, 5), s.radius_b = h(i, 6);
    s.normal = {h(i, 7), h(i, 8), h(i, 9)}, s.point = {h(i, 10), h(i, 11), h(i, 12)};
    s.warm_a = {h(i, 13), h(i, 14), h(i, 15)}, s.warm_b = {h(i, 16), h(i, 17), h(i, 18)};
    s.warm_lambda = h(i, 19);
    s.iterations = int(h(i, 20));
  }
  return res;
}

double angle(const Vec3<double>& a, const Vec3<double>& b) {
  return std::atan2(norm(cross(a, b)), dot(a, b));
}
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double maxof(const std::vector<double>& v) { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }

// The 1000-pair accuracy set, built once: overlaps log-uniform in [1e-4, 1e-1] of the smaller
// semi-axis of the pair; the pairs as rounded to R (the reference is the exact construction, so
// in float it includes the input rounding, which no float solver can undo).
const std::vector<RefPairCase>& accuracy_set() {
  static const std::vector<RefPairCase> set = [] {
    std::vector<RefPairCase> v;
    std::mt19937 rng(20240601);
    std::uniform_real_distribution<double> u(-4, -1);
    for (int i = 0; i < 1000; ++i) v.push_back(make_pair(rng, std::pow(10.0, u(rng))));
    return v;
  }();
  return set;
}
template <class R>
const std::vector<std::pair<PairSpec, Reference>>& references() {
  static const std::vector<std::pair<PairSpec, Reference>> refs = [] {
    std::vector<std::pair<PairSpec, Reference>> v;
    for (const auto& c : accuracy_set()) v.emplace_back(rounded<R>(c.pair), c.ref);
    return v;
  }();
  return refs;
}

template <class C>
class SuperquadricContact : public ::testing::Test {};
TYPED_TEST_SUITE(SuperquadricContact, test::AllConfigs);

TYPED_TEST(SuperquadricContact, AccuracyOnRandomPairs) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const auto& refs = references<R>();
  std::vector<PairSpec> pairs;
  for (const auto& r : refs) pairs.push_back(r.first);
  const SqContactOptions<R> opt{};
  const auto got = solve_on_backend<Exec, R>(pairs, Method::General, opt);
  std::vector<double> e_ov, e_n, m_ov, m_n, iters, target;
  int fallbacks = 0, missed = 0, not_conv = 0;
  for (size_t i = 0; i < refs.size(); ++i) {
    const Reference& ref = refs[i].second;
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    const SolverOut& s = got[i];
    target.push_back(ref.overlap_mid / ms);
    // A float pair whose overlap is below the float error bound may really be apart once its
    // centres are rounded; those cannot count as missed.
    if (!s.contact && ref.overlap_mid > (sizeof(R) == 8 ? 1e-7 : 1e-3) * ms) ++missed;
    fallbacks += s.fallback;
    not_conv += !s.converged;
    iters.push_back(s.iterations);
    e_ov.push_back(std::abs(s.overlap - ref.overlap_mid) / ms);
    e_n.push_back(angle(s.normal, ref.normal_mid));
    m_ov.push_back(std::abs(s.overlap - ref.overlap_mtd) / ref.overlap_mtd);
    m_n.push_back(angle(s.normal, ref.normal_mtd));
  }
  double mean_it = 0;
  for (double v : iters) mean_it += v / iters.size();
  std::ostringstream os;
  os << test::real_name<R>() << " on " << test::backend_name<Exec>() << ", " << refs.size()
     << " pairs, overlap / smaller semi-axis in [" << *std::min_element(target.begin(), target.end())
     << ", " << maxof(target) << "]\n"
     << "  solver vs midway reference: overlap error / smaller semi-axis median " << median(e_ov) << " max "
     << maxof(e_ov) << "; normal angle [rad] median " << median(e_n) << " max " << maxof(e_n) << "\n"
     << "  midway vs penetration depth: relative overlap difference median " << median(m_ov) << " max "
     << maxof(m_ov) << "; normal angle [rad] median " << median(m_n) << " max " << maxof(m_n) << "\n"
     << "  Newton iterations (cold start) mean " << mean_it << " max " << maxof(iters) << "; fallbacks " << fallbacks
     << ", not converged " << not_conv << ", contacts missed " << missed << "\n";
  std::cout << os.str();
  this->RecordProperty("overlap_error_median", std::to_string(median(e_ov)));
  this->RecordProperty("overlap_error_max", std::to_string(maxof(e_ov)));
  this->RecordProperty("normal_error_median", std::to_string(median(e_n)));
  this->RecordProperty("normal_error_max", std::to_string(maxof(e_n)));
  this->RecordProperty("iterations_mean", std::to_string(mean_it));
  this->RecordProperty("iterations_max", std::to_string(maxof(iters)));
  // Every pair overlaps by construction: none may be missed (above the precision's error bound).
  EXPECT_EQ(missed, 0);
  // Solver against the same definition: double converges to tolerance 1e-8 (|G_A - G_B| and the
  // relative gradient mismatch), which bounds the overlap error to ~1e-8 x the bounding radius,
  // i.e. up to ~5e-8 of the smaller semi-axis at 5:1 (measured max 4e-8); float's tolerance 2e-5
  // and the rounding of the centres (~4e-9 m on a 0.07 m coordinate, 2e-5 of a 0.2 mm semi-axis)
  // give up to ~2e-4 (measured 1.6e-4). Bounds: about 2.5x and 6x the measured maxima. The
  // normal is the converged gradient direction: measured max 3.8e-9 rad (double) and 3.4e-5 rad
  // (float); bounds 2e-8 and 1.5e-4 rad (5x and 4.4x).
  const double tov = sizeof(R) == 8 ? 1e-7 : 1e-3, tn = sizeof(R) == 8 ? 2e-8 : 1.5e-4;
  EXPECT_LT(maxof(e_ov), tov);
  EXPECT_LT(maxof(e_n), tn);
  EXPECT_LT(median(e_ov), tov / 10);
  EXPECT_LT(median(e_n), tn / 10);
  // Midway definition vs penetration depth: they agree at first order in the overlap, so their
  // difference grows with it (up to 1.8% and 0.042 rad at 10% of the smaller semi-axis with 5:1
  // aspect ratios, docs/superquadric_contact.md); the medians sit at the set's median overlap
  // (~3e-3 of the semi-axis). Measured medians: relative overlap difference 8.8e-5 (double) and
  // 2.7e-3 (float, where the solver's own 1.6e-4 x semi-axis error is large against the smallest
  // overlaps of 1e-4 x semi-axis); normal angle 4.5e-4 rad (both). Bounds 3-4x those.
  EXPECT_LT(median(m_ov), sizeof(R) == 8 ? 3e-4 : 1e-2);
  EXPECT_LT(median(m_n), 2e-3);
  // Bounded work: the caps are 16 Newton iterations, then 40 for the fallback, so 56 is the most
  // the solver can ever spend; what is asserted is what this set achieves. Measured: no pair needs
  // the fallback, the worst cold start takes 11 iterations (double; 10 in float) and the mean is
  // 5.5 (4.8). So: every pair within the first stage's cap of 16, a mean below 7, and at most 2 of
  // the 1000 pairs (0.2%) on the fallback path.
  EXPECT_LE(maxof(iters), 16);
  EXPECT_LT(mean_it, 7);
  EXPECT_LE(fallbacks, 2);
}

TYPED_TEST(SuperquadricContact, EllipsoidPathMatchesReferenceAndGeneralNewton) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // Two ellipsoids take the one-dimensional Perram-Wertheim path; the exact construction and the
  // general 4x4 Newton (a different algorithm on the same midway definition) check it.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-4, -1);
  std::vector<PairSpec> pairs;
  std::vector<Reference> refs;
  for (int i = 0; i < 300; ++i) {
    const RefPairCase c = make_pair(rng, std::pow(10.0, u(rng)), true, false);
    pairs.push_back(rounded<R>(c.pair));
    refs.push_back(c.ref);
  }
  const auto pw = solve_on_backend<Exec, R>(pairs, Method::General, SqContactOptions<R>{});
  const auto gen = solve_on_backend<Exec, R>(pairs, Method::GeneralNewton, SqContactOptions<R>{});
  std::vector<double> e_ov, e_n, g_ov, g_n, g_t, iters;
  int missed = 0, fallbacks = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    EXPECT_TRUE(pw[i].converged);
    EXPECT_TRUE(gen[i].converged);
    if (!pw[i].contact && refs[i].overlap_mid > (sizeof(R) == 8 ? 1e-7 : 1e-3) * ms) ++missed;
    fallbacks += pw[i].fallback;
    iters.push_back(pw[i].iterations);
    e_ov.push_back(std::abs(pw[i].overlap - refs[i].overlap_mid) / ms);
    e_n.push_back(angle(pw[i].normal, refs[i].normal_mid));
    g_ov.push_back(std::abs(gen[i].overlap - pw[i].overlap) / ms);
    g_n.push_back(angle(gen[i].normal, pw[i].normal));
    g_t.push_back(std::abs(gen[i].t - pw[i].t));
  }
  double mean_it = 0;
  for (double v : iters) mean_it += v / iters.size();
  std::cout << test::real_name<R>() << " ellipsoids on " << test::backend_name<Exec>()
            << ", Perram-Wertheim path vs exact construction: overlap error / semi-axis median " << median(e_ov)
            << " max " << maxof(e_ov) << "; normal [rad] median " << median(e_n) << " max " << maxof(e_n)
            << "\n  vs general Newton: overlap " << maxof(g_ov) << ", normal " << maxof(g_n) << " rad, |t - t_N| "
            << maxof(g_t) << "\n  iterations (cold start) mean " << mean_it << " max " << maxof(iters)
            << ", fallbacks " << fallbacks << "\n";
  EXPECT_EQ(missed, 0);
  EXPECT_EQ(fallbacks, 0);
  // Against the exact construction. Newton stops at |G_A - G_B| <= tolerance as the general
  // solver does, but converges quadratically in one unknown, so it usually ends far below it, and
  // the normal is exact by construction (antiparallel gradients for every multiplier). Measured
  // maxima: overlap 2.3e-10 / 3.1e-5 of the semi-axis, normal 4.3e-9 / 2.4e-5 rad (double / float,
  // float including the rounding of the centres); bounds 4-5x those.
  const double tov = sizeof(R) == 8 ? 1e-9 : 1.5e-4, tn = sizeof(R) == 8 ? 2e-8 : 1e-4;
  EXPECT_LT(maxof(e_ov), tov);
  EXPECT_LT(maxof(e_n), tn);
  // Two algorithms, one definition: the difference is the general solver's own error (its
  // AccuracyOnRandomPairs bounds). Measured maxima: overlap 3.3e-8 / 1.0e-4, normal 4.3e-9 /
  // 1.1e-5 rad, |t - t_N| 1.5e-9 / 3.6e-6; bounds 3-7x those.
  EXPECT_LT(maxof(g_ov), sizeof(R) == 8 ? 1e-7 : 5e-4);
  EXPECT_LT(maxof(g_n), sizeof(R) == 8 ? 2e-8 : 5e-5);
  EXPECT_LT(maxof(g_t), sizeof(R) == 8 ? 1e-8 : 1e-5);
  // Safeguarded Newton in the bracket [0, 1] from the centre-line guess: measured mean 2.5 / 1.8
  // and max 5 / 4 iterations (the general solver: 5.5 and 11 on its set).
  EXPECT_LE(maxof(iters), 6);
  EXPECT_LT(mean_it, 3);
}

TYPED_TEST(SuperquadricContact, EllipsoidWarmStartAndSeparationBound) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // A step's motion (as WarmStartConvergesInTwoIterations): B moved by 0.5% of the smaller
  // semi-axis, both turned by 1e-3 rad. Touching pairs converge again in at most one Newton step
  // and match a cold start; a pair found apart is proven apart by one evaluation at its previous
  // multiplier, with a lower bound on t below the converged t by second order only.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-4, -1), ug(-3, -1);
  std::normal_distribution<double> g;
  auto move = [&](PairSpec m) {
    const double ms = std::min(min_axis(m.sa), min_axis(m.sb));
    m.xb = m.xb + 5e-3 * ms * normalized(Vec3<double>{g(rng), g(rng), g(rng)});
    m.qa = normalized(quat_from_rotvec(1e-3 * normalized(Vec3<double>{g(rng), g(rng), g(rng)})) * m.qa);
    m.qb = normalized(quat_from_rotvec(1e-3 * normalized(Vec3<double>{g(rng), g(rng), g(rng)})) * m.qb);
    return rounded<R>(m);
  };
  std::vector<PairSpec> touch, touch_moved, apart, apart_moved;
  for (int i = 0; i < 200; ++i) {
    touch.push_back(rounded<R>(make_pair(rng, std::pow(10.0, u(rng)), true, false).pair));
    touch_moved.push_back(move(touch.back()));
    apart.push_back(rounded<R>(make_pair(rng, -std::pow(10.0, ug(rng)), true, false).pair));
    apart_moved.push_back(move(apart.back()));
  }
  const SqContactOptions<R> opt{};
  const auto first = solve_on_backend<Exec, R>(touch, Method::General, opt);
  const auto again = solve_on_backend<Exec, R>(touch_moved, Method::General, opt, &first);
  const auto cold = solve_on_backend<Exec, R>(touch_moved, Method::General, opt);
  const auto same = solve_on_backend<Exec, R>(touch, Method::General, opt, &first);
  int worst = 0;
  double mean = 0;
  for (size_t i = 0; i < touch.size(); ++i) {
    worst = std::max(worst, again[i].iterations);
    mean += again[i].iterations / double(touch.size());
    EXPECT_TRUE(again[i].converged);
    EXPECT_FALSE(again[i].fallback);
    EXPECT_NEAR(again[i].overlap, cold[i].overlap, (sizeof(R) == 8 ? 1e-7 : 1e-3) * min_axis(touch[i].sa));
    EXPECT_EQ(same[i].iterations, 0);
  }
  const auto afirst = solve_on_backend<Exec, R>(apart, Method::General, opt);
  const auto awarm = solve_on_backend<Exec, R>(apart_moved, Method::General, opt, &afirst);
  // The converged t of the moved pairs (the general solver iterates to convergence for pairs apart;
  // the ellipsoid path may stop at its first evaluation's bound).
  const auto acold = solve_on_backend<Exec, R>(apart_moved, Method::GeneralNewton, opt);
  double worst_low = 0, worst_over = 0;
  int proven = 0;
  int still_apart = 0;
  for (size_t i = 0; i < apart.size(); ++i) {
    EXPECT_TRUE(acold[i].converged);
    // The move closes the smallest gaps; a pair within the precision's error of touching (t = 1
    // to 1e-9 / 2e-5) may come out either way in the two algorithms.
    const bool borderline = std::abs(acold[i].t - 1) <= (sizeof(R) == 8 ? 1e-9 : 2e-5);
    if (!borderline) {
      EXPECT_EQ(awarm[i].contact, acold[i].contact);
    }
    if (acold[i].contact || awarm[i].contact) continue;
    ++still_apart;
    if (awarm[i].iterations == 0) {
      ++proven;
      // A lower bound: never above the converged t (beyond the solver tolerance), and close to it.
      worst_over = std::max(worst_over, awarm[i].t - acold[i].t);
      worst_low = std::max(worst_low, (acold[i].t - awarm[i].t) / (acold[i].t - 1));
    }
  }
  std::cout << test::real_name<R>() << " ellipsoid warm start after a small move: touching: iterations mean " << mean
            << " max " << worst << "; apart: " << proven << " of " << still_apart
            << " proven by one evaluation, bound below t by at most " << worst_low << " of t - 1, above by "
            << worst_over << "\n";
  // Measured: touching pairs 1.45 / 0.87 iterations on average, at most 2 / 1 (double / float);
  // apart pairs 188 of 188 / 182 of 188 proven by the one evaluation, the bound at most 0.53% /
  // 0.52% of t - 1 below the converged t (the first solve was itself a bound from the centre line,
  // whose l moved one Newton step), and never above it beyond float rounding (4.8e-7).
  EXPECT_LE(worst, 2);
  EXPECT_LT(mean, 1.7);
  EXPECT_GE(proven, still_apart * 9 / 10);
  EXPECT_LE(worst_over, sizeof(R) == 8 ? 1e-9 : 1e-6);
  EXPECT_LT(worst_low, 0.02);
}

TYPED_TEST(SuperquadricContact, WarmStartConvergesInTwoIterations) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // One DEM step moves a pair by ~v dt: 1 m/s x 1e-6..1e-5 s against mm particles, i.e. well under
  // 1% of a semi-axis, and turns it by omega dt ~ 1e-3 rad. Move B by 0.5% of the smaller
  // semi-axis and turn both by 1e-3 rad; the previous solution must converge in <= 2 iterations.
  const auto& refs = references<R>();
  std::vector<PairSpec> pairs, moved;
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (size_t i = 0; i < 300; ++i) {
    const PairSpec p = refs[i].first;
    pairs.push_back(p);
    PairSpec m = p;
    const double ms = std::min(min_axis(p.sa), min_axis(p.sb));
    m.xb = m.xb + 5e-3 * ms * normalized(Vec3<double>{g(rng), g(rng), g(rng)});
    m.qa = normalized(quat_from_rotvec(1e-3 * normalized(Vec3<double>{g(rng), g(rng), g(rng)})) * m.qa);
    m.qb = normalized(quat_from_rotvec(1e-3 * normalized(Vec3<double>{g(rng), g(rng), g(rng)})) * m.qb);
    moved.push_back(rounded<R>(m));
  }
  const SqContactOptions<R> opt{};
  const auto first = solve_on_backend<Exec, R>(pairs, Method::General, opt);
  const auto again = solve_on_backend<Exec, R>(moved, Method::General, opt, &first);
  const auto cold = solve_on_backend<Exec, R>(moved, Method::General, opt);
  int worst = 0;
  double mean = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    worst = std::max(worst, again[i].iterations);
    mean += again[i].iterations / double(pairs.size());
    EXPECT_TRUE(again[i].converged);
    EXPECT_FALSE(again[i].fallback);
    // Same answer as a cold start (tolerance as in AccuracyOnRandomPairs).
    EXPECT_NEAR(again[i].overlap, cold[i].overlap, (sizeof(R) == 8 ? 1e-7 : 1e-3) * min_axis(pairs[i].sa));
  }
  std::cout << test::real_name<R>() << " warm start after a small move: iterations mean " << mean << " max " << worst
            << "\n";
  EXPECT_LE(worst, 2);
  // The unchanged pair re-solved from its own solution needs no iteration at all.
  const auto same = solve_on_backend<Exec, R>(pairs, Method::General, opt, &first);
  for (size_t i = 0; i < pairs.size(); ++i) EXPECT_EQ(same[i].iterations, 0);
}

TYPED_TEST(SuperquadricContact, FallbackIsCountedNotSilent) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // With no iterations allowed in the first attempt, Newton cannot converge from a cold start:
  // every pair must take the fallback and say so, and still give the right answer.
  const auto& refs = references<R>();
  std::vector<PairSpec> pairs;
  std::vector<double> ov;
  for (const auto& r : refs)
    if (r.second.overlap_mid > 0.03 * std::min(min_axis(r.first.sa), min_axis(r.first.sb)))
      pairs.push_back(r.first), ov.push_back(r.second.overlap_mid);
  SqContactOptions<R> opt{};
  opt.max_iterations = 0;
  const auto got = solve_on_backend<Exec, R>(pairs, Method::General, opt);
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_TRUE(got[i].fallback);
    EXPECT_TRUE(got[i].converged);
    EXPECT_TRUE(got[i].contact);
    EXPECT_NEAR(got[i].overlap, ov[i], (sizeof(R) == 8 ? 1e-7 : 1e-3) * std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb)));
  }
  // Without a fallback budget either, the result is flagged (not converged) but still returned.
  opt.fallback_iterations = 0;
  const auto none = solve_on_backend<Exec, R>(pairs, Method::General, opt);
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_TRUE(none[i].fallback);
    EXPECT_FALSE(none[i].converged);
  }
}

TYPED_TEST(SuperquadricContact, SeparatedPairsAndObbAgree) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // Pairs with a gap of 1e-3..1e-1 of the smaller semi-axis (bounding spheres usually overlap):
  // never a contact, with or without the box test; and for overlapping pairs the box test
  // changes nothing.
  std::mt19937 rng(123);
  std::uniform_real_distribution<double> u(-3, -1);
  std::vector<PairSpec> gap;
  for (int i = 0; i < 300; ++i) gap.push_back(rounded<R>(make_pair(rng, -std::pow(10.0, u(rng)), false, false).pair));
  const auto with = solve_on_backend<Exec, R>(gap, Method::General, SqContactOptions<R>{});
  const auto without = solve_on_backend<Exec, R>(gap, Method::General_NoObb, SqContactOptions<R>{});
  int rejected_by_obb = 0;
  for (size_t i = 0; i < gap.size(); ++i) {
    EXPECT_FALSE(with[i].contact);
    EXPECT_FALSE(without[i].contact);
    rejected_by_obb += with[i].iterations == 0 && !with[i].converged;
  }
  std::cout << "rejected before Newton (bounding spheres, boxes): " << rejected_by_obb << " of " << gap.size() << " separated pairs\n";
  std::vector<PairSpec> pairs;
  for (size_t i = 0; i < 200; ++i) pairs.push_back(references<R>()[i].first);
  const auto a = solve_on_backend<Exec, R>(pairs, Method::General, SqContactOptions<R>{});
  const auto b = solve_on_backend<Exec, R>(pairs, Method::General_NoObb, SqContactOptions<R>{});
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(a[i].contact, b[i].contact);
    EXPECT_EQ(a[i].overlap, b[i].overlap);
  }
}

TYPED_TEST(SuperquadricContact, BlockinessLimit) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // Measures the cold-start cost and accuracy as the blockiness grows past the supported range
  // (2..10): the numbers behind the limit stated in docs/superquadric_contact.md. Asserted up to
  // the supported limit (double 16, float 8); beyond, printed.
  for (double nb : {4.0, 8.0, 10.0, 16.0, 24.0}) {
    std::mt19937 rng(int(nb) * 7 + 1);
    std::uniform_real_distribution<double> u(-4, -1);
    std::vector<PairSpec> pairs;
    std::vector<Reference> refs;
    for (int i = 0; i < 150; ++i) {
      const RefPairCase c = make_pair(rng, std::pow(10.0, u(rng)), false, false, nb);
      pairs.push_back(rounded<R>(c.pair));
      refs.push_back(c.ref);
    }
    const auto got = solve_on_backend<Exec, R>(pairs, Method::General, SqContactOptions<R>{});
    std::vector<double> e_ov, e_n, it;
    int fb = 0, nc = 0;
    for (size_t i = 0; i < pairs.size(); ++i) {
      const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
      e_ov.push_back(std::abs(got[i].overlap - refs[i].overlap_mid) / ms);
      e_n.push_back(angle(got[i].normal, refs[i].normal_mid));
      it.push_back(got[i].iterations);
      fb += got[i].fallback;
      nc += !got[i].converged;
    }
    double mean = 0;
    for (double v : it) mean += v / it.size();
    std::cout << test::real_name<R>() << " n1 = n2 = " << nb << ": iterations mean " << mean << " max " << maxof(it)
              << ", fallbacks " << fb << ", not converged " << nc << "; overlap error / semi-axis max " << maxof(e_ov)
              << ", normal max " << maxof(e_n) << "\n";
    if (nb <= (sizeof(R) == 8 ? 16 : 8)) {
      // Measured up to n = 16 (double) / 8 (float): overlap 6.4e-8 / 1.45e-4 of the semi-axis,
      // normal 3.5e-9 / 4.1e-5 rad; bounds as in AccuracyOnRandomPairs.
      EXPECT_EQ(nc, 0);
      EXPECT_LT(maxof(e_ov), sizeof(R) == 8 ? 1e-7 : 1e-3);
      EXPECT_LT(maxof(e_n), sizeof(R) == 8 ? 2e-8 : 1.5e-4);
    }
  }
}

TYPED_TEST(SuperquadricContact, SwappingBodiesFlipsTheNormal) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  std::vector<PairSpec> pairs, swapped;
  for (size_t i = 0; i < 200; ++i) {
    const PairSpec p = references<R>()[i].first;
    pairs.push_back(p);
    swapped.push_back({p.sb, p.sa, p.xb, p.xa, p.qb, p.qa});
  }
  const auto a = solve_on_backend<Exec, R>(pairs, Method::General, SqContactOptions<R>{});
  const auto b = solve_on_backend<Exec, R>(swapped, Method::General, SqContactOptions<R>{});
  const double tov = sizeof(R) == 8 ? 1e-7 : 1e-3, tn = sizeof(R) == 8 ? 1e-6 : 3e-4;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    EXPECT_NEAR(a[i].overlap, b[i].overlap, tov * ms);
    EXPECT_LT(angle(a[i].normal, -b[i].normal), tn);
    EXPECT_NEAR(a[i].radius_a, b[i].radius_b, 1e-3 * a[i].radius_a + tov * ms);
    EXPECT_LT(norm(a[i].point - b[i].point), tov * 10 * ms);
  }
}

// ---------------------------------------------------------------- sphere, plane, drum

// The kernels of the sphere and wall tests below, as free functions (nvcc accepts no device
// lambda inside a test body).
template <class Exec, class R>
void sphere_superquadric_pairs(const Kokkos::View<R* [18], typename Exec::memory_space>& in,
                               const Kokkos::View<R* [8], typename Exec::memory_space>& out) {
  Kokkos::parallel_for(
      "sphere_sq", Kokkos::RangePolicy<Exec>(0, int(in.extent(0))), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> sb{in(i, 4), in(i, 5), in(i, 6), in(i, 7), in(i, 8)};
        const SqContactResult<R> r = sphere_superquadric_contact(
            Vec3<R>{in(i, 0), in(i, 1), in(i, 2)}, in(i, 3), sb, Vec3<R>{in(i, 9), in(i, 10), in(i, 11)},
            Quat<R>{in(i, 12), in(i, 13), in(i, 14), in(i, 15)}, SqContactOptions<R>{});
        out(i, 0) = r.contact, out(i, 1) = r.overlap, out(i, 2) = r.normal.x, out(i, 3) = r.normal.y;
        out(i, 4) = r.normal.z, out(i, 5) = r.iterations, out(i, 6) = r.fallback, out(i, 7) = r.radius_a;
      });
}

template <class Exec, class R>
void plane_and_drum_contacts(const Kokkos::View<R* [20], typename Exec::memory_space>& in,
                             const Kokkos::View<R* [4], typename Exec::memory_space>& out, const Vec3<R>& ap,
                             const Vec3<R>& ax, R drum) {
  Kokkos::parallel_for(
      "plane_drum", Kokkos::RangePolicy<Exec>(0, int(in.extent(0))), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> s{in(i, 0), in(i, 1), in(i, 2), in(i, 3), in(i, 4)};
        const Quat<R> q{in(i, 5), in(i, 6), in(i, 7), in(i, 8)};
        const Vec3<R> nrm{in(i, 15), in(i, 16), in(i, 17)};
        const SqContactResult<R> p =
            superquadric_plane_contact(s, Vec3<R>{in(i, 9), in(i, 10), in(i, 11)}, q, Vec3<R>{}, nrm);
        const SqContactResult<R> d = superquadric_drum_contact(s, Vec3<R>{in(i, 12), in(i, 13), in(i, 14)}, q, ap, ax, drum);
        out(i, 0) = p.overlap, out(i, 1) = dot(p.normal, nrm), out(i, 2) = d.overlap, out(i, 3) = d.contact;
      });
}

TYPED_TEST(SuperquadricContact, SphereAgainstSuperquadricIsExact) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // Exact construction: a surface point x_s of B with outward normal n_s; the sphere's centre at
  // x_s + (r - delta) n_s. For a convex body x_s is then the closest point, so the overlap is
  // exactly delta and the normal n_s.
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(-4, -1), ur(0.3, 2);
  std::normal_distribution<double> g;
  const int n = 300;
  std::vector<PairSpec> pairs;
  std::vector<Reference> refs;
  for (int i = 0; i < n; ++i) {
    PairSpec p;
    p.sb = random_shape(rng);
    p.qb = random_quat(rng);
    p.xb = {0.071, -0.032, 0.054};
    const double r = 2e-4 * ur(rng);
    p.sa = {r, r, r, 2, 2};
    p.qa = {1, 0, 0, 0};
    const SuperquadricShape<LD> sb = cast<LD>(p.sb);
    const Vec3<LD> xs = surface_point_along(sb, Vec3<LD>{g(rng), g(rng), g(rng)});
    const Vec3<LD> ns = rotate(cast<LD>(p.qb), normalized(gradient(sb, xs)));
    const LD delta = std::pow(10.0L, LD(u(rng))) * std::min(r, min_axis(p.sb));
    p.xa = Vec3<double>(Vec3<LD>(p.xb) + rotate(cast<LD>(p.qb), xs) + (r - delta) * ns);
    Reference ref;
    ref.overlap_mtd = double(delta);
    ref.normal_mtd = Vec3<double>(ns);
    pairs.push_back(rounded<R>(p));
    refs.push_back(ref);
  }
  Kokkos::View<R* [18], typename Exec::memory_space> in("in", n);
  Kokkos::View<R* [8], typename Exec::memory_space> out("out", n);
  auto hin = Kokkos::create_mirror_view(in);
  for (int i = 0; i < n; ++i) {
    const PairSpec& p = pairs[i];
    const double v[18] = {p.xa.x, p.xa.y, p.xa.z, p.sa.a, p.sb.a, p.sb.b, p.sb.c, p.sb.n1, p.sb.n2,
                          p.xb.x, p.xb.y, p.xb.z, p.qb.w, p.qb.x, p.qb.y, p.qb.z, 0, 0};
    for (int k = 0; k < 18; ++k) hin(i, k) = R(v[k]);
  }
  Kokkos::deep_copy(in, hin);
  sphere_superquadric_pairs<Exec>(in, out);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  std::vector<double> e_ov, e_n;
  int maxit = 0, fb = 0;
  for (int i = 0; i < n; ++i) {
    const double ms = std::min(pairs[i].sa.a, min_axis(pairs[i].sb));
    EXPECT_EQ(h(i, 0), 1);
    e_ov.push_back(std::abs(h(i, 1) - refs[i].overlap_mtd) / ms);
    e_n.push_back(angle(Vec3<double>{h(i, 2), h(i, 3), h(i, 4)}, refs[i].normal_mtd));
    maxit = std::max(maxit, int(h(i, 5)));
    fb += h(i, 6) != 0;
    EXPECT_NEAR(h(i, 7), pairs[i].sa.a, 1e-6 * pairs[i].sa.a);
  }
  std::cout << test::real_name<R>() << " sphere-superquadric vs penetration depth: overlap error / semi-axis median "
            << median(e_ov) << " max " << maxof(e_ov) << "; normal [rad] median " << median(e_n) << " max "
            << maxof(e_n) << "; iterations max " << maxit << ", fallbacks " << fb << "\n";
  // Exact formulation: errors are the solver tolerance (double) or float rounding, as above.
  EXPECT_LT(maxof(e_ov), sizeof(R) == 8 ? 1e-7 : 1e-3);
  EXPECT_LT(maxof(e_n), sizeof(R) == 8 ? 1e-7 : 3e-4);
  EXPECT_EQ(fb, 0);
}

// Plane and drum cases with references from dense surface sampling, built once (shapes and
// orientations rounded to float, so the same numbers serve both precisions).
struct WallCases {
  std::vector<SuperquadricShape<double>> shapes;
  std::vector<Quat<double>> qs;
  std::vector<Vec3<double>> xs, xd, pn;
  std::vector<double> plane_ref, drum_ref;
};
constexpr double kDrum = 0.07;
const Vec3<double> kAxis = normalized(Vec3<double>{0.1, 0.2, 1});
const WallCases& wall_cases() {
  static const WallCases w = [] {
    WallCases c;
    std::mt19937 rng(31);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> u(0, 1);
    const Vec3<double> axis = kAxis;
    for (int i = 0; i < 40; ++i) {
      const SuperquadricShape<double> s = cast<double>(cast<float>(random_shape(rng)));
      const Quat<double> q = cast<double>(cast<float>(random_quat(rng)));
      const Vec3<double> nrm = Vec3<double>(Vec3<float>(normalized(Vec3<double>{g(rng), g(rng), g(rng)})));
      // Dense surface samples (100k) in world coordinates relative to the centre.
      double lowest = 1e300;
      std::vector<Vec3<double>> surf;
      for (int k = 0; k < 100000; ++k) {
        const Vec3<double> p = rotate(q, surface_point_along(s, Vec3<double>{g(rng), g(rng), g(rng)}));
        surf.push_back(p);
        lowest = std::min(lowest, dot(p, nrm));
      }
      const double ms = min_axis(s), depth = ms * std::pow(10.0, -3 + 2 * u(rng));
      // Plane through the origin; centre at height (-lowest - depth): the sampled overlap is depth.
      const Vec3<double> x = Vec3<double>(Vec3<float>((-lowest - depth) * nrm));
      c.plane_ref.push_back(-dot(x, nrm) - lowest);
      // Drum: put the centre at radius rho so the farthest sample is at about drum + depth.
      const Vec3<double> radial = normalized(cross(axis, Vec3<double>{g(rng), g(rng), g(rng)}));
      auto farthest = [&](const Vec3<double>& cc) {
        double best = 0;
        for (const auto& p : surf) {
          const Vec3<double> r = cc + p;
          best = std::max(best, norm(r - dot(r, axis) * axis));
        }
        return best;
      };
      const double rho0 = kDrum - 3 * bounding_radius(s);
      double rho = rho0 + (kDrum + depth - farthest(rho0 * radial));
      rho += kDrum + depth - farthest(rho * radial);
      const Vec3<double> xd = Vec3<double>(Vec3<float>(rho * radial));
      c.drum_ref.push_back(farthest(xd) - kDrum);
      c.shapes.push_back(s), c.qs.push_back(q), c.xs.push_back(x), c.xd.push_back(xd), c.pn.push_back(nrm);
    }
    return c;
  }();
  return w;
}

TYPED_TEST(SuperquadricContact, PlaneAndDrumMatchDenseSampling) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const WallCases& wc = wall_cases();
  const auto& shapes = wc.shapes;
  const auto& qs = wc.qs;
  const auto& xs = wc.xs;
  const auto& xd = wc.xd;
  const auto& pn = wc.pn;
  const auto& plane_ref = wc.plane_ref;
  const auto& drum_ref = wc.drum_ref;
  const int n = int(shapes.size());
  const double drum = kDrum;
  const Vec3<double> axis_point{0, 0, 0}, axis = kAxis;
  Kokkos::View<R* [20], typename Exec::memory_space> in("in", n);
  Kokkos::View<R* [4], typename Exec::memory_space> out("out", n);
  auto hin = Kokkos::create_mirror_view(in);
  for (int i = 0; i < n; ++i) {
    const double v[20] = {shapes[i].a, shapes[i].b, shapes[i].c, shapes[i].n1, shapes[i].n2, qs[i].w, qs[i].x,
                          qs[i].y,     qs[i].z,     xs[i].x,     xs[i].y,      xs[i].z,      xd[i].x, xd[i].y,
                          xd[i].z,     pn[i].x,     pn[i].y,     pn[i].z,      0,            0};
    for (int k = 0; k < 20; ++k) hin(i, k) = R(v[k]);
  }
  Kokkos::deep_copy(in, hin);
  const Vec3<R> ap(axis_point), ax(axis);
  plane_and_drum_contacts<Exec>(in, out, ap, ax, R(drum));
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  for (int i = 0; i < n; ++i) {
    const double ms = min_axis(shapes[i]);
    // The closed form is exact and sampling can only fall short: overlap >= sampled, and 100k
    // samples on a box-like corner fall short by < 1e-3 of the semi-axis. Float: the 0.07 m
    // coordinates round to 4e-9 m (2e-5 of a 0.2 mm semi-axis).
    const double tf = sizeof(R) == 8 ? 1e-9 : 1e-4;
    EXPECT_GE(h(i, 0), plane_ref[i] - tf * ms) << i;
    EXPECT_LE(h(i, 0), plane_ref[i] + 1e-3 * ms) << i;
    EXPECT_NEAR(h(i, 1), 1, 1e-6);
    EXPECT_GE(h(i, 2), drum_ref[i] - tf * ms - 1e-6 * ms) << i;
    EXPECT_LE(h(i, 2), drum_ref[i] + 1e-3 * ms) << i;
    EXPECT_EQ(h(i, 3), drum_ref[i] > 0 ? 1 : 0);
  }
}

}  // namespace
}  // namespace tumbler
