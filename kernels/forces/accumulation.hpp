// Drivers that evaluate one typed pair list and sum the pair forces into per-particle force and
// torque. The loop over a list is written once per kernel shape; how a pair's two shares reach
// f and t is a sink (kernels/forces/force_sinks.hpp), chosen once per accumulation mode:
//   rows       — one thread per owner row, the owner's data loaded once (eval.row(i)) for all its
//                partners: the cheap sphere–sphere path, and every list in "full" mode;
//   rows, team — rows of a team (team_size of them), each row's partners over vector lanes and
//                the row's force reduced across them (HalfAtomic and Full);
//   pairs      — one thread per list entry: the superquadric narrow phase, whose cost per pair is
//                large and uneven, so rows of different length must not hold a thread each;
//                on host backends a thread takes a chunk of entries and solves their ellipsoid
//                pairs in batches across SIMD lanes (BatchedEntryPass).
// Accumulation modes (Accumulation in core/scene.hpp) and their sinks:
//   HalfAtomic  — half list; PlainSink on Serial, AtomicSink elsewhere;
//   HalfScatter — half list rows; CopiesSink on OpenMP (per-thread copies, summed and cleared by
//                 the closing particle pass, which reads f anyway), ScatterSink elsewhere;
//   Full        — full list, every row sums its own forces (FullSink): no atomics, a fixed order
//                 (bitwise-reproducible OpenMP runs).
// On host backends a team row with one lane adds in the order a range row does, so the two give
// the same bits. Forces are *added* to f and t, which the integrator zeroes when it has used them.
// Statistics are reduced into a device View (no host synchronisation here).
#pragma once

#include <Kokkos_Core.hpp>

#include <type_traits>

#include "core/exec_traits.hpp"
#include "core/scene.hpp"
#include "kernels/forces/force_sinks.hpp"
#include "kernels/forces/pair_force.hpp"
#include "kernels/search/neighbor_list.hpp"

namespace tumbler {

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

namespace detail {

// The row loop: owner i's partners, its own share summed in registers, the partners' shares
// through the sink. The one loop body of every range-policy row kernel.
template <class Real, class Exec, class Eval, class Sink>
struct RowPass {
  Kokkos::View<const int*, typename Exec::memory_space> offsets, neighbors;
  Eval eval;
  Sink sink;
  KOKKOS_INLINE_FUNCTION void operator()(int i, ContactStats<Real>& s) const {
    const int b = offsets(i), e = offsets(i + 1);
    if (b == e) return;
    auto row = sink.open_row();
    const auto ri = eval.row(i);
    Vec3<Real> fi, ti;
    for (int k = b; k < e; ++k) {
      const int j = neighbors(k);
      const PairForce<Real> r = eval(ri, i, j, k, s);
      if (!r.touching) continue;
      fi += r.force_i;
      ti += r.torque_i;
      sink.partner(row, j, r);
      s.add_contact(r, i);
    }
    sink.owner(row, i, fi, ti);
    sink.close_row(row);
  }
};

// The row loop over a team: rows over the team's threads, a row's partners over vector lanes.
// Sinks without per-row state only (PlainSink, AtomicSink, FullSink).
template <class Real, class Exec, class Eval, class Sink>
struct TeamRowPass {
  using Policy = Kokkos::TeamPolicy<Exec, Kokkos::Schedule<Kokkos::Dynamic>>;
  using Member = typename Policy::member_type;
  Kokkos::View<const int*, typename Exec::memory_space> offsets, neighbors;
  Eval eval;
  Sink sink;
  int n, rows_per_team;
  KOKKOS_INLINE_FUNCTION void operator()(const Member& m, ContactStats<Real>& s) const {
    ContactStats<Real> team_stats;
    Kokkos::parallel_reduce(
        Kokkos::TeamThreadRange(m, rows_per_team),
        [&](int r, ContactStats<Real>& ts_stats) {
          const int i = m.league_rank() * rows_per_team + r;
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
                typename Sink::Row none{};
                sink.partner(none, j, p);
                a.s.add_contact(p, i);
              },
              row);
          Kokkos::single(Kokkos::PerThread(m), [&]() {
            typename Sink::Row none{};
            sink.owner(none, i, Vec3<Real>{row.f[0], row.f[1], row.f[2]}, Vec3<Real>{row.t[0], row.t[1], row.t[2]});
          });
          ts_stats += row.s;
        },
        team_stats);
    Kokkos::single(Kokkos::PerTeam(m), [&]() { s += team_stats; });
  }
};

// The entry loop: one thread per list entry, both shares through the sink.
template <class Real, class Exec, class Eval, class Sink>
struct EntryPass {
  Kokkos::View<const int*, typename Exec::memory_space> owner, neighbors;
  Eval eval;
  Sink sink;
  KOKKOS_INLINE_FUNCTION void operator()(int k, ContactStats<Real>& s) const {
    const int i = owner(k), j = neighbors(k);
    const PairForce<Real> r = eval(eval.row(i), i, j, k, s);
    if (!r.touching) return;
    typename Sink::Row none{};
    sink.owner(none, i, r.force_i, r.torque_i);
    sink.partner(none, j, r);
    s.add_contact(r, i);
  }
};

