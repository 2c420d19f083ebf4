// Scene-level throughput: settle a scene (untimed), then time a number of steps and print one
// JSON object with particle-steps per second, per backend, thread count and precision.
//   bench_drum SCENE [--settle-steps S] [--steps N] [--backend serial|openmp|cuda] [--float]
//              [--accumulation A] [--pair-policy range|team [--team-size T] [--vector-length V]]
//              [--solve-lanes W] [--save CKPT | --resume CKPT [--tile K | --members M]]
// --pair-policy team: the row kernels on a team policy, T rows per team, V vector lanes per row
// (kernels/forces/accumulation.hpp; 0 = the backend's default), for measuring the GPU's choices.
// --solve-lanes W: ellipsoid solves W side by side on host backends (4, 8, 16; 1 one at a time;
// 0 the default, 16).
// --save with --resume writes the state after the timed steps (for comparing two builds bit by bit).
// --tile K replicates the resumed bed K times along the drum axis in a drum K times as long: a
// settled bed of any size without settling it (scaling runs; contact springs start at zero).
// --members M runs M copies of the resumed bed as one batch of ensemble members
// (kernels/engine/members.hpp): the same particles and contacts as --tile M, in M drums.
// memory_bytes_per_particle: growth of the resident set from before the engine was made to the
// end of the timed steps, per particle (SoA arrays, neighbour list, contact history, bins).
// device_memory_bytes_per_particle (CUDA builds): growth of the GPU memory in use over the same
// interval, per particle (0 where no GPU backend is compiled in).
// engine_bytes_per_particle: the peak of the engine's live Kokkos allocations over the same
// interval (every memory space), per particle, counted through Kokkos's allocation callbacks; -1
// when a Kokkos Tools library is loaded (its callbacks are left alone). After --resume the
// resident-set figure is dominated by reading the checkpoint; this one is the engine's own.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/comm.hpp"
#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine/engine.hpp"
#include "live_allocations.hpp"

#ifdef KOKKOS_ENABLE_CUDA
#include <cuda_runtime_api.h>
#endif

namespace {

double max_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) * 1024.0;  // Linux reports KiB
}

// GPU memory in use on the current device (allocations and Kokkos's pools), 0 without CUDA.
double device_used_bytes() {
#ifdef KOKKOS_ENABLE_CUDA
  std::size_t free_bytes = 0, total_bytes = 0;
  if (cudaMemGetInfo(&free_bytes, &total_bytes) != cudaSuccess) return 0.0;
  return double(total_bytes - free_bytes);
#else
  return 0.0;
#endif
}

// The bed of `s` (a settled state of `scene`) k times along the drum axis, in a drum k times as long.
tumbler::RunState tile_state(const tumbler::RunState& s, tumbler::Scene& scene, int k) {
  using tumbler::Error;
  if (!scene.drum.enabled) throw Error("--tile", "the scene has no drum", "a scene with [wall.drum]");
  const double len = scene.drum.length;
  const auto& ax = scene.drum.axis;
  const std::size_t n = s.particles.n;
  tumbler::RunState t = s;
  t.particles.allocate(n * std::size_t(k));
  t.build_positions.assign(3 * n * std::size_t(k), 0.0);
  t.forces.assign(3 * n * std::size_t(k), 0.0);
  t.torques.assign(3 * n * std::size_t(k), 0.0);
  t.history = tumbler::HostContactHistory{};
  for (int c = 0; c < k; ++c) {
    const double shift = (double(c) - 0.5 * double(k - 1)) * len;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = std::size_t(c) * n + i;
      for (int d = 0; d < 3; ++d) {
        const double off = shift * ax[std::size_t(d)];
        t.particles.x(j, d) = s.particles.x(i, d) + off;
        t.particles.v(j, d) = s.particles.v(i, d);
        t.particles.omega(j, d) = s.particles.omega(i, d);
        t.build_positions[3 * j + d] = s.build_positions[3 * i + d] + off;
        t.forces[3 * j + d] = s.forces[3 * i + d];
        t.torques[3 * j + d] = s.torques[3 * i + d];
      }
      for (int d = 0; d < 4; ++d) t.particles.q(j, d) = s.particles.q(i, d);
      t.particles.species(j) = s.particles.species(i);
      t.particles.id(j) = s.particles.id(i) + std::int64_t(c) * s.next_id;
    }
  }
  t.next_id = s.next_id * k;
  t.inserted = s.inserted * k;
  for (auto& c : t.inserted_per_species) c *= k;
  scene.drum.length = len * k;
  scene.insertion.total_count = t.inserted;
  scene.insertion.total_mass = -1;
  return t;
}

