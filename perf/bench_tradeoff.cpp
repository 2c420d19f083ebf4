// The speed/accuracy trade, knob by knob (docs/performance.md, "Speed against accuracy"):
// for each setting, its cost and its error against a reference, printed as JSON lines.
//
//   precision x dt/T_R   error: restitution of a head-on sphere impact (e = 0.5), energy kept by
//                        an elastic impact, peak contact force against Hertz's closed form;
//                        cost: wall seconds per simulated second of the 18k drum (rate and dt)
//   Newton tolerance, iteration cap, curvature rule (superquadrics)
//                        error: Hertz normal force of 400 random ellipsoid pairs (the thesis's
//                        prolate 2:1 and oblate 6:1.5:6, 0.1-3% overlap, warm-started from a
//                        nearby configuration, as in a run) against a tight cold reference;
//                        cost: particle-steps/s of the 5k ellipsoid drum
//   solver shortcuts     (lazy Hessian, ellipsoid closed forms, predicted surface-point stop, surface
//                        points started from the midway gauge) each
//                        off: the same pairs, and the same pairs made blocky (n = 4); error: force,
//                        overlap, normal, contact point and curvature radius against a tight cold
//                        solve without shortcuts; cost: ns per warm solve
//   skin, separation cache, accumulation
//                        error: none by construction (shown: positions after 200 steps against
//                        the reference setting); cost: particle-steps/s of the drum
//
//   bench_tradeoff --sphere-state S.h5 --ellipsoid-state E.h5 [--steps N] [--only accuracy|cost]
// (S.h5: a settled perf/scenes/peer_drum.toml, E.h5: a settled perf/scenes/drum_ellipsoids_5k.toml;
// perf/run makes both.)
#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/kokkos_compat.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine/engine.hpp"
#include "kernels/engine/stepper.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "kernels/forces/superquadric_pair.hpp"
#include "tests/scene_builder.hpp"

namespace {
using namespace tumbler;

constexpr double kRadius = 1.2e-3, kDensity = 2500, kYoungs = 1e7, kPoisson = 0.25;

double rayleigh_time(double r) {
  const double shear = kYoungs / (2 * (1 + kPoisson));
  return M_PI * r * std::sqrt(kDensity / shear) / (0.1631 * kPoisson + 0.8766);
}

struct Impact { double restitution = 0, peak_force = 0; };

// Two equal spheres meeting head-on at relative speed v, no gravity.
template <class Real>
Impact head_on(double dt, double e, double v) {
  Scene s = test::basic_scene(kYoungs, e, 0.0, dt);
  s.simulation.gravity = {0, 0, 0};
  s.species.push_back(test::sphere_species("bead", kRadius));
  Simulation<Real, Kokkos::Serial, false> sim(s);
  sim.add_particle(0, {0, 0, 0}, {0.5 * v, 0, 0});
  sim.add_particle(0, {2 * kRadius + 2 * v * dt, 0, 0}, {-0.5 * v, 0, 0});
  sim.setup();
  double max_overlap = 0;
  bool touched = false;
  for (int k = 0; k < 2000000; ++k) {
    sim.step();
    const auto h = sim.host_particles();
    const double d = std::fabs(h.x(1, 0) - h.x(0, 0));
    const double ov = 2 * kRadius - d;
    if (ov > 0) { touched = true; max_overlap = std::max(max_overlap, ov); }
    if (touched && ov < 0) break;
  }
  const auto h = sim.host_particles();
  const double r_eff = 0.5 * kRadius;
  const double e_star = kYoungs / (2 * (1 - kPoisson * kPoisson));
  return {(h.v(1, 0) - h.v(0, 0)) / v, 4.0 / 3.0 * e_star * std::sqrt(r_eff) * std::pow(max_overlap, 1.5)};
}

double hertz_peak_force(double v) {
  const double m = kDensity * 4.0 / 3.0 * M_PI * kRadius * kRadius * kRadius;
  const double m_eff = 0.5 * m, r_eff = 0.5 * kRadius, e_star = kYoungs / (2 * (1 - kPoisson * kPoisson));
  const double delta = std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4);
  return 4.0 / 3.0 * e_star * std::sqrt(r_eff) * std::pow(delta, 1.5);
}

