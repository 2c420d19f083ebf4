// A scene as plain data: what io/scene_reader produces from a TOML file and what the engine
// consumes. SI units throughout. Defaults here are the documented defaults (docs/scenes.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace tumbler {

using Vec3d = std::array<double, 3>;

enum class Precision { Double, Float };
enum class ShapeKind { Sphere, Superquadric };
enum class Accumulation { Auto, HalfAtomic, HalfScatter, Full };
// Row kernels (sphere pairs, every list in "full" mode): one thread per row (Range) or rows of a
// team with each row's partners over vector lanes (Team; kernels/forces/accumulation.hpp).
enum class PairPolicy { Range, Team };
enum class DampingForm { Liggghts, Exact };    // Exact: beta calibrated so the Hertz model gives e
enum class CurvatureRule { Mean, Gaussian, Bounding };  // effective radius of a superquadric contact

struct SimulationSpec {
  double dt = 0;          // time step (s), required
  double end_time = 0;    // (s), required
  Vec3d gravity{0, 0, -9.81};
  Precision precision = Precision::Double;
  std::uint64_t seed = 12345;
};

struct MaterialSpec {
  std::string name;
  double density = 2500;         // kg/m^3
  double youngs_modulus = 0;     // Pa, required
  double poisson_ratio = 0.25;   // -
};

// Interaction of two materials; a pair not listed uses [interaction_default].
struct InteractionSpec {
  std::string material_a, material_b;  // empty for the default
  double restitution = 0.5;            // (0, 1]
  double friction = 0.5;               // sliding friction coefficient >= 0
  double rolling_friction = 0.0;       // constant directional torque model, >= 0; 0 switches it off
};

struct SpeciesSpec {
  std::string name;
  ShapeKind shape = ShapeKind::Sphere;
  double radius = 0;                  // sphere radius (m)
  Vec3d semi_axes{0, 0, 0};           // superquadric a, b, c (m)
  double n1 = 2, n2 = 2;              // superquadric blockiness (2 = ellipsoid)
  std::string material;
  std::int64_t count = -1;            // either count ...
  double mass_fraction = -1;          // ... or mass fraction of insertion.total_mass / total count
};

struct PlaneSpec {
  std::string name;
  Vec3d point{0, 0, 0};
  Vec3d normal{0, 0, 1};   // points into the region where particles live
  std::string material;
  bool finite = false;     // finite: a rectangle centred on point, edges along u and normal x u
  Vec3d u_axis{1, 0, 0};
  double half_length_u = 0, half_length_v = 0;
};

struct DrumSpec {
  bool enabled = false;
  Vec3d center{0, 0, 0};   // centre of the drum (midway between the end plates)
  Vec3d axis{0, 1, 0};     // rotation axis (normalised on load)
  double radius = 0;       // inner radius (m)
  double length = 0;       // distance between end plates (m)
  bool end_plates = true;
  std::string mantle_material, end_material;
  double angular_velocity = 0;  // rad/s about +axis (from period or rpm in the file)
  double start_time = 0;        // rotation starts here (s); before it the drum is at rest
};

// A triangle-mesh wall ([[wall.mesh]]): an STL surface placed at load time, optionally moving
// rigidly. The reader loads the file; the engine packs and bins the triangles.
struct MeshSpec {
  enum class Motion { None, Rotation, Translation };
  std::string name;
  std::string file;                 // as written in the scene
  std::string path;                 // resolved against the scene file's folder
  std::string material;
  double scale = 1.0;               // file units -> m
  Vec3d offset{0, 0, 0};            // load-time placement: x -> R (scale x) + offset
  Vec3d rotation_axis{0, 0, 1};     // unit
  double rotation_angle = 0;        // rad (angle_deg in the file)
  Motion motion = Motion::None;
  Vec3d axis{0, 1, 0};              // rotation: unit axis through `point`
  Vec3d point{0, 0, 0};             // rotation: a point on the axis (m)
  double angular_velocity = 0;      // rotation: rad/s about +axis
  Vec3d velocity{0, 0, 0};          // translation (m/s)
  double start_time = 0;            // the motion starts here (s); before it the mesh is at rest
  // The placed surface (m), filled by the reader (or by code that builds a scene): vertex order
  // gives the outward normal (right-hand rule) pointing towards the particles.
  std::vector<Vec3d> vertices;
  std::vector<std::array<int, 3>> triangles;
};

struct RegionSpec {
  enum class Kind { Box, Cylinder } kind = Kind::Box;
  Vec3d lo{0, 0, 0}, hi{0, 0, 0};          // box
  Vec3d center{0, 0, 0}, axis{0, 1, 0};    // cylinder
  double radius = 0, length = 0;
};

struct InsertionSpec {
  RegionSpec region;
  std::int64_t total_count = -1;     // used with species mass fractions
  double total_mass = -1;            // alternative to total_count (kg)
  std::int64_t batch_size = 0;       // 0: everything in one batch
  std::int64_t every_steps = 1000;   // steps between batches
  Vec3d velocity{0, 0, 0};           // initial velocity of inserted particles
  int max_attempts = 200;            // random placements tried per particle
  // Growth in place: the particles are placed at grow_from x their size (every length: radius,
  // semi-axes) and grow linearly to full size over grow_time (s) from t = 0, at their density
  // (mass as the size cubed). 1 (the default) places them at full size.
  double grow_from = 1.0;
  double grow_time = 0.0;
  bool grows() const { return grow_from < 1.0; }
  // The particles' size as a fraction of full size at time t (s).
  double growth_scale(double t) const {
    if (!grows() || t >= grow_time) return 1.0;
    return grow_from + (1.0 - grow_from) * (t / grow_time);
  }
};

