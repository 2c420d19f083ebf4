// A run divided among ranks, its state (included from kernels/engine/stepper.hpp): the pair
// states as checkpoints and migrating particles carry them, and the gathered particles and state
// of every rank, and their way back onto a rank (stepper_ranks.hpp has the stages).
#pragma once

#include <algorithm>
#include <vector>

namespace tumbler {

// Every pair state the lists hold, as the checkpoint stores it: fn(row, partner row, values).
template <class Real, class Exec, bool HasSQ>
template <class Fn>
void Simulation<Real, Exec, HasSQ>::visit_pair_history(Fn&& fn) const {
  struct HostList {
    Kokkos::View<int*, Kokkos::HostSpace> off, nb;
  };
  const auto& lists = search_.lists;
  HostList hl[kTypes];
  for (int ty = 0; ty < kTypes; ++ty) {
    if (lists[ty].n == 0) continue;
    hl[ty].off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), lists[ty].offsets);
    hl[ty].nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), lists[ty].neighbors);
  }
  typename Kokkos::View<Real* [3], mem>::HostMirror hs[2];
  for (int ty = 0; ty < (HasSQ ? 2 : 1); ++ty)
    if (lists[ty].n > 0) hs[ty] = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.spring[ty].values);
  typename Kokkos::View<float* [1], mem>::HostMirror hg;
  typename Kokkos::View<int*, mem>::HostMirror hslot;
  typename Kokkos::View<Real**, mem>::HostMirror hpool;
  if constexpr (HasSQ) {
    if (lists[2].n > 0) {
      hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.gap.values);
      hslot = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.pool.slot);
      hpool = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.pool.values);
    }
  }
  const std::size_t width = std::size_t(history_width());
  std::vector<double> vals(width);
  const int nl = lists[0].n;
  for (int i = 0; i < nl; ++i)
    for (int ty = 0; ty < kTypes; ++ty) {
      if (lists[ty].n == 0) continue;
      for (int k = hl[ty].off(i); k < hl[ty].off(i + 1); ++k) {
        std::fill(vals.begin(), vals.end(), 0.0);
        if (ty < 2) {
          for (int c = 0; c < 3; ++c) vals[std::size_t(c)] = double(hs[ty](k, c));
        } else if constexpr (HasSQ) {
          const int sl = hslot(k);
          const bool compact = search_.pool.width == kSqCompactWidth;
          if (sl >= 0 && sl < int(hpool.extent(0)))
            for (int c = 0; c < int(hpool.extent(1)); ++c) vals[std::size_t(sq_history_column(c, compact))] = double(hpool(sl, c));
          vals[kSqGapSlot] = double(hg(k, 0));
        }
        bool live = false;
        for (int c = 0; c < 3; ++c) live = live || vals[std::size_t(c)] != 0.0;
        fn(i, hl[ty].nb(k), vals, live);
      }
    }
}

// The stored pairs whose state this rank reports (a checkpoint, the history count): of a half
// list, those whose smaller-id particle it owns (each pair is listed on that rank); of a full
// list, those whose row it owns (each side once, as on one rank).
template <class Real, class Exec, bool HasSQ>
bool Simulation<Real, Exec, HasSQ>::reports_pair(int row, int partner, const std::int64_t* ids) const {
  if (!distributed()) return true;
  if (acc_.wants_full_list()) return row < n_own_;
  const int lead = ids[row] < ids[partner] ? row : partner;
  return lead < n_own_;
}

// ---- gathered copies ---------------------------------------------------------------------------

