// Drivers that evaluate one typed pair list and sum the pair forces into per-particle force and
// torque. Two shapes of kernel:
//   rows  — one thread per owner row, the owner's data loaded once (eval.row(i)) for all its
//           partners: the cheap sphere–sphere path, and every list in "full" mode;
//   pairs — one thread per list entry: the superquadric narrow phase, whose cost per pair is
//           large and uneven, so rows of different length must not hold a thread each.
// Accumulation (Accumulation in core/scene.hpp):
//   HalfAtomic  — half list, partner's share (and in pair mode the owner's) added with atomics
//                 (plain adds on Serial);
//   HalfScatter — half list rows, partner's share into per-thread copies on OpenMP (summed and
//                 cleared by the closing particle pass, which reads f anyway: no reset or
//                 contribute passes), through Kokkos::ScatterView elsewhere (atomic on CUDA);
//   Full        — full list, every row sums its own forces: no atomics, a fixed order
//                 (bitwise-reproducible OpenMP runs).
// Policy of the row kernels (PairPolicy in core/scene.hpp): Range, one thread per row; Team, rows
// of a team (team_size of them) with each row's partners spread over vector lanes and the row's
// force reduced across them (HalfAtomic and Full; HalfScatter stays on Range). On host backends a
// team row with one lane adds in the order Range does, so the two give the same bits.
// Forces are *added* to f and t, which the integrator zeroes when it has used them. Statistics are
// reduced into a device View (no host synchronisation here).
#pragma once

#include <Kokkos_Core.hpp>
#include <Kokkos_ScatterView.hpp>

#include <type_traits>

#include "core/scene.hpp"
#include "kernels/forces/contact_kernel.hpp"
#include "kernels/search/neighbor_list.hpp"

namespace tumbler {

template <class Exec>
constexpr bool exec_is_serial() {
#ifdef KOKKOS_ENABLE_SERIAL
  return std::is_same<Exec, Kokkos::Serial>::value;
#else
  return false;
#endif
}
template <class Exec>
constexpr bool exec_is_openmp() {
#ifdef KOKKOS_ENABLE_OPENMP
  return std::is_same<Exec, Kokkos::OpenMP>::value;
#else
  return false;
#endif
}

template <class Exec>
constexpr bool exec_is_device() {
#ifdef KOKKOS_ENABLE_CUDA
  return std::is_same<Exec, Kokkos::Cuda>::value;
#else
  return false;
#endif
}

// One row's force, torque and statistics, reduced across the row's vector lanes (Team policy).
template <class Real>
struct RowSum;
}  // namespace tumbler
namespace Kokkos {
template <class Real>
struct reduction_identity<tumbler::RowSum<Real>> {
  KOKKOS_FORCEINLINE_FUNCTION static tumbler::RowSum<Real> sum() { return {}; }
};
}  // namespace Kokkos
namespace tumbler {
template <class Real>
struct RowSum {
  Real f[3] = {0, 0, 0};
  Real t[3] = {0, 0, 0};
  ContactStats<Real> s;
  KOKKOS_INLINE_FUNCTION RowSum& operator+=(const RowSum& o) {
    for (int d = 0; d < 3; ++d) { f[d] += o.f[d]; t[d] += o.t[d]; }
    s += o.s;
    return *this;
  }
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile RowSum& o) volatile {
    for (int d = 0; d < 3; ++d) { f[d] += o.f[d]; t[d] += o.t[d]; }
    s += o.s;
  }
};

template <class Real, class Exec>
struct ForceAccumulator {
  using mem = typename Exec::memory_space;
  using Vec3View = Kokkos::View<Real* [3], mem>;
  using Stats = ContactStats<Real>;
  using StatsView = Kokkos::View<Stats, mem>;
  using Scatter = Kokkos::Experimental::ScatterView<Real* [3], typename Vec3View::array_layout, Exec>;
  Accumulation mode = Accumulation::HalfAtomic;
  Scatter sf, st;
  std::size_t scatter_len = 0;
  const void* scatter_src = nullptr;  // the force View the ScatterViews were made for
  // OpenMP HalfScatter: (thread, particle, force 0-2 / torque 3-5), zero between steps.
  using Copies = Kokkos::View<Real***, Kokkos::LayoutRight, mem>;
  Copies copies;
  int ncopies = 0;  // copies the closing pass must add in (and clear) this step

  PairPolicy policy = PairPolicy::Range;
  int team_size = 0, vector_length = 0;  // Team: 0 = the backend's default

  bool wants_full_list() const { return mode == Accumulation::Full; }
  int rows_per_team() const { return team_size > 0 ? team_size : (exec_is_device<Exec>() ? 32 : 1); }
  // Host backends run one lane per row (their vector loops are the compiler's).
  int lanes_per_row() const { return !exec_is_device<Exec>() ? 1 : (vector_length > 0 ? vector_length : 4); }

