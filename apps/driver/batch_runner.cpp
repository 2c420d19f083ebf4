#include "apps/driver/batch_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <unistd.h>

#include <fmt/core.h>

#include "core/error.hpp"

namespace tumbler::driver {

int run_batch(std::vector<BatchMember>& members, const std::string& backend, bool quiet) {
  using clock = std::chrono::steady_clock;
  const std::size_t M = members.size();
  std::vector<std::unique_ptr<RunDriver>> drivers;
  std::vector<Scene> scenes;
  for (BatchMember& m : members) {
    drivers.push_back(std::make_unique<RunDriver>(m.run, true));
    scenes.push_back(drivers.back()->scene());
  }
  std::unique_ptr<BatchEngine> batch = make_batch_engine(scenes, backend);
  // A resume: every member from its own checkpoint. A member whose checkpoint is older than the
  // others' stopped earlier (the guard) and does not go on.
  std::vector<const RunState*> states(M, nullptr);
  std::int64_t latest = -1;
  bool resuming = false;
  for (std::size_t m = 0; m < M; ++m) {
    states[m] = drivers[m]->resumed_state();
    if (states[m]) { resuming = true; latest = std::max(latest, states[m]->step); }
  }
  std::vector<char> going(M, 1);
  if (resuming) {
    for (std::size_t m = 0; m < M; ++m) {
      if (states[m] && states[m]->step == latest) continue;
      fmt::print(stderr, "batch: {} does not go on: {} (its run.log says why it stopped)\n", members[m].name,
                 states[m] ? fmt::format("its checkpoint is at step {}, the others' at step {}", states[m]->step, latest)
                           : std::string("it has no checkpoint"));
      states[m] = nullptr;
      going[m] = 0;
      members[m].exit_code = kRunUnstable;
    }
    batch->restore(states);
  } else {
    batch->setup();
  }
  for (std::size_t m = 0; m < M; ++m) {
    if (!going[m]) continue;
    drivers[m]->attach(batch->member(int(m)));
    drivers[m]->begin();
  }
  const bool tty = isatty(fileno(stderr)) != 0;
  const auto t0 = clock::now();
  auto last_line = t0;
  const std::int64_t step0 = batch->step();
  double particle_steps = 0;
  int stop_code = 0;
  const auto live = [&] {
    std::size_t k = 0;
    for (std::size_t m = 0; m < M; ++m) k += going[m] ? 1 : 0;
    return k;
  };
  while (live() > 0) {
    bool all_at_end = true;
    std::int64_t chunk = std::numeric_limits<std::int64_t>::max();
    for (std::size_t m = 0; m < M; ++m) {
      if (!going[m]) continue;
      all_at_end = all_at_end && drivers[m]->at_end();
      chunk = std::min(chunk, drivers[m]->next_chunk());
    }
    if (all_at_end) break;
    std::vector<std::size_t> before(M, 0);
    for (std::size_t m = 0; m < M; ++m) if (going[m]) before[m] = drivers[m]->engine().size();
    const std::size_t n_before = batch->size();
    batch->advance(chunk);
    particle_steps += double(chunk) * double(std::max(n_before, batch->size()));
    for (std::size_t m = 0; m < M && stop_code == 0; ++m) {
      if (!going[m]) continue;
      const int rc = drivers[m]->after_steps(chunk, before[m]);
      if (rc < 0) continue;
      members[m].exit_code = rc;
      going[m] = 0;
      if (rc == kRunUnstable) {
        const GuardReport& g = drivers[m]->engine().report().guard;
        fmt::print(stderr, "{}batch: {} stopped by the stability guard at step {} (t = {:g} s); its run.log says why; the others go on\n",
                   tty && !quiet ? "\n" : "", members[m].name, g.step, g.time);
      } else {
        stop_code = rc;  // a stop: every member stops at this step with its checkpoint
      }
    }
    if (stop_code != 0) {
      const bool by_wall = stop_signal() == 0;
      for (std::size_t m = 0; m < M; ++m) {
        if (!going[m]) continue;
        members[m].exit_code = drivers[m]->stop_now(by_wall);
        going[m] = 0;
      }
      if (!quiet && tty) fmt::print(stderr, "\n");
      fmt::print(stderr, "batch: stopped at t = {:g} s (step {}), every member with its checkpoint\n", batch->time(), batch->step());
      return stop_code;
    }
    const auto now = clock::now();
    if (!quiet && std::chrono::duration<double>(now - last_line).count() >= 1.0) {
      last_line = now;
      const double wall = std::chrono::duration<double>(now - t0).count();
      const std::string line = fmt::format("batch: t = {:.4f} s  {} members going  {} particles  {:.3g} particle-steps/s  {:.0f} steps/s",
                                           batch->time(), live(), batch->size(), particle_steps / std::max(wall, 1e-9),
                                           double(batch->step() - step0) / std::max(wall, 1e-9));
      if (tty) fmt::print(stderr, "\r{}   ", line);
      else fmt::print(stderr, "{}\n", line);
    }
  }
  if (!quiet && tty) fmt::print(stderr, "\n");
  for (std::size_t m = 0; m < M; ++m) {
    if (!going[m]) continue;
    members[m].exit_code = drivers[m]->finish();
  }
  const double wall = std::chrono::duration<double>(clock::now() - t0).count();
  fmt::print(stderr, "batch: {} members, {} steps in {:.1f} s wall, {:.3g} particle-steps/s ({} backend, {}, accumulation {})\n", M,
             batch->step() - step0, wall, particle_steps / std::max(wall, 1e-9), batch->backend(), batch->precision(),
             batch->accumulation());
  for (const BatchMember& m : members)
    if (m.exit_code == kRunUnstable) return kRunUnstable;
  return kRunDone;
}

}  // namespace tumbler::driver
