// Stability envelope of the time stepping (docs/stability.md): aspherical particles dropped on a
// plane at the time step tumbler check accepts, sphere impacts from Young's modulus 1e5 to 1e10 Pa
// at the step tumbler check suggests, contacts that open and close every step, a 5:1 size ratio in
// one scene, float far from the origin, and a long closed elastic system (1e6 steps).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "backends.hpp"
#include "kernels/engine/stepper.hpp"
#include "scene_builder.hpp"

namespace tumbler {
namespace {

constexpr double kRho = 2500, kNu = 0.25;

template <class C>
class StabilityDynamics : public ::testing::Test {};
TYPED_TEST_SUITE(StabilityDynamics, test::AllConfigs);
template <class C>
class StabilityDynamicsDouble : public ::testing::Test {};
TYPED_TEST_SUITE(StabilityDynamicsDouble, test::DoubleConfigs);

template <class Real, class Exec>
std::string cfg() {
  return std::string(test::backend_name<Exec>()) + "_" + test::real_name<Real>();
}

// The time scales tumbler check prints (apps/scene_summary.cpp): Rayleigh time of the smallest
// semi-axis r, and the Hertz contact time 2.868 (m*^2 / (R* Y*^2 v))^(1/5).
double rayleigh_time(double youngs, double r) {
  const double g = youngs / (2 * (1 + kNu));
  return M_PI * r * std::sqrt(kRho / g) / (0.1631 * kNu + 0.8766);
}
double hertz_time(double youngs, double mstar, double rstar, double v) {
  const double ystar = effective_youngs(youngs, kNu, youngs, kNu);
  return 2.868 * std::pow(mstar * mstar / (rstar * ystar * ystar * v), 0.2);
}
double sphere_mass(double r) { return kRho * 4.0 / 3.0 * M_PI * r * r * r; }

SpeciesSpec sq_species(const std::string& name, double a, double b, double c, double n = 2) {
  return test::superquadric_species(name, a, b, c, n);
}

template <class Real, class Exec, bool SQ>
void set_state(Simulation<Real, Exec, SQ>& sim, int i, const Vec3<double>& x, const Vec3<double>& v) {
  auto& p = sim.particles();
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.f);
  auto ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.torque);
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.omega);
  for (int d = 0; d < 3; ++d) hx(i, d) = Real(x[d]), hv(i, d) = Real(v[d]), hf(i, d) = 0, ht(i, d) = 0, hw(i, d) = 0;
  Kokkos::deep_copy(p.x, hx), Kokkos::deep_copy(p.v, hv), Kokkos::deep_copy(p.f, hf), Kokkos::deep_copy(p.torque, ht);
  Kokkos::deep_copy(p.omega, hw);
}

// ------------------------------------------------------------------ drops of aspherical particles

