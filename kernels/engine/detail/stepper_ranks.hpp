// A run divided among ranks (core/comm.hpp; included from kernels/engine/stepper.hpp).
//
// Each rank owns the particles in its box of the decomposition (decomposition.hpp) and holds, after
// them, copies of the other ranks' particles that a pair list could join to one of its own (within
// r + r_max + skin of its box, r the particle's bounding radius): its ghosts, rows [owned, owned + ghosts). Every pair within the list range that has an owned
// particle is listed on the rank that owns it; a pair of two ghosts is not listed. A pair across
// a boundary is so listed on both ranks and evaluated on both, each rank keeping its own
// particle's share: no reverse exchange, and the same inputs give the same force on both sides.
//
// Each step, after the opening half-kick and drift, the owners send their ghosts' new positions,
// velocities, orientations and angular velocities (13 values a ghost). At a rebuild, which every
// rank makes at the same step (the rebuild test is reduced over the ranks with the step's
// statistics), particles that left their rank's box go to the rank whose box they are in with
// all they carry: their wall springs and the state of every pair they are in (springs, and for
// superquadric pairs the warm start and gap bound), so a touching pair's history survives the
// move; then the boxes are recomputed if the ranks' loads differ by more than kRebalanceBound, the
// ghosts are chosen anew and the lists built with the history carried as on one rank.
//
// The trajectory, the checkpoint and the energies are gathered (host_particles(), state(),
// energy(): every rank calls them together), in the order of the particles' ids; that, and the
// pair states as the checkpoint and the migrants carry them, are in stepper_ranks_state.hpp.
#pragma once

#include <algorithm>
#include <chrono>
#include <map>
#include <set>
#include <vector>

namespace tumbler {

namespace detail {
// Values per ghost each step: x (3), v (3), omega (3), q (4).
inline constexpr int kGhostValues = 13;
// Values per migrating particle before its wall springs: id, species, x, v, omega, q, f, torque.
inline constexpr int kMigrantValues = 21;
// Values per new ghost at a rebuild: id, species, x, v, omega, q.
inline constexpr int kNewGhostValues = 15;
using PairKey = std::pair<std::int64_t, std::int64_t>;
}  // namespace detail

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::set_comm(std::shared_ptr<const Comm> c) {
  comm_ = c ? std::move(c) : single_rank();
  if (!distributed()) return;
  if (batch_.enabled()) throw Error("ranks", "a batch of ensemble members runs on one rank", "tumbler run --batch without mpirun");
  if (search_.domain.any_periodic())
    throw Error("ranks", "periodic boxes are not divided among ranks", "an open domain (every drum and wall scene), or one rank");
}

// How far from a rank's box a particle of this species may be and still be listed with one of
// the box's particles: its bounding radius, the largest one and the skin.
template <class Real, class Exec, bool HasSQ>
double Simulation<Real, Exec, HasSQ>::ghost_reach(int species) const {
  return tables_.species[std::size_t(species)].radius + double(dev_.max_bounding_radius) + double(search_.skin);
}

template <class Real, class Exec, bool HasSQ>
double Simulation<Real, Exec, HasSQ>::particle_weight(int species) const {
  return tables_.species[std::size_t(species)].shape == kSuperquadric ? kSuperquadricWeight : 1.0;
}

template <class Real, class Exec, bool HasSQ>
NewParticles Simulation<Real, Exec, HasSQ>::keep_owned(const NewParticles& all, std::int64_t first_id,
                                                       const std::vector<std::array<double, 4>>& existing) {
  if (decomp_.empty()) {
    std::vector<double> xyz, w;
    for (const auto& e : existing) { xyz.insert(xyz.end(), {e[0], e[1], e[2]}); w.push_back(1.0); }
    for (std::size_t k = 0; k < all.size(); ++k) {
      xyz.insert(xyz.end(), {all.x[3 * k], all.x[3 * k + 1], all.x[3 * k + 2]});
      w.push_back(particle_weight(all.species[k]));
    }
    decomp_ = bisect(xyz, w, comm_->size());
  }
  NewParticles mine;
  const int me = comm_->rank();
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (decomp_.owner_of(&all.x[3 * k]) != me) continue;
    const double* x = &all.x[3 * k];
    const double* v = &all.v[3 * k];
    const double* f = &all.force[3 * k];
    mine.add(all.species[k], x, v, f);
    std::copy_n(&all.omega[3 * k], 3, mine.omega.end() - 3);
    std::copy_n(&all.q[4 * k], 4, mine.q.end() - 4);
    mine.id.push_back(first_id + std::int64_t(k));
  }
  return mine;
}

