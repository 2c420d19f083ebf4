// What a run says when it ends: the summary of a finished run, and the report of an unstable one
// (what tripped the guard, the likely cause, the remedy and where the last good state is).
#include <algorithm>
#include <cmath>

#include "apps/driver/run_driver.hpp"
#include "apps/driver/scene_summary.hpp"
#include "io/checkpoint.hpp"

namespace tumbler::driver {
namespace {

std::string id_list(const std::vector<std::int64_t>& ids) {
  if (ids.empty()) return "particle id unknown";
  std::string s = fmt::format("particle id{} {}", ids.size() > 1 ? "s" : "", ids[0]);
  if (ids.size() > 1) s += " (worst)";
  for (std::size_t k = 1; k < ids.size(); ++k) s += fmt::format(", {}", ids[k]);
  return s;
}

}  // namespace

// The guard tripped: say what, where, why and what to do; write the last good state.
void RunDriver::report_unstable(const GuardReport& g) {
  const Scene& scene = scene_;
  const app::TimeScales ts = app::time_scales(scene_, engine_->tables());
  const RunState& last_good = last_good_;
  const std::string& last_good_path = last_good_path_;
  const std::string& scene_path = o_.scene;
  const std::string& out = out_;
  RunLog& log = log_;
  const double dt = dt_;
  const double lim = scene.numerics.guard_max_overlap;
  std::string what;
  switch (g.trip) {
    case GuardTrip::NonFinite: what = fmt::format("{} particle{} non-finite velocities", g.nonfinite, g.nonfinite > 1 ? "s have" : " has"); break;
    case GuardTrip::Speed:
      what = fmt::format("a particle moves at {:.3g} m/s, more than {:g} times the {:.3g} m/s that free fall across the scene, "
                         "the drum's wall speed and the insertion speed can give (numerics.guard_speed_factor): the energy is blowing up",
                         g.max_speed, scene.numerics.guard_speed_factor, g.speed_limit / scene.numerics.guard_speed_factor);
      break;
    case GuardTrip::Overlap:
      what = fmt::format("an overlap of {:.1f}% of the smaller particle's size (limit {:.0f}%; size = radius, or smallest semi-axis)", 100 * g.overlap_ratio, 100 * lim);
      break;
    default:
      what = fmt::format("a wall overlap of {:.1f}% of the particle's size (limit {:.0f}%; size = radius, or smallest semi-axis)", 100 * g.wall_overlap_ratio, 100 * lim);
      break;
  }
  const bool dt_small = dt <= 0.2 * ts.rayleigh && dt <= ts.hertz / 20;
  const bool overlap = g.trip == GuardTrip::Overlap || g.trip == GuardTrip::WallOverlap;
  std::string cause, remedy;
  if (!dt_small) {
    cause = fmt::format("the time step {:g} s is too large for the contact stiffness ({:.2f} of the Rayleigh time {:.3g} s, {:.2g} of "
                        "the Hertz contact time {:.3g} s){}",
                        dt, dt / ts.rayleigh, ts.rayleigh, dt / ts.hertz, ts.hertz, overlap ? "" : ": explicit integration gains energy");
    remedy = fmt::format("use dt <= {:.3g} s (the smaller of 0.2 T_R and t_c / 20) or a softer youngs_modulus",
                         std::min(0.2 * ts.rayleigh, ts.hertz / 20));
  } else if (overlap) {
    cause = fmt::format("the particles are too soft for their impact speed (the time step is fine: {:.2f} T_R); the Hertz overlap "
                        "grows as v^0.8 / E^0.4",
                        dt / ts.rayleigh);
    remedy = "use a stiffer youngs_modulus (with the smaller dt that tumbler check suggests), lower insertion heights or velocities, "
             "or allow more with numerics.guard_max_overlap";
  } else {
    cause = fmt::format("the time step is fine ({:.2f} T_R), so particles were likely inserted overlapping or a contact went wrong",
                        dt / ts.rayleigh);
    remedy = fmt::format("check the insertion region and speed; if the speed is physical, raise numerics.guard_speed_factor; a smaller "
                         "dt (e.g. {:.3g} s) shows whether the step is to blame",
                         0.5 * dt);
  }
  std::string saved;
  try {
    if (root_) io::write_checkpoint(last_good_path, last_good);
    saved = fmt::format("the last good state, step {} (t = {:g} s), is in {} (checkpoint.h5 is left as it was).\n"
                        "  Replay from it with: tumbler run {} --out {} --resume {}\n"
                        "  (resume needs the unchanged scene, end_time aside; after changing dt, start afresh)",
                        last_good.step, last_good.time, last_good_path, scene_path, out, last_good_path);
  } catch (const std::exception& e) {
    saved = fmt::format("writing the last good state (step {}) to {} failed: {}", last_good.step, last_good_path, e.what());
  }
  log.say(!in_batch_,
          "tumbler: error: the run is unstable at step {} (t = {:g} s): {}, at {}.\n"
          "  Likely cause: {}.\n  Remedy: {}.\n  Saved: {}",
          g.step, g.time, what, id_list(g.particle_ids), cause, remedy, saved);
}


void RunDriver::summary() {
  const double wall = std::chrono::duration<double>(clock::now() - t0_).count();
  log_.say(!in_batch_, "finished: t = {:g} s, {} steps in {:.1f} s wall, {:.3g} particle-steps/s ({} backend, {} threads, {})",
          engine_->time(), engine_->step() - step0_, wall, particle_steps_ / std::max(wall, 1e-9), engine_->backend(),
          threads_, engine_->precision());
  if (engine_->report().inserted < engine_->report().to_insert)
    log_.say(!in_batch_, "warning: only {} of the scene's {} particles were inserted by the end time; the region had room for part of {} "
            "batches (a larger insertion region or more time between batches lets them all in)",
            engine_->report().inserted, engine_->report().to_insert, engine_->report().short_batches);
  {
    const StepReport& r = engine_->report();
    log_.say(!in_batch_, "deepest overlaps{}: {:.2f}% between particles, {:.2f}% against walls (of the particle's size: radius, or smallest semi-axis; guard limit {:.0f}%)",
            o_.resume.empty() ? "" : " since the resume", 100 * r.peak_overlap_ratio, 100 * r.peak_wall_overlap_ratio,
            100 * scene_.numerics.guard_max_overlap);
  }
  {
    const StepReport& r = engine_->report();
    log_.say(!in_batch_, "contact history at {} list rebuilds: {} touching pairs carried, {} lost{}", r.rebuilds, r.history_carried,
            r.history_lost, r.pool_overflows > 0 ? fmt::format(", {} superquadric pairs found the contact pool full (one step without a stored spring each)", r.pool_overflows) : std::string());
  }
  if (engine_->superquadrics()) {
    const StepReport& r = engine_->report();
    log_.say(!in_batch_, "superquadric contacts: {} Newton solves, {:.2f} iterations each on average, {} fallbacks to the robust path, {} unconverged (no force applied that step)",
            r.newton_solves, r.newton_solves > 0 ? double(r.newton_iterations) / double(r.newton_solves) : 0.0, r.newton_fallbacks,
            r.newton_unconverged);
    if (r.contact_reuses > 0)
      log_.say(!in_batch_, "superquadric contact reuse: {} touching-pair evaluations carried their last solve instead of solving",
               r.contact_reuses);
  }
  {
    const auto pct = [&](const Spent& sp) { return 100.0 * sp.seconds / std::max(wall, 1e-9); };
    log_.say(!in_batch_, "output cost: {} frames {:.2f} s ({:.2f}% of the run), {} checkpoints {:.2f} s ({:.2f}%), {} guard snapshots {:.2f} s ({:.2f}%)",
            frames_spent_.count, frames_spent_.seconds, pct(frames_spent_), ckpt_spent_.count, ckpt_spent_.seconds, pct(ckpt_spent_),
            snap_spent_.count, snap_spent_.seconds, pct(snap_spent_));
  }
  // The files this run wrote (last_good.h5 only comes with a tripped guard, which returns above).
  std::string files = scene_.output.enabled ? "trajectory.h5, trajectory.xdmf for ParaView, " : "";
  if (scene_.checkpoint.enabled) files += "checkpoint.h5, ";
  log_.say(!in_batch_, "outputs: {} ({}run.log)", out_, files);
}

}  // namespace tumbler::driver