  // Team-policy evaluation of list nl (HalfAtomic and Full): a team takes rows_per_team() rows,
  // each row's entries go over lanes_per_row() vector lanes, and the row's own share is reduced
  // across the lanes and added once. Partners' shares (half list) go with atomics, as in rows.
  template <class Eval>
  void rows_team(const NeighborList<Exec>& nl, const Eval& eval, const Vec3View& f, const Vec3View& t, const StatsView& out) {
    using Policy = Kokkos::TeamPolicy<Exec, Kokkos::Schedule<Kokkos::Dynamic>>;
    using Member = typename Policy::member_type;
    const int n = nl.n;
    const int ts = rows_per_team(), vl = lanes_per_row();
    auto offsets = nl.offsets;
    auto neighbors = nl.neighbors;
    const bool full = mode == Accumulation::Full;
    constexpr bool plain = exec_is_serial<Exec>();
    Kokkos::parallel_reduce(
        "tumbler::pairs_rows_team", Policy((n + ts - 1) / ts, ts, vl),
        KOKKOS_LAMBDA(const Member& m, Stats& s) {
          Stats team_stats;
          Kokkos::parallel_reduce(
              Kokkos::TeamThreadRange(m, ts),
              [&](int r, Stats& ts_stats) {
                const int i = m.league_rank() * ts + r;
                if (i >= n) return;
                const int b = offsets(i), e = offsets(i + 1);
                if (b == e) return;
                const auto ri = eval.row(i);
                RowSum<Real> row;
                Kokkos::parallel_reduce(
                    Kokkos::ThreadVectorRange(m, b, e),
                    [&](int k, RowSum<Real>& a) {
                      const int j = neighbors(k);
                      const PairForce<Real> p = eval(ri, i, j, k, a.s);
                      if (!p.touching) return;
                      for (int d = 0; d < 3; ++d) { a.f[d] += p.force_i[d]; a.t[d] += p.torque_i[d]; }
                      if (!full) {
                        for (int d = 0; d < 3; ++d) {
                          if (plain) { f(j, d) -= p.force_i[d]; t(j, d) += p.torque_j[d]; }
                          else { Kokkos::atomic_add(&f(j, d), -p.force_i[d]); Kokkos::atomic_add(&t(j, d), p.torque_j[d]); }
                        }
                      }
                      a.s.add_contact(p, i);
                    },
                    row);
                Kokkos::single(Kokkos::PerThread(m), [&]() {
                  for (int d = 0; d < 3; ++d) {
                    if (full || plain) { f(i, d) += row.f[d]; t(i, d) += row.t[d]; }
                    else { Kokkos::atomic_add(&f(i, d), row.f[d]); Kokkos::atomic_add(&t(i, d), row.t[d]); }
                  }
                });
                ts_stats += row.s;
              },
              team_stats);
          Kokkos::single(Kokkos::PerTeam(m), [&]() { s += team_stats; });
        },
        Kokkos::Sum<Stats, mem>(out));
  }

