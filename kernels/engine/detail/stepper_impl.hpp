// Implementation of kernels/engine/stepper.hpp (included from it).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <type_traits>
#include <utility>

namespace tumbler {

namespace detail {
template <class Real>
inline Vec3<Real> to_vec(const Vec3d& a) { return {Real(a[0]), Real(a[1]), Real(a[2])}; }

}  // namespace detail
}  // namespace tumbler


namespace tumbler {

template <class Real, class Exec, bool HasSQ>
Simulation<Real, Exec, HasSQ>::Simulation(const Scene& scene) : scene_(scene) {
  tables_ = build_model_tables(scene_);
  dt_ = Real(scene_.simulation.dt);
  gravity_ = detail::to_vec<Real>(scene_.simulation.gravity);
  rng_.state = scene_.simulation.seed;

  const std::size_t ns = tables_.species.size();
  species_ = Kokkos::View<SpeciesParams<Real>*, mem>("species", ns);
  auto hs = Kokkos::create_mirror_view(species_);
  double rmin = 1e300;  // smallest bounding radius
  for (std::size_t k = 0; k < ns; ++k) {
    const auto& s = tables_.species[k];
    SpeciesParams<Real> r;
    r.shape = s.shape; r.material = s.material; r.radius = Real(s.radius);
    r.a = Real(s.a); r.b = Real(s.b); r.c = Real(s.c); r.n1 = Real(s.n1); r.n2 = Real(s.n2);
    r.mass = Real(s.mass); r.inv_mass = Real(s.inv_mass);
    for (int d = 0; d < 3; ++d) { r.inertia[d] = Real(s.inertia[d]); r.inv_inertia[d] = Real(s.inv_inertia[d]); }
    r.turn_reach = r.radius * inertia_spread(r);
    hs(k) = r;
    max_bounding_radius_ = std::max<Real>(max_bounding_radius_, r.radius);
    rmin = std::min(rmin, s.radius);
    if (!HasSQ && s.shape == kSuperquadric)
      throw Error(scene_.source_path, "species '" + tables_.species_names[k] + "' is a superquadric but the engine was built for spheres only");
  }
  Kokkos::deep_copy(species_, hs);
  const std::size_t nm = tables_.pairs.size();
  pairs_ = Kokkos::View<PairParams<Real>**, mem>("pairs", nm, nm);
  auto hp = Kokkos::create_mirror_view(pairs_);
  for (std::size_t a = 0; a < nm; ++a)
    for (std::size_t b = 0; b < nm; ++b) {
      const auto& q = tables_.pairs[a][b];
      hp(a, b) = PairParams<Real>{Real(q.youngs_star), Real(q.shear_star), Real(q.beta), Real(q.friction), Real(q.rolling_friction)};
    }
  Kokkos::deep_copy(pairs_, hp);

  skin_ = scene_.numerics.skin >= 0 ? Real(scene_.numerics.skin) : Real(0.2 * rmin);
  cell_size_ = Real(2) * max_bounding_radius_ + skin_;

  // Walls: drum mantle and end plates first (history slots 0..2), then planes.
  nplanes_ = int(scene_.planes.size());
  planes_ = Kokkos::View<PlaneWall<Position>*, mem>("planes", std::max(1, nplanes_));
  auto hpl = Kokkos::create_mirror_view(planes_);
  for (int k = 0; k < nplanes_; ++k) {
    const auto& ps = scene_.planes[k];
    PlaneWall<Position> w;
    w.point = detail::to_vec<Position>(ps.point);
    w.normal = normalized(detail::to_vec<Position>(ps.normal));
    w.finite = ps.finite;
    if (ps.finite) {
      w.u = normalized(detail::to_vec<Position>(ps.u_axis) - dot(detail::to_vec<Position>(ps.u_axis), w.normal) * w.normal);
      w.v = cross(w.normal, w.u);
      w.half_u = ps.half_length_u; w.half_v = ps.half_length_v;
    }
    w.material = scene_.material_index(ps.material);
    if (w.material < 0) throw Error(scene_.source_path, "plane '" + ps.name + "' uses unknown material '" + ps.material + "'");
    hpl(k) = w;
  }
  Kokkos::deep_copy(planes_, hpl);
  has_drum_ = scene_.drum.enabled;
  if (has_drum_) {
    const auto& d = scene_.drum;
    drum_.center = detail::to_vec<Position>(d.center);
    drum_.axis = normalized(detail::to_vec<Position>(d.axis));
    drum_.radius = d.radius;
    drum_.half_length = 0.5 * d.length;
    drum_.end_plates = d.end_plates;
    drum_.mantle_material = scene_.material_index(d.mantle_material);
    drum_.end_material = scene_.material_index(d.end_material);
    if (drum_.mantle_material < 0 || drum_.end_material < 0)
      throw Error(scene_.source_path, "drum uses an unknown material ('" + d.mantle_material + "', '" + d.end_material + "')");
  }
  // Mesh walls (slots after the planes).
  nmeshes_ = int(scene_.meshes.size());
  if (nmeshes_ > 0) meshes_ = build_mesh_walls<mem>(scene_, double(max_bounding_radius_ + skin_));
  nwalls_ = (has_drum_ ? 3 : 0) + nplanes_ + nmeshes_;
  sq_options_.max_iterations = scene_.numerics.newton_max_iterations;
  // Float cannot resolve tolerances below ~1e-5 of the size (docs/superquadric_contact.md).
  sq_options_.tolerance = Real(sizeof(Real) == 8 ? scene_.numerics.newton_tolerance : std::max(scene_.numerics.newton_tolerance, 2e-5));
  if (scene_.numerics.curvature == CurvatureRule::Gaussian)
    throw Error(scene_.source_path + " [numerics].curvature", "the 'gaussian' rule is not available in this version",
                "\"mean\" (default) or \"bounding\"");
  for (std::size_t k = 0; k < ns; ++k) {
    const auto& sp = tables_.species[k];
    const double nmax = std::max(sp.n1, sp.n2);
    if (sp.shape == kSuperquadric && sizeof(Real) == 4 && nmax > 8)
      throw Error(scene_.source_path + " species '" + tables_.species_names[k] + "'",
                  "blockiness " + std::to_string(nmax) + " in float precision: the contact solver is not reliable beyond 8 in float",
                  "blockiness <= 8 with precision = \"float\", or precision = \"double\" (tested to 10)");
  }
  acc_.mode = scene_.numerics.accumulation;
  set_accumulation(acc_.mode);
  {
    const auto& nm = scene_.numerics;
    const int vl = nm.vector_length;
    if (nm.team_size < 0)
      throw Error(scene_.source_path + " [numerics].team_size", "team size " + std::to_string(nm.team_size) + " is negative",
                  "0 (the backend's default) or a number of rows per team");
    if (vl < 0 || vl > 32 || (vl & (vl - 1)) != 0)
      throw Error(scene_.source_path + " [numerics].vector_length", "vector length " + std::to_string(vl) + " is not a power of 2 up to 32",
                  "0 (the backend's default), 1, 2, 4, 8, 16 or 32");
    // Host backends run a team of one row (their vector loops are the compiler's); a GPU block
    // holds at most 1024 threads.
    if (!exec_is_device<Exec>() && nm.team_size > 1)
      throw Error(scene_.source_path + " [numerics].team_size", "team size " + std::to_string(nm.team_size) + " on a host backend",
                  "0 or 1: the Serial and OpenMP backends run teams of one row");
    const int threads = std::max(nm.team_size, 1) * std::max(vl, 1);
    if (exec_is_device<Exec>() && threads > 1024)
      throw Error(scene_.source_path + " [numerics]", "team size x vector length = " + std::to_string(threads) + " threads",
                  "at most 1024 threads a team");
    acc_.policy = nm.pair_policy;
    acc_.team_size = nm.team_size;
    acc_.vector_length = vl;
  }
  for (int t = 0; t < kTypes; ++t) pair_stats_[t] = Kokkos::View<ContactStats<Real>, mem>("pair_stats");
  kick_stats_ = Kokkos::View<detail::KickStats<Real>, mem>("kick_stats");

  // Insertion plan.
  std::vector<double> masses;
  for (const auto& s : tables_.species) masses.push_back(s.mass);
  to_insert_ = species_counts(scene_, masses);
  inserted_per_species_.assign(ns, 0);
  total_to_insert_ = 0;
  for (auto c : to_insert_) total_to_insert_ += c;
  report_.to_insert = total_to_insert_;
  ensure_capacity(std::size_t(std::max<std::int64_t>(total_to_insert_, 16)));
  update_drum(0.0);
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::set_accumulation(Accumulation a) {
  if (a == Accumulation::Auto) {
    // Measured defaults (docs/performance.md): plain half list on Serial; on OpenMP the half list
    // with per-thread ScatterView copies for spheres (18k drum, 2 threads: 5.4e6 particle-steps/s
    // against 4.9e6 with atomics and 3.8e6 with the full list, which evaluates every pair twice;
    // "full" remains the choice for bitwise-reproducible OpenMP runs), a half list with atomics
    // for superquadrics; atomics on GPUs.
    a = exec_is_device<Exec>() || exec_is_serial<Exec>() || HasSQ ? Accumulation::HalfAtomic : Accumulation::HalfScatter;
  }
  if (a != acc_.mode) force_rebuild_ = true;
  acc_.mode = a;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::ensure_capacity(std::size_t n) {
  if (n <= p_.capacity && x_build_.extent(0) >= p_.capacity) return;
  p_.reserve(n);
  // New Views, contents copied (resizing a default-constructed View is not portable across
  // Kokkos View implementations).
  const std::size_t old = x_build_.extent(0);
  typename ParticleStore<Real, Exec>::PositionView xb("x_build", p_.capacity);
  if (old > 0) Kokkos::deep_copy(Kokkos::subview(xb, std::make_pair(std::size_t(0), old), Kokkos::ALL()), x_build_);
  x_build_ = xb;
  const std::size_t wcols = std::size_t(std::max(1, 3 * nwalls_));
  Kokkos::View<Real**, mem> wh("wall_history", p_.capacity, wcols);
  if (wall_hist_.extent(0) > 0)
    Kokkos::deep_copy(Kokkos::subview(wh, std::make_pair(std::size_t(0), wall_hist_.extent(0)), Kokkos::ALL()), wall_hist_);
  wall_hist_ = wh;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::update_drum(double t) {
  drum_omega_now_ = (has_drum_ && t >= scene_.drum.start_time) ? scene_.drum.angular_velocity : 0.0;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::append_particles(const std::vector<PlacedParticle>& placed,
                                                      const std::vector<Vec3<double>>& vel) {
  const std::size_t n0 = p_.size, n1 = n0 + placed.size();
  ensure_capacity(n1);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
  auto hq = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.q);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.f);
  auto ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.torque);
  auto hwh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall_hist_);
  for (std::size_t k = 0; k < placed.size(); ++k) {
    const std::size_t i = n0 + k;
    for (int d = 0; d < 3; ++d) {
      hx(i, d) = placed[k].x[d]; hv(i, d) = Real(vel[k][d]); hw(i, d) = 0; hf(i, d) = 0; ht(i, d) = 0;
    }
    hq(i, 0) = 1; hq(i, 1) = 0; hq(i, 2) = 0; hq(i, 3) = 0;
    hs(i) = placed[k].species;
    hid(i) = next_id_++;
    for (std::size_t c = 0; c < hwh.extent(1); ++c) hwh(i, c) = 0;
    // Gravity acts from the first half-step on.
    const auto& sp = tables_.species[placed[k].species];
    for (int d = 0; d < 3; ++d) hf(i, d) = Real(sp.mass * scene_.simulation.gravity[d]);
  }
  Kokkos::deep_copy(p_.x, hx); Kokkos::deep_copy(p_.v, hv); Kokkos::deep_copy(p_.omega, hw);
  Kokkos::deep_copy(p_.q, hq); Kokkos::deep_copy(p_.species, hs); Kokkos::deep_copy(p_.id, hid);
  Kokkos::deep_copy(p_.f, hf); Kokkos::deep_copy(p_.torque, ht); Kokkos::deep_copy(wall_hist_, hwh);
  p_.size = n1;
  force_rebuild_ = true;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::add_particle(int species, const Vec3<double>& x, const Vec3<double>& v,
                                                  const Vec3<double>& omega, const Quat<double>& q) {
  if (species < 0 || species >= int(tables_.species.size())) throw Error("add_particle", "species index out of range");
  append_particles({PlacedParticle{{x.x, x.y, x.z}, species}}, {v});
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.omega);
  auto hq = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.q);
  const std::size_t i = p_.size - 1;
  hw(i, 0) = Real(omega.x); hw(i, 1) = Real(omega.y); hw(i, 2) = Real(omega.z);
  const Quat<double> qn = normalized(q);
  hq(i, 0) = Real(qn.w); hq(i, 1) = Real(qn.x); hq(i, 2) = Real(qn.y); hq(i, 3) = Real(qn.z);
  Kokkos::deep_copy(p_.omega, hw);
  Kokkos::deep_copy(p_.q, hq);
  inserted_per_species_[species] += 1;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::insert_batch() {
  if (inserted_ >= total_to_insert_) return;
  const std::int64_t remaining = total_to_insert_ - inserted_;
  const std::int64_t batch = scene_.insertion.batch_size > 0 ? std::min(scene_.insertion.batch_size, remaining) : remaining;
  // Draw the batch's species from what is left, without replacement, so every batch is a mix.
  std::vector<std::int64_t> left(to_insert_.size());
  for (std::size_t k = 0; k < left.size(); ++k) left[k] = to_insert_[k] - inserted_per_species_[k];
  std::vector<int> todo;
  todo.reserve(std::size_t(batch));
  std::int64_t pool = remaining;
  for (std::int64_t m = 0; m < batch; ++m) {
    std::int64_t pick = std::int64_t(rng_.uniform() * double(pool));
    std::size_t k = 0;
    while (pick >= left[k]) { pick -= left[k]; ++k; }
    todo.push_back(int(k));
    left[k] -= 1;
    pool -= 1;
  }
  std::vector<std::array<double, 4>> existing;
  if (p_.size > 0) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
    auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.species);
    existing.reserve(p_.size);
    for (std::size_t i = 0; i < p_.size; ++i)
      existing.push_back({double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2)), tables_.species[hs(i)].radius});
  }
  std::vector<double> radii;
  for (const auto& s : tables_.species) radii.push_back(s.radius);
  // Batched insertion places what fits; the rest stays in the count still to insert and comes
  // with the next batches (every_steps later). A single batch (batch_size = 0) must fit at once.
  const bool partial = scene_.insertion.batch_size > 0;
  const auto placed = place_particles(scene_.insertion, todo, radii, existing, rng_, scene_.source_path + " [insertion]", partial);
  if (placed.size() < todo.size()) report_.short_batches += 1;
  std::vector<Vec3<double>> vel(placed.size(), Vec3<double>{scene_.insertion.velocity[0], scene_.insertion.velocity[1], scene_.insertion.velocity[2]});
  const std::size_t first = p_.size;
  append_particles(placed, vel);
  if (HasSQ) {
    // Superquadrics start with uniformly random orientations (Shoemake's method).
    auto hq = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.q);
    for (std::size_t k = 0; k < placed.size(); ++k) {
      if (tables_.species[placed[k].species].shape != kSuperquadric) continue;
      const double u1 = rng_.uniform(), u2 = 2 * M_PI * rng_.uniform(), u3 = 2 * M_PI * rng_.uniform();
      const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
      hq(first + k, 0) = Real(a * std::sin(u2)); hq(first + k, 1) = Real(a * std::cos(u2));
      hq(first + k, 2) = Real(b * std::sin(u3)); hq(first + k, 3) = Real(b * std::cos(u3));
    }
    Kokkos::deep_copy(p_.q, hq);
  }
  for (const auto& pp : placed) inserted_per_species_[pp.species] += 1;
  inserted_ += std::int64_t(placed.size());
  report_.inserted = inserted_;
  report_.to_insert = total_to_insert_;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::setup() {
  insert_batch();
  rebuild();
  compute_forces(false);
}