// The owned particles' positions and bounding radii, of every rank (insertion avoids them all).
template <class Real, class Exec, bool HasSQ>
std::vector<std::array<double, 4>> Simulation<Real, Exec, HasSQ>::all_positions() const {
  std::vector<double> mine;
  const int n = int(p_.size);
  if (n > 0) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
    auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
    for (int i = 0; i < n; ++i) {
      if (i >= n_own_ && i < n_own_ + n_ghost_) continue;
      mine.insert(mine.end(), {double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2)), tables_.species[std::size_t(hs(i))].radius});
    }
  }
  std::vector<double> all;
  comm_->allgather(mine, all);
  std::vector<std::array<double, 4>> out(all.size() / 4);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = {all[4 * k], all[4 * k + 1], all[4 * k + 2], all[4 * k + 3]};
  return out;
}

// ---- each step ---------------------------------------------------------------------------------

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::exchange_ghosts() {
  const auto t0 = std::chrono::steady_clock::now();
  const int ns = int(send_rows_.extent(0)) > 0 ? send_count_ : 0;
  auto rows = send_rows_;
  auto buf = send_buf_;
  auto x = p_.x; auto v = p_.v; auto w = p_.omega; auto q = p_.q;
  constexpr int G = detail::kGhostValues;
  Kokkos::parallel_for("tumbler::pack_ghosts", Kokkos::RangePolicy<Exec>(0, ns), KOKKOS_LAMBDA(int k) {
    const int i = rows(k);
    double* b = &buf(std::size_t(G) * std::size_t(k));
    for (int d = 0; d < 3; ++d) { b[d] = x(i, d); b[3 + d] = double(v(i, d)); b[6 + d] = double(w(i, d)); }
    for (int d = 0; d < 4; ++d) b[9 + d] = double(q(i, d));
  });
  Kokkos::fence();
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), send_buf_);
  auto hr = Kokkos::create_mirror_view(recv_buf_);
  const auto t1 = std::chrono::steady_clock::now();
  comm_->exchange(hs.data(), send_off_, send_n_, hr.data(), recv_off_, recv_n_);
  const auto t2 = std::chrono::steady_clock::now();
  Kokkos::deep_copy(recv_buf_, hr);
  auto rb = recv_buf_;
  const int g0 = n_own_;
  Kokkos::parallel_for("tumbler::unpack_ghosts", Kokkos::RangePolicy<Exec>(0, n_ghost_), KOKKOS_LAMBDA(int k) {
    const int i = g0 + k;
    const double* b = &rb(std::size_t(G) * std::size_t(k));
    for (int d = 0; d < 3; ++d) { x(i, d) = b[d]; v(i, d) = Real(b[3 + d]); w(i, d) = Real(b[6 + d]); }
    for (int d = 0; d < 4; ++d) q(i, d) = Real(b[9 + d]);
  });
  Kokkos::fence();
  const auto t3 = std::chrono::steady_clock::now();
  traffic_.exchanges += 1;
  traffic_.message_seconds += std::chrono::duration<double>(t2 - t1).count();
  traffic_.pack_seconds += std::chrono::duration<double>((t1 - t0) + (t3 - t2)).count();
  traffic_.bytes_sent += double(ns) * G * sizeof(double);
}

