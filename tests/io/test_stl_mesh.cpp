// Tests io/stl_mesh: ASCII and binary STL of the same shapes give the same merged mesh; edge
// adjacency and convexity of a cube, an open floor and a closed cylinder counted by hand; scale
// and load-time transforms; degenerate facets dropped with a warning; every bad input an Error
// naming the file and the problem.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/stl_mesh.hpp"

namespace fs = std::filesystem;

namespace {

using tumbler::EdgeKind;
using tumbler::Error;
using tumbler::Vec3;
using namespace tumbler::io;
using V = Vec3<double>;
using Facet = std::array<V, 3>;

const double kPi = 3.141592653589793238462643383279502884;

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("tumbler_stl_mesh_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

V facet_normal(const Facet& f) { return tumbler::normalized(cross(f[1] - f[0], f[2] - f[0])); }

std::string ascii_stl(const std::vector<Facet>& facets, const std::string& name = "part") {
  std::ostringstream s;
  s.precision(17);
  s << "solid " << name << "\n";
  for (const Facet& f : facets) {
    const V n = facet_normal(f);
    s << "  facet normal " << n.x << " " << n.y << " " << n.z << "\n    outer loop\n";
    for (const V& v : f) s << "      vertex " << v.x << " " << v.y << " " << v.z << "\n";
    s << "    endloop\n  endfacet\n";
  }
  s << "endsolid " << name << "\n";
  return s.str();
}

std::string binary_stl(const std::vector<Facet>& facets, const std::string& header = "binary test part") {
  std::string b(80, '\0');
  std::memcpy(b.data(), header.data(), std::min<std::size_t>(header.size(), 80));
  auto put32 = [&](std::uint32_t u) {
    for (int i = 0; i < 4; ++i) b.push_back(char((u >> (8 * i)) & 0xff));
  };
  auto putf = [&](double x) {
    const float f = float(x);
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    put32(u);
  };
  put32(std::uint32_t(facets.size()));
  for (const Facet& f : facets) {
    const V n = facet_normal(f);
    putf(n.x), putf(n.y), putf(n.z);
    for (const V& v : f) putf(v.x), putf(v.y), putf(v.z);
    b.push_back('\0'), b.push_back('\0');
  }
  return b;
}

std::string write(const std::string& name, const std::string& bytes) {
  const fs::path p = scratch() / name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p.string();
}

// Unit cube [0,1]^3, two triangles per face, counter-clockwise seen from outside.
std::vector<Facet> cube() {
  auto quad = [](V a, V b, V c, V d) { return std::vector<Facet>{{a, b, c}, {a, c, d}}; };
  std::vector<Facet> f;
  auto add = [&](std::vector<Facet> q) { f.insert(f.end(), q.begin(), q.end()); };
  add(quad({0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}));  // z = 0, normal -z
  add(quad({0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}));  // z = 1
  add(quad({0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}));  // y = 0
  add(quad({0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}));  // y = 1
  add(quad({0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}));  // x = 0
  add(quad({1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}));  // x = 1
  return f;
}

// 2 x 2 unit squares in z = 0, each split along its diagonal: 8 triangles facing +z.
std::vector<Facet> floor2x2() {
  std::vector<Facet> f;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const V a{double(i), double(j), 0}, b{i + 1.0, double(j), 0}, c{i + 1.0, j + 1.0, 0}, d{double(i), j + 1.0, 0};
      f.push_back({a, b, c});
      f.push_back({a, c, d});
    }
  return f;
}

// Closed cylinder about z, radius 1, height 2, n sides; mantle quads split in two, caps as fans
// about their centres. Outward normals, or inward (the inside of a drum) if `inward`.
std::vector<Facet> cylinder(int n, bool inward = false) {
  std::vector<Facet> f;
  auto p = [&](int i, double z) { return V{std::cos(2 * kPi * i / n), std::sin(2 * kPi * i / n), z}; };
  for (int i = 0; i < n; ++i) {
    const V a = p(i, 0), b = p(i + 1, 0), c = p(i + 1, 2), d = p(i, 2);
    f.push_back({a, b, c});
    f.push_back({a, c, d});
    f.push_back({V{0, 0, 0}, b, a});  // bottom, facing -z
    f.push_back({V{0, 0, 2}, d, c});  // top, facing +z
  }
  if (inward)
    for (Facet& t : f) std::swap(t[1], t[2]);
  return f;
}

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expect_parts(const std::string& msg, const std::vector<std::string>& parts) {
  ASSERT_FALSE(msg.empty()) << "no error";
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "missing \"" << p << "\" in: " << msg;
}

struct KindCount {
  int open = 0, convex = 0, flat = 0, concave = 0;
};
KindCount count_kinds(const tumbler::MeshEdges& e) {
  KindCount c;
  for (const auto& t : e.kind)
    for (EdgeKind k : t) {
      c.open += k == EdgeKind::open, c.convex += k == EdgeKind::convex;
      c.flat += k == EdgeKind::flat, c.concave += k == EdgeKind::concave;
    }
  return c;
}

TEST(StlMesh, AsciiAndBinaryCubeGiveTheSameClosedMesh) {
  const TriangleMesh a = load_stl(write("cube_ascii.stl", ascii_stl(cube())));
  const TriangleMesh b = load_stl(write("cube_binary.stl", binary_stl(cube())));
  EXPECT_FALSE(a.binary);
  EXPECT_TRUE(b.binary);
  for (const TriangleMesh* m : {&a, &b}) {
    EXPECT_EQ(m->facets_read, 12);
    EXPECT_EQ(m->vertices.size(), 8u);  // 36 corners merge into the cube's 8
    EXPECT_EQ(m->triangles.size(), 12u);
    EXPECT_EQ(m->open_edges, 0);
    EXPECT_EQ(m->nonmanifold_edges, 0);
    EXPECT_EQ(m->misoriented_edges, 0);
    EXPECT_TRUE(m->warnings.empty()) << m->warnings.front();
  }
  // The unit cube's corners are exact in float: both readings agree bit for bit.
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(a.vertices[i].x, b.vertices[i].x);
    EXPECT_EQ(a.vertices[i].y, b.vertices[i].y);
    EXPECT_EQ(a.vertices[i].z, b.vertices[i].z);
  }
  // 18 edges: 12 cube edges (convex) and 6 face diagonals (flat), each seen from two triangles.
  const tumbler::MeshEdges e = edge_adjacency(a);
  const KindCount k = count_kinds(e);
  EXPECT_EQ(k.convex, 24);
  EXPECT_EQ(k.flat, 12);
  EXPECT_EQ(k.concave, 0);
  EXPECT_EQ(k.open, 0);
  for (std::size_t t = 0; t < e.neighbour.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const int u = e.neighbour[t][j];
      ASSERT_GE(u, 0);
      // Symmetric: u lists t across the same two vertices.
      bool back = false;
      for (int l = 0; l < 3; ++l) back |= e.neighbour[u][l] == int(t);
      EXPECT_TRUE(back);
    }
  // Triangles 0 and 1 share the bottom face's diagonal: flat; triangle 0's edge 0 (0,0,0)-(0,1,0)
  // is the cube edge shared with the x = 0 face: convex.
  EXPECT_EQ(e.neighbour[0][2], 1);
  EXPECT_EQ(e.kind[0][2], EdgeKind::flat);
  EXPECT_EQ(e.kind[0][0], EdgeKind::convex);
}