// Velocity Verlet's opening half-kick and drift, shared by initial_integrate() and the rebuild
// test that predicts it, so both give the same numbers.
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Real> half_kicked(const Vec3<Real>& v, const Vec3<Real>& f, Real inv_mass, Real half) {
  return v + (half * inv_mass) * f;
}
// The drift in double (Position) at either precision: x + dt v with a float x would move a particle
// by whole float ulps (not at all while |v| dt < ulp(|x|) / 2).
template <class Real>
KOKKOS_INLINE_FUNCTION Vec3<Position> drift_position(const Vec3<Position>& x, const Vec3<Real>& v, const Vec3<Real>& f, Real inv_mass,
                                                     Real dt, Real half) {
  return x + Vec3<Position>(dt * half_kicked(v, f, inv_mass, half));
}

struct BoundingRadius {};

template <class Real, class Exec>
struct RadiusOf {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  KOKKOS_INLINE_FUNCTION Real operator()(int i) const { return sp(species(i)).radius; }
};

// Which typed list a pair goes to: 0 sphere–sphere, 1 sphere–superquadric, 2 superquadric–superquadric.
template <class Real, class Exec>
struct PairTypeOf {
  Kokkos::View<const int*, typename Exec::memory_space> species;
  Kokkos::View<const SpeciesParams<Real>*, typename Exec::memory_space> sp;
  KOKKOS_INLINE_FUNCTION int operator()(int i, int j) const { return sp(species(i)).shape + sp(species(j)).shape; }
};

