// Kernel micro-benchmarks (Google Benchmark): the contact physics per pair on the host, and
// binning + neighbour-list build per backend. Scene-level throughput: bench_drum.
#include <benchmark/benchmark.h>

#include <random>

#include "core/kokkos_compat.hpp"
#include "kernels/physics/hertz_mindlin.hpp"
#include "kernels/search/neighbor_list.hpp"
#include "kernels/geometry/superquadric_contact.hpp"

namespace {
using namespace tumbler;

void BM_HertzMindlin(benchmark::State& st) {
  PairParams<double> p{1.07e7, 4.3e6, -0.215, 0.3, 0.0};
  Vec3<double> xi{1e-7, 0, 0};
  const Vec3<double> n{0, 0, 1}, v{0.01, 0.002, -0.1};
  for (auto _ : st) {
    auto f = hertz_mindlin(p, 1e-6, 6e-4, 1e-5, n, v, xi, 1e-5);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_HertzMindlin);

// Superquadric pair at 1% overlap: cold start, and warm start from the previous solution.
template <bool Warm>
void BM_SuperquadricContact(benchmark::State& st) {
  const double n = double(st.range(0));
  const SuperquadricShape<double> a{1e-3, 2e-3, 1e-3, n, n}, b{2e-3, 0.5e-3, 2e-3, n, n};
  const Quat<double> qa = quat_axis_angle(Vec3<double>{1, 2, 3}, 0.7), qb = quat_axis_angle(Vec3<double>{-1, 0.5, 2}, 1.1);
  // Place B along x at the distance where the two just overlap (bisection on the contact test).
  double lo = 0, hi = 6e-3;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    const auto c = superquadric_contact(a, Vec3<double>{0, 0, 0}, qa, b, Vec3<double>{mid, 0, 0}, qb);
    if (c.contact && c.overlap > 1e-5) lo = mid; else hi = mid;
  }
  const Vec3<double> xb{lo, 0, 0};
  const auto first = superquadric_contact(a, Vec3<double>{0, 0, 0}, qa, b, xb, qb);
  long iterations = 0;
  for (auto _ : st) {
    const auto c = Warm ? superquadric_contact(a, Vec3<double>{0, 0, 0}, qa, b, xb, qb, SqContactOptions<double>{}, first.warm)
                        : superquadric_contact(a, Vec3<double>{0, 0, 0}, qa, b, xb, qb);
    iterations += c.iterations;
    benchmark::DoNotOptimize(c);
  }
  st.counters["newton_iterations"] = benchmark::Counter(double(iterations), benchmark::Counter::kAvgIterations);
}
BENCHMARK_TEMPLATE(BM_SuperquadricContact, false)->Arg(2)->Arg(4)->Arg(8);
BENCHMARK_TEMPLATE(BM_SuperquadricContact, true)->Arg(2)->Arg(4)->Arg(8);

template <class Real, class Exec>
struct RadiusConst {
  Real r;
  KOKKOS_INLINE_FUNCTION Real operator()(int) const { return r; }
};

// Binning + half-list build for N spheres at packing fraction ~0.3 in a cube.
template <class Exec>
void BM_BinAndList(benchmark::State& st) {
  const int n = int(st.range(0));
  const double r = 1e-3, box = std::cbrt(n * 4.19e-9 / 0.3);
  Kokkos::View<double* [3], typename Exec::memory_space> x("x", n);
  auto hx = Kokkos::create_mirror_view(x);
  std::mt19937 g(1);
  std::uniform_real_distribution<double> u(0, box);
  for (int i = 0; i < n; ++i) for (int d = 0; d < 3; ++d) hx(i, d) = u(g);
  Kokkos::deep_copy(x, hx);
  Kokkos::View<std::int64_t*, typename Exec::memory_space> id("id", n);
  auto hid = Kokkos::create_mirror_view(id);
  for (int i = 0; i < n; ++i) hid(i) = i;
  Kokkos::deep_copy(id, hid);
  Domain<double> dom;
  CellGrid<double, Exec> grid;
  NeighborList<Exec> nl;
  for (auto _ : st) {
    bin_particles(x, n, 2 * r + 2e-4, dom, grid);
    build_neighbor_list(x, id, n, RadiusConst<double, Exec>{r}, 2e-4, dom, grid, true, nl);
    Kokkos::fence();
  }
  st.SetItemsProcessed(st.iterations() * n);
  st.counters["pairs_per_particle"] = double(nl.pairs) / n;
}
#ifdef KOKKOS_ENABLE_SERIAL
BENCHMARK_TEMPLATE(BM_BinAndList, Kokkos::Serial)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);
#endif
#ifdef KOKKOS_ENABLE_OPENMP
BENCHMARK_TEMPLATE(BM_BinAndList, Kokkos::OpenMP)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);
#endif
#ifdef KOKKOS_ENABLE_CUDA
BENCHMARK_TEMPLATE(BM_BinAndList, Kokkos::Cuda)->Arg(20000)->Arg(200000)->Arg(2000000)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

int main(int argc, char** argv) {
  tumbler::initialize_kokkos(-1);
  ::benchmark::Initialize(&argc, argv);
  ::benchmark::RunSpecifiedBenchmarks();
  Kokkos::finalize();
  return 0;
}
