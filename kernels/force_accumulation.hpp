// Strategies that sum pair forces into per-particle force and torque, behind one interface:
//   HalfAtomic  — half list, partner's share added with atomics (plain adds on Serial);
//   HalfScatter — half list through Kokkos::ScatterView (duplicated on OpenMP, atomic on CUDA);
//   Full        — full list, every particle sums its own row: no atomics, deterministic order.
// `eval(i, j, k)` returns the PairForce of entry k (i's row, partner j); it owns the history.
#pragma once

#include <Kokkos_Core.hpp>
#include <Kokkos_ScatterView.hpp>

#include <type_traits>

#include "core/scene.hpp"
#include "kernels/contact_kernel.hpp"
#include "kernels/neighbor_list.hpp"

namespace tumbler {

template <class Exec>
constexpr bool exec_is_serial() {
#ifdef KOKKOS_ENABLE_SERIAL
  return std::is_same<Exec, Kokkos::Serial>::value;
#else
  return false;
#endif
}

template <class Real, class Exec>
struct ForceAccumulator {
  using mem = typename Exec::memory_space;
  using Vec3View = Kokkos::View<Real* [3], mem>;
  using Scatter = Kokkos::Experimental::ScatterView<Real* [3], typename Vec3View::array_layout, Exec>;
  Accumulation mode = Accumulation::HalfAtomic;
  Scatter sf, st;
  std::size_t scatter_len = 0;
  const void* scatter_src = nullptr;  // the force View the ScatterViews were made for

  bool wants_full_list() const { return mode == Accumulation::Full; }

  // Sums pair forces into f and torque (zeroed here), returns contact statistics.
  template <class Eval>
  ContactStats<Real> accumulate(const NeighborList<Exec>& nl, const Eval& eval, const Vec3View& f, const Vec3View& t) {
    const int n = nl.n;
    auto offsets = nl.offsets;
    auto neighbors = nl.neighbors;
    ContactStats<Real> stats;
    using Stats = ContactStats<Real>;
    // Dynamic scheduling: particles are ordered by cell, so a static split would give one thread
    // the dense bottom of a drum bed and the other the sparse top.
    using Policy = Kokkos::RangePolicy<Exec, Kokkos::Schedule<Kokkos::Dynamic>>;
    if (mode == Accumulation::Full) {
      Kokkos::parallel_reduce(
          "tumbler::pairs_full", Policy(0, n),
          KOKKOS_LAMBDA(int i, Stats& s) {
            Vec3<Real> fi, ti;
            for (int k = offsets(i); k < offsets(i + 1); ++k) {
              const PairForce<Real> r = eval(i, neighbors(k), k);
              s.count(r);
              if (!r.touching) continue;
              fi += r.force_i;
              ti += r.torque_i;
              s.add_contact(r, i);
            }
            store3(f, i, fi);
            store3(t, i, ti);
          },
          Kokkos::Sum<Stats>(stats));
      stats.contacts /= 2;  // each contact was seen from both sides
      return stats;
    }
    // On the backend's own space: a plain deep_copy of host memory would run on the default
    // host space (OpenMP), costing a Serial run two parallel regions a step.
    Kokkos::deep_copy(Exec(), f, Real(0));
    Kokkos::deep_copy(Exec(), t, Real(0));
    if (mode == Accumulation::HalfScatter) {
      if (scatter_len != f.extent(0) || scatter_src != f.data()) {
        sf = Scatter(f);
        st = Scatter(t);
        scatter_len = f.extent(0);
        scatter_src = f.data();
      }
      sf.reset();
      st.reset();
      auto sfc = sf;
      auto stc = st;
      Kokkos::parallel_reduce(
          "tumbler::pairs_scatter", Policy(0, n),
          KOKKOS_LAMBDA(int i, Stats& s) {
            auto fa = sfc.access();
            auto ta = stc.access();
            Vec3<Real> fi, ti;
            for (int k = offsets(i); k < offsets(i + 1); ++k) {
              const int j = neighbors(k);
              const PairForce<Real> r = eval(i, j, k);
              s.count(r);
              if (!r.touching) continue;
              fi += r.force_i;
              ti += r.torque_i;
              for (int d = 0; d < 3; ++d) { fa(j, d) += -r.force_i[d]; ta(j, d) += r.torque_j[d]; }
              s.add_contact(r, i);
            }
            for (int d = 0; d < 3; ++d) { fa(i, d) += fi[d]; ta(i, d) += ti[d]; }
          },
          Kokkos::Sum<Stats>(stats));
      Vec3View fd = f, td = t;
      Kokkos::Experimental::contribute(fd, sf);
      Kokkos::Experimental::contribute(td, st);
      return stats;
    }
    constexpr bool plain = exec_is_serial<Exec>();
    Kokkos::parallel_reduce(
        "tumbler::pairs_atomic", Policy(0, n),
        KOKKOS_LAMBDA(int i, Stats& s) {
          Vec3<Real> fi, ti;
          for (int k = offsets(i); k < offsets(i + 1); ++k) {
            const int j = neighbors(k);
            const PairForce<Real> r = eval(i, j, k);
            s.count(r);
            if (!r.touching) continue;
            fi += r.force_i;
            ti += r.torque_i;
            for (int d = 0; d < 3; ++d) {
              if (plain) { f(j, d) -= r.force_i[d]; t(j, d) += r.torque_j[d]; }
              else { Kokkos::atomic_add(&f(j, d), -r.force_i[d]); Kokkos::atomic_add(&t(j, d), r.torque_j[d]); }
            }
            s.add_contact(r, i);
          }
          for (int d = 0; d < 3; ++d) {
            if (plain) { f(i, d) += fi[d]; t(i, d) += ti[d]; }
            else { Kokkos::atomic_add(&f(i, d), fi[d]); Kokkos::atomic_add(&t(i, d), ti[d]); }
          }
        },
        Kokkos::Sum<Stats>(stats));
    return stats;
  }
};

}  // namespace tumbler