namespace detail {
// View of at least n rows (the contents are not kept).
template <class V>
void ensure_rows(V& v, std::size_t n, const char* label) {
  if (v.extent(0) < n) v = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), n);
}
template <class V>
void ensure_rows(V& v, std::size_t n, std::size_t cols, const char* label) {
  if (v.extent(0) < n || v.extent(1) != cols) v = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), n, cols);
}
// v's first n rows in the order perm (v(i) = old v(perm(i))), through scratch, which is swapped in.
// A function, not a lambda: nvcc takes no device lambda inside a generic lambda.
template <class Exec, class V, class Perm>
void permute_rows3(V& v, V& scratch, const Perm& perm, int n) {
  auto tmp = scratch;
  auto src = v;
  Kokkos::parallel_for("tumbler::permute3", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    const int s = perm(i);
    tmp(i, 0) = src(s, 0); tmp(i, 1) = src(s, 1); tmp(i, 2) = src(s, 2);
  });
  std::swap(v, scratch);
}
}  // namespace detail

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::permute_particles(int n) {
  // Reorder particles by cell for memory locality; ids travel with them. Force and torque are not
  // moved: initial_integrate() has cleared them and compute_forces() sums them anew.
  auto perm = grid_.sorted;
  detail::ensure_rows(scratch3_, p_.capacity, "perm3");
  // Positions are double at either precision: a float run keeps a scratch of their own.
  if constexpr (std::is_same_v<PositionView, Vec3View>) {
    detail::permute_rows3<Exec>(p_.x, scratch3_, perm, n);
  } else {
    detail::ensure_rows(scratch_x_, p_.capacity, "permx");
    detail::permute_rows3<Exec>(p_.x, scratch_x_, perm, n);
  }
  detail::permute_rows3<Exec>(p_.v, scratch3_, perm, n);
  detail::permute_rows3<Exec>(p_.omega, scratch3_, perm, n);
  detail::ensure_rows(scratch4_, p_.capacity, "perm4");
  detail::ensure_rows(scratch_species_, p_.capacity, "perms");
  detail::ensure_rows(scratch_id_, p_.capacity, "permi");
  const std::size_t wc = wall_hist_.extent(1);
  detail::ensure_rows(scratch_wall_, p_.capacity, wc, "permw");
  {
    auto tq = scratch4_; auto sq = p_.q;
    auto ts = scratch_species_; auto ss = p_.species;
    auto ti = scratch_id_; auto si = p_.id;
    auto tw = scratch_wall_; auto sw = wall_hist_;
    const int nwc = int(wc);
    Kokkos::parallel_for("tumbler::permute_misc", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      const int s = perm(i);
      for (int d = 0; d < 4; ++d) tq(i, d) = sq(s, d);
      ts(i) = ss(s); ti(i) = si(s);
      for (int c = 0; c < nwc; ++c) tw(i, c) = sw(s, c);
    });
  }
  std::swap(p_.q, scratch4_);
  std::swap(p_.species, scratch_species_);
  std::swap(p_.id, scratch_id_);  // scratch_id_ now holds the ids in the previous order
  std::swap(wall_hist_, scratch_wall_);
  // The grid of the permuted particles: the same cells, particle k now in cell cell_of(perm(k)),
  // and each cell's particles are consecutive (no second binning).
  auto cell_of = grid_.cell_of;
  auto sorted = grid_.sorted;
  auto cell_new = grid_.scratch;
  Kokkos::parallel_for("tumbler::permute_cells", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int k) { cell_new(k) = cell_of(sorted(k)); });
  Kokkos::parallel_for("tumbler::identity_order", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int k) { sorted(k) = k; });
  std::swap(grid_.cell_of, grid_.scratch);
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::rebuild() {
  const int n = int(p_.size);
  // Periodic directions: map positions back into the box.
  if (domain_.any_periodic()) {
    auto x = p_.x;
    const Domain<Position> dom = domain_cast<Position>(domain_);
    Kokkos::parallel_for("tumbler::wrap", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      store3(x, i, dom.wrap(load3<Position>(x, i)));
    });
  }
  bin_particles(p_.x, n, cell_size_, domain_, grid_);
  // Ids in the order of the previous build (the state's rows are indexed by it).
  typename ParticleStore<Real, Exec>::IdView old_ids = p_.id;
  if (scene_.numerics.sort_particles && n > 1) {
    permute_particles(n);
    old_ids = scratch_id_;
  }
  index_rows_by_id<Exec>(old_ids, prev_n_, next_id_, row_of_id_);
  for (int t = 0; t < kTypes; ++t) std::swap(lists_[t], lists_prev_[t]);
  const RadiusOf<Real, Exec> radius_of{p_.species, species_};
  const bool half = !acc_.wants_full_list();
  if constexpr (HasSQ) {
    build_typed_neighbor_lists<3>(p_.x, p_.id, n, radius_of, PairTypeOf<Real, Exec>{p_.species, species_}, skin_, domain_, grid_, half, lists_);
  } else {
    build_neighbor_list(p_.x, p_.id, n, radius_of, skin_, domain_, grid_, half, lists_[0]);
  }
  // Carry each list's state; count the touching pairs before and after (springs nonzero).
  std::int64_t before = 0, after = 0;
  const int nspring = HasSQ ? 2 : 1;
  for (int t = 0; t < nspring; ++t) {
    std::swap(spring_[t], spring_prev_[t]);
    before += count_live_entries(lists_prev_[t].pairs, spring_prev_[t], 3);
    match_entries(lists_prev_[t], old_ids, row_of_id_, lists_[t], p_.id, match_);
    after += carry_entry_state(match_, lists_[t].pairs, spring_prev_[t], spring_[t], 3);
  }
  if constexpr (HasSQ) {
    std::swap(gap_, gap_prev_);
    std::swap(pool_, pool_prev_);
    int prev_used = 0;
    if (pool_prev_.used.data() != nullptr) Kokkos::deep_copy(prev_used, pool_prev_.used);
    before += count_live_slots(lists_prev_[2].pairs, pool_prev_, 3);
    match_entries(lists_prev_[2], old_ids, row_of_id_, lists_[2], p_.id, match_);
    carry_entry_state(match_, lists_[2].pairs, gap_prev_, gap_, 1);
    int touching = 0;
    const int room = lists_[2].pairs / 8 + 64 + pool_boost_;
    const int carried = carry_pool(match_, lists_[2].pairs, pool_prev_, prev_used, pool_, room, 3, touching);
    (void)carried;
    after += touching;
  }
  report_.history_carried += after;
  report_.history_lost += before - after;
  prev_n_ = n;
  Kokkos::deep_copy(Exec(), Kokkos::subview(x_build_, std::make_pair(0, n), Kokkos::ALL()),
                    Kokkos::subview(p_.x, std::make_pair(0, n), Kokkos::ALL()));
  force_rebuild_ = false;
  report_.rebuilds += 1;
  report_.neighbor_pairs = 0;
  for (int t = 0; t < kTypes; ++t) {
    report_.pairs_by_type[t] = lists_[t].pairs;
    report_.neighbor_pairs += lists_[t].pairs;
  }
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::compute_forces(bool kick) {
  const int n = int(p_.size);
  if (!forces_zeroed_) {
    Kokkos::deep_copy(Exec(), p_.f, Real(0));
    Kokkos::deep_copy(Exec(), p_.torque, Real(0));
  }
  forces_zeroed_ = false;
  acc_.ncopies = 0;
  const SphereContact<Real, Exec> sc{p_.x, p_.v, p_.omega, p_.species, species_, pairs_, domain_cast<Position>(domain_), dt_};
  acc_.rows(lists_[0], SpherePairEval<Real, Exec>{sc, spring_[0].values}, p_.f, p_.torque, pair_stats_[0]);
  if constexpr (HasSQ) {
    const bool bounding = scene_.numerics.curvature == CurvatureRule::Bounding;
    acc_.pairs(lists_[1], SphereSqPairEval<Real, Exec>{sc, p_.q, spring_[1].values, sq_options_, bounding}, p_.f, p_.torque,
               pair_stats_[1]);
    acc_.pairs(lists_[2],
               SqSqPairEval<Real, Exec>{sc, p_.q, gap_.values, pool_.slot, pool_.values, pool_.used, pool_.capacity, sq_options_,
                                        bounding, scene_.numerics.separation_cache},
               p_.f, p_.torque, pair_stats_[2]);
  }

  // Per particle: gravity, walls, then (kick) the closing half-step of velocity Verlet, and the
  // displacement the next drift will reach (the rebuild test).
  auto x = p_.x; auto v = p_.v; auto w = p_.omega; auto f = p_.f; auto t = p_.torque; auto q = p_.q; auto xb = x_build_;
  auto species = p_.species; auto sp = species_; auto pp = pairs_; auto planes = planes_; auto wh = wall_hist_;
  const DrumWall<Position> drum = drum_;
  const Domain<Position> dom = domain_cast<Position>(domain_);
  const bool has_drum = has_drum_;
  const int nplanes = nplanes_;
  const int nmeshes = nmeshes_, mesh_slot0 = (has_drum_ ? 3 : 0) + nplanes_;
  auto mwalls = meshes_.walls; auto mtris = meshes_.triangles; auto mposes = meshes_.poses;
  auto mcell_off = meshes_.cell_offsets; auto mcell_tris = meshes_.cell_triangles;
  const MeshVertexEdges<double, mem> medges = meshes_.vertex_edges;
  const double now = time_;
  // Each mesh's pose (a cosine and a sine for a rotating one) once per step, not per particle.
  if (nmeshes > 0)
    Kokkos::parallel_for(
        "tumbler::mesh_poses", Kokkos::RangePolicy<Exec>(0, nmeshes),
        KOKKOS_LAMBDA(int m) { mposes(m) = mesh_pose(mwalls(m), now); });
  const Real omega_d = Real(drum_omega_now_);
  const Vec3<Real> g = gravity_;
  const Real dt = dt_, half = Real(0.5) * dt_;
  const bool bounding = scene_.numerics.curvature == CurvatureRule::Bounding;
  // Per-thread copies of the partners' shares (OpenMP half list): added in and cleared here.
  auto copies = acc_.copies;
  const int ncopies = acc_.ncopies;
  Kokkos::parallel_reduce(
      "tumbler::walls_and_kick", Kokkos::RangePolicy<Exec>(0, n),
      KOKKOS_LAMBDA(int i, detail::KickStats<Real>& st) {
        const SpeciesParams<Real>& s = sp(species(i));
        // Wall contacts are computed with the particle at the origin (walls.hpp, "seen from").
        const Vec3<Position> xp = load3<Position>(x, i);
        const Vec3<Real> xi{}, vi = load3<Real>(v, i), wi = load3<Real>(w, i);
        Vec3<Real> fi = load3<Real>(f, i) + s.mass * g;
        Vec3<Real> ti = load3<Real>(t, i);
        for (int c = 0; c < ncopies; ++c) {
          for (int d = 0; d < 3; ++d) { fi[d] += copies(c, i, d); ti[d] += copies(c, i, 3 + d); }
          for (int d = 0; d < 6; ++d) copies(c, i, d) = Real(0);
        }
        const bool sq = HasSQ && s.shape == kSuperquadric;
        const bool bounding_rule = bounding;  // captured here, outside if constexpr (nvcc)
        const Quat<Real> qi = sq ? load4<Real>(q, i) : Quat<Real>{};
        Real r_eff = s.radius;
        // One wall contact with spring h (updated in place).
        auto add_wall_force = [&](const WallTouch<Real>& touch, int material, const Vec3<Real>& wall_v, const Vec3<Real>& wall_w,
                                  Vec3<Real>& h) {
          const PairForce<Real> r = wall_force(touch, xi, vi, wi, wall_v, wall_w, r_eff, s.mass, pp(s.material, material), h, dt, min_inertia(s));
          if (r.touching) { fi += r.force_i; ti += r.torque_i; st.wall(touch.overlap / tmin(tmin(s.a, s.b), s.c), i); }
        };
        auto apply = [&](const WallTouch<Real>& touch, int slot, int material, const Vec3<Real>& wall_v, const Vec3<Real>& wall_w) {
          if (!(touch.overlap > Real(0))) {
            // Not touching this wall: clear its spring once, and leave it alone after that.
            if (wh(i, 3 * slot) != Real(0) || wh(i, 3 * slot + 1) != Real(0) || wh(i, 3 * slot + 2) != Real(0))
              wh(i, 3 * slot) = wh(i, 3 * slot + 1) = wh(i, 3 * slot + 2) = Real(0);
            return;
          }
          Vec3<Real> h{wh(i, 3 * slot), wh(i, 3 * slot + 1), wh(i, 3 * slot + 2)};
          add_wall_force(touch, material, wall_v, wall_w, h);
          wh(i, 3 * slot) = h.x; wh(i, 3 * slot + 1) = h.y; wh(i, 3 * slot + 2) = h.z;
        };
        auto plane_touch = [&](const PlaneWall<Real>& pw) {
          if constexpr (HasSQ) { if (sq) return superquadric_plane_touch(s, xi, qi, pw, r_eff, bounding_rule); }
          return sphere_plane(xi, s.radius, pw);
        };
        if (has_drum) {
          // nvcc: an extended lambda must not first-capture a variable (drum) inside if constexpr.
          const DrumWall<Real> dr = drum_seen_from<Real>(drum, xp);
          WallTouch<Real> m;
          if (!sq) m = touch_seen_from<Real>(sphere_mantle(xp, Position(s.radius), drum), xp);
          if constexpr (HasSQ) {
            if (sq) {
              // The centre's distance beyond the mantle radius, in double (superquadric_drum_contact).
              const Vec3<Position> rel = xp - drum.center;
              const Real excess = Real(norm(rel - dot(rel, drum.axis) * drum.axis) - drum.radius);
              m = superquadric_mantle_touch(s, xi, qi, dr, r_eff, bounding_rule, &excess);
            }
          }
          const Vec3<Real> drum_w = omega_d * dr.axis;
          apply(m, 0, dr.mantle_material, m.overlap > Real(0) ? drum_velocity(dr, omega_d, m.point) : Vec3<Real>{}, drum_w);
          if (dr.end_plates) {
            for (int e = 0; e < 2; ++e) {
              const WallTouch<Real> pt = plane_touch(end_plate_seen_from<Real>(drum, e, xp));
              apply(pt, 1 + e, dr.end_material, pt.overlap > Real(0) ? drum_velocity(dr, omega_d, pt.point) : Vec3<Real>{}, drum_w);
            }
          }
        }
        for (int k = 0; k < nplanes; ++k) {
          const WallTouch<Real> pt = plane_touch(plane_seen_from<Real>(planes(k), xp));
          apply(pt, (has_drum ? 3 : 0) + k, planes(k).material, Vec3<Real>{}, Vec3<Real>{});
        }
        // Mesh walls (kernels/geometry/mesh_wall.hpp): the particle in the mesh's body frame, the triangles
        // of its cell, each contact turned back to the world frame relative to the particle. One
        // spring per mesh: the deepest contact carries it (so it follows the particle from
        // triangle to triangle); a second contact with the same mesh (a concave corner) is
        // evaluated without history. Superquadrics: faces as planes (mesh_face_holds), convex
        // edges and vertices by the support function (kernels/geometry/mesh_superquadric.hpp).
        for (int m = 0; m < nmeshes; ++m) {
          const MeshWall mw = mwalls(m);
          const MeshPose pose = mposes(m);
          const Vec3<Position> xbody = mesh_to_body(mw, pose, xp);
          const int cell = mw.cell_of(xbody);
          const Vec3<Real> mesh_w(pose.omega);
          WallTouch<Real> best;
          Vec3<Real> best_v;
          Real best_reff = s.radius;
          if (cell >= 0) {
            for (int c = mcell_off(cell); c < mcell_off(cell + 1); ++c) {
              const MeshTriangle<Position>& tri = mtris(mcell_tris(c));
              WallTouch<Real> tw;
              Real tw_reff = s.radius;
              if (!sq) {
                const MeshContact<Position> mc = mesh_triangle_contact(tri, medges, xbody, Position(s.radius));
                if (!(mc.overlap > Position(0))) continue;
                tw.overlap = Real(mc.overlap);
                tw.normal = Vec3<Real>(mesh_direction_to_world(mw, pose, mc.normal));
                tw.point = Vec3<Real>(mesh_direction_to_world(mw, pose, mc.point - xbody));
              }
              if constexpr (HasSQ) {
                if (sq) {
                  // Face contacts only: the triangle's plane seen from the particle, accepted when
                  // the contact point lies in the triangle's face region (docs/scenes.md).
                  const Position height = dot(xbody - tri.v[0], tri.normal);
                  if (!(height < Position(s.radius) && height > -Position(s.radius))) continue;
                  PlaneWall<Real> pw;
                  pw.normal = Vec3<Real>(mesh_direction_to_world(mw, pose, tri.normal));
                  pw.point = Vec3<Real>(mesh_direction_to_world(mw, pose, (-height) * tri.normal));
                  tw = superquadric_plane_touch(s, xi, qi, pw, tw_reff, bounding_rule);
                  if (!(tw.overlap > Real(0))) continue;  // apart from the plane: from its edges too
                  if (!mesh_face_holds(tri, xbody + mesh_direction_to_body(mw, pose, Vec3<Position>(tw.point)))) {
                    // Beyond the face: a convex edge or vertex of this triangle, if it owns one there.
                    tw = superquadric_mesh_feature_touch<Real>(s, qi, tri, medges, mw, pose, xbody, tw_reff, bounding_rule);
                    if (!(tw.overlap > Real(0))) continue;
                  }
                }
              }
              Vec3<Real> vw(mesh_point_velocity(pose.velocity, pose.omega, mw.pivot, xp + Vec3<Position>(tw.point)));
              if (tw.overlap > best.overlap) {
                const WallTouch<Real> tt = best; best = tw; tw = tt;
                const Vec3<Real> tv = best_v; best_v = vw; vw = tv;
                const Real tr = best_reff; best_reff = tw_reff; tw_reff = tr;
              }
              if (tw.overlap > Real(0)) {
                Vec3<Real> fresh{};
                r_eff = tw_reff;
                add_wall_force(tw, mw.material, vw, mesh_w, fresh);
              }
            }
          }
          r_eff = best_reff;
          apply(best, mesh_slot0 + m, mw.material, best_v, mesh_w);
        }
        store3(f, i, fi);
        store3(t, i, ti);
        Vec3<Real> vn = vi;
        if (kick) {
          vn = vi + (half * s.inv_mass) * fi;
          // Spheres: isotropic inertia. Superquadrics: half-kick of the angular momentum.
          Vec3<Real> wn = wi + (half * s.inv_inertia[0]) * ti;
          if (sq) {
            const Vec3<Real> wb = rotate_inv(qi, wi);
            const Vec3<Real> L = rotate(qi, Vec3<Real>{s.inertia[0] * wb.x, s.inertia[1] * wb.y, s.inertia[2] * wb.z}) + half * ti;
            const Vec3<Real> lb = rotate_inv(qi, L);
            wn = rotate(qi, Vec3<Real>{s.inv_inertia[0] * lb.x, s.inv_inertia[1] * lb.y, s.inv_inertia[2] * lb.z});
          }
          store3(v, i, vn);
          store3(w, i, wn);
          const Real v2 = norm2(vn);
          if (v2 > st.speed2) { st.speed2 = v2; st.fastest = i; }
          if (!kmath::isfinite(vn.x + vn.y + vn.z + wn.x + wn.y + wn.z)) {
            st.nonfinite += 1;
            if (st.first_nonfinite < 0 || i < st.first_nonfinite) st.first_nonfinite = i;
          }
        }
        // The next initial_integrate() moves x by dt (v + dt/2 f / m): the same expression.
        const Real d2 = Real(norm2(dom.separation(drift_position(xp, vn, fi, s.inv_mass, dt, half), load3<Position>(xb, i))));
        if (d2 > st.disp2) st.disp2 = d2;
      },
      Kokkos::Sum<detail::KickStats<Real>, mem>(kick_stats_));
  read_step_stats();
}

