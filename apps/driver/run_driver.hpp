// The run driver: one scene from its start (or a checkpoint) to its end time, around an Engine.
// It owns the loop the engine does not: steps in chunks to the next event, trajectory frames,
// periodic atomic checkpoints, the stability guard's last good state, clean stops on a signal or
// a wall-time limit, the progress line, run.log and the closing summary. `tumbler run` parses its
// options and calls it; tests and benchmarks drive scenes through it the same way.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "core/scene.hpp"
#include "core/state.hpp"
#include "kernels/engine/engine.hpp"

namespace tumbler::io {
class TrajectoryWriter;
}

namespace tumbler::driver {

struct RunOptions {
  std::string scene;
  std::string out;
  std::string backend;      // "" = fastest available
  std::string resume;       // checkpoint path
  bool quiet = false;       // no live progress line
  double stop_after = -1;   // wall seconds; checkpoint and stop (testing, batch queues)
  int jobs = 1;             // an ensemble's members run at once (each a process on one Serial thread)
  bool batch = false;       // an ensemble's members as one batch (one store, one set of kernels)
};

// Exit codes of a run.
inline constexpr int kRunDone = 0;
inline constexpr int kRunUnstable = 3;      // the guard stopped an unstable run
inline constexpr int kRunInterrupted = 130; // SIGINT or --stop-after (SIGTERM: 143)

// SIGINT and SIGTERM from here on only ask the running driver to stop (it writes a checkpoint).
void install_stop_signals();
// The signal that asked for a stop since then (SIGINT, SIGTERM), or 0.
int stop_signal();

// run.log, and stderr for what the user must see.
class RunLog {
 public:
  void open(const std::string& path, bool append) { f_.open(path, append ? std::ios::app : std::ios::trunc); }
  // A rank other than the first says nothing: the first speaks for the run.
  void mute() { muted_ = true; }
  template <class... A>
  void say(bool to_stderr, fmt::format_string<A...> f, A&&... a) {
    if (muted_) return;
    const std::string s = fmt::format(f, std::forward<A>(a)...);
    if (to_stderr) fmt::print(stderr, "{}\n", s);
    if (f_) { f_ << s << '\n'; f_.flush(); }
  }

 private:
  std::ofstream f_;
  bool muted_ = false;
};

class RunDriver {
 public:
  // Loads the scene, checks a resume against it, makes the engine and sets it up or restores it;
  // throws tumbler::Error (nothing is written before the set-up succeeds).
  explicit RunDriver(const RunOptions& o);
  ~RunDriver();
  // The run to its end time (or a stop); returns the exit code (kRunDone, kRunUnstable, 130, 143).
  int run();
  const Engine& engine() const { return *engine_; }
  const std::string& out_dir() const { return out_; }

  // A member of a batch (apps/driver/batch_runner.hpp), whose steps the batch takes: the scene
  // loaded and a resume checked as above, but no engine of its own until attach() gives it the
  // member's view (set up, or restored from resumed_state()). Then begin(), after every advance
  // of the batch after_steps() (frames, checkpoints, the guard, a stop: -1 to go on, else the
  // exit code), finish() at the end time, or stop_now() when the batch stops.
  RunDriver(const RunOptions& o, bool in_batch);
  const RunState* resumed_state() const { return o_.resume.empty() ? nullptr : &resumed_; }
  const Scene& scene() const { return scene_; }
  void attach(std::unique_ptr<Engine> member);
  void begin();
  int after_steps(std::int64_t done, std::size_t particles_before);
  int finish();
  int stop_now(bool by_wall_time) { return stop(false, by_wall_time); }
  bool at_end() const { return engine_->step() >= total_steps_; }
  // Steps to this run's next event (frame, checkpoint, last-good state), at most 200.
  std::int64_t next_chunk() const;

 private:
  struct Spent {
    int count = 0;
    double seconds = 0;
  };
  using clock = std::chrono::steady_clock;
  template <class F>
  void timed(Spent& s, F&& f) {
    const auto a = clock::now();
    f();
    s.seconds += std::chrono::duration<double>(clock::now() - a).count();
    ++s.count;
  }

  void load_resume();
  void open_outputs();
  RunState current_state() const;
  void save(const char* why);
  void keep_last_good(RunState&& st);
  void report_short_batch();
  void configure();
  void write_frame_if_due();
  void write_frame();
  bool checkpoint_if_due(clock::time_point now);
  int stop(bool ckpt_written, bool by_wall_time);
  void progress(clock::time_point now);
  void write_last_frame();
  void summary();
  void report_unstable(const GuardReport& g);

  RunOptions o_;
  Scene scene_;
  std::string out_, traj_path_, ckpt_path_, last_good_path_;
  RunState resumed_;
  std::unique_ptr<Engine> engine_;
  std::unique_ptr<io::TrajectoryWriter> writer_;
  RunLog log_;
  double dt_ = 0, end_time_ = 0, frame_every_ = 0, ckpt_every_ = 0, next_frame_ = 0, next_ckpt_ = 0;
  std::int64_t total_steps_ = 0, last_frame_step_ = -1, last_good_step_ = 0, short_batches_ = 0, step0_ = 0;
  RunState last_good_;
  Spent frames_spent_, ckpt_spent_, snap_spent_;
  clock::time_point t0_, last_ckpt_wall_, last_progress_;
  double particle_steps_ = 0;
  int threads_ = 1;
  bool tty_ = false;
  bool in_batch_ = false;  // a batch's member: what a run alone prints goes to its run.log only
  // The run's ranks (core/comm.hpp): every rank steps, gathers and decides alike; the first alone
  // writes the trajectory, the checkpoints, run.log and the progress line.
  std::shared_ptr<const Comm> comm_ = single_rank();
  bool root_ = true;
  bool frames_on_ = false;
  std::int64_t frames_written_ = 0;
};

}  // namespace tumbler::driver