// The entry loop with a batched narrow phase (host backends): entries in chunks of kChunk; an
// entry that needs an ellipsoid solve waits in a batch of W lanes (Eval::stage), a full batch is
// solved side by side (Eval::solve, Eval::finish), and the chunk's forces go through the sink in
// entry order, so the sums are those of EntryPass to the bit.
template <class Eval, class = void>
struct HasBatchedSolve : std::false_type {};
template <class Eval>
struct HasBatchedSolve<Eval, std::void_t<typename Eval::template Batch<4>>> : std::true_type {};

template <class Real, class Exec, class Eval, class Sink, int W>
struct BatchedEntryPass {
  static constexpr int kChunk = 4 * W;
  Kokkos::View<const int*, typename Exec::memory_space> owner, neighbors;
  Eval eval;
  Sink sink;
  int npairs;
  KOKKOS_INLINE_FUNCTION void operator()(int c, ContactStats<Real>& s) const {
    const int b = c * kChunk, e = b + kChunk < npairs ? b + kChunk : npairs;
    PairForce<Real> res[kChunk];
    int entry_of[W];
    typename Eval::template Batch<W> batch;
    auto flush = [&]() {
      eval.solve(batch);
      for (int q = 0; q < batch.n; ++q) res[entry_of[q]] = eval.finish(batch, q, s);
      batch.n = 0;
    };
    // Entries come in owner rows: the owner's data is loaded once a row, not once an entry.
    int last = -1;
    decltype(eval.row(0)) ri{};
    for (int k = b; k < e; ++k) {
      const int i = owner(k), j = neighbors(k);
      if (i != last) { ri = eval.row(i); last = i; }
      if (eval.stage(ri, i, j, k, s, res[k - b], batch)) continue;
      entry_of[batch.n - 1] = k - b;
      if (batch.n == W) flush();
    }
    if (batch.n > 0) flush();
    for (int k = b; k < e; ++k) {
      const PairForce<Real>& r = res[k - b];
      if (!r.touching) continue;
      const int i = owner(k), j = neighbors(k);
      typename Sink::Row none{};
      sink.owner(none, i, r.force_i, r.torque_i);
      sink.partner(none, j, r);
      s.add_contact(r, i);
    }
  }
};

}  // namespace detail

template <class Real, class Exec>
struct ForceAccumulator {
  using mem = typename Exec::memory_space;
  using Vec3View = Kokkos::View<Real* [3], mem>;
  using Stats = ContactStats<Real>;
  using StatsView = Kokkos::View<Stats, mem>;
  using Scatter = typename ScatterSink<Real, Exec>::Scatter;
  // Dynamic scheduling: particles are ordered by cell, so a static split would give one thread
  // the dense bottom of a drum bed and the other the sparse top; and a Newton solve costs 10-100x
  // a rejected pair.
  using RangePolicy = Kokkos::RangePolicy<Exec, Kokkos::Schedule<Kokkos::Dynamic>>;

  Accumulation mode = Accumulation::HalfAtomic;
  Scatter sf, st;
  std::size_t scatter_len = 0;
  const void* scatter_src = nullptr;  // the force View the ScatterViews were made for
  // OpenMP HalfScatter: per-thread copies of the partners' shares, zero between steps.
  ForceCopies<Real, Exec> copies;

  PairPolicy policy = PairPolicy::Range;
  int team_size = 0, vector_length = 0;  // Team: 0 = the backend's default
  // Ellipsoid solves side by side in the entry loop (host backends): lanes a batch, 4, 8 or 16;
  // 1 solves one at a time; 0 is the default (16 on host backends, 1 on a device).
  int solve_lanes = 0;
  int batch_lanes() const { return exec_is_device<Exec>() ? 1 : (solve_lanes > 0 ? solve_lanes : 16); }

  bool wants_full_list() const { return mode == Accumulation::Full; }
  int rows_per_team() const { return team_size > 0 ? team_size : (exec_is_device<Exec>() ? 32 : 1); }
  // Host backends run one lane per row (their vector loops are the compiler's).
  int lanes_per_row() const { return !exec_is_device<Exec>() ? 1 : (vector_length > 0 ? vector_length : 4); }
  // Called before a step's first list: nothing in the copies to fold in yet.
  void begin_step() { copies.active = 0; }

