// tumbler check: validates a scene and prints what a user needs before a long run.
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "apps/commands.hpp"
#include "kernels/engine/decomposition.hpp"
#include "apps/driver/scene_summary.hpp"
#include "core/error.hpp"
#include "io/ensemble.hpp"
#include "io/initial_state.hpp"
#include "io/scene_reader.hpp"
#include "kernels/engine/engine.hpp"
#include "kernels/engine/insertion.hpp"

namespace tumbler::app {

namespace {
// An ensemble's members: how they were made and each one's values. Returns the first member's scene.
Scene list_members(const io::Ensemble& e, const std::string& path) {
  fmt::print("ensemble {}: {} members ({} parameter set(s) x {} seed(s), mode {}), each a scene of its own\n", path, e.members.size(),
             e.sets, e.replicas, e.mode);
  const std::size_t shown = std::min<std::size_t>(e.members.size(), 40);
  for (std::size_t k = 0; k < shown; ++k) fmt::print("  {}  {}\n", e.members[k].name(), e.members[k].describe());
  if (shown < e.members.size()) fmt::print("  ... and {} more (members.csv in the run's folder lists them all)\n", e.members.size() - shown);
  // Whether they can share one particle store (tumbler run --batch), or why not.
  std::vector<Scene> scenes;
  for (const io::EnsembleMember& m : e.members) scenes.push_back(io::parse_scene(m.scene_text, path + " [" + m.name() + "]"));
  try {
    make_batch_engine(scenes);
    fmt::print("the members can run as one batch (tumbler run --batch: one particle store, one set of kernels)\n");
  } catch (const Error& err) {
    fmt::print("the members cannot run as one batch (--batch): {}\n", err.what());
  }
  fmt::print("every member's scene is valid; the first one in detail:\n");
  return scenes.front();
}
}  // namespace

// The decomposition a run on P ranks would start with (kernels/engine/decomposition.hpp): RCB of
// the set-up particles weighted by cost, each rank's ghosts within a cell edge of its box.
void print_decompositions(const Engine& engine, const std::vector<int>& ranks) {
  const HostParticles h = engine.host_particles();
  if (h.n == 0) return;
  std::vector<double> xyz, w;
  for (std::size_t i = 0; i < h.n; ++i) {
    xyz.insert(xyz.end(), {h.x(i, 0), h.x(i, 1), h.x(i, 2)});
    w.push_back(engine.tables().species[std::size_t(h.species(i))].shape == kSuperquadric ? kSuperquadricWeight : 1.0);
  }
  // A particle is another rank's ghost within r + r_max + skin of that rank's box (stepper_ranks.hpp).
  double r_max = 0;
  for (const auto& sp : engine.tables().species) r_max = std::max(r_max, sp.radius);
  const auto reach = [&](std::size_t i) { return engine.tables().species[std::size_t(h.species(i))].radius + r_max + engine.skin(); };
  const double halo = 2 * r_max + engine.skin();
  for (int p : ranks) {
    if (p < 2) continue;
    const Decomposition d = bisect(xyz, w, p);
    std::vector<double> owned(std::size_t(p), 0), ghosts(std::size_t(p), 0), load(std::size_t(p), 0);
    for (std::size_t i = 0; i < h.n; ++i) {
      const double* x = &xyz[3 * i];
      const int o = d.owner_of(x);
      owned[std::size_t(o)] += 1;
      load[std::size_t(o)] += w[i];
      for (int r = 0; r < p; ++r)
        if (r != o && d.boxes[std::size_t(r)].distance(x) < reach(i)) ghosts[std::size_t(r)] += 1;
    }
    double worst = 0, sum_g = 0, sum_o = 0;
    for (int r = 0; r < p; ++r) {
      worst = std::max(worst, owned[std::size_t(r)] > 0 ? ghosts[std::size_t(r)] / owned[std::size_t(r)] : 0.0);
      sum_g += ghosts[std::size_t(r)];
      sum_o += owned[std::size_t(r)];
    }
    fmt::print("  on {} ranks (mpirun -np {}): cuts {}; ghosts {:.1f}% of the owned particles on average, {:.1f}% on the rank with most "
               "(halo up to {:.4g} m, at set-up); load imbalance {:.1f}%\n",
               p, p, d.describe(), 100 * sum_g / std::max(sum_o, 1.0), 100 * worst, halo, 100 * imbalance(load));
  }
}

int cmd_check(const std::string& path, const std::string& backend, int sample_steps, const std::vector<int>& ranks) {
  const std::string text = io::read_scene_text(path);
  const io::Ensemble ensemble = io::expand_ensemble(text, path);  // enabled only with [ensemble]
  const Scene scene = ensemble.enabled ? list_members(ensemble, path) : io::parse_scene(text, path);
  const ModelTables t = build_model_tables(scene);
  std::vector<double> masses;
  for (const auto& s : t.species) masses.push_back(s.mass);
  // Particles per species: the scene's given ones ([[particle]], [initial_state]) and the inserted.
  const auto inserted = species_counts(scene, masses);
  std::vector<std::int64_t> given(inserted.size(), 0), counts = inserted;
  for (const auto& p : scene.particles) given[std::size_t(p.species)] += 1;
  for (std::size_t k = 0; k < counts.size(); ++k) counts[k] += given[k];
  fmt::print("scene {}: valid\n", ensemble.enabled ? path + " [" + ensemble.members.front().name() + "]" : path);
  std::int64_t total = 0;
  double total_mass = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    const auto& sp = t.species[k];
    fmt::print("  species {:<12} {:>9} particles  {}  bounding radius {:.4g} m  mass {:.4g} kg  ({:.4g} kg in all){}\n",
               t.species_names[k], counts[k], sp.shape == kSphere ? "sphere" : fmt::format("superquadric {:.3g}x{:.3g}x{:.3g} m n=({:g},{:g})", sp.a, sp.b, sp.c, sp.n1, sp.n2),
               sp.radius, sp.mass, sp.mass * double(counts[k]),
               given[k] > 0 ? fmt::format("  [{} given, {} inserted]", given[k], inserted[k]) : std::string());
    total += counts[k];
    total_mass += sp.mass * double(counts[k]);
  }
  fmt::print("  total {} particles, {:.4g} kg\n", total, total_mass);
  int warnings = 0;
  if (!scene.particles.empty()) {
    const auto& is = scene.initial_state;
    const std::int64_t from_file = is.count;
    std::string src = fmt::format("{} from [[particle]]", std::int64_t(scene.particles.size()) - from_file);
    if (is.format == InitialStateSpec::Format::Csv) src += fmt::format(", {} from {}", from_file, is.path);
    if (is.format == InitialStateSpec::Format::Trajectory)
      src += fmt::format(", {} from {} frame {} (t = {:g} s)", from_file, is.path, is.frame_used, is.frame_time);
    fmt::print("  given particles: {} ({}), placed before insertion at a fresh start\n", scene.particles.size(), src);
    const io::GivenOverlaps g = io::given_particle_overlaps(scene);
    if (g.pairs_touching > 0)
      fmt::print("    {} touching pair(s); deepest overlap {:.3g}% ({} and {})\n", g.pairs_touching, 100 * g.pair_ratio,
                 scene.particles[g.pair_a].origin, scene.particles[g.pair_b].origin);
    else
      fmt::print("    no two given particles overlap\n");
    if (g.wall_ratio > 0)
      fmt::print("    deepest wall overlap {:.3g}% ({} with {})\n", 100 * g.wall_ratio, scene.particles[g.wall_particle].origin, g.wall_name);
    else
      fmt::print("    no given particle overlaps a wall\n");
  }
  for (const auto& w : scene.warnings) {
    fmt::print("  WARNING: {}\n", w);
    ++warnings;
  }
  if (scene.drum.enabled) {
    fmt::print("  drum: R = {:g} m, L = {:g} m, omega = {:.4g} rad/s (period {:.4g} s) from t = {:g} s; fill fraction {:.3f} (solid volume / drum volume)\n",
               scene.drum.radius, scene.drum.length, scene.drum.angular_velocity,
               scene.drum.angular_velocity != 0 ? 2 * M_PI / std::fabs(scene.drum.angular_velocity) : 0.0, scene.drum.start_time,
               drum_fill_fraction(scene, t, counts));
  }
  for (const MeshSpec& m : scene.meshes) {
    std::string motion = "at rest";
    if (m.motion == MeshSpec::Motion::Rotation)
      motion = fmt::format("turning at {:.4g} rad/s about ({:g}, {:g}, {:g}) through ({:g}, {:g}, {:g}) from t = {:g} s", m.angular_velocity,
                           m.axis[0], m.axis[1], m.axis[2], m.point[0], m.point[1], m.point[2], m.start_time);
    if (m.motion == MeshSpec::Motion::Translation)
      motion = fmt::format("moving at ({:g}, {:g}, {:g}) m/s from t = {:g} s", m.velocity[0], m.velocity[1], m.velocity[2], m.start_time);
    fmt::print("  mesh wall '{}': {} triangles, {} vertices from {}, material {}, {}\n", m.name, m.triangles.size(), m.vertices.size(),
               m.path, m.material, motion);
  }
  const TimeScales ts = time_scales(scene, t);
  const double dt = scene.simulation.dt;
  fmt::print("  Rayleigh time {:.4g} s (species {}); dt = {:.3g} s is {:.3f} T_R\n", ts.rayleigh, ts.rayleigh_species, dt, dt / ts.rayleigh);
  fmt::print("  Hertz contact time {:.4g} s ({} at impact velocity {:.3g} m/s); dt is 1/{:.0f} of it\n", ts.hertz, ts.hertz_pair,
             ts.impact_velocity, ts.hertz / dt);
  const StepLimit lim = step_limit(t);
  fmt::print("  measured stable limit for {} {:.2g} T_R (perf/dt_sweep.py); accepted without warning up to {:.2g} T_R (limit / {:g})\n",
             lim.superquadric ? "superquadrics" : "spheres", lim.measured, lim.warn, kStepSafetyFactor);
  if (dt > lim.warn * ts.rayleigh) {
    fmt::print("  WARNING: dt > {:.2g} T_R: the run may be unstable or inaccurate (measured limit {:.2g} T_R for {}); use dt <= {:.3g} s\n",
               lim.warn, lim.measured, lim.superquadric ? "superquadrics" : "spheres", lim.warn * ts.rayleigh);
    ++warnings;
  }
  if (ts.hertz / dt < 20) {
    fmt::print("  WARNING: fewer than 20 steps per Hertz contact ({:.1f}): collisions are poorly resolved\n", ts.hertz / dt);
    ++warnings;
  }
  const std::int64_t steps = std::int64_t(std::llround(scene.simulation.end_time / dt));
  const CheckpointSpec& ck = scene.checkpoint;
  const std::string checkpoints =
      !ck.enabled ? std::string("no checkpoints ([checkpoint] enabled = false)")
      : ck.every_time > 0 ? fmt::format("checkpoints every {:g} s (and every {:g} s of wall time)", ck.every_time, ck.every_wall_seconds)
                          : fmt::format("checkpoints every {:g} s of wall time", ck.every_wall_seconds);
  fmt::print("  steps: {} to t = {:g} s; frames every {:g} s; {}\n", steps, scene.simulation.end_time, scene.output.every_time,
             checkpoints);
  const MemoryEstimate mem = memory_estimate(scene, total, int(std::max(1u, std::thread::hardware_concurrency())));
  fmt::print("  memory estimate {:.1f} MiB ({:.0f} bytes per particle)\n", mem.total / 1048576.0, mem.per_particle);

