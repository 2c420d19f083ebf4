#include "io/initial_state.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "core/error.hpp"
#include "io/trajectory_reader.hpp"
#include "kernels/geometry/superquadric_contact.hpp"
#include "kernels/geometry/superquadric_wall.hpp"

namespace tumbler::io {
namespace {

std::string num(double x) { return fmt::format("{}", x); }

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

std::string species_list(const Scene& sc) {
  std::vector<std::string> q;
  for (const auto& sp : sc.species) q.push_back("\"" + sp.name + "\"");
  return join(q);
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') { out.push_back(trim(cur)); cur.clear(); }
    else cur += c;
  }
  out.push_back(trim(cur));
  return out;
}

// Normalises q in place; a warning when it was not a unit quaternion (beyond rounding).
void normalise(std::array<double, 4>& q, const std::string& where, Scene& sc) {
  const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(len > 1e-12) || !std::isfinite(len))
    throw Error(where, fmt::format("orientation ({}, {}, {}, {}) has zero length: no rotation", num(q[0]), num(q[1]),
                                   num(q[2]), num(q[3])),
                "a unit quaternion (w, x, y, z), body to world; (1, 0, 0, 0) for the body axes along x, y, z");
  const std::array<double, 4> was = q;
  for (auto& c : q) c /= len;
  if (std::abs(len - 1) > 1e-6)
    sc.warnings.push_back(fmt::format("{}: orientation ({}, {}, {}, {}) has length {}; normalised to ({}, {}, {}, {})",
                                      where, num(was[0]), num(was[1]), num(was[2]), num(was[3]), num(len), num(q[0]),
                                      num(q[1]), num(q[2]), num(q[3])));
}

std::vector<ParticleSpec> read_csv(Scene& sc) {
  const InitialStateSpec& is = sc.initial_state;
  std::ifstream in(is.path, std::ios::binary);
  if (!in)
    throw Error(sc.source_path + ": initial_state.file", "cannot open \"" + is.path + "\"",
                "the path of a readable CSV file, relative to the scene file");
  const auto& known = initial_state_columns();
  std::vector<int> col_of(known.size(), -1);  // column of each known name
  std::vector<std::string> header;
  std::vector<ParticleSpec> out;
  std::string line;
  int lineno = 0;
  const std::string valid_cols =
      "a header line naming the columns: species, x, y, z (required); vx, vy, vz, wx, wy, wz (optional, 0); "
      "qw, qx, qy, qz (optional, all four or none)";
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = fmt::format("{}:{}", is.path, lineno);
    auto fields = split_csv(t);
    if (header.empty()) {
      header = fields;
      for (std::size_t c = 0; c < header.size(); ++c) {
        const auto it = std::find(known.begin(), known.end(), header[c]);
        if (it == known.end())
          throw Error(where, "unknown column \"" + header[c] + "\"", valid_cols);
        const std::size_t k = std::size_t(it - known.begin());
        if (col_of[k] >= 0) throw Error(where, "column \"" + header[c] + "\" appears twice", valid_cols);
        col_of[k] = int(c);
      }
      for (const char* req : {"species", "x", "y", "z"}) {
        const std::size_t k = std::size_t(std::find(known.begin(), known.end(), req) - known.begin());
        if (col_of[k] < 0) throw Error(where, std::string("required column \"") + req + "\" is missing", valid_cols);
      }
      int nq = 0;
      for (const char* qc : {"qw", "qx", "qy", "qz"})
        nq += col_of[std::size_t(std::find(known.begin(), known.end(), qc) - known.begin())] >= 0;
      if (nq != 0 && nq != 4)
        throw Error(where, fmt::format("{} of the four orientation columns qw, qx, qy, qz are given", nq), valid_cols);
      continue;
    }
    if (fields.size() != header.size())
      throw Error(where, fmt::format("{} fields, but the header names {} columns", fields.size(), header.size()),
                  "one value per column of the header: " + join(header));
    ParticleSpec p;
    p.origin = where;
    const std::string& name = fields[std::size_t(col_of[0])];
    p.species = sc.species_index(name);
    if (p.species < 0)
      throw Error(where + " column species", "unknown species \"" + name + "\"",
                  "the name of a [[species]] of the scene: " + species_list(sc));
    std::array<double, 13> v{};  // values of the numeric columns, in the order of `known` (from x)
    for (std::size_t k = 1; k < known.size(); ++k) {
      if (col_of[k] < 0) continue;
      const std::string& f = fields[std::size_t(col_of[k])];
      char* end = nullptr;
      errno = 0;
      const double x = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || errno == ERANGE || !std::isfinite(x))
        throw Error(where + " column " + known[k], "value \"" + f + "\" is not a finite number",
                    "a finite number in SI units (m, m/s, rad/s; the quaternion is dimensionless)");
      v[k - 1] = x;
    }
    p.position = {v[0], v[1], v[2]};
    p.velocity = {v[3], v[4], v[5]};
    p.angular_velocity = {v[6], v[7], v[8]};
    if (col_of[10] >= 0) p.orientation = {v[9], v[10], v[11], v[12]};  // qw..qz, else the identity
    normalise(p.orientation, where + " columns qw, qx, qy, qz", sc);
    out.push_back(p);
  }
  if (header.empty())
    throw Error(is.path, "the file has no header line (and no particles)", valid_cols);
  return out;
}

