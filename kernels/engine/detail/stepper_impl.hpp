// The stepper's set-up, particle entry and the stages that move particles (included from
// kernels/engine/stepper.hpp).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#include <utility>

#include "kernels/engine/closing_pass.hpp"
#include "kernels/engine/opening_pass.hpp"

namespace tumbler {

namespace detail {
// The neighbour skin: the scene's, or a tenth of the smallest bounding diameter.
template <class Real>
Real neighbor_skin(const Scene& s, double min_bounding_radius) {
  return s.numerics.skin >= 0 ? Real(s.numerics.skin) : Real(0.2 * min_bounding_radius);
}
// The cell edge: the largest pair's reach plus the skin.
template <class Real>
Real cell_edge(Real max_bounding_radius, Real skin) { return Real(2) * max_bounding_radius + skin; }
}  // namespace detail

template <class Real, class Exec, bool HasSQ>
Simulation<Real, Exec, HasSQ>::Simulation(const Scene& scene) : scene_(scene) {
  tables_ = build_model_tables(scene_);
  init();
}

template <class Real, class Exec, bool HasSQ>
Simulation<Real, Exec, HasSQ>::Simulation(const std::vector<Scene>& members) {
  if (members.empty()) throw Error("batch", "a batch needs at least one member");
  scene_ = members[0];
  BatchMembers& b = batch_;
  b.count = int(members.size());
  b.scenes = members;
  std::vector<double> skins, cells;
  for (const Scene& m : members) {
    b.tables.push_back(build_model_tables(m));
    double rmin = 1e300, rmax = 0;
    for (const auto& sp : b.tables.back().species) { rmin = std::min(rmin, sp.radius); rmax = std::max(rmax, sp.radius); }
    // As the engine computes them alone (init()), in Real.
    const Real skin = detail::neighbor_skin<Real>(m, rmin);
    skins.push_back(double(skin));
    cells.push_back(double(detail::cell_edge(Real(rmax), skin)));
  }
  check_batch_members(members, skins, cells);
  for (const Scene& m : members)
    if (m.insertion.grows())
      throw Error(m.source_path + " [insertion].grow_from", "particles that grow in place run one scene a process, not in a batch",
                  "the ensemble with --jobs J (one process a member), or the scene without grow_from");
  b.species_per_member = int(b.tables[0].species.size());
  b.materials_per_member = int(b.tables[0].pairs.size());
  tables_ = merge_member_tables(b.tables);
  std::int64_t base = 0;
  for (int m = 0; m < b.count; ++m) {
    b.plans.emplace_back(b.scenes[m], b.tables[m]);
    b.id_base.push_back(base);
    b.next_id.push_back(base);
    base += std::int64_t(b.scenes[m].particles.size()) + b.plans.back().total;
  }
  b.due.assign(b.count, 1);
  b.size.assign(b.count, 0);
  b.stopped.assign(b.count, 0);
  b.omega.assign(b.count, 0.0);
  b.angle.assign(b.count, 0.0);
  b.trips.assign(b.count, GuardReport{});
  next_id_ = base;  // the ids' span: every member's ids are below it
  member_due_ = Kokkos::View<int*, mem>("member_due", b.count);
  member_gone_ = Kokkos::View<int*, mem>("member_gone", b.count);
  member_omega_ = Kokkos::View<Real*, mem>("member_omega", b.count);
  init();
  std::int64_t total = 0;
  for (const auto& pl : b.plans) total += pl.total;
  report_.to_insert = total;
  ensure_capacity(std::size_t(std::max<std::int64_t>(base, 16)));
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::init() {
  dt_seconds_ = scene_.simulation.dt;
  dt_ = Real(dt_seconds_);
  gravity_ = detail::to_vec<Real>(scene_.simulation.gravity);
  upload_species(scene_, tables_, HasSQ, dev_);
  search_.skin = detail::neighbor_skin<Real>(scene_, dev_.min_bounding_radius);
  search_.cell_size = detail::cell_edge(dev_.max_bounding_radius, search_.skin);
  upload_walls(scene_, double(dev_.max_bounding_radius + search_.skin), dev_);
  sq_options_ = solver_options<Real>(scene_, tables_);
  search_.pool.width = contact_pool_width(scene_);
  acc_.mode = scene_.numerics.accumulation;
  set_accumulation(acc_.mode);
  configure_pair_policy(scene_, acc_);
  for (int t = 0; t < kTypes; ++t) pair_stats_[t] = Kokkos::View<ContactStats<Real>, mem>("pair_stats");
  kick_stats_ = Kokkos::View<detail::KickStats<Real>, mem>("kick_stats");
  if (!batch_.enabled()) {
    insertion_ = InsertionPlan(scene_, tables_);
    report_.to_insert = insertion_.total;
    ensure_capacity(std::size_t(std::max<std::int64_t>(insertion_.total, 16)));
  }
  update_drum(0.0);
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::set_accumulation(Accumulation a) {
  if (a == Accumulation::Auto) {
    // Measured defaults (docs/performance.md): plain half list on Serial; on OpenMP the half list
    // with per-thread copies for spheres (18k drum, 2 threads: 5.4e6 particle-steps/s against
    // 4.9e6 with atomics and 3.8e6 with the full list, which evaluates every pair twice; "full"
    // remains the choice for bitwise-reproducible OpenMP runs), a half list with atomics for
    // superquadrics; atomics on GPUs.
    a = exec_is_device<Exec>() || exec_is_serial<Exec>() || HasSQ ? Accumulation::HalfAtomic : Accumulation::HalfScatter;
  }
  if (a != acc_.mode) { search_.due = true; rebuild_all_ = true; }
  acc_.mode = a;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::ensure_capacity(std::size_t n) {
  if (n <= p_.capacity && search_.x_build.extent(0) >= p_.capacity) return;
  p_.reserve(n);
  search_.grow(p_.capacity);
  // New Views, contents copied (resizing a default-constructed View is not portable across
  // Kokkos View implementations).
  const std::size_t wcols = std::size_t(std::max(1, 3 * dev_.nwalls));
  Kokkos::View<Real**, mem> wh("wall_history", p_.capacity, wcols);
  if (wall_history_.extent(0) > 0)
    Kokkos::deep_copy(Kokkos::subview(wh, std::make_pair(std::size_t(0), wall_history_.extent(0)), Kokkos::ALL()), wall_history_);
  wall_history_ = wh;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::update_drum(double t) {
  drum_omega_now_ = (dev_.has_drum && t >= scene_.drum.start_time) ? scene_.drum.angular_velocity : 0.0;
  if (!batch_.enabled()) return;
  bool changed = false;
  for (int m = 0; m < batch_.count; ++m) {
    const DrumSpec& d = batch_.scenes[m].drum;
    const double w = (dev_.has_drum && t >= d.start_time) ? d.angular_velocity : 0.0;
    changed = changed || w != batch_.omega[m] || t == 0.0;
    batch_.omega[m] = w;
  }
  if (changed) upload_member_omega();
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::upload_member_omega() {
  auto h = Kokkos::create_mirror_view(member_omega_);
  for (int m = 0; m < batch_.count; ++m) h(m) = Real(batch_.omega[m]);
  Kokkos::deep_copy(member_omega_, h);
}

template <class Real, class Exec, bool HasSQ>
bool Simulation<Real, Exec, HasSQ>::insertion_done() const {
  if (!batch_.enabled()) return insertion_.done();
  for (int m = 0; m < batch_.count; ++m)
    if (!batch_.stopped[m] && !batch_.plans[m].done()) return false;
  return true;
}

// ---- particle entry ------------------------------------------------------------------------

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::enter_particles(const NewParticles& add) {
  ensure_capacity(p_.size + add.size());
  append_particles(p_, wall_history_, add, next_id_);
  search_.due = true;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::add_particle(int species, const Vec3<double>& x, const Vec3<double>& v, const Vec3<double>& omega,
                                                  const Quat<double>& q) {
  if (species < 0 || species >= int(tables_.species.size())) throw Error("add_particle", "species index out of range");
  NewParticles add;
  const double pos[3] = {x.x, x.y, x.z}, vel[3] = {v.x, v.y, v.z}, none[3] = {0, 0, 0};
  add.add(species, pos, vel, none);
  add.omega = {omega.x, omega.y, omega.z};
  const Quat<double> qn = normalized(q);
  add.q = {qn.w, qn.x, qn.y, qn.z};
  if (distributed()) {
    // Every rank adds it; the one whose box holds it keeps it.
    enter_particles(keep_owned(add, next_id_, {}));
    next_id_ += 1;
  } else {
    enter_particles(add);
  }
  insertion_.inserted_per_species[std::size_t(species)] += 1;
}

// The scene's given particles ([[particle]], [initial_state]): ids 0..n-1 in the scene's order,
// before the first insertion batch (which then avoids them). They do not count towards the
// species' insertion counts (insertion adds its own on top). Gravity acts from the first
// half-step on, as for an inserted particle.
inline NewParticles given_particles(const Scene& scene, const ModelTables& t) {
  NewParticles add;
  const auto& g = scene.simulation.gravity;
  for (const ParticleSpec& p : scene.particles) {
    const double mass = t.species[std::size_t(p.species)].mass;
    const double f[3] = {mass * g[0], mass * g[1], mass * g[2]};
    add.add(p.species, p.position.data(), p.velocity.data(), f);
    std::copy(p.angular_velocity.begin(), p.angular_velocity.end(), add.omega.end() - 3);
    std::copy(p.orientation.begin(), p.orientation.end(), add.q.end() - 4);
  }
  return add;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::insert_batch() {
  if (insertion_.done()) return;
  std::vector<std::array<double, 4>> existing;
  if (p_.size > 0 && !distributed()) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
    auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
    existing.reserve(p_.size);
    for (std::size_t i = 0; i < p_.size; ++i)
      existing.push_back({double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2)), tables_.species[hs(i)].radius});
  }
  if (distributed()) {
    // Every rank draws the whole batch against every rank's particles and keeps its own.
    existing = all_positions();
    const NewParticles all = insertion_.next_batch(scene_, tables_, existing);
    const std::int64_t first = next_id_;
    enter_particles(keep_owned(all, first, existing));
    next_id_ = first + std::int64_t(all.size());
  } else {
    const NewParticles batch = insertion_.next_batch(scene_, tables_, existing);
    enter_particles(batch);
  }
  report_.short_batches = insertion_.short_batches;
  report_.inserted = insertion_.inserted;
  report_.to_insert = insertion_.total;
}

// ---- the step ------------------------------------------------------------------------------

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::setup() {
  if (batch_.enabled()) {
    insert_member_batches(true);
    rebuild_all_ = true;
    rebuild();
    compute_forces(false);
    return;
  }
  if (scene_.insertion.grows() && distributed())
    throw Error(scene_.source_path + " [insertion].grow_from", "particles that grow in place run in one process",
                "the scene without mpirun until the particles have grown (a checkpoint from after grow_time resumes on ranks), "
                "or the scene without grow_from");
  apply_growth(0.0);
  if (!scene_.particles.empty()) {
    const NewParticles given = given_particles(scene_, tables_);
    if (distributed()) {
      enter_particles(keep_owned(given, next_id_, {}));
      next_id_ += std::int64_t(given.size());
    } else {
      enter_particles(given);
    }
  }
  insert_batch();
  rebuild();
  compute_forces(false);
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::step() {
  if (batch_.enabled()) insert_member_batches(false);
  else if (insertion_.due(scene_, step_)) insert_batch();
  open_kick_and_drift();
  advance_clock();
  apply_growth(time_);
  // The rebuild test was made at the end of the previous step (or by insertion, restore, an
  // overflowing contact pool); code that moves particles by hand between steps calls force_rebuild().
  if (search_.due) rebuild();
  else if (distributed()) exchange_ghosts();
  if (clear_gaps_) {
    if constexpr (HasSQ) Kokkos::deep_copy(Exec(), search_.gap.values, 0.0f);
    clear_gaps_ = false;
  }
  pair_forces();
  wall_forces_and_close_kick(true);
  ++step_;
  check_guard();
}

// Particles that grow in place: the species' lengths for time t. While they change, the lists
// are rebuilt every step (their reach grows with the particles) and the separation cache's
// bounds, made for the smaller shapes, are dropped.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::apply_growth(double t) {
  const double s = scene_.insertion.growth_scale(t);
  if (s == growth_scale_) return;
  growth_scale_ = s;
  upload_species_scale(tables_, s, dev_);
  search_.due = true;
  clear_gaps_ = true;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::advance_clock() {
  time_ += double(dt_);
  drum_angle_ += drum_omega_now_ * double(dt_);
  for (int m = 0; m < batch_.count; ++m) batch_.angle[m] += batch_.omega[m] * double(dt_);
  update_drum(time_);
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::open_kick_and_drift() {
  const Real half = Real(0.5) * dt_;
  const OpeningPass<Real, Exec, HasSQ> pass{p_.x, p_.v, p_.omega, p_.f, p_.torque, p_.q, p_.species, dev_.species, dt_, half};
  const int n = int(p_.size);
  if constexpr (HasSQ && !exec_is_device<Exec>()) {
    // Blocks of particles whose rotations run side by side (OpeningPass::block).
    constexpr int W = OpeningPass<Real, Exec, HasSQ>::kLanes;
    Kokkos::parallel_for("tumbler::initial_integrate", Kokkos::RangePolicy<Exec>(0, (n + W - 1) / W),
                         KOKKOS_LAMBDA(int b) { pass.block(b, n); });
  } else {
    Kokkos::parallel_for("tumbler::initial_integrate", Kokkos::RangePolicy<Exec>(0, n), pass);
  }
  forces_zeroed_ = true;
}

// Periodic directions: positions mapped back into the box.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::wrap_periodic(int n) {
  if (!search_.domain.any_periodic()) return;
  auto x = p_.x;
  const Domain<Position> dom = domain_cast<Position>(search_.domain);
  Kokkos::parallel_for("tumbler::wrap", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) { store3(x, i, dom.wrap(load3<Position>(x, i))); });
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::rebuild() {
  if (batch_.enabled()) { rebuild_members(); return; }
  if (distributed()) { rebuild_ranks(); return; }
  const int n = int(p_.size);
  wrap_periodic(n);
  bin_particles(p_.x, n, search_.cell_size, search_.domain, search_.grid);
  // Ids in the order of the previous build (the lists' state rows are indexed by it). The build
  // positions serve the reorder as scratch: the list build below writes them anew.
  typename ParticleStore<Real, Exec>::IdView old_ids = p_.id;
  if (scene_.numerics.sort_particles && n > 1) old_ids = reorder_.apply(p_, wall_history_, search_.grid, n, search_.x_build);
  search_.rebuild(p_, old_ids, dev_.species, !acc_.wants_full_list(), next_id_, report_);
}

// ---- host copies -----------------------------------------------------------------------------

// Energies and momenta of host particles of the given species tables, under gravity g.
inline EnergyReport energy_of(const HostParticles& h, const ModelTables& tables, const Vec3d& gravity) {
  EnergyReport e;
  for (std::size_t i = 0; i < h.n; ++i) {
    const auto& s = tables.species[h.species(i)];
    double v2 = 0;
    for (int d = 0; d < 3; ++d) v2 += h.v(i, d) * h.v(i, d);
    e.kinetic_translational += 0.5 * s.mass * v2;
    const Quat<double> q{h.q(i, 0), h.q(i, 1), h.q(i, 2), h.q(i, 3)};
    const Vec3<double> wb = rotate_inv(q, Vec3<double>{h.omega(i, 0), h.omega(i, 1), h.omega(i, 2)});
    e.kinetic_rotational += 0.5 * (s.inertia[0] * wb.x * wb.x + s.inertia[1] * wb.y * wb.y + s.inertia[2] * wb.z * wb.z);
    const Vec3<double> L = rotate(q, Vec3<double>{s.inertia[0] * wb.x, s.inertia[1] * wb.y, s.inertia[2] * wb.z});
    const Vec3<double> x{h.x(i, 0), h.x(i, 1), h.x(i, 2)};
    const Vec3<double> p{s.mass * h.v(i, 0), s.mass * h.v(i, 1), s.mass * h.v(i, 2)};
    const Vec3<double> lx = cross(x, p) + L;
    for (int d = 0; d < 3; ++d) {
      e.potential_gravity -= s.mass * gravity[d] * x[d];
      e.momentum[d] += p[d];
      e.angular_momentum[d] += lx[d];
    }
  }
  return e;
}

template <class Real, class Exec, bool HasSQ>
EnergyReport Simulation<Real, Exec, HasSQ>::energy() const {
  return energy_of(host_particles(), tables_, scene_.simulation.gravity);
}

template <class Real, class Exec, bool HasSQ>
HostParticles Simulation<Real, Exec, HasSQ>::host_particles() const {
  if (distributed()) return gather_particles();
  return host_rows(p_.size);
}

// The first n rows of the store on the host.
template <class Real, class Exec, bool HasSQ>
HostParticles Simulation<Real, Exec, HasSQ>::host_rows(std::size_t n) const {
  HostParticles h;
  h.allocate(n);
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
  auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
  auto q = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.q);
  auto s = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
  auto id = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) { h.x(i, d) = double(x(i, d)); h.v(i, d) = double(v(i, d)); h.omega(i, d) = double(w(i, d)); }
    for (int d = 0; d < 4; ++d) h.q(i, d) = double(q(i, d));
    h.species(i) = s(i);
    h.id(i) = id(i);
  }
  return h;
}

}  // namespace tumbler