// The step's one synchronisation: pair and particle statistics from the device.
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::read_step_stats() {
  ContactStats<Real> cs;
  for (int k = 0; k < kTypes; ++k) {
    ContactStats<Real> part;
    Kokkos::deep_copy(part, pair_stats_[k]);
    cs += part;
  }
  detail::KickStats<Real> ks;
  Kokkos::deep_copy(ks, kick_stats_);
  if (acc_.wants_full_list()) cs.contacts /= 2;  // each contact was seen from both sides
  newton_totals_[0] += cs.newton[0];
  newton_totals_[1] += cs.newton[1];
  newton_totals_[2] += cs.newton[2];
  newton_totals_[3] += cs.newton[3];
  if constexpr (HasSQ) {
    report_.newton_solves = newton_totals_[0];
    report_.newton_iterations = newton_totals_[1];
    report_.newton_fallbacks = fallbacks_before_ + newton_totals_[2];
    report_.newton_unconverged = newton_totals_[3];
    if (cs.pool_overflow > 0) {
      report_.pool_overflows += cs.pool_overflow;
      pool_boost_ += 2 * cs.pool_overflow + pool_boost_ / 2 + 64;
      force_rebuild_ = true;
    }
  }
  report_.contacts = cs.contacts;
  report_.wall_contacts = ks.wall_contacts;
  report_.nonfinite = ks.nonfinite;
  report_.max_overlap_ratio = double(cs.max_overlap_ratio);
  report_.max_wall_overlap_ratio = double(ks.wall_ratio);
  report_.max_speed = std::sqrt(double(ks.speed2));
  worst_pair_index_ = cs.worst_pair_first;
  worst_wall_index_ = ks.worst_wall;
  fastest_index_ = ks.fastest;
  nonfinite_index_ = ks.first_nonfinite;
  if (ks.disp2 > Real(0.25) * skin_ * skin_) force_rebuild_ = true;
}

