// Host side of triangle-mesh walls: edge adjacency with the bend at each edge, and the packed
// per-triangle records that let kernels/geometry/mesh_contact.hpp decide each contact locally.
// Edge k of triangle t runs v_k → v_{k+1 mod 3}; normals follow the right-hand rule.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "kernels/geometry/mesh_contact.hpp"

namespace tumbler {

// Two faces whose normals differ by less than this (radians) meet flat. Tessellated CAD
// surfaces bend by a degree or more; exported planar faces agree to round-off.
inline constexpr double kDefaultFlatAngle = 1e-6;

struct MeshEdges {
  std::vector<std::array<int, 3>> neighbour;  // triangle across edge k, −1 if open or non-manifold
  std::vector<std::array<EdgeKind, 3>> kind;
  int open_edges = 0;         // edges of one triangle (the boundary of an open surface)
  int nonmanifold_edges = 0;  // edges of three or more triangles (treated as open by each)
  int misoriented_edges = 0;  // two triangles run the edge the same way: their normals disagree
};

inline Vec3<double> triangle_normal(const Vec3<double>& a, const Vec3<double>& b, const Vec3<double>& c) {
  return normalized(cross(b - a, c - a));
}

namespace detail {
inline std::uint64_t edge_key(int a, int b) {
  const auto lo = std::uint64_t(a < b ? a : b), hi = std::uint64_t(a < b ? b : a);
  return lo << 32 | hi;
}
}  // namespace detail

// Convex, flat or concave as seen from the front of triangle t: flat when the normals differ by
// less than flat_angle, else convex when the neighbour's far vertex lies behind t's plane.
inline MeshEdges mesh_edges(const std::vector<Vec3<double>>& vertices, const std::vector<std::array<int, 3>>& triangles,
                            double flat_angle = kDefaultFlatAngle) {
  const int n = int(triangles.size());
  MeshEdges e;
  e.neighbour.assign(n, {-1, -1, -1});
  e.kind.assign(n, {EdgeKind::open, EdgeKind::open, EdgeKind::open});
  std::unordered_map<std::uint64_t, std::vector<int>> uses;  // edge -> 3 t + k
  uses.reserve(std::size_t(n) * 2);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) uses[detail::edge_key(triangles[t][k], triangles[t][(k + 1) % 3])].push_back(3 * t + k);

  std::vector<Vec3<double>> normal(n);
  for (int t = 0; t < n; ++t)
    normal[t] = triangle_normal(vertices[triangles[t][0]], vertices[triangles[t][1]], vertices[triangles[t][2]]);

  for (const auto& [key, list] : uses) {
    if (list.size() == 1) ++e.open_edges;
    if (list.size() > 2) ++e.nonmanifold_edges;
    if (list.size() != 2) continue;
    const int t = list[0] / 3, k = list[0] % 3, u = list[1] / 3, l = list[1] % 3;
    if (triangles[t][k] == triangles[u][l]) ++e.misoriented_edges;
    e.neighbour[t][k] = u;
    e.neighbour[u][l] = t;
    const Vec3<double>& nt = normal[t];
    const Vec3<double>& nu = normal[u];
    const double angle = std::atan2(norm(cross(nt, nu)), dot(nt, nu));
    EdgeKind kt = EdgeKind::flat, ku = EdgeKind::flat;
    if (angle >= flat_angle) {
      const Vec3<double>& a = vertices[triangles[t][k]];
      const Vec3<double>& far_u = vertices[triangles[u][(l + 2) % 3]];
      const Vec3<double>& far_t = vertices[triangles[t][(k + 2) % 3]];
      kt = dot(nt, far_u - a) < 0 ? EdgeKind::convex : EdgeKind::concave;
      ku = dot(nu, far_t - a) < 0 ? EdgeKind::convex : EdgeKind::concave;
    }
    e.kind[t][k] = kt;
    e.kind[u][l] = ku;
  }
  return e;
}

// The records kernels/geometry/mesh_contact.hpp reads, and each vertex's incident edges.
template <class Real>
struct PackedMesh {
  std::vector<MeshTriangle<Real>> triangles;
  std::vector<int> vertex_offsets;  // size vertices + 1
  std::vector<Vec3<Real>> vertex_edge_vectors;
};