void accuracy_spheres() {
  const double tr = rayleigh_time(kRadius), v = 0.5;
  const double f_ref = hertz_peak_force(v);
  for (const double frac : {0.02, 0.05, 0.1, 0.2, 0.3, 0.5}) {
    for (const bool fl : {false, true}) {
      const double dt = frac * tr;
      const Impact damped = fl ? head_on<float>(dt, 0.5, v) : head_on<double>(dt, 0.5, v);
      const Impact elastic = fl ? head_on<float>(dt, 1.0, v) : head_on<double>(dt, 1.0, v);
      std::printf(
          "{\"study\": \"dt\", \"precision\": \"%s\", \"dt_over_rayleigh\": %.3g, \"dt\": %.4g, \"restitution_error\": %.3e, "
          "\"elastic_energy_error\": %.3e, \"peak_force_error\": %.3e}\n",
          fl ? "float" : "double", frac, dt, (damped.restitution - 0.5) / 0.5, elastic.restitution * elastic.restitution - 1.0,
          elastic.peak_force / f_ref - 1.0);
      std::fflush(stdout);
    }
  }
}

// Random ellipsoid pairs of the thesis's shapes at a given overlap, with a warm start from a
// configuration one typical step away (as in a run), and the force each knob setting gives.
struct PairCase {
  SuperquadricShape<double> a, b;
  Quat<double> qa, qb, qb_prev;
  Vec3<double> xb, xb_prev;
};

std::vector<PairCase> ellipsoid_pairs(int count) {
  const SuperquadricShape<double> prolate{1.2e-3, 2.4e-3, 1.2e-3, 2, 2}, oblate{3e-3, 0.75e-3, 3e-3, 2, 2};
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1, 1), w(0, 1);
  auto random_quat = [&] { return quat_axis_angle(Vec3<double>{u(g), u(g), u(g)}, M_PI * w(g)); };
  std::vector<PairCase> out;
  while (int(out.size()) < count) {
    PairCase c;
    c.a = w(g) < 0.5 ? prolate : oblate;
    c.b = w(g) < 0.5 ? prolate : oblate;
    c.qa = random_quat();
    c.qb = random_quat();
    const Vec3<double> dir = normalized(Vec3<double>{u(g), u(g), u(g)});
    const double smallest = std::min({c.a.a, c.a.b, c.a.c, c.b.a, c.b.b, c.b.c});
    const double target = (0.001 + 0.03 * w(g)) * smallest;  // overlap: 0.1-3% of the smallest semi-axis
    double lo = 0, hi = 1e-2;
    for (int k = 0; k < 80; ++k) {  // the distance along dir with that overlap
      const double mid = 0.5 * (lo + hi);
      const auto r = superquadric_contact(c.a, Vec3<double>{}, c.qa, c.b, mid * dir, c.qb);
      if (r.contact && r.overlap > target) lo = mid; else hi = mid;
    }
    c.xb = lo * dir;
    // One step earlier: 1e-5 s at 0.5 m/s and 20 rad/s.
    c.xb_prev = c.xb - 5e-6 * normalized(Vec3<double>{u(g), u(g), u(g)});
    c.qb_prev = quat_axis_angle(Vec3<double>{u(g), u(g), u(g)}, 2e-4) * c.qb;
    out.push_back(c);
  }
  return out;
}

struct ForceErrors {
  double median = 0, max = 0, ns_per_pair = 0;
  // Largest errors of the geometry against the reference: overlap / smallest semi-axis, normal
  // [rad], contact point / smallest semi-axis, curvature radius (relative, either body).
  double overlap_max = 0, normal_max = 0, point_max = 0, radius_max = 0;
  int fallbacks = 0;
};

