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

// ---- the Monte Carlo floor (labels shuffled over the positions) ----

namespace {
// N_s small and N_l large particles at `positions`, the labels in a random order.
std::vector<std::int32_t> random_labels(std::size_t ns, std::size_t nl, std::mt19937_64& rng) {
  std::vector<std::int32_t> s(ns, 0);
  s.resize(ns + nl, 1);
  std::shuffle(s.begin(), s.end(), rng);
  return s;
}

// The floor expected from a bed's own bin totals n_k: a bin's small count has mean p n_k and, the
// labels being drawn without replacement, variance n_k p (1 - p) (N - n_k) / (N - 1); its
// |deviation| from N_s / M is a folded normal (Gaussian limit of the hypergeometric).
double folded_normal_floor(const std::vector<double>& totals, double ns, double n) {
  const double p = ns / n, mu = ns / double(totals.size());
  double sum = 0;
  for (double nk : totals) {
    const double d = p * nk - mu, sd = std::sqrt(nk * p * (1 - p) * (n - nk) / (n - 1));
    sum += sd > 0 ? sd * std::sqrt(2 / M_PI) * std::exp(-d * d / (2 * sd * sd)) + d * std::erf(d / (sd * std::sqrt(2.0))) : std::abs(d);
  }
  return sum / double(totals.size()) / mu;
}

std::vector<double> bin_totals(const std::vector<Vec3d>& p, int M) {
  const std::vector<std::int32_t> all(p.size(), 0);
  std::vector<double> t = axial_segregation(p, all, 0, drum(), M).small_per_length;
  for (double& x : t) x *= drum().length / M;
  return t;
}
}  // namespace

// Uniformly random positions: the bins' totals are Poisson, and on average over positions the
// floor is the Poisson expression sqrt(2 M / (pi N_s)) = 0.0564; for this one set of positions it
// follows their realised totals (whose variance is that of Poisson within sqrt(2 / M) = 14%, so
// ~6% in the floor): measured 0.0608 against the folded-normal expectation 0.0610 from the
// totals (-0.3%). Bound 2%: the draws' spread is 0.4%, the Gaussian approximation of counts of
// ~200 about 1%. A random labelling reads inside the band.
TEST(AxialSegregation, FloorOfRandomPositionsFollowsTheBinTotals) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> z(0, drum().length);
  const int ns = 20000, nl = 2500, M = 100;
  std::vector<Vec3d> p;
  for (int i = 0; i < ns + nl; ++i) {
    const auto xy = synth::uniform_in_disc(rng, drum().radius);
    p.push_back(synth::world_point(kFrame, z(rng), xy[0], xy[1]));
  }
  const auto s = random_labels(ns, nl, rng);
  const SegregationFloor f = axial_segregation_floor(p, s, 0, 1, drum(), M, 200, 3);
  const double ratio = axial_segregation(p, s, 0, drum(), M).ratio;
  const double expected = folded_normal_floor(bin_totals(p, M), ns, ns + nl);
  const double poisson = std::sqrt(2.0 * M / (M_PI * ns));
  std::printf("[measured] random positions: ratio %.4f, floor %.4f [%.4f, %.4f], from the bin totals %.4f, Poisson %.4f\n", ratio,
              f.mean, f.lo, f.hi, expected, poisson);
  EXPECT_EQ(f.draws, 200);
  EXPECT_NEAR(f.mean, expected, 0.02 * expected);
  EXPECT_NEAR(f.mean, poisson, 0.15 * poisson);  // 2.5 standard deviations of the totals' effect
  EXPECT_GT(ratio, f.lo);
  EXPECT_LT(ratio, f.hi);
}

// A packed bed holds nearly the same number of particles in every bin. With exactly n = 225 per
// bin, a bin's small count is hypergeometric, variance n p (1 - p) (N - n) / (N - 1), p = 8/9
// small by number, and the floor is sqrt(2/pi) sqrt(that) / (N_s / M) = 0.0186: a third of the
// Poisson expression (0.0564), which would hide a ratio twice the true floor. Measured 0.0186
// against 0.0187 from the bin totals (-0.5%; the Gaussian limit of a count of sd 4.7 is within 1%);
// bound 3%, the draws' own spread being 0.5%.
TEST(AxialSegregation, FloorOfPackedBedIsBelowPoisson) {
  std::mt19937_64 rng(11);
  const int M = 100, per_bin = 225, ns = 20000, nl = 2500;
  const double l = drum().length;
  std::vector<Vec3d> p;
  for (int k = 0; k < M; ++k)
    for (int j = 0; j < per_bin; ++j) p.push_back(synth::world_point(kFrame, (k + (j + 0.5) / per_bin) * l / M, 0.01, -0.02));
  const auto s = random_labels(ns, nl, rng);
  const SegregationFloor f = axial_segregation_floor(p, s, 0, 1, drum(), M, 200, 5);
  const double ratio = axial_segregation(p, s, 0, drum(), M).ratio;
  const double expected = folded_normal_floor(bin_totals(p, M), ns, ns + nl);
  std::printf("[measured] packed bed: ratio %.4f, floor %.4f [%.4f, %.4f], hypergeometric %.4f, Poisson %.4f\n", ratio, f.mean, f.lo,
              f.hi, expected, std::sqrt(2.0 * M / (M_PI * ns)));
  EXPECT_NEAR(f.mean, expected, 0.03 * expected);
  EXPECT_GT(ratio, f.lo);
  EXPECT_LT(ratio, f.hi);
  // Pure bands of the same positions read 1 (AlternatingPureBandsGiveOne), far above the band.
  std::vector<std::int32_t> banded(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) banded[i] = (i / per_bin / 10) % 2 == 0 ? 0 : 1;
  EXPECT_NEAR(axial_segregation(p, banded, 0, drum(), M).ratio, 1.0, 1e-12);
  EXPECT_LT(axial_segregation_floor(p, banded, 0, 1, drum(), M, 50, 5).hi, 0.1);
  EXPECT_THROW(axial_segregation_floor(p, s, 0, 1, drum(), M, 0, 5), Error);
}