TEST(StlMesh, BinaryFileStartingWithSolidIsReadAsBinary) {
  const TriangleMesh m = load_stl(write("solid_header.stl", binary_stl(cube(), "solid cube exported by a CAD tool")));
  EXPECT_TRUE(m.binary);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(m.vertices.size(), 8u);
}

TEST(StlMesh, OpenFloorReportsItsBoundary) {
  const TriangleMesh m = load_stl(write("floor.stl", ascii_stl(floor2x2())));
  EXPECT_EQ(m.vertices.size(), 9u);
  EXPECT_EQ(m.triangles.size(), 8u);
  // 16 edges: 8 on the boundary (open), 8 inside (4 grid lines' halves and 4 diagonals), flat.
  EXPECT_EQ(m.open_edges, 8);
  ASSERT_EQ(m.warnings.size(), 1u);
  expect_parts(m.warnings[0], {"floor.stl", "8 open edges"});
  const KindCount k = count_kinds(edge_adjacency(m));
  EXPECT_EQ(k.open, 8);
  EXPECT_EQ(k.flat, 16);
  EXPECT_EQ(k.convex + k.concave, 0);
}

TEST(StlMesh, CylinderConvexOutsideConcaveInside) {
  const int n = 16;
  const TriangleMesh out = parse_stl(ascii_stl(cylinder(n)), "cyl.stl");
  EXPECT_EQ(out.vertices.size(), std::size_t(2 * n + 2));
  EXPECT_EQ(out.triangles.size(), std::size_t(4 * n));
  EXPECT_EQ(out.open_edges, 0);
  // Edges: n axial (bend 2 pi / n), n mantle diagonals (flat), 2n rims (90 degrees), 2n cap spokes (flat).
  const KindCount k = count_kinds(edge_adjacency(out));
  EXPECT_EQ(k.convex, 2 * (n + 2 * n));
  EXPECT_EQ(k.flat, 2 * (n + 2 * n));
  EXPECT_EQ(k.concave, 0);
  // Seen from inside, the same bends are concave.
  const TriangleMesh in = parse_stl(binary_stl(cylinder(n, true)), "drum.stl");
  const KindCount ki = count_kinds(edge_adjacency(in));
  EXPECT_EQ(ki.concave, 2 * (n + 2 * n));
  EXPECT_EQ(ki.flat, 2 * (n + 2 * n));
  EXPECT_EQ(ki.convex, 0);
  // A flat-angle tolerance above the axial bend (22.5 degrees) makes the axial edges flat.
  const KindCount kf = count_kinds(edge_adjacency(out, 0.5));
  EXPECT_EQ(kf.convex, 2 * 2 * n);
}

