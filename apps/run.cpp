// tumbler run: a scene from start (or a checkpoint) to its end time, with a live progress line,
// a log, trajectory frames, periodic atomic checkpoints, a stability guard and clean stops on
// SIGINT/SIGTERM.
#include <fmt/core.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "apps/commands.hpp"
#include "apps/scene_summary.hpp"
#include "core/error.hpp"
#include "core/version.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "io/trajectory_writer.hpp"
#include "kernels/engine/engine.hpp"
#include "kernels/engine/insertion.hpp"

namespace fs = std::filesystem;

namespace tumbler::app {
namespace {

// The scene text without the end_time line of its [simulation] table. A resume may change the
// end time (to run a finished run further, or to stop it earlier) and nothing else: any other
// difference would continue a different simulation from this state.
std::string without_end_time(const std::string& text) {
  std::istringstream in(text);
  std::string line, out, table;
  while (std::getline(in, line)) {
    const std::size_t a = line.find_first_not_of(" \t");
    if (a != std::string::npos && line[a] == '[') {
      const std::size_t b = line.find(']', a);
      table = line.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
      table.erase(0, table.find_first_not_of(" \t"));
      table.erase(table.find_last_not_of(" \t") + 1);
    } else if (table == "simulation" && a != std::string::npos && line.compare(a, 8, "end_time") == 0) {
      const std::size_t e = line.find_first_not_of(" \t", a + 8);
      if (e != std::string::npos && line[e] == '=') continue;
    }
    out += line;
    out += '\n';
  }
  return out;
}

std::atomic<int> g_signal{0};
extern "C" void on_signal(int s) { g_signal.store(s); }

class Log {
 public:
  void open(const std::string& path, bool append) { f_.open(path, append ? std::ios::app : std::ios::trunc); }
  template <class... A>
  void say(bool to_stderr, fmt::format_string<A...> f, A&&... a) {
    const std::string s = fmt::format(f, std::forward<A>(a)...);
    if (to_stderr) fmt::print(stderr, "{}\n", s);
    if (f_) { f_ << s << '\n'; f_.flush(); }
  }
 private:
  std::ofstream f_;
};

void check_output_dir(const std::string& out) {
  if (out.empty()) throw Error("--out", "no output directory given", "a directory to create or reuse, e.g. --out runs/demo");
  std::error_code ec;
  const fs::path p(out);
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) throw Error("--out " + out, "exists and is not a directory", "a directory path");
    if (access(out.c_str(), W_OK) != 0) throw Error("--out " + out, "is not writable", "a directory you can write to");
    return;
  }
  fs::path parent = p.parent_path();
  if (parent.empty()) parent = ".";
  while (!fs::exists(parent, ec) && parent.has_parent_path() && parent != parent.parent_path()) parent = parent.parent_path();
  if (!fs::is_directory(parent, ec) || access(parent.c_str(), W_OK) != 0)
    throw Error("--out " + out, "cannot be created: '" + parent.string() + "' is not a writable directory",
                "a path under a directory you can write to");
}

std::vector<io::TrajectoryWriter::Species> writer_species(const Scene& s, const ModelTables& t) {
  std::vector<io::TrajectoryWriter::Species> out;
  for (std::size_t k = 0; k < t.species.size(); ++k) {
    const auto& sp = t.species[k];
    io::TrajectoryWriter::Species w;
    w.name = t.species_names[k];
    w.material = t.material_names[sp.material];
    w.shape = s.species[k].shape;
    w.semi_axes = {sp.a, sp.b, sp.c};
    w.n1 = sp.n1;
    w.n2 = sp.n2;
    w.bounding_radius = sp.radius;
    w.mass = sp.mass;
    out.push_back(w);
  }
  return out;
}

