// Set-up: the scene's species, material pairs and walls uploaded to the device once, and the
// [numerics] choices checked against what this instantiation (backend, precision, shapes) can do.
// Host code; throws tumbler::Error with the scene's key and what is valid.
#pragma once

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <string>

#include "core/error.hpp"
#include "core/exec_traits.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"
#include "kernels/engine/reports.hpp"
#include "kernels/forces/accumulation.hpp"
#include "kernels/forces/superquadric_pair.hpp"
#include "kernels/geometry/mesh_wall.hpp"
#include "kernels/geometry/walls.hpp"

namespace tumbler {

namespace detail {
template <class Real>
inline Vec3<Real> to_vec(const Vec3d& a) { return {Real(a[0]), Real(a[1]), Real(a[2])}; }
}  // namespace detail

template <class Real, class Exec>
struct DeviceTables {
  using mem = typename Exec::memory_space;
  Kokkos::View<SpeciesParams<Real>*, mem> species;
  Kokkos::View<PairParams<Real>**, mem> pairs;       // [material][material]
  Kokkos::View<PlaneWall<Position>*, mem> planes;     // walls in double: contacts see them from each particle
  DrumWall<Position> drum;
  bool has_drum = false;
  MeshWallSet<mem> meshes;                            // triangle-mesh walls (wall slots after the planes)
  int nplanes = 0, nmeshes = 0, nwalls = 0;
  Real max_bounding_radius = 0;
  double min_bounding_radius = 1e300;
  int mesh_slot0() const { return (has_drum ? 3 : 0) + nplanes; }
};

// One species as the kernels read it, at `scale` x its size (1: as the scene gives it). A scaled
// species is a smaller particle of the same density (particles that grow in place, [insertion]
// grow_from): lengths x s, mass x s^3, inertia x s^5, so that landing and contact are as for
// particles of that size. With it the turn reach of the separation bound.
template <class Real>
SpeciesParams<Real> device_species(const SpeciesParams<double>& s, double scale) {
  const double s3 = scale * scale * scale, s5 = s3 * scale * scale;
  SpeciesParams<Real> r;
  r.shape = s.shape; r.material = s.material; r.radius = Real(s.radius * scale);
  r.a = Real(s.a * scale); r.b = Real(s.b * scale); r.c = Real(s.c * scale); r.n1 = Real(s.n1); r.n2 = Real(s.n2);
  r.mass = Real(s.mass * s3); r.inv_mass = Real(s.inv_mass / s3);
  for (int e = 0; e < 3; ++e) { r.inertia[e] = Real(s.inertia[e] * s5); r.inv_inertia[e] = Real(s.inv_inertia[e] / s5); }
  r.turn_reach = r.radius * inertia_spread(r);
  return r;
}

// Species (with the turn reach of the separation bound) and material pairs.
template <class Real, class Exec>
void upload_species(const Scene& scene, const ModelTables& tables, bool has_sq, DeviceTables<Real, Exec>& d) {
  using mem = typename Exec::memory_space;
  const std::size_t ns = tables.species.size();
  d.species = Kokkos::View<SpeciesParams<Real>*, mem>("species", ns);
  auto hs = Kokkos::create_mirror_view(d.species);
  for (std::size_t k = 0; k < ns; ++k) {
    const auto& s = tables.species[k];
    const SpeciesParams<Real> r = device_species<Real>(s, 1.0);
    hs(k) = r;
    d.max_bounding_radius = std::max<Real>(d.max_bounding_radius, r.radius);
    d.min_bounding_radius = std::min(d.min_bounding_radius, s.radius);
    if (!has_sq && s.shape == kSuperquadric)
      throw Error(scene.source_path, "species '" + tables.species_names[k] + "' is a superquadric but the engine was built for spheres only");
  }
  Kokkos::deep_copy(d.species, hs);
  const std::size_t nm = tables.pairs.size();
  d.pairs = Kokkos::View<PairParams<Real>**, mem>("pairs", nm, nm);
  auto hp = Kokkos::create_mirror_view(d.pairs);
  for (std::size_t a = 0; a < nm; ++a)
    for (std::size_t b = 0; b < nm; ++b) {
      const auto& q = tables.pairs[a][b];
      hp(a, b) = PairParams<Real>{Real(q.youngs_star), Real(q.shear_star), Real(q.beta), Real(q.friction), Real(q.rolling_friction)};
    }
  Kokkos::deep_copy(d.pairs, hp);
}

// The species at `scale` x their size (device_species); the largest and smallest bounding radii,
// which size the cells and the skin, stay the full ones.
template <class Real, class Exec>
void upload_species_scale(const ModelTables& tables, double scale, DeviceTables<Real, Exec>& d) {
  auto hs = Kokkos::create_mirror_view(d.species);
  for (std::size_t k = 0; k < tables.species.size(); ++k) hs(k) = device_species<Real>(tables.species[k], scale);
  Kokkos::deep_copy(d.species, hs);
}

// Drum mantle and end plates first (wall slots 0..2), then planes, then meshes, whose triangles
// are binned with boxes grown by `reach` (the largest bounding radius plus the skin).
template <class Real, class Exec>
void upload_walls(const Scene& scene, double reach, DeviceTables<Real, Exec>& d) {
  using mem = typename Exec::memory_space;
  d.nplanes = int(scene.planes.size());
  d.planes = Kokkos::View<PlaneWall<Position>*, mem>("planes", std::max(1, d.nplanes));
  auto hpl = Kokkos::create_mirror_view(d.planes);
  for (int k = 0; k < d.nplanes; ++k) {
    const auto& ps = scene.planes[k];
    PlaneWall<Position> w;
    w.point = detail::to_vec<Position>(ps.point);
    w.normal = normalized(detail::to_vec<Position>(ps.normal));
    w.finite = ps.finite;
    if (ps.finite) {
      w.u = normalized(detail::to_vec<Position>(ps.u_axis) - dot(detail::to_vec<Position>(ps.u_axis), w.normal) * w.normal);
      w.v = cross(w.normal, w.u);
      w.half_u = ps.half_length_u; w.half_v = ps.half_length_v;
    }
    w.material = scene.material_index(ps.material);
    if (w.material < 0) throw Error(scene.source_path, "plane '" + ps.name + "' uses unknown material '" + ps.material + "'");
    hpl(k) = w;
  }
  Kokkos::deep_copy(d.planes, hpl);
  d.has_drum = scene.drum.enabled;
  if (d.has_drum) {
    const auto& s = scene.drum;
    d.drum.center = detail::to_vec<Position>(s.center);
    d.drum.axis = normalized(detail::to_vec<Position>(s.axis));
    d.drum.radius = s.radius;
    d.drum.half_length = 0.5 * s.length;
    d.drum.end_plates = s.end_plates;
    d.drum.mantle_material = scene.material_index(s.mantle_material);
    d.drum.end_material = scene.material_index(s.end_material);
    if (d.drum.mantle_material < 0 || d.drum.end_material < 0)
      throw Error(scene.source_path, "drum uses an unknown material ('" + s.mantle_material + "', '" + s.end_material + "')");
  }
  d.nmeshes = int(scene.meshes.size());
  if (d.nmeshes > 0) d.meshes = build_mesh_walls<mem>(scene, reach);
  d.nwalls = (d.has_drum ? 3 : 0) + d.nplanes + d.nmeshes;
}

// The superquadric solver's options; float cannot resolve tolerances below ~1e-5 of the size
// (docs/superquadric_contact.md), nor blockiness beyond 8.
template <class Real>
SqContactOptions<Real> solver_options(const Scene& scene, const ModelTables& tables) {
  SqContactOptions<Real> o;
  o.max_iterations = scene.numerics.newton_max_iterations;
  o.reuse_bound = Real(scene.numerics.contact_reuse);
  o.reuse_max_steps = scene.numerics.contact_reuse_steps;
  o.tolerance = Real(sizeof(Real) == 8 ? scene.numerics.newton_tolerance : std::max(scene.numerics.newton_tolerance, 2e-5));
  if (scene.numerics.curvature == CurvatureRule::Gaussian)
    throw Error(scene.source_path + " [numerics].curvature", "the 'gaussian' rule is not available in this version",
                "\"mean\" (default) or \"bounding\"");
  for (std::size_t k = 0; k < tables.species.size(); ++k) {
    const auto& sp = tables.species[k];
    const double nmax = std::max(sp.n1, sp.n2);
    if (sp.shape == kSuperquadric && sizeof(Real) == 4 && nmax > 8)
      throw Error(scene.source_path + " species '" + tables.species_names[k] + "'",
                  "blockiness " + std::to_string(nmax) + " in float precision: the contact solver is not reliable beyond 8 in float",
                  "blockiness <= 8 with precision = \"float\", or precision = \"double\" (tested to 10)");
  }
  return o;
}

// The pair kernels' policy and team shape from [numerics], checked against the backend.
template <class Real, class Exec>
void configure_pair_policy(const Scene& scene, ForceAccumulator<Real, Exec>& acc) {
  const auto& nm = scene.numerics;
  const int vl = nm.vector_length;
  if (nm.team_size < 0)
    throw Error(scene.source_path + " [numerics].team_size", "team size " + std::to_string(nm.team_size) + " is negative",
                "0 (the backend's default) or a number of rows per team");
  if (vl < 0 || vl > 32 || (vl & (vl - 1)) != 0)
    throw Error(scene.source_path + " [numerics].vector_length", "vector length " + std::to_string(vl) + " is not a power of 2 up to 32",
                "0 (the backend's default), 1, 2, 4, 8, 16 or 32");
  // Host backends run a team of one row (their vector loops are the compiler's); a GPU block
  // holds at most 1024 threads.
  if (!exec_is_device<Exec>() && nm.team_size > 1)
    throw Error(scene.source_path + " [numerics].team_size", "team size " + std::to_string(nm.team_size) + " on a host backend",
                "0 or 1: the Serial and OpenMP backends run teams of one row");
  const int threads = std::max(nm.team_size, 1) * std::max(vl, 1);
  if (exec_is_device<Exec>() && threads > 1024)
    throw Error(scene.source_path + " [numerics]", "team size x vector length = " + std::to_string(threads) + " threads",
                "at most 1024 threads a team");
  const int lanes = nm.solve_lanes;
  if (!(lanes == 0 || lanes == 1 || lanes == 4 || lanes == 8 || lanes == 16))
    throw Error(scene.source_path + " [numerics].solve_lanes", "solve lanes " + std::to_string(lanes) + " is not 0, 1, 4, 8 or 16",
                "0 (the backend's default), 1 (one solve at a time), 4, 8 or 16");
  acc.policy = nm.pair_policy;
  acc.team_size = nm.team_size;
  acc.vector_length = vl;
  acc.solve_lanes = lanes;
}

}  // namespace tumbler