// The step's statistics over every rank, and the rebuild test with them (one reduction of
// maxima, one of sums).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::reduce_step_stats(ContactStats<Real>& cs, detail::KickStats<Real>& ks) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool due = search_.due || ks.disp2 > Real(0.25) * search_.skin * search_.skin;
  double mx[4] = {due ? 1.0 : 0.0, double(cs.max_overlap_ratio), double(ks.wall_ratio), double(ks.speed2)};
  double sm[9] = {double(cs.contacts), double(ks.wall_contacts), double(ks.nonfinite), 0, 0, 0, 0, 0, double(cs.pool_overflow)};
  for (int k = 0; k < 5; ++k) sm[3 + k] = double(cs.newton[k]);
  comm_->max(mx, 4);
  comm_->sum(sm, 9);
  search_.due = mx[0] > 0.5;
  // This rank's worst particles only where they are the run's worst.
  if (double(cs.max_overlap_ratio) < mx[1]) cs.worst_pair_first = -1;
  if (double(ks.wall_ratio) < mx[2]) ks.worst_wall = -1;
  if (double(ks.speed2) < mx[3]) ks.fastest = -1;
  cs.max_overlap_ratio = Real(mx[1]);
  ks.wall_ratio = Real(mx[2]);
  ks.speed2 = Real(mx[3]);
  ks.disp2 = Real(0);
  cs.contacts = int(sm[0]);
  ks.wall_contacts = int(sm[1]);
  ks.nonfinite = int(sm[2]);
  for (int k = 0; k < 5; ++k) cs.newton[k] = static_cast<long long>(sm[3 + k]);
  cs.pool_overflow = int(sm[8]);
  traffic_.reduce_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The guard's offenders of every rank: the run's worst first, then the others' up to 7 more.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::gather_offenders(bool have_worst) {
  GuardReport& g = report_.guard;
  std::vector<double> mine = {have_worst && !g.particle_ids.empty() ? 1.0 : 0.0};
  for (std::size_t k = 0; k < g.particle_ids.size(); ++k) mine.push_back(double(g.particle_ids[k]));
  std::vector<double> all;
  std::vector<int> counts;
  comm_->allgather(mine, all, &counts);
  std::vector<std::int64_t> worst, more;
  std::size_t at = 0;
  for (int c : counts) {
    const bool w = all[at] > 0.5;
    for (int k = 1; k < c; ++k) {
      const auto id = std::int64_t(all[at + std::size_t(k)]);
      if (w && k == 1 && worst.empty()) worst.push_back(id);
      else more.push_back(id);
    }
    at += std::size_t(c);
  }
  std::sort(more.begin(), more.end());
  more.erase(std::unique(more.begin(), more.end()), more.end());
  g.particle_ids = worst;
  for (std::int64_t id : more)
    if (g.particle_ids.size() < 8 && std::find(g.particle_ids.begin(), g.particle_ids.end(), id) == g.particle_ids.end()) g.particle_ids.push_back(id);
}

