// A type-erased handle on a Simulation, so the command line chooses backend, precision and
// shape support at run time while every kernel stays a template (one instantiation per choice,
// compiled in kernels/engine/backends/<backend>_<precision>.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/comm.hpp"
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
  virtual std::size_t size() const = 0;  // particles of the whole run (every rank's)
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
  // The ranks the run is divided among (core/comm.hpp), given before setup() or restore(). On
  // several ranks every call that steps, restores or returns particles, a state or energies is
  // made by every rank together.
  virtual void set_comm(std::shared_ptr<const Comm> comm) = 0;
  virtual RankReport ranks() const = 0;
};

// A batch of ensemble members in one particle store (kernels/engine/members.hpp): the batch
// steps all of them; member(m) is a view of one as an Engine (its particles, ids and species as
// it has them alone, its drum, its guard, its state for a checkpoint) whose own stepping calls are
// refused.
class BatchEngine {
 public:
  virtual ~BatchEngine() = default;
  virtual void setup() = 0;
  // Every member from its own checkpoint (a member's state as member(m)->state() gives it);
  // nullptr: the member does not go on (the guard stopped it before).
  virtual void restore(const std::vector<const RunState*>& members) = 0;
  virtual void advance(std::int64_t steps) = 0;
  virtual double dt() const = 0;
  virtual double time() const = 0;
  virtual std::int64_t step() const = 0;
  virtual std::size_t size() const = 0;  // particles of every member
  virtual int members() const = 0;
  virtual std::unique_ptr<Engine> member(int m) = 0;  // the batch must outlive the view
  virtual const StepReport& report() const = 0;
  virtual std::string backend() const = 0;
  virtual std::string precision() const = 0;
  virtual std::string accumulation() const = 0;
};

// Backends compiled into this build ("serial", "openmp", "cuda").
std::vector<std::string> available_backends();
// backend: one of available_backends(), or "" for the fastest available. Precision and the shape
// kernels come from the scene: superquadric code is instantiated only if a species needs it.
// comm: the ranks (nullptr: one).
std::unique_ptr<Engine> make_engine(const Scene& scene, const std::string& backend = "", std::shared_ptr<const Comm> comm = nullptr);
// A batch of members that can share one (members.hpp; throws tumbler::Error naming what differs).
std::unique_ptr<BatchEngine> make_batch_engine(const std::vector<Scene>& members, const std::string& backend = "");

}  // namespace tumbler
