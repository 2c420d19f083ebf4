// Tests analysis/radial_segregation.hpp (thesis eq. 4.2) on configurations with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <random>

#include "analysis/radial_segregation.hpp"
#include "core/error.hpp"
#include "synthetic_beds.hpp"

using namespace tumbler;
using namespace tumbler::analysis;

namespace {
const DrumGeometry kDrum{{0, 0, 0}, {0, 1, 0}, 0.05, 0.1};
const Vec3d kG{0, 0, -9.81};
const DrumFrame kFrame(kDrum, kG);
// ns small then nl large particles at uniform random places in the drum (a random mixture).
void random_bed(std::mt19937_64& rng, int ns, int nl, std::vector<Vec3d>& p, std::vector<std::int32_t>& s) {
  std::uniform_real_distribution<double> z(0, kDrum.length);
  for (int i = 0; i < ns + nl; ++i) {
    const auto xy = synth::uniform_in_disc(rng, kDrum.radius);
    p.push_back(synth::world_point(kFrame, z(rng), xy[0], xy[1]));
    s.push_back(i < ns ? 0 : 1);
  }
}
}  // namespace

// A core of small particles (r < R/2) inside a ring of large ones. The default cells are 8
// equal-area rings, edges R sqrt(i/8): R/2 is the edge i = 2, so every cell is pure and
// |c - gamma C|/(c + gamma C) = 1 in each: Delta = 1 exactly. Filling only y < 0 (sectors 8..15
// of 16) leaves Delta = 1 and the filled area exactly half the disc.
TEST(RadialSegregation, PureCoreAndRingGiveOne) {
  std::mt19937_64 rng(1);
  std::vector<Vec3d> p, q;
  std::vector<std::int32_t> s, t;
  std::uniform_real_distribution<double> z(0, kDrum.length);
  while (p.size() < 6000) {
    const auto xy = synth::uniform_in_disc(rng, kDrum.radius);
    const std::int32_t sp = std::hypot(xy[0], xy[1]) < 0.5 * kDrum.radius ? 0 : 1;
    p.push_back(synth::world_point(kFrame, z(rng), xy[0], xy[1]));
    s.push_back(sp);
    if (xy[1] < 0) {
      q.push_back(p.back());
      t.push_back(sp);
    }
  }
  const RadialSegregation full = radial_segregation_index(p, s, 0, 1, kDrum, kG);
  EXPECT_NEAR(full.index, 1.0, 1e-12);
  EXPECT_EQ(full.filled_cells, 128);
  EXPECT_NEAR(full.filled_area, M_PI * kDrum.radius * kDrum.radius, 1e-12);
  const RadialSegregation half = radial_segregation_index(q, t, 0, 1, kDrum, kG);
  EXPECT_NEAR(half.index, 1.0, 1e-12);
  EXPECT_NEAR(half.filled_area, 0.5 * M_PI * kDrum.radius * kDrum.radius, 1e-12);
}

// Hand-computed: gamma = 3 small / 3 large = 1. Cell A (near +e_x, outer ring) holds 3 small +
// 1 large: |3 - 1|/(3 + 1) = 0.5; cell B (near -e_x) holds 2 large: 1. Equal areas: Delta = 0.75.
TEST(RadialSegregation, HandComputedCells) {
  const double R = kDrum.radius;
  auto at = [](double x, double y) { return synth::world_point(kFrame, 0.05, x, y); };
  std::vector<Vec3d> p{at(0.95 * R, 0.01 * R), at(0.96 * R, 0.02 * R),  at(0.97 * R, 0.01 * R),
                       at(0.98 * R, 0.02 * R), at(-0.95 * R, 0.01 * R), at(-0.96 * R, 0.02 * R)};
  std::vector<std::int32_t> s{0, 0, 0, 1, 1, 1};
  const RadialSegregation r = radial_segregation_index(p, s, 0, 1, kDrum, kG);
  EXPECT_NEAR(r.gamma, 1.0, 1e-15);
  EXPECT_EQ(r.filled_cells, 2);
  EXPECT_NEAR(r.index, 0.75, 1e-12);
}