// ---- rebuilds ------------------------------------------------------------------------------

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::rebuild_ranks() {
  const auto t0 = std::chrono::steady_clock::now();
  const Comm& comm = *comm_;
  const int P = comm.size(), me = comm.rank();
  const int n = int(p_.size);
  const int nw = int(wall_history_.extent(1));
  const int hw = history_width();
  // The ids of the previous build's rows (the old lists index them).
  if (prev_ids_.extent(0) < std::size_t(std::max(n, 1))) prev_ids_ = Kokkos::View<std::int64_t*, mem>("prev_ids", std::size_t(std::max<int>(n, 16)) * 5 / 4);
  {
    auto src = p_.id; auto dst = prev_ids_;
    Kokkos::parallel_for("tumbler::prev_ids", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) { dst(i) = src(i); });
    Kokkos::fence();
  }
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
  auto hw_ = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
  auto hq = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.q);
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.f);
  auto ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.torque);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  auto hwall = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall_history_);
  auto is_ghost = [&](int i) { return i >= n_own_ && i < n_own_ + n_ghost_; };
  std::vector<int> own;
  own.reserve(std::size_t(n));
  for (int i = 0; i < n; ++i)
    if (!is_ghost(i)) own.push_back(i);

  // The boxes: kept while the ranks' loads stay within the bound.
  {
    std::vector<double> load(static_cast<std::size_t>(P), 0.0);
    for (int i : own) load[std::size_t(me)] += particle_weight(hs(i));
    comm.sum(load.data(), P);
    last_imbalance_ = imbalance(load);
    if (!decomp_fixed_ && (decomp_.empty() || last_imbalance_ > kRebalanceBound)) {
      std::vector<double> mine, all;
      for (int i : own) mine.insert(mine.end(), {double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2)), particle_weight(hs(i))});
      comm.allgather(mine, all);
      std::vector<double> xyz, w;
      xyz.reserve(all.size() / 4 * 3);
      for (std::size_t k = 0; k + 3 < all.size(); k += 4) { xyz.insert(xyz.end(), {all[k], all[k + 1], all[k + 2]}); w.push_back(all[k + 3]); }
      decomp_ = bisect(xyz, w, P);
      rebalances_ += 1;
    }
  }
  // Where every row goes: its owner's rank (-1: a ghost, no one's to send).
  std::vector<int> dest(static_cast<std::size_t>(n), -1);
  for (int i : own) {
    const double xi[3] = {double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2))};
    dest[std::size_t(i)] = decomp_.owner_of(xi);
  }
  // The pair states that go with the particles that leave, and the touching pairs this rank
  // reports before the move.
  std::vector<std::vector<double>> send_p(static_cast<std::size_t>(P)), send_h(static_cast<std::size_t>(P));
  double live_before = 0;
  visit_pair_history([&](int i, int j, const std::vector<double>& vals, bool live) {
    if (live && reports_pair(i, j, hid.data())) live_before += 1;
    if (!live) {
      bool any = false;
      for (double v : vals) any = any || v != 0.0;
      if (!any) return;
    }
    const int di = dest[std::size_t(i)], dj = dest[std::size_t(j)];
    auto send_to = [&](int d) {
      auto& b = send_h[std::size_t(d)];
      b.push_back(double(hid(i)));
      b.push_back(double(hid(j)));
      b.insert(b.end(), vals.begin(), vals.end());
    };
    if (di >= 0 && di != me) send_to(di);
    if (dj >= 0 && dj != me && dj != di) send_to(dj);
  });
  // The particles that leave, with their wall springs.
  std::vector<int> stay;
  stay.reserve(own.size());
  for (int i : own) {
    const int d = dest[std::size_t(i)];
    if (d == me) { stay.push_back(i); continue; }
    auto& b = send_p[std::size_t(d)];
    b.push_back(double(hid(i)));
    b.push_back(double(hs(i)));
    for (int c = 0; c < 3; ++c) b.push_back(double(hx(i, c)));
    for (int c = 0; c < 3; ++c) b.push_back(double(hv(i, c)));
    for (int c = 0; c < 3; ++c) b.push_back(double(hw_(i, c)));
    for (int c = 0; c < 4; ++c) b.push_back(double(hq(i, c)));
    for (int c = 0; c < 3; ++c) b.push_back(double(hf(i, c)));
    for (int c = 0; c < 3; ++c) b.push_back(double(ht(i, c)));
    for (int c = 0; c < nw; ++c) b.push_back(double(hwall(i, c)));
  }
  std::vector<std::vector<double>> recv_p, recv_h;
  const auto tm0 = std::chrono::steady_clock::now();
  comm.alltoall(send_p, recv_p);
  comm.alltoall(send_h, recv_h);
  traffic_.message_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - tm0).count();
  for (int r = 0; r < P; ++r) traffic_.bytes_sent += double(send_p[std::size_t(r)].size() + send_h[std::size_t(r)].size()) * sizeof(double);

  // The owned rows: those that stay, in their order, then the arrivals.
  const int per = detail::kMigrantValues + nw;
  int arrivals = 0;
  for (const auto& b : recv_p) arrivals += int(b.size()) / per;
  traffic_.particles_received += arrivals;
  traffic_.particles_sent += std::int64_t(own.size() - stay.size());
  const int n_own = int(stay.size()) + arrivals;
  std::set<std::int64_t> arrived;
  {
    // Rows move down only (stay[k] >= k), so the store is compacted in place.
    for (std::size_t k = 0; k < stay.size(); ++k) {
      const int i = stay[k], o = int(k);
      if (i == o) continue;
      for (int c = 0; c < 3; ++c) { hx(o, c) = hx(i, c); hv(o, c) = hv(i, c); hw_(o, c) = hw_(i, c); hf(o, c) = hf(i, c); ht(o, c) = ht(i, c); }
      for (int c = 0; c < 4; ++c) hq(o, c) = hq(i, c);
      hs(o) = hs(i);
      hid(o) = hid(i);
      for (int c = 0; c < nw; ++c) hwall(o, c) = hwall(i, c);
    }
  }
  // Room for the arrivals (the host copies then refer to the grown store).
  auto copy_back = [&]() {
    Kokkos::deep_copy(p_.x, hx); Kokkos::deep_copy(p_.v, hv); Kokkos::deep_copy(p_.omega, hw_); Kokkos::deep_copy(p_.q, hq);
    Kokkos::deep_copy(p_.f, hf); Kokkos::deep_copy(p_.torque, ht); Kokkos::deep_copy(p_.species, hs); Kokkos::deep_copy(p_.id, hid);
    Kokkos::deep_copy(wall_history_, hwall);
  };
  auto refresh = [&]() {
    hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
    hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
    hw_ = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
    hq = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.q);
    hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.f);
    ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.torque);
    hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
    hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
    hwall = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall_history_);
  };
  if (std::size_t(n_own) > p_.capacity) { copy_back(); ensure_capacity(std::size_t(n_own)); refresh(); }
  {
    int o = int(stay.size());
    for (const auto& b : recv_p)
      for (std::size_t at = 0; at + std::size_t(per) <= b.size(); at += std::size_t(per), ++o) {
        const double* m = &b[at];
        hid(o) = std::int64_t(m[0]);
        hs(o) = int(m[1]);
        for (int c = 0; c < 3; ++c) { hx(o, c) = m[2 + c]; hv(o, c) = Real(m[5 + c]); hw_(o, c) = Real(m[8 + c]); }
        for (int c = 0; c < 4; ++c) hq(o, c) = Real(m[11 + c]);
        for (int c = 0; c < 3; ++c) { hf(o, c) = Real(m[15 + c]); ht(o, c) = Real(m[18 + c]); }
        for (int c = 0; c < nw; ++c) hwall(o, c) = Real(m[detail::kMigrantValues + c]);
        arrived.insert(hid(o));
      }
  }
  copy_back();
  n_own_ = n_own;
  n_ghost_ = 0;
  p_.size = std::size_t(n_own);
  // Owned particles sorted by cell, as on one rank.
  if (scene_.numerics.sort_particles && n_own > 1) {
    bin_particles(p_.x, n_own, search_.cell_size, search_.domain, search_.grid);
    reorder_.apply(p_, wall_history_, search_.grid, n_own, search_.x_build);
    refresh();
  } else {
    refresh();
  }
  // The ghosts: every owned particle j within r_j + r_max + skin of another rank's box goes to it
  // (the farthest it can be from a particle of that box and still be listed with it).
  std::vector<std::vector<int>> rows(static_cast<std::size_t>(P));
  std::vector<std::vector<double>> send_g(static_cast<std::size_t>(P)), recv_g;
  for (int i = 0; i < n_own; ++i) {
    const double xi[3] = {double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2))};
    for (int r = 0; r < P; ++r) {
      if (r == me || decomp_.boxes[std::size_t(r)].distance(xi) >= ghost_reach(hs(i))) continue;
      rows[std::size_t(r)].push_back(i);
      auto& b = send_g[std::size_t(r)];
      b.push_back(double(hid(i)));
      b.push_back(double(hs(i)));
      for (int c = 0; c < 3; ++c) b.push_back(xi[c]);
      for (int c = 0; c < 3; ++c) b.push_back(double(hv(i, c)));
      for (int c = 0; c < 3; ++c) b.push_back(double(hw_(i, c)));
      for (int c = 0; c < 4; ++c) b.push_back(double(hq(i, c)));
    }
  }
  const auto tm1 = std::chrono::steady_clock::now();
  comm.alltoall(send_g, recv_g);
  traffic_.message_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - tm1).count();
  int ghosts = 0;
  for (const auto& b : recv_g) ghosts += int(b.size()) / detail::kNewGhostValues;
  if (std::size_t(n_own + ghosts) > p_.capacity) { copy_back(); ensure_capacity(std::size_t(n_own + ghosts)); refresh(); }
  {
    int o = n_own;
    for (const auto& b : recv_g)
      for (std::size_t at = 0; at + detail::kNewGhostValues <= b.size(); at += detail::kNewGhostValues, ++o) {
        const double* m = &b[at];
        hid(o) = std::int64_t(m[0]);
        hs(o) = int(m[1]);
        for (int c = 0; c < 3; ++c) { hx(o, c) = m[2 + c]; hv(o, c) = Real(m[5 + c]); hw_(o, c) = Real(m[8 + c]); hf(o, c) = Real(0); ht(o, c) = Real(0); }
        for (int c = 0; c < 4; ++c) hq(o, c) = Real(m[11 + c]);
        for (int c = 0; c < nw; ++c) hwall(o, c) = Real(0);
      }
  }
  copy_back();
  n_ghost_ = ghosts;
  p_.size = std::size_t(n_own + ghosts);
  set_ghost_plan(rows, recv_g);

  // The lists over owned and ghosts, the history carried from this rank's previous lists.
  search_.ghost_begin = n_own_;
  const int nl = int(p_.size);
  bin_particles(p_.x, nl, search_.cell_size, search_.domain, search_.grid);
  const std::int64_t carried0 = report_.history_carried, lost0 = report_.history_lost;
  search_.rebuild(p_, prev_ids_, dev_.species, !acc_.wants_full_list(), next_id_, report_);
  // The moved particles' pair states, where this rank's lists had none for them.
  std::map<detail::PairKey, const double*> records;
  const std::size_t rec = 2 + std::size_t(hw);
  for (const auto& b : recv_h)
    for (std::size_t at = 0; at + rec <= b.size(); at += rec) records.emplace(detail::PairKey{std::int64_t(b[at]), std::int64_t(b[at + 1])}, &b[at + 2]);
  import_moved_history(records, arrived);
  // The history count: the touching pairs before and after, each counted by one rank.
  double counts[2] = {live_before, 0};
  hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  visit_pair_history([&](int i, int j, const std::vector<double>&, bool live) {
    if (live && reports_pair(i, j, hid.data())) counts[1] += 1;
  });
  comm.sum(counts, 2);
  report_.history_carried = carried0 + std::int64_t(counts[1]);
  report_.history_lost = lost0 + std::max<std::int64_t>(0, std::int64_t(counts[0]) - std::int64_t(counts[1]));
  double totals[3] = {double(n_own_), double(n_ghost_), double(report_.neighbor_pairs)};
  comm.sum(totals, 3);
  global_size_ = std::size_t(totals[0]);
  ghost_total_ = std::size_t(totals[1]);
  traffic_.rebuilds += 1;
  traffic_.rebuild_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The per-step exchange: rows[r] are sent to rank r, recv[r] came from it (kNewGhostValues each).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::set_ghost_plan(const std::vector<std::vector<int>>& rows, const std::vector<std::vector<double>>& recv) {
  const int P = comm_->size();
  constexpr int G = detail::kGhostValues;
  send_n_.assign(static_cast<std::size_t>(P), 0); send_off_.assign(static_cast<std::size_t>(P), 0);
  recv_n_.assign(static_cast<std::size_t>(P), 0); recv_off_.assign(static_cast<std::size_t>(P), 0);
  int ns = 0, nr = 0;
  for (int r = 0; r < P; ++r) {
    send_off_[std::size_t(r)] = G * ns;
    send_n_[std::size_t(r)] = G * int(rows[std::size_t(r)].size());
    ns += int(rows[std::size_t(r)].size());
    const int got = r < int(recv.size()) ? int(recv[std::size_t(r)].size()) / detail::kNewGhostValues : 0;
    recv_off_[std::size_t(r)] = G * nr;
    recv_n_[std::size_t(r)] = G * got;
    nr += got;
  }
  send_count_ = ns;
  if (int(send_rows_.extent(0)) < ns || send_rows_.extent(0) == 0)
    send_rows_ = Kokkos::View<int*, mem>("ghost_send_rows", std::size_t(std::max(ns, 1)) * 5 / 4 + 1);
  auto hr = Kokkos::create_mirror_view(send_rows_);
  int k = 0;
  for (const auto& rr : rows)
    for (int i : rr) hr(k++) = i;
  Kokkos::deep_copy(send_rows_, hr);
  const std::size_t sb = std::size_t(G) * std::size_t(std::max(ns, 1)), rb = std::size_t(G) * std::size_t(std::max(nr, 1));
  if (send_buf_.extent(0) < sb) send_buf_ = Kokkos::View<double*, mem>("ghost_send", sb * 5 / 4);
  if (recv_buf_.extent(0) < rb) recv_buf_ = Kokkos::View<double*, mem>("ghost_recv", rb * 5 / 4);
}