// A needle (1:10, semi-axes 0.4, 0.4, 4 mm), the thesis's oblate (axes 6 x 6 x 1.5 mm) and a disc
// (10:1, 4, 4, 0.4 mm) dropped from 2 mm above a plane, tilted 0.2 rad from lying flat (a needle
// dropped nearly upright rocks end over end for seconds: a smooth ellipsoid rolling without slip
// loses energy only to rolling resistance) (impact ~0.2 m/s), E = 1e6 Pa,
// e = 0.3, mu = 0.5, rolling friction 0.1 (without it a smooth ellipsoid rocks without loss, see
// test_rigid_body.cpp), dt = 0.2 T_R of the smallest semi-axis (the largest step tumbler check
// accepts without a warning), 0.2 s. Pass: no non-finite value at any step; the mechanical energy
// KE + m g z (the elastic energy, >= 0, is left out, so this is an upper bound) never exceeds its
// initial value by more than 1e-4 of the drop energy m g h (velocity Verlet's energy error over a
// resolved contact is O((dt/t_c)^2)); at the end settled: kinetic energy below 1e-5 of m g h, lying on its largest face (centre height = smallest semi-axis within 5%:
// the static overlap is < 1%), no unconverged Newton solve. The needle is the exception to "at
// rest": after 0.2 s it still rolls and turns on its side with ~10% of m g h (|omega| 40-60 rad/s),
// the same at dt = 0.05, 0.1 and 0.2 T_R, so a motion of the model (a long smooth body on a plane
// loses energy only to rolling resistance), not of the time step; for it the kinetic energy is
// asserted below 25% of m g h (the energy bound above is the stability check).
TYPED_TEST(StabilityDynamics, AsphericalDropComesToRest) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  struct Shape { const char* name; double a, b, c; };
  for (const Shape sh : {Shape{"needle 1:10", 0.4e-3, 0.4e-3, 4e-3}, Shape{"thesis oblate", 3e-3, 3e-3, 0.75e-3},
                         Shape{"disc 10:1", 4e-3, 4e-3, 0.4e-3}}) {
    const double youngs = 1e6, rmin = std::min(sh.a, sh.c), rmax = std::max(sh.a, sh.c);
    const double dt = 0.2 * rayleigh_time(youngs, rmin);
    Scene s = test::basic_scene(youngs, 0.3, 0.5, dt);
    s.interaction_default.rolling_friction = 0.1;
    s.species.push_back(sq_species("p", sh.a, sh.b, sh.c));
    s.planes.push_back(test::floor_plane());
    Simulation<R, E, true> sim(s);
    // Largest face down, tilted by 0.2 rad (the needle's long axis horizontal: turned by 90 degrees).
    const double tilt = sh.c > sh.a ? M_PI / 2 - 0.2 : 0.2;
    const double z0 = rmax + 2e-3;
    sim.add_particle(0, {0.01, 0.02, z0}, {0, 0, 0}, {0, 0, 0}, quat_axis_angle(Vec3<double>{1, 0.4, 0}, tilt));
    sim.setup();
    const double m = sim.tables().species[0].mass, g = 9.81;
    const double e0 = m * g * z0, drop = m * g * (z0 - rmin);
    double max_gain = -1e300;
    int nonfinite = 0;
    const int steps = int(0.2 / dt);
    for (int k = 0; k < steps; ++k) {
      sim.step();
      nonfinite += sim.report().nonfinite;
      if (k % 20 == 0) {
        const EnergyReport en = sim.energy();
        max_gain = std::max(max_gain, en.kinetic_translational + en.kinetic_rotational + en.potential_gravity - e0);
      }
    }
    auto h = sim.host_particles();
    const double v = std::hypot(h.v(0, 0), std::hypot(h.v(0, 1), h.v(0, 2)));
    const double w = std::hypot(h.omega(0, 0), std::hypot(h.omega(0, 1), h.omega(0, 2)));
    const EnergyReport en = sim.energy();
    const double ke = en.kinetic_translational + en.kinetic_rotational;
    std::printf("[measured] %s %s drop, dt = %.3g s (0.2 T_R), %d steps: max energy gain %.2e of m g h, final KE %.1e of m g h "
                "(|v| %.1e m/s, |omega| %.1e rad/s), height %.4f of the smallest semi-axis, Newton fallbacks %lld, unconverged %lld\n",
                cfg<R, E>().c_str(), sh.name, dt, steps, max_gain / drop, ke / drop, v, w, h.x(0, 2) / rmin,
                (long long)sim.report().newton_fallbacks, (long long)sim.report().newton_unconverged);
    EXPECT_EQ(nonfinite, 0) << sh.name;
    // Measured (Serial and OpenMP, float and double): energy gain ≤ 2.6e-14 of m g h in double and
    // ≤ 2.2e-5 in float (the float rounding of KE + m g z, not a gain of the scheme); final KE of
    // the oblate and the disc ≤ 2.2e-6 of m g h (float oblate; 3.7e-7 in double), the needle 0.13.
    // Bounds: gain 1e-4 (4.5x float), KE 1e-5 (4.5x), needle 0.25 (2x: a motion, see above).
    EXPECT_LT(max_gain, 1e-4 * drop) << sh.name;
    EXPECT_LT(ke, (sh.c > sh.a ? 0.25 : 1e-5) * drop) << sh.name;
    EXPECT_NEAR(h.x(0, 2), rmin, 0.05 * rmin) << sh.name;
    EXPECT_EQ(sim.report().newton_unconverged, 0) << sh.name;
  }
}

// ------------------------------------------------------------------ stiffness range

