// The opening pass in blocks (kernels/engine/opening_pass.hpp, OpeningPass::block): host backends
// turn a block of superquadrics side by side with the free rotor's polynomials. It must give the
// per-particle pass's bits for every particle: in whole blocks of superquadrics, in blocks that
// hold a sphere, in the tail block, and in a block where one body turns beyond the polynomials'
// range (half angle >= 0.03 rad over the step), which falls back to the general step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "backends.hpp"
#include "core/exec_traits.hpp"
#include "kernels/engine/opening_pass.hpp"

namespace tumbler {
namespace {

template <class C>
class OpeningBlocks : public ::testing::Test {};
TYPED_TEST_SUITE(OpeningBlocks, test::AllConfigs);

// The two ways to run the pass (functors: nvcc takes no extended lambda inside a test body).
template <class Pass>
struct EachParticle {
  Pass pass;
  KOKKOS_INLINE_FUNCTION void operator()(int i) const { pass(i); }
};
template <class Pass>
struct EachBlock {
  Pass pass;
  int n;
  KOKKOS_INLINE_FUNCTION void operator()(int b) const { pass.block(b, n); }
};

template <class R>
SpeciesParams<R> body(int shape, double i0, double i1, double i2, double mass) {
  SpeciesParams<R> s;
  s.shape = shape;
  s.mass = R(mass);
  s.inv_mass = R(1 / mass);
  const double in[3] = {i0, i1, i2};
  for (int k = 0; k < 3; ++k) { s.inertia[k] = R(in[k]); s.inv_inertia[k] = R(1 / in[k]); }
  return s;
}

TYPED_TEST(OpeningBlocks, BlocksGiveTheParticlePassBits) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  using Pass = OpeningPass<R, E, true>;
  // Blocks are the host backends' shape; a device runs the pass particle by particle.
  if constexpr (exec_is_device<E>()) GTEST_SKIP() << "host backends only";
  constexpr int W = Pass::kLanes;
  // 8 blocks and a tail of 5: blocks 0-3 superquadrics only, block 4 holds a sphere, block 6 one
  // fast spinner (omega 2e4 rad/s: half angle ~ 0.1 rad at dt = 1e-5 s), the tail superquadrics.
  const int n = 8 * W + 5;
  Kokkos::View<SpeciesParams<R>*, typename E::memory_space> sp("sp", 3);
  auto sph = Kokkos::create_mirror_view(sp);
  sph(0) = body<R>(kSuperquadric, 2.0e-9, 0.8e-9, 2.0e-9, 1e-5);  // prolate along y
  sph(1) = body<R>(kSuperquadric, 1.1e-9, 2.0e-9, 1.1e-9, 1e-5);  // oblate
  sph(2) = body<R>(kSphere, 1.5e-9, 1.5e-9, 1.5e-9, 1e-5);
  Kokkos::deep_copy(sp, sph);
  Kokkos::View<int*, typename E::memory_space> species("species", n);
  Kokkos::View<Position* [3], typename E::memory_space> x("x", n);
  Kokkos::View<R* [3], typename E::memory_space> v("v", n), w("w", n), f("f", n), t("t", n);
  Kokkos::View<R* [4], typename E::memory_space> q("q", n);
  auto hs = Kokkos::create_mirror_view(species);
  auto hx = Kokkos::create_mirror_view(x);
  auto hv = Kokkos::create_mirror_view(v), hw = Kokkos::create_mirror_view(w), hf = Kokkos::create_mirror_view(f),
       ht = Kokkos::create_mirror_view(t);
  auto hq = Kokkos::create_mirror_view(q);
  std::mt19937 g(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < n; ++i) {
    hs(i) = (i == 4 * W + 3) ? 2 : i % 2;
    const Quat<double> qi = quat_axis_angle(Vec3<double>{u(g), u(g), u(g)}, M_PI * u(g));
    hq(i, 0) = R(qi.w); hq(i, 1) = R(qi.x); hq(i, 2) = R(qi.y); hq(i, 3) = R(qi.z);
    const double spin = (i == 6 * W + 2) ? 2e4 : 300;
    for (int d = 0; d < 3; ++d) {
      hx(i, d) = 0.01 * u(g);
      hv(i, d) = R(0.5 * u(g));
      hw(i, d) = R(spin * u(g));
      hf(i, d) = R(1e-4 * u(g));
      ht(i, d) = R(1e-9 * u(g));
    }
  }
  Kokkos::deep_copy(species, hs);
  auto fresh = [&](auto& xv, auto& vv, auto& wv, auto& fv, auto& tv, auto& qv) {
    xv = decltype(x)("x", n); vv = decltype(v)("v", n); wv = decltype(w)("w", n);
    fv = decltype(f)("f", n); tv = decltype(t)("t", n); qv = decltype(q)("q", n);
    Kokkos::deep_copy(xv, hx); Kokkos::deep_copy(vv, hv); Kokkos::deep_copy(wv, hw);
    Kokkos::deep_copy(fv, hf); Kokkos::deep_copy(tv, ht); Kokkos::deep_copy(qv, hq);
  };
  decltype(x) xa, xb;
  decltype(v) va, vb, wa, wb, fa, fb, ta, tb;
  decltype(q) qa, qb;
  fresh(xa, va, wa, fa, ta, qa);
  fresh(xb, vb, wb, fb, tb, qb);
  const R dt = R(1e-5), half = R(0.5) * dt;
  const Pass one{xa, va, wa, fa, ta, qa, species, sp, dt, half};
  const Pass blocks{xb, vb, wb, fb, tb, qb, species, sp, dt, half};
  Kokkos::parallel_for(Kokkos::RangePolicy<E>(0, n), EachParticle<Pass>{one});
  Kokkos::parallel_for(Kokkos::RangePolicy<E>(0, (n + W - 1) / W), EachBlock<Pass>{blocks, n});
  Kokkos::fence();
  auto same = [](auto a, auto b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  auto cxa = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xa), cxb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xb);
  auto cva = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), va), cvb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), vb);
  auto cwa = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wa), cwb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wb);
  auto cqa = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), qa), cqb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), qb);
  auto cfb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fb), ctb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), tb);
  int turned = 0;
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      EXPECT_TRUE(same(cxa(i, d), cxb(i, d))) << "x, particle " << i;
      EXPECT_TRUE(same(cva(i, d), cvb(i, d))) << "v, particle " << i;
      EXPECT_TRUE(same(cwa(i, d), cwb(i, d))) << "omega, particle " << i;
      EXPECT_EQ(cfb(i, d), R(0));
      EXPECT_EQ(ctb(i, d), R(0));
    }
    for (int c = 0; c < 4; ++c) EXPECT_TRUE(same(cqa(i, c), cqb(i, c))) << "q, particle " << i;
    turned += cqb(i, 0) != hq(i, 0) ? 1 : 0;
  }
  EXPECT_GE(turned, n - 2);  // every superquadric turned (and the sphere kept its orientation)
}

}  // namespace
}  // namespace tumbler
