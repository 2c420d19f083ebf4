// Kernel micro-benchmarks (Google Benchmark) of the phases of one time step on a drum bed, per
// backend and precision: neighbour-list rebuild (binning + list + history carry-over), history
// carry-over alone, contact + force accumulation + walls, and the first half of velocity Verlet.
// Per-particle host kernels: sphere–drum wall contact and the quaternion free-rotor step.
//
// The bed: TUMBLER_BENCH_SCENE (default perf/scenes/drum_spheres_20k.toml) from the settled
// state TUMBLER_BENCH_STATE (a checkpoint, e.g. from `bench_drum SCENE --save FILE`; perf/run
// makes one), or, without it, after 2,000 steps of falling (fewer contacts than a settled bed).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <functional>
#include <memory>
#include <random>
#include <string>

#include "core/kokkos_compat.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "kernels/search/contact_history.hpp"
#include "kernels/forces/sphere_pair.hpp"
#include "kernels/search/neighbor_list.hpp"
#include "kernels/physics/rigid_rotation.hpp"
#include "kernels/engine/stepper.hpp"
#include "kernels/geometry/walls.hpp"

namespace {
using namespace tumbler;

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

// Beds hold Views: they are released before Kokkos::finalize.
std::vector<std::function<void()>>& releases() {
  static std::vector<std::function<void()>> r;
  return r;
}

// One bed per (backend, precision), built on first use and kept for every benchmark.
template <class Real, class Exec>
Simulation<Real, Exec, false>& bed() {
  static std::unique_ptr<Simulation<Real, Exec, false>> sim;
  if (!sim) {
    releases().push_back([] { sim.reset(); });
    Scene s = io::load_scene(env_or("TUMBLER_BENCH_SCENE", std::string(TUMBLER_SOURCE_DIR) + "/perf/scenes/drum_spheres_20k.toml"));
    s.simulation.precision = sizeof(Real) == sizeof(float) ? Precision::Float : Precision::Double;
    sim = std::make_unique<Simulation<Real, Exec, false>>(s);
    const std::string state = env_or("TUMBLER_BENCH_STATE", "");
    if (!state.empty()) {
      sim->restore(io::read_checkpoint(state));
    } else {
      sim->setup();
      sim->advance(2000);
    }
  }
  return *sim;
}

template <class Real, class Exec>
void counters(benchmark::State& st, Simulation<Real, Exec, false>& sim) {
  st.SetItemsProcessed(st.iterations() * std::int64_t(sim.size()));
  st.counters["particles"] = double(sim.size());
  st.counters["contacts_per_particle"] = double(sim.report().contacts) / double(sim.size());
}

// A whole step, for reference: the phases below add up to about this.
template <class Real, class Exec>
void BM_Step(benchmark::State& st) {
  auto& sim = bed<Real, Exec>();
  for (auto _ : st) { sim.step(); Kokkos::fence(); }
  counters(st, sim);
}

// Binning (counting sort), reordering by cell, CSR list build and contact-history carry-over.
template <class Real, class Exec>
void BM_Rebuild(benchmark::State& st) {
  auto& sim = bed<Real, Exec>();
  for (auto _ : st) { sim.rebuild(); Kokkos::fence(); }
  counters(st, sim);
}

// Sphere–sphere Hertz–Mindlin with history over the list, force accumulation (the backend's
// default strategy), drum mantle and end plates; no kick.
template <class Real, class Exec>
void BM_ContactForces(benchmark::State& st) {
  auto& sim = bed<Real, Exec>();
  for (auto _ : st) { sim.compute_forces(false); Kokkos::fence(); }
  counters(st, sim);
}

// First half of velocity Verlet (half kick, drift), clearing force and torque after use.
template <class Real, class Exec>
void BM_InitialIntegrate(benchmark::State& st) {
  auto& sim = bed<Real, Exec>();
  for (auto _ : st) { sim.open_kick_and_drift(); Kokkos::fence(); }
  counters(st, sim);
}

template <class Real, class Exec>
struct BedRadius {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Real r_small, r_large;
  KOKKOS_INLINE_FUNCTION Real operator()(int i) const { return species(i) == 0 ? r_small : r_large; }
};

// Contact-history carry-over alone: a list of the bed and its 3-real tangential springs,
// carried into a freshly built list of the same configuration (every contact is matched).
template <class Real, class Exec>
void BM_HistoryCarry(benchmark::State& st) {
  auto& sim = bed<Real, Exec>();
  auto& p = sim.particles();
  const int n = int(p.size);
  Domain<Real> dom;
  CellGrid<Real, Exec> grid;
  NeighborList<Exec> nl;
  const Real r_small = Real(sim.tables().species.front().radius), r_large = Real(sim.tables().species.back().radius);
  const BedRadius<Real, Exec> radius{p.species, r_small, r_large};
  bin_particles(p.x, n, Real(2) * r_large + sim.skin(), dom, grid);
  build_neighbor_list(p.x, p.id, n, radius, sim.skin(), dom, grid, true, nl);
  EntryState<Real, 3, Exec> a, b;
  std::int64_t max_id = 0;
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.id);
  for (int i = 0; i < n; ++i) max_id = std::max<std::int64_t>(max_id, hid(i) + 1);
  a.values = Kokkos::View<Real* [3], typename Exec::memory_space>("a", nl.pairs + 1);
  Kokkos::deep_copy(a.values, Real(1e-7));
  Kokkos::View<int*, typename Exec::memory_space> row_of_id, match;
  for (auto _ : st) {
    index_rows_by_id<Exec>(p.id, n, max_id, row_of_id);
    match_entries(nl, p.id, row_of_id, nl, p.id, match);
    carry_entry_state(match, nl.pairs, a, b, 3);
    Kokkos::fence();
  }
  st.SetItemsProcessed(st.iterations() * n);
  st.counters["pairs_per_particle"] = double(nl.pairs) / n;
}