// Sphere impacts (two spheres of 1 mm, and a sphere on a plane), v = 0.2 m/s, e = 0.5, no
// gravity, for E = 1e5 ... 1e10 Pa, each at the step tumbler check suggests: the largest dt with
// no warning, min(0.2 T_R, t_c/20). At 1e5 Pa the Hertz time limits dt (20 steps per contact), at
// 1e10 Pa the Rayleigh time (28 steps per contact). Pass: finite, max overlap < 20% of the radius
// (the run guard), rebound ratio within 3% of e. The damping sees the half-step velocity, an error
// first order in dt/t_c (docs/physics.md: -1.45% at 180 steps per contact for e = 0.1), and at
// 20-38 steps per contact where the contact starts within a step matters too: measured on Serial
// and OpenMP, float and double, between -0.6% and +1.33% (the sphere-plane at 1e8 Pa, 24 steps
// per contact). 3% is 2.3x the largest.
template <class Real, class Exec>
double impact_restitution(double youngs, bool wall, double dt, double v, double& max_ratio, bool& finite) {
  const double r = 1e-3;
  Scene s = test::basic_scene(youngs, 0.5, 0.0, dt);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.sort_particles = false;
  s.species.push_back(test::sphere_species("a", r));
  if (wall) s.planes.push_back(test::floor_plane());
  Simulation<Real, Exec> sim(s);
  const double gap = 2 * v * dt;
  if (wall) {
    sim.add_particle(0, {0, 0, r + gap}, {0, 0, -v});
  } else {
    sim.add_particle(0, {0, 0, 0.01}, {0, 0, 0.5 * v});
    sim.add_particle(0, {0, 0, 0.01 + 2 * r + gap}, {0, 0, -0.5 * v});
  }
  sim.setup();
  max_ratio = 0;
  finite = true;
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    auto h = sim.host_particles();
    const double ov = wall ? r - h.x(0, 2) : 2 * r - (h.x(1, 2) - h.x(0, 2));
    for (size_t i = 0; i < h.n; ++i) finite = finite && std::isfinite(h.v(i, 2)) && std::isfinite(h.x(i, 2));
    if (!finite) return 0;
    max_ratio = std::max(max_ratio, ov / r);
    if (ov > 0) touched = true;
    if (touched && ov < 0) {
      sim.step();  // the closing kick after the last contact force
      h = sim.host_particles();
      const double vout = wall ? h.v(0, 2) : h.v(1, 2) - h.v(0, 2);
      return vout / v;
    }
  }
  return -1;
}

TYPED_TEST(StabilityDynamics, YoungsModulusRangeImpacts) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double r = 1e-3, v = 0.2, m = sphere_mass(r);
  for (double youngs : {1e5, 1e6, 1e7, 1e8, 1e9, 1e10}) {
    for (bool wall : {false, true}) {
      const double tc = wall ? hertz_time(youngs, m, r, v) : hertz_time(youngs, m / 2, r / 2, v);
      const double dt = std::min(0.2 * rayleigh_time(youngs, r), tc / 20);
      double max_ratio = 0;
      bool finite = true;
      const double e = impact_restitution<R, E>(youngs, wall, dt, v, max_ratio, finite);
      std::printf("[measured] %s E = %.0e Pa %s: dt = %.3g s (%.3f T_R, t_c/%.1f), e = %.4f (%+.2f%%), max overlap %.3f r\n",
                  cfg<R, E>().c_str(), youngs, wall ? "sphere-plane " : "sphere-sphere", dt, dt / rayleigh_time(youngs, r),
                  tc / dt, e, 100 * (e / 0.5 - 1), max_ratio);
      EXPECT_TRUE(finite) << youngs;
      EXPECT_LT(max_ratio, 0.2) << youngs;
      EXPECT_NEAR(e, 0.5, 0.03 * 0.5) << youngs << (wall ? " wall" : " pair");
    }
  }
}

// ------------------------------------------------------------------ contacts opening every step

// Springs (first three history values) of the open contacts, by (owner id, partner id).
template <class Sim>
std::vector<double> spring_lengths(const Sim& sim) {
  const RunState st = sim.state();
  std::vector<double> out;
  for (size_t c = 0; c < st.history.owner_id.size(); ++c) {
    const double* v = &st.history.values[c * st.history.width];
    const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (len > 0) out.push_back(len);
  }
  return out;
}

