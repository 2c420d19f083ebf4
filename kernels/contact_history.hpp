// Per-pair contact state aligned with a NeighborList's entries, carried across rebuilds by
// matching persistent ids (particles may be reordered between builds). What the values mean is
// the force model's business: W reals per contact.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>

#include "kernels/neighbor_list.hpp"

namespace tumbler {

template <class Real, int W, class Exec>
struct ContactHistory {
  using mem = typename Exec::memory_space;
  static constexpr int width = W;
  Kokkos::View<Real* [W], mem> values;            // per list entry
  Kokkos::View<std::int64_t*, mem> partner_id;    // per list entry: id of the partner
  Kokkos::View<int*, mem> row_of_id;              // id -> row of the list it was built for (-1: none)
};

// Fills `next` for the freshly built list `nl` (rows indexed by current particle order, ids in
// `id`) from `prev` (built for an earlier list `prev_nl`). max_id: largest id + 1.
template <class Real, int W, class Exec, class IdView>
void carry_history(const NeighborList<Exec>& prev_nl, const ContactHistory<Real, W, Exec>& prev,
                   const NeighborList<Exec>& nl, const IdView& id, std::int64_t max_id,
                   ContactHistory<Real, W, Exec>& next) {
  using mem = typename Exec::memory_space;
  const int n = nl.n;
  const int cap = int(nl.neighbors.extent(0));
  if (int(next.values.extent(0)) < cap) {
    next.values = Kokkos::View<Real* [W], mem>("history_values", cap);
    next.partner_id = Kokkos::View<std::int64_t*, mem>("history_partner", cap);
  }
  if (std::int64_t(next.row_of_id.extent(0)) < max_id) next.row_of_id = Kokkos::View<int*, mem>("history_row_of_id", max_id);
  auto values = next.values;
  auto partner = next.partner_id;
  auto row_of_id = next.row_of_id;
  auto offsets = nl.offsets;
  auto neighbors = nl.neighbors;
  auto old_values = prev.values;
  auto old_partner = prev.partner_id;
  auto old_row_of_id = prev.row_of_id;
  auto old_offsets = prev_nl.offsets;
  const bool have_old = prev_nl.n > 0 && old_row_of_id.extent(0) > 0 && old_values.extent(0) > 0;
  const std::int64_t old_max = std::int64_t(old_row_of_id.extent(0));
  Kokkos::deep_copy(Exec(), row_of_id, -1);
  Kokkos::parallel_for(
      "tumbler::history_carry", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const std::int64_t my_id = id(i);
        row_of_id(my_id) = i;
        int ob = 0, oe = 0;
        if (have_old && my_id < old_max) {
          const int orow = old_row_of_id(my_id);
          if (orow >= 0) { ob = old_offsets(orow); oe = old_offsets(orow + 1); }
        }
        for (int k = offsets(i); k < offsets(i + 1); ++k) {
          const std::int64_t pid = id(neighbors(k));
          partner(k) = pid;
          int found = -1;
          for (int m = ob; m < oe; ++m)
            if (old_partner(m) == pid) { found = m; break; }
          for (int w = 0; w < W; ++w) values(k, w) = found >= 0 ? old_values(found, w) : Real(0);
        }
      });
}

}  // namespace tumbler