// shortcuts: which shortcuts of the solve are taken (kernels/geometry/superquadric_contact.hpp); the
// reference is a cold solve at tolerance 1e-12 without any.
ForceErrors ellipsoid_force_errors(const std::vector<PairCase>& pairs, const SqContactOptions<double>& opt, bool bounding,
                                   const detail::SqShortcuts& shortcuts = {}) {
  SqContactOptions<double> ref_opt;
  ref_opt.tolerance = 1e-12;
  ref_opt.max_iterations = 100;
  const detail::SqShortcuts none{false, false, false, false};
  auto solve = [](const detail::SqShortcuts& sc, const PairCase& c, const Vec3<double>& xb, const Quat<double>& qb,
                  const SqContactOptions<double>& o, const SqWarmStart<double>& w) {
    return detail::superquadric_contact_with(sc, c.a, Vec3<double>{}, c.qa, c.b, xb, qb, o, w);
  };
  std::vector<double> err;
  ForceErrors fe;
  double seconds = 0;
  // Cost: the warm-started solves of all pairs, best of 5 passes (the machine is shared).
  std::vector<SqWarmStart<double>> warm;
  for (const auto& c : pairs) warm.push_back(solve(shortcuts, c, c.xb_prev, c.qb_prev, opt, {}).warm);
  seconds = INFINITY;
  for (int pass = 0; pass < 5; ++pass) {
    const auto t0 = std::chrono::steady_clock::now();
    double sink = 0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto& c = pairs[k];
      sink += solve(shortcuts, c, c.xb, c.qb, opt, warm[k]).overlap;
    }
    seconds = std::min(seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (sink == 12345.0) std::printf(" ");
  }
  std::size_t idx = 0;
  for (const auto& c : pairs) {
    const auto ref = solve(none, c, c.xb, c.qb, ref_opt, {});
    const auto r = solve(shortcuts, c, c.xb, c.qb, opt, warm[idx++]);
    fe.fallbacks += r.fallback ? 1 : 0;
    const double smallest = std::min({c.a.a, c.a.b, c.a.c, c.b.a, c.b.b, c.b.c});
    fe.overlap_max = std::max(fe.overlap_max, std::fabs(r.overlap - ref.overlap) / smallest);
    fe.normal_max = std::max(fe.normal_max, std::atan2(norm(cross(r.normal, ref.normal)), dot(r.normal, ref.normal)));
    fe.point_max = std::max(fe.point_max, norm(r.point - ref.point) / smallest);
    fe.radius_max = std::max({fe.radius_max, std::fabs(r.radius_a / ref.radius_a - 1), std::fabs(r.radius_b / ref.radius_b - 1)});
    const double ra = bounding_radius(c.a), rb = bounding_radius(c.b);
    const double r_ref = combine_radii(ref.radius_a, ref.radius_b);
    const double r_eff = bounding ? ra * rb / (ra + rb) : combine_radii(r.radius_a, r.radius_b);
    const double f_ref = std::sqrt(r_ref) * std::pow(std::max(ref.overlap, 0.0), 1.5);
    const double f = r.contact && r.converged ? std::sqrt(r_eff) * std::pow(std::max(r.overlap, 0.0), 1.5) : 0.0;
    err.push_back(std::fabs(f / f_ref - 1.0));
  }
  std::sort(err.begin(), err.end());
  fe.median = err[err.size() / 2];
  fe.max = err.back();
  fe.ns_per_pair = 1e9 * seconds / double(pairs.size());
  return fe;
}

void accuracy_superquadrics() {
  const auto pairs = ellipsoid_pairs(400);
  auto report = [&](const char* knob, double tol, int cap, bool bounding, bool obb = true) {
    SqContactOptions<double> o;
    o.tolerance = tol;
    o.max_iterations = cap;
    o.use_obb = obb;
    const ForceErrors fe = ellipsoid_force_errors(pairs, o, bounding);
    std::printf(
        "{\"study\": \"%s\", \"newton_tolerance\": %.0e, \"newton_max_iterations\": %d, \"curvature\": \"%s\", "
        "\"force_error_median\": %.3e, \"force_error_max\": %.3e, \"fallbacks\": %d, \"ns_per_warm_pair\": %.0f}\n",
        knob, tol, cap, bounding ? "bounding" : "mean", fe.median, fe.max, fe.fallbacks, fe.ns_per_pair);
    std::fflush(stdout);
  };
  for (const double tol : {1e-3, 1e-4, 1e-6, 1e-8, 1e-10}) report("newton_tolerance", tol, 16, false);
  for (const int cap : {1, 2, 4, 8, 16}) report("newton_max_iterations", 1e-8, cap, false);
  report("curvature", 1e-8, 16, true);
  report("oriented_box_test_off", 1e-8, 16, false, false);
  // The solver's shortcuts, each turned off alone and all together, on the ellipsoid pairs and on
  // the same pairs made blocky (n = 4), where the ellipsoid path does not apply.
  auto with_n = [&](double n) {
    std::vector<PairCase> v = pairs;
    for (auto& c : v) c.a.n1 = c.a.n2 = c.b.n1 = c.b.n2 = n;
    return v;
  };
  const auto blocky = with_n(4);
  const struct { const char* name; detail::SqShortcuts sc; } settings[] = {
      {"all (default)", {}},
      {"lazy_hessian off", {false, true, true, true}},
      {"ellipsoid_closed_form off", {true, false, true, true}},
      {"predicted_surface_stop off", {true, true, false, true}},
      {"reuse_midway_gauge off", {true, true, true, false}},
      {"none", {false, false, false, false}}};
  for (const double n : {2.0, 4.0}) {
    for (const auto& st : settings) {
      const ForceErrors fe = ellipsoid_force_errors(n == 2.0 ? pairs : blocky, SqContactOptions<double>{}, false, st.sc);
      std::printf(
          "{\"study\": \"solver_shortcuts\", \"shapes\": \"%s\", \"shortcuts\": \"%s\", \"force_error_median\": %.3e, "
          "\"force_error_max\": %.3e, \"overlap_error_max\": %.3e, \"normal_error_max\": %.3e, \"point_error_max\": %.3e, "
          "\"radius_error_max\": %.3e, \"fallbacks\": %d, \"ns_per_warm_pair\": %.0f}\n",
          n == 2.0 ? "ellipsoids" : "n = 4", st.name, fe.median, fe.max, fe.overlap_max, fe.normal_max, fe.point_max,
          fe.radius_max, fe.fallbacks, fe.ns_per_pair);
      std::fflush(stdout);
    }
  }
}