// The engine's live Kokkos allocations and their peak (perf/live_allocations.hpp).
tumbler::perf::LiveAllocations& allocations() {
  static tumbler::perf::LiveAllocations a;
  return a;
}
void on_allocate(const Kokkos_Profiling_SpaceHandle, const char*, const void* ptr, const std::uint64_t size) {
  allocations().add(ptr, std::string(), size);
}
void on_deallocate(const Kokkos_Profiling_SpaceHandle, const char*, const void* ptr, const std::uint64_t) {
  allocations().remove(ptr);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENE [--settle-steps S] [--steps N] [--backend B] [--float] [--accumulation A] [--pair-policy P] [--team-size T] [--vector-length V]\n", argv[0]);
    return 2;
  }
  std::string scene_path = argv[1], backend;
  long settle = 20000, steps = 2000;
  bool use_float = false;
  std::string acc, save, resume, policy;
  int tile = 1, members = 1, team_size = 0, vector_length = 0, solve_lanes = 0;
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] { return k + 1 < argc ? std::string(argv[++k]) : std::string(); };
    if (a == "--settle-steps") settle = std::atol(next().c_str());
    else if (a == "--steps") steps = std::atol(next().c_str());
    else if (a == "--backend") backend = next();
    else if (a == "--float") use_float = true;
    else if (a == "--accumulation") acc = next();
    else if (a == "--save") save = next();      // write the settled state here (with --resume: the state after the timed steps)
    else if (a == "--resume") resume = next();  // start from a saved settled state
    else if (a == "--tile") tile = std::atoi(next().c_str());
    else if (a == "--members") members = std::atoi(next().c_str());
    else if (a == "--pair-policy") policy = next();
    else if (a == "--team-size") team_size = std::atoi(next().c_str());
    else if (a == "--vector-length") vector_length = std::atoi(next().c_str());
    else if (a == "--solve-lanes") solve_lanes = std::atoi(next().c_str());
    else { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
  }
  // Under mpirun: the scene divided among the ranks (kernels/engine/detail/stepper_ranks.hpp).
  if (tumbler::launcher_ranks() > 1) tumbler::mpi_start(&argc, &argv);
  const auto comm = tumbler::world();
  tumbler::initialize_kokkos(comm->size() > 1 && std::getenv("OMP_NUM_THREADS") == nullptr ? 1 : -1, comm->size() > 1);
  int rc = 0;
  try {
    tumbler::Scene s = tumbler::io::load_scene(scene_path);
    if (use_float) s.simulation.precision = tumbler::Precision::Float;
    if (acc == "half_atomic") s.numerics.accumulation = tumbler::Accumulation::HalfAtomic;
    else if (acc == "half_scatter") s.numerics.accumulation = tumbler::Accumulation::HalfScatter;
    else if (acc == "full") s.numerics.accumulation = tumbler::Accumulation::Full;
    else if (!acc.empty()) throw tumbler::Error("--accumulation", "'" + acc + "' is not an accumulation", "half_atomic, half_scatter or full");
    if (policy == "team") s.numerics.pair_policy = tumbler::PairPolicy::Team;
    else if (!policy.empty() && policy != "range") throw tumbler::Error("--pair-policy", "'" + policy + "' is not a policy", "range or team");
    s.numerics.team_size = team_size;
    s.numerics.vector_length = vector_length;
    s.numerics.solve_lanes = solve_lanes;
    if (tile < 1 || (tile > 1 && resume.empty())) throw tumbler::Error("--tile", "K = " + std::to_string(tile), "K >= 1, with --resume");
    if (members < 1 || (members > 1 && (resume.empty() || tile > 1)))
      throw tumbler::Error("--members", "M = " + std::to_string(members), "M >= 1, with --resume and without --tile");
    tumbler::RunState start;
    if (!resume.empty()) {
      start = tumbler::io::read_checkpoint(resume);
      if (tile > 1) start = tile_state(start, s, tile);
    }
    const double rss0 = max_rss_bytes();
    const double dev0 = device_used_bytes();
    const bool count_allocations = !Kokkos::Tools::profileLibraryLoaded();
    if (count_allocations) {
      Kokkos::Tools::Experimental::set_allocate_data_callback(on_allocate);
      Kokkos::Tools::Experimental::set_deallocate_data_callback(on_deallocate);
    }
    std::unique_ptr<tumbler::Engine> e;
    std::unique_ptr<tumbler::BatchEngine> batch;
    if (members > 1) {
      batch = tumbler::make_batch_engine(std::vector<tumbler::Scene>(std::size_t(members), s), backend);
      batch->restore(std::vector<const tumbler::RunState*>(std::size_t(members), &start));
    } else {
      e = tumbler::make_engine(s, backend, comm->size() > 1 ? comm : nullptr);
      if (resume.empty()) {
        e->setup();
        e->advance(settle);
        if (!save.empty()) tumbler::io::write_checkpoint(save, e->state());
      } else {
        e->restore(start);
      }
    }
    const auto report = [&]() -> const tumbler::StepReport& { return batch ? batch->report() : e->report(); };
    const auto size = [&] { return batch ? batch->size() : e->size(); };
    const auto rb = report().rebuilds;
    const tumbler::RankTraffic traffic0 = e ? e->ranks().traffic : tumbler::RankTraffic{};
    comm->barrier();
    const auto t0 = std::chrono::steady_clock::now();
    if (batch) batch->advance(steps);
    else e->advance(steps);
    Kokkos::fence();
    comm->barrier();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Ranks: the time in messages and reductions, the slowest rank's; bytes and ghosts summed.
    double comm_s[4] = {0, 0, 0, 0}, sums[3] = {0, 0, 0};
    int ranks = comm->size();
    if (e) {
      const tumbler::RankReport rr = e->ranks();
      comm_s[0] = rr.traffic.message_seconds - traffic0.message_seconds;
      comm_s[1] = rr.traffic.pack_seconds - traffic0.pack_seconds;
      comm_s[2] = rr.traffic.reduce_seconds - traffic0.reduce_seconds;
      comm_s[3] = rr.traffic.rebuild_seconds - traffic0.rebuild_seconds;
      sums[0] = rr.traffic.bytes_sent - traffic0.bytes_sent;
      sums[1] = double(rr.ghosts);
      sums[2] = double(rr.owned);
    }
    comm->max(comm_s, 4);
    comm->sum(sums, 3);
    if (!resume.empty() && !save.empty() && e) tumbler::io::write_checkpoint(save, e->state());
    const auto& r = report();
    const double rate = double(steps) * double(size()) / wall;
    const std::string backend_name = batch ? batch->backend() : e->backend();
    const std::string precision_name = batch ? batch->precision() : e->precision();
    const std::string accumulation_name = batch ? batch->accumulation() : e->accumulation();
    if (comm->rank() == 0) std::printf(
        "{\"scene\": \"%s\", \"members\": %d, \"particles\": %zu, \"backend\": \"%s\", \"threads\": %d, \"precision\": \"%s\", "
        "\"accumulation\": \"%s\", \"pair_policy\": \"%s\", \"team_size\": %d, \"vector_length\": %d, \"solve_lanes\": %d, \"steps\": %ld, \"seconds\": %.4f, \"particle_steps_per_s\": %.4g, \"contacts\": %d, "
        "\"wall_contacts\": %d, \"rebuilds\": %lld, \"neighbor_pairs\": %lld, \"newton_solves\": %lld, \"newton_iterations\": %lld, "
        "\"newton_fallbacks\": %lld, \"memory_bytes_per_particle\": %.0f, \"device_memory_bytes_per_particle\": %.0f, "
        "\"engine_bytes_per_particle\": %.0f, \"ranks\": %d, \"ghost_fraction\": %.4f, \"bytes_sent_per_step\": %.0f, "
        "\"message_s_per_step\": %.3g, \"pack_s_per_step\": %.3g, \"reduce_s_per_step\": %.3g, \"rebuild_s_per_step\": %.3g}\n",
        scene_path.c_str(), members, size(), backend_name.c_str(), Kokkos::DefaultHostExecutionSpace().concurrency(),
        precision_name.c_str(), accumulation_name.c_str(), policy == "team" ? "team" : "range", team_size, vector_length, solve_lanes, steps, wall, rate, r.contacts, r.wall_contacts,
        (long long)(r.rebuilds - rb), (long long)r.neighbor_pairs, (long long)r.newton_solves, (long long)r.newton_iterations,
        (long long)r.newton_fallbacks, (max_rss_bytes() - rss0) / double(std::max<std::size_t>(size(), 1)),
        (device_used_bytes() - dev0) / double(std::max<std::size_t>(size(), 1)),
        count_allocations ? double(allocations().peak()) / double(std::max<std::size_t>(size(), 1)) : -1.0, ranks,
        sums[2] > 0 ? sums[1] / sums[2] : 0.0, sums[0] / double(steps), comm_s[0] / double(steps), comm_s[1] / double(steps),
        comm_s[2] / double(steps), comm_s[3] / double(steps));
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bench_drum: error: %s\n", ex.what());
    rc = 1;
  }
  Kokkos::finalize();
  tumbler::mpi_stop();
  return rc;
}
