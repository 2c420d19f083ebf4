// Tests analysis/axial_segregation.hpp (thesis eq. 4.1) on configurations with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "analysis/axial_segregation.hpp"
#include "core/error.hpp"
#include "synthetic_beds.hpp"

using namespace tumbler;
using namespace tumbler::analysis;

namespace {
DrumGeometry drum() { return DrumGeometry{{0.1, -0.2, 0.3}, {0, 1, 0}, 0.05, 0.4}; }
const DrumFrame kFrame(drum(), {0, 0, -9.81});
}  // namespace

// Uniform random mixture: n_k ~ Poisson(lambda = N_s/M) (binomial, nearly), so
// E|n_k/lambda - 1| = sqrt(2/(pi lambda)) and E[Delta] = sqrt(2M/(pi N_s)) = 0.056 here.
// Delta is a mean of M = 100 such terms, its relative spread ~ 0.76/sqrt(100) = 8 %; the band
// E (1 ± 0.3) is ~4 standard deviations on each side (and the seed is fixed).
TEST(AxialSegregation, UniformMixtureWithinPoissonBound) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> z(0, drum().length);
  const int ns = 20000, nl = 2500, M = 100;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  for (int i = 0; i < ns + nl; ++i) {
    const auto xy = synth::uniform_in_disc(rng, drum().radius);
    p.push_back(synth::world_point(kFrame, z(rng), xy[0], xy[1]));
    s.push_back(i < ns ? 0 : 1);
  }
  const AxialSegregation a = axial_segregation(p, s, 0, drum(), M);
  const double expected = std::sqrt(2.0 * M / (M_PI * ns));
  std::printf("[measured] uniform mixture: Delta %.4f, Poisson expectation %.4f (ratio %.3f)\n", a.ratio, expected, a.ratio / expected);
  EXPECT_NEAR(a.ratio, expected, 0.3 * expected);
  EXPECT_NEAR(a.mean_small_per_length, ns / drum().length, 1e-9);
}

// Small particles only in every other band of 10 bins, equally many per occupied bin: half
// the bins hold 2 C_s, half hold 0, so Delta = (1/2)(1) + (1/2)(1) = 1 exactly (to rounding).
TEST(AxialSegregation, AlternatingPureBandsGiveOne) {
  const int M = 100;
  const double l = drum().length;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  for (int k = 0; k < M; ++k) {
    const bool small_band = (k / 10) % 2 == 0;
    for (int j = 0; j < 7; ++j) {
      p.push_back(synth::world_point(kFrame, (k + (j + 0.5) / 7) * l / M, 0.01, -0.02));
      s.push_back(small_band ? 0 : 1);
    }
  }
  EXPECT_NEAR(axial_segregation(p, s, 0, drum(), M).ratio, 1.0, 1e-12);
  // Swapping the roles: the large particles' bands are pure too.
  EXPECT_NEAR(axial_segregation(p, s, 1, drum(), M).ratio, 1.0, 1e-12);
}

// Hand-computed: M = 4, small counts (2, 0, 1, 1), N_s = 4: terms |n M/N_s - 1| = 1, 1, 0, 0,
// Delta = 2/4. Every small particle in one bin: Delta = 2 (1 - 1/M), the maximum.
TEST(AxialSegregation, HandComputedAndMaximum) {
  const double l = drum().length;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  for (double zf : {0.1, 0.2, 0.6, 0.9}) {
    p.push_back(synth::world_point(kFrame, zf * l, 0, 0));
    s.push_back(0);
  }
  p.push_back(synth::world_point(kFrame, 0.3 * l, 0, 0));  // large: ignored
  s.push_back(1);
  EXPECT_NEAR(axial_segregation(p, s, 0, drum(), 4).ratio, 0.5, 1e-12);
  EXPECT_NEAR(axial_segregation(p, s, 0, drum(), 1).ratio, 0.0, 1e-12);
  std::vector<Vec3d> q(50, synth::world_point(kFrame, 0.55 * l, 0, 0));
  std::vector<std::int32_t> t(50, 0);
  EXPECT_NEAR(axial_segregation(q, t, 0, drum(), 10).ratio, 2 * (1 - 0.1), 1e-12);
}

// Particles overlapping an end plate (axial slightly < 0 or > l) count in the end bins.
TEST(AxialSegregation, ParticlesBeyondEndPlatesCountInEndBins) {
  const double l = drum().length;
  std::vector<Vec3d> p{synth::world_point(kFrame, -0.001, 0, 0), synth::world_point(kFrame, l + 0.001, 0, 0)};
  std::vector<std::int32_t> s{0, 0};
  const AxialSegregation a = axial_segregation(p, s, 0, drum(), 2);
  EXPECT_NEAR(a.ratio, 0.0, 1e-12);
  EXPECT_NEAR(a.small_per_length[0], 1 / (l / 2), 1e-9);
  const auto c = axial_bin_centers(drum(), 4);
  EXPECT_NEAR(c[0], l / 8, 1e-15);
  EXPECT_NEAR(c[3], 7 * l / 8, 1e-15);
}

TEST(AxialSegregation, NoSmallParticlesIsNaNAndBadInputThrows) {
  std::vector<Vec3d> p{{0, 0, 0}};
  std::vector<std::int32_t> s{1};
  EXPECT_TRUE(std::isnan(axial_segregation(p, s, 0, drum(), 10).ratio));
  EXPECT_THROW(axial_segregation(p, s, 0, drum(), 0), Error);
  DrumGeometry bad = drum();
  bad.length = 0;
  EXPECT_THROW(axial_segregation(p, s, 0, bad, 10), Error);
}

