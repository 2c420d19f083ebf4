// The time stepper. One step is these stages, in this order (step() reads as the list):
//   insert        a batch of new particles when one is due (kernels/engine/insertion_plan.hpp)
//   open kick     velocity Verlet's opening half-kick and drift, the free-rotor turn
//                 (kernels/engine/opening_pass.hpp)
//   rebuild?      bin, reorder, new neighbour lists with their contact history carried
//                 (kernels/engine/contact_search.hpp), when the last step's test said so
//   pair forces   every typed list through its evaluator and accumulation mode
//                 (kernels/forces/accumulation.hpp)
//   walls + close wall forces, then the closing half-kick and the next rebuild test, one pass
//                 (kernels/engine/closing_pass.hpp)
//   guard         the stability guard on what the step's reductions brought back
// Templated on the real type, the execution space and whether the scene holds superquadrics, so
// a sphere-only scene compiles no superquadric code. The stepper owns the time step and the step
// count; every stage owns its data (below). docs/architecture.md has the data flow.
#pragma once

#include <Kokkos_Core.hpp>

#include <cstdint>
#include <vector>

#include <map>
#include <memory>
#include <set>

#include "core/comm.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"
#include "core/state.hpp"
#include "kernels/engine/contact_search.hpp"
#include "kernels/engine/decomposition.hpp"
#include "kernels/engine/device_tables.hpp"
#include "kernels/engine/insertion_plan.hpp"
#include "kernels/engine/members.hpp"
#include "kernels/engine/particle_entry.hpp"
#include "kernels/engine/reorder.hpp"
#include "kernels/engine/reports.hpp"
#include "kernels/forces/accumulation.hpp"
#include "kernels/forces/particle_stats.hpp"
#include "kernels/forces/sphere_pair.hpp"
#include "kernels/forces/superquadric_pair.hpp"

namespace tumbler {

template <class Real, class Exec, bool HasSQ = false>
class Simulation {
 public:
  using mem = typename Exec::memory_space;
  using PositionView = typename ParticleStore<Real, Exec>::PositionView;
  static constexpr int kHistoryWidth = HasSQ ? kSqHistoryWidth : 3;  // the widest a checkpoint may hold
  // Reals per contact in this run's checkpoints: the spring; for superquadric pairs also the warm
  // start and the gap bound, and with contact reuse the kept solve.
  int history_width() const { return !HasSQ ? 3 : search_.pool.width == kSqCompactWidth ? kSqGapSlot + 1 : search_.pool.width + 1; }
  static constexpr int kTypes = ContactSearch<Real, Exec, HasSQ>::kTypes;

  explicit Simulation(const Scene& scene);
  // A batch of ensemble members (kernels/engine/members.hpp): one store, one set of kernels,
  // each member as it runs alone. Throws tumbler::Error if the members cannot share a batch.
  explicit Simulation(const std::vector<Scene>& members);

  // The scene's given particles, the first insertion batch and the initial forces. Call once
  // before step() (not after restore()).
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

  // The time step as the scene gives it (s), which counts steps; kernels use it as Real.
  double dt() const { return dt_seconds_; }
  double time() const { return time_; }
  std::int64_t step_index() const { return step_; }
  double drum_angle() const { return drum_angle_; }
  double drum_omega() const { return drum_omega_now_; }
  // Particles this rank holds: on one rank all of them; on several, owned and ghosts.
  std::size_t size() const { return p_.size; }
  // Particles of the whole run (every rank's owned ones).
  std::size_t global_size() const { return distributed() ? global_size_ : p_.size; }
  bool insertion_done() const;
  const StepReport& report() const { return report_; }
  const ModelTables& tables() const { return tables_; }
  const Scene& scene() const { return scene_; }
  // The batch's members (count 0 outside a batch): their scenes, insertion, drum and guard.
  const BatchMembers& members() const { return batch_; }
  ParticleStore<Real, Exec>& particles() { return p_; }
  Real skin() const { return search_.skin; }
  Real cell_size() const { return search_.cell_size; }
  const MeshWallSet<mem>& mesh_walls() const { return dev_.meshes; }