std::vector<ParticleSpec> read_trajectory_frame(Scene& sc) {
  InitialStateSpec& is = sc.initial_state;
  const Trajectory traj = open_trajectory(is.path);
  const std::int64_t n = traj.frame_count();
  const std::string key = sc.source_path + ": initial_state";
  if (n == 0) throw Error(key + ".file", "\"" + is.path + "\" holds no complete frame", "a trajectory.h5 with frames");
  std::int64_t k = 0;
  if (is.time >= 0) {
    // Frames fall on time steps, so a frame within half a step of the time asked for is at it.
    double best = 1e300;
    std::vector<double> times(static_cast<std::size_t>(n));
    for (std::int64_t j = 0; j < n; ++j) {
      times[std::size_t(j)] = traj.read_frame(j, 0).time;
      const double d = std::abs(times[std::size_t(j)] - is.time);
      if (d < best) best = d, k = j;
    }
    const double tol = 0.5 * traj.metadata().dt + 1e-12 * std::max(1.0, is.time);
    if (best > tol)
      throw Error(key + ".time", fmt::format("value {}: no frame of \"{}\" at this time (nearest: frame {} at t = {:.9g} s)",
                                             num(is.time), is.path, k, times[std::size_t(k)]),
                  fmt::format("the time of one of its {} frames, from {:.9g} s to {:.9g} s (within half a time step), or "
                              "frame = an index",
                              n, times.front(), times.back()));
  } else {
    k = is.frame < 0 ? n + is.frame : is.frame;
    if (k < 0 || k >= n)
      throw Error(key + ".frame", fmt::format("value {}: \"{}\" has {} frames", is.frame, is.path, n),
                  fmt::format("an index in [0, {}], or negative from the end: -1 the last (default) to {}", n - 1, -n));
  }
  const TrajectoryFrame f =
      traj.read_frame(k, kId | kSpecies | kPosition | kVelocity | kAngularVelocity | kOrientation);
  is.frame_used = k;
  is.frame_time = f.time;
  // Species by name; a species of another size keeps the scene's size, with a warning.
  const auto& tsp = traj.species();
  std::vector<int> map(tsp.size(), -1);
  for (std::size_t j = 0; j < tsp.size(); ++j) {
    map[j] = sc.species_index(tsp[j].name);
    if (map[j] < 0) continue;
    const SpeciesSpec& s = sc.species[std::size_t(map[j])];
    bool same = (tsp[j].shape == 1) == (s.shape == ShapeKind::Superquadric);
    for (int d = 0; d < 3; ++d) same = same && std::abs(tsp[j].semi_axes[std::size_t(d)] - s.semi_axes[std::size_t(d)]) <= 1e-9 * s.semi_axes[std::size_t(d)];
    if (!same)
      sc.warnings.push_back(fmt::format("{}: species \"{}\" has another shape or size in \"{}\" (semi-axes {} x {} x {} m) "
                                        "than in the scene; its particles take the scene's",
                                        key, tsp[j].name, is.path, num(tsp[j].semi_axes[0]), num(tsp[j].semi_axes[1]),
                                        num(tsp[j].semi_axes[2])));
  }
  // In id order, so a run that gave ids 0..N-1 gives the same ids again.
  std::vector<std::size_t> order(f.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f.id[a] < f.id[b]; });
  std::vector<ParticleSpec> out;
  out.reserve(f.size());
  for (std::size_t i : order) {
    ParticleSpec p;
    p.origin = fmt::format("{} frame {} particle id {}", is.path, k, f.id[i]);
    const int ts = f.species[i];
    if (ts < 0 || std::size_t(ts) >= tsp.size())
      throw Error(p.origin, fmt::format("species index {} is not in the file's species table", ts),
                  fmt::format("an index in [0, {})", tsp.size()));
    p.species = map[std::size_t(ts)];
    if (p.species < 0)
      throw Error(key + ".file", "\"" + is.path + "\" has particles of species \"" + tsp[std::size_t(ts)].name +
                                     "\", which the scene does not define",
                  "a [[species]] of that name in the scene (known: " + species_list(sc) + ")");
    p.position = f.position[i];
    p.velocity = f.velocity[i];
    p.angular_velocity = f.angular_velocity[i];
    p.orientation = f.orientation[i];
    normalise(p.orientation, p.origin, sc);
    out.push_back(p);
  }
  return out;
}

