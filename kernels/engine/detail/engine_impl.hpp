// Engine adapter over one Simulation instantiation (included by kernels/engine/backends/*.cpp only).
#pragma once

#include "core/error.hpp"
#include "kernels/engine/engine.hpp"
#include "kernels/engine/stepper.hpp"

namespace tumbler::detail {

inline const char* accumulation_name(Accumulation a) {
  switch (a) {
    case Accumulation::HalfAtomic: return "half_atomic";
    case Accumulation::HalfScatter: return "half_scatter";
    case Accumulation::Full: return "full";
    default: return "auto";
  }
}

template <class Real, class Exec, bool HasSQ>
class EngineImpl final : public Engine {
 public:
  EngineImpl(const Scene& s, std::string backend) : sim_(s), backend_(std::move(backend)) {}
  void setup() override { sim_.setup(); }
  void advance(std::int64_t n) override { sim_.advance(n); }
  std::int64_t advance_guarded(std::int64_t n) override { return sim_.advance_guarded(n); }
  double dt() const override { return sim_.dt(); }
  double time() const override { return sim_.time(); }
  std::int64_t step() const override { return sim_.step_index(); }
  double drum_angle() const override { return sim_.drum_angle(); }
  std::size_t size() const override { return sim_.global_size(); }
  bool insertion_done() const override { return sim_.insertion_done(); }
  const StepReport& report() const override { return sim_.report(); }
  EnergyReport energy() const override { return sim_.energy(); }
  void set_comm(std::shared_ptr<const Comm> c) override { sim_.set_comm(std::move(c)); }
  RankReport ranks() const override {
    RankReport r;
    r.ranks = sim_.comm().size();
    r.rank = sim_.comm().rank();
    r.owned = std::size_t(sim_.owned());
    r.ghosts = std::size_t(sim_.ghosts());
    r.ghosts_total = sim_.ghosts_total();
    r.imbalance = sim_.last_imbalance();
    r.rebalances = sim_.rebalances();
    r.decomposition = sim_.decomposition().describe();
    r.traffic = sim_.traffic();
    return r;
  }
  HostParticles host_particles() const override { return sim_.host_particles(); }
  RunState state() const override { return sim_.state(); }
  void restore(const RunState& s) override { sim_.restore(s); }
  const ModelTables& tables() const override { return sim_.tables(); }
  double skin() const override { return double(sim_.skin()); }
  double cell_size() const override { return double(sim_.cell_size()); }
  std::string backend() const override { return backend_; }
  std::string precision() const override { return sizeof(Real) == 8 ? "double" : "float"; }
  bool superquadrics() const override { return HasSQ; }
  std::string accumulation() const override { return accumulation_name(sim_.accumulation()); }

 private:
  Simulation<Real, Exec, HasSQ> sim_;
  std::string backend_;
};

template <class Real, class Exec>
std::unique_ptr<Engine> make_engine_for(const Scene& s, const std::string& backend) {
  bool sq = false;
  for (const auto& sp : s.species) sq = sq || sp.shape == ShapeKind::Superquadric;
#ifdef TUMBLER_SPHERES_ONLY
  if (sq)
    throw Error(s.source_path + " [species]", "the scene has superquadric species, but this build has the sphere engine only",
                "spheres, or a build configured with -DTUMBLER_SUPERQUADRICS=ON (the default)");
#else
  if (sq) return std::make_unique<EngineImpl<Real, Exec, true>>(s, backend);
#endif
  return std::make_unique<EngineImpl<Real, Exec, false>>(s, backend);
}

// A batch (members.hpp) and its members' views. The views share the batch's host copies of one
// step (the particles, the state for checkpoints), made once whichever member asks first.
template <class Real, class Exec, bool HasSQ>
class BatchEngineImpl final : public BatchEngine {
 public:
  using Sim = Simulation<Real, Exec, HasSQ>;
  BatchEngineImpl(const std::vector<Scene>& members, std::string backend) : sim_(members), backend_(std::move(backend)) {}
  void setup() override { sim_.setup(); }
  void restore(const std::vector<const RunState*>& members) override { sim_.restore_members(members); invalidate(); }
  void advance(std::int64_t n) override { sim_.advance(n); invalidate(); }
  double dt() const override { return sim_.dt(); }
  double time() const override { return sim_.time(); }
  std::int64_t step() const override { return sim_.step_index(); }
  std::size_t size() const override { return sim_.size(); }
  int members() const override { return sim_.members().count; }
  std::unique_ptr<Engine> member(int m) override;
  const StepReport& report() const override { return sim_.report(); }
  std::string backend() const override { return backend_; }
  std::string precision() const override { return sizeof(Real) == 8 ? "double" : "float"; }
  std::string accumulation() const override { return accumulation_name(sim_.accumulation()); }

