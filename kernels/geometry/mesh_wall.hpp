// Triangle-mesh walls in the engine: the scene's meshes packed into device Views, each with a
// uniform grid of its triangles in its own (body) frame, and the rigid motion that maps a
// particle into that frame.
//
// Broad phase. Each triangle is binned once, at set-up, into every cell whose box, grown by
// `reach` (the largest particle bounding radius plus the skin), it overlaps (a separating-axis
// test). A particle of bounding radius r <= reach touching a triangle has a point of the triangle
// within reach of its centre, so inside its cell's grown box: the cell holding the centre lists
// every triangle the particle can touch; nothing is rebuilt as the particles move.
//
// Moving meshes. Rather than moving the triangles, each particle is mapped into the body frame
// (x_b = R(-theta)(x - p) + p for a rotation about the axis through p, x_b = x - v t for a
// translation), the contact is found there, and its normal and contact offset are turned back.
// Everything is in double (the positions' precision): mesh_triangle_contact's exact tie rules
// need the triangle's vertices and edge vectors bit for bit as packed, so the contact is
// computed at the body-frame centre and only its result, relative to the particle, is rounded to
// the kernel's Real (as walls.hpp does for the drum mantle).
#pragma once

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/kokkos_compat.hpp"
#include "core/scene.hpp"
#include "kernels/geometry/mesh_contact.hpp"
#include "kernels/geometry/mesh_topology.hpp"

namespace tumbler {

// One mesh wall as the kernel sees it.
struct MeshWall {
  enum : int { still = 0, rotating = 1, translating = 2 };
  Vec3<double> origin;  // the grid's low corner, body frame (m)
  double inv_cell = 0;  // 1 / cell edge (1/m)
  int dims[3] = {0, 0, 0};
  int cell_base = 0;  // its first cell in MeshWallSet::cell_offsets
  int material = 0;
  int motion = still;
  Vec3<double> axis{0, 0, 1}, pivot, velocity;  // rotation: unit axis through pivot; translation: velocity
  double omega = 0, start_time = 0;