  // Replace the open domain by one with periodic directions (tests, periodic boxes).
  void set_domain(const Domain<Real>& d) { search_.domain = d; search_.due = true; }
  void set_accumulation(Accumulation a);
  Accumulation accumulation() const { return acc_.mode; }
  // Adds a particle directly (tests): world frame.
  void add_particle(int species, const Vec3<double>& x, const Vec3<double>& v, const Vec3<double>& omega = {},
                    const Quat<double>& q = {});
  void force_rebuild() { search_.due = true; rebuild_all_ = true; }
  // Particles that grow in place ([insertion] grow_from): their size now, a fraction of full size.
  double growth_scale() const { return growth_scale_; }

  // The ranks the run is divided among (kernels/engine/detail/stepper_ranks.hpp); set before
  // setup() or restore(). One rank (the default) is the run as it always was.
  void set_comm(std::shared_ptr<const Comm> c);
  bool distributed() const { return comm_->size() > 1; }
  const Comm& comm() const { return *comm_; }
  int owned() const { return distributed() ? n_own_ : int(p_.size); }
  int ghosts() const { return distributed() ? n_ghost_ : 0; }
  std::size_t ghosts_total() const { return ghost_total_; }
  const Decomposition& decomposition() const { return decomp_; }
  // These boxes from now on, never recomputed (tests: a cut where a test wants it).
  void fix_decomposition(const Decomposition& d) { decomp_ = d; decomp_fixed_ = true; }
  double last_imbalance() const { return last_imbalance_; }
  std::int64_t rebalances() const { return rebalances_; }
  const RankTraffic& traffic() const { return traffic_; }

  EnergyReport energy() const;
  HostParticles host_particles() const;
  RunState state() const;
  void restore(const RunState& s);

  // Stages of step(); public because nvcc rejects an extended (KOKKOS_LAMBDA) lambda whose
  // enclosing member function is private or protected, and benchmarks time them one by one.
  void insert_batch();
  void open_kick_and_drift();
  void rebuild();
  void pair_forces();
  void wall_forces_and_close_kick(bool kick);
  void check_guard();
  // pair_forces() and wall_forces_and_close_kick(): the whole force evaluation.
  void compute_forces(bool kick) { pair_forces(); wall_forces_and_close_kick(kick); }
  // Helpers of the stages (public for nvcc, as above).
  void enter_particles(const NewParticles& add);
  void wrap_periodic(int n);
  void update_mesh_poses();
  void read_step_stats();
  void predict_rebuild();
  void apply_growth(double t);
  void guard_offenders(GuardTrip trip, double limit, int worst);
  void export_pair_history(const std::vector<std::int64_t>& ids, HostContactHistory& out) const;
  void import_pair_history(const RunState& s, const std::vector<std::int64_t>& ids);
  // A batch's members one at a time (members.hpp): member m's rows of the batch's particles
  // and of its state (from all = state()), with the ids and species it has alone; restore from
  // every member's state (nullptr: a member that does not go on).
  HostParticles member_particles(const HostParticles& all, int m) const;
  RunState member_state(const RunState& all, int m) const;
  void restore_members(const std::vector<const RunState*>& members);
  // Batch stages (members.hpp).
  void insert_member_batches(bool first);
  void rebuild_members();
  void check_member_guard();
  void hold_build_positions(int n);
  void keep_previous_lists(int n, int kept);
  void restore_held_positions(int n);
  void upload_member_omega();
  // Ranks (stepper_ranks.hpp).
  void rebuild_ranks();
  void exchange_ghosts();
  void reduce_step_stats(ContactStats<Real>& cs, detail::KickStats<Real>& ks);
  void gather_offenders(bool have_worst);
  void set_ghost_plan(const std::vector<std::vector<int>>& rows, const std::vector<std::vector<double>>& recv);
  void import_moved_history(const std::map<std::pair<std::int64_t, std::int64_t>, const double*>& records, const std::set<std::int64_t>& arrived);
  NewParticles keep_owned(const NewParticles& all, std::int64_t first_id, const std::vector<std::array<double, 4>>& existing);
  std::vector<std::array<double, 4>> all_positions() const;
  HostParticles gather_particles(std::vector<double>* extra = nullptr, int extra_width = 0, const std::vector<double>* mine_extra = nullptr) const;
  RunState gather_state() const;
  void restore_ranks(const RunState& s);
  void restore_local(const RunState& s);
  RunState clock_state() const;
  HostParticles host_rows(std::size_t n) const;
  double particle_weight(int species) const;
  double ghost_reach(int species) const;
  bool reports_pair(int row, int partner, const std::int64_t* ids) const;
  template <class Fn>
  void visit_pair_history(Fn&& fn) const;