// ---- geometry ---------------------------------------------------------------------------------

using V3 = Vec3<double>;
V3 v3(const Vec3d& a) { return {a[0], a[1], a[2]}; }

struct Body {
  bool sphere;
  SuperquadricShape<double> shape;
  double radius;  // bounding radius
  double min_semi;
};

std::vector<Body> bodies(const Scene& sc) {
  std::vector<Body> b;
  for (const auto& s : sc.species) {
    Body x;
    x.sphere = s.shape == ShapeKind::Sphere;
    x.shape = {s.semi_axes[0], s.semi_axes[1], s.semi_axes[2], s.n1, s.n2};
    x.radius = x.sphere ? s.radius : bounding_radius(x.shape);
    x.min_semi = x.sphere ? s.radius : std::min({s.semi_axes[0], s.semi_axes[1], s.semi_axes[2]});
    b.push_back(x);
  }
  return b;
}

Quat<double> quat(const ParticleSpec& p) {
  return {p.orientation[0], p.orientation[1], p.orientation[2], p.orientation[3]};
}

double pair_overlap(const Body& A, const ParticleSpec& a, const Body& B, const ParticleSpec& b) {
  const V3 xa = v3(a.position), xb = v3(b.position);
  if (A.sphere && B.sphere) return A.radius + B.radius - norm(xb - xa);
  if (A.sphere) return sphere_superquadric_contact(xa, A.radius, B.shape, xb, quat(b)).overlap;
  if (B.sphere) return sphere_superquadric_contact(xb, B.radius, A.shape, xa, quat(a)).overlap;
  const auto r = superquadric_contact(A.shape, xa, quat(a), B.shape, xb, quat(b));
  return r.contact ? r.overlap : 0.0;
}

// Depth of the particle behind a plane (point, unit normal towards the particles); > 0 overlaps.
double plane_overlap(const Body& A, const ParticleSpec& a, const V3& point, const V3& normal) {
  const double h = dot(v3(a.position) - point, normal);
  if (A.sphere) return A.radius - h;
  const auto r = superquadric_plane_contact(A.shape, v3(a.position), quat(a), point, normal);
  return r.contact ? r.overlap : 0.0;
}

double drum_overlap(const Body& A, const ParticleSpec& a, const DrumSpec& d) {
  const V3 rel = v3(a.position) - v3(d.center), axis = v3(d.axis);
  const double rho = norm(rel - dot(rel, axis) * axis);
  if (A.sphere) return rho + A.radius - d.radius;
  const auto r = superquadric_drum_contact(A.shape, v3(a.position), quat(a), v3(d.center), axis, d.radius);
  return r.contact ? r.overlap : 0.0;
}

}  // namespace

const std::vector<std::string>& initial_state_columns() {
  static const std::vector<std::string> c{"species", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz",
                                          "qw", "qx", "qy", "qz"};
  return c;
}

std::vector<ParticleSpec> read_initial_state(Scene& scene) {
  auto out = scene.initial_state.format == InitialStateSpec::Format::Csv ? read_csv(scene) : read_trajectory_frame(scene);
  scene.initial_state.count = std::int64_t(out.size());
  return out;
}

GivenOverlaps given_particle_overlaps(const Scene& sc) {
  GivenOverlaps g;
  const auto b = bodies(sc);
  const auto& P = sc.particles;
  double rmax = 0;
  for (const auto& p : P) rmax = std::max(rmax, b[std::size_t(p.species)].radius);
  // Pairs: a hash grid of cells of one bounding diameter, so only the 27 neighbouring cells meet.
  const double cell = 2 * rmax;
  using Key = std::tuple<long long, long long, long long>;
  std::map<Key, std::vector<std::size_t>> grid;
  auto key = [&](const Vec3d& x) {
    return Key{(long long)std::floor(x[0] / cell), (long long)std::floor(x[1] / cell), (long long)std::floor(x[2] / cell)};
  };
  for (std::size_t i = 0; i < P.size(); ++i) grid[key(P[i].position)].push_back(i);
  for (std::size_t i = 0; i < P.size(); ++i) {
    const auto [cx, cy, cz] = key(P[i].position);
    const Body& A = b[std::size_t(P[i].species)];
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(Key{cx + dx, cy + dy, cz + dz});
          if (it == grid.end()) continue;
          for (std::size_t j : it->second) {
            if (j <= i) continue;
            const Body& B = b[std::size_t(P[j].species)];
            const double d = pair_overlap(A, P[i], B, P[j]);
            if (d <= 0) continue;
            ++g.pairs_touching;
            const double ratio = d / std::min(A.min_semi, B.min_semi);
            if (ratio > g.pair_ratio) g.pair_ratio = ratio, g.pair_depth = d, g.pair_a = i, g.pair_b = j;
          }
        }
  }
  auto wall = [&](std::size_t i, double d, const std::string& name) {
    const double ratio = d / b[std::size_t(P[i].species)].min_semi;
    if (d > 0 && ratio > g.wall_ratio) g.wall_ratio = ratio, g.wall_depth = d, g.wall_particle = i, g.wall_name = name;
  };
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Body& A = b[std::size_t(P[i].species)];
    if (sc.drum.enabled) {
      const auto& d = sc.drum;
      wall(i, drum_overlap(A, P[i], d), "the drum mantle");
      if (d.end_plates)
        for (int e = -1; e <= 1; e += 2) {
          const V3 axis = v3(d.axis);
          const V3 pt = v3(d.center) + (0.5 * e * d.length) * axis;
          wall(i, plane_overlap(A, P[i], pt, -double(e) * axis), e < 0 ? "the drum's lower end plate" : "the drum's upper end plate");
        }
    }
    for (std::size_t k = 0; k < sc.planes.size(); ++k) {
      const auto& pl = sc.planes[k];
      if (pl.finite) continue;
      wall(i, plane_overlap(A, P[i], v3(pl.point), v3(pl.normal)), fmt::format("wall.plane[{}] (\"{}\")", k, pl.name));
    }
  }
  return g;
}