std::string human_time(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 120) return fmt::format("{:.0f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

std::string id_list(const std::vector<std::int64_t>& ids) {
  if (ids.empty()) return "particle id unknown";
  std::string s = fmt::format("particle id{} {}", ids.size() > 1 ? "s" : "", ids[0]);
  if (ids.size() > 1) s += " (worst)";
  for (std::size_t k = 1; k < ids.size(); ++k) s += fmt::format(", {}", ids[k]);
  return s;
}

// The guard tripped: say what, where, why and what to do; write the last good state.
void report_unstable(Log& log, const Scene& scene, const std::string& scene_path, const std::string& out, const GuardReport& g,
                     const TimeScales& ts, const RunState& last_good, const std::string& last_good_path) {
  const double dt = scene.simulation.dt;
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
    io::write_checkpoint(last_good_path, last_good);
    saved = fmt::format("the last good state, step {} (t = {:g} s), is in {} (checkpoint.h5 is left as it was).\n"
                        "  Replay from it with: tumbler run {} --out {} --resume {}\n"
                        "  (resume needs the unchanged scene, end_time aside; after changing dt, start afresh)",
                        last_good.step, last_good.time, last_good_path, scene_path, out, last_good_path);
  } catch (const std::exception& e) {
    saved = fmt::format("writing the last good state (step {}) to {} failed: {}", last_good.step, last_good_path, e.what());
  }
  log.say(true,
          "tumbler: error: the run is unstable at step {} (t = {:g} s): {}, at {}.\n"
          "  Likely cause: {}.\n  Remedy: {}.\n  Saved: {}",
          g.step, g.time, what, id_list(g.particle_ids), cause, remedy, saved);
}

}  // namespace

