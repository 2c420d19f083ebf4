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
