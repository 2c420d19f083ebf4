// The scene reader's tables of the walls and of where particles start (io/detail/scene_tables.hpp):
// wall.plane, wall.drum, wall.mesh, insertion, particle, initial_state. One function per table,
// each reading its keys through a Section and checking every value as it goes.
#include "io/detail/scene_tables.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "io/placed_mesh.hpp"

namespace tumbler::io::detail {
namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;

// A rotation rate (rad/s) from exactly one of period, rpm or angular_velocity, of a drum or of a
// rotating mesh. The messages: `missing_what` when none is given, `what` + " is given twice".
double rotation_rate(const Section& s, const std::string& missing_what, const std::string& what) {
  const char* speed_keys[] = {"period", "rpm", "angular_velocity"};
  std::vector<std::string> given;
  for (const char* k : speed_keys)
    if (s.has(k)) given.push_back(k);
  const std::string valid = "exactly one of period (s, > 0), rpm (turns per minute) or angular_velocity (rad/s)";
  if (given.empty()) throw Error(s.ctx().where(s.key_path("period"), s.line()), missing_what, valid);
  if (given.size() > 1) s.fail(given[1], what + " is given twice (" + join(given, " and ") + ")", valid);
  double omega;
  if (given[0] == "period")
    omega = 2 * kPi / s.req_real("period", gt(0), "s");
  else if (given[0] == "rpm")
    omega = s.req_real("rpm", any_real(), "turns per minute") * 2 * kPi / 60;
  else
    omega = s.req_real("angular_velocity", any_real(), "rad/s");
  // A finite period or rpm can still give an infinite rate (period = 5e-324, rpm = 1e308).
  s.require(std::isfinite(omega), given[0], "gives an angular velocity too large to represent", valid);
  return omega;
}

// The folder of the scene file ("" for a bare name), so relative paths read from it.
std::string folder_of(const std::string& file) {
  const auto cut = file.find_last_of('/');
  return cut == std::string::npos ? std::string() : file.substr(0, cut + 1);
}

// A finite plane's half lengths and in-plane u axis (given, or from x, or y when the normal is
// along x). p.normal is read already.
void read_plane_extent(const Section& s, PlaneSpec& p) {
  p.finite = true;
  p.half_length_u = s.req_real("half_length_u", gt(0), "m");
  p.half_length_v = s.req_real("half_length_v", gt(0), "m");
  const Vec3d n = p.normal;
  Vec3d u;
  if (s.has("u_axis")) {
    u = s.direction("u_axis", {1, 0, 0});
    const double d = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    s.require(std::abs(d) < 1e-6, "u_axis", fmt::format("is not perpendicular to the normal (cosine {})", num(d)),
              "a direction in the plane: u_axis . normal = 0");
  } else {  // an in-plane axis from x (or y when the normal is along x)
    Vec3d e = std::abs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    const double d = e[0] * n[0] + e[1] * n[1] + e[2] * n[2];
    u = {e[0] - d * n[0], e[1] - d * n[1], e[2] - d * n[2]};
    const double l = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    u = {u[0] / l, u[1] / l, u[2] / l};
  }
  p.u_axis = u;
}

}  // namespace

// ---- planes and the drum ----------------------------------------------------------------------

void read_planes(const Section& wall, Scene& sc) {
  const auto tabs = wall.tables("plane");
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(wall.ctx(), *tabs[i], fmt::format("wall.plane[{}]", i),
              {"name", "point", "normal", "material", "u_axis", "half_length_u", "half_length_v"});
    PlaneSpec p;
    p.name = s.has("name") ? s.name("name", "a unique, non-empty wall name") : fmt::format("plane{}", i);
    for (const auto& o : sc.planes)
      s.require(o.name != p.name, "name", "duplicate plane name", "a unique name per [[wall.plane]]");
    auto pt = s.opt_reals<3>("point", any_real(), "m");
    if (!pt) s.missing("point", "3 numbers: a point on the plane (m)");
    p.point = *pt;
    if (!s.has("normal")) s.missing("normal", "3 numbers, not all zero: the normal, pointing towards the particles");
    p.normal = s.direction("normal", p.normal);
    p.material = material_ref(s, "material", sc);
    const bool hu = s.has("half_length_u"), hv = s.has("half_length_v");
    if (hu != hv)
      s.fail(hu ? "half_length_v" : "half_length_u", "a finite plane needs both half_length_u and half_length_v",
             "both (m, > 0) for a finite rectangle, neither for an infinite plane");
    if (!hu && s.has("u_axis"))
      s.fail("u_axis", "u_axis is only used by a finite plane",
             "give half_length_u and half_length_v too, or drop u_axis");
    if (hu) read_plane_extent(s, p);
    sc.planes.push_back(p);
  }
}

