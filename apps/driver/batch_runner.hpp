// An ensemble's members as one batch (kernels/engine/members.hpp): one particle store, one set
// of kernels for all members, a RunDriver per member around its view of the batch. Each member
// writes what it writes alone, into its own folder: trajectory.h5, run.log, checkpoint.h5 (which
// resumes the batch, or the member alone), last_good.h5 if the guard stops it. The batch steps
// to the nearest of the members' next events; a member the guard stops leaves the store while
// the others go on; a stop (SIGINT, SIGTERM, --stop-after) checkpoints every member at the same
// step, and `--resume` gives every member its own checkpoint back.
#pragma once

#include <string>
#include <vector>

#include "apps/driver/run_driver.hpp"

namespace tumbler::driver {

struct BatchMember {
  RunOptions run;    // the member's scene, folder and (on a resume) checkpoint
  std::string name;  // for messages (member_NNN)
  int exit_code = -1;
};

// Runs the members to their end time (or a stop). Returns kRunDone, kRunUnstable (some member
// stopped by the guard; the others finished) or the stop's code (130, 143); each member's own
// code in exit_code. backend: the batch's ("" = the fastest).
int run_batch(std::vector<BatchMember>& members, const std::string& backend, bool quiet);

}  // namespace tumbler::driver