  // Row-parallel evaluation of list nl. eval.row(i) loads the owner's data; eval(row, i, j, k, s)
  // returns the PairForce of entry k (partner j) and owns the entry's history.
  template <class Eval>
  void rows(const NeighborList<Exec>& nl, const Eval& eval, const Vec3View& f, const Vec3View& t, const StatsView& out) {
    if (nl.pairs == 0) { Kokkos::deep_copy(Exec(), out, Stats{}); return; }
    if (policy == PairPolicy::Team && mode != Accumulation::HalfScatter) {
      if (mode == Accumulation::Full) return launch_team(nl, eval, FullSink<Real, Exec>{f, t}, out);
      if constexpr (exec_is_serial<Exec>()) return launch_team(nl, eval, PlainSink<Real, Exec>{f, t}, out);
      else return launch_team(nl, eval, AtomicSink<Real, Exec>{f, t}, out);
    }
    if (mode == Accumulation::Full) return launch_rows("tumbler::pairs_full", nl, eval, FullSink<Real, Exec>{f, t}, out);
    if (mode == Accumulation::HalfScatter) {
      if constexpr (exec_is_openmp<Exec>()) {
        return launch_rows("tumbler::pairs_copies", nl, eval, copies.sink(f, t), out);
      } else {
        if (scatter_len != f.extent(0) || scatter_src != f.data()) {
          sf = Scatter(f);
          st = Scatter(t);
          scatter_len = f.extent(0);
          scatter_src = f.data();
        }
        sf.reset_except(f);
        st.reset_except(t);
        launch_rows("tumbler::pairs_scatter", nl, eval, ScatterSink<Real, Exec>{sf, st}, out);
        Vec3View fd = f, td = t;
        Kokkos::Experimental::contribute(fd, sf);
        Kokkos::Experimental::contribute(td, st);
        return;
      }
    }
    if constexpr (exec_is_serial<Exec>()) launch_rows("tumbler::pairs_atomic", nl, eval, PlainSink<Real, Exec>{f, t}, out);
    else launch_rows("tumbler::pairs_atomic", nl, eval, AtomicSink<Real, Exec>{f, t}, out);
  }

  // Pair-parallel evaluation (half lists): one thread per entry, both shares added with atomics
  // (plain adds on Serial). A full list falls back to rows, which keeps its fixed order.
  template <class Eval>
  void pairs(const NeighborList<Exec>& nl, const Eval& eval, const Vec3View& f, const Vec3View& t, const StatsView& out) {
    // A list built without entry owners (row kernels only) is evaluated by rows too.
    if (mode == Accumulation::Full || (nl.pairs > 0 && nl.owner.data() == nullptr)) { rows(nl, eval, f, t, out); return; }
    if (nl.pairs == 0) { Kokkos::deep_copy(Exec(), out, Stats{}); return; }
    if constexpr (exec_is_serial<Exec>()) launch_entries(nl, eval, PlainSink<Real, Exec>{f, t}, out);
    else launch_entries(nl, eval, AtomicSink<Real, Exec>{f, t}, out);
  }

 private:
  template <class Eval, class Sink>
  void launch_entries(const NeighborList<Exec>& nl, const Eval& eval, const Sink& sink, const StatsView& out) {
    if constexpr (detail::HasBatchedSolve<Eval>::value && !exec_is_device<Exec>()) {
      switch (batch_lanes()) {
        case 4: return launch_batched<4>(nl, eval, sink, out);
        case 8: return launch_batched<8>(nl, eval, sink, out);
        case 16: return launch_batched<16>(nl, eval, sink, out);
        default: break;
      }
    }
    Kokkos::parallel_reduce("tumbler::pairs_parallel", RangePolicy(0, nl.pairs),
                            detail::EntryPass<Real, Exec, Eval, Sink>{nl.owner, nl.neighbors, eval, sink}, Kokkos::Sum<Stats, mem>(out));
  }
  template <int W, class Eval, class Sink>
  void launch_batched(const NeighborList<Exec>& nl, const Eval& eval, const Sink& sink, const StatsView& out) {
    using Pass = detail::BatchedEntryPass<Real, Exec, Eval, Sink, W>;
    const int chunks = (nl.pairs + Pass::kChunk - 1) / Pass::kChunk;
    Kokkos::parallel_reduce("tumbler::pairs_batched", RangePolicy(0, chunks), Pass{nl.owner, nl.neighbors, eval, sink, nl.pairs},
                            Kokkos::Sum<Stats, mem>(out));
  }

  template <class Eval, class Sink>
  void launch_rows(const char* label, const NeighborList<Exec>& nl, const Eval& eval, const Sink& sink, const StatsView& out) {
    Kokkos::parallel_reduce(label, RangePolicy(0, nl.n), detail::RowPass<Real, Exec, Eval, Sink>{nl.offsets, nl.neighbors, eval, sink},
                            Kokkos::Sum<Stats, mem>(out));
  }
  template <class Eval, class Sink>
  void launch_team(const NeighborList<Exec>& nl, const Eval& eval, const Sink& sink, const StatsView& out) {
    using Pass = detail::TeamRowPass<Real, Exec, Eval, Sink>;
    const int ts = rows_per_team(), vl = lanes_per_row();
    Kokkos::parallel_reduce("tumbler::pairs_rows_team", typename Pass::Policy((nl.n + ts - 1) / ts, ts, vl),
                            Pass{nl.offsets, nl.neighbors, eval, sink, nl.n, ts}, Kokkos::Sum<Stats, mem>(out));
  }
};

}  // namespace tumbler
