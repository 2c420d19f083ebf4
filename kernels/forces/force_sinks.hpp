// Where a pair's shares of force and torque go: one small type per accumulation mode, so the
// pair loops of kernels/forces/accumulation.hpp are written once and the plain-or-atomic choice is
// made by the type, not per component. Every sink has
//   Row open_row()                          per-row state (a thread's token, scatter handles)
//   partner(row, j, r)                      the partner's share: -force_i and torque_j
//   owner(row, i, fi, ti)                   the owner's summed share
//   close_row(row)
// and the same adds in the same order as the others, so the choice changes no bits on Serial.
#pragma once

#include <Kokkos_Core.hpp>
#include <Kokkos_ScatterView.hpp>

#include "kernels/forces/pair_force.hpp"

namespace tumbler {

struct NoRowState {};

// Plain adds: Serial, where no two iterations run at once.
template <class Real, class Exec>
struct PlainSink {
  using Row = NoRowState;
  Kokkos::View<Real* [3], typename Exec::memory_space> f, t;
  KOKKOS_INLINE_FUNCTION Row open_row() const { return {}; }
  KOKKOS_INLINE_FUNCTION void close_row(Row&) const {}
  KOKKOS_INLINE_FUNCTION void partner(Row&, int j, const PairForce<Real>& r) const {
    for (int d = 0; d < 3; ++d) { f(j, d) -= r.force_i[d]; t(j, d) += r.torque_j[d]; }
  }
  KOKKOS_INLINE_FUNCTION void owner(Row&, int i, const Vec3<Real>& fi, const Vec3<Real>& ti) const {
    for (int d = 0; d < 3; ++d) { f(i, d) += fi[d]; t(i, d) += ti[d]; }
  }
};

// Atomic adds for both shares: threads (OpenMP) and GPUs, half lists.
template <class Real, class Exec>
struct AtomicSink {
  using Row = NoRowState;
  Kokkos::View<Real* [3], typename Exec::memory_space> f, t;
  KOKKOS_INLINE_FUNCTION Row open_row() const { return {}; }
  KOKKOS_INLINE_FUNCTION void close_row(Row&) const {}
  KOKKOS_INLINE_FUNCTION void partner(Row&, int j, const PairForce<Real>& r) const {
    for (int d = 0; d < 3; ++d) { Kokkos::atomic_add(&f(j, d), -r.force_i[d]); Kokkos::atomic_add(&t(j, d), r.torque_j[d]); }
  }
  KOKKOS_INLINE_FUNCTION void owner(Row&, int i, const Vec3<Real>& fi, const Vec3<Real>& ti) const {
    for (int d = 0; d < 3; ++d) { Kokkos::atomic_add(&f(i, d), fi[d]); Kokkos::atomic_add(&t(i, d), ti[d]); }
  }
};

// Full list: each side of a pair is its own row's entry, so a row adds its own share alone (plain,
// no race) and the partner's share comes from the partner's row.
template <class Real, class Exec>
struct FullSink {
  using Row = NoRowState;
  Kokkos::View<Real* [3], typename Exec::memory_space> f, t;
  KOKKOS_INLINE_FUNCTION Row open_row() const { return {}; }
  KOKKOS_INLINE_FUNCTION void close_row(Row&) const {}
  KOKKOS_INLINE_FUNCTION void partner(Row&, int, const PairForce<Real>&) const {}
  KOKKOS_INLINE_FUNCTION void owner(Row&, int i, const Vec3<Real>& fi, const Vec3<Real>& ti) const {
    for (int d = 0; d < 3; ++d) { f(i, d) += fi[d]; t(i, d) += ti[d]; }
  }
};

// OpenMP half list: the partners' shares go to the calling thread's own copy of f and t (no
// atomics); row i is this thread's alone, so the owner's share goes to f(i) directly. The closing
// particle pass folds the copies in and clears them (ForceCopies::Fold).
template <class Real, class Exec>
struct CopiesSink {
  using Token = Kokkos::Experimental::UniqueToken<Exec, Kokkos::Experimental::UniqueTokenScope::Global>;
  struct Row { int tid; };
  Kokkos::View<Real* [3], typename Exec::memory_space> f, t;
  Kokkos::View<Real***, Kokkos::LayoutRight, typename Exec::memory_space> copies;  // (thread, particle, f 0-2 / t 3-5)
  Token token;
  KOKKOS_INLINE_FUNCTION Row open_row() const { return {token.acquire()}; }
  KOKKOS_INLINE_FUNCTION void close_row(Row& r) const { token.release(r.tid); }
  KOKKOS_INLINE_FUNCTION void partner(Row& row, int j, const PairForce<Real>& r) const {
    for (int d = 0; d < 3; ++d) { copies(row.tid, j, d) -= r.force_i[d]; copies(row.tid, j, 3 + d) += r.torque_j[d]; }
  }
  KOKKOS_INLINE_FUNCTION void owner(Row&, int i, const Vec3<Real>& fi, const Vec3<Real>& ti) const {
    for (int d = 0; d < 3; ++d) { f(i, d) += fi[d]; t(i, d) += ti[d]; }
  }
};

// The per-thread copies CopiesSink writes: owned by the accumulator, folded into a particle's
// force and cleared by the closing particle pass of the same step.
template <class Real, class Exec>
struct ForceCopies {
  using View = Kokkos::View<Real***, Kokkos::LayoutRight, typename Exec::memory_space>;
  View values;
  int active = 0;  // copies written this step (the closing pass folds and clears them)