// The rebuild test for the state as it is (after restore(), where no step has made it).
template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::predict_rebuild() {
  const int n = int(p_.size);
  auto x = p_.x; auto v = p_.v; auto f = p_.f; auto xb = x_build_;
  auto species = p_.species; auto sp = species_;
  const Domain<Position> dom = domain_cast<Position>(domain_);
  const Real dt = dt_, half = Real(0.5) * dt_;
  Real m2 = 0;
  Kokkos::parallel_reduce(
      "tumbler::predict_rebuild", Kokkos::RangePolicy<Exec>(0, n),
      KOKKOS_LAMBDA(int i, Real& m) {
        const Real inv_mass = sp(species(i)).inv_mass;
        const Real d2 = Real(norm2(dom.separation(drift_position(load3<Position>(x, i), load3<Real>(v, i), load3<Real>(f, i), inv_mass, dt, half),
                                                  load3<Position>(xb, i))));
        if (d2 > m) m = d2;
      },
      Kokkos::Max<Real>(m2));
  if (m2 > Real(0.25) * skin_ * skin_) force_rebuild_ = true;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::check_guard() {
  GuardReport& g = report_.guard;
  report_.peak_overlap_ratio = std::max(report_.peak_overlap_ratio, report_.max_overlap_ratio);
  report_.peak_wall_overlap_ratio = std::max(report_.peak_wall_overlap_ratio, report_.max_wall_overlap_ratio);
  if (!scene_.numerics.guard || g.trip != GuardTrip::None) return;
  // Host-side comparisons of what this step's reductions already brought back: no extra kernel
  // unless the guard trips.
  const double limit = scene_.numerics.guard_speed_factor * guard_reference_speed(scene_, time_);
  const double max_overlap = scene_.numerics.guard_max_overlap;
  GuardTrip trip = GuardTrip::None;
  int worst = -1;
  if (report_.nonfinite > 0) { trip = GuardTrip::NonFinite; worst = nonfinite_index_; }
  else if (limit > 0 && report_.max_speed > limit) { trip = GuardTrip::Speed; worst = fastest_index_; }
  else if (report_.max_overlap_ratio > max_overlap) { trip = GuardTrip::Overlap; worst = worst_pair_index_; }
  else if (report_.max_wall_overlap_ratio > max_overlap) { trip = GuardTrip::WallOverlap; worst = worst_wall_index_; }
  if (trip == GuardTrip::None) return;
  g.trip = trip;
  g.step = step_;
  g.time = time_;
  g.nonfinite = report_.nonfinite;
  g.max_speed = report_.max_speed;
  g.speed_limit = limit;
  g.overlap_ratio = report_.max_overlap_ratio;
  g.wall_overlap_ratio = report_.max_wall_overlap_ratio;
  // Offenders: the worst particle, then up to 7 more with a non-finite or too-large velocity.
  constexpr int kMore = 7;
  const int n = int(p_.size);
  Kokkos::View<int*, mem> found("tumbler::guard_offenders", kMore + 1);
  if (trip == GuardTrip::NonFinite || trip == GuardTrip::Speed) {
    auto v = p_.v; auto w = p_.omega;
    const Real lim2 = trip == GuardTrip::Speed ? Real(limit * limit) : Real(-1);
    Kokkos::parallel_for("tumbler::guard_offenders", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
      const Vec3<Real> vi = load3<Real>(v, i), wi = load3<Real>(w, i);
      const bool bad = !kmath::isfinite(vi.x + vi.y + vi.z + wi.x + wi.y + wi.z) || (lim2 > Real(0) && norm2(vi) > lim2);
      if (bad && i != worst) {
        const int k = Kokkos::atomic_fetch_add(&found(0), 1);
        if (k < kMore) found(1 + k) = i;
      }
    });
  }
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), found);
  auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.id);
  g.particle_ids.clear();
  if (worst >= 0 && worst < n) g.particle_ids.push_back(hid(worst));
  std::vector<std::int64_t> more;
  for (int k = 0; k < std::min(hf(0), kMore); ++k) more.push_back(hid(hf(1 + k)));
  std::sort(more.begin(), more.end());
  g.particle_ids.insert(g.particle_ids.end(), more.begin(), more.end());
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::initial_integrate() {
  const int n = int(p_.size);
  auto x = p_.x; auto v = p_.v; auto w = p_.omega; auto f = p_.f; auto t = p_.torque;
  auto species = p_.species; auto sp = species_; auto q = p_.q;
  const Real dt = dt_, half = Real(0.5) * dt_;
  // Uses this step's force and torque for the opening half-kick, then clears them for the next
  // force sum (no separate zeroing pass).
  Kokkos::parallel_for(
      "tumbler::initial_integrate", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
        const SpeciesParams<Real>& s = sp(species(i));
        const Vec3<Real> fi = load3<Real>(f, i);
        const Vec3<Real> vn = half_kicked(load3<Real>(v, i), fi, s.inv_mass, half);
        store3(v, i, vn);
        store3(x, i, load3<Position>(x, i) + Vec3<Position>(dt * vn));
        const Vec3<Real> ti = load3<Real>(t, i);
        if (HasSQ && s.shape == kSuperquadric) {
          // Half-kick of L, then the NO_SQUISH free-rotor step over dt (kernels/physics/rigid_rotation.hpp).
          Quat<Real> qi = load4<Real>(q, i);
          const Vec3<Real> wb = rotate_inv(qi, load3<Real>(w, i));
          const Vec3<Real> L = rotate(qi, Vec3<Real>{s.inertia[0] * wb.x, s.inertia[1] * wb.y, s.inertia[2] * wb.z}) + half * ti;
          Vec3<Real> lb = rotate_inv(qi, L);
          free_rotor_step(qi, lb, s.inv_inertia, dt);
          store4(q, i, qi);
          store3(w, i, rotate(qi, Vec3<Real>{s.inv_inertia[0] * lb.x, s.inv_inertia[1] * lb.y, s.inv_inertia[2] * lb.z}));
        } else {
          store3(w, i, load3<Real>(w, i) + (half * s.inv_inertia[0]) * ti);
        }
        store3(f, i, Vec3<Real>{});
        store3(t, i, Vec3<Real>{});
      });
  forces_zeroed_ = true;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::step() {
  if (scene_.insertion.every_steps > 0 && step_ > 0 && step_ % scene_.insertion.every_steps == 0 && !insertion_done())
    insert_batch();
  initial_integrate();
  time_ += double(dt_);
  drum_angle_ += drum_omega_now_ * double(dt_);
  update_drum(time_);
  // The rebuild test was made at the end of the previous step (or by insertion, restore, an
  // overflowing contact pool); code that moves particles by hand between steps calls force_rebuild().
  if (force_rebuild_) rebuild();
  compute_forces(true);
  ++step_;
  check_guard();
}