void read_drum(const Section& wall, Scene& sc) {
  const toml::table* t = wall.table("drum");
  if (!t) return;
  Section s(wall.ctx(), *t, "wall.drum",
            {"center", "axis", "radius", "length", "end_plates", "mantle_material", "end_material", "period", "rpm",
             "angular_velocity", "start_time"});
  DrumSpec& d = sc.drum;
  d.enabled = true;
  d.center = s.vec3("center", d.center, "m");
  d.axis = s.direction("axis", d.axis);
  d.radius = s.req_real("radius", gt(0), "m");
  d.length = s.req_real("length", gt(0), "m");
  d.end_plates = s.boolean("end_plates", d.end_plates);
  d.mantle_material = material_ref(s, "mantle_material", sc);
  d.end_material = material_ref(s, "end_material", sc, d.mantle_material);
  d.angular_velocity = rotation_rate(s, "the drum speed is missing", "the drum speed");
  d.start_time = s.real("start_time", d.start_time, ge(0), "s");
}

// ---- mesh walls -------------------------------------------------------------------------------

namespace {

// name: unique among meshes and planes, and usable as the mesh's group in trajectory.h5.
std::string read_mesh_name(const Section& s, std::size_t i, const Scene& sc) {
  const std::string name = s.has("name") ? s.name("name", "a unique, non-empty wall name") : fmt::format("mesh{}", i);
  // The name is also the mesh's group in trajectory.h5 (docs/output.md).
  s.require(name != "." && name != ".." && name.find_first_of("/:") == std::string::npos, "name",
            "cannot name the mesh's group in the trajectory", "a name without '/' or ':', other than '.' and '..'");
  for (const auto& o : sc.meshes)
    s.require(o.name != name, "name", "duplicate mesh name", "a unique name per [[wall.mesh]]");
  for (const auto& o : sc.planes)
    s.require(o.name != name, "name", "the name of a [[wall.plane]] too", "a name no other wall uses");
  return name;
}

// file, material and the load-time placement: scale, then rotation, then offset.
void read_mesh_placement(const Section& s, const Scene& sc, MeshSpec& m) {
  m.file = s.name("file", "the path of an STL file (ASCII or binary), relative to the scene file");
  m.path = m.file[0] == '/' ? m.file : folder_of(sc.source_path) + m.file;
  m.material = material_ref(s, "material", sc);
  m.scale = s.real("scale", m.scale, gt(0), "file units to m");
  m.offset = s.vec3("offset", m.offset, "m");
  if (const toml::table* rt = s.table("rotation")) {
    const Section r(s.ctx(), *rt, s.path() + ".rotation", {"axis", "angle_deg"});
    if (!r.has("axis")) r.missing("axis", "3 numbers, not all zero: the axis of the load-time rotation");
    m.rotation_axis = r.direction("axis", m.rotation_axis);
    m.rotation_angle = r.req_real("angle_deg", any_real(), "degrees") * kPi / 180;
  }
}

// motion ("none", "rotation", "translation") and the keys of that motion only, start_time.
void read_mesh_motion(const Section& s, MeshSpec& m) {
  const int motion = s.choice("motion", 0, {"none", "rotation", "translation"});
  m.motion = motion == 1   ? MeshSpec::Motion::Rotation
             : motion == 2 ? MeshSpec::Motion::Translation
                           : MeshSpec::Motion::None;
  const char* rotation_keys[] = {"axis", "point", "period", "rpm", "angular_velocity"};
  if (motion != 1)
    for (const char* k : rotation_keys)
      s.require(!s.has(k), k, std::string(k) + " is only used with motion = \"rotation\"",
                "motion = \"rotation\" with axis, point and one of period, rpm or angular_velocity");
  if (motion != 2)
    s.require(!s.has("velocity"), "velocity", "velocity is only used with motion = \"translation\"",
              "motion = \"translation\" with velocity");
  if (motion == 0)
    s.require(!s.has("start_time"), "start_time", "start_time is only used by a moving mesh",
              "motion = \"rotation\" or \"translation\", or drop start_time");
  if (motion == 1) {
    if (!s.has("axis")) s.missing("axis", "3 numbers, not all zero: the rotation axis (right-hand rule)");
    m.axis = s.direction("axis", m.axis);
    m.point = s.vec3("point", m.point, "m");
    m.angular_velocity = rotation_rate(s, "the mesh's rotation speed is missing", "the rotation speed");
  }
  if (motion == 2) {
    if (!s.has("velocity")) s.missing("velocity", "3 numbers: the mesh's velocity (m/s)");
    m.velocity = s.vec3("velocity", m.velocity, "m/s");
  }
  m.start_time = s.real("start_time", m.start_time, ge(0), "s");
}

// Reads and places the STL file. Its own errors name it and the problem; this says which scene
// key led to it. The reader's warnings become scene warnings.
void load_mesh_file(const Section& s, Scene& sc, MeshSpec& m) {
  PlacedMesh mesh;
  try {
    mesh = load_placed_mesh(m.path, m.scale, m.rotation_axis, m.rotation_angle, m.offset);
  } catch (const Error& e) {
    throw Error(s.ctx().where(s.key_path("file"), line_of(s.node("file"))),
                e.where().empty() ? e.problem() : e.where() + ": " + e.problem(),
                e.valid().empty() ? "a readable ASCII or binary STL file" : e.valid());
  }
  for (const auto& w : mesh.warnings) sc.warnings.push_back(fmt::format("{} (\"{}\"): {}", s.path(), m.name, w));
  m.vertices = std::move(mesh.vertices);
  m.triangles = std::move(mesh.triangles);
}

}  // namespace