struct OutputSpec {
  double every_time = 0;            // frame interval (s); 0 = only first and last frame
  bool enabled = true;
};

struct CheckpointSpec {
  double every_time = 0;            // simulated seconds between checkpoints; 0 = off
  double every_wall_seconds = 600;  // also write one when this much wall time has passed
  bool enabled = true;
};

struct NumericsSpec {
  double skin = -1;                 // neighbour skin (m); <0: 0.1 x smallest diameter
  Accumulation accumulation = Accumulation::Auto;
  PairPolicy pair_policy = PairPolicy::Range;  // a benchmark choice (perf/bench_drum --pair-policy)
  int team_size = 0;                // Team: rows per team; 0 = the backend's default (CUDA 32, host 1)
  int vector_length = 0;            // Team: lanes per row, a power of 2 up to 32; 0 = default (CUDA 4, host 1)
  int solve_lanes = 0;              // ellipsoid solves side by side (host): 4, 8, 16; 1 = one at a time; 0 = default (host 16, device 1)
  DampingForm damping = DampingForm::Liggghts;
  double newton_tolerance = 1e-8;   // superquadric contact: normal and surface mismatch (relative)
  int newton_max_iterations = 16;
  // Superquadric contact reuse: a touching pair carries its last solve to first order while it has
  // moved by at most contact_reuse x its smaller semi-axis relative to its partner, for at most
  // contact_reuse_steps steps (kernels/forces/superquadric_pair.hpp). 0: solve every step.
  double contact_reuse = 0;
  int contact_reuse_steps = 16;
  CurvatureRule curvature = CurvatureRule::Mean;
  bool sort_particles = true;       // reorder by cell at list rebuilds
  bool separation_cache = true;     // superquadric pairs found apart skip the narrow phase while provably apart
  // Stability guard (docs/physics.md, "Stability guard"): checked after every step.
  bool guard = true;
  double guard_max_overlap = 0.2;   // fraction of the smaller radius that stops the run
  double guard_speed_factor = 10;   // a speed beyond this many reference speeds stops the run
  std::int64_t guard_every = 200;   // steps between the last-good states the run keeps
};

// A particle the scene places itself ([[particle]], or a row of [initial_state]): placed before
// insertion at a fresh start (a resumed run takes its particles from the checkpoint).
struct ParticleSpec {
  int species = -1;                              // index into Scene::species
  Vec3d position{0, 0, 0};                       // m
  Vec3d velocity{0, 0, 0};                       // m/s
  Vec3d angular_velocity{0, 0, 0};               // rad/s, world frame
  std::array<double, 4> orientation{1, 0, 0, 0}; // unit quaternion (w, x, y, z), body -> world
  std::string origin;                            // where it was given, for messages ("s.toml:12 particle[0]")
};

// [initial_state]: particles read from a CSV file or from one frame of an earlier trajectory.h5.
struct InitialStateSpec {
  enum class Format { None, Csv, Trajectory } format = Format::None;
  std::string file;          // as written in the scene
  std::string path;          // resolved against the scene file's folder
  std::int64_t frame = -1;   // trajectory frame index; negative counts from the end (-1: the last)
  double time = -1;          // >= 0: the trajectory frame at this time instead of `frame` (s)
  // Filled when the file is read: the frame used and its time (trajectory), rows read.
  std::int64_t frame_used = -1;
  double frame_time = 0;
  std::int64_t count = 0;
};

struct Scene {
  std::string source_path;  // file it came from (for messages)
  std::string source_text;  // verbatim text (stored in the trajectory metadata)
  SimulationSpec simulation;
  std::vector<MaterialSpec> materials;
  InteractionSpec interaction_default;
  std::vector<InteractionSpec> interactions;
  std::vector<SpeciesSpec> species;
  std::vector<PlaneSpec> planes;
  DrumSpec drum;
  std::vector<MeshSpec> meshes;
  InsertionSpec insertion;
  OutputSpec output;
  CheckpointSpec checkpoint;
  NumericsSpec numerics;
  InitialStateSpec initial_state;
  // Particles placed before insertion: the [initial_state] file's first, then every [[particle]].
  std::vector<ParticleSpec> particles;
  // Problems the scene reader corrected or tolerated (a normalised quaternion, small initial
  // overlaps): tumbler check and tumbler run report them.
  std::vector<std::string> warnings;

  int material_index(const std::string& name) const {
    for (std::size_t i = 0; i < materials.size(); ++i)
      if (materials[i].name == name) return int(i);
    return -1;
  }
  int species_index(const std::string& name) const {
    for (std::size_t i = 0; i < species.size(); ++i)
      if (species[i].name == name) return int(i);
    return -1;
  }
};

}  // namespace tumbler