TEST(StlMesh, ScaleConvertsToMetres) {
  StlOptions mm;
  mm.scale = 1e-3;
  const TriangleMesh m = load_stl(write("cube_mm.stl", ascii_stl(cube())), mm);
  double hi = 0;
  for (const V& v : m.vertices) hi = std::max({hi, v.x, v.y, v.z});
  EXPECT_DOUBLE_EQ(hi, 1e-3);
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    StlOptions o;
    o.scale = bad;
    expect_parts(error_of([&] { parse_stl(ascii_stl(cube()), "s.stl", o); }), {"s.stl", "scale"});
  }
}

TEST(StlMesh, MergingUsesTheRelativeTolerance) {
  // The cube's diagonal is sqrt 3: a copy 1e-12 away merges (tolerance 1.7e-9), 1e-6 away does not.
  std::vector<Facet> near = cube(), far = cube();
  near[0][0].x += 1e-12;
  far[0][0].x += 1e-6;
  const TriangleMesh a = parse_stl(ascii_stl(near), "near.stl");
  EXPECT_EQ(a.vertices.size(), 8u);
  EXPECT_EQ(a.open_edges, 0);
  const TriangleMesh b = parse_stl(ascii_stl(far), "far.stl");
  EXPECT_EQ(b.vertices.size(), 9u);
  EXPECT_EQ(b.open_edges, 4);  // triangle 0's two edges at the moved corner, and their partners
}

TEST(StlMesh, DegenerateTrianglesAreDroppedWithAWarning) {
  std::vector<Facet> f = floor2x2();
  f.push_back({V{0, 0, 0}, V{1, 0, 0}, V{2, 0, 0}});        // collinear: zero area
  f.push_back({V{0, 0, 0}, V{1e-13, 0, 0}, V{1, 1, 0}});    // two corners merge
  f.push_back({V{0, 0, 0}, V{1, 0, 0}, V{0.5, 1e-14, 0}});  // a needle: height 1e-14 of its length
  const TriangleMesh m = parse_stl(binary_stl(f), "deg.stl");
  EXPECT_EQ(m.facets_read, 11);
  EXPECT_EQ(m.degenerate_dropped, 3);
  EXPECT_EQ(m.triangles.size(), 8u);
  EXPECT_EQ(m.vertices.size(), 9u);  // the needle's apex went with it
  EXPECT_EQ(m.open_edges, 8);
  ASSERT_EQ(m.warnings.size(), 2u);
  expect_parts(m.warnings[0], {"deg.stl", "dropped 3 degenerate triangles of 11"});
}

TEST(StlMesh, ReversedStoredNormalsAreReported) {
  std::string s = ascii_stl(floor2x2());
  // Every stored normal is (0 0 1); make them all point down.
  for (std::size_t at = s.find("normal 0 0 1"); at != std::string::npos; at = s.find("normal 0 0 1", at))
    s.replace(at, 12, "normal 0 0 -1");
  const TriangleMesh m = parse_stl(s, "flipped.stl");
  bool found = false;
  for (const auto& w : m.warnings) found |= w.find("8 facets' stored normal opposes") != std::string::npos;
  EXPECT_TRUE(found);
}

