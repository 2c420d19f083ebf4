// A type-erased handle on a Simulation, so the command line chooses backend, precision and
// shape support at run time while every kernel stays a template (one instantiation per choice,
// compiled in kernels/engine/backends/<backend>_<precision>.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/scene.hpp"
#include "core/state.hpp"
#include "kernels/engine/reports.hpp"

namespace tumbler {

class Engine {
 public:
  virtual ~Engine() = default;
  // A fresh start: the scene's given particles, the first insertion batch, the initial forces.
  virtual void setup() = 0;
  virtual void advance(std::int64_t steps) = 0;
  // Stops after the step at which the stability guard trips (report().guard); returns the
  // steps taken.
  virtual std::int64_t advance_guarded(std::int64_t steps) = 0;
  // The time step (s): the engine owns it; callers count steps with it.
  virtual double dt() const = 0;
  virtual double time() const = 0;
  virtual std::int64_t step() const = 0;
  virtual double drum_angle() const = 0;
  virtual std::size_t size() const = 0;
  virtual bool insertion_done() const = 0;
  virtual const StepReport& report() const = 0;
  virtual EnergyReport energy() const = 0;
  virtual HostParticles host_particles() const = 0;
  virtual RunState state() const = 0;
  virtual void restore(const RunState& s) = 0;
  virtual const ModelTables& tables() const = 0;
  virtual double skin() const = 0;
  virtual double cell_size() const = 0;
  virtual std::string backend() const = 0;
  virtual std::string precision() const = 0;
  virtual bool superquadrics() const = 0;
  virtual std::string accumulation() const = 0;
};

// Backends compiled into this build ("serial", "openmp", "cuda").
std::vector<std::string> available_backends();
// backend: one of available_backends(), or "" for the fastest available. Precision and the shape
// kernels come from the scene: superquadric code is instantiated only if a species needs it.
std::unique_ptr<Engine> make_engine(const Scene& scene, const std::string& backend = "");

}  // namespace tumbler
