#include "apps/driver/run_driver.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include <Kokkos_Core.hpp>

#include "core/error.hpp"
#include "core/version.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_identity.hpp"
#include "io/scene_reader.hpp"
#include "io/trajectory_writer.hpp"

namespace fs = std::filesystem;

namespace tumbler::driver {
namespace {

std::atomic<int> g_stop{0};  // the signal that asked for a stop
extern "C" void on_signal(int s) { g_stop.store(s); }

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

}  // namespace

int stop_signal() { return g_stop.load(); }

void install_stop_signals() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

RunDriver::~RunDriver() = default;

RunDriver::RunDriver(const RunOptions& o) : RunDriver(o, false) {
  comm_ = world();
  root_ = comm_->rank() == 0;
  if (!root_) log_.mute();
  engine_ = make_engine(scene_, o_.backend, comm_->size() > 1 ? comm_ : nullptr);
  configure();
  // Set-up (insertion may fail on a bad scene) happens before any file is written.
  if (o_.resume.empty()) engine_->setup();
  else engine_->restore(resumed_);
}

RunDriver::RunDriver(const RunOptions& o, bool in_batch) : o_(o), in_batch_(in_batch) {
  scene_ = io::load_scene(o_.scene);
  out_ = o_.out;
  if (out_.empty() && !o_.resume.empty()) out_ = fs::path(o_.resume).parent_path().string();
  check_output_dir(out_);
  if (!o_.resume.empty()) load_resume();
}

void RunDriver::attach(std::unique_ptr<Engine> member) {
  engine_ = std::move(member);
  configure();
}

// The run's clock and schedule from its engine (and a resumed checkpoint).
void RunDriver::configure() {
  dt_ = engine_->dt();
  end_time_ = scene_.simulation.end_time;
  total_steps_ = std::int64_t(std::llround(end_time_ / dt_));
  frame_every_ = scene_.output.every_time;
  ckpt_every_ = scene_.checkpoint.every_time;
  next_frame_ = frame_every_ > 0 ? frame_every_ : end_time_;
  next_ckpt_ = ckpt_every_ > 0 ? ckpt_every_ : 1e300;
  if (!o_.resume.empty()) {
    next_frame_ = resumed_.next_frame_time;
    next_ckpt_ = resumed_.next_checkpoint_time > 0 ? resumed_.next_checkpoint_time : next_ckpt_;
  }
}

void RunDriver::load_resume() {
  resumed_ = io::read_checkpoint(o_.resume);
  if (!io::same_scene_but_end_time(resumed_.scene_text, scene_.source_text))
    throw Error("--resume " + o_.resume, "the checkpoint was written for a different scene text than " + o_.scene,
                "resume with the scene file the run was started with, unchanged but for simulation.end_time");
  // The same end time resumes a finished run to no effect; an earlier one cannot be reached.
  if (scene_.simulation.end_time < resumed_.time - 0.5 * scene_.simulation.dt)
    throw Error(o_.scene + " [simulation] end_time", "is " + fmt::format("{:g}", scene_.simulation.end_time) +
                " s, before the checkpoint's t = " + fmt::format("{:g}", resumed_.time) + " s (" + o_.resume + ")",
                "the checkpoint's end time or a later one, to run further");
  const std::string want = scene_.simulation.precision == Precision::Double ? "double" : "float";
  if (!resumed_.precision.empty() && resumed_.precision != want)
    throw Error("--resume " + o_.resume, "checkpoint precision '" + resumed_.precision + "' differs from the scene's '" + want + "'");
}

// run.log, the trajectory (created, or reopened after a resume) and its first frame.
void RunDriver::open_outputs() {
  if (root_) fs::create_directories(out_);
  traj_path_ = (fs::path(out_) / "trajectory.h5").string();
  ckpt_path_ = (fs::path(out_) / "checkpoint.h5").string();
  last_good_path_ = (fs::path(out_) / "last_good.h5").string();
  // Threads the run's backend uses: one on Serial, the host's OpenMP threads otherwise.
  threads_ = engine_->backend() == std::string("serial") ? 1 : Kokkos::DefaultHostExecutionSpace().concurrency();
  if (root_) log_.open((fs::path(out_) / "run.log").string(), !o_.resume.empty());
  log_.say(false, "tumbler {} run {} backend {} precision {} threads {} accumulation {}", TUMBLER_VERSION, o_.scene,
           engine_->backend(), engine_->precision(), threads_, engine_->accumulation());
  if (comm_->size() > 1) log_.say(false, "ranks: {}", comm_->describe());
  // What loading the scene found worth saying (a normalised orientation, a resized species, ...).
  for (const auto& w : scene_.warnings) log_.say(!in_batch_, "warning: {}", w);
  frames_on_ = scene_.output.enabled;
  if (frames_on_) {
    if (o_.resume.empty()) {
      io::TrajectoryWriter::Metadata meta;
      meta.backend = engine_->backend();
      meta.precision = engine_->precision();
      meta.dt = dt_;
      meta.scene_text = scene_.source_text;
      if (root_)
        writer_ = std::make_unique<io::TrajectoryWriter>(
            io::TrajectoryWriter::create(traj_path_, meta, writer_species(scene_, engine_->tables()), scene_.drum, scene_.meshes));
      frames_written_ = 0;
      write_frame();
      last_frame_step_ = engine_->step();
    } else {
      if (root_) writer_ = std::make_unique<io::TrajectoryWriter>(io::TrajectoryWriter::append(traj_path_, resumed_.frames_written));
      frames_written_ = resumed_.frames_written;
    }
  }
  if (o_.resume.empty())
    log_.say(!o_.quiet, "started: {} particles, {} steps of {:g} s, output in {}", engine_->size(), total_steps_, dt_, out_);
  else
    log_.say(!o_.quiet, "resumed from {} at t = {:g} s (step {}), {} particles", o_.resume, engine_->time(), engine_->step(), engine_->size());
  if (!o_.resume.empty() && resumed_.scene_text != scene_.source_text)
    log_.say(!o_.quiet, "the scene's end_time differs from the checkpoint's scene: the run now goes on to t = {:g} s", end_time_);
}

// The state a checkpoint holds: the engine's, plus where output and checkpoints stand.
RunState RunDriver::current_state() const {
  RunState st = engine_->state();
  st.frames_written = frames_on_ ? frames_written_ : 0;
  st.next_frame_time = next_frame_;
  st.next_checkpoint_time = next_ckpt_;
  return st;
}

// The stability guard checks every step (kernels/engine/reports.hpp, GuardReport); every
// guard_every steps the run keeps the state on the host, so that a tripped guard can write the
// last good state to last_good.h5 and leave checkpoint.h5 as it was.
void RunDriver::keep_last_good(RunState&& st) {
  last_good_ = std::move(st);
  last_good_step_ = last_good_.step;
}

void RunDriver::save(const char* why) {
  if (!scene_.checkpoint.enabled) return;
  RunState st;
  timed(ckpt_spent_, [&] {
    st = current_state();
    if (root_) io::write_checkpoint(ckpt_path_, st);
  });
  log_.say(false, "checkpoint ({}) at t = {:g} s, step {}: {}", why, engine_->time(), engine_->step(), ckpt_path_);
  if (scene_.numerics.guard) keep_last_good(std::move(st));
}

// A batch that found room for only part of itself: said once per such batch.
void RunDriver::report_short_batch() {
  const StepReport& r = engine_->report();
  if (r.short_batches <= short_batches_) return;
  short_batches_ = r.short_batches;
  if (!o_.quiet && tty_ && root_) fmt::print(stderr, "\n");
  log_.say(!o_.quiet, "insertion at t = {:g} s: the region had room for part of the batch; {} of {} particles are in, the rest "
           "follow with the next batches (insertion.every_steps)", engine_->time(), r.inserted, r.to_insert);
}

// Steps to the next event (frame, checkpoint, last-good state), in chunks short enough to react
// to signals.
std::int64_t RunDriver::next_chunk() const {
  const double next_event = std::min(next_frame_, next_ckpt_);
  const std::int64_t to_event = std::int64_t(std::ceil((next_event - engine_->time()) / dt_ - 1e-6));
  std::int64_t chunk = std::max<std::int64_t>(1, std::min<std::int64_t>({to_event, total_steps_ - engine_->step(), 200}));
  if (scene_.numerics.guard)
    chunk = std::max<std::int64_t>(1, std::min(chunk, last_good_step_ + scene_.numerics.guard_every - engine_->step()));
  return chunk;
}

// A frame: the particles (gathered from every rank), written by the first.
void RunDriver::write_frame() {
  timed(frames_spent_, [&] {
    const HostParticles h = engine_->host_particles();
    if (writer_) writer_->write_frame(in_id_order(h), engine_->time(), engine_->step(), engine_->drum_angle());
  });
  ++frames_written_;
}

void RunDriver::write_frame_if_due() {
  const double t = engine_->time();
  if (!frames_on_ || t < next_frame_ - 0.5 * dt_) return;
  write_frame();
  last_frame_step_ = engine_->step();
  while (next_frame_ <= t + 0.5 * dt_) next_frame_ += frame_every_ > 0 ? frame_every_ : end_time_;
}

// A periodic checkpoint by simulated time or by wall time; returns whether one was written.
bool RunDriver::checkpoint_if_due(clock::time_point now) {
  const double t = engine_->time();
  bool due = t >= next_ckpt_ - 0.5 * dt_;
  if (due) while (next_ckpt_ <= t + 0.5 * dt_) next_ckpt_ += ckpt_every_;
  bool by_wall = std::chrono::duration<double>(now - last_ckpt_wall_).count() >= scene_.checkpoint.every_wall_seconds;
  if (comm_->size() > 1) by_wall = comm_->any(by_wall && root_);  // the first rank's clock decides for all
  if (by_wall) due = true;
  if (due) { save("periodic"); last_ckpt_wall_ = now; }
  return due;
}

// A requested stop: a checkpoint (unless one was just written) and how to resume.
int RunDriver::stop(bool ckpt_written, bool by_wall_time) {
  const int sig = by_wall_time ? -1 : g_stop.load();
  const double t = engine_->time();
  if (!ckpt_written) save(sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "stop");
  const char* by = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "--stop-after";
  if (scene_.checkpoint.enabled)
    log_.say(!in_batch_, "\ntumbler: stopped at t = {:g} s (step {}) by {}; checkpoint written.\n  Resume with: tumbler run {} --out {} --resume {}",
             t, engine_->step(), by, o_.scene, out_, ckpt_path_);
  else
    log_.say(!in_batch_, "\ntumbler: stopped at t = {:g} s (step {}) by {}; no checkpoint: [checkpoint] enabled = false in {}", t,
             engine_->step(), by, o_.scene);
  return sig == SIGTERM ? 143 : kRunInterrupted;
}

void RunDriver::progress(clock::time_point now) {
  if (o_.quiet || !root_ || (std::chrono::duration<double>(now - last_progress_).count() < 1.0 && engine_->step() < total_steps_)) return;
  last_progress_ = now;
  const double wall = std::chrono::duration<double>(now - t0_).count();
  const double rate = particle_steps_ / std::max(wall, 1e-9);
  const double steps_per_s = double(engine_->step() - step0_) / std::max(wall, 1e-9);
  const double eta = double(total_steps_ - engine_->step()) / std::max(steps_per_s, 1e-9);
  const StepReport& rep = engine_->report();
  const std::string line = fmt::format("t = {:.4f} s ({:5.1f}%)  {} particles  {:.3g} particle-steps/s  {} contacts  ETA {}",
                                       engine_->time(), 100.0 * double(engine_->step()) / double(total_steps_), engine_->size(), rate,
                                       rep.contacts + rep.wall_contacts, human_time(eta));
  if (tty_) fmt::print(stderr, "\r{}   ", line);
  else fmt::print(stderr, "{}\n", line);
}

int RunDriver::run() {
  begin();
  while (engine_->step() < total_steps_) {
    const std::size_t n_before = engine_->size();
    const std::int64_t done = engine_->advance_guarded(next_chunk());
    const int rc = after_steps(done, n_before);
    if (rc >= 0) return rc;
  }
  return finish();
}

void RunDriver::begin() {
  open_outputs();
  if (scene_.numerics.guard) keep_last_good(current_state());
  last_good_step_ = engine_->step();
  tty_ = isatty(fileno(stderr)) != 0;
  report_short_batch();
  t0_ = clock::now();
  last_ckpt_wall_ = last_progress_ = t0_;
  step0_ = engine_->step();
}

int RunDriver::after_steps(std::int64_t done, std::size_t n_before) {
  particle_steps_ += double(done) * double(std::max(n_before, engine_->size()));
  report_short_batch();
  if (engine_->report().guard.trip != GuardTrip::None) {
    report_unstable(engine_->report().guard);
    return kRunUnstable;
  }
  write_frame_if_due();
  const auto now = clock::now();
  const bool ckpt_written = checkpoint_if_due(now);
  if (scene_.numerics.guard && engine_->step() >= last_good_step_ + scene_.numerics.guard_every)
    timed(snap_spent_, [&] { keep_last_good(current_state()); });
  bool wall_stop = o_.stop_after >= 0 && std::chrono::duration<double>(now - t0_).count() >= o_.stop_after;
  if (comm_->size() > 1) {
    // A signal reaches the ranks at different steps, a wall clock differs between them: the stop
    // is decided for all (the first rank's clock, any rank's signal).
    double want[2] = {wall_stop && root_ ? 1.0 : 0.0, double(g_stop.load())};
    comm_->max(want, 2);
    wall_stop = want[0] > 0.5;
    if (want[1] > 0) g_stop.store(int(want[1]));
  }
  if (wall_stop || g_stop.load() != 0) return stop(ckpt_written, wall_stop);
  progress(now);
  return -1;
}

int RunDriver::finish() {
  if (!o_.quiet && tty_ && root_) fmt::print(stderr, "\n");
  write_last_frame();
  save("end");
  writer_.reset();  // the trajectory complete and closed: readable by anyone
  summary();
  return kRunDone;
}

// The last frame is the end state.
void RunDriver::write_last_frame() {
  if (!frames_on_ || last_frame_step_ == engine_->step()) return;
  write_frame();
}

}  // namespace tumbler::driver