  // The cell holding body-frame point xb, or −1 outside the grid.
  KOKKOS_INLINE_FUNCTION int cell_of(const Vec3<double>& xb) const {
    const double u[3] = {(xb.x - origin.x) * inv_cell, (xb.y - origin.y) * inv_cell, (xb.z - origin.z) * inv_cell};
    int c[3];
    for (int d = 0; d < 3; ++d) {
      if (!(u[d] >= 0.0) || !(u[d] < double(dims[d]))) return -1;  // also rejects NaN
      c[d] = int(u[d]);
    }
    return cell_base + (c[2] * dims[1] + c[1]) * dims[0] + c[0];
  }
};

// Where a mesh is at time t: turned by an angle (cosine, sine) or shifted, and how fast it moves.
struct MeshPose {
  double cos_a = 1, sin_a = 0;
  Vec3<double> shift, velocity, omega;  // translation so far; translational and angular velocity now
};

KOKKOS_INLINE_FUNCTION MeshPose mesh_pose(const MeshWall& m, double t) {
  MeshPose p;
  // Moving from start_time on, as the drum (update_drum): at t = start_time the pose is still the
  // rest pose but the velocity is already the wall's.
  if (m.motion == MeshWall::still || !(t >= m.start_time)) return p;
  const double tau = t - m.start_time;
  if (m.motion == MeshWall::rotating) {
    const double a = m.omega * tau;
    p.cos_a = kmath::cos(a);
    p.sin_a = kmath::sin(a);
    p.omega = m.omega * m.axis;
  } else {
    p.shift = tau * m.velocity;
    p.velocity = m.velocity;
  }
  return p;
}

// Rodrigues' rotation of v about the unit axis k by the angle with cosine c and sine s.
KOKKOS_INLINE_FUNCTION Vec3<double> rotate_about(const Vec3<double>& k, double c, double s, const Vec3<double>& v) {
  return c * v + s * cross(k, v) + ((1.0 - c) * dot(k, v)) * k;
}

// World point -> body frame. At rest (angle 0, no shift) this returns x bit for bit.
KOKKOS_INLINE_FUNCTION Vec3<double> mesh_to_body(const MeshWall& m, const MeshPose& p, const Vec3<double>& x) {
  if (m.motion == MeshWall::rotating) {
    if (p.sin_a == 0.0 && p.cos_a == 1.0) return x;
    return m.pivot + rotate_about(m.axis, p.cos_a, -p.sin_a, x - m.pivot);
  }
  return m.motion == MeshWall::translating ? x - p.shift : x;
}

// A body-frame direction or difference of points -> world frame.
KOKKOS_INLINE_FUNCTION Vec3<double> mesh_direction_to_world(const MeshWall& m, const MeshPose& p,
                                                            const Vec3<double>& d) {
  if (m.motion != MeshWall::rotating || (p.sin_a == 0.0 && p.cos_a == 1.0)) return d;
  return rotate_about(m.axis, p.cos_a, p.sin_a, d);
}

// A world direction or difference of points -> body frame.
KOKKOS_INLINE_FUNCTION Vec3<double> mesh_direction_to_body(const MeshWall& m, const MeshPose& p,
                                                           const Vec3<double>& d) {
  if (m.motion != MeshWall::rotating || (p.sin_a == 0.0 && p.cos_a == 1.0)) return d;
  return rotate_about(m.axis, p.cos_a, -p.sin_a, d);
}

// Body-frame (load-time) point -> world frame at pose p: where the trajectory writer draws a
// vertex of the mesh, the inverse of mesh_to_body.
KOKKOS_INLINE_FUNCTION Vec3<double> mesh_to_world(const MeshWall& m, const MeshPose& p, const Vec3<double>& xb) {
  if (m.motion == MeshWall::rotating) {
    if (p.sin_a == 0.0 && p.cos_a == 1.0) return xb;
    return m.pivot + rotate_about(m.axis, p.cos_a, p.sin_a, xb - m.pivot);
  }
  return m.motion == MeshWall::translating ? xb + p.shift : xb;
}

// The motion of a scene mesh as the engine runs it (grid and material are left unset).
inline MeshWall mesh_wall_motion(const MeshSpec& ms) {
  MeshWall w;
  w.motion = ms.motion == MeshSpec::Motion::Rotation      ? MeshWall::rotating
             : ms.motion == MeshSpec::Motion::Translation ? MeshWall::translating
                                                          : MeshWall::still;
  w.axis = normalized(Vec3<double>{ms.axis[0], ms.axis[1], ms.axis[2]});
  w.pivot = {ms.point[0], ms.point[1], ms.point[2]};
  w.velocity = {ms.velocity[0], ms.velocity[1], ms.velocity[2]};
  w.omega = ms.angular_velocity;
  w.start_time = ms.start_time;
  return w;
}

// Whether point p (body frame) lies in triangle t's face region: inside its three edge planes,
// with mesh_triangle_contact's tie rule, so across a flat edge exactly one of the two triangles
// holds a point. Superquadric contacts use it on the contact point (a point beyond a convex edge
// belongs to no face: kernels/geometry/mesh_superquadric.hpp gives the edge's or vertex's contact).
KOKKOS_INLINE_FUNCTION bool mesh_face_holds(const MeshTriangle<double>& t, const Vec3<double>& p) {
  for (int k = 0; k < 3; ++k) {
    const bool own = (t.flags & (MeshFlag::edge_owner << k)) != 0;
    const double s = detail::edge_plane_distance(p, t.v[k], t.v[(k + 1) % 3],
                                                 (t.flags & (MeshFlag::edge_first_low << k)) != 0, t.side[k]);
    if (detail::beyond(s, t.side[k], own)) return false;
  }
  return true;
}

namespace detail {

// Whether triangle (a, b, c), given relative to a cube's centre, overlaps the cube of half-width h:
// the separating-axis test of T. Akenine-Möller, "Fast 3D triangle-box overlap testing" (J. Graphics
// Tools 6, 2001): the box's three axes, the triangle's normal and the nine edge-axis cross products.
// Host only (set-up); a touching configuration counts as overlapping.
inline bool triangle_overlaps_box(const Vec3<double>& a, const Vec3<double>& b, const Vec3<double>& c, double h) {
  const Vec3<double> v[3] = {a, b, c};
  for (int d = 0; d < 3; ++d) {
    const double lo = std::min({a[d], b[d], c[d]}), hi = std::max({a[d], b[d], c[d]});
    if (lo > h || hi < -h) return false;
  }
  const Vec3<double> e[3] = {b - a, c - b, a - c};
  const Vec3<double> n = cross(e[0], e[1]);
  {
    const double r = h * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z));
    if (std::fabs(dot(n, a)) > r) return false;
  }
  const Vec3<double> axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const auto& ed : e)
    for (const auto& ax : axes) {
      const Vec3<double> l = cross(ed, ax);
      if (dot(l, l) == 0.0) continue;
      double lo = 1e300, hi = -1e300;
      for (const auto& p : v) {
        const double s = dot(l, p);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
      const double r = h * (std::fabs(l.x) + std::fabs(l.y) + std::fabs(l.z));
      if (lo > r || hi < -r) return false;
    }
  return true;
}

}  // namespace detail