  const auto finish = [&] {
    fmt::print("{}\n", warnings ? fmt::format("{} warning(s)", warnings) : std::string("no warnings"));
    return 0;
  };
  if (total > 0) {
    // Set-up places the first batch (so a region that cannot hold it is found here, not hours
    // into a run) and computes the first forces; the timed sample is optional.
    auto engine = make_engine(scene, backend);
    engine->setup();
    fmt::print("  cell size {:.4g} m, neighbour skin {:.4g} m, accumulation {}\n", engine->cell_size(), engine->skin(), engine->accumulation());
    const StepReport& ins = engine->report();
    const std::int64_t batch = scene.insertion.batch_size > 0 ? std::min<std::int64_t>(scene.insertion.batch_size, ins.to_insert) : ins.to_insert;
    if (ins.short_batches > 0) {
      ++warnings;
      fmt::print("  warning: the insertion region has room for {} of the first batch's {} particles (random placement of bounding "
                 "spheres); the rest follow with later batches, so insertion takes longer than {} batches. A larger region or "
                 "smaller batches keep to the schedule\n",
                 ins.inserted, batch, (ins.to_insert + batch - 1) / std::max<std::int64_t>(batch, 1));
    } else if (ins.to_insert > 0) {
      fmt::print("  insertion: the first batch of {} particles fits the region\n", ins.inserted);
      if (scene.insertion.grows())
        fmt::print("  insertion: placed at {:g} of their size, the particles grow to full size by t = {:g} s\n",
                   scene.insertion.grow_from, scene.insertion.grow_time);
    }
    print_decompositions(*engine, ranks);
    if (sample_steps <= 0) return finish();
    const auto t0 = std::chrono::steady_clock::now();
    engine->advance(sample_steps);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = double(sample_steps) * double(engine->size()) / wall;
    // Later batches add particles: scale by the final count.
    const double est = double(steps) * double(total) / rate;
    fmt::print("  sample: {} steps with {} particles in {:.2f} s on {} = {:.3g} particle-steps/s; estimated run time {:.1f} min ({:.2f} h)\n",
               sample_steps, engine->size(), wall, engine->backend(), rate, est / 60, est / 3600);
    if (ensemble.enabled)
      fmt::print("  the ensemble's {} members, one after another: about {:.2f} h\n", ensemble.members.size(),
                 est * double(ensemble.members.size()) / 3600);
  }
  return finish();
}

}  // namespace tumbler::app
