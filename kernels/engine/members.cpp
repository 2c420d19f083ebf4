#include "kernels/engine/members.hpp"

#include <cmath>

#include "core/error.hpp"

namespace tumbler {

ModelTables merge_member_tables(const std::vector<ModelTables>& members) {
  ModelTables t;
  if (members.empty()) return t;
  const std::size_t ns = members[0].species.size(), nm = members[0].pairs.size(), M = members.size();
  t.pairs.assign(M * nm, std::vector<PairParams<double>>(M * nm));
  for (std::size_t m = 0; m < M; ++m) {
    const ModelTables& a = members[m];
    for (std::size_t s = 0; s < ns; ++s) {
      SpeciesParams<double> p = a.species[s];
      p.material += int(m * nm);
      t.species.push_back(p);
      t.species_names.push_back(a.species_names[s]);
    }
    for (std::size_t k = 0; k < nm; ++k) {
      t.material_names.push_back(a.material_names[k]);
      for (std::size_t l = 0; l < nm; ++l) t.pairs[m * nm + k][m * nm + l] = a.pairs[k][l];
    }
  }
  return t;
}

namespace {
[[noreturn]] void differs(const Scene& s, std::size_t m, const std::string& what) {
  throw Error(s.source_path, "ensemble member " + std::to_string(m) + " cannot share a batch with member 0: " + what,
              "members that differ only in coefficients, counts, fractions and the drum's turn (or run the members as "
              "separate processes: --jobs J)");
}
bool same(const Vec3d& a, const Vec3d& b) { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }
}  // namespace

void check_batch_members(const std::vector<Scene>& members, const std::vector<double>& skins, const std::vector<double>& cells) {
  if (members.empty()) throw Error("batch", "a batch needs at least one member");
  const Scene& a = members[0];
  for (std::size_t m = 0; m < members.size(); ++m) {
    const Scene& b = members[m];
    if (!b.numerics.sort_particles) differs(b, m, "[numerics].sort_particles = false is not batched");
    if (m == 0) continue;
    if (b.simulation.dt != a.simulation.dt) differs(b, m, "its time step differs");
    if (b.simulation.end_time != a.simulation.end_time) differs(b, m, "its end time differs");
    if (!same(b.simulation.gravity, a.simulation.gravity)) differs(b, m, "its gravity differs");
    if (b.simulation.precision != a.simulation.precision) differs(b, m, "its precision differs");
    if (b.species.size() != a.species.size() || b.materials.size() != a.materials.size()) differs(b, m, "its species or materials differ in number");
    for (std::size_t s = 0; s < a.species.size(); ++s)
      if (b.species[s].shape != a.species[s].shape || b.species[s].material != a.species[s].material)
        differs(b, m, "species '" + b.species[s].name + "' differs in shape or material");
    if (skins[m] != skins[0]) differs(b, m, "its neighbour skin differs (it comes from the smallest particle)");
    if (cells[m] != cells[0]) differs(b, m, "its cell size differs (it comes from the largest particle)");
    const DrumSpec &da = a.drum, &db = b.drum;
    if (da.enabled != db.enabled || !same(da.center, db.center) || !same(da.axis, db.axis) || da.radius != db.radius ||
        da.length != db.length || da.end_plates != db.end_plates || da.mantle_material != db.mantle_material ||
        da.end_material != db.end_material)
      differs(b, m, "its drum differs in geometry or material");
    if (b.planes.size() != a.planes.size()) differs(b, m, "its planes differ");
    for (std::size_t k = 0; k < a.planes.size(); ++k) {
      const PlaneSpec &pa = a.planes[k], &pb = b.planes[k];
      if (!same(pa.point, pb.point) || !same(pa.normal, pb.normal) || pa.material != pb.material || pa.finite != pb.finite ||
          !same(pa.u_axis, pb.u_axis) || pa.half_length_u != pb.half_length_u || pa.half_length_v != pb.half_length_v)
        differs(b, m, "plane '" + pb.name + "' differs");
    }
    if (b.meshes.size() != a.meshes.size()) differs(b, m, "its mesh walls differ");
    for (std::size_t k = 0; k < a.meshes.size(); ++k) {
      const MeshSpec &ma = a.meshes[k], &mb = b.meshes[k];
      if (ma.path != mb.path || ma.material != mb.material || ma.scale != mb.scale || !same(ma.offset, mb.offset) ||
          !same(ma.rotation_axis, mb.rotation_axis) || ma.rotation_angle != mb.rotation_angle || ma.motion != mb.motion ||
          !same(ma.axis, mb.axis) || !same(ma.point, mb.point) || ma.angular_velocity != mb.angular_velocity ||
          !same(ma.velocity, mb.velocity) || ma.start_time != mb.start_time || ma.vertices != mb.vertices || ma.triangles != mb.triangles)
        differs(b, m, "mesh '" + mb.name + "' differs");
    }
    const NumericsSpec &na = a.numerics, &nb = b.numerics;
    if (na.skin != nb.skin || na.accumulation != nb.accumulation || na.damping != nb.damping || na.newton_tolerance != nb.newton_tolerance ||
        na.newton_max_iterations != nb.newton_max_iterations || na.contact_reuse != nb.contact_reuse ||
        na.contact_reuse_steps != nb.contact_reuse_steps || na.curvature != nb.curvature || na.separation_cache != nb.separation_cache ||
        na.solve_lanes != nb.solve_lanes || na.guard != nb.guard || na.guard_max_overlap != nb.guard_max_overlap ||
        na.guard_speed_factor != nb.guard_speed_factor)
      differs(b, m, "its [numerics] differ");
  }
}

}  // namespace tumbler