// [[wall.mesh]]: an STL surface, placed at load time (scale, then rotation, then offset) and
// optionally moving rigidly. The file is read here, so a missing or bad file is a scene error
// and the reader's warnings (degenerate facets, open edges) become scene warnings.
void read_meshes(const Section& wall, Scene& sc) {
  const auto tabs = wall.tables("mesh");
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(wall.ctx(), *tabs[i], fmt::format("wall.mesh[{}]", i),
              {"name", "file", "material", "scale", "offset", "rotation", "motion", "axis", "point", "period", "rpm",
               "angular_velocity", "start_time", "velocity"});
    MeshSpec m;
    m.name = read_mesh_name(s, i, sc);
    read_mesh_placement(s, sc, m);
    read_mesh_motion(s, m);
    load_mesh_file(s, sc, m);
    sc.meshes.push_back(std::move(m));
  }
}

// ---- where particles start: insertion, given particles, an initial state ----------------------

namespace {

// insertion.region: a box (lo, hi) or a cylinder (center, axis, radius, length).
void read_region(const Context& ctx, const toml::table& rt, RegionSpec& r) {
  // The type decides which keys are valid, so read it before the unknown-key check.
  Section probe(ctx, rt, "insertion.region", {"type", "lo", "hi", "center", "axis", "radius", "length"});
  if (!probe.has("type")) probe.missing("type", "one of \"box\", \"cylinder\"");
  const int kind = probe.choice("type", 0, {"box", "cylinder"});
  if (kind == 0) {
    Section b(ctx, rt, "insertion.region", {"type", "lo", "hi"});
    r.kind = RegionSpec::Kind::Box;
    auto lo = b.opt_reals<3>("lo", any_real(), "m");
    if (!lo) b.missing("lo", "3 numbers: the lower corner (m)");
    auto hi = b.opt_reals<3>("hi", any_real(), "m");
    if (!hi) b.missing("hi", "3 numbers: the upper corner (m)");
    r.lo = *lo;
    r.hi = *hi;
    for (int k = 0; k < 3; ++k)
      b.require(r.hi[k] > r.lo[k], "hi", fmt::format("component {} is not above lo ({})", k, num(r.lo[k])),
                "hi > lo in every component");
  } else {
    Section c(ctx, rt, "insertion.region", {"type", "center", "axis", "radius", "length"});
    r.kind = RegionSpec::Kind::Cylinder;
    r.center = c.vec3("center", r.center, "m");
    r.axis = c.direction("axis", r.axis);
    r.radius = c.req_real("radius", gt(0), "m");
    r.length = c.req_real("length", gt(0), "m");
  }
}

}  // namespace