// A particle driven so that its contact (with a fixed sphere, a plane, or a fixed ellipsoid)
// closes on odd steps (overlap 1 µm) and opens on even steps (gap 1 µm), sliding at 1 mm/s: the
// state is set before each step with zero force, so the drift lands exactly on the target. e = 1
// (no damping), mu = 0.5 (never reached), and the spin is reset too (the tangential force's torque
// would otherwise slow the contact point by ~5e-5 per closed step). Theory: the spring is reset when a contact opens, so on
// every closed step it holds exactly one step's slip, v_t dt = 1e-9 m, and on open steps there is
// no spring at all. A spring that was not reset would read k v_t dt after k closings. Pass: on
// closed steps one spring of length v_t dt (two, equal, where a full list holds the pair from both
// sides) (relative 1e-6 double, 1e-3 float: the spring
// is a float sum of a 1e-9 m increment), none on open steps, forces finite throughout.
// The particle is moved by hand, not by its velocity: the superquadric separation cache (whose
// bound assumes x += dt v) is off, as it must be whenever positions change outside the integrator.
template <class Real, class Exec, bool SQ>
void drive_open_close(Scene s, const Vec3<double>& fixed, const Vec3<double>& normal, double touch_distance,
                      const char* what) {
  s.numerics.separation_cache = false;
  Simulation<Real, Exec, SQ> sim(s);
  const bool wall = !s.planes.empty();
  if (!wall) sim.add_particle(0, fixed, {0, 0, 0});
  sim.add_particle(0, fixed + (touch_distance + 1e-6) * normal, {0, 0, 0});
  sim.setup();
  const int mover = wall ? 0 : 1;
  const double dt = s.simulation.dt, vt = 1e-3;
  const Vec3<double> t = normalized(cross(normal, Vec3<double>{0.3, 1, 0.2}));
  int bad_closed = 0, bad_open = 0, nonfinite = 0;
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    const bool closed = k % 2 == 1;
    const Vec3<double> target = fixed + (touch_distance + (closed ? -1e-6 : 1e-6)) * normal + (k * vt * dt) * t;
    if (!wall) set_state(sim, 0, fixed, {0, 0, 0});
    set_state(sim, mover, target - dt * (vt * t), vt * t);
    sim.step();
    nonfinite += sim.report().nonfinite;
    const std::vector<double> springs = spring_lengths(sim);
    if (closed) {
      // One spring per contact, or two where a full list (OpenMP spheres) holds the pair twice.
      if (springs.empty() || springs.size() > (wall ? 1u : 2u)) ++bad_closed;
      for (double len : springs) worst = std::max(worst, std::fabs(len / (vt * dt) - 1));
    } else {
      bad_open += int(springs.size());
    }
  }
  std::printf("[measured] %s %s: closed steps without their spring %d, springs left on open steps %d, worst "
              "|spring/(v_t dt) - 1| %.2e\n",
              cfg<Real, Exec>().c_str(), what, bad_closed, bad_open, worst);
  EXPECT_EQ(nonfinite, 0) << what;
  EXPECT_EQ(bad_closed, 0) << what;
  EXPECT_EQ(bad_open, 0) << what;
  EXPECT_LT(worst, sizeof(Real) == 8 ? 1e-6 : 1e-3) << what;
}

TYPED_TEST(StabilityDynamics, ContactOpeningAndClosingEveryStepResetsHistory) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double r = 1e-3;
  Scene s = test::basic_scene(1e7, 1.0, 0.5, 1e-6);
  s.simulation.gravity = {0, 0, 0};
  s.numerics.sort_particles = false;
  Scene spheres = s;
  spheres.species.push_back(test::sphere_species("a", r));
  const Vec3<double> nrm = normalized(Vec3<double>{1, 0.5, -0.3});
  drive_open_close<R, E, false>(spheres, {0.01, 0.02, 0.03}, nrm, 2 * r, "sphere-sphere");
  Scene plane = spheres;
  plane.planes.push_back(test::floor_plane());
  drive_open_close<R, E, false>(plane, {0.01, 0.02, 0}, {0, 0, 1}, r, "sphere-plane");
  Scene ell = s;
  ell.species.push_back(sq_species("e", r, r, r / 2));
  drive_open_close<R, E, true>(ell, {0.01, 0.02, 0.03}, {0, 0, 1}, r, "ellipsoid-ellipsoid (flat sides)");
}

// ------------------------------------------------------------------ size ratio 5:1