// Drum throughput of a settled state with one knob changed; positions after the run, to show
// that knobs which should not change the physics do not.
struct Cost { double rate = 0; HostParticles end; };

Cost drum_cost(const std::string& scene_file, const std::string& state, long steps, const std::string& backend,
               const std::function<void(Scene&)>& knob) {
  Scene s = io::load_scene(scene_file);
  knob(s);
  auto e = make_engine(s, backend);
  e->restore(io::read_checkpoint(state));
  e->advance(5);  // first steps: list and caches warm
  const auto t0 = std::chrono::steady_clock::now();
  e->advance(steps);
  Kokkos::fence();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {double(steps) * double(e->size()) / wall, e->host_particles()};
}

double max_position_difference(const HostParticles& a, const HostParticles& b) {
  // Particles may be stored in another order: match by id.
  std::vector<std::size_t> row(a.n + b.n + 16, std::size_t(-1));
  for (std::size_t i = 0; i < b.n; ++i) if (std::size_t(b.id(i)) < row.size()) row[std::size_t(b.id(i))] = i;
  double worst = 0;
  for (std::size_t i = 0; i < a.n; ++i) {
    const std::size_t j = std::size_t(a.id(i)) < row.size() ? row[std::size_t(a.id(i))] : std::size_t(-1);
    if (j == std::size_t(-1)) return INFINITY;
    for (int d = 0; d < 3; ++d) worst = std::max(worst, std::fabs(a.x(i, d) - b.x(j, d)));
  }
  return worst;
}

