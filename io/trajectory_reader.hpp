// Reads a trajectory.h5 written to the layout of docs/output.md: metadata, species table,
// drum attributes and frames, into plain host vectors. Errors are tumbler::Error naming the
// file (and the object inside it) and what is wrong.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tumbler::io {

struct TrajectoryMetadata {
  std::string code_version, kokkos_version, backend, precision;
  double dt = 0;
  std::string scene;  // the scene file, verbatim
};

struct TrajectorySpecies {
  std::string name;
  int shape = 0;                      // 0 sphere, 1 superquadric
  std::array<double, 3> semi_axes{};  // a, b, c (m)
  std::array<double, 2> blockiness{2, 2};
  double bounding_radius = 0;  // m
  double mass = 0;             // kg
  std::string material;
  double volume() const;  // of the ellipsoid with these semi-axes: (4/3) pi a b c
};

struct TrajectoryDrum {
  std::array<double, 3> center{}, axis{};  // centre midway between the end plates; unit axis
  double radius = 0, length = 0;
  double angular_velocity = 0;  // rad/s about +axis
  double start_time = 0;        // s
  // Where the geometry comes from: "/drum" (the scene's analytic [wall.drum]) or, in a scene
  // without one, "/walls/NAME" — the first mesh wall that rotates, its axis and the point on it
  // from the mesh's motion, its radius the largest distance of a vertex from that axis, its
  // length and centre the vertices' extent along it (a triangulated drum, with or without
  // lifters, seen as the cylinder that holds it).
  std::string source = "/drum";
};

// A mesh wall as written under /walls/NAME: its triangles and its vertices at rest.
struct TrajectoryMesh {
  std::string name;
  std::string motion;  // "none", "rotation" or "translation"
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<std::int32_t, 3>> triangles;
};

// Which per-particle datasets read_frame fills (the attributes are always read).
enum FrameFields : unsigned {
  kId = 1u << 0,
  kSpecies = 1u << 1,
  kPosition = 1u << 2,
  kVelocity = 1u << 3,
  kAngularVelocity = 1u << 4,
  kOrientation = 1u << 5,
  kSemiAxes = 1u << 6,
  kBlockiness = 1u << 7,
  kAllFields = 0xffu,
};

struct TrajectoryFrame {
  std::int64_t index = 0;  // k in /frames/NNNNNN
  double time = 0;         // s
  std::int64_t step = 0;
  double drum_angle = 0;  // rad
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> species;
  std::vector<std::array<double, 3>> position, velocity, angular_velocity;
  std::vector<std::array<double, 4>> orientation;  // (w, x, y, z), body -> world
  std::vector<std::array<double, 3>> semi_axes;
  std::vector<std::array<double, 2>> blockiness;
  std::size_t size() const {
    return id.size() > 0 ? id.size() : position.size() > 0 ? position.size() : species.size();
  }
};

// An open trajectory file (move-only; closes on destruction).
class Trajectory {
 public:
  Trajectory(Trajectory&&) noexcept;
  Trajectory& operator=(Trajectory&&) noexcept;
  ~Trajectory();

  const std::string& path() const { return path_; }
  const TrajectoryMetadata& metadata() const { return metadata_; }
  const std::vector<TrajectorySpecies>& species() const { return species_; }
  // The scene's drum: its analytic [wall.drum], else its first rotating mesh wall (see
  // TrajectoryDrum::source); empty when it has neither.
  const std::optional<TrajectoryDrum>& drum() const { return drum_; }
  // Complete frames (the /frames count attribute); re-read on each call, so a file that a
  // running simulation is still writing shows its new frames.
  std::int64_t frame_count() const;
  // Frame k, 0 <= k < frame_count(); fields selects the datasets read.
  TrajectoryFrame read_frame(std::int64_t k, unsigned fields = kAllFields) const;
  // The mesh walls (in the scene's order); empty when the scene has none.
  const std::vector<TrajectoryMesh>& meshes() const { return meshes_; }
  // Mesh m's vertices at frame k: the frame's own for a moving mesh, the rest ones otherwise.
  std::vector<std::array<double, 3>> mesh_vertices(std::size_t m, std::int64_t k) const;

 private:
  friend Trajectory open_trajectory(const std::string& path);
  Trajectory() = default;
  std::string path_;
  std::int64_t file_ = -1;  // hid_t
  TrajectoryMetadata metadata_;
  std::vector<TrajectorySpecies> species_;
  std::optional<TrajectoryDrum> drum_;
  std::vector<TrajectoryMesh> meshes_;
};

// Opens path read-only (without HDF5 file locking, so a running simulation's file can be read)
// and reads metadata, species and drum. Throws tumbler::Error for a missing file, a file that
// is not HDF5, or a missing/ill-shaped group, attribute or dataset.
Trajectory open_trajectory(const std::string& path);

}  // namespace tumbler::io