 private:
  void init();
  void ensure_capacity(std::size_t n);
  void update_drum(double t);
  void advance_clock();

  // Set-up, read-only afterwards.
  Scene scene_;
  ModelTables tables_;
  DeviceTables<Real, Exec> dev_;
  SqContactOptions<Real> sq_options_;
  double dt_seconds_;
  Real dt_;
  Vec3<Real> gravity_;
  // The particles and their wall springs (particle, 3 x wall slot; kernels/forces/wall_forces.hpp).
  ParticleStore<Real, Exec> p_;
  Kokkos::View<Real**, mem> wall_history_;
  // Stages' own data.
  InsertionPlan insertion_;
  ContactSearch<Real, Exec, HasSQ> search_;
  ParticleReorder<Real, Exec> reorder_;
  ForceAccumulator<Real, Exec> acc_;
  bool forces_zeroed_ = false;  // the opening pass cleared f and t after using them
  double growth_scale_ = 1.0;   // the species' lengths now, a fraction of full size (apply_growth)
  bool clear_gaps_ = false;     // the sizes changed: no separation bound holds after the next build
  // This step's statistics, reduced on the device and read once at the end of the step.
  Kokkos::View<ContactStats<Real>, mem> pair_stats_[kTypes];
  Kokkos::View<detail::KickStats<Real>, mem> kick_stats_;
  // Clock and counters.
  double time_ = 0, drum_angle_ = 0, drum_omega_now_ = 0;
  std::int64_t step_ = 0, next_id_ = 0;
  StepReport report_;
  // This step's worst particles (indices in the current order), for the guard.
  int worst_pair_index_ = -1, worst_wall_index_ = -1, fastest_index_ = -1, nonfinite_index_ = -1;
  long long newton_totals_[5] = {0, 0, 0, 0, 0};  // solves, iterations, fallbacks, unconverged, carried
  std::int64_t fallbacks_before_ = 0;          // restored from a checkpoint
  // A batch's members and their device flags: rebuild requests from the closing pass (then the
  // rebuild's mask), stopped members, the drum's angular velocity per member; the positions held
  // while a rebuild lists the members that need none at their build positions.
  BatchMembers batch_;
  Kokkos::View<int*, mem> member_due_, member_gone_;
  Kokkos::View<Real*, mem> member_omega_;
  PositionView x_hold_;
  // A rebuild's rows of the members that keep their lists (stepper_members.hpp).
  Kokkos::View<int*, mem> kept_perm_, kept_now_, kept_off_[kTypes], kept_nb_[kTypes];
  KeptRows<kTypes, Exec> kept_rows_;
  bool rebuild_all_ = true;  // the next rebuild is every member's (set-up, restore, a full pool)
  // Ranks: owned rows [0, n_own_), ghosts [n_own_, n_own_ + n_ghost_), and (between a batch's
  // entry and the rebuild it calls) newly inserted owned rows after them.
  std::shared_ptr<const Comm> comm_ = single_rank();
  int n_own_ = 0, n_ghost_ = 0;
  std::size_t global_size_ = 0, ghost_total_ = 0;
  Decomposition decomp_;
  bool decomp_fixed_ = false;
  double last_imbalance_ = 0;
  std::int64_t rebalances_ = 0;
  std::vector<int> send_n_, send_off_, recv_n_, recv_off_;  // the ghost exchange, in doubles per rank
  int send_count_ = 0;
  Kokkos::View<int*, mem> send_rows_;
  Kokkos::View<double*, mem> send_buf_, recv_buf_;
  Kokkos::View<std::int64_t*, mem> prev_ids_;
  RankTraffic traffic_;
};

}  // namespace tumbler

#include "kernels/engine/detail/stepper_impl.hpp"
#include "kernels/engine/detail/stepper_forces.hpp"
#include "kernels/engine/detail/stepper_guard.hpp"
#include "kernels/engine/detail/stepper_members.hpp"
#include "kernels/engine/detail/stepper_snapshot.hpp"
#include "kernels/engine/detail/stepper_ranks.hpp"
#include "kernels/engine/detail/stepper_ranks_state.hpp"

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