// Spheres of radius 0.2 mm and 1 mm (5:1) mixed in one box at a solid fraction ~0.3 (random
// sequential placement without overlap), N = 500 ... 4000. The engine's cells are sized by the
// largest particle, so a small particle's stencil covers ~(2 x 2.04 mm)^3 / (0.4 mm)^3 small
// neighbours' worth of volume: the list must still hold only pairs within r_i + r_j + skin.
// Pass: the engine's neighbour-pair count (half list) equals the brute-force count with the
// engine's skin, exactly; pairs per particle stay bounded (< 8 here: at this solid fraction a
// particle has about one partner within its skin) and do not grow with N (per particle at every N
// at most 15% above the value at N = 500; it falls slightly as the box walls matter less): O(N).
TYPED_TEST(StabilityDynamics, SizeRatioFiveToOneNeighbourList) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double rs = 0.2e-3, rl = 1e-3;
  double per_first = 0;
  for (int n : {500, 1000, 2000, 4000}) {
    // Volume fraction ~0.3 with half the solid volume in each size.
    const int nl = std::max(1, n / 126), ns = n - nl;  // 125 small per large equals their volumes
    const double vol = (ns * std::pow(rs, 3) + nl * std::pow(rl, 3)) * 4.0 / 3.0 * M_PI;
    const double side = std::cbrt(vol / 0.3);
    std::mt19937 rng(n);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<std::array<double, 4>> placed;
    for (int k = 0; k < n; ++k) {
      const double r = k < nl ? rl : rs;
      for (int attempt = 0; attempt < 10000; ++attempt) {
        const std::array<double, 4> c{r + (side - 2 * r) * u(rng), r + (side - 2 * r) * u(rng), r + (side - 2 * r) * u(rng), r};
        bool ok = true;
        for (const auto& o : placed) {
          const double dx = c[0] - o[0], dy = c[1] - o[1], dz = c[2] - o[2];
          if (dx * dx + dy * dy + dz * dz < (r + o[3]) * (r + o[3])) { ok = false; break; }
        }
        if (ok) { placed.push_back(c); break; }
      }
    }
    Scene s = test::basic_scene(1e7, 0.5, 0.5, 1e-6);
    s.simulation.gravity = {0, 0, 0};
    s.numerics.accumulation = Accumulation::HalfAtomic;  // a half list on every backend
    s.species.push_back(test::sphere_species("small", rs));
    s.species.push_back(test::sphere_species("large", rl));
    Simulation<R, E> sim(s);
    for (const auto& c : placed) sim.add_particle(c[3] == rl ? 1 : 0, {c[0], c[1], c[2]}, {0, 0, 0});
    sim.setup();
    const double skin = sim.skin();
    const auto h = sim.host_particles();
    std::int64_t brute = 0;
    for (size_t i = 0; i < h.n; ++i)
      for (size_t j = i + 1; j < h.n; ++j) {
        // The engine compares in Real; count in Real too so rounding at the cutoff agrees.
        const R dx = R(h.x(i, 0)) - R(h.x(j, 0)), dy = R(h.x(i, 1)) - R(h.x(j, 1)), dz = R(h.x(i, 2)) - R(h.x(j, 2));
        const R cut = R(h.species(i) ? rl : rs) + R(h.species(j) ? rl : rs) + R(skin);
        if (dx * dx + dy * dy + dz * dz < cut * cut) ++brute;
      }
    const double per = double(sim.report().neighbor_pairs) / double(h.n);
    if (per_first == 0) per_first = per;
    std::printf("[measured] %s size ratio 5:1, N = %zu (%d large): pairs %lld (brute force %lld), %.2f per particle\n",
                cfg<R, E>().c_str(), h.n, nl, (long long)sim.report().neighbor_pairs, (long long)brute, per);
    EXPECT_EQ(sim.report().neighbor_pairs, brute) << n;
    EXPECT_LT(per, 8.0) << n;
    EXPECT_LT(per, 1.15 * per_first) << n;
  }
}

// ------------------------------------------------------------------ float far from the origin