void read_insertion(const Section& root, Scene& sc) {
  const toml::table* t = root.table("insertion");
  if (!t) return;
  Section s(root.ctx(), *t, "insertion",
            {"region", "total_count", "total_mass", "batch_size", "every_steps", "velocity", "max_attempts", "grow_from", "grow_time"});
  InsertionSpec& in = sc.insertion;
  const toml::table* rt = s.table("region");
  if (!rt)
    s.missing("region",
              "region = { type = \"box\", lo = [..], hi = [..] } or "
              "{ type = \"cylinder\", center = [..], axis = [..], radius = .., length = .. }");
  read_region(root.ctx(), *rt, in.region);
  if (s.has("total_count") && s.has("total_mass"))
    s.fail("total_mass", "both total_count and total_mass are given", "at most one of total_count or total_mass");
  in.total_count = s.integer("total_count", in.total_count, 1);
  in.total_mass = s.real("total_mass", in.total_mass, gt(0), "kg");
  in.batch_size = s.integer("batch_size", in.batch_size, 0);
  in.every_steps = s.integer("every_steps", in.every_steps, 1);
  in.velocity = s.vec3("velocity", in.velocity, "m/s");
  in.max_attempts = int(s.integer("max_attempts", in.max_attempts, 1, std::numeric_limits<int>::max()));
  in.grow_from = s.real("grow_from", in.grow_from, open_closed(0, 1), "");
  in.grow_time = s.real("grow_time", in.grow_time, gt(0), "s");
  const std::string grow_valid =
      "grow_from (the start size as a fraction of full size, in (0, 1)) with grow_time (s, > 0), both or neither";
  if (in.grows() && !s.has("grow_time")) s.missing("grow_time", grow_valid);
  if (s.has("grow_time") && !in.grows())
    s.fail("grow_time", s.has("grow_from") ? "grow_from = 1 places the particles at full size: there is nothing to grow"
                                           : "grow_time without grow_from",
           grow_valid);
  // Growth scales every particle of a species, so it suits one placement of all of them at t = 0.
  if (in.grows() && in.batch_size > 0 && (in.total_count < 0 || in.batch_size < in.total_count))
    s.fail("batch_size", "particles that grow in place are placed in one batch (a later batch would start small beside grown ones)",
           "no batch_size (all at once) with grow_from, or no grow_from with batches");
}

namespace {

std::vector<std::string> species_names(const Scene& sc) {
  std::vector<std::string> names;
  for (const auto& sp : sc.species) names.push_back(sp.name);
  return names;
}

// A given particle's orientation: a quaternion (normalised, with a warning when it was not a
// unit one), an axis and an angle, or neither (the identity).
void read_orientation(const Section& s, Scene& sc, ParticleSpec& p) {
  const bool has_q = s.has("orientation"), has_axis = s.has("rotation_axis"), has_angle = s.has("rotation_angle");
  const std::string valid_rot =
      "orientation = [w, x, y, z] (a unit quaternion, body to world), or rotation_axis = [x, y, z] with "
      "rotation_angle (rad), or neither (the body axes along x, y, z)";
  if (has_q && (has_axis || has_angle))
    s.fail(has_axis ? "rotation_axis" : "rotation_angle", "the orientation is given twice", valid_rot);
  if (has_axis != has_angle)
    s.fail(has_axis ? "rotation_axis" : "rotation_angle", "rotation_axis and rotation_angle go together", valid_rot);
  if (has_q) {
    const auto q = *s.opt_reals<4>("orientation", any_real(), "");
    const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    s.require(len > 1e-12 && std::isfinite(len), "orientation", "a quaternion of zero length is no rotation",
              valid_rot);
    for (int k = 0; k < 4; ++k) p.orientation[std::size_t(k)] = q[std::size_t(k)] / len;
    if (std::abs(len - 1) > 1e-6)
      sc.warnings.push_back(fmt::format("{}: orientation {} has length {}; normalised to [{}, {}, {}, {}]",
                                        s.ctx().where(s.key_path("orientation"), line_of(s.node("orientation"))),
                                        value_text(*s.node("orientation")), num(len), num(p.orientation[0]),
                                        num(p.orientation[1]), num(p.orientation[2]), num(p.orientation[3])));
  } else if (has_axis) {
    const Vec3d a = s.direction("rotation_axis", {0, 0, 1});
    const double angle = s.req_real("rotation_angle", any_real(), "rad");
    const double c = std::cos(0.5 * angle), sn = std::sin(0.5 * angle);
    p.orientation = {c, sn * a[0], sn * a[1], sn * a[2]};
  }
}

}  // namespace

