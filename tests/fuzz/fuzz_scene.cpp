// libFuzzer target: the TOML scene reader (io/scene_reader). Any input must either parse into a
// scene whose numbers are finite and whose directions are unit vectors, or throw a
// tumbler::Error naming the file; anything else (another exception, a crash, UB, a leak, a hang)
// is a bug.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "io/scene_reader.hpp"

namespace {

using tumbler::fuzz::fail;

void finite(double x, const char* what) {
  if (!std::isfinite(x)) fail(std::string("parsed scene has a non-finite ") + what);
}
void finite3(const tumbler::Vec3d& v, const char* what) {
  for (double x : v) finite(x, what);
}
void unit(const tumbler::Vec3d& v, const char* what) {
  finite3(v, what);
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (std::abs(n - 1) > 1e-9) fail(std::string("parsed scene has a non-unit ") + what);
}

void check(const tumbler::Scene& s) {
  const auto& sim = s.simulation;
  if (!(sim.dt > 0 && sim.dt <= sim.end_time)) fail("parsed scene has dt outside (0, end_time]");
  finite(sim.end_time, "end_time");
  finite3(sim.gravity, "gravity");
  if (s.materials.empty() || s.species.empty()) fail("parsed scene without materials or species");
  for (const auto& m : s.materials) {
    finite(m.density, "density");
    finite(m.youngs_modulus, "youngs_modulus");
  }
  for (const auto& sp : s.species) {
    finite3(sp.semi_axes, "semi_axes");
    if (s.material_index(sp.material) < 0) fail("species refers to an unknown material");
  }
  for (const auto& p : s.planes) {
    finite3(p.point, "plane point");
    unit(p.normal, "plane normal");
    if (p.finite) unit(p.u_axis, "plane u_axis");
  }
  if (s.drum.enabled) {
    finite3(s.drum.center, "drum center");
    unit(s.drum.axis, "drum axis");
    finite(s.drum.radius, "drum radius");
    finite(s.drum.length, "drum length");
    finite(s.drum.angular_velocity, "drum angular_velocity");
    finite(s.drum.start_time, "drum start_time");
  }
  const auto& r = s.insertion.region;
  if (r.kind == tumbler::RegionSpec::Kind::Cylinder) unit(r.axis, "insertion region axis");
  finite3(s.insertion.velocity, "insertion velocity");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string name = "fuzz.toml";
  try {
    check(tumbler::io::parse_scene(text, name));
  } catch (const tumbler::Error& e) {
    tumbler::fuzz::expect_good_error(e, name);
  }
  return 0;
}