TEST(StlMesh, TransformScalesRotatesAndOffsets) {
  TriangleMesh m = parse_stl(ascii_stl(cube()), "cube.stl");
  MeshTransform t;
  t.scale = 2;
  t.rotation = rotation_from_axis_angle({0, 0, 3}, kPi / 2);  // +x -> +y
  t.offset = {10, 0, -1};
  const std::vector<V> before = m.vertices;
  transform_mesh(m, t);
  for (std::size_t i = 0; i < before.size(); ++i) {
    const V& p = before[i];
    // x' = R (2 p) + offset, R: (x, y, z) -> (-y, x, z); exact up to cos(pi/2) = 6e-17.
    EXPECT_NEAR(m.vertices[i].x, -2 * p.y + 10, 1e-15);
    EXPECT_NEAR(m.vertices[i].y, 2 * p.x, 1e-15);
    EXPECT_NEAR(m.vertices[i].z, 2 * p.z - 1, 1e-15);
  }
  // A proper rotation keeps the cube closed and convex everywhere.
  EXPECT_EQ(count_kinds(edge_adjacency(m)).convex, 24);
  MeshTransform mirror;
  mirror.rotation = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
  expect_parts(error_of([&] { transform_mesh(m, mirror); }), {"cube.stl", "not a rotation", "det = -1"});
  MeshTransform skew;
  skew.rotation = {1, 0.1, 0, 0, 1, 0, 0, 0, 1};
  expect_parts(error_of([&] { transform_mesh(m, skew); }), {"not a rotation"});
  MeshTransform zero;
  zero.scale = 0;
  expect_parts(error_of([&] { transform_mesh(m, zero); }), {"scale 0"});
}

TEST(StlMesh, BadFilesNameTheFileAndTheProblem) {
  const std::string missing = (scratch() / "no_such.stl").string();
  expect_parts(error_of([&] { load_stl(missing); }), {"no_such.stl", "does not exist"});

  std::string truncated = binary_stl(cube());
  truncated.resize(truncated.size() - 20);
  expect_parts(error_of([&] { load_stl(write("trunc.stl", truncated)); }),
               {"trunc.stl", "truncated binary STL", "12 triangles", "684 bytes", "664"});
  // Truncated with a "solid" header: NUL bytes show it is binary, not broken ASCII.
  std::string solid_trunc = binary_stl(cube(), "solid thing");
  solid_trunc.resize(300);
  expect_parts(error_of([&] { parse_stl(solid_trunc, "st.stl"); }), {"st.stl", "truncated binary STL"});
  expect_parts(error_of([&] { parse_stl("abc", "tiny.stl"); }), {"tiny.stl", "3 bytes", "too short"});

  const std::string good = ascii_stl(floor2x2());
  std::string typo = good;
  typo.replace(typo.find("outer loop"), 10, "outer lop");
  expect_parts(error_of([&] { parse_stl(typo, "typo.stl"); }), {"typo.stl:3", "expected 'loop'", "\"lop\""});
  std::string word = good;
  word.replace(word.find("vertex 0 0 0"), 12, "vertex 0 zero 0");
  expect_parts(error_of([&] { parse_stl(word, "word.stl"); }), {"word.stl:4", "expected a number", "\"zero\""});

  std::string four = good;
  const std::size_t first_end = four.find("endloop");
  four.insert(first_end, "vertex 1 1 1\n      ");
  expect_parts(error_of([&] { parse_stl(four, "four.stl"); }), {"four.stl:2", "4 vertices", "exactly 3"});
  std::string two = good;
  const std::size_t v3 = two.find("vertex", two.find("vertex", two.find("vertex") + 1) + 1);
  two.erase(v3, two.find('\n', v3) - v3);
  expect_parts(error_of([&] { parse_stl(two, "two.stl"); }), {"two.stl:2", "2 vertices"});

  std::vector<Facet> nan = floor2x2();
  nan[2][1].y = std::nan("");
  expect_parts(error_of([&] { parse_stl(ascii_stl(nan), "nan.stl"); }),
               {"nan.stl:16", "triangle 3 of 8", "non-finite", "vertex 2"});
  std::vector<Facet> inf = floor2x2();
  inf[7][0].z = std::numeric_limits<double>::infinity();
  expect_parts(error_of([&] { parse_stl(binary_stl(inf), "inf.stl"); }), {"inf.stl", "triangle 8 of 8", "inf"});

  expect_parts(error_of([&] { parse_stl("solid empty\nendsolid empty\n", "empty.stl"); }),
               {"empty.stl", "no triangles"});
  expect_parts(error_of([&] { parse_stl(binary_stl({}), "empty_bin.stl"); }), {"empty_bin.stl", "no triangles"});
  expect_parts(error_of([&] { parse_stl("solid x\n facet normal 0 0 1\n", "cut.stl"); }), {"cut.stl:2", "ends"});
  const std::vector<Facet> flat_only{{V{0, 0, 0}, V{1, 0, 0}, V{2, 0, 0}}, {V{0, 0, 0}, V{0, 0, 0}, V{1, 1, 1}}};
  expect_parts(error_of([&] { parse_stl(ascii_stl(flat_only), "deg.stl"); }), {"deg.stl", "all 2 are degenerate"});
}

}  // namespace
