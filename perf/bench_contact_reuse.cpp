// The accuracy of superquadric contact reuse ([numerics] contact_reuse) on a flowing bed: from a
// settled state, a run with reuse and one that solves every step take the same step from the
// same state, again and again (the solving run is reset to the carrying one's state before each
// step), so the difference of their forces after the step is the error of carrying alone. Prints
// one JSON object: the distribution of |F_carried - F_solved| per particle, in units of the
// particle's weight m g and of its force |F_solved|, and the carried evaluations against the
// Newton solves that iterated (a warm solve already within tolerance is not counted as a solve).
//   bench_contact_reuse SCENE CKPT [--reuse B] [--steps N] [--every K]
// SCENE: the scene of the settled checkpoint CKPT (tumbler run ... with a [checkpoint]); B: the
// bound to measure (default 1e-4); N steps, a comparison every K of them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine/engine.hpp"

namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  try {
    if (argc < 3) throw tumbler::Error("bench_contact_reuse", "usage: SCENE CKPT [--reuse B] [--steps N] [--every K]");
    const std::string scene_path = argv[1], ckpt = argv[2];
    double bound = 1e-4;
    long steps = 200, every = 4;
    for (int k = 3; k < argc; ++k) {
      const std::string a = argv[k];
      auto next = [&] { return k + 1 < argc ? std::string(argv[++k]) : std::string(); };
      if (a == "--reuse") bound = std::atof(next().c_str());
      else if (a == "--steps") steps = std::atol(next().c_str());
      else if (a == "--every") every = std::max(1L, std::atol(next().c_str()));
      else throw tumbler::Error(a, "unknown option", "--reuse B, --steps N, --every K");
    }
    tumbler::Scene carry_scene = tumbler::io::load_scene(scene_path), solve_scene = carry_scene;
    carry_scene.numerics.contact_reuse = bound;
    solve_scene.numerics.contact_reuse = 0;
    const tumbler::RunState start = tumbler::io::read_checkpoint(ckpt);
    auto carrying = tumbler::make_engine(carry_scene, "serial");
    auto solving = tumbler::make_engine(solve_scene, "serial");
    carrying->restore(start);
    const double g = std::sqrt(carry_scene.simulation.gravity[0] * carry_scene.simulation.gravity[0] +
                               carry_scene.simulation.gravity[1] * carry_scene.simulation.gravity[1] +
                               carry_scene.simulation.gravity[2] * carry_scene.simulation.gravity[2]);
    std::vector<double> of_weight, of_force;
    for (long s = 0; s < steps; ++s) {
      if (s % every != 0) { carrying->advance(1); continue; }
      solving->restore(carrying->state());
      carrying->advance(1);
      solving->advance(1);
      const tumbler::RunState a = carrying->state(), b = solving->state();
      for (std::size_t i = 0; i < a.particles.n; ++i) {
        double d2 = 0, f2 = 0;
        for (int d = 0; d < 3; ++d) {
          const double fa = a.forces[3 * i + d], fb = b.forces[3 * i + d];
          d2 += (fa - fb) * (fa - fb);
          f2 += fb * fb;
        }
        const double mass = carrying->tables().species[std::size_t(a.particles.species(i))].mass;
        of_weight.push_back(std::sqrt(d2) / (mass * g));
        if (f2 > 0) of_force.push_back(std::sqrt(d2 / f2));
      }
    }
    const tumbler::StepReport& r = carrying->report();
    const double carried = double(r.contact_reuses) / std::max(1.0, double(r.contact_reuses + r.newton_solves));
    std::printf("{\"reuse\": %g, \"steps\": %ld, \"samples\": %zu, \"carried_per_carried_and_iterating_solves\": %.4f, "
                "\"error_of_weight\": {\"median\": %.3e, \"p99\": %.3e, \"max\": %.3e}, "
                "\"error_of_force\": {\"median\": %.3e, \"p99\": %.3e, \"max\": %.3e}}\n",
                bound, steps, of_weight.size(), carried, quantile(of_weight, 0.5), quantile(of_weight, 0.99),
                quantile(of_weight, 1.0), quantile(of_force, 0.5), quantile(of_force, 0.99), quantile(of_force, 1.0));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_contact_reuse: %s\n", e.what());
    return 1;
  }
  return 0;
}
