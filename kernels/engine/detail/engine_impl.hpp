// Engine adapter over one Simulation instantiation (included by kernels/engine/backends/*.cpp only).
#pragma once

#include "core/error.hpp"
#include "kernels/engine/engine.hpp"

namespace tumbler::detail {

inline const char* accumulation_name(Accumulation a) {
  switch (a) {
    case Accumulation::HalfAtomic: return "half_atomic";
    case Accumulation::HalfScatter: return "half_scatter";
    case Accumulation::Full: return "full";
    default: return "auto";
  }
}

// Places the scene's given particles ([[particle]], [initial_state]) in a fresh simulation, before
// its first insertion batch (which then avoids them): through the state a checkpoint would hold,
// so they arrive with their orientations and spins in one copy, and they do not count towards
// the species' insertion counts (insertion adds its own on top). Ids 0..n-1 in the scene's order.
template <class Sim>
void place_given_particles(Sim& sim) {
  const std::vector<ParticleSpec>& given = sim.scene().particles;
  const ModelTables& t = sim.tables();
  RunState s = sim.state();  // step 0, nothing inserted, the insertion generator's seed
  const std::size_t n = given.size();
  s.particles.allocate(n);
  s.build_positions.assign(3 * n, 0.0);
  s.forces.assign(3 * n, 0.0);
  s.torques.assign(3 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const ParticleSpec& p = given[i];
    for (int d = 0; d < 3; ++d) {
      s.particles.x(i, d) = p.position[std::size_t(d)];
      s.particles.v(i, d) = p.velocity[std::size_t(d)];
      s.particles.omega(i, d) = p.angular_velocity[std::size_t(d)];
      s.build_positions[3 * i + std::size_t(d)] = p.position[std::size_t(d)];
      // Gravity acts from the first half-step on, as for an inserted particle.
      s.forces[3 * i + std::size_t(d)] = t.species[std::size_t(p.species)].mass * sim.scene().simulation.gravity[std::size_t(d)];
    }
    for (int d = 0; d < 4; ++d) s.particles.q(i, d) = p.orientation[std::size_t(d)];
    s.particles.species(i) = p.species;
    s.particles.id(i) = std::int64_t(i);
  }
  s.next_id = std::int64_t(n);
  s.inserted = 0;
  s.inserted_per_species.assign(t.species.size(), 0);
  s.history = HostContactHistory{};
  sim.restore(s);
}

template <class Real, class Exec, bool HasSQ>
class EngineImpl final : public Engine {
 public:
  EngineImpl(const Scene& s, std::string backend) : sim_(s), backend_(std::move(backend)) {}
  // A fresh start: the scene's given particles first, then the first insertion batch.
  void setup() override {
    if (!sim_.scene().particles.empty()) place_given_particles(sim_);
    sim_.setup();
  }
  void advance(std::int64_t n) override { sim_.advance(n); }
  std::int64_t advance_guarded(std::int64_t n) override { return sim_.advance_guarded(n); }
  double time() const override { return sim_.time(); }
  std::int64_t step() const override { return sim_.step_index(); }
  double drum_angle() const override { return sim_.drum_angle(); }
  std::size_t size() const override { return sim_.size(); }
  bool insertion_done() const override { return sim_.insertion_done(); }
  const StepReport& report() const override { return sim_.report(); }
  EnergyReport energy() const override { return sim_.energy(); }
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

}  // namespace tumbler::detail
