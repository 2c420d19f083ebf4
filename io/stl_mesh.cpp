#include "io/stl_mesh.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"

namespace tumbler::io {
namespace {

struct RawFacet {
  std::array<Vec3<double>, 3> v;
  Vec3<double> stored_normal;
  int line = 0;  // ASCII: the line of "facet"
};

std::string lower(std::string s) {
  for (char& ch : s) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

std::uint32_t le32(const std::string& b, std::size_t at) {
  const auto* p = reinterpret_cast<const unsigned char*>(b.data() + at);
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

float le_float(const std::string& b, std::size_t at) {
  const std::uint32_t u = le32(b, at);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

bool starts_with_solid(const std::string& b) {
  std::size_t i = 0;
  while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
  return lower(b.substr(i, 5)) == "solid";
}

std::vector<RawFacet> read_binary(const std::string& b) {
  const std::uint32_t n = le32(b, 80);
  std::vector<RawFacet> f(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const std::size_t at = 84 + std::size_t(t) * 50;
    auto vec = [&](std::size_t o) {
      return Vec3<double>{le_float(b, at + o), le_float(b, at + o + 4), le_float(b, at + o + 8)};
    };
    f[t].stored_normal = vec(0);
    for (int k = 0; k < 3; ++k) f[t].v[k] = vec(12 + 12 * std::size_t(k));
  }
  return f;
}

// ASCII STL: solid [name] { facet normal x y z / outer loop / vertex x y z (x3) / endloop /
// endfacet } endsolid [name], possibly several solids. Keywords in any case.
class AsciiReader {
 public:
  AsciiReader(const std::string& text, const std::string& source) : source_(source) {
    std::istringstream in(text);
    std::string line;
    for (int no = 1; std::getline(in, line); ++no) {
      std::istringstream words(line);
      std::string w;
      while (words >> w) tokens_.push_back({w, no});
    }
  }

  std::vector<RawFacet> read() {
    std::vector<RawFacet> facets;
    bool any_solid = false;
    while (pos_ < tokens_.size()) {
      expect("solid", "'solid' to start a solid");
      any_solid = true;
      skip_line();
      for (;;) {
        if (pos_ >= tokens_.size())
          fail(last_line(), "the file ends inside a solid", "'endsolid' after the last facet");
        const std::string w = lower(tokens_[pos_].text);
        if (w == "endsolid") {
          ++pos_;
          skip_line();
          break;
        }
        facets.push_back(facet());
      }
    }
    if (!any_solid) fail(0, "the file is empty", "an ASCII STL starting with 'solid' or a binary STL");
    return facets;
  }

 private:
  struct Token {
    std::string text;
    int line;
  };

  [[noreturn]] void fail(int line, const std::string& what, const std::string& valid) const {
    throw Error(line > 0 ? source_ + ":" + std::to_string(line) : source_, what, valid);
  }
  int last_line() const { return tokens_.empty() ? 0 : tokens_.back().line; }
  int line() const { return pos_ < tokens_.size() ? tokens_[pos_].line : last_line(); }

  void expect(const std::string& word, const std::string& valid) {
    if (pos_ >= tokens_.size()) fail(last_line(), "the file ends where '" + word + "' belongs", valid);
    if (lower(tokens_[pos_].text) != word)
      fail(tokens_[pos_].line, "expected '" + word + "', found \"" + tokens_[pos_].text + "\"", valid);
    ++pos_;
  }
  // Names after solid/endsolid run to the end of their line.
  void skip_line() {
    const int l = tokens_[pos_ - 1].line;
    while (pos_ < tokens_.size() && tokens_[pos_].line == l) ++pos_;
  }
  double number(const std::string& after) {
    if (pos_ >= tokens_.size()) fail(last_line(), "the file ends inside '" + after + "'", "three numbers");
    const Token& t = tokens_[pos_++];
    const char* s = t.text.c_str();
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(s, &end);
    if (end == s || *end != '\0')
      fail(t.line, "expected a number after '" + after + "', found \"" + t.text + "\"", "three numbers");
    return x;  // nan/inf pass here and are reported with their triangle
  }
  Vec3<double> triple(const std::string& after) {
    const double x = number(after), y = number(after), z = number(after);
    return {x, y, z};
  }

  RawFacet facet() {
    RawFacet f;
    f.line = line();
    expect("facet", "'facet normal nx ny nz' or 'endsolid'");
    expect("normal", "'facet normal nx ny nz'");
    f.stored_normal = triple("facet normal");
    expect("outer", "'outer loop'");
    expect("loop", "'outer loop'");
    int count = 0;
    while (pos_ < tokens_.size() && lower(tokens_[pos_].text) == "vertex") {
      ++pos_;
      const Vec3<double> v = triple("vertex");
      if (count < 3) f.v[count] = v;
      ++count;
    }
    if (count != 3)
      fail(f.line, fmt::format("the facet has {} vertices", count), "exactly 3 'vertex x y z' lines per facet");
    expect("endloop", "'endloop' after the third vertex");
    expect("endfacet", "'endfacet' after 'endloop'");
    return f;
  }

  std::string source_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
};

// Hash grid for merging: a vertex looks for an earlier one within tol in its cell and the 26
// around it, cells being tol wide, so the work is linear in the number of vertices.
struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  std::size_t operator()(const CellKey& k) const {
    const std::uint64_t h = std::uint64_t(k.x) * 0x9E3779B97F4A7C15ull ^ std::uint64_t(k.y) * 0xC2B2AE3D27D4EB4Full ^
                            std::uint64_t(k.z) * 0x165667B19E3779F9ull;
    return std::size_t(h ^ (h >> 29));
  }
};

std::string plural(int n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

TriangleMesh parse_stl(const std::string& bytes, const std::string& source, const StlOptions& opt) {
  if (!(std::isfinite(opt.scale) && opt.scale > 0))
    throw Error(source, fmt::format("scale {} is not usable", opt.scale), "a positive finite factor to metres");
  if (!(opt.merge_tolerance >= 0 && opt.degenerate_ratio >= 0))
    throw Error(source, "negative merge or degeneracy tolerance", "tolerances >= 0");

  TriangleMesh mesh;
  mesh.source = source;
  const std::size_t size = bytes.size();
  const bool size_fits = size >= 84 && 84 + 50 * std::uint64_t(le32(bytes, 80)) == size;
  std::vector<RawFacet> raw;
  // A binary file may start with "solid" too; its size and NUL bytes tell it apart (ASCII STL
  // never holds a NUL, binary facets nearly always do in their attribute bytes).
  const bool looks_ascii = starts_with_solid(bytes) && bytes.find('\0') == std::string::npos;
  if (looks_ascii && size_fits) {
    // Both readings possible: ASCII if it parses (a text file whose length fits by chance).
    try {
      raw = AsciiReader(bytes, source).read();
    } catch (const Error&) {
      mesh.binary = true;
      raw = read_binary(bytes);
    }
  } else if (size_fits) {
    mesh.binary = true;
    raw = read_binary(bytes);
  } else if (looks_ascii) {
    raw = AsciiReader(bytes, source).read();
  } else if (size < 84) {
    throw Error(source,
                fmt::format("{} bytes: too short for a binary STL (84-byte header) and not ASCII (no 'solid')", size),
                "an ASCII STL starting with 'solid' or a binary STL of 84 + 50 n bytes");
  } else {
    const std::uint64_t n = le32(bytes, 80);
    throw Error(source,
                fmt::format("truncated binary STL (or not an STL at all): the header counts {} triangles, which take "
                            "{} bytes, the file has {}",
                            n, 84 + 50 * n, size),
                "a binary STL of 84 + 50 n bytes");
  }
  mesh.facets_read = int(raw.size());
  if (raw.empty()) throw Error(source, "the file holds no triangles", "at least one facet");

  auto where = [&](const RawFacet& f) { return f.line > 0 ? source + ":" + std::to_string(f.line) : source; };
  for (std::size_t t = 0; t < raw.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3<double>& v = raw[t].v[k];
      if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)))
        throw Error(
            where(raw[t]),
            fmt::format("triangle {} of {} (counting from 1) has a non-finite coordinate: vertex {} is ({}, {}, {})",
                        t + 1, raw.size(), k + 1, v.x, v.y, v.z),
            "finite numbers");
    }

  // Scale, bounding box, merge.
  Vec3<double> lo{HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  int reversed = 0;
  for (RawFacet& f : raw) {
    for (Vec3<double>& v : f.v) {
      v = opt.scale * v;
      lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
      hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
    }
    if (dot(f.stored_normal, cross(f.v[1] - f.v[0], f.v[2] - f.v[0])) < 0) ++reversed;
  }
  const double diagonal = norm(hi - lo);
  const double tol = opt.merge_tolerance * diagonal;
  const double cell = tol > 0 ? tol : (diagonal > 0 ? 1e-12 * diagonal : 1.0);
  std::unordered_map<CellKey, std::vector<int>, CellHash> grid;
  grid.reserve(raw.size() * 2);
  auto key_of = [&](const Vec3<double>& v) {
    return CellKey{std::int64_t(std::floor((v.x - lo.x) / cell)), std::int64_t(std::floor((v.y - lo.y) / cell)),
                   std::int64_t(std::floor((v.z - lo.z) / cell))};
  };
  auto merged = [&](const Vec3<double>& v) {
    const CellKey k = key_of(v);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == grid.end()) continue;
          for (int i : it->second)
            if (norm2(mesh.vertices[i] - v) <= tol * tol) return i;
        }
    mesh.vertices.push_back(v);
    grid[k].push_back(int(mesh.vertices.size()) - 1);
    return int(mesh.vertices.size()) - 1;
  };