template <class Real, class Exec, bool HasSQ>
EnergyReport Simulation<Real, Exec, HasSQ>::energy() const {
  const HostParticles h = host_particles();
  EnergyReport e;
  for (std::size_t i = 0; i < h.n; ++i) {
    const auto& s = tables_.species[h.species(i)];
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
      e.potential_gravity -= s.mass * scene_.simulation.gravity[d] * x[d];
      e.momentum[d] += p[d];
      e.angular_momentum[d] += lx[d];
    }
  }
  return e;
}

template <class Real, class Exec, bool HasSQ>
HostParticles Simulation<Real, Exec, HasSQ>::host_particles() const {
  HostParticles h;
  const std::size_t n = p_.size;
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

template <class Real, class Exec, bool HasSQ>
RunState Simulation<Real, Exec, HasSQ>::state() const {
  RunState s;
  s.step = step_;
  s.time = time_;
  s.drum_angle = drum_angle_;
  s.next_id = next_id_;
  s.inserted = inserted_;
  s.inserted_per_species = inserted_per_species_;
  s.rng_state = rng_.state;
  s.newton_fallbacks = report_.newton_fallbacks;
  s.particles = host_particles();
  s.scene_text = scene_.source_text;
  s.precision = sizeof(Real) == 8 ? "double" : "float";
  const std::size_t n = p_.size;
  auto xb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x_build_);
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.f);
  auto t = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.torque);
  s.build_positions.resize(3 * n);
  s.forces.resize(3 * n);
  s.torques.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      s.build_positions[3 * i + d] = double(xb(i, d));
      s.forces[3 * i + d] = double(f(i, d));
      s.torques[3 * i + d] = double(t(i, d));
    }
  // Open contacts: pair state from the typed lists (kHistoryWidth values each: the spring, then
  // for superquadric pairs the warm start and the gap bound), wall springs per particle.
  s.history.width = kHistoryWidth;
  const auto& ids = s.particles.id;
  std::vector<double> vals(kHistoryWidth);
  auto emit = [&](std::int64_t owner, std::int64_t partner) {
    bool any = false;
    for (double v : vals) any = any || v != 0.0;
    if (!any) return;
    s.history.owner_id.push_back(owner);
    s.history.partner_id.push_back(partner);
    s.history.values.insert(s.history.values.end(), vals.begin(), vals.end());
  };
  // Entries in owner-row order (list 0, 1, 2 for each owner), as the lists hold them.
  struct HostList {
    Kokkos::View<int*, Kokkos::HostSpace> off, nb;
  };
  HostList hl[kTypes];
  for (int ty = 0; ty < kTypes; ++ty) {
    if (lists_[ty].n == 0) continue;
    hl[ty].off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), lists_[ty].offsets);
    hl[ty].nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), lists_[ty].neighbors);
  }
  typename Kokkos::View<Real* [3], mem>::HostMirror hs[2];
  for (int ty = 0; ty < (HasSQ ? 2 : 1); ++ty)
    if (lists_[ty].n > 0) hs[ty] = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), spring_[ty].values);
  typename Kokkos::View<Real* [1], mem>::HostMirror hg;
  typename Kokkos::View<int*, mem>::HostMirror hslot;
  typename Kokkos::View<Real* [kSqPoolWidth], mem>::HostMirror hpool;
  if constexpr (HasSQ) {
    if (lists_[2].n > 0) {
      hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), gap_.values);
      hslot = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pool_.slot);
      hpool = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pool_.values);
    }
  }
  auto wh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall_hist_);
  const int nl = lists_[0].n;
  for (int i = 0; i < nl; ++i) {
    for (int ty = 0; ty < kTypes; ++ty) {
      if (lists_[ty].n == 0) continue;
      for (int k = hl[ty].off(i); k < hl[ty].off(i + 1); ++k) {
        std::fill(vals.begin(), vals.end(), 0.0);
        if (ty < 2) {
          for (int c = 0; c < 3; ++c) vals[c] = double(hs[ty](k, c));
        } else if constexpr (HasSQ) {
          const int sl = hslot(k);
          if (sl >= 0 && sl < int(hpool.extent(0)))
            for (int c = 0; c < kSqPoolWidth; ++c) vals[c] = double(hpool(sl, c));
          vals[kSqGapSlot] = double(hg(k, 0));
        }
        emit(ids(i), ids(hl[ty].nb(k)));
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    for (int wl = 0; wl < nwalls_; ++wl) {
      std::fill(vals.begin(), vals.end(), 0.0);
      for (int c = 0; c < 3; ++c) vals[c] = double(wh(i, 3 * wl + c));
      emit(ids(i), -1 - wl);
    }
  return s;
}

template <class Real, class Exec, bool HasSQ>
void Simulation<Real, Exec, HasSQ>::restore(const RunState& s) {
  const std::size_t n = s.particles.n;
  // A narrower history is an earlier layout whose trailing values are caches (zero = none).
  if (s.history.width != 0 && (s.history.width > kHistoryWidth || s.history.width < 3))
    throw Error("checkpoint", "contact history has " + std::to_string(s.history.width) + " values per contact",
                std::to_string(kHistoryWidth) + " for this engine");
  if (s.build_positions.size() != 3 * n || s.forces.size() != 3 * n)
    throw Error("checkpoint", "particle arrays have inconsistent lengths");
  step_ = s.step; time_ = s.time; drum_angle_ = s.drum_angle; next_id_ = s.next_id; inserted_ = s.inserted;
  report_.inserted = inserted_;
  report_.to_insert = total_to_insert_;
  if (!s.inserted_per_species.empty()) inserted_per_species_ = s.inserted_per_species;
  rng_.state = s.rng_state;
  fallbacks_before_ = s.newton_fallbacks;
  for (auto& c : newton_totals_) c = 0;
  report_.guard = GuardReport{};
  report_.newton_fallbacks = s.newton_fallbacks;
  ensure_capacity(std::max<std::size_t>(n, 16));
  p_.size = n;
  auto x = Kokkos::create_mirror_view(p_.x); auto v = Kokkos::create_mirror_view(p_.v);
  auto w = Kokkos::create_mirror_view(p_.omega); auto q = Kokkos::create_mirror_view(p_.q);
  auto sp = Kokkos::create_mirror_view(p_.species); auto id = Kokkos::create_mirror_view(p_.id);
  auto f = Kokkos::create_mirror_view(p_.f); auto t = Kokkos::create_mirror_view(p_.torque);
  auto xb = Kokkos::create_mirror_view(x_build_);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      x(i, d) = s.particles.x(i, d); v(i, d) = Real(s.particles.v(i, d)); w(i, d) = Real(s.particles.omega(i, d));
      f(i, d) = Real(s.forces[3 * i + d]); t(i, d) = Real(s.torques[3 * i + d]); xb(i, d) = s.build_positions[3 * i + d];
    }
    for (int d = 0; d < 4; ++d) q(i, d) = Real(s.particles.q(i, d));
    sp(i) = s.particles.species(i);
    id(i) = s.particles.id(i);
  }
  Kokkos::deep_copy(p_.x, x); Kokkos::deep_copy(p_.v, v); Kokkos::deep_copy(p_.omega, w); Kokkos::deep_copy(p_.q, q);
  Kokkos::deep_copy(p_.species, sp); Kokkos::deep_copy(p_.id, id); Kokkos::deep_copy(p_.f, f); Kokkos::deep_copy(p_.torque, t);
  Kokkos::deep_copy(x_build_, xb);
  forces_zeroed_ = false;
  update_drum(time_);
  // Rebuild the lists exactly as they were: from the build positions, in the stored order.
  const int ni = int(n);
  bin_particles(x_build_, ni, cell_size_, domain_, grid_);
  const RadiusOf<Real, Exec> radius_of{p_.species, species_};
  const bool half = !acc_.wants_full_list();
  if constexpr (HasSQ) {
    build_typed_neighbor_lists<3>(x_build_, p_.id, ni, radius_of, PairTypeOf<Real, Exec>{p_.species, species_}, skin_, domain_, grid_, half,
                                  lists_);
  } else {
    build_neighbor_list(x_build_, p_.id, ni, radius_of, skin_, domain_, grid_, half, lists_[0]);
  }
  for (int ty = 0; ty < kTypes; ++ty) lists_prev_[ty] = NeighborList<Exec>{};
  prev_n_ = ni;
  // Fill the state by (owner id, partner id).
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> lookup;
  for (std::size_t c = 0; c < s.history.owner_id.size(); ++c) lookup[{s.history.owner_id[c], s.history.partner_id[c]}] = c;
  const int width = s.history.width;
  auto value = [&](std::size_t entry, int c) { return c < width ? Real(s.history.values[entry * std::size_t(width) + std::size_t(c)]) : Real(0); };
  for (int ty = 0; ty < kTypes; ++ty) {
    const NeighborList<Exec>& l = lists_[ty];
    auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), l.offsets);
    auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), l.neighbors);
    const std::size_t np = std::size_t(l.pairs);
    if (ty < 2) {
      spring_[ty].values = Kokkos::View<Real* [3], mem>("entry_state", np + np / 4 + 16);
      auto hv = Kokkos::create_mirror_view(spring_[ty].values);
      std::fill_n(hv.data(), hv.span(), Real(0));
      for (int i = 0; i < ni; ++i)
        for (int k = off(i); k < off(i + 1); ++k) {
          auto it = lookup.find({id(i), id(nb(k))});
          if (it == lookup.end()) continue;
          for (int c = 0; c < 3; ++c) hv(k, c) = value(it->second, c);
        }
      Kokkos::deep_copy(spring_[ty].values, hv);
    } else if constexpr (HasSQ) {
      gap_.values = Kokkos::View<Real* [1], mem>("entry_state", np + np / 4 + 16);
      pool_.slot = Kokkos::View<int*, mem>("pool_slot", np + np / 4 + 16);
      auto hg = Kokkos::create_mirror_view(gap_.values);
      auto hslot = Kokkos::create_mirror_view(pool_.slot);
      std::fill_n(hg.data(), hg.span(), Real(0));
      std::fill_n(hslot.data(), hslot.span(), -1);
      std::vector<std::array<Real, kSqPoolWidth>> live;
      for (int i = 0; i < ni; ++i)
        for (int k = off(i); k < off(i + 1); ++k) {
          auto it = lookup.find({id(i), id(nb(k))});
          if (it == lookup.end()) continue;
          hg(k, 0) = value(it->second, kSqGapSlot);
          std::array<Real, kSqPoolWidth> a{};
          bool any = false;
          for (int c = 0; c < kSqPoolWidth; ++c) { a[std::size_t(c)] = value(it->second, c); any = any || a[std::size_t(c)] != Real(0); }
          if (!any) continue;
          hslot(k) = int(live.size());
          live.push_back(a);
        }
      const int cap = int(live.size()) + l.pairs / 8 + 64 + pool_boost_;
      pool_.values = Kokkos::View<Real* [kSqPoolWidth], mem>("pool_values", std::size_t(cap + cap / 4 + 16));
      pool_.capacity = int(pool_.values.extent(0));
      auto hp = Kokkos::create_mirror_view(pool_.values);
      std::fill_n(hp.data(), hp.span(), Real(0));
      for (std::size_t m = 0; m < live.size(); ++m)
        for (int c = 0; c < kSqPoolWidth; ++c) hp(m, c) = live[m][std::size_t(c)];
      if (pool_.used.data() == nullptr) pool_.used = Kokkos::View<int, mem>("pool_used");
      Kokkos::deep_copy(pool_.values, hp);
      Kokkos::deep_copy(gap_.values, hg);
      Kokkos::deep_copy(pool_.slot, hslot);
      Kokkos::deep_copy(pool_.used, int(live.size()));
    }
  }
  auto wh = Kokkos::create_mirror_view(wall_hist_);
  std::fill_n(wh.data(), wh.span(), Real(0));
  for (std::size_t i = 0; i < n; ++i)
    for (int wl = 0; wl < nwalls_; ++wl) {
      auto it = lookup.find({id(i), std::int64_t(-1 - wl)});
      if (it == lookup.end()) continue;
      for (int c = 0; c < 3; ++c) wh(i, 3 * wl + c) = value(it->second, c);
    }
  Kokkos::deep_copy(wall_hist_, wh);
  report_.neighbor_pairs = 0;
  for (int ty = 0; ty < kTypes; ++ty) {
    report_.pairs_by_type[ty] = lists_[ty].pairs;
    report_.neighbor_pairs += lists_[ty].pairs;
  }
  force_rebuild_ = false;
  predict_rebuild();
}

}  // namespace tumbler