// ---- the Monte Carlo floor (small particles placed along the bed's own volume) ----

namespace {
const std::vector<double> kVolumes{1.0, 8.0};  // small, large: the sizes 1:2 of the thesis's Run B

// A packed bed along the axis: bin k is filled with particles to a volume of `fill(k)` small
// volumes, each particle small with probability p_small (by number) or, with `banded`, small in
// the first half of the bins and large in the second.
struct Bed {
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  std::vector<double> w;  // each bin's share of the volume
  int ns = 0;
};
Bed packed_bed(int M, double (*fill)(int), double p_small, bool banded, std::mt19937_64& rng) {
  Bed b;
  std::bernoulli_distribution small(p_small);
  std::uniform_real_distribution<double> u(0, 1);
  const double l = drum().length;
  double total = 0;
  for (int k = 0; k < M; ++k) {
    double v = 0;
    while (v < fill(k)) {
      const int sp = banded ? (k < M / 2 ? 0 : 1) : (small(rng) ? 0 : 1);
      b.p.push_back(synth::world_point(kFrame, (k + u(rng)) * l / M, 0.01, -0.02));
      b.s.push_back(sp);
      v += kVolumes[sp];
      b.ns += sp == 0;
    }
    b.w.push_back(v);
    total += v;
  }
  for (double& x : b.w) x /= total;
  return b;
}
double even(int) { return 400; }
double heaped(int k) { return k % 20 < 10 ? 300 : 500; }
}  // namespace

// A packed random mixture: each bin filled to 400 small volumes by particles drawn at random, 8/9
// small by number (Run B's sizes 1:2 at equal mass). Each such bed reads a different ratio. The
// floor of one of them is measured against 200 beds drawn afresh:
// - its mean against theirs (0.0836, 48% above the Poisson value 0.0565: each large displaces 8
//   small): measured 0.0840, +0.5%; bound 3% (the fresh beds' mean is known to ~0.8%, the floor's
//   draws to ~0.7%, and the floor lays whole particles along the bed where the fresh beds fill
//   each bin up to its volume);
// - its band against their spread: 95% of the fresh beds should read inside it (measured below).
// A bed heaped along the axis (bins of 300 and 500 in blocks of 10) keeps its unevenness in the
// floor (0.25 instead of 0.084).
TEST(AxialSegregation, FloorOfAPackedMixtureIsItsRandomBed) {
  std::mt19937_64 rng(7);
  const int M = 100;
  for (auto fill : {even, heaped}) {
    const Bed b = packed_bed(M, fill, 8.0 / 9.0, false, rng);
    const SegregationFloor f = axial_segregation_floor(b.p, b.s, 0, 1, kVolumes, drum(), M, 200, 3);
    const double ratio = axial_segregation(b.p, b.s, 0, drum(), M).ratio;
    double fresh = 0;
    int inside = 0;
    for (int k = 0; k < 200; ++k) {
      const Bed c = packed_bed(M, fill, 8.0 / 9.0, false, rng);
      const double r = axial_segregation(c.p, c.s, 0, drum(), M).ratio;
      fresh += r / 200;
      inside += r >= f.lo && r <= f.hi;
    }
    std::printf("[measured] packed mixture (%s): ratio %.4f, floor %.4f [%.4f, %.4f], fresh beds %.4f (%d of 200 inside the band), "
                "Poisson %.4f\n",
                fill == even ? "even" : "heaped", ratio, f.mean, f.lo, f.hi, fresh, inside, std::sqrt(2.0 * M / (M_PI * b.ns)));
    EXPECT_EQ(f.draws, 200);
    EXPECT_NEAR(f.mean, fresh, 0.03 * fresh);
    // 95% of 200 expected; the band's coverage from 200 draws scatters by 1.6% and the count of 200
    // beds by 1.5%: 3 of their combined 2.2% either side.
    EXPECT_GE(inside, 175);
    EXPECT_LE(inside, 199);
    EXPECT_LT(ratio, f.hi);
  }
}

// Pure bands in a bed of even volume: small particles fill the first half of the bins, large ones
// the second (400 small volumes a bin, so 400 small or 50 large particles). The ratio is 1; the
// floor stays the even bed's, though the small half holds 8 times as many particles a bin (labels
// shuffled over the places would read ~0.8 here).
TEST(AxialSegregation, FloorIsNotRaisedBySegregation) {
  std::mt19937_64 rng(11);
  const int M = 100;
  const Bed b = packed_bed(M, even, 1.0, true, rng);
  const SegregationFloor f = axial_segregation_floor(b.p, b.s, 0, 1, kVolumes, drum(), M, 200, 5);
  const double ratio = axial_segregation(b.p, b.s, 0, drum(), M).ratio;
  std::printf("[measured] pure bands: ratio %.4f, floor %.4f [%.4f, %.4f]\n", ratio, f.mean, f.lo, f.hi);
  EXPECT_NEAR(ratio, 1.0, 1e-12);
  EXPECT_LT(f.hi, 0.12);
  EXPECT_GT(f.lo, 0.02);
  EXPECT_THROW(axial_segregation_floor(b.p, b.s, 0, 1, kVolumes, drum(), M, 0, 5), Error);
  EXPECT_THROW(axial_segregation_floor(b.p, b.s, 0, 1, {1.0}, drum(), M, 10, 5), Error);
}