// Positions are double at either precision and every contact is computed relative to a particle
// (core/particles.hpp, walls.hpp "seen from"), so a float run's geometry does not depend on where
// in the domain it is. Float against double, near the origin and far from it (|x| = 1.4-1.7 m, the
// far end of the thesis's 1.6 m Run B drum):
//  (a) the contact force of two 1 mm spheres with a prescribed overlap delta = 1e-4, 1e-3, 1e-2 r,
//      against Hertz 4/3 Y* sqrt(R*) delta^{3/2}. The pair's separation is formed in double and
//      rounded once, so the float overlap error is the rounding of |d| ~ 2r (ulp(2r) / 2) and of
//      r1 + r2 - |d|: relative force error <= 1.5 ulp(2r) / delta + 1e-5 (float arithmetic),
//      wherever the pair is. (With absolute float positions it was 1.5 ulp(|x|) / delta: 0.31 at
//      1e-4 r, 1 m from the origin.) Pass: double < 1e-6, float below that bound at every place.
//  (b) a sphere resting on a plane under gravity (E = 1e7 Pa: the static overlap is 0.59 um),
//      near the origin and at (1, 1, 1) m, dt = 1 us, e = 0.1: the time-averaged overlap over the
//      last 2000 of 4000 steps against the Hertz static overlap. Pass: double and float within
//      1e-3 at both places (float measured within 1e-4: the overlap is 5000 float ulps of r).
//  (c) a free particle at 1 cm/s, dt = 1e-6 s, 1000 steps (1e-8 m a step, below half a float ulp
//      at 1 m): the drift is added in double, so it moves the distance v t to the rounding of
//      v dt in float (relative 6e-8 a step). Pass: within 1e-6 relative at 0.07 and 1 m.
//  (d) at the far end of a drum 1.6 m long (R = 0.1 m, axis y, centred on the origin): a sphere
//      pressed into the end plate at y = 0.8 m, one pressed into the mantle there, and two
//      ellipsoids (thesis prolates 3 x 6 x 3 mm) pressed together beside them, each at overlap
//      1e-2 of its smallest size, and an ellipsoid on each wall; float's force against double's (the
//      physics is checked against theory elsewhere). Pass: spheres < 3e-5 relative (measured 1.2e-5;
//      the target for float anywhere in the domain is 1e-4), an ellipsoid on a wall < 1e-4; the
//      ellipsoid pair's far error within 2x its near-origin error + 1e-5 (the float Newton
//      tolerance, 2e-5 of the size, sets an ellipsoid's float error wherever it is).
TYPED_TEST(StabilityDynamicsDouble, FloatKeepsItsGeometryFarFromTheOrigin) {
  using E = typename TypeParam::execution_space;
  const double r = 1e-3, youngs = 1e7;
  const double ystar = effective_youngs(youngs, kNu, youngs, kNu);
  const double ulp2r = std::ldexp(1.0, -23 - 9);  // ulp of [2, 4) mm
  // (a) pair force.
  for (const Vec3<double> origin : {Vec3<double>{0.0011, 0.0013, 0.0007}, Vec3<double>{1.0, 0.6, 0.8}, Vec3<double>{0.05, 0.79, -0.06}}) {
    for (double frac : {1e-4, 1e-3, 1e-2}) {
      const double delta = frac * r;
      const Vec3<double> n = normalized(Vec3<double>{0.3, -0.5, 0.8});
      const Vec3<double> xa = origin, xb = origin + (2 * r - delta) * n;
      const double hertz = 4.0 / 3.0 * ystar * std::sqrt(r / 2) * std::pow(delta, 1.5);
      double err[2];
      for (int prec = 0; prec < 2; ++prec) {
        Scene s = test::basic_scene(youngs, 0.5, 0.5, 1e-6);
        s.simulation.gravity = {0, 0, 0};
        s.numerics.sort_particles = false;
        s.species.push_back(test::sphere_species("a", r));
        auto force = [&](auto& sim) {
          sim.add_particle(0, xa, {0, 0, 0});
          sim.add_particle(0, xb, {0, 0, 0});
          sim.setup();
          auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().f);
          return std::sqrt(double(f(0, 0)) * f(0, 0) + double(f(0, 1)) * f(0, 1) + double(f(0, 2)) * f(0, 2));
        };
        if (prec == 0) {
          Simulation<double, E> sim(s);
          err[0] = std::fabs(force(sim) / hertz - 1);
        } else {
          Simulation<float, E> sim(s);
          err[1] = std::fabs(force(sim) / hertz - 1);
        }
      }
      const double bound = 1.5 * ulp2r / delta + 1e-5;
      std::printf("[measured] %s pair force at |x| = %.3g m, delta = %.0e r: relative error double %.1e, float %.1e "
                  "(rounding bound %.1e)\n",
                  test::backend_name<E>(), norm(origin), frac, err[0], err[1], bound);
      EXPECT_LT(err[0], 1e-6);
      EXPECT_LT(err[1], bound);
    }
  }
  // (b) resting sphere.
  const double m = sphere_mass(r), g = 9.81;
  const double static_overlap = std::pow(m * g / (4.0 / 3.0 * ystar * std::sqrt(r)), 2.0 / 3.0);
  for (const Vec3<double> origin : {Vec3<double>{0, 0, 0}, Vec3<double>{1, 1, 1}}) {
    double mean[2] = {0, 0};
    bool finite = true;
    for (int prec = 0; prec < 2; ++prec) {
      Scene s = test::basic_scene(youngs, 0.1, 0.5, 1e-6);
      PlaneSpec p = test::floor_plane(origin.z);
      s.planes.push_back(p);
      s.species.push_back(test::sphere_species("a", r));
      auto run = [&](auto& sim) {
        sim.add_particle(0, origin + Vec3<double>{0, 0, r}, {0, 0, 0});
        sim.setup();
        double sum = 0;
        int n = 0;
        for (int k = 0; k < 4000; ++k) {
          sim.step();
          if (k >= 2000 && k % 10 == 0) {
            const double z = sim.host_particles().x(0, 2);
            finite = finite && std::isfinite(z);
            sum += origin.z + r - z, ++n;
          }
        }
        return sum / n;
      };
      if (prec == 0) {
        Simulation<double, E> sim(s);
        mean[0] = run(sim);
      } else {
        Simulation<float, E> sim(s);
        mean[1] = run(sim);
      }
    }
    const double e0 = mean[0] / static_overlap - 1, e1 = mean[1] / static_overlap - 1;
    std::printf("[measured] %s resting sphere at |x| = %.3g m: mean overlap double %.4g m, float %.4g m (Hertz %.4g): "
                "double %+.2e, float %+.2e relative\n",
                test::backend_name<E>(), norm(origin), mean[0], mean[1], static_overlap, e0, e1);
    EXPECT_TRUE(finite);
    EXPECT_LT(std::fabs(e0), 1e-3);
    EXPECT_LT(std::fabs(e1), 1e-3);
  }
  // (c) slow free flight.
  for (double x0 : {0.07, 1.0}) {
    Scene s = test::basic_scene(youngs, 0.5, 0.5, 1e-6);
    s.simulation.gravity = {0, 0, 0};
    s.species.push_back(test::sphere_species("a", r));
    Simulation<float, E> sim(s);
    sim.add_particle(0, {x0, 0, 0}, {0.01, 0, 0});
    sim.setup();
    const double start = sim.host_particles().x(0, 0);
    sim.advance(1000);
    const double moved = sim.host_particles().x(0, 0) - start, expected = 1000 * 0.01 * 1e-6;
    std::printf("[measured] %s float free flight at x = %g m, v = 1 cm/s, dt = 1 us, 1000 steps: moved %.6e m of %.6e "
                "(%+.1e relative)\n",
                test::backend_name<E>(), x0, moved, expected, moved / expected - 1);
    EXPECT_LT(std::fabs(moved / expected - 1), 1e-6);
  }
  // (d) the far end of a 1.6 m drum.
  const double R = 0.1, half_length = 0.8;
  const double ea = 3e-3, eb = 6e-3;  // prolate semi-axes (a = c = 3 mm, b = 6 mm)
  auto drum_scene = [&]() {
    Scene s = test::basic_scene(youngs, 0.5, 0.5, 1e-6);
    s.simulation.gravity = {0, 0, 0};
    s.numerics.sort_particles = false;
    s.drum.enabled = true;
    s.drum.radius = R;
    s.drum.length = 2 * half_length;
    s.drum.mantle_material = s.drum.end_material = "glass";
    s.species.push_back(test::sphere_species("a", r));
    s.species.push_back(test::superquadric_species("p", ea, eb, ea));
    return s;
  };
  // Each case: particles placed, the force on particle 0 read after setup().
  struct Case { const char* name; std::vector<std::pair<int, Vec3<double>>> parts; };
  auto ellipsoid_pair = [&](const Vec3<double>& c) {
    // Side by side along x (the short axes face each other), pressed by 1e-2 a.
    return std::vector<std::pair<int, Vec3<double>>>{{1, c}, {1, c + Vec3<double>{2 * ea - 1e-2 * ea, 0, 0}}};
  };
  const Vec3<double> near{0.0013, 0.0021, -0.0017}, far{0.011, 0.77, -0.052};
  const std::vector<Case> cases = {
      {"sphere on the end plate", {{0, Vec3<double>{0.02, half_length - r + 1e-2 * r, -0.03}}}},
      {"sphere on the mantle", {{0, Vec3<double>{0, half_length - 0.05, -(R - r + 1e-2 * r)}}}},
      {"ellipsoid on the end plate", {{1, Vec3<double>{0.02, half_length - eb + 1e-2 * ea, -0.03}}}},
      {"ellipsoid on the mantle", {{1, Vec3<double>{0, half_length - 0.05, -(R - ea + 1e-2 * ea)}}}},
      {"ellipsoid pair near the origin", ellipsoid_pair(near)},
      {"ellipsoid pair at the far end", ellipsoid_pair(far)},
  };
  double ell_err[2] = {0, 0};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    double fmag[2];
    for (int prec = 0; prec < 2; ++prec) {
      auto force = [&](auto& sim) {
        for (const auto& [sp, x] : cases[c].parts) sim.add_particle(sp, x, {0, 0, 0});
        sim.setup();
        auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.particles().f);
        return std::sqrt(double(f(0, 0)) * f(0, 0) + double(f(0, 1)) * f(0, 1) + double(f(0, 2)) * f(0, 2));
      };
      if (prec == 0) {
        Simulation<double, E, true> sim(drum_scene());
        fmag[0] = force(sim);
      } else {
        Simulation<float, E, true> sim(drum_scene());
        fmag[1] = force(sim);
      }
    }
    const double err = std::fabs(fmag[1] / fmag[0] - 1);
    std::printf("[measured] %s 1.6 m drum, %s: force double %.6e N, float %.6e N, relative difference %.1e\n",
                test::backend_name<E>(), cases[c].name, fmag[0], fmag[1], err);
    EXPECT_GT(fmag[0], 0.0) << cases[c].name;
    if (c < 2) EXPECT_LT(err, 3e-5) << cases[c].name;  // measured 1.2e-5 and 7e-6
    else if (c < 4) EXPECT_LT(err, 1e-4) << cases[c].name;
    else ell_err[c - 4] = err;
  }
  EXPECT_LT(ell_err[1], 2 * ell_err[0] + 1e-5);
}