// Every mesh wall of a scene: triangles and cells of all meshes in shared Views.
template <class MemorySpace>
struct MeshWallSet {
  int count = 0;
  Kokkos::View<MeshWall*, MemorySpace> walls;
  Kokkos::View<MeshPose*, MemorySpace> poses;  // each wall's pose at the current step (set per step)
  Kokkos::View<MeshTriangle<double>*, MemorySpace> triangles;
  Kokkos::View<int*, MemorySpace> cell_offsets;    // cell c: [cell_offsets(c), cell_offsets(c + 1))
  Kokkos::View<int*, MemorySpace> cell_triangles;  // into triangles
  MeshVertexEdges<double, MemorySpace> vertex_edges;
  std::int64_t total_triangles = 0, total_cells = 0, binned = 0;  // for reports
};

// Packs and bins the scene's meshes (host work, once). reach: the growth of each triangle's box
// (m); max_cells: a mesh's grid is coarsened until it has at most this many cells.
template <class MemorySpace>
MeshWallSet<MemorySpace> build_mesh_walls(const Scene& scene, double reach,
                                          std::int64_t max_cells = std::int64_t(1) << 21) {
  MeshWallSet<MemorySpace> set;
  set.count = int(scene.meshes.size());
  std::vector<MeshWall> walls;
  std::vector<MeshTriangle<double>> tris;
  std::vector<int> vertex_offsets{0}, cell_offsets{0}, cell_tris;
  std::vector<Vec3<double>> edge_vectors;
  for (const MeshSpec& ms : scene.meshes) {
    const std::string where = scene.source_path + " wall.mesh '" + ms.name + "'";
    if (ms.triangles.empty()) throw Error(where, "the mesh has no triangles", "a mesh with at least one triangle");
    MeshWall w = mesh_wall_motion(ms);
    w.material = scene.material_index(ms.material);
    if (w.material < 0) throw Error(where, "uses unknown material '" + ms.material + "'");

    std::vector<Vec3<double>> v(ms.vertices.size());
    Vec3<double> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (std::size_t i = 0; i < v.size(); ++i) {
      v[i] = {ms.vertices[i][0], ms.vertices[i][1], ms.vertices[i][2]};
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], v[i][d]);
        hi[d] = std::max(hi[d], v[i][d]);
      }
    }
    for (const auto& t : ms.triangles)
      for (int k : t)
        if (k < 0 || k >= int(v.size())) throw Error(where, "a triangle refers to a vertex that does not exist");
    const PackedMesh<double> packed = pack_mesh_triangles<double>(v, ms.triangles, mesh_edges(v, ms.triangles));

    // Grid over the grown bounding box: cells of about two reaches, coarsened to max_cells.
    double cell = std::max(2.0 * reach, 1e-12 * std::max(1.0, norm(hi - lo)));
    std::int64_t n[3];
    auto size_grid = [&] {
      for (int d = 0; d < 3; ++d)
        n[d] = std::max<std::int64_t>(1, std::int64_t(std::ceil((hi[d] - lo[d] + 2 * reach) / cell)));
    };
    size_grid();
    while (n[0] * n[1] * n[2] > max_cells) {
      cell *= std::cbrt(double(n[0] * n[1] * n[2]) / double(max_cells)) * 1.01;
      size_grid();
    }
    w.origin = lo - Vec3<double>{reach, reach, reach};
    w.inv_cell = 1.0 / cell;
    for (int d = 0; d < 3; ++d) w.dims[d] = int(n[d]);
    w.cell_base = int(cell_offsets.size()) - 1;
    const std::int64_t ncell = n[0] * n[1] * n[2];

    const int tri_base = int(tris.size()), vertex_base = int(vertex_offsets.size()) - 1;
    const int edge_base = int(edge_vectors.size());
    std::vector<std::vector<int>> in_cell(static_cast<std::size_t>(ncell));
    for (std::size_t t = 0; t < packed.triangles.size(); ++t) {
      MeshTriangle<double> m = packed.triangles[t];
      int c0[3], c1[3];
      for (int d = 0; d < 3; ++d) {
        const double a = std::min({m.v[0][d], m.v[1][d], m.v[2][d]}) - reach - w.origin[d];
        const double b = std::max({m.v[0][d], m.v[1][d], m.v[2][d]}) + reach - w.origin[d];
        c0[d] = std::clamp(int(std::floor(a / cell)), 0, w.dims[d] - 1);
        c1[d] = std::clamp(int(std::floor(b / cell)), 0, w.dims[d] - 1);
      }
      // Only the cells whose box, grown by reach, the triangle itself overlaps (a long diagonal
      // triangle misses half the cells of its bounding box).
      const double half = 0.5 * cell + reach;
      for (int z = c0[2]; z <= c1[2]; ++z)
        for (int y = c0[1]; y <= c1[1]; ++y)
          for (int x = c0[0]; x <= c1[0]; ++x) {
            const Vec3<double> centre = w.origin + Vec3<double>{(x + 0.5) * cell, (y + 0.5) * cell, (z + 0.5) * cell};
            if (!detail::triangle_overlaps_box(m.v[0] - centre, m.v[1] - centre, m.v[2] - centre, half)) continue;
            in_cell[std::size_t((z * w.dims[1] + y) * w.dims[0] + x)].push_back(tri_base + int(t));
          }
      for (int k = 0; k < 3; ++k) m.vertex_id[k] += vertex_base;
      tris.push_back(m);
    }
    for (const auto& l : in_cell) {
      cell_tris.insert(cell_tris.end(), l.begin(), l.end());
      cell_offsets.push_back(int(cell_tris.size()));
    }
    for (std::size_t i = 1; i < packed.vertex_offsets.size(); ++i)
      vertex_offsets.push_back(edge_base + packed.vertex_offsets[i]);
    edge_vectors.insert(edge_vectors.end(), packed.vertex_edge_vectors.begin(), packed.vertex_edge_vectors.end());
    walls.push_back(w);
    set.total_cells += ncell;
  }
  set.total_triangles = std::int64_t(tris.size());
  set.binned = std::int64_t(cell_tris.size());

  auto upload = [](const auto& host, auto& view, const char* label) {
    using V = std::remove_reference_t<decltype(view)>;
    view = V(std::string(label), std::max<std::size_t>(1, host.size()));
    auto h = Kokkos::create_mirror_view(view);
    for (std::size_t i = 0; i < host.size(); ++i) h(i) = host[i];
    Kokkos::deep_copy(view, h);
  };
  upload(walls, set.walls, "mesh_walls");
  set.poses = Kokkos::View<MeshPose*, MemorySpace>("mesh_poses", walls.size());
  upload(tris, set.triangles, "mesh_triangles");
  upload(cell_offsets, set.cell_offsets, "mesh_cell_offsets");
  upload(cell_tris, set.cell_triangles, "mesh_cell_triangles");
  Kokkos::View<int*, MemorySpace> vo;
  upload(vertex_offsets, vo, "mesh_vertex_offsets");
  Kokkos::View<double* [3], MemorySpace> ev("mesh_edge_vectors", std::max<std::size_t>(1, edge_vectors.size()));
  auto hev = Kokkos::create_mirror_view(ev);
  for (std::size_t i = 0; i < edge_vectors.size(); ++i)
    for (int d = 0; d < 3; ++d) hev(i, d) = edge_vectors[i][d];
  Kokkos::deep_copy(ev, hev);
  set.vertex_edges.offsets = vo;
  set.vertex_edges.vectors = ev;
  return set;
}

}  // namespace tumbler