template <class Real>
PackedMesh<Real> pack_mesh_triangles(const std::vector<Vec3<double>>& vertices,
                                     const std::vector<std::array<int, 3>>& triangles, const MeshEdges& edges) {
  const int n = int(triangles.size()), nv = int(vertices.size());
  PackedMesh<Real> p;
  p.triangles.resize(n);
  std::vector<Vec3<Real>> vr(nv);
  for (int i = 0; i < nv; ++i) vr[i] = Vec3<Real>(vertices[i]);

  // Owners: an edge's smaller triangle index; a vertex's smallest incident triangle.
  std::vector<int> vertex_owner(nv, n);
  std::vector<char> vertex_claims(nv, 0);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = triangles[t][k], b = triangles[t][(k + 1) % 3];
      vertex_owner[a] = std::min(vertex_owner[a], t);
      const EdgeKind kind = edges.kind[t][k];
      if (kind == EdgeKind::convex || kind == EdgeKind::open) vertex_claims[a] = vertex_claims[b] = 1;
    }

  for (int t = 0; t < n; ++t) {
    const auto& tri = triangles[t];
    MeshTriangle<Real>& m = p.triangles[t];
    const Vec3<double> nt = triangle_normal(vertices[tri[0]], vertices[tri[1]], vertices[tri[2]]);
    m.normal = Vec3<Real>(nt);
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3], u = edges.neighbour[t][k];
      m.v[k] = vr[a];
      m.vertex_id[k] = a;
      m.kind[k] = edges.kind[t][k];
      if (u < 0 || t < u) m.flags |= MeshFlag::edge_owner << k;
      if (a < b) m.flags |= MeshFlag::edge_first_low << k;
      if (vertex_owner[a] == t) m.flags |= MeshFlag::vertex_owner << k;
      if (vertex_claims[a]) m.flags |= MeshFlag::vertex_claims << k;
      const Vec3<double> ab = vertices[b] - vertices[a];
      if (m.kind[k] != EdgeKind::flat) {
        m.side[k] = Vec3<Real>(normalized(cross(ab, nt)));
      } else if (t < u) {
        // Shared plane through the edge, along the mean normal: points on it are equally far
        // from both planes, so the face overlap is continuous where the owner changes.
        const Vec3<double>& cu = vertices[triangles[u][0]];
        const Vec3<double> nu = triangle_normal(cu, vertices[triangles[u][1]], vertices[triangles[u][2]]);
        m.side[k] = Vec3<Real>(normalized(cross(ab, nt + nu)));
      }
      if (m.kind[k] == EdgeKind::concave) {
        // The neighbour's height over the edge: its face region's depth beyond the edge.
        const auto& tu = triangles[u];
        const Vec3<double> nu = cross(vertices[tu[1]] - vertices[tu[0]], vertices[tu[2]] - vertices[tu[0]]);
        m.reach[k] = Real(norm(nu) / norm(ab));
      }
    }
  }
  // Flat edges: the neighbour gets the owner's plane negated (exact in IEEE arithmetic), then
  // every triangle copies its neighbour's plane.
  auto slot = [&](int u, int t) {
    for (int l = 0; l < 3; ++l)
      if (edges.neighbour[u][l] == t) return l;
    return -1;
  };
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const int u = edges.neighbour[t][k];
      if (edges.kind[t][k] == EdgeKind::flat && u < t) p.triangles[t].side[k] = -p.triangles[u].side[slot(u, t)];
    }
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const int u = edges.neighbour[t][k];
      if (u >= 0) p.triangles[t].neighbour_side[k] = p.triangles[u].side[slot(u, t)];
    }

  // Incident edges of each vertex, once each, as w − v in Real.
  std::vector<std::vector<int>> around(nv);
  for (const auto& tri : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3];
      for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, a}}) {
        auto& l = around[x];
        if (std::find(l.begin(), l.end(), y) == l.end()) l.push_back(y);
      }
    }
  p.vertex_offsets.assign(nv + 1, 0);
  for (int v = 0; v < nv; ++v) {
    p.vertex_offsets[v + 1] = p.vertex_offsets[v] + int(around[v].size());
    for (int w : around[v]) p.vertex_edge_vectors.push_back(vr[w] - vr[v]);
  }
  return p;
}

}  // namespace tumbler