  const Sim& sim() const { return sim_; }
  const HostParticles& particles() const {
    if (!have_particles_) { particles_ = sim_.host_particles(); have_particles_ = true; }
    return particles_;
  }
  const RunState& full_state() const {
    if (!have_state_) { state_ = sim_.state(); have_state_ = true; }
    return state_;
  }

 private:
  void invalidate() { have_particles_ = have_state_ = false; }
  Sim sim_;
  std::string backend_;
  mutable HostParticles particles_;
  mutable RunState state_;
  mutable bool have_particles_ = false, have_state_ = false;
};

template <class Real, class Exec, bool HasSQ>
class MemberEngineImpl final : public Engine {
 public:
  MemberEngineImpl(BatchEngineImpl<Real, Exec, HasSQ>& b, int m) : b_(b), m_(m) {}
  void setup() override { refuse("set up"); }
  void advance(std::int64_t) override { refuse("stepped"); }
  std::int64_t advance_guarded(std::int64_t) override { refuse("stepped"); return 0; }
  double dt() const override { return b_.dt(); }
  double time() const override { return b_.time(); }
  std::int64_t step() const override { return b_.step(); }
  double drum_angle() const override { return mem().angle[std::size_t(m_)]; }
  std::size_t size() const override { return std::size_t(mem().size[std::size_t(m_)]); }
  bool insertion_done() const override { return mem().stopped[std::size_t(m_)] || mem().plans[std::size_t(m_)].done(); }
  // The batch's report with this member's insertion and guard (contacts and the rest count the batch).
  const StepReport& report() const override {
    report_ = b_.report();
    const auto& pl = mem().plans[std::size_t(m_)];
    report_.inserted = pl.inserted;
    report_.to_insert = pl.total;
    report_.short_batches = pl.short_batches;
    report_.guard = mem().trips[std::size_t(m_)];
    return report_;
  }
  EnergyReport energy() const override { return energy_of(host_particles(), tables(), mem().scenes[std::size_t(m_)].simulation.gravity); }
  HostParticles host_particles() const override { return b_.sim().member_particles(b_.particles(), m_); }
  RunState state() const override { return b_.sim().member_state(b_.full_state(), m_); }
  void restore(const RunState&) override { refuse("restored"); }
  const ModelTables& tables() const override { return mem().tables[std::size_t(m_)]; }
  double skin() const override { return double(b_.sim().skin()); }
  double cell_size() const override { return double(b_.sim().cell_size()); }
  std::string backend() const override { return b_.backend(); }
  std::string precision() const override { return b_.precision(); }
  bool superquadrics() const override { return HasSQ; }
  std::string accumulation() const override { return b_.accumulation(); }
  void set_comm(std::shared_ptr<const Comm> c) override {
    if (c && c->size() > 1) throw Error("batch member " + std::to_string(m_), "a batch runs on one rank");
  }
  RankReport ranks() const override { return RankReport{}; }

 private:
  const BatchMembers& mem() const { return b_.sim().members(); }
  [[noreturn]] void refuse(const char* what) const {
    throw Error("batch member " + std::to_string(m_), std::string("is ") + what + " by its batch, not alone");
  }
  BatchEngineImpl<Real, Exec, HasSQ>& b_;
  int m_;
  mutable StepReport report_;
};

template <class Real, class Exec, bool HasSQ>
std::unique_ptr<Engine> BatchEngineImpl<Real, Exec, HasSQ>::member(int m) {
  if (m < 0 || m >= members()) throw Error("batch", "no member " + std::to_string(m));
  return std::make_unique<MemberEngineImpl<Real, Exec, HasSQ>>(*this, m);
}

template <class Real, class Exec>
std::unique_ptr<BatchEngine> make_batch_engine_for(const std::vector<Scene>& members, const std::string& backend) {
  bool sq = false;
  for (const Scene& s : members)
    for (const auto& sp : s.species) sq = sq || sp.shape == ShapeKind::Superquadric;
#ifdef TUMBLER_SPHERES_ONLY
  if (sq)
    throw Error(members[0].source_path + " [species]", "the scene has superquadric species, but this build has the sphere engine only",
                "spheres, or a build configured with -DTUMBLER_SUPERQUADRICS=ON (the default)");
#else
  if (sq) return std::make_unique<BatchEngineImpl<Real, Exec, true>>(members, backend);
#endif
  return std::make_unique<BatchEngineImpl<Real, Exec, false>>(members, backend);
}

}  // namespace tumbler::detail
