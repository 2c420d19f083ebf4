// The time stepper: particles (SoA Views) flow through binning, pairing, contact, force
// accumulation and velocity-Verlet integration. Templated on the real type, the execution space
// and whether the scene holds superquadrics, so a sphere-only scene compiles no superquadric code.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"
#include "core/state.hpp"
#include "kernels/search/binning.hpp"
#include "kernels/search/contact_history.hpp"
#include "kernels/forces/contact_kernel.hpp"
#include "kernels/forces/force_accumulation.hpp"
#include "kernels/engine/insertion.hpp"
#include "kernels/geometry/mesh_wall.hpp"
#include "kernels/geometry/mesh_superquadric.hpp"
#include "kernels/search/neighbor_list.hpp"
#include "kernels/physics/rigid_rotation.hpp"
#include "kernels/forces/particle_stats.hpp"
#include "kernels/forces/superquadric_pair.hpp"
#include "kernels/geometry/walls.hpp"

namespace tumbler {

// Host-side description of the species and materials a scene uses, in double.
struct ModelTables {
  std::vector<SpeciesParams<double>> species;
  std::vector<std::vector<PairParams<double>>> pairs;  // [material][material]
  std::vector<std::string> species_names;
  std::vector<std::string> material_names;
};
ModelTables build_model_tables(const Scene& scene);

// The speed no particle can reach in a sound run, before the guard's factor: the free fall
// across the vertical extent H of the drum, the insertion region and the finite planes, plus
// the drum's wall speed and the insertion speed, sqrt(2 g H) + omega R + |v_insert|. Without a
// drum (an open scene, where a particle may fall further) the free fall since the start, g t,
// replaces sqrt(2 g H) once it is larger. 0 when nothing sets a speed scale (no gravity, no
// drum, no insertion velocity): the speed check is then off.
double guard_reference_speed(const Scene& scene, double time);

// The stability guard's finding: the first step after which a particle's velocity was
// non-finite, an overlap exceeded numerics.guard_max_overlap, or a particle moved faster than
// numerics.guard_speed_factor reference speeds (guard_reference_speed). Latched: later steps
// leave it as it is until restore().
enum class GuardTrip { None, NonFinite, Speed, Overlap, WallOverlap };
struct GuardReport {
  GuardTrip trip = GuardTrip::None;
  std::int64_t step = -1;      // the step after which it was seen
  double time = 0;
  int nonfinite = 0;           // particles with a non-finite velocity
  double max_speed = 0;        // fastest particle (m/s)
  double speed_limit = 0;      // guard_speed_factor x the reference speed at that time (m/s)
  double overlap_ratio = 0;    // deepest particle-particle overlap / the smaller particle's smallest semi-axis
  double wall_overlap_ratio = 0;  // deepest wall overlap / the particle's smallest semi-axis
  std::vector<std::int64_t> particle_ids;  // the worst particle first, then up to 7 more offenders
};

struct StepReport {
  int contacts = 0;            // particle–particle contacts
  int wall_contacts = 0;
  // Overlaps as fractions of the particle's smallest semi-axis (its radius for a sphere; of the
  // smaller of the two particles for a pair): this step's deepest, and the deepest since the
  // start (or the resume) of the run.
  double max_overlap_ratio = 0;       // particle–particle
  double max_wall_overlap_ratio = 0;  // particle–wall
  double peak_overlap_ratio = 0, peak_wall_overlap_ratio = 0;
  double max_speed = 0;        // m/s
  int nonfinite = 0;           // particles with non-finite velocity after the step
  GuardReport guard;
  std::int64_t rebuilds = 0;   // neighbour-list builds so far
  std::int64_t neighbor_pairs = 0;  // all typed lists together
  std::int64_t pairs_by_type[3] = {0, 0, 0};  // sphere–sphere, sphere–superquadric, superquadric–superquadric
  // Contact history at rebuilds, summed over the run: touching pairs whose state was carried
  // into the new list, and touching pairs whose state was lost (0 unless a pair left the list
  // while touching, which the skin rules out).
  std::int64_t history_carried = 0, history_lost = 0;
  // Superquadric pairs that found the contact pool full (each ran that step cold and without a
  // stored spring; the next step rebuilds with a larger pool).
  std::int64_t pool_overflows = 0;
  // Insertion: particles inserted so far and in all; batches that placed fewer particles than
  // they drew (the rest came with later batches).
  std::int64_t inserted = 0, to_insert = 0, short_batches = 0;
  // Superquadric narrow phase, summed over the run (0 in sphere-only scenes).
  std::int64_t newton_solves = 0, newton_iterations = 0, newton_fallbacks = 0, newton_unconverged = 0;
};

struct EnergyReport {
  double kinetic_translational = 0;
  double kinetic_rotational = 0;
  double potential_gravity = 0;  // relative to the origin
  double momentum[3] = {0, 0, 0};
  double angular_momentum[3] = {0, 0, 0};  // about the origin, spin included
};

template <class Real, class Exec, bool HasSQ = false>
class Simulation {
 public:
  using mem = typename Exec::memory_space;
  using Vec3View = Kokkos::View<Real* [3], mem>;
  using PositionView = typename ParticleStore<Real, Exec>::PositionView;
  static constexpr int kHistoryWidth = HasSQ ? kSqHistoryWidth : 3;