  for (const RawFacet& f : raw) {
    const std::array<int, 3> t{merged(f.v[0]), merged(f.v[1]), merged(f.v[2])};
    const Vec3<double>&a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const double longest = std::max({norm2(b - a), norm2(c - b), norm2(a - c)});
    const bool repeated = t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
    if (repeated || !(norm(cross(b - a, c - a)) > opt.degenerate_ratio * longest)) {
      ++mesh.degenerate_dropped;
      continue;
    }
    mesh.triangles.push_back(t);
  }
  if (mesh.triangles.empty())
    throw Error(source,
                fmt::format("no triangle is left: all {} are degenerate (zero area or repeated vertices)", raw.size()),
                "at least one facet with three distinct corners");

  // Vertices only dropped triangles used go, so every vertex belongs to the surface.
  std::vector<int> remap(mesh.vertices.size(), -1);
  std::vector<Vec3<double>> kept;
  for (auto& t : mesh.triangles)
    for (int& i : t) {
      if (remap[i] < 0) remap[i] = int(kept.size()), kept.push_back(mesh.vertices[i]);
      i = remap[i];
    }
  mesh.vertices = std::move(kept);

  const MeshEdges e = mesh_edges(mesh.vertices, mesh.triangles, opt.flat_angle);
  mesh.open_edges = e.open_edges;
  mesh.nonmanifold_edges = e.nonmanifold_edges;
  mesh.misoriented_edges = e.misoriented_edges;
  auto warn = [&](const std::string& w) { mesh.warnings.push_back(source + ": " + w); };
  if (mesh.degenerate_dropped > 0)
    warn(fmt::format("dropped {} of {} (zero area or repeated vertices after merging)",
                     plural(mesh.degenerate_dropped, "degenerate triangle", "degenerate triangles"), raw.size()));
  if (reversed > 0)
    warn(plural(reversed, "facet's", "facets'") +
         " stored normal opposes its vertex order; the vertex order (right-hand rule) is used");
  if (e.open_edges > 0)
    warn(plural(e.open_edges, "open edge", "open edges") +
         " (used by one triangle): the surface is not closed, spheres touch its boundary as a knife edge");
  if (e.nonmanifold_edges > 0)
    warn(plural(e.nonmanifold_edges, "non-manifold edge", "non-manifold edges") +
         " (shared by more than two triangles): each triangle treats it as open");
  if (e.misoriented_edges > 0)
    warn(plural(e.misoriented_edges, "edge joins", "edges join") +
         " two triangles of opposite orientation: some outward normals point inward");
  return mesh;
}

TriangleMesh load_stl(const std::string& path, const StlOptions& options) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path, "the STL file does not exist", "a readable STL file");
  if (std::filesystem::is_directory(path, ec))
    throw Error(path, "is a directory, not an STL file", "a readable STL file");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(path, std::string("the STL file cannot be read: ") + std::strerror(errno), "a readable STL file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(path, "reading the STL file failed", "a readable STL file");
  return parse_stl(bytes, path, options);
}