// ------------------------------------------------------------------ long closed elastic system

// Four elastic (e = 1), frictionless spheres of 1 mm in a closed 6 mm box of six planes, no
// gravity, initial speeds 0.5 m/s in random directions, E = 1e7 Pa, dt = 2.5 µs (~110 steps per
// wall contact, 0.03 T_R), 1e6 steps (2.5 s, ~2500 wall and pair collisions). Nothing dissipates,
// so the kinetic energy, sampled when no contact is open, must return to its initial value.
// Theory: velocity Verlet is symplectic, but the Hertz force ~ delta^{3/2} is not smooth where a
// contact opens and closes, so each collision leaves a small energy error of either sign (measured
// for one sphere between two walls: standard deviation 4e-5 of its kinetic energy per collision at
// 55 steps per contact, 1e-5 at 110, mean 20x smaller: second order in dt/t_c, not biased). Over N
// collisions the errors add as a random walk, sqrt(2500) x 1e-5 ~ 5e-4: there is no systematic
// drift. Pass: |KE/KE0 - 1| < 2e-3 (4x the random-walk estimate) at every contact-free sample, in
// double and float (float's round-off per collision, ~1e-7, adds far less). Serial double runs
// the full 1e6 steps (the per-step cost of four particles is all kernel launches and fences,
// ~10 µs); Serial float runs 1e5 steps and OpenMP (whose thread barriers cost more than the
// work for four particles) 5e4, with the same bound, so that the suite stays within its budget.
TYPED_TEST(StabilityDynamics, LongElasticSystemConservesEnergy) {
  using R = typename TypeParam::real_type;
  using E = typename TypeParam::execution_space;
  const double r = 1e-3, side = 6e-3;
  Scene s = test::basic_scene(1e7, 1.0, 0.0, 2.5e-6);
  s.simulation.gravity = {0, 0, 0};
  // The full list stores each particle's sum instead of zeroing and adding: no extra fill kernels
  // per step, which for four particles are most of the cost.
  s.numerics.accumulation = Accumulation::Full;
  s.species.push_back(test::sphere_species("a", r));
  const Vec3d normals[6] = {{0, 0, 1}, {0, 0, -1}, {0, 1, 0}, {0, -1, 0}, {1, 0, 0}, {-1, 0, 0}};
  for (const Vec3d& nv : normals) {
    PlaneSpec p = test::floor_plane();
    p.name = "wall";
    p.normal = nv;
    for (int d = 0; d < 3; ++d) p.point[d] = nv[d] < 0 ? side : 0;
    s.planes.push_back(p);
  }
  Simulation<R, E> sim(s);
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  const Vec3<double> starts[4] = {{1.5e-3, 1.5e-3, 1.5e-3}, {4.5e-3, 1.5e-3, 4.5e-3}, {1.5e-3, 4.5e-3, 4.5e-3}, {4.5e-3, 4.5e-3, 1.5e-3}};
  for (const auto& x : starts) sim.add_particle(0, x, 0.5 * normalized(Vec3<double>{g(rng), g(rng), g(rng)}));
  sim.setup();
  const double ke0 = sim.energy().kinetic_translational;
  const std::int64_t steps = exec_is_serial<E>() ? (sizeof(R) == 8 ? 1000000 : 100000) : 50000;
  double worst = 0;
  int samples = 0, nonfinite = 0;
  std::int64_t wall_contacts_seen = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; k < steps; ++k) {
    sim.step();
    const StepReport& rep = sim.report();
    nonfinite += rep.nonfinite;
    wall_contacts_seen += rep.wall_contacts > 0;
    if (k % 250 == 0 && rep.contacts == 0 && rep.wall_contacts == 0) {
      worst = std::max(worst, std::fabs(sim.energy().kinetic_translational / ke0 - 1));
      ++samples;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double final_dev = sim.energy().kinetic_translational / ke0 - 1;
  std::printf("[measured] %s closed elastic box, %lld steps in %.1f s: max |KE/KE0 - 1| %.2e over %d contact-free samples, "
              "final %+.2e, steps with a wall contact %lld\n",
              cfg<R, E>().c_str(), (long long)steps, wall, worst, samples, final_dev, (long long)wall_contacts_seen);
  EXPECT_EQ(nonfinite, 0);
  EXPECT_GT(samples, int(steps / 1000));
  EXPECT_LT(worst, 2e-3);
}

}  // namespace
}  // namespace tumbler