  CopiesSink<Real, Exec> sink(const Kokkos::View<Real* [3], typename Exec::memory_space>& f,
                              const Kokkos::View<Real* [3], typename Exec::memory_space>& t) {
    const typename CopiesSink<Real, Exec>::Token token;
    const int nt = token.size();
    if (int(values.extent(0)) < nt || values.extent(1) < f.extent(0)) values = View("force_copies", std::size_t(nt), f.extent(0), 6);
    active = nt;
    return {f, t, values, token};
  }

  // Device side: adds particle i's shares from every active copy and clears them.
  struct Fold {
    View values;
    int active;
    KOKKOS_INLINE_FUNCTION void operator()(int i, Vec3<Real>& fi, Vec3<Real>& ti) const {
      for (int c = 0; c < active; ++c) {
        for (int d = 0; d < 3; ++d) { fi[d] += values(c, i, d); ti[d] += values(c, i, 3 + d); }
        for (int d = 0; d < 6; ++d) values(c, i, d) = Real(0);
      }
    }
  };
  Fold fold() const { return {values, active}; }
};

// Any other backend's half list with HalfScatter: Kokkos::ScatterView (atomic on GPUs).
template <class Real, class Exec>
struct ScatterSink {
  using Vec3View = Kokkos::View<Real* [3], typename Exec::memory_space>;
  using Scatter = Kokkos::Experimental::ScatterView<Real* [3], typename Vec3View::array_layout, Exec>;
  using Access = decltype(std::declval<const Scatter&>().access());
  struct Row { Access f, t; };
  Scatter sf, st;
  KOKKOS_INLINE_FUNCTION Row open_row() const { return {sf.access(), st.access()}; }
  KOKKOS_INLINE_FUNCTION void close_row(Row&) const {}
  KOKKOS_INLINE_FUNCTION void partner(Row& row, int j, const PairForce<Real>& r) const {
    for (int d = 0; d < 3; ++d) { row.f(j, d) += -r.force_i[d]; row.t(j, d) += r.torque_j[d]; }
  }
  KOKKOS_INLINE_FUNCTION void owner(Row& row, int i, const Vec3<Real>& fi, const Vec3<Real>& ti) const {
    for (int d = 0; d < 3; ++d) { row.f(i, d) += fi[d]; row.t(i, d) += ti[d]; }
  }
};

}  // namespace tumbler