void costs(const std::string& root, const std::string& sphere_state, const std::string& ell_state, long steps) {
  const std::string spheres = root + "/perf/scenes/peer_drum.toml", ellipsoids = root + "/perf/scenes/drum_ellipsoids_5k.toml";
  const double tr = rayleigh_time(kRadius);
  auto line = [](const char* study, const std::string& setting, const char* scene, double rate, double dx, double dt, std::size_t n) {
    std::printf("{\"study\": \"%s\", \"setting\": \"%s\", \"scene\": \"%s\", \"particle_steps_per_s\": %.4g, "
                "\"wall_s_per_simulated_s\": %.4g, \"max_position_difference_over_radius\": %.3e}\n",
                study, setting.c_str(), scene, rate, double(n) / (rate * dt), dx / kRadius);
    std::fflush(stdout);
  };
  const Cost ref = drum_cost(spheres, sphere_state, steps, "openmp", [](Scene&) {});
  const std::size_t n_s = ref.end.n;
  line("precision", "double", "spheres_18k", ref.rate, 0, 1e-5, n_s);
  const Cost fl = drum_cost(spheres, sphere_state, steps, "openmp", [](Scene& s) { s.simulation.precision = Precision::Float; });
  line("precision", "float", "spheres_18k", fl.rate, max_position_difference(ref.end, fl.end), 1e-5, n_s);
  for (const double skin_d : {0.02, 0.05, 0.1, 0.2, 0.4}) {
    const Cost c = drum_cost(spheres, sphere_state, steps, "openmp", [&](Scene& s) { s.numerics.skin = skin_d * 2 * kRadius; });
    line("skin", std::to_string(skin_d) + " d_small", "spheres_18k", c.rate, max_position_difference(ref.end, c.end), 1e-5, n_s);
  }
  for (const char* acc : {"half_atomic", "half_scatter", "full"}) {
    const Cost c = drum_cost(spheres, sphere_state, steps, "openmp", [&](Scene& s) {
      s.numerics.accumulation = std::string(acc) == "full" ? Accumulation::Full
                                : std::string(acc) == "half_scatter" ? Accumulation::HalfScatter : Accumulation::HalfAtomic;
    });
    line("accumulation", acc, "spheres_18k", c.rate, max_position_difference(ref.end, c.end), 1e-5, n_s);
  }
  // Model only what a scene needs: rolling friction on, and the sphere bed run by the engine
  // compiled for superquadrics (what a build without per-scene specialisation would run).
  const Cost roll = drum_cost(spheres, sphere_state, steps, "openmp", [](Scene& s) { s.interaction_default.rolling_friction = 0.05; });
  line("model", "rolling_friction 0.05 (off: the reference)", "spheres_18k", roll.rate, 0, 1e-5, n_s);
  {
    Scene s = io::load_scene(spheres);
    Simulation<double, Kokkos::DefaultHostExecutionSpace, true> generic(s);
    generic.restore(io::read_checkpoint(sphere_state));
    generic.advance(5);
    const auto t0 = std::chrono::steady_clock::now();
    generic.advance(steps);
    Kokkos::fence();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    line("model", "spheres in the superquadric engine", "spheres_18k", double(steps) * double(generic.size()) / wall,
         max_position_difference(ref.end, generic.host_particles()), 1e-5, n_s);
  }
  // dt: the drum's cost per simulated second scales as 1/dt at a fixed rate.
  for (const double frac : {0.05, 0.1, 0.2, 0.3}) line("dt", std::to_string(frac) + " T_R", "spheres_18k", ref.rate, 0, frac * tr, n_s);

  const long esteps = std::max(20L, steps / 10);
  const Cost eref = drum_cost(ellipsoids, ell_state, esteps, "openmp", [](Scene&) {});
  const std::size_t n_e = eref.end.n;
  line("newton_tolerance", "1e-08", "ellipsoids_5k", eref.rate, 0, 1e-5, n_e);
  for (const double tol : {1e-4, 1e-6, 1e-10}) {
    const Cost c = drum_cost(ellipsoids, ell_state, esteps, "openmp", [&](Scene& s) { s.numerics.newton_tolerance = tol; });
    char b[32];
    std::snprintf(b, sizeof b, "%.0e", tol);
    line("newton_tolerance", b, "ellipsoids_5k", c.rate, max_position_difference(eref.end, c.end), 1e-5, n_e);
  }
  for (const int cap : {2, 4, 8}) {
    const Cost c = drum_cost(ellipsoids, ell_state, esteps, "openmp", [&](Scene& s) { s.numerics.newton_max_iterations = cap; });
    line("newton_max_iterations", std::to_string(cap), "ellipsoids_5k", c.rate, max_position_difference(eref.end, c.end), 1e-5, n_e);
  }
  const Cost cb = drum_cost(ellipsoids, ell_state, esteps, "openmp", [](Scene& s) { s.numerics.curvature = CurvatureRule::Bounding; });
  line("curvature", "bounding", "ellipsoids_5k", cb.rate, max_position_difference(eref.end, cb.end), 1e-5, n_e);
  const Cost nc = drum_cost(ellipsoids, ell_state, esteps, "openmp", [](Scene& s) { s.numerics.separation_cache = false; });
  line("separation_cache", "off", "ellipsoids_5k", nc.rate, max_position_difference(eref.end, nc.end), 1e-5, n_e);
  const Cost ef = drum_cost(ellipsoids, ell_state, esteps, "openmp", [](Scene& s) { s.simulation.precision = Precision::Float; });
  line("precision", "float", "ellipsoids_5k", ef.rate, max_position_difference(eref.end, ef.end), 1e-5, n_e);
}

}  // namespace

int main(int argc, char** argv) {
  std::string sphere_state, ell_state, only;
  long steps = 1000;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] { return k + 1 < argc ? std::string(argv[++k]) : std::string(); };
    if (a == "--sphere-state") sphere_state = next();
    else if (a == "--ellipsoid-state") ell_state = next();
    else if (a == "--steps") steps = std::atol(next().c_str());
    else if (a == "--only") only = next();
    else { std::fprintf(stderr, "bench_tradeoff: unknown option %s\n", a.c_str()); return 2; }
  }
  tumbler::initialize_kokkos(-1);
  int rc = 0;
  try {
    if (only != "cost") { accuracy_spheres(); accuracy_superquadrics(); }
    if (only != "accuracy") {
      if (sphere_state.empty() || ell_state.empty())
        throw tumbler::Error("bench_tradeoff", "the cost study needs --sphere-state and --ellipsoid-state", "settled checkpoints (perf/run makes them)");
      costs(TUMBLER_SOURCE_DIR, sphere_state, ell_state, steps);
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bench_tradeoff: error: %s\n", ex.what());
    rc = 1;
  }
  Kokkos::finalize();
  return rc;
}