// Every rank's owned particles, in id order (every rank calls it; every rank gets them all).
template <class Real, class Exec, bool HasSQ>
HostParticles Simulation<Real, Exec, HasSQ>::gather_particles(std::vector<double>* extra, int extra_width,
                                                              const std::vector<double>* mine_extra) const {
  const HostParticles h = host_rows(std::size_t(n_own_));
  constexpr int W = 15;
  const int E = extra_width;
  std::vector<double> mine;
  mine.reserve(h.n * std::size_t(W + E));
  for (std::size_t i = 0; i < h.n; ++i) {
    mine.push_back(double(h.id(i)));
    mine.push_back(double(h.species(i)));
    for (int d = 0; d < 3; ++d) mine.push_back(h.x(i, d));
    for (int d = 0; d < 3; ++d) mine.push_back(h.v(i, d));
    for (int d = 0; d < 3; ++d) mine.push_back(h.omega(i, d));
    for (int d = 0; d < 4; ++d) mine.push_back(h.q(i, d));
    for (int e = 0; e < E; ++e) mine.push_back((*mine_extra)[i * std::size_t(E) + std::size_t(e)]);
  }
  std::vector<double> all;
  comm_->allgather(mine, all);
  const std::size_t per = std::size_t(W + E), total = all.size() / per;
  std::vector<std::size_t> order(total);
  for (std::size_t k = 0; k < total; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[a * per] < all[b * per]; });
  HostParticles out;
  out.allocate(total);
  if (extra != nullptr) extra->resize(total * std::size_t(E));
  for (std::size_t k = 0; k < total; ++k) {
    const double* m = &all[order[k] * per];
    out.id(k) = std::int64_t(m[0]);
    out.species(k) = int(m[1]);
    for (int d = 0; d < 3; ++d) { out.x(k, d) = m[2 + d]; out.v(k, d) = m[5 + d]; out.omega(k, d) = m[8 + d]; }
    for (int d = 0; d < 4; ++d) out.q(k, d) = m[11 + d];
    for (int e = 0; e < E; ++e) (*extra)[k * std::size_t(E) + std::size_t(e)] = m[W + e];
  }
  return out;
}

// A checkpoint written on P ranks: every rank's owned particles (id order), build positions,
// forces and the pair states it reports, so that Q ranks (one included) resume it.
template <class Real, class Exec, bool HasSQ>
RunState Simulation<Real, Exec, HasSQ>::gather_state() const {
  RunState s = clock_state();
  const std::size_t n = std::size_t(n_own_);
  auto xb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), search_.x_build);
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.f);
  auto t = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.torque);
  std::vector<double> extra(9 * n), gathered;
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      extra[9 * i + std::size_t(d)] = double(xb(i, d));
      extra[9 * i + 3 + std::size_t(d)] = double(f(i, d));
      extra[9 * i + 6 + std::size_t(d)] = double(t(i, d));
    }
  s.particles = gather_particles(&gathered, 9, &extra);
  const std::size_t total = s.particles.n;
  s.build_positions.resize(3 * total);
  s.forces.resize(3 * total);
  s.torques.resize(3 * total);
  for (std::size_t k = 0; k < total; ++k)
    for (int d = 0; d < 3; ++d) {
      s.build_positions[3 * k + std::size_t(d)] = gathered[9 * k + std::size_t(d)];
      s.forces[3 * k + std::size_t(d)] = gathered[9 * k + 3 + std::size_t(d)];
      s.torques[3 * k + std::size_t(d)] = gathered[9 * k + 6 + std::size_t(d)];
    }
  // Pair states and wall springs, each once over the ranks.
  const int width = history_width();
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  std::vector<double> mine;
  visit_pair_history([&](int i, int j, const std::vector<double>& vals, bool) {
    if (!reports_pair(i, j, hid.data())) return;
    bool any = false;
    for (double v : vals) any = any || v != 0.0;
    if (!any) return;
    mine.push_back(double(hid(i)));
    mine.push_back(double(hid(j)));
    mine.insert(mine.end(), vals.begin(), vals.end());
  });
  auto wh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall_history_);
  for (int i = 0; i < n_own_; ++i)
    for (int wl = 0; wl < dev_.nwalls; ++wl) {
      bool any = false;
      for (int c = 0; c < 3; ++c) any = any || wh(i, 3 * wl + c) != Real(0);
      if (!any) continue;
      mine.push_back(double(hid(i)));
      mine.push_back(double(-1 - wl));
      for (int c = 0; c < width; ++c) mine.push_back(c < 3 ? double(wh(i, 3 * wl + c)) : 0.0);
    }
  std::vector<double> all;
  comm_->allgather(mine, all);
  s.history.width = width;
  const std::size_t rec = 2 + std::size_t(width);
  for (std::size_t at = 0; at + rec <= all.size(); at += rec) {
    s.history.owner_id.push_back(std::int64_t(all[at]));
    s.history.partner_id.push_back(std::int64_t(all[at + 1]));
    s.history.values.insert(s.history.values.end(), all.begin() + std::ptrdiff_t(at + 2), all.begin() + std::ptrdiff_t(at + rec));
  }
  return s;
}