// Uniform random mixture over the whole disc, gamma = 4, 128 cells with lambda_s = 125 small
// per cell. Poisson: n_s - gamma n_l has variance lambda_s (1 + gamma), the denominator is
// ~2 lambda_s, so E[Delta] ~ sqrt(2/pi) sqrt(1 + gamma) / (2 sqrt(lambda_s)) = 0.080. Delta
// averages 128 cells (spread ~ 0.76/sqrt(128) = 7 %), and the normal approximation is good
// to a few % at lambda = 125: the band E (1 ± 0.25) is ~3.5 standard deviations on each side
// (and the seed is fixed).
TEST(RadialSegregation, UniformMixtureAtThePoissonFloor) {
  const int nl = 4000, ns = 16000;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  std::mt19937_64 rng(2);
  random_bed(rng, ns, nl, p, s);
  const RadialSegregation r = radial_segregation_index(p, s, 0, 1, kDrum, kG);
  const double gamma = double(ns) / nl, lambda = ns / 128.0;
  const double expected = std::sqrt(2 / M_PI) * std::sqrt(1 + gamma) / (2 * std::sqrt(lambda));
  std::printf("[measured] uniform mixture: index %.4f, Poisson expectation %.4f (ratio %.3f)\n", r.index, expected, r.index / expected);
  EXPECT_NEAR(r.index, expected, 0.25 * expected);
}

TEST(RadialSegregation, MissingSpeciesGiveNaN) {
  std::vector<Vec3d> p{{0, 0.05, -0.01}};
  std::vector<std::int32_t> s{0};
  EXPECT_TRUE(std::isnan(radial_segregation_index(p, s, 0, 1, kDrum, kG).index));
}

// The Monte Carlo floor (labels shuffled over the positions). A random mixture reads at its own
// floor: the index lies inside the floor's 95% band, which spans +-12% of the mean here (one
// mixture's index scatters ~6% about it: bound 15%), and at these many-particle cells (125 small
// per cell) the floor sits within 10% of the Poisson estimate (measured 0.0801 against 0.0798).
TEST(RadialSegregation, RandomMixtureReadsItsMonteCarloFloor) {
  const int nl = 4000, ns = 16000;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  std::mt19937_64 rng(5);
  random_bed(rng, ns, nl, p, s);
  std::shuffle(s.begin(), s.end(), rng);
  const double index = radial_segregation_index(p, s, 0, 1, kDrum, kG).index;
  const SegregationFloor f = radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 200, 9);
  std::printf("[measured] random mixture: index %.4f, floor %.4f [%.4f, %.4f]\n", index, f.mean, f.lo, f.hi);
  EXPECT_EQ(f.draws, 200);
  EXPECT_GE(index, f.lo);
  EXPECT_LE(index, f.hi);
  EXPECT_NEAR(index, f.mean, 0.15 * f.mean);
  const double gamma = double(ns) / nl, lambda = ns / 128.0;
  EXPECT_NEAR(f.mean, std::sqrt(2 / M_PI) * std::sqrt(1 + gamma) / (2 * std::sqrt(lambda)), 0.1 * f.mean);
}

// Few particles per cell (the Run C case: ~11 small and ~1.4 large per cell): the Poisson
// expression no longer holds and the Monte Carlo floor is what a mixed bed reads. Here 128 cells,
// 1,400 small and 180 large: the floor is well above the Poisson estimate, and the mixed bed's
// index sits in its band.
TEST(RadialSegregation, FewPerCellFloorIsAboveThePoissonEstimate) {
  const int nl = 180, ns = 1400;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  std::mt19937_64 rng(6);
  random_bed(rng, ns, nl, p, s);
  const double index = radial_segregation_index(p, s, 0, 1, kDrum, kG).index;
  const SegregationFloor f = radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 400, 3);
  const double poisson = std::sqrt(2 / M_PI) * std::sqrt(1 + double(ns) / nl) / (2 * std::sqrt(ns / 128.0));
  std::printf("[measured] few per cell: index %.4f, floor %.4f [%.4f, %.4f], Poisson %.4f\n", index, f.mean, f.lo, f.hi, poisson);
  EXPECT_GE(index, f.lo);
  EXPECT_LE(index, f.hi);
  EXPECT_GT(f.mean, 1.1 * poisson);
}

