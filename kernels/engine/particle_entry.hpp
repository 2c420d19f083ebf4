// The one way particles enter a run: new rows appended at the end of the particle store, on the
// device. Insertion batches, the scene's given particles ([[particle]], [initial_state]) and
// particles added by hand (tests) all come as NewParticles: the host fills a staging block of
// the new rows only, it is copied to the device once, and a kernel writes it into rows
// [size, size + n) of every array. The rows already there are not read back.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace tumbler {

// New rows in world frame, double, as the host prepares them.
struct NewParticles {
  std::vector<double> x, v, omega, force;  // 3 per particle; force: the force of the first half-kick
  std::vector<double> q;                   // 4 per particle: unit quaternion (w, x, y, z), body -> world
  std::vector<int> species;
  // Given ids (a rank's share of a batch numbered on every rank alike); empty: next_id on.
  std::vector<std::int64_t> id;
  std::size_t size() const { return species.size(); }
  // A particle at rest in orientation (1, 0, 0, 0) and no spin unless set after.
  void add(int sp, const double pos[3], const double vel[3], const double f[3]) {
    for (int d = 0; d < 3; ++d) { x.push_back(pos[d]); v.push_back(vel[d]); omega.push_back(0.0); force.push_back(f[d]); }
    q.insert(q.end(), {1.0, 0.0, 0.0, 0.0});
    species.push_back(sp);
  }
};

namespace detail {
// Host staging of NewParticles, copied to the device as one block per array.
struct EntryStage {
  Kokkos::View<double* [3], Kokkos::HostSpace> x, v, omega, force;
  Kokkos::View<double* [4], Kokkos::HostSpace> q;
  Kokkos::View<int*, Kokkos::HostSpace> species;
  Kokkos::View<std::int64_t*, Kokkos::HostSpace> id;
};
}  // namespace detail

// Appends `add` to the store (whose capacity the caller has grown to fit) with ids next_id,
// next_id + 1, ... (or add.id, leaving next_id as it is); their rows of `wall_history` are cleared. Returns the first new row.
template <class Real, class Exec>
std::size_t append_particles(ParticleStore<Real, Exec>& p, const Kokkos::View<Real**, typename Exec::memory_space>& wall_history,
                             const NewParticles& add, std::int64_t& next_id) {
  using mem = typename Exec::memory_space;
  const std::size_t n0 = p.size, m = add.size();
  if (m == 0) return n0;
  detail::EntryStage h;
  // Every element is written below: no initialisation (which would run on the default host
  // execution space, waking OpenMP threads in a Serial run).
  const auto raw = [](const char* label) { return Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)); };
  h.x = decltype(h.x)(raw("entry_x"), m); h.v = decltype(h.v)(raw("entry_v"), m); h.omega = decltype(h.omega)(raw("entry_w"), m);
  h.force = decltype(h.force)(raw("entry_f"), m); h.q = decltype(h.q)(raw("entry_q"), m);
  h.species = decltype(h.species)(raw("entry_species"), m); h.id = decltype(h.id)(raw("entry_id"), m);
  for (std::size_t k = 0; k < m; ++k) {
    for (int d = 0; d < 3; ++d) {
      h.x(k, d) = add.x[3 * k + d]; h.v(k, d) = add.v[3 * k + d];
      h.omega(k, d) = add.omega[3 * k + d]; h.force(k, d) = add.force[3 * k + d];
    }
    for (int d = 0; d < 4; ++d) h.q(k, d) = add.q[4 * k + d];
    h.species(k) = add.species[k];
    h.id(k) = add.id.empty() ? next_id++ : add.id[k];
  }
  const auto x = Kokkos::create_mirror_view_and_copy(mem(), h.x);
  const auto v = Kokkos::create_mirror_view_and_copy(mem(), h.v);
  const auto w = Kokkos::create_mirror_view_and_copy(mem(), h.omega);
  const auto f = Kokkos::create_mirror_view_and_copy(mem(), h.force);
  const auto q = Kokkos::create_mirror_view_and_copy(mem(), h.q);
  const auto s = Kokkos::create_mirror_view_and_copy(mem(), h.species);
  const auto id = Kokkos::create_mirror_view_and_copy(mem(), h.id);
  auto px = p.x; auto pv = p.v; auto pw = p.omega; auto pf = p.f; auto pt = p.torque; auto pq = p.q;
  auto ps = p.species; auto pid = p.id; auto wh = wall_history;
  const int nwc = int(wall_history.extent(1));
  const int first = int(n0);
  Kokkos::parallel_for("tumbler::append_particles", Kokkos::RangePolicy<Exec>(0, int(m)), KOKKOS_LAMBDA(int k) {
    const int i = first + k;
    for (int d = 0; d < 3; ++d) {
      px(i, d) = x(k, d); pv(i, d) = Real(v(k, d)); pw(i, d) = Real(w(k, d)); pf(i, d) = Real(f(k, d)); pt(i, d) = Real(0);
    }
    for (int d = 0; d < 4; ++d) pq(i, d) = Real(q(k, d));
    ps(i) = s(k);
    pid(i) = id(k);
    for (int c = 0; c < nwc; ++c) wh(i, c) = Real(0);
  });
  Kokkos::fence();
  p.size = n0 + m;
  return n0;
}

}  // namespace tumbler
