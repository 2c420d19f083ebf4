// libFuzzer target: the trajectory reader (io/trajectory_reader). The input bytes are written
// to a scratch file and opened as a trajectory.h5; the first frames are read. Outcomes allowed:
// success with consistent frames, or a tumbler::Error naming the file. Every HDF5 object must be
// closed afterwards.
#include <algorithm>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "hdf5_edit.hpp"
#include "io/trajectory_reader.hpp"

namespace {

using tumbler::fuzz::fail;

void check_frame(const tumbler::io::TrajectoryFrame& f, std::size_t n_species) {
  const std::size_t n = f.size();
  auto same = [&](std::size_t m, const char* what) {
    if (m != n) fail(std::string("frame dataset ") + what + " disagrees with the particle count");
  };
  same(f.id.size(), "id");
  same(f.species.size(), "species");
  same(f.position.size(), "position");
  same(f.velocity.size(), "velocity");
  same(f.angular_velocity.size(), "angular_velocity");
  same(f.orientation.size(), "orientation");
  same(f.semi_axes.size(), "semi_axes");
  same(f.blockiness.size(), "blockiness");
  for (auto s : f.species)
    if (s < 0 || std::size_t(s) >= n_species) fail("frame species index out of range");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const tumbler::fuzz::ScratchFile file("trajectory.h5");
  static const auto bases = tumbler::fuzz::load_bases(tumbler::fuzz::seeds_dir("trajectory"));
  tumbler::fuzz::write_input_file(file.path(), bases, data, size);
  tumbler::fuzz::expect_no_open_hdf5_objects("editing the input file");
  try {
    const auto t = tumbler::io::open_trajectory(file.path());
    const std::int64_t count = t.frame_count();
    for (std::int64_t k = 0; k < std::min<std::int64_t>(count, 3); ++k) {
      try {
        check_frame(t.read_frame(k), t.species().size());
      } catch (const tumbler::Error& e) {
        tumbler::fuzz::expect_good_error(e, file.path());
      }
    }
    try {
      (void)t.read_frame(count);
      fail("read_frame(frame_count()) did not throw");
    } catch (const tumbler::Error& e) {
      tumbler::fuzz::expect_good_error(e, file.path());
    }
  } catch (const tumbler::Error& e) {
    tumbler::fuzz::expect_good_error(e, file.path());
  }
  tumbler::fuzz::expect_no_open_hdf5_objects("open_trajectory / read_frame");
  return 0;
}