// [[particle]]: one particle each, placed as given before insertion.
void read_particles(const Section& root, Scene& sc) {
  const auto tabs = root.tables("particle");
  const auto names = species_names(sc);
  for (std::size_t i = 0; i < tabs.size(); ++i) {
    Section s(root.ctx(), *tabs[i], fmt::format("particle[{}]", i),
              {"species", "position", "velocity", "angular_velocity", "orientation", "rotation_axis",
               "rotation_angle"});
    ParticleSpec p;
    p.origin = s.ctx().where(s.path(), s.line());
    const std::string valid = "the name of a [[species]]: " + quoted_list(names);
    auto name = s.opt_string("species", valid);
    if (!name) {
      if (sc.species.size() != 1) s.missing("species", valid + " (may be omitted only when there is exactly one species)");
      name = sc.species[0].name;
    }
    p.species = sc.species_index(*name);
    if (p.species < 0) {
      const std::string guess = closest(*name, names);
      s.fail("species", guess.empty() ? "unknown species" : "unknown species; did you mean \"" + guess + "\"?", valid);
    }
    auto x = s.opt_reals<3>("position", any_real(), "m");
    if (!x) s.missing("position", "3 numbers: the centre of the particle (m)");
    p.position = *x;
    p.velocity = s.vec3("velocity", p.velocity, "m/s");
    p.angular_velocity = s.vec3("angular_velocity", p.angular_velocity, "rad/s, world frame");
    read_orientation(s, sc, p);
    sc.particles.push_back(p);
  }
}

void read_initial_state_spec(const Section& root, Scene& sc) {
  const toml::table* t = root.table("initial_state");
  if (!t) return;
  Section s(root.ctx(), *t, "initial_state", {"file", "format", "frame", "time"});
  InitialStateSpec& is = sc.initial_state;
  is.file = s.name("file", "the path of a CSV file or of a trajectory.h5, relative to the scene file");
  is.path = (!is.file.empty() && is.file[0] == '/') ? is.file : folder_of(sc.source_path) + is.file;
  auto ends_with = [&](const char* e) {
    const std::string x(e);
    return is.file.size() >= x.size() && is.file.compare(is.file.size() - x.size(), x.size(), x) == 0;
  };
  int fmt_def = -1;
  if (ends_with(".csv") || ends_with(".CSV")) fmt_def = 0;
  if (ends_with(".h5") || ends_with(".hdf5")) fmt_def = 1;
  const int f = s.choice("format", fmt_def, {"csv", "trajectory"});
  if (f < 0)
    s.missing("format", "\"csv\" or \"trajectory\" (may be omitted for a file name ending in .csv, .h5 or .hdf5)");
  is.format = f == 0 ? InitialStateSpec::Format::Csv : InitialStateSpec::Format::Trajectory;
  if (is.format == InitialStateSpec::Format::Csv)
    for (const char* k : {"frame", "time"})
      s.require(!s.has(k), k, std::string(k) + " selects a frame of a trajectory, not of a CSV file",
                "drop " + std::string(k) + ", or format = \"trajectory\"");
  if (s.has("frame") && s.has("time"))
    s.fail("time", "both frame and time are given", "at most one of frame (an index) or time (s)");
  is.frame = s.integer("frame", is.frame, std::numeric_limits<std::int64_t>::min());
  is.time = s.real("time", is.time, ge(0), "s");
}

}  // namespace tumbler::io::detail
