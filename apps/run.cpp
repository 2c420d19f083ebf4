// tumbler run: a scene from start (or a checkpoint) to its end time through the run driver
// (apps/driver/run_driver.hpp): live progress line, log, trajectory frames, periodic atomic
// checkpoints, the stability guard and clean stops on SIGINT/SIGTERM.
#include "apps/commands.hpp"
#include "apps/driver/run_driver.hpp"

namespace tumbler::app {

int cmd_run(const RunOptions& o) {
  // From here on SIGINT/SIGTERM only set a flag: the driver writes a checkpoint and stops.
  driver::install_stop_signals();
  driver::RunDriver run(o);
  return run.run();
}

}  // namespace tumbler::app
