// Superquadric narrow phase (kernels/superquadric_contact.hpp), run inside parallel_for on every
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
#include "kernels/superquadric_contact.hpp"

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
// step when none improves, down to 1e-15 rad (or 20000 evaluations).
template <class F>
Vec3<LD> maximise_on_sphere(F phi, Vec3<LD> n, LD step) {
  LD best = phi(n);
  Vec3<LD> e1, e2;
  tangent_basis(n, e1, e2);
  int evals = 0;
  while (step > 1e-15L && evals < 20000) {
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
std::vector<Vec3<LD>> fibonacci_sphere(int n) {
  std::vector<Vec3<LD>> v;
  const LD ga = 2.39996322972865332L;
  for (int i = 0; i < n; ++i) {
    const LD z = 1 - (2 * i + 1) / LD(n), r = std::sqrt(1 - z * z);
    v.push_back({r * std::cos(ga * i), r * std::sin(ga * i), z});
  }
  return v;
}

struct Reference {
  double t = 0;               // midway scaling factor
  double overlap_mid = 0;     // overlap along the midway normal (same definition as the solver)
  Vec3<double> normal_mid{};  // B -> A
  double overlap_mtd = 0;     // penetration depth
  Vec3<double> normal_mtd{};  // B -> A
  double consistency = 0;     // |c_A + t p_A - (c_B + t p_B)|: accuracy of the reference itself
};

// Distance along dir from x to the surface of a body (bisection on its gauge; x inside or outside).
LD surface_distance(const SuperquadricShape<LD>& s, const Quat<LD>& q, const Vec3<LD>& c, const Vec3<LD>& x,
                    const Vec3<LD>& dir) {
  auto phi = [&](LD t) { return gauge(s, rotate_inv(q, x + t * dir - c)) - 1; };
  const LD r = 4 * bounding_radius(s);
  LD lo = -r, hi = r;  // the gauge is convex along the line and phi(-r) ... may be > 0; walk in from the far end
  // The root we want is the exit point in +dir: phi(hi) > 0 and phi is increasing beyond the
  // line's minimum; bracket [tmin, hi] with tmin the minimiser of phi (golden section).
  LD a = -r, b = r;
  for (int i = 0; i < 200; ++i) {
    const LD m1 = a + (b - a) * 0.381966L, m2 = a + (b - a) * 0.618034L;
    if (phi(m1) < phi(m2)) b = m2; else a = m1;
  }
  lo = 0.5L * (a + b);
  for (int i = 0; i < 200; ++i) {
    const LD m = 0.5L * (lo + hi);
    (phi(m) > 0 ? hi : lo) = m;
  }
  return 0.5L * (lo + hi);
}

Reference reference(const PairSpec& p) {
  RefPair rp{cast<LD>(p.sa), cast<LD>(p.sb), cast<LD>(p.qa), cast<LD>(p.qb),
             Vec3<LD>(p.xb) - Vec3<LD>(p.xa)};
  Reference out;
  // Midway: maximise d.n / h_K(n) (quasi-concave on d.n > 0: one maximum), from the centre line.
  auto ratio = [&](const Vec3<LD>& n) { return dot(rp.d, n) / rp.hk(n); };
  const Vec3<LD> ns = maximise_on_sphere(ratio, normalized(rp.d), 0.2L);
  const LD t = ratio(ns);
  out.t = double(t);
  const Vec3<LD> xa = Vec3<LD>(p.xa), xb = Vec3<LD>(p.xb);
  const Vec3<LD> pa = xa + t * rotate(rp.qa, support(rp.sa, rotate_inv(rp.qa, ns)).point);
  const Vec3<LD> pb = xb + t * rotate(rp.qb, support(rp.sb, rotate_inv(rp.qb, -ns)).point);
  out.consistency = double(norm(pa - pb));
  const Vec3<LD> xm = 0.5L * (pa + pb);
  // Along +ns from xm we leave A (its outward normal there is ns); along -ns we leave B.
  const LD sa = surface_distance(rp.sa, rp.qa, xa, xm, ns), sb = surface_distance(rp.sb, rp.qb, xb, xm, -ns);
  out.overlap_mid = double(sa + sb);
  out.normal_mid = Vec3<double>(-ns);
  // Penetration depth: min_n h_K(n) - d.n, from the midway normal and from coarse samples.
  auto depth = [&](const Vec3<LD>& n) { return -(rp.hk(n) - dot(rp.d, n)); };
  Vec3<LD> best = ns;
  LD bv = depth(ns);
  for (const auto& n : fibonacci_sphere(300))
    if (depth(n) > bv) bv = depth(n), best = n;
  Vec3<LD> nm = maximise_on_sphere(depth, best, 0.05L);
  const Vec3<LD> nm2 = maximise_on_sphere(depth, ns, 0.05L);
  if (depth(nm2) > depth(nm)) nm = nm2;
  out.overlap_mtd = double(-depth(nm));
  out.normal_mtd = Vec3<double>(-nm);
  return out;
}

// Random unit quaternion (uniform on SO(3)).
Quat<double> random_quat(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return normalized(Quat<double>{g(rng), g(rng), g(rng), g(rng)});
}
// Semi-axes with aspect ratio up to 5:1 (log-uniform in [1, 5] times a base of 1 mm), blockiness
// in [2, 8]: a quarter integer (fast path), a tenth ellipsoids.
SuperquadricShape<double> random_shape(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto axis = [&] { return 1e-3 * std::pow(5.0, u(rng)); };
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

// B placed along a random direction u at the touching distance minus target / (n0.u), n0 the
// normal at touch, so that the penetration depth is close to the target (first order).
PairSpec make_pair(std::mt19937& rng, double target_fraction, bool ellipsoids = false) {
  PairSpec p;
  p.sa = random_shape(rng);
  p.sb = random_shape(rng);
  if (ellipsoids) p.sa.n1 = p.sa.n2 = p.sb.n1 = p.sb.n2 = 2;
  p.qa = random_quat(rng);
  p.qb = random_quat(rng);
  p.xa = {0.071, -0.032, 0.054};  // inside a 0.14 m drum: float positions carry ~4e-9 m rounding
  std::normal_distribution<double> g;
  const Vec3<LD> u = normalized(Vec3<LD>{g(rng), g(rng), g(rng)});
  RefPair rp{cast<LD>(p.sa), cast<LD>(p.sb), cast<LD>(p.qa), cast<LD>(p.qb), u};
  auto ratio = [&](const Vec3<LD>& n) { return dot(u, n) / rp.hk(n); };
  const Vec3<LD> n0 = maximise_on_sphere(ratio, u, 0.2L);
  const LD d0 = 1 / ratio(n0);  // touching distance along u
  const LD target = target_fraction * std::min(min_axis(p.sa), min_axis(p.sb));
  const LD dist = d0 - target / dot(n0, u);
  p.xb = p.xa + Vec3<double>(dist * u);
  return p;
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
  Vec3<double> normal, point, warm_point;
  double warm_lambda;
  int iterations;
};

enum class Method { General, PerramWertheim, General_NoObb };

// Solves every pair on Exec in precision R; warm (optional) gives per-pair warm starts.
template <class Exec, class R>
std::vector<SolverOut> solve_on_backend(const std::vector<PairSpec>& pairs, Method method,
                                        const SqContactOptions<R>& opt, const std::vector<SolverOut>* warm = nullptr) {
  const int n = int(pairs.size());
  Kokkos::View<R* [28], typename Exec::memory_space> in("in", n);
  Kokkos::View<R* [20], typename Exec::memory_space> out("out", n);
  auto hin = Kokkos::create_mirror_view(in);
  for (int i = 0; i < n; ++i) {
    const PairSpec& p = pairs[i];
    const double v[28] = {p.sa.a, p.sa.b, p.sa.c, p.sa.n1, p.sa.n2, p.sb.a, p.sb.b, p.sb.c, p.sb.n1, p.sb.n2,
                          p.xa.x, p.xa.y, p.xa.z, p.xb.x, p.xb.y, p.xb.z, p.qa.w, p.qa.x, p.qa.y, p.qa.z,
                          p.qb.w, p.qb.x, p.qb.y, p.qb.z, 0,      0,      0,      0};
    for (int k = 0; k < 28; ++k) hin(i, k) = R(v[k]);
    if (warm) {
      const SolverOut& w = (*warm)[i];
      hin(i, 24) = R(w.warm_point.x), hin(i, 25) = R(w.warm_point.y), hin(i, 26) = R(w.warm_point.z);
      hin(i, 27) = R(w.warm_lambda);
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
        w.point = {in(i, 24), in(i, 25), in(i, 26)};
        w.lambda = in(i, 27);
        SqContactResult<R> r;
        if (method == Method::PerramWertheim) {
          r = ellipsoid_contact_perram_wertheim(sa, xa, qa, sb, xb, qb);
        } else {
          SqContactOptions<R> o = opt;
          if (method == Method::General_NoObb) o.use_obb = false;
          r = superquadric_contact(sa, xa, qa, sb, xb, qb, o, w);
        }
        const R v[20] = {R(r.contact), R(r.converged), R(r.fallback), r.overlap, r.scale, r.radius_a, r.radius_b,
                         r.normal.x, r.normal.y, r.normal.z, r.point.x, r.point.y, r.point.z, r.warm.point.x,
                         r.warm.point.y, r.warm.point.z, r.warm.lambda, R(r.iterations), 0, 0};
        for (int k = 0; k < 20; ++k) out(i, k) = v[k];
      });
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  std::vector<SolverOut> res(n);
  for (int i = 0; i < n; ++i) {
    SolverOut& s = res[i];
    s.contact = h(i, 0) != 0, s.converged = h(i, 1) != 0, s.fallback = h(i, 2) != 0;
    s.overlap = h(i, 3), s.t = h(i, 4), s.radius_a = h(i, 5), s.radius_b = h(i, 6);
    s.normal = {h(i, 7), h(i, 8), h(i, 9)}, s.point = {h(i, 10), h(i, 11), h(i, 12)};
    s.warm_point = {h(i, 13), h(i, 14), h(i, 15)}, s.warm_lambda = h(i, 16);
    s.iterations = int(h(i, 17));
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
// semi-axis of the pair.
struct AccuracySet {
  std::vector<PairSpec> pairs;
};
const AccuracySet& accuracy_set() {
  static const AccuracySet set = [] {
    AccuracySet s;
    std::mt19937 rng(20240601);
    std::uniform_real_distribution<double> u(-4, -1);
    for (int i = 0; i < 1000; ++i) s.pairs.push_back(make_pair(rng, std::pow(10.0, u(rng))));
    return s;
  }();
  return set;
}
// References for the pairs as rounded to R (cached per precision).
template <class R>
const std::vector<std::pair<PairSpec, Reference>>& references() {
  static const std::vector<std::pair<PairSpec, Reference>> refs = [] {
    std::vector<std::pair<PairSpec, Reference>> v;
    for (const auto& p : accuracy_set().pairs) {
      const PairSpec q = rounded<R>(p);
      v.emplace_back(q, reference(q));
    }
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
  std::vector<double> e_ov, e_n, m_ov, m_n, iters, ref_cons, target;
  int fallbacks = 0, missed = 0, not_conv = 0;
  for (size_t i = 0; i < refs.size(); ++i) {
    const Reference& ref = refs[i].second;
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    const SolverOut& s = got[i];
    ref_cons.push_back(ref.consistency / ms);
    target.push_back(ref.overlap_mtd / ms);
    if (!s.contact) ++missed;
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
     << " pairs, penetration depth / smaller semi-axis in [" << *std::min_element(target.begin(), target.end())
     << ", " << maxof(target) << "]\n"
     << "  solver vs midway reference: overlap error / smaller semi-axis median " << median(e_ov) << " max "
     << maxof(e_ov) << "; normal angle [rad] median " << median(e_n) << " max " << maxof(e_n) << "\n"
     << "  midway vs penetration depth: relative overlap difference median " << median(m_ov) << " max "
     << maxof(m_ov) << "; normal angle [rad] median " << median(m_n) << " max " << maxof(m_n) << "\n"
     << "  Newton iterations (cold start) mean " << mean_it << " max " << maxof(iters) << "; fallbacks " << fallbacks
     << ", not converged " << not_conv << ", contacts missed " << missed << "\n"
     << "  reference self-consistency / smaller semi-axis: max " << maxof(ref_cons) << "\n";
  std::cout << os.str();
  this->RecordProperty("overlap_error_median", std::to_string(median(e_ov)));
  this->RecordProperty("overlap_error_max", std::to_string(maxof(e_ov)));
  this->RecordProperty("normal_error_median", std::to_string(median(e_n)));
  this->RecordProperty("normal_error_max", std::to_string(maxof(e_n)));
  this->RecordProperty("iterations_mean", std::to_string(mean_it));
  this->RecordProperty("iterations_max", std::to_string(maxof(iters)));
  // Every pair overlaps: none may be missed, and the reference is accurate to ~1e-12.
  EXPECT_EQ(missed, 0);
  EXPECT_LT(maxof(ref_cons), 1e-9);
  // Solver against the same definition: double converges to tolerance 1e-9, which bounds the
  // overlap error to ~1e-9 x size; float is limited by the rounding of the centres (~4e-9 m on a
  // 0.07 m coordinate, i.e. ~2e-5 of a 0.2 mm semi-axis) and of G near 1 (~1e-7).
  const double tov = sizeof(R) == 8 ? 1e-7 : 3e-3, tn = sizeof(R) == 8 ? 1e-6 : 3e-2;
  EXPECT_LT(maxof(e_ov), tov);
  EXPECT_LT(maxof(e_n), tn);
  EXPECT_LT(median(e_ov), tov / 10);
  EXPECT_LT(median(e_n), tn / 10);
  // Midway definition vs penetration depth: they agree at first order in the overlap; at 10% of
  // the smaller semi-axis with 5:1 aspect ratios the midway overlap differs by up to the measured
  // amounts (docs/superquadric_contact.md).
  EXPECT_LT(median(m_ov), 0.05);
  EXPECT_LT(median(m_n), 0.05);
  // Bounded work: the cap is 16 + 32 iterations; cold starts average a handful.
  EXPECT_LE(maxof(iters), 48);
  EXPECT_LT(mean_it, 10);
  EXPECT_LE(fallbacks, int(refs.size() / 50));
}

TYPED_TEST(SuperquadricContact, EllipsoidsMatchPerramWertheim) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-4, -1);
  std::vector<PairSpec> pairs;
  for (int i = 0; i < 300; ++i) pairs.push_back(rounded<R>(make_pair(rng, std::pow(10.0, u(rng)), true)));
  const auto gen = solve_on_backend<Exec, R>(pairs, Method::General, SqContactOptions<R>{});
  const auto pw = solve_on_backend<Exec, R>(pairs, Method::PerramWertheim, SqContactOptions<R>{});
  std::vector<double> e_ov, e_n, e_t;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    EXPECT_TRUE(pw[i].contact && pw[i].converged);
    EXPECT_TRUE(gen[i].contact && gen[i].converged);
    e_ov.push_back(std::abs(gen[i].overlap - pw[i].overlap) / ms);
    e_n.push_back(angle(gen[i].normal, pw[i].normal));
    e_t.push_back(std::abs(gen[i].t - pw[i].t));
  }
  std::cout << test::real_name<R>() << " ellipsoids, general vs Perram-Wertheim: overlap error / semi-axis median "
            << median(e_ov) << " max " << maxof(e_ov) << "; normal [rad] median " << median(e_n) << " max "
            << maxof(e_n) << "; |t - t_PW| max " << maxof(e_t) << "\n";
  // Same quantity by two algorithms: agreement to the solver tolerance (double) or to the float
  // rounding of the relative geometry (float), as in AccuracyOnRandomPairs.
  const double tov = sizeof(R) == 8 ? 1e-7 : 3e-3, tn = sizeof(R) == 8 ? 1e-6 : 3e-2;
  EXPECT_LT(maxof(e_ov), tov);
  EXPECT_LT(maxof(e_n), tn);
  EXPECT_LT(maxof(e_t), sizeof(R) == 8 ? 1e-9 : 1e-4);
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
    EXPECT_NEAR(again[i].overlap, cold[i].overlap, (sizeof(R) == 8 ? 1e-7 : 3e-3) * min_axis(pairs[i].sa));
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
  // With no iterations allowed, Newton cannot converge from a cold start: every pair must say so
  // (fallback and not converged), and deep contacts must still be reported, from the best point.
  const auto& refs = references<R>();
  std::vector<PairSpec> pairs;
  std::vector<double> ov;
  for (const auto& r : refs)
    if (r.second.overlap_mtd > 0.03 * std::min(min_axis(r.first.sa), min_axis(r.first.sb)))
      pairs.push_back(r.first), ov.push_back(r.second.overlap_mid);
  SqContactOptions<R> opt{};
  opt.max_iterations = 0;
  const auto got = solve_on_backend<Exec, R>(pairs, Method::General, opt);
  int contacts = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_TRUE(got[i].fallback);
    EXPECT_FALSE(got[i].converged);
    contacts += got[i].contact;
  }
  // The centre-line point is inside both bodies for most deep overlaps (measured: all of them).
  EXPECT_GE(contacts, int(0.9 * pairs.size()));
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
  for (int i = 0; i < 300; ++i) gap.push_back(rounded<R>(make_pair(rng, -std::pow(10.0, u(rng)))));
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
  const double tov = sizeof(R) == 8 ? 1e-7 : 3e-3, tn = sizeof(R) == 8 ? 1e-6 : 3e-2;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double ms = std::min(min_axis(pairs[i].sa), min_axis(pairs[i].sb));
    EXPECT_NEAR(a[i].overlap, b[i].overlap, tov * ms);
    EXPECT_LT(angle(a[i].normal, -b[i].normal), tn);
    EXPECT_NEAR(a[i].radius_a, b[i].radius_b, 1e-3 * a[i].radius_a + tov * ms);
    EXPECT_LT(norm(a[i].point - b[i].point), tov * 10 * ms);
  }
}

// ---------------------------------------------------------------- sphere, plane, drum

TYPED_TEST(SuperquadricContact, SphereAgainstSuperquadricIsExact) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  // A sphere's penetration depth is r - (signed distance of its centre), what the fast path
  // computes; the reference is the support-function penetration depth with the sphere as a
  // superquadric (a = b = c = r, n = 2).
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(-4, -1), ur(0.3, 2);
  const int n = 300;
  std::vector<PairSpec> pairs;
  std::vector<Reference> refs;
  for (int i = 0; i < n; ++i) {
    PairSpec p = make_pair(rng, std::pow(10.0, u(rng)));
    const double r = 1e-3 * ur(rng);
    p.sa = {r, r, r, 2, 2};
    p.qa = {1, 0, 0, 0};
    // Re-place along the same direction for the new sphere: reuse make_pair's logic by moving B.
    RefPair rp{cast<LD>(p.sa), cast<LD>(p.sb), cast<LD>(p.qa), cast<LD>(p.qb), normalized(Vec3<LD>(p.xb - p.xa))};
    auto ratio = [&](const Vec3<LD>& m) { return dot(rp.d, m) / rp.hk(m); };
    const Vec3<LD> n0 = maximise_on_sphere(ratio, rp.d, 0.2L);
    const LD target = std::pow(10.0L, LD(u(rng))) * std::min(r, min_axis(p.sb));
    p.xb = p.xa + Vec3<double>((1 / ratio(n0) - target / dot(n0, rp.d)) * rp.d);
    p = rounded<R>(p);
    pairs.push_back(p);
    refs.push_back(reference(p));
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
  Kokkos::parallel_for(
      "sphere_sq", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> sb{in(i, 4), in(i, 5), in(i, 6), in(i, 7), in(i, 8)};
        const SqContactResult<R> r = sphere_superquadric_contact(
            Vec3<R>{in(i, 0), in(i, 1), in(i, 2)}, in(i, 3), sb, Vec3<R>{in(i, 9), in(i, 10), in(i, 11)},
            Quat<R>{in(i, 12), in(i, 13), in(i, 14), in(i, 15)}, SqContactOptions<R>{});
        out(i, 0) = r.contact, out(i, 1) = r.overlap, out(i, 2) = r.normal.x, out(i, 3) = r.normal.y;
        out(i, 4) = r.normal.z, out(i, 5) = r.iterations, out(i, 6) = r.fallback, out(i, 7) = r.radius_a;
      });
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
  EXPECT_LT(maxof(e_ov), sizeof(R) == 8 ? 1e-7 : 3e-3);
  EXPECT_LT(maxof(e_n), sizeof(R) == 8 ? 1e-5 : 3e-2);
  EXPECT_EQ(fb, 0);
}

TYPED_TEST(SuperquadricContact, PlaneAndDrumMatchDenseSampling) {
  using Exec = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  std::mt19937 rng(31);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 60;
  const double drum = 0.07;
  const Vec3<double> axis_point{0, 0, 0}, axis = normalized(Vec3<double>{0.1, 0.2, 1});
  std::vector<SuperquadricShape<double>> shapes;
  std::vector<Quat<double>> qs;
  std::vector<Vec3<double>> xs, xd, pn;
  std::vector<double> plane_ref, drum_ref;
  for (int i = 0; i < n; ++i) {
    const SuperquadricShape<double> s = cast<double>(cast<R>(random_shape(rng)));
    const Quat<double> q = cast<double>(cast<R>(random_quat(rng)));
    const Vec3<double> nrm = normalized(Vec3<double>{g(rng), g(rng), g(rng)});
    // Dense surface samples (200k) in world coordinates relative to the centre.
    double lowest = 1e300;
    std::vector<Vec3<double>> surf;
    for (int k = 0; k < 200000; ++k) {
      const Vec3<double> p = rotate(q, surface_point_along(s, Vec3<double>{g(rng), g(rng), g(rng)}));
      surf.push_back(p);
      lowest = std::min(lowest, dot(p, nrm));
    }
    const double ms = min_axis(s), depth = ms * std::pow(10.0, -3 + 2 * u(rng));
    // Plane through the origin; centre at height (-lowest - depth): the sampled overlap is depth.
    const Vec3<double> c = Vec3<double>(Vec3<R>((-lowest - depth) * nrm));
    plane_ref.push_back(-dot(c, nrm) - lowest);
    // Drum: put the centre at radius rho so the farthest sample is at drum + depth.
    const Vec3<double> radial = normalized(cross(axis, Vec3<double>{g(rng), g(rng), g(rng)}));
    const double rho0 = drum - 3 * bounding_radius(s);
    auto farthest = [&](double rho) {
      double best = 0;
      const Vec3<double> cc = rho * radial;
      for (const auto& p : surf) {
        const Vec3<double> r = cc + p;
        best = std::max(best, norm(r - dot(r, axis) * axis));
      }
      return best;
    };
    double rho = rho0 + (drum + depth - farthest(rho0));
    rho += drum + depth - farthest(rho);
    const Vec3<double> cd = Vec3<double>(Vec3<R>(rho * radial));
    const double reach = [&] {
      double best = 0;
      for (const auto& p : surf) {
        const Vec3<double> r = cd + p;
        best = std::max(best, norm(r - dot(r, axis) * axis));
      }
      return best;
    }();
    drum_ref.push_back(reach - drum);
    shapes.push_back(s), qs.push_back(q), xs.push_back(c), xd.push_back(cd), pn.push_back(nrm);
  }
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
  Kokkos::parallel_for(
      "plane_drum", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const SuperquadricShape<R> s{in(i, 0), in(i, 1), in(i, 2), in(i, 3), in(i, 4)};
        const Quat<R> q{in(i, 5), in(i, 6), in(i, 7), in(i, 8)};
        const Vec3<R> nrm{in(i, 15), in(i, 16), in(i, 17)};
        const SqContactResult<R> p =
            superquadric_plane_contact(s, Vec3<R>{in(i, 9), in(i, 10), in(i, 11)}, q, Vec3<R>{}, nrm);
        const SqContactResult<R> d =
            superquadric_drum_contact(s, Vec3<R>{in(i, 12), in(i, 13), in(i, 14)}, q, ap, ax, R(drum));
        out(i, 0) = p.overlap, out(i, 1) = dot(p.normal, nrm), out(i, 2) = d.overlap, out(i, 3) = d.contact;
      });
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  for (int i = 0; i < n; ++i) {
    const double ms = min_axis(shapes[i]);
    // The closed form is exact and sampling can only fall short: overlap >= sampled, and 200k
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
