// Writes trajectory.h5 in the layout of docs/output.md, and beside it trajectory.xdmf, the
// XDMF 3 index ParaView opens. After every frame the HDF5 file is flushed and the /frames
// count attribute raised, then the frame's grid is added to the XDMF file in place of its
// closing tags, which follow it again (one write at a known offset), so the index is valid XML
// between frames, a killed run leaves every earlier frame readable and indexed, and a frame
// costs the same however many came before it.
//
// Mesh walls: each mesh's triangles and load-time vertices are stored once (/walls/<name>); a
// moving mesh also gets its vertices at every frame's time (/frames/<k>/walls/<name>), placed by
// the engine's own pose function (kernels/geometry/mesh_wall.hpp), so the picture cannot disagree with
// the contacts. With meshes, each XDMF time step is a spatial collection: the particle grid and
// one Triangle grid per mesh.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/scene.hpp"

namespace tumbler::io {

class TrajectoryWriter {
 public:
  // What /metadata records. Empty code_version / kokkos_version are filled with this build's.
  struct Metadata {
    std::string code_version, kokkos_version;
    std::string backend;    // "serial", "openmp", "cuda"
    std::string precision;  // "double", "float"
    double dt = 0;
    std::string scene_text;  // the scene file, verbatim
  };
  // One row of /species; frames take per-particle semi_axes / blockiness from here.
  struct Species {
    std::string name, material;
    ShapeKind shape = ShapeKind::Sphere;
    Vec3d semi_axes{0, 0, 0};    // a, b, c (m); a = b = c = radius for a sphere
    double n1 = 2, n2 = 2;       // blockiness
    double bounding_radius = 0;  // m
    double mass = 0;             // kg
  };

  // Creates `path` (replacing any file there) with metadata, species, when drum.enabled the
  // /drum group, and a /walls group per mesh (the scene's placed vertices and triangles, and its
  // motion); no frames yet. Throws for a mesh name that cannot name an HDF5 group ('/', '.').
  static TrajectoryWriter create(const std::string& path, const Metadata& meta, const std::vector<Species>& species,
                                 const DrumSpec& drum, const std::vector<MeshSpec>& meshes = {});
  // Re-opens an existing trajectory to continue a resumed run after frame frames_written - 1:
  // frames with a larger index (written after the checkpoint), with their mesh vertices, are
  // removed; the meshes are read back from /walls. Throws when the file has fewer than
  // frames_written complete frames.
  static TrajectoryWriter append(const std::string& path, std::int64_t frames_written);

  TrajectoryWriter(TrajectoryWriter&&) noexcept;
  TrajectoryWriter& operator=(TrajectoryWriter&&) noexcept;
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  ~TrajectoryWriter();

  // Appends frame frames_written(): particles [0, p.n) with their species indices into the
  // species table, and each moving mesh's vertices at `time`; flushes; adds the frame to the
  // XDMF index.
  void write_frame(const HostParticles& p, double time, std::int64_t step, double drum_angle);

  std::int64_t frames_written() const { return std::int64_t(frames_.size()); }
  const std::string& path() const { return path_; }
  const std::string& xdmf_path() const { return xdmf_path_; }
  const std::vector<Species>& species() const { return species_; }
  // The meshes written: name, motion and load-time vertices and triangles (material, file and
  // load-time placement are not kept).
  const std::vector<MeshSpec>& meshes() const { return meshes_; }
  // Closes the file (also done by the destructor); further write_frame calls throw.
  void close();

 private:
  struct FrameRecord {
    double time;
    std::int64_t n;
  };
  TrajectoryWriter() = default;
  // The whole index, written to a temp file and renamed over it (create, append).
  void write_xdmf();
  // Frame frames_.back() written over the closing tags, which follow it again.
  void append_xdmf_frame();
  std::string xdmf_grid(std::int64_t k) const;

  std::string path_, xdmf_path_;
  std::int64_t file_ = -1;  // hid_t
  std::vector<Species> species_;
  std::vector<MeshSpec> meshes_;
  std::vector<FrameRecord> frames_;
  std::int64_t xdmf_tail_at_ = 0;  // byte offset of the XDMF file's closing tags
};

// trajectory.h5 -> trajectory.xdmf (same folder, extension replaced).
std::string xdmf_path_for(const std::string& h5_path);

}  // namespace tumbler::io