// A checkpoint (of any rank count) onto this run's ranks: the boxes from the build positions,
// this rank's owned particles and its ghosts taken from the whole state, then the lists rebuilt
// from the build positions with the stored history, as on one rank.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::restore_ranks(const RunState& s) {
  if (scene_.insertion.growth_scale(s.time) < 1.0)
    throw Error(scene_.source_path + " [insertion].grow_from",
                "the checkpoint is from t = " + std::to_string(s.time) + " s, while the particles still grow in place (until grow_time), "
                "which runs in one process",
                "resume it without mpirun until the particles have grown, then on ranks");
  const std::size_t n = s.particles.n;
  if (s.build_positions.size() != 3 * n || s.forces.size() != 3 * n) throw Error("checkpoint", "particle arrays have inconsistent lengths");
  const int P = comm_->size(), me = comm_->rank();
  std::vector<double> w(n);
  for (std::size_t k = 0; k < n; ++k) w[k] = particle_weight(s.particles.species(k));
  if (!decomp_fixed_) {
    decomp_ = bisect(s.build_positions, w, P);
    rebalances_ += 1;
  }
  std::vector<std::size_t> own;
  std::vector<std::vector<std::size_t>> from(static_cast<std::size_t>(P));
  std::vector<std::vector<int>> rows(static_cast<std::size_t>(P));
  std::vector<int> owner(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double* xb = &s.build_positions[3 * k];
    owner[k] = decomp_.owner_of(xb);
    if (owner[k] == me) own.push_back(k);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double* xb = &s.build_positions[3 * k];
    if (owner[k] != me && decomp_.boxes[std::size_t(me)].distance(xb) < ghost_reach(s.particles.species(k))) from[std::size_t(owner[k])].push_back(k);
  }
  for (std::size_t a = 0; a < own.size(); ++a) {
    const double* xb = &s.build_positions[3 * own[a]];
    for (int r = 0; r < P; ++r)
      if (r != me && decomp_.boxes[std::size_t(r)].distance(xb) < ghost_reach(s.particles.species(own[a]))) rows[std::size_t(r)].push_back(int(a));
  }
  std::vector<std::size_t> pick = own;
  for (const auto& f : from) pick.insert(pick.end(), f.begin(), f.end());
  RunState local = s;
  local.particles.allocate(pick.size());
  local.build_positions.resize(3 * pick.size());
  local.forces.resize(3 * pick.size());
  local.torques.resize(3 * pick.size());
  for (std::size_t a = 0; a < pick.size(); ++a) {
    const std::size_t k = pick[a];
    for (int d = 0; d < 3; ++d) {
      local.particles.x(a, d) = s.particles.x(k, d);
      local.particles.v(a, d) = s.particles.v(k, d);
      local.particles.omega(a, d) = s.particles.omega(k, d);
      local.build_positions[3 * a + std::size_t(d)] = s.build_positions[3 * k + std::size_t(d)];
      local.forces[3 * a + std::size_t(d)] = a < own.size() ? s.forces[3 * k + std::size_t(d)] : 0.0;
      local.torques[3 * a + std::size_t(d)] = a < own.size() ? s.torques[3 * k + std::size_t(d)] : 0.0;
    }
    for (int d = 0; d < 4; ++d) local.particles.q(a, d) = s.particles.q(k, d);
    local.particles.species(a) = s.particles.species(k);
    local.particles.id(a) = s.particles.id(k);
  }
  n_own_ = int(own.size());
  n_ghost_ = int(pick.size() - own.size());
  search_.ghost_begin = n_own_;
  std::vector<std::vector<double>> recv(static_cast<std::size_t>(P));
  for (int r = 0; r < P; ++r) recv[std::size_t(r)].resize(from[std::size_t(r)].size() * detail::kNewGhostValues);
  set_ghost_plan(rows, recv);
  restore_local(local);
  // Ghosts' wall springs are their owner's business.
  global_size_ = n;
  double g = double(n_ghost_);
  comm_->sum(&g, 1);
  ghost_total_ = std::size_t(g);
}

}  // namespace tumbler