std::array<double, 9> rotation_from_axis_angle(const Vec3<double>& axis, double angle) {
  const double len = norm(axis);
  if (!(len > 0) || !std::isfinite(len) || !std::isfinite(angle))
    throw Error("mesh rotation", "the axis has zero length or a value is not finite", "a non-zero axis, finite angle");
  const Vec3<double> u = axis / len;
  const double c = std::cos(angle), s = std::sin(angle), C = 1 - c;
  // Rodrigues' formula, R = c I + s [u]x + (1 - c) u u^T.
  return {c + u.x * u.x * C,       u.x * u.y * C - u.z * s, u.x * u.z * C + u.y * s,
          u.y * u.x * C + u.z * s, c + u.y * u.y * C,       u.y * u.z * C - u.x * s,
          u.z * u.x * C - u.y * s, u.z * u.y * C + u.x * s, c + u.z * u.z * C};
}

void transform_mesh(TriangleMesh& mesh, const MeshTransform& t) {
  const std::string where = mesh.source + " (transform)";
  if (!(std::isfinite(t.scale) && t.scale > 0))
    throw Error(where, fmt::format("scale {} is not usable", t.scale), "a positive finite factor");
  const auto& R = t.rotation;
  double worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double rtr = R[i] * R[j] + R[3 + i] * R[3 + j] + R[6 + i] * R[6 + j];
      worst = std::max(worst, std::fabs(rtr - (i == j ? 1.0 : 0.0)));
    }
  const double det =
      R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (!(worst <= 1e-9) || !(det > 0))
    throw Error(where, fmt::format("the 3x3 matrix is not a rotation (|R^T R - I| = {:.3g}, det = {:.6g})", worst, det),
                "an orthonormal matrix with determinant +1");
  if (!(std::isfinite(t.offset.x) && std::isfinite(t.offset.y) && std::isfinite(t.offset.z)))
    throw Error(where, "the offset is not finite", "finite numbers");
  for (Vec3<double>& v : mesh.vertices) {
    const Vec3<double> s = t.scale * v;
    v = Vec3<double>{R[0] * s.x + R[1] * s.y + R[2] * s.z, R[3] * s.x + R[4] * s.y + R[5] * s.z,
                     R[6] * s.x + R[7] * s.y + R[8] * s.z} +
        t.offset;
  }
}

MeshEdges edge_adjacency(const TriangleMesh& mesh, double flat_angle) {
  return mesh_edges(mesh.vertices, mesh.triangles, flat_angle);
}

}  // namespace tumbler::io
