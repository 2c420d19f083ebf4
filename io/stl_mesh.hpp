// STL files (ASCII or binary) -> a merged, checked triangle mesh for mesh walls.
//
// Outward normals follow the vertex order of each facet (right-hand rule: v0 → v1 → v2
// counter-clockwise seen from outside); the normal stored in the file is not used, only compared
// (a warning counts facets whose stored normal opposes their vertex order).
// Every problem with the file is a tumbler::Error naming the file and, for ASCII, the line;
// suspicious but usable geometry (degenerate facets, open or non-manifold edges) becomes a
// warning in TriangleMesh::warnings.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/vec3.hpp"
#include "kernels/geometry/mesh_topology.hpp"

namespace tumbler::io {

struct StlOptions {
  double scale = 1.0;                     // file units -> metres
  double merge_tolerance = 1e-9;          // vertices closer than this times the bounding-box diagonal merge
  double degenerate_ratio = 1e-12;        // dropped: 2 area <= ratio * (longest edge)^2, i.e. a needle or a point
  double flat_angle = kDefaultFlatAngle;  // for the open/non-manifold/orientation report
};

struct TriangleMesh {
  std::vector<Vec3<double>> vertices;         // metres, merged
  std::vector<std::array<int, 3>> triangles;  // indices into vertices, in the file's order
  std::vector<std::string> warnings;          // each names the file
  std::string source;                         // the file name used in messages
  bool binary = false;
  int facets_read = 0;         // facets in the file
  int degenerate_dropped = 0;  // of those, dropped
  int open_edges = 0, nonmanifold_edges = 0, misoriented_edges = 0;
};

// Reads the file at `path`; TriangleMesh::source = path.
TriangleMesh load_stl(const std::string& path, const StlOptions& options = {});

// Parses the bytes of an STL file; `source_name` is used in messages.
TriangleMesh parse_stl(const std::string& bytes, const std::string& source_name, const StlOptions& options = {});

// A load-time placement: x -> rotation * (scale x) + offset.
struct MeshTransform {
  double scale = 1.0;
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major, proper (det +1)
  Vec3<double> offset;
};

// Rotation by `angle` (radians, right-hand rule) about `axis` (any non-zero length).
std::array<double, 9> rotation_from_axis_angle(const Vec3<double>& axis, double angle);

// Applies t to every vertex. Throws an Error if the scale is not positive and finite or the
// matrix is not a rotation (orthonormal to 1e-9 with determinant +1: a reflection would turn
// the outward normals inward).
void transform_mesh(TriangleMesh& mesh, const MeshTransform& t);

// For each triangle and edge k (v_k -> v_{k+1}): the neighbour across it (-1 if open or
// non-manifold) and convex / flat / concave seen from the triangle's front.
MeshEdges edge_adjacency(const TriangleMesh& mesh, double flat_angle = kDefaultFlatAngle);

}  // namespace tumbler::io