  // Row-parallel evaluation of list nl. eval.row(i) loads the owner's data; eval(row, i, j, k, s)
  // returns the PairForce of entry k (partner j) and owns the entry's history.
  template <class Eval>
  void rows(const NeighborList<Exec>& nl, const Eval& eval, const Vec3View& f, const Vec3View& t, const StatsView& out) {
    const int n = nl.n;
    auto offsets = nl.offsets;
    auto neighbors = nl.neighbors;
    // Dynamic scheduling: particles are ordered by cell, so a static split would give one thread
    // the dense bottom of a drum bed and the other the sparse top.
    using Policy = Kokkos::RangePolicy<Exec, Kokkos::Schedule<Kokkos::Dynamic>>;
    if (nl.pairs == 0) { Kokkos::deep_copy(Exec(), out, Stats{}); return; }
    if (policy == PairPolicy::Team && mode != Accumulation::HalfScatter) { rows_team(nl, eval, f, t, out); return; }
    if (mode == Accumulation::Full) {
      Kokkos::parallel_reduce(
          "tumbler::pairs_full", Policy(0, n),
          KOKKOS_LAMBDA(int i, Stats& s) {
            const int b = offsets(i), e = offsets(i + 1);
            if (b == e) return;
            const auto ri = eval.row(i);
            Vec3<Real> fi, ti;
            for (int k = b; k < e; ++k) {
              const PairForce<Real> r = eval(ri, i, neighbors(k), k, s);
              if (!r.touching) continue;
              fi += r.force_i;
              ti += r.torque_i;
              s.add_contact(r, i);
            }
            for (int d = 0; d < 3; ++d) { f(i, d) += fi[d]; t(i, d) += ti[d]; }
          },
          Kokkos::Sum<Stats, mem>(out));
      return;
    }
    if constexpr (exec_is_openmp<Exec>()) {
      if (mode == Accumulation::HalfScatter) {
        using Token = Kokkos::Experimental::UniqueToken<Exec, Kokkos::Experimental::UniqueTokenScope::Global>;
        const Token token;
        const int nt = token.size();
        if (int(copies.extent(0)) < nt || copies.extent(1) < f.extent(0)) copies = Copies("force_copies", std::size_t(nt), f.extent(0), 6);
        ncopies = nt;
        auto cp = copies;
        Kokkos::parallel_reduce(
            "tumbler::pairs_copies", Policy(0, n),
            KOKKOS_LAMBDA(int i, Stats& s) {
              const int b = offsets(i), e = offsets(i + 1);
              if (b == e) return;
              const int tid = token.acquire();
              const auto ri = eval.row(i);
              Vec3<Real> fi, ti;
              for (int k = b; k < e; ++k) {
                const int j = neighbors(k);
                const PairForce<Real> r = eval(ri, i, j, k, s);
                if (!r.touching) continue;
                fi += r.force_i;
                ti += r.torque_i;
                for (int d = 0; d < 3; ++d) { cp(tid, j, d) -= r.force_i[d]; cp(tid, j, 3 + d) += r.torque_j[d]; }
                s.add_contact(r, i);
              }
              // Row i is this thread's alone, and partners' shares go to the copies: no race on f(i).
              for (int d = 0; d < 3; ++d) { f(i, d) += fi[d]; t(i, d) += ti[d]; }
              token.release(tid);
            },
            Kokkos::Sum<Stats, mem>(out));
        return;
      }
    }
    if (mode == Accumulation::HalfScatter) {
      if (scatter_len != f.extent(0) || scatter_src != f.data()) {
        sf = Scatter(f);
        st = Scatter(t);
        scatter_len = f.extent(0);
        scatter_src = f.data();
      }
      sf.reset_except(f);
      st.reset_except(t);
      auto sfc = sf;
      auto stc = st;
      Kokkos::parallel_reduce(
          "tumbler::pairs_scatter", Policy(0, n),
          KOKKOS_LAMBDA(int i, Stats& s) {
            const int b = offsets(i), e = offsets(i + 1);
            if (b == e) return;
            auto fa = sfc.access();
            auto ta = stc.access();
            const auto ri = eval.row(i);
            Vec3<Real> fi, ti;
            for (int k = b; k < e; ++k) {
              const int j = neighbors(k);
              const PairForce<Real> r = eval(ri, i, j, k, s);
              if (!r.touching) continue;
              fi += r.force_i;
              ti += r.torque_i;
              for (int d = 0; d < 3; ++d) { fa(j, d) += -r.force_i[d]; ta(j, d) += r.torque_j[d]; }
              s.add_contact(r, i);
            }
            for (int d = 0; d < 3; ++d) { fa(i, d) += fi[d]; ta(i, d) += ti[d]; }
          },
          Kokkos::Sum<Stats, mem>(out));
      Vec3View fd = f, td = t;
      Kokkos::Experimental::contribute(fd, sf);
      Kokkos::Experimental::contribute(td, st);
      return;
    }
    constexpr bool plain = exec_is_serial<Exec>();
    Kokkos::parallel_reduce(
        "tumbler::pairs_atomic", Policy(0, n),
        KOKKOS_LAMBDA(int i, Stats& s) {
          const int b = offsets(i), e = offsets(i + 1);
          if (b == e) return;
          const auto ri = eval.row(i);
          Vec3<Real> fi, ti;
          for (int k = b; k < e; ++k) {
            const int j = neighbors(k);
            const PairForce<Real> r = eval(ri, i, j, k, s);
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
        Kokkos::Sum<Stats, mem>(out));
  }

  // Pair-parallel evaluation (half lists): one thread per entry, both shares added with atomics
  // (plain adds on Serial). A full list falls back to rows, which keeps its fixed order.
  template <class Eval>
  void pairs(const NeighborList<Exec>& nl, const Eval& eval, const Vec3View& f, const Vec3View& t, const StatsView& out) {
    if (mode == Accumulation::Full) { rows(nl, eval, f, t, out); return; }
    if (nl.pairs == 0) { Kokkos::deep_copy(Exec(), out, Stats{}); return; }
    auto owner = nl.owner;
    auto neighbors = nl.neighbors;
    constexpr bool plain = exec_is_serial<Exec>();
    // Dynamic: a Newton solve costs 10-100x a rejected pair.
    using Policy = Kokkos::RangePolicy<Exec, Kokkos::Schedule<Kokkos::Dynamic>>;
    Kokkos::parallel_reduce(
        "tumbler::pairs_parallel", Policy(0, nl.pairs),
        KOKKOS_LAMBDA(int k, Stats& s) {
          const int i = owner(k), j = neighbors(k);
          const PairForce<Real> r = eval(eval.row(i), i, j, k, s);
          if (!r.touching) return;
          for (int d = 0; d < 3; ++d) {
            if (plain) {
              f(i, d) += r.force_i[d]; t(i, d) += r.torque_i[d];
              f(j, d) -= r.force_i[d]; t(j, d) += r.torque_j[d];
            } else {
              Kokkos::atomic_add(&f(i, d), r.force_i[d]); Kokkos::atomic_add(&t(i, d), r.torque_i[d]);
              Kokkos::atomic_add(&f(j, d), -r.force_i[d]); Kokkos::atomic_add(&t(j, d), r.torque_j[d]);
            }
          }
          s.add_contact(r, i);
        },
        Kokkos::Sum<Stats, mem>(out));
  }
};

}  // namespace tumbler