#define TUMBLER_STEP_BENCHMARKS(Real, Exec)                                                       \
  BENCHMARK_TEMPLATE(BM_Step, Real, Exec)->Unit(benchmark::kMillisecond)->UseRealTime();          \
  BENCHMARK_TEMPLATE(BM_Rebuild, Real, Exec)->Unit(benchmark::kMillisecond)->UseRealTime();       \
  BENCHMARK_TEMPLATE(BM_HistoryCarry, Real, Exec)->Unit(benchmark::kMillisecond)->UseRealTime();  \
  BENCHMARK_TEMPLATE(BM_ContactForces, Real, Exec)->Unit(benchmark::kMillisecond)->UseRealTime(); \
  BENCHMARK_TEMPLATE(BM_InitialIntegrate, Real, Exec)->Unit(benchmark::kMillisecond)->UseRealTime();
#ifdef KOKKOS_ENABLE_SERIAL
TUMBLER_STEP_BENCHMARKS(double, Kokkos::Serial)
TUMBLER_STEP_BENCHMARKS(float, Kokkos::Serial)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
TUMBLER_STEP_BENCHMARKS(double, Kokkos::OpenMP)
TUMBLER_STEP_BENCHMARKS(float, Kokkos::OpenMP)
#endif
#ifdef KOKKOS_ENABLE_CUDA
TUMBLER_STEP_BENCHMARKS(double, Kokkos::Cuda)
TUMBLER_STEP_BENCHMARKS(float, Kokkos::Cuda)
#endif