// A known segregated state placed by hand: in each of the 16 sectors the inner 4 of 8 rings hold
// 12 small particles a cell (pure: each reads 1) and the outer 4 hold 8 small and 4 large. The
// global ratio is gamma = (4 x 12 + 4 x 8) / (4 x 4) = 5, so an outer cell reads
// |8 - 5 x 4| / (8 + 5 x 4) = 3/7 and the index is (1 + 3/7) / 2 = 0.714 to round-off, far above
// the floor of the same particles shuffled.
TEST(RadialSegregation, HalfPureCoreReadsItsKnownValue) {
  const double R = kDrum.radius;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  const int n0 = 12, a = 8, b = 4;
  auto put = [&](int ring, int sector, int count, std::int32_t species) {
    for (int k = 0; k < count; ++k) {
      const double u = (ring + (k + 0.5) / (count + 1.0)) / 8.0;  // inside the ring
      const double r = R * std::sqrt(u), th = (sector + 0.5) * 2 * M_PI / 16;
      p.push_back(synth::world_point(kFrame, 0.05, r * std::cos(th), r * std::sin(th)));
      s.push_back(species);
    }
  };
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 8; ++i) {
      if (i < 4) put(i, j, n0, 0);
      else { put(i, j, a, 0); put(i, j, b, 1); }
    }
  const double gamma = double(16 * (4 * n0 + 4 * a)) / double(16 * 4 * b);
  const double outer = std::abs(a - gamma * b) / (a + gamma * b);
  const double known = 0.5 * 1.0 + 0.5 * outer;
  EXPECT_NEAR(known, (1 + 3.0 / 7.0) / 2, 1e-15);
  const RadialSegregation r = radial_segregation_index(p, s, 0, 1, kDrum, kG);
  EXPECT_NEAR(r.gamma, gamma, 1e-12);
  EXPECT_NEAR(r.index, known, 1e-12);
  const SegregationFloor f = radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 200, 4);
  EXPECT_LT(f.hi, r.index - 0.2);
}

// The disc both species can reach: large particles that cannot enter the outer ring (their
// centres stay 0.2 R from the mantle) make a random mixture look segregated over the whole
// drum, by geometry alone; over the shared disc (R - 0.2 R) the same bed reads its floor.
TEST(RadialSegregation, SharedDiscRemovesWallExclusion) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> z(0, kDrum.length), u(0, 1);
  const double R = kDrum.radius, reach_large = 0.8 * R;
  std::vector<Vec3d> p;
  std::vector<std::int32_t> s;
  while (p.size() < 20000) {
    const auto xy = synth::uniform_in_disc(rng, R);
    const double r = std::hypot(xy[0], xy[1]);
    // A random mixture where both can be; small only beyond the large ones' reach.
    const std::int32_t sp = r > reach_large ? 0 : (u(rng) < 0.2 ? 1 : 0);
    p.push_back(synth::world_point(kFrame, z(rng), xy[0], xy[1]));
    s.push_back(sp);
  }
  const double shared = shared_reach_radius(R, 0.001, R - reach_large);
  EXPECT_NEAR(shared, reach_large, 1e-15);
  RadialSegregationOptions in_disc;
  in_disc.disc_radius = shared;
  const double whole = radial_segregation_index(p, s, 0, 1, kDrum, kG).index;
  const SegregationFloor whole_floor = radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 200, 2);
  const double disc = radial_segregation_index(p, s, 0, 1, kDrum, kG, in_disc).index;
  const SegregationFloor disc_floor = radial_segregation_floor(p, s, 0, 1, kDrum, kG, in_disc, 200, 2);
  std::printf("[measured] wall exclusion: whole drum %.4f (floor %.4f), shared disc %.4f (floor %.4f [%.4f, %.4f])\n", whole, whole_floor.mean,
              disc, disc_floor.mean, disc_floor.lo, disc_floor.hi);
  EXPECT_GT(whole, whole_floor.hi + 0.1);  // the excluded ring reads as segregation
  EXPECT_GE(disc, disc_floor.lo);
  EXPECT_LE(disc, disc_floor.hi);
}