int cmd_run(const RunOptions& o) {
  using clock = std::chrono::steady_clock;
  // From here on SIGINT/SIGTERM only set a flag: the loop writes a checkpoint and stops.
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  Scene scene = io::load_scene(o.scene);
  std::string out = o.out;
  if (out.empty() && !o.resume.empty()) out = fs::path(o.resume).parent_path().string();
  check_output_dir(out);

  RunState resumed;
  if (!o.resume.empty()) {
    resumed = io::read_checkpoint(o.resume);
    if (without_end_time(resumed.scene_text) != without_end_time(scene.source_text))
      throw Error("--resume " + o.resume, "the checkpoint was written for a different scene text than " + o.scene,
                  "resume with the scene file the run was started with, unchanged but for simulation.end_time");
    // The same end time resumes a finished run to no effect; an earlier one cannot be reached.
    if (scene.simulation.end_time < resumed.time - 0.5 * scene.simulation.dt)
      throw Error(o.scene + " [simulation] end_time", "is " + fmt::format("{:g}", scene.simulation.end_time) +
                  " s, before the checkpoint's t = " + fmt::format("{:g}", resumed.time) + " s (" + o.resume + ")",
                  "the checkpoint's end time or a later one, to run further");
    const std::string want = scene.simulation.precision == Precision::Double ? "double" : "float";
    if (!resumed.precision.empty() && resumed.precision != want)
      throw Error("--resume " + o.resume, "checkpoint precision '" + resumed.precision + "' differs from the scene's '" + want + "'");
  }

  auto engine = make_engine(scene, o.backend);
  const double dt = scene.simulation.dt;
  const double end_time = scene.simulation.end_time;
  const std::int64_t total_steps = std::int64_t(std::llround(end_time / dt));
  const double frame_every = scene.output.every_time;
  const double ckpt_every = scene.checkpoint.every_time;
  double next_frame = frame_every > 0 ? frame_every : end_time;
  double next_ckpt = ckpt_every > 0 ? ckpt_every : 1e300;

  // Setup (insertion may fail on a bad scene) happens before any file is written.
  if (o.resume.empty()) engine->setup();
  else {
    engine->restore(resumed);
    next_frame = resumed.next_frame_time;
    next_ckpt = resumed.next_checkpoint_time > 0 ? resumed.next_checkpoint_time : next_ckpt;
  }

  fs::create_directories(out);
  const std::string traj = (fs::path(out) / "trajectory.h5").string();
  const std::string ckpt = (fs::path(out) / "checkpoint.h5").string();
  // Threads the run's backend uses: one on Serial, the host's OpenMP threads otherwise.
  const int threads = engine->backend() == std::string("serial") ? 1 : Kokkos::DefaultHostExecutionSpace().concurrency();
  Log log;
  log.open((fs::path(out) / "run.log").string(), !o.resume.empty());
  log.say(false, "tumbler {} run {} backend {} precision {} threads {} accumulation {}", TUMBLER_VERSION, o.scene,
          engine->backend(), engine->precision(), threads, engine->accumulation());
  // What loading the scene found worth saying (a normalised orientation, a resized species, ...).
  for (const auto& w : scene.warnings) log.say(true, "warning: {}", w);

  // Wall time spent writing frames, checkpoints and keeping guard snapshots, reported at the end
  // so that every run states what its output cost.
  struct Spent {
    int count = 0;
    double seconds = 0;
  } frames_spent, ckpt_spent, snap_spent;
  auto timed = [](Spent& s, auto&& f) {
    const auto a = clock::now();
    f();
    s.seconds += std::chrono::duration<double>(clock::now() - a).count();
    ++s.count;
  };
  const bool output = scene.output.enabled;
  std::unique_ptr<io::TrajectoryWriter> writer;
  std::int64_t last_frame_step = -1;
  if (output) {
    if (o.resume.empty()) {
      io::TrajectoryWriter::Metadata meta;
      meta.backend = engine->backend();
      meta.precision = engine->precision();
      meta.dt = dt;
      meta.scene_text = scene.source_text;
      writer = std::make_unique<io::TrajectoryWriter>(io::TrajectoryWriter::create(traj, meta, writer_species(scene, engine->tables()), scene.drum, scene.meshes));
      timed(frames_spent, [&] { writer->write_frame(engine->host_particles(), engine->time(), engine->step(), engine->drum_angle()); });
      last_frame_step = engine->step();
    } else {
      writer = std::make_unique<io::TrajectoryWriter>(io::TrajectoryWriter::append(traj, resumed.frames_written));
    }
  }
  if (o.resume.empty()) log.say(!o.quiet, "started: {} particles, {} steps of {:g} s, output in {}", engine->size(), total_steps, dt, out);
  else log.say(!o.quiet, "resumed from {} at t = {:g} s (step {}), {} particles", o.resume, engine->time(), engine->step(), engine->size());
  if (!o.resume.empty() && resumed.scene_text != scene.source_text)
    log.say(!o.quiet, "the scene's end_time differs from the checkpoint's scene: the run now goes on to t = {:g} s", end_time);

  // The state a checkpoint holds: the engine's, plus where output and checkpoints stand.
  auto current_state = [&] {
    RunState st = engine->state();
    st.frames_written = writer ? writer->frames_written() : 0;
    st.next_frame_time = next_frame;
    st.next_checkpoint_time = next_ckpt;
    return st;
  };
  // The stability guard checks every step (kernels/engine/stepper.hpp, GuardReport); every
  // guard_every steps the run keeps the state on the host, so that a tripped guard can write
  // the last good state to last_good.h5 and leave checkpoint.h5 as it was.
  const bool guard_on = scene.numerics.guard;
  const std::int64_t guard_every = scene.numerics.guard_every;
  const std::string last_good_path = (fs::path(out) / "last_good.h5").string();
  RunState last_good;
  std::int64_t last_good_step = engine->step();
  auto keep = [&](RunState&& st) {
    last_good = std::move(st);
    last_good_step = last_good.step;
  };
  auto save = [&](const char* why) {
    if (!scene.checkpoint.enabled) return;
    RunState st;
    timed(ckpt_spent, [&] {
      st = current_state();
      io::write_checkpoint(ckpt, st);
    });
    log.say(false, "checkpoint ({}) at t = {:g} s, step {}: {}", why, engine->time(), engine->step(), ckpt);
    if (guard_on) keep(std::move(st));
  };
  if (guard_on) keep(current_state());

  // A batch that found room for only part of itself: say so once per such batch.
  std::int64_t short_batches = 0;
  const bool tty = isatty(fileno(stderr)) != 0;
  auto report_short_batch = [&] {
    const StepReport& r = engine->report();
    if (r.short_batches <= short_batches) return;
    short_batches = r.short_batches;
    if (!o.quiet && tty) fmt::print(stderr, "\n");
    log.say(!o.quiet, "insertion at t = {:g} s: the region had room for part of the batch; {} of {} particles are in, the rest "
            "follow with the next batches (insertion.every_steps)", engine->time(), r.inserted, r.to_insert);
  };
  report_short_batch();
  const auto t0 = clock::now();
  auto last_ckpt_wall = t0, last_progress = t0;
  const std::int64_t step0 = engine->step();
  double particle_steps = 0;
  const TimeScales ts = time_scales(scene, engine->tables());

  while (engine->step() < total_steps) {
    // Advance to the next event (frame, checkpoint, last-good state) in chunks short enough to
    // react to signals.
    const double next_event = std::min(next_frame, next_ckpt);
    std::int64_t to_event = std::int64_t(std::ceil((next_event - engine->time()) / dt - 1e-6));
    std::int64_t chunk = std::max<std::int64_t>(1, std::min<std::int64_t>({to_event, total_steps - engine->step(), 200}));
    if (guard_on) chunk = std::max<std::int64_t>(1, std::min(chunk, last_good_step + guard_every - engine->step()));
    const std::size_t n_before = engine->size();
    const std::int64_t done = engine->advance_guarded(chunk);
    particle_steps += double(done) * double(std::max(n_before, engine->size()));
    const StepReport& rep = engine->report();
    report_short_batch();
    if (rep.guard.trip != GuardTrip::None) {
      report_unstable(log, scene, o.scene, out, rep.guard, ts, last_good, last_good_path);
      return kExitUnstable;
    }
    const double t = engine->time();
    if (output && t >= next_frame - 0.5 * dt) {
      timed(frames_spent, [&] { writer->write_frame(engine->host_particles(), t, engine->step(), engine->drum_angle()); });
      last_frame_step = engine->step();
      while (next_frame <= t + 0.5 * dt) next_frame += frame_every > 0 ? frame_every : end_time;
    }
    const auto now = clock::now();
    const double wall = std::chrono::duration<double>(now - t0).count();
    bool ckpt_due = t >= next_ckpt - 0.5 * dt;
    if (ckpt_due) while (next_ckpt <= t + 0.5 * dt) next_ckpt += ckpt_every;
    if (std::chrono::duration<double>(now - last_ckpt_wall).count() >= scene.checkpoint.every_wall_seconds) ckpt_due = true;
    if (ckpt_due) { save("periodic"); last_ckpt_wall = now; }
    if (guard_on && engine->step() >= last_good_step + guard_every) timed(snap_spent, [&] { keep(current_state()); });
    if (o.stop_after >= 0 && wall >= o.stop_after) g_signal.store(-1);
    if (g_signal.load() != 0) {
      const int sig = g_signal.load();
      if (!ckpt_due) save(sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "stop");
      const char* by = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "--stop-after";
      if (scene.checkpoint.enabled)
        log.say(true, "\ntumbler: stopped at t = {:g} s (step {}) by {}; checkpoint written.\n  Resume with: tumbler run {} --out {} --resume {}",
                t, engine->step(), by, o.scene, out, ckpt);
      else
        log.say(true, "\ntumbler: stopped at t = {:g} s (step {}) by {}; no checkpoint: [checkpoint] enabled = false in {}", t,
                engine->step(), by, o.scene);
      return sig == SIGTERM ? 143 : kExitInterrupted;
    }
    if (!o.quiet && (std::chrono::duration<double>(now - last_progress).count() >= 1.0 || engine->step() >= total_steps)) {
      last_progress = now;
      const double rate = particle_steps / std::max(wall, 1e-9);
      const double steps_per_s = double(engine->step() - step0) / std::max(wall, 1e-9);
      const double eta = double(total_steps - engine->step()) / std::max(steps_per_s, 1e-9);
      const std::string line = fmt::format("t = {:.4f} s ({:5.1f}%)  {} particles  {:.3g} particle-steps/s  {} contacts  ETA {}",
                                           t, 100.0 * double(engine->step()) / double(total_steps), engine->size(), rate,
                                           rep.contacts + rep.wall_contacts, human_time(eta));
      if (tty) fmt::print(stderr, "\r{}   ", line);
      else fmt::print(stderr, "{}\n", line);
    }
  }
  if (!o.quiet && tty) fmt::print(stderr, "\n");
  if (output && last_frame_step != engine->step()) {
    // The last frame is the end state.
    timed(frames_spent, [&] { writer->write_frame(engine->host_particles(), engine->time(), engine->step(), engine->drum_angle()); });
  }
  save("end");
  const double wall = std::chrono::duration<double>(clock::now() - t0).count();
  log.say(true, "finished: t = {:g} s, {} steps in {:.1f} s wall, {:.3g} particle-steps/s ({} backend, {} threads, {})",
          engine->time(), engine->step() - step0, wall, particle_steps / std::max(wall, 1e-9), engine->backend(),
          threads, engine->precision());
  if (engine->report().inserted < engine->report().to_insert)
    log.say(true, "warning: only {} of the scene's {} particles were inserted by the end time; the region had room for part of {} "
            "batches (a larger insertion region or more time between batches lets them all in)",
            engine->report().inserted, engine->report().to_insert, engine->report().short_batches);
  {
    const StepReport& r = engine->report();
    log.say(true, "deepest overlaps{}: {:.2f}% between particles, {:.2f}% against walls (of the particle's size: radius, or smallest semi-axis; guard limit {:.0f}%)",
            o.resume.empty() ? "" : " since the resume", 100 * r.peak_overlap_ratio, 100 * r.peak_wall_overlap_ratio,
            100 * scene.numerics.guard_max_overlap);
  }
  {
    const StepReport& r = engine->report();
    log.say(true, "contact history at {} list rebuilds: {} touching pairs carried, {} lost{}", r.rebuilds, r.history_carried,
            r.history_lost, r.pool_overflows > 0 ? fmt::format(", {} superquadric pairs found the contact pool full (one step without a stored spring each)", r.pool_overflows) : std::string());
  }
  if (engine->superquadrics()) {
    const StepReport& r = engine->report();
    log.say(true, "superquadric contacts: {} Newton solves, {:.2f} iterations each on average, {} fallbacks to the robust path, {} unconverged (no force applied that step)",
            r.newton_solves, r.newton_solves > 0 ? double(r.newton_iterations) / double(r.newton_solves) : 0.0, r.newton_fallbacks,
            r.newton_unconverged);
  }
  {
    const auto pct = [&](const Spent& sp) { return 100.0 * sp.seconds / std::max(wall, 1e-9); };
    log.say(true, "output cost: {} frames {:.2f} s ({:.2f}% of the run), {} checkpoints {:.2f} s ({:.2f}%), {} guard snapshots {:.2f} s ({:.2f}%)",
            frames_spent.count, frames_spent.seconds, pct(frames_spent), ckpt_spent.count, ckpt_spent.seconds, pct(ckpt_spent),
            snap_spent.count, snap_spent.seconds, pct(snap_spent));
  }
  // The files this run wrote (last_good.h5 only comes with a tripped guard, which returns above).
  std::string files = output ? "trajectory.h5, trajectory.xdmf for ParaView, " : "";
  if (scene.checkpoint.enabled) files += "checkpoint.h5, ";
  log.say(true, "outputs: {} ({}run.log)", out, files);
  return kExitOk;
}

}  // namespace tumbler::app
