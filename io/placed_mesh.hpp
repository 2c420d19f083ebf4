// The surface of a [[wall.mesh]] as the scene reader needs it: read from STL, placed (scale, then
// rotation, then offset), with the reader's warnings and the count of edges a superquadric gets no
// contact from. Plain types only: scene_reader.cpp is compiled for the host alone in a CUDA build
// (toml++ does not go through nvcc), so this interface must not bring in Kokkos.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace tumbler::io {

struct PlacedMesh {
  std::vector<std::array<double, 3>> vertices;  // m, merged
  std::vector<std::array<int, 3>> triangles;    // vertex order gives the outward normal
  std::vector<std::string> warnings;            // from the STL reader
  int convex_or_open_edges = 0;                 // each counted once
};

// Throws tumbler::Error naming the file and the problem (io/stl_mesh.hpp).
PlacedMesh load_placed_mesh(const std::string& path, double scale, const std::array<double, 3>& rotation_axis,
                            double rotation_angle, const std::array<double, 3>& offset);

}  // namespace tumbler::io
