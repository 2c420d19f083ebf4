// Scene-level throughput: settle a scene (untimed), then time a number of steps and print one
// JSON object with particle-steps per second, per backend, thread count and precision.
//   bench_drum SCENE [--settle-steps S] [--steps N] [--backend serial|openmp|cuda] [--float]
//              [--accumulation A] [--save CKPT | --resume CKPT]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENE [--settle-steps S] [--steps N] [--backend B] [--float] [--accumulation A]\n", argv[0]);
    return 2;
  }
  std::string scene_path = argv[1], backend;
  long settle = 20000, steps = 2000;
  bool use_float = false;
  std::string acc, save, resume;
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] { return k + 1 < argc ? std::string(argv[++k]) : std::string(); };
    if (a == "--settle-steps") settle = std::atol(next().c_str());
    else if (a == "--steps") steps = std::atol(next().c_str());
    else if (a == "--backend") backend = next();
    else if (a == "--float") use_float = true;
    else if (a == "--accumulation") acc = next();
    else if (a == "--save") save = next();      // write the settled state here
    else if (a == "--resume") resume = next();  // start from a saved settled state
    else { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
  }
  tumbler::initialize_kokkos(-1);
  int rc = 0;
  try {
    tumbler::Scene s = tumbler::io::load_scene(scene_path);
    if (use_float) s.simulation.precision = tumbler::Precision::Float;
    if (acc == "half_atomic") s.numerics.accumulation = tumbler::Accumulation::HalfAtomic;
    else if (acc == "half_scatter") s.numerics.accumulation = tumbler::Accumulation::HalfScatter;
    else if (acc == "full") s.numerics.accumulation = tumbler::Accumulation::Full;
    auto e = tumbler::make_engine(s, backend);
    if (resume.empty()) {
      e->setup();
      e->advance(settle);
      if (!save.empty()) tumbler::io::write_checkpoint(save, e->state());
    } else {
      e->restore(tumbler::io::read_checkpoint(resume));
    }
    const auto rb = e->report().rebuilds;
    const auto t0 = std::chrono::steady_clock::now();
    e->advance(steps);
    Kokkos::fence();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& r = e->report();
    const double rate = double(steps) * double(e->size()) / wall;
    std::printf(
        "{\"scene\": \"%s\", \"particles\": %zu, \"backend\": \"%s\", \"threads\": %d, \"precision\": \"%s\", "
        "\"accumulation\": \"%s\", \"steps\": %ld, \"seconds\": %.4f, \"particle_steps_per_s\": %.4g, \"contacts\": %d, "
        "\"wall_contacts\": %d, \"rebuilds\": %lld, \"neighbor_pairs\": %lld, \"newton_solves\": %lld, \"newton_iterations\": %lld, "
        "\"newton_fallbacks\": %lld}\n",
        scene_path.c_str(), e->size(), e->backend().c_str(), Kokkos::DefaultHostExecutionSpace().concurrency(),
        e->precision().c_str(), e->accumulation().c_str(), steps, wall, rate, r.contacts, r.wall_contacts,
        (long long)(r.rebuilds - rb), (long long)r.neighbor_pairs, (long long)r.newton_solves, (long long)r.newton_iterations,
        (long long)r.newton_fallbacks);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bench_drum: error: %s\n", ex.what());
    rc = 1;
  }
  Kokkos::finalize();
  return rc;
}