  explicit Simulation(const Scene& scene);

  // Inserts the first batch and evaluates the initial forces. Call once before step().
  void setup();
  void step();
  void advance(std::int64_t steps) { for (std::int64_t s = 0; s < steps; ++s) step(); }
  // As advance(), but stops after the step at which the stability guard trips (report().guard);
  // returns the steps taken.
  std::int64_t advance_guarded(std::int64_t steps) {
    std::int64_t s = 0;
    while (s < steps && report_.guard.trip == GuardTrip::None) { step(); ++s; }
    return s;
  }

  double time() const { return time_; }
  std::int64_t step_index() const { return step_; }
  double drum_angle() const { return drum_angle_; }
  double drum_omega() const { return drum_omega_now_; }
  std::size_t size() const { return p_.size; }
  bool insertion_done() const { return inserted_ >= total_to_insert_; }
  const StepReport& report() const { return report_; }
  const ModelTables& tables() const { return tables_; }
  const Scene& scene() const { return scene_; }
  ParticleStore<Real, Exec>& particles() { return p_; }
  Real skin() const { return skin_; }
  const MeshWallSet<mem>& mesh_walls() const { return meshes_; }
  Real cell_size() const { return cell_size_; }

  // Replace the open domain by one with periodic directions (tests, periodic boxes).
  void set_domain(const Domain<Real>& d) { domain_ = d; force_rebuild_ = true; }
  void set_accumulation(Accumulation a);
  Accumulation accumulation() const { return acc_.mode; }
  // Adds particles directly (tests): positions/velocities in world frame.
  void add_particle(int species, const Vec3<double>& x, const Vec3<double>& v, const Vec3<double>& omega = {},
                    const Quat<double>& q = {});
  void force_rebuild() { force_rebuild_ = true; }

  EnergyReport energy() const;
  HostParticles host_particles() const;
  RunState state() const;
  void restore(const RunState& s);

  // Steps of step(); public only because nvcc rejects an extended (KOKKOS_LAMBDA) lambda whose
  // enclosing member function is private or protected. Not part of the interface.
  void rebuild();
  void compute_forces(bool kick);
  void initial_integrate();
  void check_guard();

 private:
  void insert_batch();
  void append_particles(const std::vector<PlacedParticle>& placed, const std::vector<Vec3<double>>& vel);
  void ensure_capacity(std::size_t n);
  void update_drum(double t);
  void read_step_stats();

 public:
  // Also steps of step() (public for nvcc, as above).
  void permute_particles(int n);
  void predict_rebuild();