// One sphere against the drum mantle: geometry plus the Hertz–Mindlin wall force with the
// rotating wall's velocity, per particle on the host.
template <class Real>
void BM_WallContact(benchmark::State& st) {
  DrumWall<Real> d;
  d.center = {0, 0, 0};
  d.axis = {0, 1, 0};
  d.radius = Real(0.07);
  d.half_length = Real(0.035);
  const PairParams<Real> p{Real(1.07e7), Real(4.3e6), Real(-0.215), Real(0.3), Real(0)};
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  const int m = 1024;
  std::vector<Vec3<Real>> xs(m);
  for (int k = 0; k < m; ++k) {
    const double a = u(g);
    xs[k] = Vec3<Real>{Real((0.07 - 0.0012 + 1e-6) * std::cos(a)), Real(0.01 * std::sin(3 * a)), Real((0.07 - 0.0012 + 1e-6) * std::sin(a))};
  }
  Vec3<Real> xi{};
  std::size_t k = 0;
  for (auto _ : st) {
    const Vec3<Real>& x = xs[k++ & (m - 1)];
    const WallTouch<Real> t = sphere_mantle(x, Real(0.0012), d);
    const Vec3<Real> wall_v = drum_velocity(d, Real(M_PI), t.point);
    auto f = wall_force(t, x, Vec3<Real>{0, Real(0.01), 0}, Vec3<Real>{}, wall_v, Real(M_PI) * d.axis, Real(0.0012),
                        Real(1.8e-5), p, xi, Real(1e-5), Real(0.4 * 1.8e-5 * 0.0012 * 0.0012));
    benchmark::DoNotOptimize(f);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK_TEMPLATE(BM_WallContact, double);
BENCHMARK_TEMPLATE(BM_WallContact, float);

// The NO_SQUISH free-rotor step of a rigid body's orientation and body-frame angular momentum
// over one time step (the quaternion integration of superquadrics), per particle on the host.
template <class Real>
void BM_QuaternionIntegration(benchmark::State& st) {
  Quat<Real> q = quat_axis_angle(Vec3<Real>{1, 2, 3}, Real(0.4));
  Vec3<Real> lb{Real(1e-9), Real(3e-9), Real(-2e-9)};
  const Real inv_inertia[3] = {Real(1e9), Real(2e9), Real(4e9)};
  for (auto _ : st) {
    free_rotor_step(q, lb, inv_inertia, Real(1e-5));
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(lb);
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK_TEMPLATE(BM_QuaternionIntegration, double);
BENCHMARK_TEMPLATE(BM_QuaternionIntegration, float);

// Memory bandwidth of the backend (STREAM triad a = b + s c over 3 x 16M doubles, 384 MB, far
// beyond the caches): the ceiling of the roofline estimate in docs/performance.md. Bytes counted:
// two reads and one write of 8 bytes per element (plus the write-allocate read the hardware may add).
template <class Exec>
void BM_StreamTriad(benchmark::State& st) {
  const int n = 16 * 1024 * 1024;
  using V = Kokkos::View<double*, typename Exec::memory_space>;
  V a("a", n), b("b", n), c("c", n);
  Kokkos::deep_copy(b, 1.0);
  Kokkos::deep_copy(c, 2.0);
  for (auto _ : st) {
    Kokkos::parallel_for("tumbler::stream_triad", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) { a(i) = b(i) + 3.0 * c(i); });
    Kokkos::fence();
  }
  st.SetBytesProcessed(st.iterations() * std::int64_t(n) * 24);
}
#ifdef KOKKOS_ENABLE_SERIAL
BENCHMARK_TEMPLATE(BM_StreamTriad, Kokkos::Serial)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif
#ifdef KOKKOS_ENABLE_OPENMP
BENCHMARK_TEMPLATE(BM_StreamTriad, Kokkos::OpenMP)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif
#ifdef KOKKOS_ENABLE_CUDA
BENCHMARK_TEMPLATE(BM_StreamTriad, Kokkos::Cuda)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

}  // namespace

int main(int argc, char** argv) {
  tumbler::initialize_kokkos(-1);
  ::benchmark::Initialize(&argc, argv);
  ::benchmark::RunSpecifiedBenchmarks();
  for (auto& release : releases()) release();
  Kokkos::finalize();
  return 0;
}