// Entries of the new lists with a moved particle whose state this rank's previous lists did not
// hold: from the records its old rank sent (by ids; a sphere spring listed the other way round
// is the negative).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::import_moved_history(const std::map<std::pair<std::int64_t, std::int64_t>, const double*>& records,
                                                         const std::set<std::int64_t>& arrived) {
  if (records.empty()) return;
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  const int n = int(p_.size);
  std::vector<char> moved(std::size_t(n), 0);
  for (int i = 0; i < n_own_; ++i) moved[std::size_t(i)] = arrived.count(hid(i)) ? 1 : 0;
  for (int ty = 0; ty < kTypes; ++ty) {
    const NeighborList<Exec>& l = search_.lists[ty];
    if (l.pairs == 0) continue;
    auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), l.offsets);
    auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), l.neighbors);
    auto find = [&](int i, int j, Real& sign) -> const double* {
      sign = Real(1);
      auto it = records.find({hid(i), hid(j)});
      if (it != records.end()) return it->second;
      if (ty == 0 && l.half) {
        it = records.find({hid(j), hid(i)});
        if (it != records.end()) { sign = Real(-1); return it->second; }
      }
      return nullptr;
    };
    if (ty < 2) {
      auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.spring[ty].values);
      bool wrote = false;
      for (int i = 0; i < n; ++i)
        for (int k = off(i); k < off(i + 1); ++k) {
          const int j = nb(k);
          if (!moved[std::size_t(i)] && !moved[std::size_t(j)]) continue;
          if (hv(k, 0) != Real(0) || hv(k, 1) != Real(0) || hv(k, 2) != Real(0)) continue;
          Real sign;
          const double* r = find(i, j, sign);
          if (r == nullptr) continue;
          for (int c = 0; c < 3; ++c) hv(k, c) = sign * Real(r[c]);
          wrote = true;
        }
      if (wrote) Kokkos::deep_copy(search_.spring[ty].values, hv);
    } else if constexpr (HasSQ) {
      auto& pool = search_.pool;
      auto hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.gap.values);
      auto hslot = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pool.slot);
      auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pool.values);
      auto hfree = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pool.free_slots);
      int used = 0;
      Kokkos::deep_copy(used, pool.used);
      const bool compact = pool.width == kSqCompactWidth;
      bool wrote = false;
      int overflow = 0;
      for (int i = 0; i < n; ++i)
        for (int k = off(i); k < off(i + 1); ++k) {
          const int j = nb(k);
          if (!moved[std::size_t(i)] && !moved[std::size_t(j)]) continue;
          if (hslot(k) >= 0) continue;
          Real sign;
          const double* r = find(i, j, sign);
          if (r == nullptr) continue;
          if (hg(k, 0) == 0.0f) hg(k, 0) = gap_bound_below(r[kSqGapSlot]);
          bool any = false;
          for (int c = 0; c < pool.width; ++c) any = any || r[sq_history_column(c, compact)] != 0.0;
          wrote = true;
          if (!any) continue;
          const int t = used++;
          const int sl = t < pool.nfree ? hfree(t) : (pool.top + (t - pool.nfree) < pool.capacity ? pool.top + (t - pool.nfree) : -1);
          if (sl < 0) { overflow += 1; continue; }
          hslot(k) = sl;
          for (int c = 0; c < pool.width; ++c) hp(sl, c) = Real(r[sq_history_column(c, compact)]);
        }
      if (wrote) {
        Kokkos::deep_copy(search_.gap.values, hg);
        Kokkos::deep_copy(pool.slot, hslot);
        Kokkos::deep_copy(pool.values, hp);
        Kokkos::deep_copy(pool.used, used);
      }
      if (overflow > 0) search_.pool_overflowed(overflow);
    }
  }
}

}  // namespace tumbler