void check_given_particles(Scene& sc) {
  // Centres inside the walls.
  for (const auto& p : sc.particles) {
    const Vec3d& x = p.position;
    const std::string at = fmt::format("position ({}, {}, {})", num(x[0]), num(x[1]), num(x[2]));
    if (sc.drum.enabled) {
      const auto& d = sc.drum;
      const V3 rel = v3(x) - v3(d.center), axis = v3(d.axis);
      const double s = dot(rel, axis), rho = norm(rel - s * axis);
      if (rho >= d.radius || (d.end_plates && std::abs(s) >= 0.5 * d.length))
        throw Error(p.origin, fmt::format("{} is outside the drum (distance from the axis {} m, axial offset {} m)", at,
                                          num(rho), num(s)),
                    fmt::format("a centre inside the drum: distance from the axis < radius = {} m{}", num(d.radius),
                                d.end_plates ? fmt::format(" and axial offset from the centre < length/2 = {} m",
                                                           num(0.5 * d.length))
                                             : std::string()));
    }
    for (std::size_t k = 0; k < sc.planes.size(); ++k) {
      const auto& pl = sc.planes[k];
      if (pl.finite) continue;
      const double h = dot(v3(x) - v3(pl.point), v3(pl.normal));
      if (h <= 0)
        throw Error(p.origin, fmt::format("{} is behind wall.plane[{}] (\"{}\"), {} m on the far side", at, k, pl.name,
                                          num(-h)),
                    "a centre on the side of every infinite plane that its normal points to");
    }
  }
  const GivenOverlaps g = given_particle_overlaps(sc);
  const double limit = sc.numerics.guard_max_overlap;
  const bool error = sc.numerics.guard;
  const auto& P = sc.particles;
  if (g.pair_ratio > 0) {
    const std::string what =
        fmt::format("{} given particle pair(s) overlap; the deepest, {} and {}, by {} m = {:.3g}% of the smaller "
                    "one's smallest semi-axis",
                    g.pairs_touching, P[g.pair_a].origin, P[g.pair_b].origin, num(g.pair_depth), 100 * g.pair_ratio);
    if (error && g.pair_ratio > limit)
      throw Error(P[g.pair_a].origin,
                  fmt::format("overlaps {} by {} m = {:.3g}% of the smaller one's smallest semi-axis, beyond "
                              "numerics.guard_max_overlap = {}",
                              P[g.pair_b].origin, num(g.pair_depth), 100 * g.pair_ratio, num(limit)),
                  fmt::format("overlaps below {:.3g}% (numerics.guard_max_overlap): move the particles apart", 100 * limit));
    sc.warnings.push_back(what + " (the contact pushes them apart in the first steps)");
  }
  if (g.wall_ratio > 0) {
    const std::string depth = fmt::format("overlaps {} by {} m = {:.3g}% of its smallest semi-axis", g.wall_name,
                                          num(g.wall_depth), 100 * g.wall_ratio);
    const std::string what = P[g.wall_particle].origin + " " + depth;
    if (error && g.wall_ratio > limit)
      throw Error(P[g.wall_particle].origin, depth + fmt::format(", beyond numerics.guard_max_overlap = {}", num(limit)),
                  fmt::format("wall overlaps below {:.3g}% (numerics.guard_max_overlap): move the particle inwards",
                              100 * limit));
    sc.warnings.push_back("the deepest wall overlap of a given particle: " + what);
  }
}

}  // namespace tumbler::io
