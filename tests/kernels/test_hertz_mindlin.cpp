// The stateless Hertz–Mindlin force (kernels/physics/hertz_mindlin.hpp), rolling_torque() and the
// effective moduli, against numbers worked out by hand from the docs/physics.md formulas:
//   k_n = 4/3 Y* sqrt(R* δ),  S_n = 2 Y* sqrt(R* δ),  γ_n = −2 sqrt(5/6) β sqrt(S_n m*)
//   k_t = 8 G* sqrt(R* δ),    γ_t = −2 sqrt(5/6) β sqrt(k_t m*)
//   F_n = (k_n δ − γ_n v_n) n,  F_t = −k_t ξ − γ_t v_t, |F_t| ≤ μ|F_n| by truncating ξ.
// Each case is evaluated inside a Kokkos kernel on every backend, in float and double, and
// compared with the host reference computed in double here (independently of the kernel code).
// Tolerance: 1e-12 relative in double (a handful of roundings in a dozen flops); 2e-6 relative
// in float (float epsilon is 1.2e-7; the chain sqrt → products → truncation rescale accumulates
// ~10 roundings).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "backends.hpp"
#include "kernels/physics/contact_params.hpp"
#include "kernels/physics/hertz_mindlin.hpp"

namespace tumbler {
namespace {

template <class C>
class HertzMindlinKernel : public ::testing::Test {};
TYPED_TEST_SUITE(HertzMindlinKernel, test::AllConfigs);

using V3 = Vec3<double>;

// One call of hertz_mindlin: inputs and the outputs the kernel writes back.
template <class R>
struct HMCase {
  PairParams<R> p;
  R overlap, r_eff, m_eff, dt;
  Vec3<R> n, v_rel, xi;  // xi: in, then the updated spring
  Vec3<R> force;
  R normal_force;
};

// Host reference of the docs/physics.md formulas, in double.
struct Ref {
  V3 force, xi;
  double fn, kn, kt, gn, gt;
  bool sliding;
};
Ref reference(const PairParams<double>& p, double overlap, double r_eff, double m_eff, const V3& n, const V3& v_rel,
              const V3& xi0, double dt) {
  Ref r;
  const double s = std::sqrt(r_eff * overlap);
  r.kn = 4.0 / 3.0 * p.youngs_star * s;
  const double sn = 2.0 * p.youngs_star * s;
  r.kt = 8.0 * p.shear_star * s;
  r.gn = -2.0 * std::sqrt(5.0 / 6.0) * p.beta * std::sqrt(sn * m_eff);
  r.gt = -2.0 * std::sqrt(5.0 / 6.0) * p.beta * std::sqrt(r.kt * m_eff);
  const double vn = dot(v_rel, n);
  const V3 vt = v_rel - vn * n;
  r.fn = r.kn * overlap - r.gn * vn;
  // Spring rotated into the tangent plane with its length kept, then incremented.
  V3 proj = xi0 - dot(xi0, n) * n;
  if (norm(proj) > 0) proj = (norm(xi0) / norm(proj)) * proj;
  V3 xi = proj + dt * vt;
  V3 ft = -1.0 * (r.kt * xi + r.gt * vt);
  const double limit = p.friction * std::fabs(r.fn);
  r.sliding = norm(ft) > limit;
  if (r.sliding) {
    ft = (limit / norm(ft)) * ft;
    xi = (-1.0 / r.kt) * ft;  // the elastic spring alone carries the capped force
  }
  r.force = r.fn * n + ft;
  r.xi = xi;
  return r;
}

template <class Exec, class R>
std::vector<HMCase<R>> run_cases(const std::vector<HMCase<R>>& in) {
  Kokkos::View<HMCase<R>*, typename Exec::memory_space> d("hm_cases", in.size());
  auto h = Kokkos::create_mirror_view(d);
  for (std::size_t k = 0; k < in.size(); ++k) h(k) = in[k];
  Kokkos::deep_copy(d, h);
  Kokkos::parallel_for(
      "hm_eval", Kokkos::RangePolicy<Exec>(0, int(in.size())), KOKKOS_LAMBDA(int k) {
        HMCase<R>& c = d(k);
        Vec3<R> xi = c.xi;
        const HertzForce<R> f = hertz_mindlin(c.p, c.overlap, c.r_eff, c.m_eff, c.n, c.v_rel, xi, c.dt);
        c.xi = xi;
        c.force = f.force;
        c.normal_force = f.normal_force;
      });
  Kokkos::deep_copy(h, d);
  std::vector<HMCase<R>> out(in.size());
  for (std::size_t k = 0; k < in.size(); ++k) out[k] = h(k);
  return out;
}

template <class R>
double rel_tol() { return sizeof(R) == 8 ? 1e-12 : 2e-6; }

// Material used by all cases: Y* = 5 MPa, G* = 2 MPa, e = 0.5 (β by hand: ln 0.5 /
// sqrt(ln² 0.5 + π²) = −0.2154537619662468), μ = 0.4; R* = 0.5 mm, m* = 5 mg, δ = 10 µm.
constexpr double kBeta = -0.2154537619662468;
PairParams<double> material(double mu = 0.4) { return PairParams<double>{5e6, 2e6, kBeta, mu, 0.0}; }
constexpr double kOverlap = 1e-5, kReff = 5e-4, kMeff = 5e-6, kDt = 1e-6;

template <class R>
HMCase<R> make_case(const PairParams<double>& p, const V3& n, const V3& v, const V3& xi0) {
  HMCase<R> c{};
  c.p = PairParams<R>{R(p.youngs_star), R(p.shear_star), R(p.beta), R(p.friction), R(p.rolling_friction)};
  c.overlap = R(kOverlap); c.r_eff = R(kReff); c.m_eff = R(kMeff); c.dt = R(kDt);
  c.n = Vec3<R>(n); c.v_rel = Vec3<R>(v); c.xi = Vec3<R>(xi0);
  return c;
}

void expect_vec_near(const V3& got, const V3& want, double tol, const char* what) {
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(got[d], want[d], tol) << what << " component " << d;
}

TYPED_TEST(HertzMindlinKernel, CoefficientsByHand) {
  // The reference itself against literal numbers worked out by hand (Python, double):
  // sqrt(R* δ) = 7.0710678e-5 m, k_n = 471.40452 N/m, k_t = 1131.3708 N/m,
  // γ_n = 0.023389501 kg/s, γ_t = 0.029585639 kg/s; F_n at v_n = −0.3 m/s: 0.011730896 N.
  const Ref r = reference(material(), kOverlap, kReff, kMeff, {0, 0, 1}, {0, 0, -0.3}, {}, kDt);
  EXPECT_NEAR(r.kn, 471.40452079103164, 1e-9);
  EXPECT_NEAR(r.kt, 1131.370849898476, 1e-9);
  EXPECT_NEAR(r.gn, 0.023389501050625136, 1e-14);
  EXPECT_NEAR(r.gt, 0.029585638661950686, 1e-14);
  EXPECT_NEAR(r.fn, 0.011730895523097858, 1e-14);
}

// Normal approach along an oblique normal, damped: F = (k_n δ − γ_n v_n) n, no tangential part,
// and the spring stays zero.
TYPED_TEST(HertzMindlinKernel, NormalForceDamped) {
  using E = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const V3 n = normalized(V3{1, 2, 2});
  const V3 v = -0.3 * n;
  const auto out = run_cases<E, R>({make_case<R>(material(), n, v, {})});
  const Ref r = reference(material(), kOverlap, kReff, kMeff, n, v, {}, kDt);
  const double tol = rel_tol<R>() * std::fabs(r.fn);
  EXPECT_NEAR(out[0].normal_force, 0.011730895523097858, tol);
  expect_vec_near(V3(out[0].force), 0.011730895523097858 * n, tol, "force");
  // v_t is zero up to the rounding of v − (v·n) n, so the spring stays at ~dt · ε |v|.
  expect_vec_near(V3(out[0].xi), {}, 10 * rel_tol<R>() * kDt * 0.3, "spring");
}

// Sticking: the spring grows by v_t dt and F_t = −k_t ξ − γ_t v_t is below μ|F_n|.
TYPED_TEST(HertzMindlinKernel, TangentialSticking) {
  using E = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const V3 n{0, 0, 1}, v{0.01, -0.02, -0.1}, xi0{1e-8, 2e-8, 0};
  const auto out = run_cases<E, R>({make_case<R>(material(), n, v, xi0)});
  const Ref r = reference(material(), kOverlap, kReff, kMeff, n, v, xi0, kDt);
  ASSERT_FALSE(r.sliding);
  const V3 xi_hand{1e-8 + 0.01e-6, 2e-8 - 0.02e-6, 0};
  const V3 ft_hand = -1.0 * (r.kt * xi_hand + r.gt * V3{0.01, -0.02, 0});
  const double ftol = rel_tol<R>() * norm(r.force);
  expect_vec_near(V3(out[0].xi), xi_hand, rel_tol<R>() * norm(xi_hand), "spring");
  expect_vec_near(V3(out[0].force), r.fn * n + ft_hand, ftol, "force");
  EXPECT_LT(norm(ft_hand), 0.4 * r.fn);
}

// Sliding: the trial force −k_t ξ − γ_t v_t exceeds Coulomb's limit. The force is capped along
// the trial direction with |F_t| = μ|F_n|, and the stored spring is the one whose elastic force
// reproduces the capped force: −k_t ξ = F_t (LIGGGHTS' convention; see SlidingFrictionOpposesSlip
// for why the damping must not be folded into ξ). Also when the damped normal force is tensile
// (fast separation): the limit uses |F_n|.
TYPED_TEST(HertzMindlinKernel, CoulombTruncationKeepsSpringConsistent) {
  using E = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const V3 n = normalized(V3{0, 1, 3});
  const V3 t1 = normalized(cross(n, V3{1, 0, 0}));
  const V3 t2 = cross(n, t1);
  struct In { V3 v, xi0; };
  const std::vector<In> ins = {
      {-0.2 * n + 0.05 * t1, 2e-5 * t1 - 1e-5 * t2},  // approaching, spring beyond the limit
      {2.0 * n + 1.0 * t2, 1e-7 * t1},                // separating fast: F_n < 0, damping-driven slip
  };
  std::vector<HMCase<R>> cases;
  for (const auto& i : ins) cases.push_back(make_case<R>(material(0.4), n, i.v, i.xi0));
  const auto out = run_cases<E, R>(cases);
  for (std::size_t k = 0; k < ins.size(); ++k) {
    const Ref r = reference(material(0.4), kOverlap, kReff, kMeff, n, ins[k].v, ins[k].xi0, kDt);
    ASSERT_TRUE(r.sliding) << "case " << k;
    const V3 f(out[k].force), xi(out[k].xi);
    const double fn = out[k].normal_force;
    const V3 ft = f - dot(f, n) * n;
    const V3 vt = ins[k].v - dot(ins[k].v, n) * n;
    EXPECT_LT(dot(ft, vt), 0) << "friction opposes the slip, case " << k;
    const double scale = rel_tol<R>() * std::max(std::fabs(fn), 1e-3);
    if (k == 1) {
      EXPECT_LT(fn, 0) << "the separating case should have a tensile damped normal force";
    }
    EXPECT_NEAR(fn, r.fn, rel_tol<R>() * std::fabs(r.fn));
    EXPECT_NEAR(norm(ft), 0.4 * std::fabs(fn), 2 * scale) << "case " << k;
    expect_vec_near(ft, r.force - r.fn * n, 2 * scale, "capped force");
    // Spring consistency: −k_t ξ reproduces the capped force, and ξ is tangential.
    expect_vec_near(-r.kt * xi, ft, 4 * scale, "spring reproduces force");
    EXPECT_GT(dot(xi, vt), 0) << "a sliding spring is stretched along the slip, case " << k;
    EXPECT_NEAR(dot(xi, n), 0, 4 * rel_tol<R>() * norm(r.xi)) << "case " << k;
    expect_vec_near(xi, r.xi, 4 * rel_tol<R>() * norm(r.xi), "spring");
  }
}

// Regression (the bug fixed in hertz_mindlin.hpp): a contact that slides from its first step,
// with the tangential damping γ_t|v_t| far above μ|F_n| (early in an oblique impact), evaluated
// on two successive steps while the overlap grows (k_t ∝ sqrt(δ) doubles). Friction must oppose
// the slip on both steps. With the spring stored as ξ = −(F_t + γ_t v_t)/k_t, it pointed against
// the slip (ξ ≈ −3.6e-5 m here) and the second step's force came out +3.1e-3 N along the slip.
// The two steps of the test below in one kernel on E (free functions hold the kernels: nvcc
// accepts no device lambda inside a test body).
template <class E, class R>
Kokkos::View<R* [3], typename E::memory_space> sliding_two_steps(const PairParams<R>& p) {
  Kokkos::View<R* [3], typename E::memory_space> out("two_steps", 4);
  Kokkos::parallel_for(
      "hm_two_steps", Kokkos::RangePolicy<E>(0, 1), KOKKOS_LAMBDA(int) {
        const Vec3<R> n{0, 0, 1}, v{R(1), 0, R(-0.2)};
        Vec3<R> xi{};
        const HertzForce<R> f1 = hertz_mindlin(p, R(2e-6), R(kReff), R(kMeff), n, v, xi, R(kDt));
        store3(out, 0, f1.force);
        store3(out, 1, xi);
        const HertzForce<R> f2 = hertz_mindlin(p, R(8e-6), R(kReff), R(kMeff), n, v, xi, R(kDt));
        store3(out, 2, f2.force);
        store3(out, 3, xi);
        out(0, 2) = f1.normal_force;
        out(2, 2) = f2.normal_force;
      });
  return out;
}

TYPED_TEST(HertzMindlinKernel, SlidingFrictionOpposesSlip) {
  using E = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const PairParams<R> p{R(5e6), R(2e6), R(kBeta), R(0.4), R(0)};
  const auto out = sliding_two_steps<E, R>(p);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  for (int step = 0; step < 2; ++step) {
    const double fx = h(2 * step, 0), fn = h(2 * step, 2), xix = h(2 * step + 1, 0);
    std::printf("[measured] %s sliding step %d: F_t %.6g N (limit %.6g N), spring %.6g m\n", test::real_name<R>(), step + 1, fx,
                0.4 * fn, xix);
    EXPECT_LT(fx, 0) << "friction must oppose the slip (+x), step " << step + 1;
    EXPECT_NEAR(-fx, 0.4 * fn, rel_tol<R>() * 4 * fn) << "sliding at the Coulomb limit, step " << step + 1;
    EXPECT_GT(xix, 0) << "spring stretched along the slip, step " << step + 1;
    EXPECT_EQ(h(2 * step, 1), R(0));
  }
}

// The contact frame rotated: a spring with a normal component is rotated into the current
// tangent plane keeping its length (no tangential motion, μ large so no truncation).
TYPED_TEST(HertzMindlinKernel, SpringRotatedIntoTangentPlaneKeepsLength) {
  using E = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const V3 n = normalized(V3{0, 0.1, 1});
  const V3 xi0{3e-7, 0, 4e-7};  // |ξ0| = 5e-7, mostly along the old normal's neighbourhood
  const auto out = run_cases<E, R>({make_case<R>(material(10.0), n, {}, xi0)});
  const V3 xi(out[0].xi);
  const double tol = rel_tol<R>() * 5e-7;
  EXPECT_NEAR(norm(xi), 5e-7, 2 * tol);
  EXPECT_NEAR(dot(xi, n), 0, 2 * tol);
  const V3 proj = xi0 - dot(xi0, n) * n;
  expect_vec_near(xi, (5e-7 / norm(proj)) * proj, 2 * tol, "direction");
  // Force: elastic normal part plus −k_t ξ.
  const Ref r = reference(material(10.0), kOverlap, kReff, kMeff, n, {}, xi0, kDt);
  expect_vec_near(V3(out[0].force), r.kn * kOverlap * n - r.kt * xi, rel_tol<R>() * norm(r.force), "force");
}

// Rolling resistance: T = −μ_r R* |F_n| ω/|ω|; zero without spin or without μ_r.
template <class E, class R>
Kokkos::View<R* [3], typename E::memory_space> rolling_torques() {
  Kokkos::View<R* [3], typename E::memory_space> out("rt", 4);
  Kokkos::parallel_for(
      "rt_eval", Kokkos::RangePolicy<E>(0, 1), KOKKOS_LAMBDA(int) {
        store3(out, 0, rolling_torque(R(0.1), R(5e-4), R(2.0), Vec3<R>{1, -2, 2}));
        store3(out, 1, rolling_torque(R(0.1), R(5e-4), R(-2.0), Vec3<R>{1, -2, 2}));  // |F_n|
        store3(out, 2, rolling_torque(R(0.1), R(5e-4), R(2.0), Vec3<R>{}));
        store3(out, 3, rolling_torque(R(0), R(5e-4), R(2.0), Vec3<R>{1, -2, 2}));
      });
  return out;
}

TYPED_TEST(HertzMindlinKernel, RollingTorque) {
  using E = typename TypeParam::execution_space;
  using R = typename TypeParam::real_type;
  const auto out = rolling_torques<E, R>();
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  // By hand: μ_r R* |F_n| = 0.1 · 5e-4 · 2 = 1e-4 N m, along −ω/|ω| = −(1, −2, 2)/3.
  const V3 want{-1e-4 / 3, 2e-4 / 3, -2e-4 / 3};
  const double tol = rel_tol<R>() * 1e-4;
  for (int row = 0; row < 2; ++row)
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(h(row, d), want[d], tol) << "row " << row;
  for (int row = 2; row < 4; ++row)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(h(row, d), R(0)) << "row " << row;
}

// Effective moduli (host, double): 1/Y* = (1−ν₁²)/Y₁ + (1−ν₂²)/Y₂,
// 1/G* = 2(2−ν₁)(1+ν₁)/Y₁ + 2(2−ν₂)(1+ν₂)/Y₂.
TEST(HertzMindlinModuli, EffectiveYoungsAndShear) {
  // Equal materials, Y = 10 MPa, ν = 0.25: Y* = Y/(2(1−ν²)) = 5.3333333e6 Pa,
  // G* = Y/(4(2−ν)(1+ν)) = 1e7/8.75 = 1.1428571e6 Pa.
  EXPECT_NEAR(effective_youngs(1e7, 0.25, 1e7, 0.25), 1e7 / 1.875, 1e-6);
  EXPECT_NEAR(effective_shear(1e7, 0.25, 1e7, 0.25), 1e7 / 8.75, 1e-6);
  // Dissimilar: 10 MPa / 0.25 against 70 GPa / 0.22 (worked by hand in double).
  EXPECT_NEAR(effective_youngs(1e7, 0.25, 7e10, 0.22), 10665120.163299445, 1e-5);
  EXPECT_NEAR(effective_shear(1e7, 0.25, 7e10, 0.22), 2285390.1744781784, 1e-5);
  // Symmetric in the two materials; a rigid partner leaves Y/(1−ν²) and Y/(2(2−ν)(1+ν)).
  EXPECT_DOUBLE_EQ(effective_youngs(1e7, 0.25, 7e10, 0.22), effective_youngs(7e10, 0.22, 1e7, 0.25));
  EXPECT_DOUBLE_EQ(effective_shear(1e7, 0.25, 7e10, 0.22), effective_shear(7e10, 0.22, 1e7, 0.25));
  EXPECT_NEAR(effective_youngs(1e7, 0.25, 1e300, 0.3), 1e7 / 0.9375, 1e-6);
  EXPECT_NEAR(effective_shear(1e7, 0.25, 1e300, 0.3), 1e7 / 4.375, 1e-6);
}

}  // namespace
}  // namespace tumbler