  Scene scene_;
  ModelTables tables_;
  ParticleStore<Real, Exec> p_;
  PositionView x_build_;  // positions at the last list build
  Kokkos::View<Real**, mem> wall_hist_;  // (capacity, 3 * walls)
  Kokkos::View<SpeciesParams<Real>*, mem> species_;
  Kokkos::View<PairParams<Real>**, mem> pairs_;
  Kokkos::View<PlaneWall<Position>*, mem> planes_;  // walls in double: contacts see them from each particle
  DrumWall<Position> drum_;
  bool has_drum_ = false;
  MeshWallSet<mem> meshes_;  // triangle-mesh walls (wall slots after the planes)
  int nplanes_ = 0, nmeshes_ = 0, nwalls_ = 0;
  Domain<Real> domain_;
  CellGrid<Real, Exec> grid_;
  // Typed lists (0: sphere–sphere, 1: sphere–superquadric, 2: superquadric–superquadric) and
  // their state, as built now and at the previous rebuild (carried from one to the other).
  static constexpr int kTypes = HasSQ ? 3 : 1;
  NeighborList<Exec> lists_[kTypes], lists_prev_[kTypes];
  EntryState<Real, 3, Exec> spring_[2], spring_prev_[2];  // per entry, lists 0 and 1
  EntryState<Real, 1, Exec> gap_, gap_prev_;              // per entry, list 2
  ContactPool<Real, kSqPoolWidth, Exec> pool_, pool_prev_;  // list 2
  int pool_boost_ = 0;  // extra pool room after an overflow
  typename ParticleStore<Real, Exec>::IdView prev_id_;  // ids in the order of the previous build
  int prev_n_ = 0;
  Kokkos::View<int*, mem> row_of_id_, match_;
  // Permutation scratch, kept between rebuilds (swapped with the particle arrays).
  Vec3View scratch3_;
  PositionView scratch_x_;  // float runs only (positions are double)
  typename ParticleStore<Real, Exec>::QuatView scratch4_;
  typename ParticleStore<Real, Exec>::IntView scratch_species_;
  typename ParticleStore<Real, Exec>::IdView scratch_id_;
  Kokkos::View<Real**, mem> scratch_wall_;
  // This step's statistics, reduced on the device and read once at the end of the step.
  Kokkos::View<ContactStats<Real>, mem> pair_stats_[kTypes];
  Kokkos::View<detail::KickStats<Real>, mem> kick_stats_;
  bool forces_zeroed_ = false;  // initial_integrate() cleared f and t after using them
  ForceAccumulator<Real, Exec> acc_;
  Real dt_, skin_, cell_size_, max_bounding_radius_ = 0;
  Vec3<Real> gravity_;
  double time_ = 0, drum_angle_ = 0, drum_omega_now_ = 0;
  std::int64_t step_ = 0, next_id_ = 0, inserted_ = 0, total_to_insert_ = 0;
  std::vector<std::int64_t> to_insert_, inserted_per_species_;
  SplitMix64 rng_{0};
  bool force_rebuild_ = true;
  StepReport report_;
  // This step's worst particles (indices in the current order), for the guard.
  int worst_pair_index_ = -1, worst_wall_index_ = -1, fastest_index_ = -1, nonfinite_index_ = -1;
  long long newton_totals_[4] = {0, 0, 0, 0};  // solves, iterations, fallbacks, unconverged
  SqContactOptions<Real> sq_options_;
  std::int64_t fallbacks_before_ = 0;  // restored from a checkpoint
};

}  // namespace tumbler

#include "kernels/engine/detail/stepper_impl.hpp"

// Every backend/precision/shape combination is compiled once, in kernels/engine/backends/<backend>_<real>.cpp;
// other translation units (tests, benchmarks) link to it instead of instantiating it again.
#ifndef TUMBLER_INSTANTIATE_SIMULATION
#define TUMBLER_EXTERN_SIMULATION(Exec)                       \
  extern template class tumbler::Simulation<double, Exec, false>; \
  extern template class tumbler::Simulation<double, Exec, true>;  \
  extern template class tumbler::Simulation<float, Exec, false>;  \
  extern template class tumbler::Simulation<float, Exec, true>;
#ifdef KOKKOS_ENABLE_SERIAL
TUMBLER_EXTERN_SIMULATION(Kokkos::Serial)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
TUMBLER_EXTERN_SIMULATION(Kokkos::OpenMP)
#endif
#ifdef KOKKOS_ENABLE_CUDA
TUMBLER_EXTERN_SIMULATION(Kokkos::Cuda)
#endif
#undef TUMBLER_EXTERN_SIMULATION
#endif
