#include "io/placed_mesh.hpp"

#include "io/stl_mesh.hpp"

namespace tumbler::io {

PlacedMesh load_placed_mesh(const std::string& path, double scale, const std::array<double, 3>& rotation_axis,
                            double rotation_angle, const std::array<double, 3>& offset) {
  StlOptions opt;
  opt.scale = scale;
  TriangleMesh mesh = load_stl(path, opt);
  MeshTransform t;
  t.rotation = rotation_from_axis_angle({rotation_axis[0], rotation_axis[1], rotation_axis[2]}, rotation_angle);
  t.offset = {offset[0], offset[1], offset[2]};
  transform_mesh(mesh, t);
  PlacedMesh out;
  out.vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) out.vertices.push_back({v.x, v.y, v.z});
  out.triangles = mesh.triangles;
  out.warnings = mesh.warnings;
  const MeshEdges e = edge_adjacency(mesh);
  for (std::size_t tri = 0; tri < e.kind.size(); ++tri)  // each convex edge once, from its lower triangle
    for (int k = 0; k < 3; ++k)
      out.convex_or_open_edges +=
          e.kind[tri][k] == EdgeKind::open || (e.kind[tri][k] == EdgeKind::convex && int(tri) < e.neighbour[tri][k]);
  return out;
}

}  // namespace tumbler::io