// ---- the floor of a packed mixture of unequal sizes (laid by volume) ----

namespace {
// A packed random mixture in the 8 x 16 cells: each cell filled to `fill` small volumes by
// particles drawn at random, small with probability p_small by number (a large is `v_large`
// small volumes), each at a random place in its cell.
void packed_cells(std::mt19937_64& rng, double fill, double p_small, double v_large, std::vector<Vec3d>& p,
                  std::vector<std::int32_t>& s) {
  std::bernoulli_distribution small(p_small);
  std::uniform_real_distribution<double> u(0, 1);
  const double R = kDrum.radius;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 16; ++j)
      for (double v = 0; v < fill;) {
        const std::int32_t sp = small(rng) ? 0 : 1;
        const double r = R * std::sqrt((i + u(rng)) / 8), th = (j + u(rng)) * 2 * M_PI / 16;
        p.push_back(synth::world_point(kFrame, 0.05, r * std::cos(th), r * std::sin(th)));
        s.push_back(sp);
        v += sp == 0 ? 1 : v_large;
      }
}
}  // namespace

// In a packed bed a cell holds a volume, not a number of particles: one with more large particles
// holds fewer in all. The floor laid by volume draws that mixture. Run C's case: sizes 1:2 (a large
// is 8 small volumes) at equal mass (8 small a large), 28 small volumes a cell (~14 small, ~1.8
// large). The floor of one such bed is measured against 200 beds drawn afresh:
// - its mean against theirs: measured +4.4% (0.325 against 0.312). A large particle is 29% of a
//   cell here, and the floor gives each whole particle to the cell holding its middle, where the
//   fresh beds fill each cell past its volume with its last particle. Bound 6%. With one size
//   (a large is 1 small volume) the two agree to 0.1% (bound 2%);
// - its band against their spread: 95% of the fresh beds should read inside it. The band's own
//   coverage, estimated from 200 draws, scatters by 1.6% and the count of 200 beds by 1.5%, so
//   the bound is 3 of their combined 2.2%: 175 to 199 of 200 (measured 184 and 179).
// Shuffling the labels over the places instead keeps each cell's count, which a packed cell does
// not keep, and reads 18% above the fresh beds; with one size it is the same floor.
TEST(RadialSegregation, FloorOfAPackedMixtureIsItsRandomBed) {
  std::mt19937_64 rng(12);
  for (double v_large : {8.0, 1.0}) {
    std::vector<Vec3d> p;
    std::vector<std::int32_t> s;
    packed_cells(rng, 28, 8.0 / 9.0, v_large, p, s);
    const std::vector<double> volumes{1.0, v_large};
    const SegregationFloor f = radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 200, 3, volumes);
    const SegregationFloor places = radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 200, 3);
    double fresh = 0;
    int inside = 0;
    for (int k = 0; k < 200; ++k) {
      std::vector<Vec3d> q;
      std::vector<std::int32_t> t;
      packed_cells(rng, 28, 8.0 / 9.0, v_large, q, t);
      const double r = radial_segregation_index(q, t, 0, 1, kDrum, kG).index;
      fresh += r / 200;
      inside += r >= f.lo && r <= f.hi;
    }
    std::printf("[measured] packed cells, large = %g small volumes: floor %.4f [%.4f, %.4f], fresh beds %.4f (%d of 200 inside), "
                "labels shuffled over places %.4f\n",
                v_large, f.mean, f.lo, f.hi, fresh, inside, places.mean);
    EXPECT_NEAR(f.mean, fresh, (v_large == 1.0 ? 0.02 : 0.06) * fresh);
    EXPECT_GE(inside, 175);
    EXPECT_LE(inside, 199);
    if (v_large == 1.0) EXPECT_NEAR(places.mean, f.mean, 0.02 * f.mean);
    else EXPECT_GT(places.mean, 1.1 * fresh);
  }
  std::vector<Vec3d> p(1);
  std::vector<std::int32_t> s{0};
  EXPECT_THROW(radial_segregation_floor(p, s, 0, 1, kDrum, kG, {}, 10, 3, {1.0}), Error);
}
